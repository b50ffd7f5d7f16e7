//! `cycle-rate` — prediction 1 (main text; S2 §3.1): the serial loop's cycle rate falls with
//! the size of the Association Database, predicted as O(|A| log |A|).
//!
//! For each |A| in the ladder, a synthetic agent ([`xmmm_core::synthetic::clustered_agent`]:
//! 32 visual channels, 8 drives, clustered associations with skewed IF) is stepped on
//! percepts at its cluster centres — the serial reference retrieval (exact scan), no world —
//! and the wall-clock time per cycle is measured over `cycles` cycles after a warm-up. Seeds
//! run one after another, not in parallel, so that they do not share cores while timed.
//!
//! Per seed: the log–log slope of cycle time against |A| (the growth exponent), and the R² of
//! two fits of cycle time, a + b·|A| and a + b·|A|·log |A|. Criteria: the exponent's CI lies
//! above zero (the rate falls), and the |A| log |A| form fits at least as well as the linear
//! one in the mean R². Timings are figures, never asserted by a test.

use std::time::Instant;

use serde::Serialize;
use xmmm_core::Params;
use xmmm_core::synthetic::clustered_agent_with;
use xmmm_core::world::{MotorAction, Percept, Tutor};

use super::figures::{self, Axes, Series};
use super::{Config, ExperimentInfo, Report};
use crate::error::EvalError;
use crate::stats;

struct NoTutor;

impl Tutor for NoTutor {
    fn guide(&mut self, _: &str, _: f32) -> Option<MotorAction> {
        None
    }
}

/// One size's timing.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SizePoint {
    /// |A| at the start of the timed cycles.
    pub associations: usize,
    /// Mean wall-clock nanoseconds per cycle.
    pub ns_per_cycle: f64,
    /// Mean nanoseconds in the retrieval stage (core's own stage timer).
    pub retrieval_ns: f64,
}

fn time_size(params: &Params, n: usize, seed: u64, cycles: usize) -> Result<SizePoint, EvalError> {
    let (mut agent, centres) = clustered_agent_with(params.clone(), n, 32, 8, seed);
    let body = vec![0.0; agent.percept_spec().body.len()];
    let percepts: Vec<Percept> = centres
        .iter()
        .map(|c| Percept {
            sensory: c.clone(),
            body: body.clone(),
        })
        .collect();
    let mut c = 0u64;
    let mut step = |agent: &mut xmmm_core::Agent, i: usize| -> Result<u64, EvalError> {
        let r = agent
            .step(&percepts[i % percepts.len()], &mut NoTutor)
            .map_err(|source| EvalError::Step { cycle: c, source })?;
        c += 1;
        Ok(r.timings.retrieval_ns)
    };
    for i in 0..cycles / 5 {
        step(&mut agent, i)?;
    }
    let t0 = Instant::now();
    let mut retrieval = 0u64;
    for i in 0..cycles {
        retrieval += step(&mut agent, i)?;
    }
    let ns = t0.elapsed().as_nanos() as f64 / cycles as f64;
    Ok(SizePoint {
        associations: n,
        ns_per_cycle: ns,
        retrieval_ns: retrieval as f64 / cycles as f64,
    })
}

