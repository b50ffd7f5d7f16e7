//! A run directory and the job that fills it (`xmmm run`).
//!
//! ```text
//! DIR/scenario.toml          the resolved scenario: every parameter, the layout inline
//! DIR/trace.jsonl[.zst]      one JSON object per cycle (see `trace`)
//! DIR/summary.json           satiation events, trials, tutor time, |𝒜|, cycles/s, planes (see `metrics`)
//! DIR/path.png, drives.png, trials.png
//! DIR/loaded_agent.json      only with --load-agent: the checkpoint, its cycle and scenario
//! ```
//!
//! With `RunOptions::save_agent` the agent is also saved as a checkpoint (see `checkpoint`),
//! and with `load_agent` a saved agent continues in the freshly reset world.
//!
//! Every file is written under a temporary name and renamed into place, so an interrupted or
//! failed run leaves no half-written file under a final name. An existing non-empty
//! directory is refused unless `force` is set.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crate::checkpoint;
use crate::error::EvalError;
use crate::metrics::{Metrics, Summary};
use crate::plots::{self, DRIVES_PNG, PATH_PNG, TRIALS_PNG};
use crate::run::{CycleView, Observer, Run};
use crate::scenario::ResolvedScenario;
use crate::trace::{TRACE_PLAIN, TRACE_ZSTD, TraceWriter};

/// File name of the resolved scenario.
pub const SCENARIO_TOML: &str = "scenario.toml";
/// File name of the summary.
pub const SUMMARY_JSON: &str = "summary.json";
/// File name of the note a run continuing a checkpoint writes (which file, which cycle).
pub const LOADED_AGENT_JSON: &str = "loaded_agent.json";
/// Every file a run writes.
pub const RUN_FILES: [&str; 8] = [
    SCENARIO_TOML,
    LOADED_AGENT_JSON,
    TRACE_PLAIN,
    TRACE_ZSTD,
    SUMMARY_JSON,
    PATH_PNG,
    DRIVES_PNG,
    TRIALS_PNG,
];

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// The output directory.
    pub out: PathBuf,
    /// Overwrite an existing non-empty directory.
    pub force: bool,
    /// Pace the loop to `params.cycle_seconds` of wall time per cycle.
    pub realtime: bool,
    /// Skip the PNG plots.
    pub no_plots: bool,
    /// Continue the agent saved in this checkpoint (in the scenario's freshly reset world).
    pub load_agent: Option<PathBuf>,
    /// Save the agent here at the end of the run.
    pub save_agent: Option<PathBuf>,
    /// Also save it every this many cycles (needs `save_agent`).
    pub save_every: Option<u64>,
    /// Seed the agent from this seed file before the first cycle (`xmmm seed`, S4 Plane 4).
    pub seeds: Option<PathBuf>,
}

/// What a finished run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The run directory.
    pub dir: PathBuf,
    /// The summary written to `summary.json`.
    pub summary: Summary,
    /// Whether the plots carry text (a font was found).
    pub plot_text: bool,
}

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), EvalError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|source| EvalError::Write {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        EvalError::Write {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Create `dir`, refusing an existing non-empty one unless `force`; with `force`, the files a
/// previous run left there are removed first.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<(), EvalError> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|source| EvalError::Read {
                file: dir.display().to_string(),
                source,
            })?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(EvalError::OutDirExists { dir: dir.to_path_buf() });
        }
        for f in RUN_FILES {
            let p = dir.join(f);
            if p.is_file() {
                std::fs::remove_file(&p).map_err(|source| EvalError::Write { path: p, source })?;
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|source| EvalError::Write {
        path: dir.to_path_buf(),
        source,
    })
}

/// `runs/<name>-seed<seed>-<UTC date and time>`.
pub fn default_out_dir(name: &str, seed: u64) -> PathBuf {
    let secs = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let stamp = format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    );
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    PathBuf::from("runs").join(format!("{safe}-seed{seed}-{stamp}"))
}

/// The run job's own observers, in order: trace, metrics, pacing.
struct Chain<'a> {
    trace: &'a mut TraceWriter,
    metrics: &'a mut Metrics,
    pace: Option<(Instant, Duration)>,
}

