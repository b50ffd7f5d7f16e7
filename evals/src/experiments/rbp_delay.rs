//! `rbp-delay` — Methods B: "TD learning predicts a smooth exponential decay of reinforcement
//! with increasing delay; RBP predicts a step function — testable in conditioning paradigms
//! varying cue-to-satiation onset asynchrony."
//!
//! A conditioning paradigm on the real core, without a world: a synthetic body plan
//! ([`xmmm_core::synthetic::body_plan`]: one proxy drive `d0` fed by body channel `b.0`, four
//! visual channels). Per seed and per delay d (cycles): a fresh agent, `d0` set to 0.8, a
//! background percept (`s.0` = 1) for 20 cycles, then one cycle of the cue (`s.1` = 1 as
//! well), then background until intake (`b.0` = 1) begins d cycles after the cue, until
//! `d0`'s satiation event. The measure is the IF gained by the association stored on the cue
//! cycle at that satiation event (S0 Eq. 18–19), against the actual cue-to-satiation lag.
//!
//! The TD comparison is the converged TD(0) value of a cue d steps before a reward with the
//! same discount, γ^(d−1) times the lag-1 reinforcement, drawn on the same axes.
//!
//! Criteria: every lag beyond K_TB gains exactly nothing; every lag within it gains (CI above
//! zero); and the best least-squares pure exponential a·g^d leaves at least five times the
//! residual of RBP's truncated profile (the step).

use serde::Serialize;
use xmmm_core::synthetic::body_plan;
use xmmm_core::world::{MotorAction, Percept, Tutor};
use xmmm_core::{Agent, Params};

use super::figures::{self, Axes, Series};
use super::{Config, ExperimentInfo, Report, over_seeds};
use crate::error::EvalError;
use crate::stats;

struct NoTutor;

impl Tutor for NoTutor {
    fn guide(&mut self, _: &str, _: f32) -> Option<MotorAction> {
        None
    }
}

/// One delay's outcome.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct DelayPoint {
    /// Cycles from the cue to the first intake cycle.
    pub delay: u32,
    /// Cycles from the cue to the satiation event (the lag RBP sees); `None` if no event.
    pub lag: Option<u64>,
    /// IF gained by the cue association at the event.
    pub gain: f32,
}

fn step(agent: &mut Agent, p: &Percept, cycle: u64) -> Result<(), EvalError> {
    agent
        .step(p, &mut NoTutor)
        .map(|_| ())
        .map_err(|source| EvalError::Step { cycle, source })
}

fn one_delay(params: &Params, seed: u64, delay: u32) -> Result<DelayPoint, EvalError> {
    let (spec, percepts) = body_plan(4, 4);
    let mut agent = Agent::new(params.clone(), spec, percepts, seed)?;
    agent.set_drive_level("d0", 0.8);
    let background = Percept {
        sensory: vec![1.0, 0.0, 0.0, 0.0],
        body: vec![0.0; 4],
    };
    let mut cue = background.clone();
    cue.sensory[1] = 1.0;
    let mut feed = background.clone();
    feed.body[0] = 1.0;
    let mut c = 0u64;
    for _ in 0..20 {
        step(&mut agent, &background, c)?;
        c += 1;
    }
    step(&mut agent, &cue, c)?;
    let cue_cycle = agent.record().cycle;
    let cue_id = agent.record().stored;
    c += 1;
    let before = agent.view().impact(cue_id);
    for _ in 1..delay {
        step(&mut agent, &background, c)?;
        c += 1;
    }
    for _ in 0..100 {
        step(&mut agent, &feed, c)?;
        c += 1;
        if agent.record().rbp.is_some_and(|e| e.drive == 0) {
            let lag = agent.record().cycle - cue_cycle;
            let gain = agent.view().impact(cue_id) - before;
            return Ok(DelayPoint {
                delay,
                lag: Some(lag),
                gain,
            });
        }
    }
    Ok(DelayPoint {
        delay,
        lag: None,
        gain: agent.view().impact(cue_id) - before,
    })
}