fn r2_of(x: &[f64], y: &[f64]) -> Option<f64> {
    stats::ols(x, y).map(|f| f.r2)
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let ladder: Vec<usize> = config.pick(
        vec![1_000, 3_000, 10_000, 30_000, 100_000, 300_000],
        vec![300, 1_000, 3_000, 10_000],
    );
    let cycles: usize = config.pick(400, 60);
    let params = config.params()?;
    let mut results = Vec::new();
    for s in config.seed_list() {
        let pts = ladder
            .iter()
            .map(|&n| time_size(&params, n, s, cycles))
            .collect::<Result<Vec<_>, _>>()?;
        results.push((s, pts));
    }
    let protocol = serde_json::json!({
        "sizes": ladder, "timed_cycles": cycles, "warm_up_cycles": cycles / 5,
        "sensory_channels": 32, "drives": 8, "retrieval": "serial exact scan",
        "seeds_in_parallel": false,
    });
    let mut report = Report::new(info, config, protocol);
    let b = &config.bootstrap;
    let mut exps = Vec::new();
    let mut r2_lin = Vec::new();
    let mut r2_nlogn = Vec::new();
    for (_, pts) in &results {
        let n: Vec<f64> = pts.iter().map(|p| p.associations as f64).collect();
        let t: Vec<f64> = pts.iter().map(|p| p.ns_per_cycle).collect();
        let ln: Vec<f64> = n.iter().map(|v| v.ln()).collect();
        let lt: Vec<f64> = t.iter().map(|v| v.ln()).collect();
        if let Some(f) = stats::ols(&ln, &lt) {
            exps.push(f.slope);
        }
        let nlogn: Vec<f64> = n.iter().map(|v| v * v.ln()).collect();
        if let (Some(a), Some(c)) = (r2_of(&n, &t), r2_of(&nlogn, &t)) {
            r2_lin.push(a);
            r2_nlogn.push(c);
        }
    }
    for (k, &n) in ladder.iter().enumerate() {
        let rate: Vec<f64> = results.iter().map(|(_, p)| 1e9 / p[k].ns_per_cycle).collect();
        report.metric(&format!("cycles per second at |A| = {n}"), "cycles/s", &rate, b);
    }
    report.metric("growth exponent of cycle time (log-log slope)", "", &exps, b);
    report.metric("R2 of a + b|A|", "", &r2_lin, b);
    report.metric("R2 of a + b|A|log|A|", "", &r2_nlogn, b);
    let e = b.ci(&exps, stats::mean);
    report.criterion(
        "the cycle rate falls with |A|: the 95% CI of the growth exponent lies above zero",
        match e {
            Some(i) => format!("exponent {:.3} [{:.3}, {:.3}]", i.estimate, i.low, i.high),
            None => "undefined".into(),
        },
        e.is_some_and(|i| i.above_zero()),
    );
    let (ml, mn) = (
        stats::mean(&r2_lin).unwrap_or(f64::NAN),
        stats::mean(&r2_nlogn).unwrap_or(f64::NAN),
    );
    report.criterion(
        "the predicted form: a + b|A|log|A| fits cycle time at least as well as a + b|A| (mean R2)",
        format!("mean R2: |A|log|A| {mn:.4}, |A| {ml:.4}"),
        mn >= ml,
    );
    report.notes.push(
        "wall-clock figures depend on the machine; the serial reference scans every association once per \
         retrieval (O(|A|)) and keeps a top-k, so |A| log |A| is the paper's sorted-index bound, not this scan's"
            .into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let mean_at =
            |k: usize| stats::mean(&results.iter().map(|(_, p)| p[k].ns_per_cycle).collect::<Vec<_>>()).unwrap_or(0.0);
        let measured: Vec<(f64, f64)> = ladder
            .iter()
            .enumerate()
            .map(|(k, &n)| ((n as f64).log10(), (mean_at(k) / 1e3).log10()))
            .collect();
        let n: Vec<f64> = ladder.iter().map(|&v| v as f64).collect();
        let t: Vec<f64> = (0..ladder.len()).map(mean_at).collect();
        let nlogn: Vec<f64> = n.iter().map(|v| v * v.ln()).collect();
        let mut series = vec![Series {
            name: "measured (mean over seeds)".into(),
            points: measured,
            ..Default::default()
        }];
        if let (Some(fl), Some(fn_)) = (stats::ols(&n, &t), stats::ols(&nlogn, &t)) {
            let grid: Vec<f64> = (0..=60)
                .map(|i| {
                    let (a, z) = (n[0].log10(), n[n.len() - 1].log10());
                    10f64.powf(a + (z - a) * i as f64 / 60.0)
                })
                .collect();
            let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
                grid.iter()
                    .filter_map(|&x| {
                        let y = f(x) / 1e3;
                        (y > 0.0).then(|| (x.log10(), y.log10()))
                    })
                    .collect()
            };
            series.push(Series {
                name: "fit a + b|A|".into(),
                points: curve(&|x| fl.intercept + fl.slope * x),
                line_only: true,
                ..Default::default()
            });
            series.push(Series {
                name: "fit a + b|A|log|A|".into(),
                points: curve(&|x| fn_.intercept + fn_.slope * x * x.ln()),
                line_only: true,
                ..Default::default()
            });
        }
        figures::lines(
            &out.join("cycle_time.png"),
            &Axes {
                title: "serial cycle time against |A| (log-log)".into(),
                x: "log10 |A|".into(),
                y: "log10 µs per cycle".into(),
                y_zero: false,
            },
            &series,
        )?;
    }
    Ok(report)
}
