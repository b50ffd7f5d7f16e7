//! The `xmmm eval generalisation` command line: arguments, progress bars, and the closing
//! summary.

use std::path::PathBuf;
use std::sync::Mutex;

use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use super::arms::Arm;
use super::{EvalConfig, Size};
use crate::error::EvalError;

/// `xmmm eval …`.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// The four-way generalisation eval of S4 Step 5 (docs/generalisation.md).
    Generalisation(GeneralisationArgs),
    /// The baselines' sanity check: tabular Q and DQN on the 5×5 door-and-key gridworld.
    Doorkey {
        /// Training steps per seed.
        #[arg(long, default_value_t = 100_000)]
        budget: u64,
        /// Training seeds.
        #[arg(long, default_value_t = 5)]
        seeds: u64,
        /// Evaluation points along the run.
        #[arg(long, default_value_t = 10)]
        points: u64,
    },
}

/// `xmmm eval generalisation` arguments.
#[derive(Debug, Args)]
pub struct GeneralisationArgs {
    /// A TOML file of `EvalConfig` keys patched over the size preset.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (default: runs/generalisation-<size>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Arms, comma-separated letters: a, b (FMSI with placebo and oracle controls), c, d.
    #[arg(long, default_value = "a,b,c,d")]
    pub arms: String,
    /// smoke (minutes) or full (the pre-registered size, with the sealed test set).
    #[arg(long, default_value = "smoke")]
    pub size: String,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// The machine, in words, for the report.
    #[arg(long, default_value = "unspecified machine")]
    pub machine: String,
}

/// Parse `--arms`.
pub fn parse_arms(text: &str) -> Result<Vec<Arm>, EvalError> {
    let mut out = Vec::new();
    for letter in text.split(',').filter(|s| !s.trim().is_empty()) {
        let arms = Arm::for_letter(letter)
            .ok_or_else(|| EvalError::Protocol(format!("--arms: unknown arm {letter:?} (use a, b, c, d)")))?;
        for a in arms {
            if !out.contains(&a) {
                out.push(a);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Parse `--size`.
pub fn parse_size(text: &str) -> Result<Size, EvalError> {
    match text {
        "smoke" => Ok(Size::Smoke),
        "full" => Ok(Size::Full),
        other => Err(EvalError::Protocol(format!("--size: {other:?} is not smoke or full"))),
    }
}

/// Run `xmmm eval …`.
pub fn eval(command: EvalCommand) -> Result<(), EvalError> {
    match command {
        EvalCommand::Generalisation(args) => generalisation(args),
        EvalCommand::Doorkey { budget, seeds, points } => doorkey(budget, seeds, points),
    }
}

fn doorkey(budget: u64, seeds: u64, points: u64) -> Result<(), EvalError> {
    use crate::baselines::dqn::DqnConfig;
    use crate::baselines::gridworld::{Learner, sanity_run};
    use crate::baselines::tabular::QConfig;
    use rayon::prelude::*;
    let learners = [
        ("tabular_q", Learner::Tabular(QConfig::default())),
        ("dqn", Learner::Dqn(DqnConfig::default())),
    ];
    let jobs: Vec<(usize, u64)> = (0..learners.len())
        .flat_map(|l| (0..seeds).map(move |s| (l, s)))
        .collect();
    let runs = jobs
        .par_iter()
        .map(|&(l, s)| sanity_run(learners[l].1, budget, points, 50, s + 1).map(|r| (l, s, r)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| EvalError::Protocol(e.to_string()))?;
    println!("learner,seed,steps,success,steps_to_goal");
    for (l, s, r) in runs {
        for p in r {
            println!(
                "{},{},{},{:.3},{:.2}",
                learners[l].0,
                s + 1,
                p.steps,
                p.success,
                p.steps_to_goal
            );
        }
    }
    Ok(())
}

fn generalisation(args: GeneralisationArgs) -> Result<(), EvalError> {
    let size = parse_size(&args.size)?;
    let config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| EvalError::Read {
                file: path.display().to_string(),
                source,
            })?;
            EvalConfig::from_toml_over(size, &text)?
        }
        None => EvalConfig::preset(size),
    };
    let arms = parse_arms(&args.arms)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("runs/generalisation-{}", args.size)));
    std::fs::create_dir_all(&out).map_err(|source| EvalError::Write {
        path: out.clone(),
        source,
    })?;
    let total = (arms.len() * (config.train_seeds + 1) + 2) as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let bar = Mutex::new(bar);
    let progress = |arm: &str, seed: usize, phase: &str| {
        if let Ok(b) = bar.lock() {
            b.set_message(format!("{arm} · seed {seed} · {phase}"));
            if phase == "done" || phase.starts_with("testing") || arm == "splits" || arm == "references" {
                b.inc(1);
            }
        }
    };
    let results = super::run(&config, &arms, &out, &progress)?;
    if let Ok(b) = bar.lock() {
        b.finish_and_clear();
    }
    let summary = super::report::write_all(&results, &out, &args.machine)?;
    println!("generalisation eval ({:?}) written to {}", config.size, out.display());
    for a in &results.arms {
        for regime in ["frozen", "online"] {
            if let Some(c) = summary.cells.iter().find(|c| {
                c.arm == a.name() && c.regime == regime && c.split == "all_test" && c.metric == "norm_success"
            }) {
                match c.iqm {
                    Some(e) => println!(
                        "  {:<20} {:<6} normalised success IQM {:.2} [{:.2}, {:.2}]",
                        a.name(),
                        regime,
                        e.value,
                        e.lo,
                        e.hi
                    ),
                    None => println!("  {:<20} {:<6} n/a", a.name(), regime),
                }
            }
        }
    }
    for (a, why) in &results.unavailable {
        println!("  {:<20} {why}", a.name());
    }
    Ok(())
}
