//! `lesion` — the threading dissociation of S1 §5.5 ("Animal versus Human Brain").
//!
//! Per seed: one agent is trained from an empty database on the controlled navigation
//! protocol of [`crate::navigation`] (matched starts, tutor after its delay). Its trained
//! state is then copied into two agents that differ in one parameter, `threading_enabled`
//! (S1 §5.5: "the threading mechanism of the Linking Algorithm was programmatically disabled
//! … while all other components … remained fully active"), and each is tested in a fresh copy
//! of the same world with the tutor off, learning on, in two conditions:
//!
//! - **familiar**: the training start poses ("a previously trained sensory context at high
//!   fidelity");
//! - **changed**: start poses never used in training, so the agent sees the arena and the
//!   food from places and bearings it did not learn ("partially familiar but not directly
//!   learned").
//!
//! S1 §5.5's claims become the criteria: in the familiar condition the lesioned agent does as
//! well as the intact one (the 95% CI of the per-seed success difference, intact − lesioned,
//! contains 0); in the changed condition the intact agent does better (that CI lies above
//! 0); and the lesioned agent, blocked where directed threading was needed, falls back to the
//! hunger distress reflex (distress-reflex cycles, lesioned − intact, CI above 0).

use serde::Serialize;
use xmmm_core::agent::Planes;
use xmmm_core::motion::ActionSource;
use xmmm_core::{Agent, Params};

use super::figures::{self, Axes};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::navigation::{NavTrial, Protocol, navigation_trials, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::stats;

/// Start poses never used in training (x, y, heading): free floor in the default layout,
/// facing north, west and south.
pub const CHANGED_STARTS: [(f32, f32, f32); 3] = [
    (0.0, 0.1, std::f32::consts::FRAC_PI_2),
    (-0.05, -0.3, std::f32::consts::PI),
    (0.15, 0.25, -std::f32::consts::FRAC_PI_2),
];

/// The protocol.
#[derive(Clone, Debug, Serialize)]
pub struct LesionProtocol {
    /// Training (intact agent, tutor after its delay).
    pub training: Protocol,
    /// Test trials per condition and arm (starts used in turn; tutor never enabled).
    pub test_trials: usize,
    /// The changed condition's start poses.
    pub changed_starts: Vec<(f32, f32, f32)>,
}

impl LesionProtocol {
    /// The protocol at the configuration's size.
    pub fn for_config(config: &Config) -> Self {
        Self {
            training: Protocol {
                trials: config.pick(15, 6),
                ..Protocol::default()
            },
            test_trials: config.pick(6, 3),
            changed_starts: CHANGED_STARTS.to_vec(),
        }
    }
}

/// One arm's test in one condition.
#[derive(Clone, Debug, Serialize)]
pub struct ArmTest {
    /// The trials.
    pub trials: Vec<NavTrial>,
    /// Cycles in which the hunger distress reflex acted.
    pub distress_cycles: u64,
    /// Cycles in which directed threading was needed but disabled.
    pub blocked_cycles: u64,
}

impl ArmTest {
    /// Fraction of trials that reached food.
    pub fn success(&self) -> f64 {
        self.trials.iter().filter(|t| t.success).count() as f64 / self.trials.len().max(1) as f64
    }

    /// Mean time-to-reward in simulated seconds at `cycle_seconds` per cycle (the limit for a
    /// failed trial).
    pub fn time_to_reward(&self, cycle_seconds: f64) -> f64 {
        self.trials.iter().map(|t| t.cycles as f64 * cycle_seconds).sum::<f64>() / self.trials.len().max(1) as f64
    }
}

/// Train an intact agent on `training` in the default scenario with `seed`: the resolved
/// scenario, the training trials and the run holding the trained agent.
pub(super) fn train(
    config: &Config,
    seed: u64,
    training: &Protocol,
) -> Result<(crate::scenario::ResolvedScenario, Vec<NavTrial>, Run), EvalError> {
    let resolved = config.scenario(seed)?.resolve("default")?;
    let mut run = Run::new(&resolved)?;
    let trials = navigation_trials(&mut run, training)?;
    Ok((resolved, trials, run))
}

/// A test protocol: `trials` from `starts`, the tutor never enabled, the rest as `training`.
pub(super) fn test_protocol(training: &Protocol, trials: usize, starts: Vec<(f32, f32, f32)>) -> Protocol {
    Protocol {
        trials,
        starts,
        tutor_delay_cycles: u64::MAX,
        ..training.clone()
    }
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// The training trials.
    pub training: Vec<NavTrial>,
    /// Associations after training.
    pub associations: usize,
    /// familiar: (intact, lesioned).
    pub familiar: (ArmTest, ArmTest),
    /// changed: (intact, lesioned).
    pub changed: (ArmTest, ArmTest),
}

/// Test a copy of `trained` with `params` in a fresh copy of the scenario's world (shared
/// with `focus-clamp`, which varies another parameter of the same trained state).
pub(super) fn test_arm(
    resolved: &crate::scenario::ResolvedScenario,
    trained: &Agent,
    params: Params,
    protocol: &Protocol,
) -> Result<ArmTest, EvalError> {
    let mut run = copy_into(resolved, trained, params, Planes::default())?;
    test_run(&mut run, protocol)
}

/// A copy of `trained`'s state with `params` and `planes`, in a fresh run of `resolved`.
pub(super) fn copy_into(
    resolved: &crate::scenario::ResolvedScenario,
    trained: &Agent,
    params: Params,
    planes: Planes,
) -> Result<Run, EvalError> {
    let mut agent = Agent::new(params, trained.spec().clone(), trained.percept_spec().clone(), 0)?;
    agent.restore_state(trained.state().clone())?;
    let mut run = Run::new(resolved)?;
    run.replace_agent(agent)?;
    run.agent_mut().set_planes(planes);
    Ok(run)
}

/// Run `protocol` in `run`, counting distress-reflex and threading-blocked cycles.
pub(super) fn test_run(run: &mut Run, protocol: &Protocol) -> Result<ArmTest, EvalError> {
    let (mut distress, mut blocked) = (0u64, 0u64);
    let trials = navigation_trials_observed(run, protocol, &mut |v: &CycleView<'_>| {
        if let ActionSource::Reflex { name } = &v.record.source
            && name == "hunger_distress"
        {
            distress += 1;
        }
        blocked += u64::from(v.record.threading_blocked);
        Ok(())
    })?;
    Ok(ArmTest {
        trials,
        distress_cycles: distress,
        blocked_cycles: blocked,
    })
}

