//! The command-line side of the benchmarks: arguments, progress, and the files written
//! (CSV, JSON, markdown summary, PNG plots) for `xmmm bench retrieval`, `xmmm bench loop`
//! and `xmmm scale`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use xmmm_planes::{HnswParams, Storage};

use super::cycle::{BUDGET_MS, CycleTime, HybridGut, LoopConfig, LoopRow, PAPER_MS_AT_1E4, run_loop};
use super::data::{ExperienceModel, Recording, record_scenario};
use super::machine::{cpu_description, measure_bandwidth, total_memory_bytes};
use super::peers::{PeerRatio, ratios, run_peers, setup};
use super::report::{LogPlot, Series, draw, fmt, write_csv, write_json};
use super::retrieval::{AnnRow, OUR_LIBS, RetrievalConfig, RetrievalReport, run_retrieval, short_lib};
use super::scale::{Fit, ScaleConfig, ScaleRow, run_scale};
use crate::error::EvalError;
use crate::planes::NaiStorage;
use crate::scenario::Scenario;

/// `xmmm bench …`.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Candidate retrieval per |A| and arm: latency, QPS, recall, certificates, agreement,
    /// build and insert rates, bytes per association; optional peers (hnswlib, FAISS).
    Retrieval(RetrievalArgs),
    /// The full logic-loop cycle against |A| for the serial and the hybrid agent.
    Loop(LoopArgs),
}

/// Shared settings.
#[derive(Debug, Clone, Args)]
pub struct Common {
    /// Output directory (created; files in it are replaced).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cycles of the scenario recorded for the experience model.
    #[arg(long, default_value_t = 3000)]
    pub record_cycles: u64,
    /// The scenario whose experience is recorded (default: the embedded default scenario;
    /// `evals/scenarios/troopy-d64.toml` gives anchors of d = 64).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Seed of the recording and the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// `xmmm bench retrieval`.
#[derive(Debug, Clone, Args)]
pub struct RetrievalArgs {
    /// Database sizes, comma-separated (1e3 notation allowed).
    #[arg(long, default_value = "1e3,1e4,1e5,1e6")]
    pub sizes: String,
    /// Queries per size and arm.
    #[arg(long, default_value_t = 300)]
    pub queries: usize,
    /// Arms (comma-separated; default all available).
    #[arg(long)]
    pub arms: Option<String>,
    /// Associations inserted one by one with queries interleaved, per arm.
    #[arg(long, default_value_t = 2000)]
    pub inserts: usize,
    /// The index-level ef sweep (and the peers) runs at sizes up to this.
    #[arg(long, default_value = "1e6")]
    pub ann_max: String,
    /// Our indexes in the ef sweep, comma-separated (hnsw_rs, usearch-f16, usearch-f32, graph;
    /// default all).
    #[arg(long)]
    pub ann_libs: Option<String>,
    /// Run hnswlib and FAISS on the same data (installs them into ~/.cache/xmmm-peers).
    #[arg(long)]
    pub peers: bool,
    /// Give the sweep's vectors to every index, ours and the peers, in a seeded random order
    /// (default: the database's order, along the agent's trajectory).
    #[arg(long)]
    pub ann_shuffle: bool,
    /// Shared settings.
    #[command(flatten)]
    pub common: Common,
}

/// `xmmm bench loop`.
#[derive(Debug, Clone, Args)]
pub struct LoopArgs {
    /// Database sizes, comma-separated.
    #[arg(long, default_value = "1e3,1e4,1e5,1e6")]
    pub sizes: String,
    /// Timed cycles per size and agent.
    #[arg(long, default_value_t = 300)]
    pub cycles: usize,
    /// The hybrid agents, by gut feel (comma-separated: `nga` for S4's planes, `smatch-index`
    /// for the same with the S-match index).
    #[arg(long, default_value = "nga,smatch-index")]
    pub hybrids: String,
    /// M of the hybrids' graphs (the NAI's and the NTA's).
    #[arg(long, default_value_t = 16)]
    pub connectivity: usize,
    /// How the hybrids' NAI stores vectors: `f16`, `f32` or `i8` (i8 meets the memory budget,
    /// but its store-or-update search falls back to the scan; the 10⁷ run used f16 with
    /// `--connectivity 8`, docs/benchmarks.md).
    #[arg(long, default_value = "f16")]
    pub nai_storage: String,
    /// Check every store-or-update lookup of the hybrids' NAI against the exact scan and
    /// report how many agreed (the scan runs inside the timed cycle: the timings of such a
    /// run are not the agent's).
    #[arg(long)]
    pub check_nearest: bool,
    /// Shared settings.
    #[command(flatten)]
    pub common: Common,
}

/// `xmmm scale`.
#[derive(Debug, Clone, Args)]
pub struct ScaleArgs {
    /// |A| at each stage, comma-separated.
    #[arg(long, default_value = "3e3,1e4,3e4,1e5,3e5,1e6")]
    pub stages: String,
    /// Real cycles lived per stage.
    #[arg(long, default_value_t = 200)]
    pub cycles: u64,
    /// The hybrid agents after the serial one, by gut feel (as `xmmm bench loop --hybrids`).
    #[arg(long, default_value = "nga,smatch-index")]
    pub hybrids: String,
    /// Shared settings.
    #[command(flatten)]
    pub common: Common,
}

/// `--ann-libs`: each name one of [`OUR_LIBS`]' short names.
fn parse_ann_libs(s: Option<&str>) -> Result<Vec<String>, EvalError> {
    let known: Vec<String> = OUR_LIBS.iter().map(|l| short_lib(l)).collect();
    s.unwrap_or_default()
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            if known.iter().any(|k| k == p) {
                Ok(p.to_string())
            } else {
                Err(EvalError::Scenario {
                    file: "--ann-libs".into(),
                    line: 0,
                    message: format!("unknown index {p:?} (allowed: {})", known.join(", ")),
                })
            }
        })
        .collect()
}

