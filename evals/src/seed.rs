//! `xmmm seed` and `xmmm run --seeds`: the Foundation Model Seeding Interface (S4 Plane 4) as
//! a job. `xmmm seed` builds the world's curriculum, asks a source for triples (a triple
//! file, an OpenAI-compatible server, or the MiniLM zero-shot source), grounds each into a
//! seed record (MiniLM when the model is found, lexical otherwise) and writes the seed file;
//! `xmmm run --seeds` hands a seed file to the core before the first cycle.
//!
//! A bad triple line, a failed query or an ungroundable triple is reported and skipped; the
//! job fails only when nothing valid remains.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Serialize;
use xmmm_core::Agent;
use xmmm_seeding::client::{ClientStats, FmClient, ZeroShot, collect};
use xmmm_seeding::curriculum::Curriculum;
use xmmm_seeding::embed::MiniLm;
use xmmm_seeding::ground::{Grounder, Matcher};
use xmmm_seeding::openai::{OpenAiClient, OpenAiConfig};
use xmmm_seeding::seeds::{SeedRecord, SeedSet, read_seed_file, write_seed_file};
use xmmm_seeding::triple::{Triple, read_triple_file};
use xmmm_seeding::{FmError, ModelError, SeedingError};
use xmmm_sim::WorldKind;

use crate::error::EvalError;
use crate::run::Run;
use crate::scenario::Scenario;

/// Where triples come from.
#[derive(Clone, Debug, PartialEq)]
pub enum SourceArg {
    /// `file:PATH`: a JSON-lines triple file.
    File(PathBuf),
    /// `openai:URL`: an OpenAI-compatible server at this base URL.
    OpenAi(String),
    /// `minilm`: the zero-shot source.
    MiniLm,
}

impl FromStr for SourceArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(p) = s.strip_prefix("file:") {
            Ok(Self::File(PathBuf::from(p)))
        } else if let Some(u) = s.strip_prefix("openai:") {
            Ok(Self::OpenAi(u.to_string()))
        } else if s == "minilm" {
            Ok(Self::MiniLm)
        } else {
            Err(format!("`{s}`: expected file:PATH, openai:URL or minilm"))
        }
    }
}

/// Which matcher grounds the triples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum MatcherArg {
    /// MiniLM when found, else lexical.
    #[default]
    Auto,
    /// MiniLM; fail when it is not found.
    Minilm,
    /// Lexical only.
    Lexical,
}

/// What `xmmm seed` does.
#[derive(Clone, Debug)]
pub struct SeedOptions {
    /// The world.
    pub world: WorldKind,
    /// The source.
    pub source: SourceArg,
    /// The seed file to write.
    pub out: PathBuf,
    /// A curriculum file to use instead of the generated one.
    pub curriculum: Option<PathBuf>,
    /// Also write the curriculum used here (to edit and pass back with `curriculum`).
    pub write_curriculum: Option<PathBuf>,
    /// The grounding matcher.
    pub matcher: MatcherArg,
    /// The MiniLM directory (else located).
    pub model_dir: Option<PathBuf>,
    /// Only these drives' queries (all when empty).
    pub drives: Vec<String>,
    /// At most this many queries per drive.
    pub limit_per_drive: Option<usize>,
}

/// One thing that was not seeded, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Skipped {
    /// `line 3`, a query id, or a triple's context.
    pub what: String,
    /// Why.
    pub reason: String,
}

/// What `xmmm seed` produced.
#[derive(Clone, Debug, Serialize)]
pub struct SeedReport {
    /// The seed file.
    pub out: PathBuf,
    /// The source's name.
    pub source: String,
    /// The matcher used.
    pub matcher: String,
    /// Queries asked (0 for a file).
    pub queries: usize,
    /// Triples received.
    pub triples: usize,
    /// Seeds written.
    pub seeds: usize,
    /// Triple-file lines rejected.
    pub bad_lines: Vec<Skipped>,
    /// Queries that failed.
    pub failed_queries: Vec<Skipped>,
    /// Triples that did not ground.
    pub rejected: Vec<Skipped>,
    /// The client's counters.
    pub client: ClientStats,
}

