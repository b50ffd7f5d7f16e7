//! The paper's experiments as named, seeded, statistically summarised runs
//! (`xmmm experiment NAME [--seeds N] [--out DIR]`, `xmmm experiment --list`).
//!
//! Each experiment in [`registry`] names its source in the paper, runs its protocol over
//! seeds in parallel (rayon), and returns a [`Report`]: one [`MetricSummary`] per metric
//! (mean, IQM, 95% bootstrap CIs over seeds, see [`crate::stats`]), its pass criteria with
//! what was observed and whether each held, and per-seed results. [`write_report`] puts it in
//! the output directory:
//!
//! ```text
//! OUT/
//!   summary.json      the whole report (metrics with their per-seed values, criteria, notes)
//!   summary.csv       metric, unit, n, mean, iqm, mean CI, IQM CI
//!   criteria.csv      criterion, observed, held
//!   seeds/seed-N.json each seed's compact result (trials, events, measures)
//!   *.png             the experiment's plots
//! ```
//!
//! A criterion that the model as implemented does not meet is reported as failing, never
//! loosened (`docs/experiments.md` records what was observed). An experiment the issue lists
//! but this crate does not implement appears in [`registry`] with `run: None` and is listed as
//! "not implemented".

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use xmmm_core::{ParamSetting, Params};

use crate::error::EvalError;
use crate::scenario::Scenario;
use crate::stats::{Bootstrap, MetricSummary};

pub mod bonding;
pub mod cli;
pub mod cycle_rate;
pub mod drive_constraints;
pub mod fear;
pub mod figures;
pub mod focus_clamp;
pub mod generalisation_urgency;
pub mod lesion;
pub mod navigation;
pub mod nta_validation;
pub mod phenomena;
pub mod problem_solving;
pub mod rbp_delay;

/// How large a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Size {
    /// The documented full-size protocol.
    Full,
    /// A reduced protocol (fewer trials and cycles) for tests and quick looks.
    Quick,
}

/// What one invocation asks for.
#[derive(Clone, Debug)]
pub struct Config {
    /// Seeds to run: `first_seed, first_seed + 1, …`.
    pub seeds: usize,
    /// The first seed.
    pub first_seed: u64,
    /// Protocol size.
    pub size: Size,
    /// Output directory (`None`: nothing is written).
    pub out: Option<PathBuf>,
    /// Draw PNG plots (when writing).
    pub plots: bool,
    /// Bootstrap settings for the summaries.
    pub bootstrap: Bootstrap,
    /// Parameter settings (`--set KEY=VALUE`) applied to every agent's base parameters,
    /// before the experiment's own manipulation (so `--set k_tb=3` on `lesion` changes both
    /// arms, and `rbp-delay`'s delays are its own).
    pub settings: Vec<ParamSetting>,
}

impl Config {
    /// A configuration with `seeds` seeds from 1, at `size`, writing nothing.
    pub fn new(seeds: usize, size: Size) -> Self {
        Self {
            seeds,
            first_seed: 1,
            size,
            out: None,
            plots: true,
            bootstrap: Bootstrap::default(),
            settings: Vec::new(),
        }
    }

    /// The default scenario with `seed` and the `--set` settings applied to its parameters:
    /// where every experiment in the simulator starts.
    pub fn scenario(&self, seed: u64) -> Result<Scenario, EvalError> {
        let mut s = Scenario::default_scenario()?;
        s.seed = seed;
        s.params = s.params.with_settings(&self.settings).map_err(EvalError::Setting)?;
        Ok(s)
    }

    /// Simulated seconds per cycle in [`Config::scenario`] (`--set cycle_seconds=…` changes it;
    /// the protocols count cycles, and their figures in seconds use this).
    pub fn cycle_seconds(&self) -> Result<f64, EvalError> {
        Ok(f64::from(self.scenario(self.first_seed)?.params.cycle_seconds))
    }