/// Parse "1e3,10000,2.5e5" (the value of command-line flag `flag`) into sizes of at least 1.
pub fn parse_sizes(flag: &str, s: &str) -> Result<Vec<usize>, EvalError> {
    s.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 1.0)
                .map(|v| v.round() as usize)
                .ok_or_else(|| EvalError::Scenario {
                    file: flag.into(),
                    line: 0,
                    message: format!("not a size (a number ≥ 1, 1e3 notation allowed): {p:?}"),
                })
        })
        .collect()
}

/// Parse `--hybrids` (comma-separated `nga`, `smatch-index`).
pub fn parse_hybrids(s: &str) -> Result<Vec<HybridGut>, EvalError> {
    s.split(',')
        .map(str::trim)
        .filter(|h| !h.is_empty())
        .map(|h| {
            HybridGut::parse(h).ok_or_else(|| EvalError::Scenario {
                file: "--hybrids".into(),
                line: 0,
                message: format!("`{h}` is not a hybrid; expected `nga` or `smatch-index`"),
            })
        })
        .collect()
}

/// Parse `--nai-storage` (the values of a scenario's `planes.nai.storage`).
pub fn parse_storage(s: &str) -> Result<Storage, EvalError> {
    NaiStorage::parse(s.trim())
        .map(NaiStorage::storage)
        .ok_or_else(|| EvalError::Scenario {
            file: "--nai-storage".into(),
            line: 0,
            message: format!(
                "`{}` is not a storage; expected one of {}",
                s.trim(),
                NaiStorage::ALLOWED.join(", ")
            ),
        })
}

/// Check `--connectivity` (a graph's M: 2 to 256).
fn parse_connectivity(m: usize) -> Result<usize, EvalError> {
    if (2..=256).contains(&m) {
        Ok(m)
    } else {
        Err(EvalError::Scenario {
            file: "--connectivity".into(),
            line: 0,
            message: format!("M = {m} is out of range; expected 2 to 256"),
        })
    }
}

fn out_dir(c: &Common, kind: &str) -> Result<PathBuf, EvalError> {
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("bench-{kind}")));
    std::fs::create_dir_all(&dir).map_err(|source| EvalError::Write {
        path: dir.clone(),
        source,
    })?;
    Ok(dir)
}

