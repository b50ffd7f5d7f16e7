//! The `xmmm` command-line program: `xmmm run`, `xmmm replay`, `xmmm inspect`, `xmmm params`.
//!
//! Exit codes: 0 success; 1 a failure while running or writing; 2 bad input (scenario,
//! parameters, layout, arguments); 3 the output directory exists and is not empty.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use xmmm_core::Params;
use xmmm_evals::error::EvalError;
use xmmm_evals::output::{RunOptions, default_out_dir, execute};
use xmmm_evals::scenario::{DEFAULT_SCENARIO_NAME, Scenario};

#[derive(Parser)]
#[command(
    name = "xmmm",
    version,
    about = "Run, replay and inspect XMMM agents in simulated worlds"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write a run directory (resolved scenario, trace, summary, plots).
    Run {
        /// Scenario TOML (default: the embedded default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Override the scenario's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override the scenario's cycle count.
        #[arg(long)]
        cycles: Option<u64>,
        /// Output directory (default: runs/<name>-seed<seed>-<time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite an existing non-empty output directory.
        #[arg(long)]
        force: bool,
        /// No progress bar and no closing report.
        #[arg(long)]
        quiet: bool,
        /// Pace the loop to the configured cycle rate (wall time = simulated time).
        #[arg(long)]
        realtime: bool,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
        /// Save the agent to this checkpoint file at the end of the run.
        #[arg(long, value_name = "PATH")]
        save_agent: Option<PathBuf>,
        /// Also save the checkpoint every N cycles (needs --save-agent).
        #[arg(long, value_name = "N", requires = "save_agent")]
        save_every: Option<u64>,
        /// Continue the agent saved in this checkpoint, in the scenario's (freshly reset) world.
        #[arg(long, value_name = "PATH")]
        load_agent: Option<PathBuf>,
        /// Seed the agent from this seed file (written by `xmmm seed`) before the first cycle.
        #[arg(long, value_name = "SEEDS.jsonl")]
        seeds: Option<PathBuf>,
        /// Set a model parameter over the scenario's `[params]` (repeatable; `xmmm params`
        /// lists the keys).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        settings: Vec<xmmm_core::ParamSetting>,
    },
    /// Ground foundation-model triples into a seed file (S4 Plane 4, FMSI).
    Seed(xmmm_evals::seed::SeedArgs),
    /// Print what an agent checkpoint holds: associations by prime drive and origin, the IF
    /// distribution and the strongest associations.
    Inspect {
        /// The checkpoint file.
        path: PathBuf,
    },
    /// Print a readable per-cycle account of a run from its trace.
    Replay {
        /// The run directory.
        dir: PathBuf,
        /// First simulated second to show.
        #[arg(long)]
        from: Option<f64>,
        /// Last simulated second to show.
        #[arg(long)]
        to: Option<f64>,
    },
    /// Print every model parameter with its default, range and source in the paper.
    Params,
    /// Evaluations: the four-way generalisation eval (docs/generalisation.md).
    Eval {
        /// Which eval.
        #[command(subcommand)]
        which: xmmm_evals::generalisation::cli::EvalCommand,
    },
    /// Run one of the paper's experiments over seeds, with statistics (`--list` lists them).
    Experiment(xmmm_evals::experiments::cli::ExperimentArgs),
    /// Benchmarks: retrieval arms and the logic loop against |A| (docs/benchmarks.md).
    Bench {
        /// Which benchmark.
        #[command(subcommand)]
        which: xmmm_evals::bench::cli::BenchCommand,
    },
    /// One agent growing to many associations in the simulator: memory, cycle time, growth exponent.
    Scale(xmmm_evals::bench::cli::ScaleArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            match e.downcast_ref::<EvalError>() {
                Some(EvalError::OutDirExists { .. }) => ExitCode::from(3),
                Some(err) if err.is_input() => ExitCode::from(2),
                _ => ExitCode::from(1),
            }
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            scenario,
            seed,
            cycles,
            out,
            force,
            quiet,
            realtime,
            no_plots,
            save_agent,
            save_every,
            load_agent,
            seeds,
            settings,
        } => {
            let options = RunOptions {
                out: out.unwrap_or_default(),
                force,
                realtime,
                no_plots,
                load_agent,
                save_agent,
                save_every,
                seeds,
            };
            run(scenario, seed, cycles, &settings, options, quiet)
        }
        Command::Inspect { path } => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            xmmm_evals::checkpoint::inspect(&path, &mut lock).map_err(EvalError::from)?;
            Ok(())
        }
        Command::Replay { dir, from, to } => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            xmmm_evals::replay::replay(&dir, from, to, &mut lock)
                .with_context(|| format!("replaying {}", dir.display()))?;
            Ok(())
        }
        Command::Seed(args) => Ok(xmmm_evals::seed::cli(&args)?),
        Command::Params => {
            print_params();
            Ok(())
        }
        Command::Eval { which } => Ok(xmmm_evals::generalisation::cli::eval(which)?),
        Command::Experiment(args) => Ok(xmmm_evals::experiments::cli::run(&args, &mut std::io::stdout().lock())?),
        Command::Bench { which } => Ok(xmmm_evals::bench::cli::bench(which)?),
        Command::Scale(args) => Ok(xmmm_evals::bench::cli::scale(args)?),
    }
}