    /// S0's defaults with the `--set` settings (experiments on a synthetic body).
    pub fn params(&self) -> Result<Params, EvalError> {
        Params::default()
            .with_settings(&self.settings)
            .map_err(EvalError::Setting)
    }

    /// The seeds, in order.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds as u64).map(|i| self.first_seed + i).collect()
    }

    /// Pick the full or the quick value.
    pub fn pick<T>(&self, full: T, quick: T) -> T {
        match self.size {
            Size::Full => full,
            Size::Quick => quick,
        }
    }
}

/// One pass criterion and its verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Criterion {
    /// The criterion, in words (what must hold).
    pub text: String,
    /// What was measured, in words and figures.
    pub observed: String,
    /// Whether it held.
    pub held: bool,
}

impl Criterion {
    /// A criterion with its observation and verdict.
    pub fn new(text: impl Into<String>, observed: impl Into<String>, held: bool) -> Self {
        Self {
            text: text.into(),
            observed: observed.into(),
            held,
        }
    }
}

/// An experiment's result.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The experiment's name.
    pub experiment: String,
    /// Where in the paper it comes from.
    pub reference: String,
    /// Protocol size.
    pub size: Size,
    /// The seeds run.
    pub seeds: Vec<u64>,
    /// Protocol parameters, as JSON.
    pub protocol: serde_json::Value,
    /// The `--set` settings the agents ran with (empty: S0's defaults).
    pub settings: Vec<String>,
    /// One summary per metric.
    pub metrics: Vec<MetricSummary>,
    /// The pass criteria.
    pub criteria: Vec<Criterion>,
    /// Whether every criterion held.
    pub passed: bool,
    /// Free-text notes (choices, caveats).
    pub notes: Vec<String>,
    /// Per-seed results (written to `seeds/`), as JSON.
    #[serde(skip)]
    pub per_seed: Vec<(u64, serde_json::Value)>,
    /// Plots drawn, file names relative to the output directory.
    pub plots: Vec<String>,
}

impl Report {
    /// An empty report for `experiment` (criteria, metrics and seeds added by the caller).
    pub fn new(info: &ExperimentInfo, config: &Config, protocol: serde_json::Value) -> Self {
        Self {
            experiment: info.name.to_string(),
            reference: info.reference.to_string(),
            size: config.size,
            seeds: config.seed_list(),
            protocol,
            settings: config.settings.iter().map(ToString::to_string).collect(),
            metrics: Vec::new(),
            criteria: Vec::new(),
            passed: false,
            notes: Vec::new(),
            per_seed: Vec::new(),
            plots: Vec::new(),
        }
    }

    /// Add a metric summary over `values`.
    pub fn metric(&mut self, name: &str, unit: &str, values: &[f64], bootstrap: &Bootstrap) {
        self.metrics.push(MetricSummary::new(name, unit, values, bootstrap));
    }

    /// The summary of metric `name`, if present.
    pub fn get(&self, name: &str) -> Option<&MetricSummary> {
        self.metrics.iter().find(|m| m.name == name)
    }

    /// Keep each seed's result (written to `seeds/seed-N.json`).
    pub fn set_per_seed<T: Serialize>(&mut self, results: &[(u64, T)]) {
        self.per_seed = results
            .iter()
            .map(|(s, r)| (*s, serde_json::to_value(r).unwrap_or_default()))
            .collect();
    }

    /// Add a criterion.
    pub fn criterion(&mut self, text: impl Into<String>, observed: impl Into<String>, held: bool) {
        self.criteria.push(Criterion::new(text, observed, held));
    }

    /// Set `passed` from the criteria (false when there are none).
    pub fn finish(&mut self) {
        self.passed = !self.criteria.is_empty() && self.criteria.iter().all(|c| c.held);
    }

    /// The verdict of the criterion whose text starts with `prefix`.
    pub fn held(&self, prefix: &str) -> Option<bool> {
        self.criteria
            .iter()
            .find(|c| c.text.starts_with(prefix))
            .map(|c| c.held)
    }
}