fn record(c: &Common) -> Result<(Recording, ExperienceModel), EvalError> {
    let (scenario, name) = match &c.scenario {
        Some(p) => (Scenario::from_file(p)?, p.display().to_string()),
        None => (Scenario::default_scenario()?, "the default scenario".to_string()),
    };
    if !c.quiet {
        eprintln!("recording {} cycles of {name} …", c.record_cycles);
    }
    let rec = record_scenario(scenario, c.record_cycles, c.seed)?;
    let model = ExperienceModel::fit(&rec.db)?;
    if !c.quiet {
        eprintln!(
            "recorded |A| = {} (d = {}), duplicates {:.1} %, nearest-distinct distance {:.3}",
            rec.db.len(),
            rec.db.width(),
            100.0 * model.duplicate_fraction,
            model.nn_distance
        );
    }
    Ok((rec, model))
}

fn write_text(path: &Path, text: &str) -> Result<(), EvalError> {
    std::fs::write(path, text).map_err(|source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Run `xmmm bench …`.
pub fn bench(cmd: BenchCommand) -> Result<(), EvalError> {
    match cmd {
        BenchCommand::Retrieval(a) => retrieval(a),
        BenchCommand::Loop(a) => bench_loop(a),
    }
}

/// `xmmm bench retrieval`.
pub fn retrieval(a: RetrievalArgs) -> Result<(), EvalError> {
    let dir = out_dir(&a.common, "retrieval")?;
    let cfg = RetrievalConfig {
        sizes: parse_sizes("--sizes", &a.sizes)?,
        queries: a.queries.max(1),
        inserts: a.inserts,
        arms: a
            .arms
            .as_deref()
            .map(|s| s.split(',').map(|x| x.trim().to_string()).collect())
            .unwrap_or_default(),
        ann_max: parse_sizes("--ann-max", &a.ann_max)?.first().copied().unwrap_or(0),
        ann_libs: parse_ann_libs(a.ann_libs.as_deref())?,
        ann_shuffle: a.ann_shuffle,
        seed: a.common.seed,
        progress: !a.common.quiet,
        ..RetrievalConfig::default()
    };
    let python = if a.peers { Some(setup()?) } else { None };
    let (_, model) = record(&a.common)?;
    let bw = measure_bandwidth(1 << 30, 3);
    if !a.common.quiet {
        eprintln!(
            "read bandwidth: {:.1} GB/s one thread, {:.1} GB/s all cores",
            bw.one_thread_gbs, bw.all_cores_gbs
        );
    }
    let peer_errors = std::cell::RefCell::new(Vec::new());
    let export = |n: usize, base: &[Vec<f32>], q: &[Vec<f32>], t: &[Vec<(u32, f32)>], p: &[u32]| -> Vec<AnnRow> {
        let Some(py) = &python else { return Vec::new() };
        let d = dir.join("peers").join(format!("n{n}"));
        match run_peers(
            py,
            &d,
            base,
            q,
            t,
            p,
            &cfg.ef_sweep,
            cfg.hnsw.max_connections,
            cfg.hnsw.ef_construction,
        ) {
            Ok(rows) => {
                // The exported arrays are large; keep only the results.
                for f in [
                    "base.npy",
                    "queries.npy",
                    "truth_ids.npy",
                    "truth_sims.npy",
                    "probes.npy",
                ] {
                    let _ = std::fs::remove_file(d.join(f));
                }
                rows
            }
            Err(e) => {
                peer_errors.borrow_mut().push(format!("n={n}: {e}"));
                Vec::new()
            }
        }
    };
    let report = run_retrieval(&cfg, &model, bw, Some(&export));
    for e in peer_errors.borrow().iter() {
        eprintln!("warning: peers: {e}");
    }
    let pr = ratios(&report.ann, &[0.9, 0.95, 0.99]);
    write_retrieval(&dir, &report, &pr)?;
    println!("{}", retrieval_markdown(&report, &pr));
    println!("written to {}", dir.display());
    Ok(())
}

/// Write the retrieval report's files into `dir`.
pub fn write_retrieval(dir: &Path, r: &RetrievalReport, pr: &[PeerRatio]) -> Result<(), EvalError> {
    write_json(&dir.join("retrieval.json"), &(r, pr))?;
    write_csv(&dir.join("retrieval.csv"), &r.rows)?;
    write_csv(&dir.join("scan.csv"), &r.scans)?;
    write_csv(&dir.join("gut_feel.csv"), &r.gut_feel)?;
    write_csv(&dir.join("threading.csv"), &r.threading)?;
    write_csv(&dir.join("ann.csv"), &r.ann)?;
    write_csv(&dir.join("peers_ratio.csv"), pr)?;
    write_text(&dir.join("summary.md"), &retrieval_markdown(r, pr))?;
    let text = crate::plots::fonts_available();
    let mut arms: Vec<String> = r.rows.iter().map(|x| x.arm.clone()).collect();
    arms.dedup();
    arms.sort();
    arms.dedup();
    let series = arms
        .iter()
        .map(|a| Series {
            label: a.clone(),
            points: r
                .rows
                .iter()
                .filter(|x| &x.arm == a)
                .map(|x| (x.size as f64, x.p50_us))
                .collect(),
            dashed: false,
        })
        .collect();
    draw(
        &dir.join("retrieval_latency.png"),
        &LogPlot {
            title: "candidate retrieval p50 latency against |A| (directed, k = 10)",
            x_label: "|A| (associations)",
            y_label: "p50 latency (µs)",
            series,
            hlines: vec![("2 ms target (NAI p99 at 10^7)".into(), 2000.0)],
            marks: Vec::new(),
            log_x: true,
        },
        text,
    )?;
    let largest = r.ann.iter().map(|x| x.size).max();
    if let Some(n) = largest {
        let mut libs: Vec<String> = r.ann.iter().filter(|x| x.size == n).map(|x| x.lib.clone()).collect();
        libs.dedup();
        let series = libs
            .iter()
            .map(|l| Series {
                label: format!("{l} (n = {n})"),
                points: r
                    .ann
                    .iter()
                    .filter(|x| x.size == n && &x.lib == l)
                    .map(|x| (x.recall10.max(1e-3), x.p50_us))
                    .collect(),
                dashed: !l.starts_with("xmmm "),
            })
            .collect();
        draw(
            &dir.join("recall_latency.png"),
            &LogPlot {
                title: "index level: p50 latency against recall@10 (ef sweep)",
                x_label: "recall@10",
                y_label: "p50 latency (µs, one thread)",
                series,
                hlines: Vec::new(),
                marks: Vec::new(),
                log_x: false,
            },
            text,
        )?;
    }
    Ok(())
}

/// The retrieval report as markdown.
pub fn retrieval_markdown(r: &RetrievalReport, pr: &[PeerRatio]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Retrieval benchmark\n");
    let _ = writeln!(
        s,
        "Machine: {} ({:.0} GiB). Read bandwidth in this run: {:.1} GB/s one thread, {:.1} GB/s all cores.",
        r.machine,
        total_memory_bytes() as f64 / (1u64 << 30) as f64,
        r.bandwidth.one_thread_gbs,
        r.bandwidth.all_cores_gbs
    );
    let _ = writeln!(
        s,
        "Data: {} recorded associations (d = {}, {:.1} % exact repeats), the rest generated from them. \
         Intrinsic dimension of the recorded data: TwoNN {:.1}, PCA-95 % {} of {}.\n",
        r.recorded,
        r.width,
        100.0 * r.recorded_duplicates,
        r.id_recorded.two_nn,
        r.id_recorded.pca95,
        r.id_recorded.width
    );
    let _ = writeln!(
        s,
        "| \\|A\\| | TwoNN | PCA-95 % | database B/assoc: its parts / the process's growth while generated |\n|---|---|---|---|"
    );
    for ((n, id), (_, parts, grown)) in r.id_by_size.iter().zip(&r.db_bytes) {
        let _ = writeln!(s, "| {n} | {:.1} | {} | {parts:.0} / {grown:.0} |", id.two_nn, id.pca95);
    }
    let _ = writeln!(
        s,
        "\nQueries: {} per size, directed (prime-drive filter), CS scale {}, IF floor {}, k = {}.\n",
        r.config.queries, r.config.cs_scale, r.config.min_impact, r.config.k
    );
    let _ = writeln!(
        s,
        "| \\|A\\| | arm | p50 µs | p99 µs | q/s 1 thr | q/s all | recall@k | agree | self-reach | certified | tier proofs | fallback | build s | inserts/s | p99 µs under inserts | B/assoc (anch+emb+graph+meta) | fits in 20 GiB |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for x in &r.rows {
        let b = x.bytes;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {} | {} ({}+{}+{}+{}) | {} |",
            x.size,
            x.arm,
            fmt(Some(x.p50_us)),
            fmt(Some(x.p99_us)),
            fmt(Some(x.qps_one)),
            fmt(x.qps_all),
            x.recall,
            x.agreement,
            x.self_reach,
            x.certified,
            x.tier_proofs,
            x.fallbacks,
            fmt(Some(x.build_s)),
            fmt(Some(x.insert_per_s)),
            fmt(Some(x.insert_query_p99_us)),
            fmt(Some(x.bytes_total)),
            fmt(Some(b.anchors)),
            fmt(Some(b.embeddings)),
            fmt(Some(b.index_graph)),
            fmt(Some(b.metadata)),
            fmt(Some(x.max_fit)),
        );
    }
    for (a, why) in &r.unavailable {
        let _ = writeln!(s, "| all | {a} | not available: {why} ||||||||||||||||");
    }
    let _ = writeln!(
        s,
        "\nIndex memory by the index's own count where every part of it can count itself (USearch: \
         \"graph\" above is its stored content, the serialised length, less the vectors; the flat \
         index: its arrays) against what it has allocated (USearch: plus arena tails, reserved \
         capacity, thread contexts); elsewhere \"graph\" is the process's growth during the build; \
         and the process's growth while the arm was built (resident; memory an earlier arm \
         freed may be reused). One insert's median time beside the mean rate above:\n\n\
         | \\|A\\| | arm | index stored B/assoc | index allocated B/assoc | process growth B/assoc | insert p50 µs | inserts/s (mean) |\n\
         |---|---|---|---|---|---|---|"
    );
    for x in &r.rows {
        let stored = x.index_allocated.map(|_| x.bytes.embeddings + x.bytes.index_graph);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            x.size,
            x.arm,
            fmt(stored),
            fmt(x.index_allocated),
            fmt(Some(x.build_growth)),
            fmt(Some(x.insert_p50_us)),
            fmt(Some(x.insert_per_s)),
        );
    }
    let _ = writeln!(
        s,
        "\nFull undirected exact scan (every row's anchor and IF; decay period and CS where the IF admits the row), against the run's bandwidth and against a plain read of the same anchors just before each scan (medians):\n\n| \\|A\\| | MB/query | ms 1 thr | ms all | GB/s 1 thr | GB/s all | % of bandwidth 1 thr | % all | paired read GB/s 1 thr / all | % of paired read 1 thr | % all |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for x in &r.scans {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {} | {} | {:.1} | {:.1} | {:.0} % | {:.0} % | {:.1} / {:.1} | {:.0} % | {:.0} % |",
            x.size,
            x.bytes_per_query / 1e6,
            fmt(Some(x.one_thread_ms)),
            fmt(Some(x.all_cores_ms)),
            x.one_thread_gbs,
            x.all_cores_gbs,
            x.one_thread_pct,
            x.all_cores_pct,
            x.read_one_thread_gbs,
            x.read_all_cores_gbs,
            x.paired_one_thread_pct,
            x.paired_all_cores_pct
        );
    }
    let _ = writeln!(
        s,
        "\nGut feel (S3.3) on each query's sensory part, S-match threshold {}: the serial sum, the NGA (sigmoid gate, f16 keys) and the S-match index (the serial sum from cones); error and sign agreement against the serial sum:\n\n| \\|A\\| | arm | p50 ms | p99 ms | \\|GF error\\| p50 / p99 / max | sign agreement | B/assoc (own copy) | first sync s |\n|---|---|---|---|---|---|---|---|",
        xmmm_core::Params::default().s_match_threshold
    );
    for x in &r.gut_feel {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1e} / {:.1e} / {:.1e} | {:.4} | {:.0} | {} |",
            x.size,
            x.arm,
            fmt(Some(x.p50_ms)),
            fmt(Some(x.p99_ms)),
            x.err_p50,
            x.err_p99,
            x.err_max,
            x.sign_agreement,
            x.key_bytes,
            fmt(Some(x.sync_s))
        );
    }
    if !r.threading.is_empty() {
        let _ = writeln!(
            s,
            "\nThreading from each query's exact top {} (the Threading Cache): the serial step (one association, an exact scan from the first seed) and the NTA (K threads of m = 10) on hnsw_rs and on USearch:\n\n| \\|A\\| | arm | K | build s | p50 ms | p99 ms | threads / call | of them from the cache | scored / call | scored / s |\n|---|---|---|---|---|---|---|---|---|---|",
            r.config.k
        );
        for x in &r.threading {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.0} | {} |",
                x.size,
                x.arm,
                x.threads,
                fmt(Some(x.build_s)),
                fmt(Some(x.p50_ms)),
                fmt(Some(x.p99_ms)),
                x.queries_per_call,
                x.cached_per_call,
                x.explored_per_call,
                fmt(Some(x.explored_per_s))
            );
        }
    }
    if !r.ann.is_empty() {
        let _ = writeln!(
            s,
            "\nIndex level (distinct anchors, inner product, k = 10, M = {}, ef_construction = {}):\n\n| n | library | ef | recall@10 | p50 µs | p99 µs | q/s 1 thr | q/s all | build s | B/point | self-reach |\n|---|---|---|---|---|---|---|---|---|---|---|",
            r.config.hnsw.max_connections, r.config.hnsw.ef_construction
        );
        for x in &r.ann {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} | {} | {} | {} | {} | {} | {} | {:.3} |",
                x.size,
                x.lib,
                x.ef,
                x.recall10,
                fmt(Some(x.p50_us)),
                fmt(Some(x.p99_us)),
                fmt(Some(x.qps_one)),
                fmt(Some(x.qps_all)),
                fmt(Some(x.build_s)),
                fmt(Some(x.bytes_per_point)),
                x.self_reach
            );
        }
    }
    if !pr.is_empty() {
        let _ = writeln!(
            s,
            "\nOurs against each peer at equal recall (fastest p50 reaching the recall):\n\n| n | ours | peer | recall ≥ | ours p50 µs | peer p50 µs | ours / peer |\n|---|---|---|---|---|---|---|"
        );
        for x in pr {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                x.size,
                x.ours,
                x.peer,
                x.recall,
                fmt(x.ours_p50_us),
                fmt(x.peer_p50_us),
                fmt(x.ratio)
            );
        }
    }
    s
}