/// Least-squares fit of a·g^x over a grid of g; returns (a, g, SSE).
fn fit_exponential(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let mut best = (0.0, 0.0, f64::INFINITY);
    for k in 1..1000 {
        let g = k as f64 / 1000.0;
        let b: Vec<f64> = x.iter().map(|v| g.powf(*v)).collect();
        let bb: f64 = b.iter().map(|v| v * v).sum();
        let a = b.iter().zip(y).map(|(p, q)| p * q).sum::<f64>() / bb;
        let sse: f64 = b.iter().zip(y).map(|(p, q)| (q - a * p).powi(2)).sum();
        if sse < best.2 {
            best = (a, g, sse);
        }
    }
    best
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let params = config.params()?;
    let k = params.k_tb as u64;
    let gamma = f64::from(params.gamma);
    let max_delay: u32 = config.pick(12, 9);
    let results = over_seeds(config, |s| {
        (1..=max_delay)
            .map(|d| one_delay(&params, s, d))
            .collect::<Result<Vec<_>, _>>()
    })?;
    let protocol = serde_json::json!({
        "delays": format!("1..={max_delay} cycles"), "k_tb": k, "gamma": gamma,
        "fasted_level": 0.8, "warm_up_cycles": 20,
    });
    let mut report = Report::new(info, config, protocol);
    let b = &config.bootstrap;
    // Group gains by actual lag.
    let max_lag = results
        .iter()
        .flat_map(|(_, v)| v.iter().filter_map(|p| p.lag))
        .max()
        .unwrap_or(0);
    let mut by_lag: Vec<Vec<f64>> = vec![Vec::new(); max_lag as usize + 1];
    for (_, v) in &results {
        for p in v {
            if let Some(l) = p.lag {
                by_lag[l as usize].push(f64::from(p.gain));
            }
        }
    }
    let missing = results.iter().flat_map(|(_, v)| v).filter(|p| p.lag.is_none()).count();
    let mut lags = Vec::new();
    let mut means = Vec::new();
    let mut inside_ok = true;
    let mut outside_max: f64 = 0.0;
    let mut inside_obs = Vec::new();
    for (lag, g) in by_lag.iter().enumerate() {
        if g.is_empty() {
            continue;
        }
        report.metric(&format!("IF gain at lag {lag}"), "IF", g, b);
        let m = stats::mean(g).unwrap_or(0.0);
        lags.push(lag as f64);
        means.push(m);
        if (lag as u64) <= k {
            let ci = b.ci(g, stats::mean);
            let pos = ci.is_some_and(|i| i.above_zero());
            inside_ok &= pos;
            inside_obs.push(format!("{lag}: {m:.4}"));
        } else {
            outside_max = outside_max.max(g.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        }
    }
    report.criterion(
        format!("no reinforcement beyond K_TB = {k}: every gain at a longer lag is zero"),
        format!("largest |gain| beyond K_TB: {outside_max:.2e}"),
        outside_max <= 1e-6 && lags.iter().any(|&l| l > k as f64),
    );
    report.criterion(
        format!("reinforcement within K_TB: the 95% CI of the mean gain lies above zero at every lag 1..={k}"),
        format!("mean gains {}", inside_obs.join(", ")),
        inside_ok && inside_obs.len() as u64 >= k.min(max_delay as u64),
    );
    // RBP's truncated profile with its scale fitted: a·γ^lag for lag ≤ K, 0 beyond.
    let basis: Vec<f64> = lags
        .iter()
        .map(|&l| if l as u64 <= k { gamma.powf(l) } else { 0.0 })
        .collect();
    let bb: f64 = basis.iter().map(|v| v * v).sum();
    let a_rbp = basis.iter().zip(&means).map(|(p, q)| p * q).sum::<f64>() / bb.max(1e-12);
    let sse_rbp: f64 = basis.iter().zip(&means).map(|(p, q)| (q - a_rbp * p).powi(2)).sum();
    let (a_exp, g_exp, sse_exp) = fit_exponential(&lags, &means);
    report.criterion(
        "step, not exponential: the best pure exponential a·g^lag leaves at least 5× the residual of the truncated RBP profile",
        format!(
            "SSE exponential {sse_exp:.3e} (a = {a_exp:.3}, g = {g_exp:.3}) vs SSE truncated {sse_rbp:.3e} (a = {a_rbp:.3})"
        ),
        sse_exp >= 5.0 * sse_rbp && sse_exp > 0.0,
    );
    if missing > 0 {
        report
            .notes
            .push(format!("{missing} delay runs reached no satiation event"));
    }
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let lag1 = lags.iter().position(|&l| l == 1.0).map_or(a_rbp * gamma, |i| means[i]);
        let xmax = lags.last().copied().unwrap_or(1.0);
        let td: Vec<(f64, f64)> = (0..=((xmax - 1.0) * 10.0) as usize)
            .map(|i| {
                let x = 1.0 + i as f64 / 10.0;
                (x, lag1 * gamma.powf(x - 1.0))
            })
            .collect();
        let measured = Series {
            name: "RBP, measured (mean over seeds, 95% CI)".into(),
            points: lags.iter().copied().zip(means.iter().copied()).collect(),
            band: lags
                .iter()
                .zip(&by_lag.iter().filter(|g| !g.is_empty()).collect::<Vec<_>>())
                .filter_map(|(&l, g)| b.ci(g, stats::mean).map(|i| (l, i.low, i.high)))
                .collect(),
            ..Default::default()
        };
        figures::lines(
            &out.join("rbp_vs_td.png"),
            &Axes {
                title: "reinforcement of a cue against cue-to-satiation lag".into(),
                x: "lag (cycles of 100 ms)".into(),
                y: "IF gained by the cue".into(),
                y_zero: true,
            },
            &[
                measured,
                Series {
                    name: format!("TD(0), converged, same γ = {gamma}"),
                    points: td,
                    line_only: true,
                    ..Default::default()
                },
            ],
        )?;
    }
    Ok(report)
}