/// An interval as `estimate [low, high]`, or `undefined`.
pub fn fmt_ci(i: &Option<crate::stats::Interval>) -> String {
    match i {
        Some(i) => format!("{:.3} [{:.3}, {:.3}]", i.estimate, i.low, i.high),
        None => "undefined".into(),
    }
}

/// The unit normal of a box object's long side (its local y axis) that points toward the
/// arena's centre.
pub fn inward_normal(o: &xmmm_sim::ObjectSpec) -> (f32, f32) {
    let a = o.angle_deg.to_radians();
    let n = (-a.sin(), a.cos());
    if n.0 * -o.x + n.1 * -o.y < 0.0 { (-n.0, -n.1) } else { n }
}

/// The pose `d` metres from object `o`'s centre along its [`inward_normal`], facing the object
/// (x, y, heading in radians).
pub fn facing_pose(o: &xmmm_sim::ObjectSpec, d: f32) -> (f32, f32, f32) {
    let n = inward_normal(o);
    (o.x + n.0 * d, o.y + n.1 * d, (-n.1).atan2(-n.0))
}

/// An experiment's run function.
pub type RunFn = fn(&ExperimentInfo, &Config) -> Result<Report, EvalError>;

/// One entry of the registry.
#[derive(Clone, Copy, Debug)]
pub struct ExperimentInfo {
    /// The name on the command line.
    pub name: &'static str,
    /// Where in the paper.
    pub reference: &'static str,
    /// What it shows, in one line.
    pub description: &'static str,
    /// Seeds when `--seeds` is not given.
    pub default_seeds: usize,
    /// The run function; `None` for an experiment that is not implemented.
    pub run: Option<RunFn>,
}

impl ExperimentInfo {
    /// Whether the experiment can be run.
    pub fn implemented(&self) -> bool {
        self.run.is_some()
    }

    /// Run it (an error for one that is not implemented).
    pub fn execute(&self, config: &Config) -> Result<Report, EvalError> {
        let run = self
            .run
            .ok_or_else(|| EvalError::Protocol(format!("experiment {:?} is not implemented", self.name)))?;
        if let Some(out) = &config.out {
            std::fs::create_dir_all(out).map_err(|source| EvalError::Write {
                path: out.clone(),
                source,
            })?;
        }
        let mut report = run(self, config)?;
        report.finish();
        if let Some(out) = &config.out {
            report.plots = figures::list_pngs(out);
            write_report(&report, out)?;
        }
        Ok(report)
    }
}