/// `xmmm bench loop`.
pub fn bench_loop(a: LoopArgs) -> Result<(), EvalError> {
    let dir = out_dir(&a.common, "loop")?;
    let cfg = LoopConfig {
        sizes: parse_sizes("--sizes", &a.sizes)?,
        cycles: a.cycles.max(1),
        hybrids: parse_hybrids(&a.hybrids)?,
        hnsw: HnswParams {
            max_connections: parse_connectivity(a.connectivity)?,
            ..HnswParams::default()
        },
        nai_storage: parse_storage(&a.nai_storage)?,
        check_nearest: a.check_nearest,
        seed: a.common.seed,
    };
    let (rec, model) = record(&a.common)?;
    let quiet = a.common.quiet;
    let rows = run_loop(&cfg, &rec, &model, &mut |n| {
        if !quiet {
            eprintln!("loop at |A| = {n} …");
        }
    })?;
    write_loop(&dir, &rows, rec.seconds_per_cycle)?;
    println!("{}", loop_markdown(&rows, rec.seconds_per_cycle));
    println!("written to {}", dir.display());
    Ok(())
}

/// Write the loop benchmark's files.
pub fn write_loop(dir: &Path, rows: &[LoopRow], world_s: f64) -> Result<(), EvalError> {
    write_json(&dir.join("loop.json"), &rows)?;
    write_csv(&dir.join("loop.csv"), rows)?;
    let cycles: Vec<&CycleTime> = rows.iter().flat_map(|r| &r.cycles).collect();
    write_csv(&dir.join("loop-cycles.csv"), &cycles)?;
    write_text(&dir.join("summary.md"), &loop_markdown(rows, world_s))?;
    let series = ["serial", "hybrid", "hybrid-smatch"]
        .iter()
        .filter(|k| rows.iter().any(|r| r.agent == **k))
        .map(|k| Series {
            label: format!("{k} agent, p50"),
            points: rows
                .iter()
                .filter(|r| r.agent == *k)
                .map(|r| (r.size as f64, r.p50_ms))
                .collect(),
            dashed: false,
        })
        .collect();
    draw(
        &dir.join("loop.png"),
        &LogPlot {
            title: "full logic-loop cycle against |A|",
            x_label: "|A| (associations)",
            y_label: "cycle time (ms)",
            series,
            hlines: vec![
                ("paper's 100 ms budget".into(), BUDGET_MS),
                ("target: hybrid < 10 ms at 10^7".into(), 10.0),
            ],
            marks: vec![("paper: 8 ms at 10^4".into(), 1e4, PAPER_MS_AT_1E4)],
            log_x: true,
        },
        crate::plots::fonts_available(),
    )
}