fn run(
    scenario: Option<PathBuf>,
    seed: Option<u64>,
    cycles: Option<u64>,
    settings: &[xmmm_core::ParamSetting],
    mut options: RunOptions,
    quiet: bool,
) -> Result<()> {
    let (mut s, source) = match &scenario {
        Some(p) => (Scenario::from_file(p)?, p.display().to_string()),
        None => (Scenario::default_scenario()?, DEFAULT_SCENARIO_NAME.to_string()),
    };
    if let Some(seed) = seed {
        s.seed = seed;
    }
    s.params = s.params.with_settings(settings).map_err(EvalError::Setting)?;
    if let Some(c) = cycles {
        anyhow::ensure!(
            c > 0,
            EvalError::Scenario {
                file: "--cycles".into(),
                line: 0,
                message: "must be at least 1".into()
            }
        );
        s.cycles = c;
    }
    let resolved = s.resolve(&source)?;
    if options.out.as_os_str().is_empty() {
        options.out = default_out_dir(&s.name, s.seed);
    }
    anyhow::ensure!(
        options.save_every != Some(0),
        EvalError::Scenario {
            file: "--save-every".into(),
            line: 0,
            message: "must be at least 1".into()
        }
    );
    let total = s.cycles;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30.cyan/blue} {pos}/{len} cycles {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let names = resolved.drive_names();
    let started = Instant::now();
    let every = (total / 500).max(50);
    // A loaded agent's cycle count continues from the checkpoint; the bar counts this run.
    let mut first: Option<u64> = None;
    let mut hook = |view: &xmmm_evals::CycleView<'_>, m: &xmmm_evals::Metrics| -> Result<(), EvalError> {
        let r = view.record;
        let done = r.cycle - *first.get_or_insert(r.cycle);
        if done.is_multiple_of(every) || done + 1 == total {
            let wall = started.elapsed().as_secs_f64().max(1e-9);
            let sat: u64 = m.satiation_counts().iter().sum();
            bar.set_position(done + 1);
            bar.set_message(format!(
                "| sim {:.0} s | {:.0} cycles/s | PD {} | satiation events {} | trials {} | |A| {}",
                r.time_s,
                (done + 1) as f64 / wall,
                names.get(r.prime_drive).map_or("?", |n| n.as_str()),
                sat,
                m.trials().len(),
                r.associations
            ));
        }
        Ok(())
    };
    let outcome = execute(&resolved, &options, &mut hook).context("running the scenario")?;
    bar.finish_and_clear();
    if !quiet {
        let sm = &outcome.summary;
        let mut stdout = std::io::stdout().lock();
        let sat: Vec<String> = sm
            .satiation_events
            .iter()
            .filter(|(_, n)| **n > 0)
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        writeln!(stdout, "run written to {}", outcome.dir.display())?;
        writeln!(
            stdout,
            "{} cycles = {:.0} simulated s in {:.2} s wall: {:.0} cycles/s; |A| = {}",
            sm.cycles, sm.simulated_seconds, sm.wall_seconds, sm.cycles_per_second, sm.associations
        )?;
        writeln!(
            stdout,
            "satiation events: {}",
            if sat.is_empty() { "none".into() } else { sat.join(", ") }
        )?;
        let ttr: Vec<String> = sm.trials.iter().map(|t| format!("{:.0}", t.seconds)).collect();
        writeln!(
            stdout,
            "{} trials: {} (time-to-reward, s); tutor cycles {}",
            sm.trial_drive,
            ttr.join(" "),
            sm.tutor_cycles
        )?;
        if !outcome.plot_text {
            writeln!(stdout, "note: no font found; plots were drawn without text")?;
        }
    }
    Ok(())
}

fn print_params() {
    let rows = Params::table();
    let w = rows.iter().map(|r| r.key.len()).max().unwrap_or(10);
    println!("{:w$}  {:>10}  {:>21}  source", "key", "default", "range");
    for r in rows {
        println!(
            "{:w$}  {:>10}  {:>21}  {}",
            r.key,
            fmt_num(r.default),
            format!("[{}, {}]", fmt_num(r.min), fmt_num(r.max)),
            r.source_ref
        );
        println!("{:w$}  {}", "", r.doc.trim());
    }
    // The choices and switches, as a parameter file writes them (unset options show as unset).
    let numeric: Vec<&str> = Params::table().iter().map(|r| r.key).collect();
    let table = toml::Table::try_from(Params::default()).expect("Params serialise to a TOML table");
    let choices: Vec<String> = xmmm_core::ParamSetting::keys()
        .into_iter()
        .filter(|k| !numeric.contains(&k.as_str()))
        .map(|k| match table.get(&k) {
            Some(v) => format!("{k} = {v}"),
            None => format!("{k} unset"),
        })
        .collect();
    println!();
    println!("choices (not numeric):");
    println!("  {}", choices.join(", "));
}

fn fmt_num(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}