/// Every experiment of issue #4, in its order; those not implemented have `run: None`.
pub fn registry() -> Vec<ExperimentInfo> {
    const N: usize = 20;
    vec![
        ExperimentInfo {
            name: "navigation",
            reference: "S1 §5.1, §6.1 (Fig. 2–3)",
            description: "empty database, tutor-assisted trials to food from matched starts: time-to-reward, path length and tutor time trends; IF over the arena",
            default_seeds: N,
            run: Some(navigation::run),
        },
        ExperimentInfo {
            name: "problem-solving",
            reference: "S1 §5.2",
            description: "trained on one rewarding button of four, the reward moves without cues: search cycles to the new button, against a naive agent",
            default_seeds: N,
            run: Some(problem_solving::run),
        },
        ExperimentInfo {
            name: "nta-validation",
            reference: "S4 Step 3",
            description: "serial threading against the NTA (K = 100, m = 10) from one trained state: task completion on navigation and problem solving, threading latency at the same |A|",
            default_seeds: N,
            run: Some(nta_validation::run),
        },
        ExperimentInfo {
            name: "fear",
            reference: "S1 §5.3, §6.3",
            description: "acquired fear of the pain band (AS on sight, avoidance); phobia seeding; phobia versus acquired fear over safe encounters",
            default_seeds: N,
            run: Some(fear::run),
        },
        ExperimentInfo {
            name: "drive-constraints",
            reference: "S2 §1.1",
            description: "approach–retreat oscillations at food with and without the gustatory delay; thirst→hunger inhibition under combined deprivation",
            default_seeds: N,
            run: Some(drive_constraints::run),
        },
        ExperimentInfo {
            name: "rbp-delay",
            reference: "Methods B; S0 Eq. 17–18",
            description: "reinforcement of a cue against cue-to-satiation delay: RBP's step against TD's smooth exponential",
            default_seeds: N,
            run: Some(rbp_delay::run),
        },
        ExperimentInfo {
            name: "cycle-rate",
            reference: "S2 §3.1 prediction 1; S0 M1",
            description: "serial cycle time against association count, fitted and compared with |A| log |A|",
            default_seeds: 5,
            run: Some(cycle_rate::run),
        },
        ExperimentInfo {
            name: "focus-clamp",
            reference: "S1 §6.4; S0 Eq. 35",
            description: "Focus clamped 0.0–1.0 on one trained agent: goal-directed performance against Focus",
            default_seeds: N,
            run: Some(focus_clamp::run),
        },
        ExperimentInfo {
            name: "lesion",
            reference: "S1 §5.5",
            description: "one trained database, threading on and off: familiar starts intact, changed starts need threading, distress reflex",
            default_seeds: N,
            run: Some(lesion::run),
        },
        ExperimentInfo {
            name: "bonding-dominant",
            reference: "S1 §5.4 Test Case 1",
            description: "innate search: proximity; pain sub-test; existential conflict with hunger; compound reward",
            default_seeds: N,
            run: Some(bonding::run_dominant),
        },
        ExperimentInfo {
            name: "bonding-naturalistic",
            reference: "S1 §5.4 Test Case 2, §6.2",
            description: "secure-base exploration trend; fear-conditioned inhibition; compound reward; swapped-panel cohorts",
            default_seeds: N,
            run: Some(bonding::run_naturalistic),
        },
        ExperimentInfo {
            name: "generalisation-urgency",
            reference: "S3 §1.1; Eq. S3.1",
            description: "food moved to a new place after training: P(successful generalisation) against |DE_PD| at the encounter",
            default_seeds: N,
            run: Some(generalisation_urgency::run),
        },
        ExperimentInfo {
            name: "gut-feel",
            reference: "S3 Intuition and Gut Feel; S3.3",
            description: "after food and pain experience, the sign of GF on the first cycle a stimulus is in view, drive context and naive agent as controls",
            default_seeds: N,
            run: Some(phenomena::gut_feel::run),
        },
        ExperimentInfo {
            name: "daydreaming",
            reference: "S0 Eq. 27, 35; S1 §5.4; S3",
            description: "undirected threading with recalled associations in the ECB after satiation against deprivation; IF-weighted, wandering recall",
            default_seeds: N,
            run: Some(phenomena::daydreaming::run),
        },
        ExperimentInfo {
            name: "sleep-dreaming",
            reference: "S3 Sleep Dreaming; S0 Eq. 27, 35",
            description: "asleep: motor output suppressed while undirected and directed threading, recall and RBP continue",
            default_seeds: N,
            run: Some(phenomena::sleep_dreaming::run),
        },
        ExperimentInfo {
            name: "entertainment",
            reference: "S3 Entertainment and Voluntary Deprivation; S3.4",
            description: "at homeostasis, self-generated deprivation, seeking of a safely-terminating stressor and SE per cycle: trained against naive",
            default_seeds: N,
            run: Some(phenomena::entertainment::run),
        },
        ExperimentInfo {
            name: "psychopathology",
            reference: "S3 Psychopathology; S2 Psychopathology as Parameter Derangement",
            description: "depression (κ+ reduced), anxiety (strong recall coupling, more pain), addiction (saturating BSOR) against control: each arm's predicted signature",
            default_seeds: N,
            run: Some(phenomena::psychopathology::run),
        },
    ]
}

