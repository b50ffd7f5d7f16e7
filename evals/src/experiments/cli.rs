//! `xmmm experiment NAME [--seeds N] [--out DIR] [--quick] [--set KEY=VALUE …]` and
//! `xmmm experiment --list`: the arguments and the job, so that `main.rs` only adds one
//! subcommand variant.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::{Config, Size, find, registry, render};
use crate::error::EvalError;

/// Arguments of `xmmm experiment`.
#[derive(Args, Debug, Clone)]
pub struct ExperimentArgs {
    /// The experiment to run (see --list).
    #[arg(required_unless_present = "list")]
    pub name: Option<String>,
    /// List the experiments (implemented or not) and exit.
    #[arg(long)]
    pub list: bool,
    /// Seeds to run (default: the experiment's, usually 20).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// The first seed (the seeds are FIRST, FIRST+1, …).
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Output directory (default: runs/experiment-NAME-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// The reduced protocol the integration tests use (fewer trials and cycles).
    #[arg(long)]
    pub quick: bool,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Set a model parameter for every agent of the experiment (repeatable; `xmmm params`
    /// lists the keys): the experiment's own manipulation is applied on top.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<xmmm_core::ParamSetting>,
}

fn io(e: std::io::Error) -> EvalError {
    EvalError::Write {
        path: PathBuf::from("<stdout>"),
        source: e,
    }
}

/// Run the subcommand, writing what it reports to `w`.
pub fn run(args: &ExperimentArgs, w: &mut dyn Write) -> Result<(), EvalError> {
    if args.list {
        for e in registry() {
            writeln!(
                w,
                "{:24} {:28} {}{}",
                e.name,
                e.reference,
                if e.implemented() { "" } else { "[not implemented] " },
                e.description
            )
            .map_err(io)?;
        }
        return Ok(());
    }
    let name = args.name.as_deref().unwrap_or_default();
    let info = find(name).ok_or_else(|| EvalError::Scenario {
        file: "xmmm experiment".into(),
        line: 0,
        message: format!("no experiment called {name:?} (see `xmmm experiment --list`)"),
    })?;
    if !info.implemented() {
        return Err(EvalError::Scenario {
            file: "xmmm experiment".into(),
            line: 0,
            message: format!("experiment {name:?} is not implemented yet"),
        });
    }
    let seeds = args.seeds.unwrap_or(info.default_seeds);
    if seeds == 0 {
        return Err(EvalError::Scenario {
            file: "--seeds".into(),
            line: 0,
            message: "must be at least 1".into(),
        });
    }
    let out = args.out.clone().unwrap_or_else(|| {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        PathBuf::from("runs").join(format!("experiment-{name}-{secs}"))
    });
    if !args.force && out.read_dir().is_ok_and(|mut d| d.next().is_some()) {
        return Err(EvalError::OutDirExists { dir: out });
    }
    let mut config = Config::new(seeds, if args.quick { Size::Quick } else { Size::Full });
    config.settings = args.settings.clone();
    config.params()?; // a bad value fails here, before anything is written
    config.first_seed = args.first_seed;
    config.out = Some(out.clone());
    config.plots = !args.no_plots;
    let report = info.execute(&config)?;
    write!(w, "{}", render(&report)).map_err(io)?;
    writeln!(w, "written to {}", out.display()).map_err(io)?;
    Ok(())
}