impl Observer for Chain<'_> {
    fn on_cycle(&mut self, view: &CycleView<'_>) -> Result<(), EvalError> {
        self.trace.on_cycle(view)?;
        self.metrics.on_cycle(view)?;
        if let Some((start, dt)) = self.pace {
            let due = start + dt * (view.record.cycle as u32 + 1);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        Ok(())
    }
}

/// Run a resolved scenario into a run directory; `extra` sees every cycle after the trace
/// and the metrics (a progress bar, an experiment's hook), with the metrics so far.
pub fn execute(
    resolved: &ResolvedScenario,
    options: &RunOptions,
    extra: &mut dyn FnMut(&CycleView<'_>, &Metrics) -> Result<(), EvalError>,
) -> Result<RunOutcome, EvalError> {
    let s = &resolved.scenario;
    let mut run = Run::new(resolved)?;
    let mut loaded = None;
    if let Some(path) = &options.load_agent {
        let ck = checkpoint::load(path)?;
        ck.check_percept_spec(run.agent().percept_spec())?;
        loaded = Some(serde_json::json!({
            "checkpoint": path.display().to_string(),
            "scenario": ck.meta.scenario,
            "seed": ck.meta.seed,
            "cycle": ck.meta.cycle,
            "associations": ck.meta.db.len,
            "note": "the agent (its params and body plan too) came from this checkpoint; \
                     the world was reset from this run's scenario and seed",
        }));
        run.replace_agent(ck.into_agent()?)?;
    }
    if let Some(path) = &options.seeds {
        crate::seed::apply_seed_file(run.agent_mut(), path)?;
    }
    prepare_dir(&options.out, options.force)?;
    let dir = options.out.clone();
    write_atomic(&dir.join(SCENARIO_TOML), resolved.to_toml_string()?.as_bytes())?;
    if let Some(note) = loaded {
        let text = serde_json::to_vec_pretty(&note).map_err(|e| EvalError::Write {
            path: dir.join(LOADED_AGENT_JSON),
            source: std::io::Error::other(e),
        })?;
        write_atomic(&dir.join(LOADED_AGENT_JSON), &text)?;
    }
    let names = resolved.drive_names();
    let trial_drive = names.iter().position(|n| *n == s.trials.drive).unwrap_or(0);
    let mut metrics = Metrics::new(names, trial_drive, f64::from(s.params.cycle_seconds), s.cycles);
    let mut trace = TraceWriter::create(&dir, s.trace.compress)?;
    let pace = options
        .realtime
        .then(|| (Instant::now(), Duration::from_secs_f32(s.params.cycle_seconds)));
    for _ in 0..s.cycles {
        let mut chain = Chain {
            trace: &mut trace,
            metrics: &mut metrics,
            pace,
        };
        run.step(&mut chain)?;
        // The caller's hook sees the metrics after this cycle.
        let view = CycleView {
            record: run.agent().record(),
            step: run.last_step(),
            agent: run.agent(),
            world: run.world(),
        };
        extra(&view, &metrics)?;
        if let (Some(path), Some(every)) = (&options.save_agent, options.save_every)
            && every > 0
            && (run.agent().state().cycle).is_multiple_of(every)
        {
            checkpoint::save(path, run.agent(), &s.name, s.seed)?;
        }
    }
    trace.finish()?;
    if let Some(path) = &options.save_agent {
        checkpoint::save(path, run.agent(), &s.name, s.seed)?;
    }
    let mut summary = metrics.summary(&s.name, s.seed);
    summary.planes = run
        .agent()
        .plane_names()
        .iter()
        .map(|&(seam, plane)| (seam.to_string(), plane.unwrap_or("serial").to_string()))
        .collect();
    let json = serde_json::to_vec_pretty(&summary).map_err(|e| EvalError::Write {
        path: dir.join(SUMMARY_JSON),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&dir.join(SUMMARY_JSON), &json)?;
    let plot_text = plots::fonts_available();
    if !options.no_plots {
        plots::plot_path(&dir.join(PATH_PNG), &resolved.layout, &metrics, plot_text)?;
        plots::plot_drives(&dir.join(DRIVES_PNG), &metrics, plot_text)?;
        plots::plot_trials(&dir.join(TRIALS_PNG), metrics.trials(), &s.trials.drive, plot_text)?;
    }
    Ok(RunOutcome {
        dir,
        summary,
        plot_text,
    })
}