/// Errors of the seed job.
#[derive(Debug, thiserror::Error)]
pub enum SeedJobError {
    /// Bad input: a file, the curriculum, the source argument.
    #[error(transparent)]
    Seeding(#[from] SeedingError),
    /// The model could not be loaded (and was required).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The FM client could not be set up.
    #[error(transparent)]
    Client(#[from] FmError),
    /// The world could not be built.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// Nothing valid remained.
    #[error("no seed could be made: {0}")]
    NothingValid(String),
    /// Writing failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
}

/// The world's default agent (the default scenario with `world` set), empty.
pub fn world_agent(world: WorldKind) -> Result<Agent, EvalError> {
    let mut s = Scenario::default_scenario()?;
    s.world = world;
    let r = s.resolve("<seed>")?;
    let run = Run::new(&r)?;
    let a = run.agent();
    Ok(Agent::new(
        a.params().clone(),
        a.spec().clone(),
        a.percept_spec().clone(),
        0,
    )?)
}

/// The name of a world kind as the curriculum stores it.
pub fn world_name(world: WorldKind) -> &'static str {
    match world {
        WorldKind::Troopy => "troopy",
        WorldKind::Simmy => "simmy",
    }
}

/// The matcher the options ask for: MiniLM when asked or found, lexical otherwise.
pub fn make_matcher(choice: MatcherArg, model_dir: Option<&Path>) -> Result<Matcher, ModelError> {
    match choice {
        MatcherArg::Lexical => Ok(Matcher::Lexical),
        MatcherArg::Minilm => Ok(Matcher::Embedding(Box::new(MiniLm::locate_and_load(model_dir)?))),
        MatcherArg::Auto => Ok(match MiniLm::locate_and_load(model_dir) {
            Ok(m) => Matcher::Embedding(Box::new(m)),
            Err(_) => Matcher::Lexical,
        }),
    }
}

/// Run `xmmm seed`; `progress(done, total)` after each query (or line).
pub fn seed_job(options: &SeedOptions, progress: &mut dyn FnMut(usize, usize)) -> Result<SeedReport, SeedJobError> {
    let agent = world_agent(options.world)?;
    let spec = agent.percept_spec().clone();
    let names = agent.drive_names().to_vec();
    let wname = world_name(options.world);
    let mut curriculum = match &options.curriculum {
        Some(p) => Curriculum::load(p)?,
        None => Curriculum::generate(wname, &spec, &names),
    };
    curriculum.restrict(&options.drives, options.limit_per_drive);
    if let Some(p) = &options.write_curriculum {
        std::fs::write(p, curriculum.to_json()).map_err(|source| SeedJobError::Write {
            path: p.clone(),
            source,
        })?;
    }
    let matcher = make_matcher(options.matcher, options.model_dir.as_deref())?;
    let mut bad_lines = Vec::new();
    let mut failed_queries = Vec::new();
    let mut client_stats = ClientStats::default();
    let mut queries = 0;
    let (source, triples): (String, Vec<(String, Triple)>) = match &options.source {
        SourceArg::File(path) => {
            let f = read_triple_file(path, Some(&spec))?;
            bad_lines.extend(f.rejected.iter().map(|r| Skipped {
                what: format!("{}:{}", path.display(), r.line),
                reason: r.error.to_string(),
            }));
            let total = f.triples.len() + f.rejected.len();
            progress(total, total);
            (
                format!("file:{}", path.display()),
                f.triples.into_iter().map(|(l, t)| (format!("line {l}"), t)).collect(),
            )
        }
        SourceArg::OpenAi(url) => {
            let mut client = OpenAiClient::new(OpenAiConfig::from_env(Some(url.as_str()))?)?;
            queries = curriculum.queries().count();
            let got = collect(&mut client, &curriculum, progress);
            client_stats = client.stats();
            failed_queries.extend(got.failures.iter().map(|(q, e)| Skipped {
                what: q.clone(),
                reason: e.to_string(),
            }));
            (client.source(), got.triples)
        }
        SourceArg::MiniLm => {
            let model = MiniLm::locate_and_load(options.model_dir.as_deref())?;
            let mut client = ZeroShot::new(Box::new(model));
            queries = curriculum.queries().count();
            let got = collect(&mut client, &curriculum, progress);
            client_stats = client.stats();
            failed_queries.extend(got.failures.iter().map(|(q, e)| Skipped {
                what: q.clone(),
                reason: e.to_string(),
            }));
            (client.source(), got.triples)
        }
    };
    let mut grounder = Grounder::new(
        wname,
        &spec,
        &names,
        Some((curriculum.drives.as_slice(), curriculum.actions.as_slice())),
        matcher,
    );
    let (records, rejected) = ground_all(&mut grounder, &triples, &source);
    let report = SeedReport {
        out: options.out.clone(),
        source,
        matcher: grounder.matcher_name(),
        queries,
        triples: triples.len(),
        seeds: records.len(),
        bad_lines,
        failed_queries,
        rejected,
        client: client_stats,
    };
    if records.is_empty() {
        return Err(SeedJobError::NothingValid(format!(
            "{} bad line(s), {} failed quer(ies), {} ungrounded triple(s){}",
            report.bad_lines.len(),
            report.failed_queries.len(),
            report.rejected.len(),
            first_reason(&report)
        )));
    }
    write_seed_file(&options.out, &records).map_err(|source| SeedJobError::Write {
        path: options.out.clone(),
        source,
    })?;
    Ok(report)
}

fn first_reason(r: &SeedReport) -> String {
    r.bad_lines
        .iter()
        .chain(&r.failed_queries)
        .chain(&r.rejected)
        .next()
        .map_or(String::new(), |s| format!("; first: {}: {}", s.what, s.reason))
}

/// Ground every triple; the records and what was rejected.
pub fn ground_all(
    grounder: &mut Grounder,
    triples: &[(String, Triple)],
    source: &str,
) -> (Vec<SeedRecord>, Vec<Skipped>) {
    let mut records = Vec::new();
    let mut rejected = Vec::new();
    for (what, t) in triples {
        match grounder.ground(t, source) {
            Ok(r) => records.push(r),
            Err(e) => rejected.push(Skipped {
                what: format!("{what} ({:?})", t.context),
                reason: e.to_string(),
            }),
        }
    }
    (records, rejected)
}

/// Seed `agent` from a seed file before its first cycle; returns how many entered. A record
/// that does not fit the agent is an input error naming the file and record.
pub fn apply_seed_file(agent: &mut Agent, path: &Path) -> Result<usize, EvalError> {
    let input = |line: usize, message: String| EvalError::Scenario {
        file: path.display().to_string(),
        line,
        message,
    };
    let records = read_seed_file(path).map_err(|e| match e {
        SeedingError::Parse { line, message, .. } => input(line, message),
        SeedingError::Read { source, .. } => EvalError::Read {
            file: path.display().to_string(),
            source,
        },
        other => input(0, other.to_string()),
    })?;
    let mut set = SeedSet::new(records);
    set.check(agent.percept_spec(), agent.drive_names())
        .map_err(|e| match e {
            SeedingError::Mismatch { line, message } => input(line, message),
            other => input(0, other.to_string()),
        })?;
    Ok(agent.seed(&mut set))
}

/// `xmmm seed` arguments.
#[derive(Clone, Debug, clap::Args)]
pub struct SeedArgs {
    /// The world: troopy or simmy.
    #[arg(long, value_parser = parse_world)]
    pub world: WorldKind,
    /// Where triples come from: file:PATH, openai:URL or minilm.
    #[arg(long)]
    pub source: SourceArg,
    /// The seed file to write.
    #[arg(long, value_name = "SEEDS.jsonl")]
    pub out: PathBuf,
    /// A curriculum file (JSON) to use instead of the generated one.
    #[arg(long, value_name = "PATH")]
    pub curriculum: Option<PathBuf>,
    /// Write the curriculum used to this file (edit it and pass it back with --curriculum).
    #[arg(long, value_name = "PATH")]
    pub write_curriculum: Option<PathBuf>,
    /// How triples are grounded: auto (MiniLM when found), minilm, lexical.
    #[arg(long, value_enum, default_value_t = MatcherArg::Auto)]
    pub matcher: MatcherArg,
    /// The all-MiniLM-L6-v2 directory (default: XMMM_MINILM_DIR, then python3's site-packages).
    #[arg(long, value_name = "DIR")]
    pub model_dir: Option<PathBuf>,
    /// Only queries about these drives (comma-separated; default all).
    #[arg(long, value_delimiter = ',')]
    pub drives: Vec<String>,
    /// At most this many queries per drive.
    #[arg(long, value_name = "N")]
    pub limit_per_drive: Option<usize>,
    /// Write the full report (every rejection with its reason) as JSON here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_world(s: &str) -> Result<WorldKind, String> {
    match s {
        "troopy" => Ok(WorldKind::Troopy),
        "simmy" => Ok(WorldKind::Simmy),
        other => Err(format!("`{other}`: expected troopy or simmy")),
    }
}

/// Run `xmmm seed` from the command line: progress bar, report on stdout, every rejected
/// line or triple on stderr.
pub fn cli(args: &SeedArgs) -> Result<(), SeedJobError> {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::Write;
    let options = SeedOptions {
        world: args.world,
        source: args.source.clone(),
        out: args.out.clone(),
        curriculum: args.curriculum.clone(),
        write_curriculum: args.write_curriculum.clone(),
        matcher: args.matcher,
        model_dir: args.model_dir.clone(),
        drives: args.drives.clone(),
        limit_per_drive: args.limit_per_drive,
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30.cyan/blue} {pos}/{len} queries {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let result = seed_job(&options, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let report = result?;
    let mut err = std::io::stderr().lock();
    for s in report
        .bad_lines
        .iter()
        .chain(&report.failed_queries)
        .chain(&report.rejected)
    {
        let _ = writeln!(err, "skipped {}: {}", s.what, s.reason);
    }
    if let Some(p) = &args.report {
        let text = serde_json::to_vec_pretty(&report).map_err(|e| SeedJobError::Write {
            path: p.clone(),
            source: std::io::Error::other(e),
        })?;
        std::fs::write(p, text).map_err(|source| SeedJobError::Write {
            path: p.clone(),
            source,
        })?;
    }
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "{} seeds written to {} (source {}, grounding {})",
        report.seeds,
        report.out.display(),
        report.source,
        report.matcher
    );
    let _ = writeln!(
        out,
        "{} queries, {} triples; skipped: {} bad lines, {} failed queries, {} ungrounded triples",
        report.queries,
        report.triples,
        report.bad_lines.len(),
        report.failed_queries.len(),
        report.rejected.len()
    );
    let c = &report.client;
    if c.attempts > 0 {
        let _ = writeln!(
            out,
            "client: {} attempts, {} retries, {} timeouts, {} HTTP errors, {} invalid JSON, {} truncated, {} wrong schema",
            c.attempts, c.retries, c.timeouts, c.http_errors, c.invalid_json, c.truncated, c.wrong_schema
        );
    }
    Ok(())
}
