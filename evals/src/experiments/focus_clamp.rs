//! `focus-clamp` — "Deliberative Capacity Scaling" (S1 §6.4): Focus clamped from 0.0 to 1.0
//! in steps of 0.1 on the same agent, database and world, testing the predicted linear
//! relationship between Focus = ES_PD (S0 Eq. 35) and goal-directed performance.
//!
//! Per seed: one agent is trained from an empty database on the controlled navigation
//! protocol (as in `lesion`); its trained state is copied into one agent per Focus value with
//! `focus_clamp` set (the core uses the clamped value for Focus and for the |DE_PD| that
//! scales CS_eff, M5.4), and each copy is tested from the training start poses with the tutor
//! off. Performance is the success rate (food reached within the limit).
//!
//! Criteria: performance rises with Focus (the 95% CI of the mean per-seed OLS slope of
//! success against Focus lies above 0), and the relationship is linear (a rising straight line
//! through the mean success per Focus value has R² ≥ 0.8, a threshold chosen here because the
//! paper names none).

use serde::Serialize;
use xmmm_core::Params;

use super::figures::{self, Axes, Series};
use super::lesion::{ArmTest, test_arm, test_protocol, train};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::navigation::{NavTrial, Protocol};
use crate::stats;

/// The protocol.
#[derive(Clone, Debug, Serialize)]
pub struct FocusProtocol {
    /// Training (intact agent, tutor after its delay).
    pub training: Protocol,
    /// The clamped Focus values.
    pub focus: Vec<f32>,
    /// Test trials per Focus value (the training starts in turn; tutor never enabled).
    pub test_trials: usize,
}

impl FocusProtocol {
    /// The protocol at the configuration's size.
    pub fn for_config(config: &Config) -> Self {
        let step = config.pick(0.1, 0.5);
        let n = (1.0 / step as f64).round() as usize;
        Self {
            training: Protocol {
                trials: config.pick(15, 6),
                ..Protocol::default()
            },
            focus: (0..=n).map(|i| i as f32 * step).collect(),
            test_trials: config.pick(6, 3),
        }
    }
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// The training trials.
    pub training: Vec<NavTrial>,
    /// One test per Focus value, in the protocol's order.
    pub tests: Vec<ArmTest>,
}

fn run_seed(config: &Config, seed: u64, p: &FocusProtocol) -> Result<SeedResult, EvalError> {
    let (resolved, training, run) = train(config, seed, &p.training)?;
    let trained = run.agent();
    let protocol = test_protocol(&p.training, p.test_trials, p.training.starts.clone());
    let tests = p
        .focus
        .iter()
        .map(|&f| {
            let params = Params {
                focus_clamp: Some(f),
                ..trained.params().clone()
            };
            test_arm(&resolved, trained, params, &protocol)
        })
        .collect::<Result<_, _>>()?;
    Ok(SeedResult { training, tests })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = FocusProtocol::for_config(config);
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let dt = config.cycle_seconds()?;
    let focus: Vec<f64> = p.focus.iter().map(|&f| f64::from(f)).collect();
    let mut mean_success = Vec::with_capacity(focus.len());
    for (i, f) in focus.iter().enumerate() {
        let s: Vec<f64> = results.iter().map(|(_, r)| r.tests[i].success()).collect();
        let t: Vec<f64> = results.iter().map(|(_, r)| r.tests[i].time_to_reward(dt)).collect();
        report.metric(&format!("success rate at Focus {f:.1}"), "", &s, b);
        report.metric(&format!("time-to-reward at Focus {f:.1}"), "s", &t, b);
        mean_success.push(stats::mean(&s).unwrap_or(0.0));
    }
    let slopes: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| {
            let s: Vec<f64> = r.tests.iter().map(ArmTest::success).collect();
            stats::ols(&focus, &s).map(|l| l.slope)
        })
        .collect();
    report.metric("slope of success against Focus", "per unit Focus", &slopes, b);
    let slope_ci = b.ci(&slopes, stats::mean);
    report.criterion(
        "goal-directed performance rises with Focus (the 95% CI of the mean per-seed slope of success against \
         Focus lies above 0)",
        format!("slope {}", fmt_ci(&slope_ci)),
        slope_ci.is_some_and(|i| i.above_zero()),
    );
    let fit = stats::ols(&focus, &mean_success);
    let r2 = fit.as_ref().filter(|l| l.slope > 0.0).map(|l| l.r2);
    report.criterion(
        "the relationship is linear (a rising line through the mean success per Focus value has R² ≥ 0.8)",
        format!(
            "R² {}; mean success by Focus {:?}",
            r2.map_or("undefined (no rising line)".into(), |r| format!("{r:.3}")),
            mean_success
                .iter()
                .map(|s| (s * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        ),
        r2.is_some_and(|r| r >= 0.8),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let per_seed: Vec<Vec<f64>> = results
            .iter()
            .map(|(_, r)| r.tests.iter().map(ArmTest::success).collect())
            .collect();
        let mut band = figures::mean_band("success rate", &per_seed, b);
        // mean_band indexes by position; put the points at their Focus values.
        for (pt, f) in band.points.iter_mut().zip(&focus) {
            pt.0 = *f;
        }
        for (bd, f) in band.band.iter_mut().zip(&focus) {
            bd.0 = *f;
        }
        figures::lines(
            &out.join("success_by_focus.png"),
            &Axes {
                title: "S1 §6.4: success rate against clamped Focus (mean over seeds, 95% CI)".into(),
                x: "Focus (clamped)".into(),
                y: "success rate".into(),
                y_zero: true,
            },
            &[
                band,
                Series {
                    name: "linear fit".into(),
                    points: fit
                        .map(|l| focus.iter().map(|&f| (f, l.intercept + l.slope * f)).collect())
                        .unwrap_or_default(),
                    line_only: true,
                    ..Default::default()
                },
            ],
        )?;
    }
    Ok(report)
}