/// The loop table as markdown.
pub fn loop_markdown(rows: &[LoopRow], world_s: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Logic-loop cycle against |A|\n\nMachine: {}. The world's physics and sensors (not in these figures) cost {:.0} µs per cycle in the recording run.\n",
        cpu_description(),
        world_s * 1e6
    );
    let _ = writeln!(
        s,
        "| \\|A\\| | agent | planes | p50 ms | p99 ms | cycles/s | drives / gut feel / emotion+Linking / retrieval / learning ms | warm-up s | agreement with serial | cycles threading | NAI per cycle: queries / searches / fallbacks | RSS MB |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let st: Vec<String> = r.stages_ms.iter().map(|v| format!("{v:.3}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.4} | {:.3} | {:.2} / {:.2} / {:.3} | {:.0} |",
            r.size,
            r.agent,
            r.planes,
            fmt(Some(r.p50_ms)),
            fmt(Some(r.p99_ms)),
            fmt(Some(r.cycles_per_s)),
            st.join(" / "),
            fmt(Some(r.warmup_s)),
            r.agreement,
            r.threading_share,
            r.nai_per_cycle[0],
            r.nai_per_cycle[1],
            r.nai_per_cycle[2],
            r.rss_mb
        );
    }
    let _ = writeln!(
        s,
        "\nThe tail by stage: p99 ms of drives / gut feel / emotion+Linking / retrieval / learning, and the NAI's store-or-update lookups per cycle (`nearest` calls / their index searches / best match found at the widening limit, uncertified / exact-scan answers).\n\n| \\|A\\| | agent | stage p99 ms | nearest per cycle: calls / searches / settled at the limit / exact scans |\n|---|---|---|---|"
    );
    for r in rows {
        let st: Vec<String> = r.stages_p99_ms.iter().map(|v| format!("{v:.3}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} / {:.2} / {:.3} / {:.3} |",
            r.size,
            r.agent,
            st.join(" / "),
            r.nearest_per_cycle[0],
            r.nearest_per_cycle[1],
            r.nearest_per_cycle[2],
            r.nearest_per_cycle[3]
        );
    }
    let checked: Vec<&LoopRow> = rows.iter().filter(|r| r.nearest_checked[0] > 0).collect();
    if !checked.is_empty() {
        let _ = writeln!(
            s,
            "\nThe NAI's store-or-update answers checked against the exact scan (`--check-nearest`; the scan ran inside the timed cycles, so this run's timings are not the agent's).\n\n| \\|A\\| | agent | lookups checked | the same association |\n|---|---|---|---|"
        );
        for r in checked {
            let [n, same] = r.nearest_checked;
            let _ = writeln!(
                s,
                "| {} | {} | {n} | {same} ({:.4}) |",
                r.size,
                r.agent,
                same as f64 / n as f64
            );
        }
    }
    s
}