/// The registry entry called `name`.
pub fn find(name: &str) -> Option<ExperimentInfo> {
    registry().into_iter().find(|e| e.name == name)
}

/// Run `f` for every seed of `config` in parallel (rayon), in seed order.
pub fn over_seeds<T: Send>(
    config: &Config,
    f: impl Fn(u64) -> Result<T, EvalError> + Sync,
) -> Result<Vec<(u64, T)>, EvalError> {
    config
        .seed_list()
        .into_par_iter()
        .map(|s| f(s).map(|t| (s, t)))
        .collect()
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), EvalError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| EvalError::Observer(e.to_string()))?;
    write_text(path, &text)
}

fn write_text(path: &Path, text: &str) -> Result<(), EvalError> {
    std::fs::write(path, text).map_err(|source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        String::new()
    }
}

/// The summary table as CSV.
pub fn summary_csv(report: &Report) -> String {
    let mut s = String::from("metric,unit,n,mean,iqm,mean_ci95_low,mean_ci95_high,iqm_ci95_low,iqm_ci95_high\n");
    for m in &report.metrics {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            csv_field(&m.name),
            csv_field(&m.unit),
            m.n,
            num(m.mean),
            num(m.iqm),
            num(m.mean_ci_low),
            num(m.mean_ci_high),
            num(m.iqm_ci_low),
            num(m.iqm_ci_high)
        ));
    }
    s
}

/// The criteria as CSV.
pub fn criteria_csv(report: &Report) -> String {
    let mut s = String::from("criterion,observed,held\n");
    for c in &report.criteria {
        s.push_str(&format!(
            "{},{},{}\n",
            csv_field(&c.text),
            csv_field(&c.observed),
            c.held
        ));
    }
    s
}

/// Write `summary.json`, `summary.csv`, `criteria.csv` and `seeds/seed-N.json` under `out`
/// (created if needed).
pub fn write_report(report: &Report, out: &Path) -> Result<(), EvalError> {
    let seeds = out.join("seeds");
    std::fs::create_dir_all(&seeds).map_err(|source| EvalError::Write {
        path: seeds.clone(),
        source,
    })?;
    write_json(&out.join("summary.json"), report)?;
    write_text(&out.join("summary.csv"), &summary_csv(report))?;
    write_text(&out.join("criteria.csv"), &criteria_csv(report))?;
    for (seed, v) in &report.per_seed {
        write_json(&seeds.join(format!("seed-{seed}.json")), v)?;
    }
    Ok(())
}

/// A readable account of a report: the table and the criteria (what the CLI prints).
pub fn render(report: &Report) -> String {
    let mut s = format!(
        "{} ({}), {:?} size, {} seeds\n\n",
        report.experiment,
        report.reference,
        report.size,
        report.seeds.len()
    );
    if !report.settings.is_empty() {
        s.push_str(&format!("parameters set: {}\n\n", report.settings.join(", ")));
    }
    let w = report.metrics.iter().map(|m| m.name.len()).max().unwrap_or(6).max(6);
    s.push_str(&format!(
        "{:w$}  {:>4}  {:>10}  {:>10}  {:>23}\n",
        "metric", "n", "mean", "IQM", "95% CI of the mean"
    ));
    for m in &report.metrics {
        s.push_str(&format!(
            "{:w$}  {:>4}  {:>10.4}  {:>10.4}  [{:>10.4}, {:>10.4}]  {}\n",
            m.name, m.n, m.mean, m.iqm, m.mean_ci_low, m.mean_ci_high, m.unit
        ));
    }
    s.push('\n');
    for c in &report.criteria {
        s.push_str(&format!(
            "[{}] {}\n       observed: {}\n",
            if c.held { "PASS" } else { "FAIL" },
            c.text,
            c.observed
        ));
    }
    for n in &report.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s.push_str(&format!(
        "\n{}: {}\n",
        report.experiment,
        if report.passed { "PASS" } else { "FAIL" }
    ));
    s
}