fn run_seed(config: &Config, seed: u64, p: &LesionProtocol) -> Result<SeedResult, EvalError> {
    let (resolved, training, run) = train(config, seed, &p.training)?;
    let trained = run.agent();
    let familiar = test_protocol(&p.training, p.test_trials, p.training.starts.clone());
    let changed = test_protocol(&p.training, p.test_trials, p.changed_starts.clone());
    let with = |threading: bool| Params {
        threading_enabled: threading,
        ..trained.params().clone()
    };
    Ok(SeedResult {
        training,
        associations: trained.associations().len(),
        familiar: (
            test_arm(&resolved, trained, with(true), &familiar)?,
            test_arm(&resolved, trained, with(false), &familiar)?,
        ),
        changed: (
            test_arm(&resolved, trained, with(true), &changed)?,
            test_arm(&resolved, trained, with(false), &changed)?,
        ),
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = LesionProtocol::for_config(config);
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let dt = config.cycle_seconds()?;
    let per = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let ttr = |a: &ArmTest| a.time_to_reward(dt);
    report.metric(
        "training success rate",
        "",
        &per(&|r| r.training.iter().filter(|t| t.success).count() as f64 / r.training.len().max(1) as f64),
        b,
    );
    report.metric("associations after training", "", &per(&|r| r.associations as f64), b);
    for (cond, pick) in [
        (
            "familiar",
            (|r: &SeedResult| &r.familiar) as fn(&SeedResult) -> &(ArmTest, ArmTest),
        ),
        ("changed", |r: &SeedResult| &r.changed),
    ] {
        report.metric(
            &format!("{cond}: intact success rate"),
            "",
            &per(&|r| pick(r).0.success()),
            b,
        );
        report.metric(
            &format!("{cond}: lesioned success rate"),
            "",
            &per(&|r| pick(r).1.success()),
            b,
        );
        report.metric(
            &format!("{cond}: intact time-to-reward"),
            "s",
            &per(&|r| ttr(&pick(r).0)),
            b,
        );
        report.metric(
            &format!("{cond}: lesioned time-to-reward"),
            "s",
            &per(&|r| ttr(&pick(r).1)),
            b,
        );
        report.metric(
            &format!("{cond}: intact distress-reflex cycles"),
            "",
            &per(&|r| pick(r).0.distress_cycles as f64),
            b,
        );
        report.metric(
            &format!("{cond}: lesioned distress-reflex cycles"),
            "",
            &per(&|r| pick(r).1.distress_cycles as f64),
            b,
        );
        report.metric(
            &format!("{cond}: lesioned cycles with threading needed but disabled"),
            "",
            &per(&|r| pick(r).1.blocked_cycles as f64),
            b,
        );
    }
    let diff = |pick: fn(&SeedResult) -> &(ArmTest, ArmTest)| -> Vec<f64> {
        results
            .iter()
            .map(|(_, r)| pick(r).0.success() - pick(r).1.success())
            .collect()
    };
    let familiar = b.ci(&diff(|r| &r.familiar), stats::mean);
    report.criterion(
        "familiar contexts: associative recognition-execution is intact without threading (the 95% CI of the \
         per-seed success difference, intact − lesioned, contains 0)",
        format!("success difference {}", fmt_ci(&familiar)),
        familiar.is_some_and(|i| !i.excludes(0.0)),
    );
    let changed = b.ci(&diff(|r| &r.changed), stats::mean);
    report.criterion(
        "changed contexts: directed inductive inference needs threading (the 95% CI of the per-seed success \
         difference, intact − lesioned, lies above 0)",
        format!("success difference {}", fmt_ci(&changed)),
        changed.is_some_and(|i| i.above_zero()),
    );
    let distress: Vec<f64> = results
        .iter()
        .map(|(_, r)| r.changed.1.distress_cycles as f64 - r.changed.0.distress_cycles as f64)
        .collect();
    let distress_ci = b.ci(&distress, stats::mean);
    report.criterion(
        "changed contexts: the lesioned agent defaults to the hunger distress reflex (the 95% CI of the per-seed \
         distress-reflex cycles, lesioned − intact, lies above 0)",
        format!("distress-reflex cycles difference {}", fmt_ci(&distress_ci)),
        distress_ci.is_some_and(|i| i.above_zero()),
    );
    report.notes.push(
        "Both arms start from the same trained state and learn during the test (S1 §5.5: RBP stays active); the \
         tutor is off in the test so that what the agents do comes from their own databases."
            .into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        // Time-to-reward per test trial, mean over seeds with its 95% CI, one line per arm and
        // condition.
        let curve = |pick: fn(&SeedResult) -> &ArmTest| -> Vec<Vec<f64>> {
            results
                .iter()
                .map(|(_, r)| pick(r).trials.iter().map(|t| t.cycles as f64 * dt).collect())
                .collect()
        };
        figures::lines(
            &out.join("test_trials.png"),
            &Axes {
                title: "S1 §5.5: time-to-reward per test trial, tutor off (mean over seeds, 95% CI)".into(),
                x: "test trial".into(),
                y: "simulated seconds (the limit when not reached)".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("familiar, intact", &curve(|r| &r.familiar.0), b),
                figures::mean_band("familiar, lesioned", &curve(|r| &r.familiar.1), b),
                figures::mean_band("changed, intact", &curve(|r| &r.changed.0), b),
                figures::mean_band("changed, lesioned", &curve(|r| &r.changed.1), b),
            ],
        )?;
    }
    Ok(report)
}