/// `xmmm scale`.
pub fn scale(a: ScaleArgs) -> Result<(), EvalError> {
    let dir = out_dir(&a.common, "scale")?;
    let cfg = ScaleConfig {
        stages: parse_sizes("--stages", &a.stages)?,
        cycles: a.cycles.max(1),
        hybrids: parse_hybrids(&a.hybrids)?,
        seed: a.common.seed,
        progress: !a.common.quiet,
        ..ScaleConfig::default()
    };
    let (rec, model) = record(&a.common)?;
    let (rows, fits) = run_scale(&cfg, &rec.resolved, &model)?;
    write_scale(&dir, &rows, &fits)?;
    println!("{}", scale_markdown(&rows, &fits));
    println!("written to {}", dir.display());
    Ok(())
}

/// Write the scale run's files.
pub fn write_scale(dir: &Path, rows: &[ScaleRow], fits: &[Fit]) -> Result<(), EvalError> {
    write_json(&dir.join("scale.json"), &(rows, fits))?;
    write_csv(&dir.join("scale.csv"), rows)?;
    write_text(&dir.join("summary.md"), &scale_markdown(rows, fits))?;
    let series = ["serial", "hybrid", "hybrid-smatch"]
        .iter()
        .filter(|k| rows.iter().any(|r| r.agent == **k))
        .map(|k| Series {
            label: format!("{k} agent, p50 step"),
            points: rows
                .iter()
                .filter(|r| r.agent == *k)
                .map(|r| (r.associations as f64, r.cycle_p50_ms))
                .collect(),
            dashed: false,
        })
        .collect();
    draw(
        &dir.join("scale.png"),
        &LogPlot {
            title: "one agent growing in the simulator: cycle time against |A|",
            x_label: "|A| (associations)",
            y_label: "agent step (ms)",
            series,
            hlines: vec![("paper's 100 ms budget".into(), BUDGET_MS)],
            marks: vec![("paper: 8 ms at 10^4".into(), 1e4, PAPER_MS_AT_1E4)],
            log_x: true,
        },
        crate::plots::fonts_available(),
    )
}

/// The scale run as markdown.
pub fn scale_markdown(rows: &[ScaleRow], fits: &[Fit]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## One agent growing (`xmmm scale`)\n\n| agent | \\|A\\| | step p50 ms | loop p50 ms | RSS MB | growth absorbed /s | stored by the agent | simulated s |\n|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.0} | {} | {} | {:.0} |",
            r.agent,
            r.associations,
            fmt(Some(r.cycle_p50_ms)),
            fmt(Some(r.loop_p50_ms)),
            r.rss_mb,
            fmt(Some(r.grow_per_s)),
            r.stored_new,
            r.simulated_s
        );
    }
    let _ = writeln!(
        s,
        "\n| agent | fitted exponent of step time (|A| ≥ 10⁴) | |A| log |A| over the same range | log |A| |\n|---|---|---|---|"
    );
    for f in fits {
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.3} | {:.3} |",
            f.agent, f.exponent, f.n_log_n, f.log_n
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{parse_ann_libs, parse_sizes};

    #[test]
    fn ann_libs_parse_and_an_unknown_one_is_named() {
        assert_eq!(parse_ann_libs(None).unwrap(), Vec::<String>::new());
        assert_eq!(
            parse_ann_libs(Some("graph, usearch-f32")).unwrap(),
            vec!["graph".to_string(), "usearch-f32".to_string()]
        );
        let e = parse_ann_libs(Some("graph,faiss")).unwrap_err().to_string();
        assert!(
            e.contains("--ann-libs") && e.contains("\"faiss\"") && e.contains("hnsw_rs"),
            "{e}"
        );
    }

    #[test]
    fn sizes_parse_and_bad_ones_name_their_flag() {
        assert_eq!(
            parse_sizes("--sizes", "1e3, 10000,2.5e5").unwrap(),
            vec![1000, 10_000, 250_000]
        );
        let e = parse_sizes("--ann-max", "0").unwrap_err().to_string();
        assert!(e.contains("--ann-max") && e.contains("\"0\""), "{e}");
        assert!(parse_sizes("--stages", "1e3,x").is_err());
    }
}
