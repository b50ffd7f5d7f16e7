//! Benchmark databases: recorded agent experience mixed with a generator fitted to it.
//!
//! [`record_experience`] runs the default scenario (the Troopy arena, serial agent, tutor on;
//! [`record_scenario`] any other) for a short while and keeps its Association Database and the percepts the agent saw.
//! [`ExperienceModel`] is fitted to that database: its anchors are the cluster centres, the
//! noise around a centre is set so that a generated anchor lies about as far from its centre
//! as a recorded anchor lies from its nearest distinct neighbour, and Impact Factor, CS,
//! prime drive, action and emotions are drawn from the recorded columns (so the IF keeps the
//! recorded skew). [`ExperienceModel::database`] returns the recorded associations first, then
//! generated ones up to the size asked for. [`intrinsic_dimension`] reports TwoNN and PCA-95 %
//! estimates so the generated data can be compared with the recorded data.
//!
//! Deterministic for a seed (the scenario's and the generator's).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use xmmm_core::association::{AssociationDb, AssociationId, Origin, Snapshot, dot};
use xmmm_core::world::{MotorAction, Percept};

use crate::error::EvalError;
use crate::run::{CycleView, Run};
use crate::scenario::{ResolvedScenario, Scenario};

/// What a short run of the default scenario left.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The scenario (for building agents of the same body plan).
    pub resolved: ResolvedScenario,
    /// The agent's database at the end.
    pub db: AssociationDb,
    /// The percept of every cycle, in order.
    pub percepts: Vec<Percept>,
    /// Wall seconds per cycle of the whole loop (world physics and agent).
    pub seconds_per_cycle: f64,
    /// The agent's parameters, body plan, channels and final state (a template for agents of
    /// any database size).
    pub params: xmmm_core::Params,
    /// The body plan.
    pub spec: xmmm_core::AgentSpec,
    /// The world's channels.
    pub percept_spec: xmmm_core::PerceptSpec,
    /// The recorded agent's state at the end.
    pub state: xmmm_core::AgentState,
}

impl Recording {
    /// An agent of the recorded body plan, in the recorded end state, holding `db`.
    pub fn agent_with(&self, db: AssociationDb, seed: u64) -> Result<xmmm_core::Agent, EvalError> {
        let mut agent = xmmm_core::Agent::new(self.params.clone(), self.spec.clone(), self.percept_spec.clone(), seed)?;
        let mut state = self.state.clone();
        state.db = db;
        agent.restore_state(state)?;
        Ok(agent)
    }
}

/// Run the default scenario for `cycles` cycles with `seed`, recording the database and the
/// percepts.
pub fn record_experience(cycles: u64, seed: u64) -> Result<Recording, EvalError> {
    record_scenario(Scenario::default_scenario()?, cycles, seed)
}

/// The retrieval benchmark's data with its defaults, as the examples that time one part of
/// it use them (`examples/ann_sweep`, `examples/exact_scan`): the default scenario (d = 80)
/// recorded for 3,000 cycles with seed 1, a database of `n` associations generated from it and
/// `queries` directed queries, with the benchmark's seeds for size `n`.
pub fn default_benchmark(n: usize, queries: usize) -> Result<(AssociationDb, Vec<BenchQuery>), EvalError> {
    benchmark_on(Scenario::default_scenario()?, n, queries)
}

/// [`default_benchmark`] on anchors of d = 64 (`evals/scenarios/troopy-d64.toml`), as the
/// examples that time or probe one arm use it (`examples/nai_query`, `examples/tier_probe`).
pub fn d64_benchmark(n: usize, queries: usize) -> Result<(AssociationDb, Vec<BenchQuery>), EvalError> {
    let scenario = Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/troopy-d64.toml"))?;
    benchmark_on(scenario, n, queries)
}

fn benchmark_on(scenario: Scenario, n: usize, queries: usize) -> Result<(AssociationDb, Vec<BenchQuery>), EvalError> {
    let rec = record_scenario(scenario, 3000, 1)?;
    let model = ExperienceModel::fit(&rec.db)?;
    Ok((
        model.database(n, 1 ^ n as u64),
        model.queries(queries, 1 ^ (n as u64).rotate_left(17)),
    ))
}

/// [`record_experience`] on any scenario (its `cycles` and `seed` replaced by these).
pub fn record_scenario(mut s: Scenario, cycles: u64, seed: u64) -> Result<Recording, EvalError> {
    s.cycles = cycles;
    s.seed = seed;
    let resolved = s.resolve("default")?;
    let mut run = Run::new(&resolved)?;
    let mut percepts = Vec::with_capacity(cycles as usize + 1);
    percepts.push(run.last_step().observation.clone());
    let t = std::time::Instant::now();
    let mut keep = |v: &CycleView<'_>| -> Result<(), EvalError> {
        percepts.push(v.step.observation.clone());
        Ok(())
    };
    run.run(cycles, &mut keep)?;
    let seconds_per_cycle = t.elapsed().as_secs_f64() / cycles.max(1) as f64;
    percepts.pop();
    let a = run.agent();
    Ok(Recording {
        params: a.params().clone(),
        spec: a.spec().clone(),
        percept_spec: a.percept_spec().clone(),
        state: a.state().clone(),
        db: a.associations().clone(),
        resolved,
        percepts,
        seconds_per_cycle,
    })
}

/// A generator of associations with the statistics of a recorded database.
#[derive(Debug, Clone)]
pub struct ExperienceModel {
    recorded: AssociationDb,
    /// Per-coordinate noise around a centre.
    sigma: f32,
    /// Median distance from a recorded anchor to its nearest distinct recorded anchor.
    pub nn_distance: f32,
    /// Fraction of recorded anchors that exactly repeat an earlier one.
    pub duplicate_fraction: f64,
}

/// One retrieval query of the benchmark.
#[derive(Debug, Clone)]
pub struct BenchQuery {
    /// The query anchor.
    pub anchor: Vec<f32>,
    /// The prime-drive filter (directed recall).
    pub prime_drive: Option<u8>,
}

impl ExperienceModel {
    /// Fit to `recorded` (must hold at least one association).
    pub fn fit(recorded: &AssociationDb) -> Result<Self, EvalError> {
        if recorded.is_empty() {
            return Err(EvalError::Protocol("the recorded database is empty".into()));
        }
        let w = recorded.width();
        let rows: Vec<&[f32]> = recorded.anchors().chunks_exact(w).collect();
        let mut dup = 0usize;
        let mut seen = std::collections::HashSet::new();
        for r in &rows {
            let key: Vec<u32> = r.iter().map(|v| v.to_bits()).collect();
            if !seen.insert(key) {
                dup += 1;
            }
        }
        let step = (rows.len() / 400).max(1);
        let mut nn: Vec<f64> = Vec::new();
        for (i, a) in rows.iter().enumerate().step_by(step) {
            let best = rows
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| dist2(a, b))
                .filter(|&d| d > 1e-12)
                .fold(f32::INFINITY, f32::min);
            if best.is_finite() {
                nn.push(f64::from(best.sqrt()));
            }
        }
        let nn_distance = if nn.is_empty() {
            0.1
        } else {
            super::stats::median(&nn) as f32
        };
        Ok(Self {
            recorded: recorded.clone(),
            sigma: nn_distance / (w as f32).sqrt(),
            nn_distance,
            duplicate_fraction: dup as f64 / rows.len() as f64,
        })
    }

    /// Recorded associations.
    pub fn recorded_len(&self) -> usize {
        self.recorded.len()
    }

    /// Anchor width.
    pub fn width(&self) -> usize {
        self.recorded.width()
    }

    /// An empty database of the recorded shape.
    pub fn empty_db(&self) -> AssociationDb {
        AssociationDb::new(
            self.recorded.sensory_width(),
            self.recorded.drive_count(),
            self.recorded.sensory_weight(),
        )
    }

    /// A fresh anchor near a random recorded one (a centre), and that centre's id.
    pub fn anchor(&self, rng: &mut ChaCha8Rng, out: &mut Vec<f32>) -> AssociationId {
        let r = &self.recorded;
        let c = AssociationId(rng.random_range(0..r.len()) as u32);
        let ws = r.sensory_width();
        let centre = r.anchor(c);
        let mut noise = || (rng.random::<f32>() + rng.random::<f32>() + rng.random::<f32>() - 1.5) * 2.0 * self.sigma;
        let s: Vec<f32> = centre[..ws].iter().map(|&x| (x + noise()).max(0.0)).collect();
        let d: Vec<f32> = centre[ws..].iter().map(|&x| x + noise()).collect();
        r.build_anchor(&s, &d, out);
        c
    }

    /// Append `n` generated associations to `db` (of the recorded shape).
    pub fn extend(&self, db: &mut AssociationDb, n: usize, rng: &mut ChaCha8Rng) {
        let r = &self.recorded;
        let mut a = Vec::with_capacity(r.width());
        db.reserve(n);
        for _ in 0..n {
            let c = self.anchor(rng, &mut a);
            // The recorded columns of another random association (IF keeps its skew).
            let o = AssociationId(rng.random_range(0..r.len()) as u32);
            let impact = (r.impact_written(o) * (0.5 + rng.random::<f32>())).clamp(0.0, 1.0);
            let snap = Snapshot {
                anchor: &a,
                action: r.action(c),
                prime_drive: r.prime_drive(c),
                autonomic: r.autonomic(o),
                emotions: r.emotions(o),
            };
            db.insert(&snap, impact, r.correlation_sensitivity(o), 0, 0, Origin::Experience);
        }
    }

    /// A database of `n` associations: the recorded ones first (up to `n`), then generated.
    pub fn database(&self, n: usize, seed: u64) -> AssociationDb {
        let r = &self.recorded;
        let mut db = self.empty_db();
        db.reserve(n);
        for j in 0..n.min(r.len()) {
            let id = AssociationId(j as u32);
            let snap = Snapshot {
                anchor: r.anchor(id),
                action: r.action(id),
                prime_drive: r.prime_drive(id),
                autonomic: r.autonomic(id),
                emotions: r.emotions(id),
            };
            db.insert(
                &snap,
                r.impact_written(id),
                r.correlation_sensitivity(id),
                0,
                0,
                Origin::Experience,
            );
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.extend(&mut db, n.saturating_sub(r.len()), &mut rng);
        db
    }

    /// `m` directed queries: fresh anchors near recorded centres, filtered by the centre's
    /// prime drive.
    pub fn queries(&self, m: usize, seed: u64) -> Vec<BenchQuery> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9);
        (0..m)
            .map(|_| {
                let mut a = Vec::new();
                let c = self.anchor(&mut rng, &mut a);
                BenchQuery {
                    anchor: a,
                    prime_drive: Some(self.recorded.prime_drive(c)),
                }
            })
            .collect()
    }

    /// An action to use for percept-free benchmarks (the most common recorded one).
    pub fn common_action(&self) -> MotorAction {
        let mut count = [0usize; 16];
        for &a in self.recorded.actions_raw() {
            count[(a as usize).min(15)] += 1;
        }
        let best = (0..16).max_by_key(|&i| count[i]).unwrap_or(0);
        MotorAction::ALL.get(best).copied().unwrap_or(MotorAction::ALL[0])
    }
}

fn dist2(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Intrinsic-dimension estimates of a set of anchors.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct IntrinsicDimension {
    /// Points sampled.
    pub sample: usize,
    /// TwoNN maximum-likelihood estimate (Facco et al. 2017), exact duplicates left out.
    pub two_nn: f64,
    /// Principal components needed for 95 % of the variance.
    pub pca95: usize,
    /// Ambient width.
    pub width: usize,
}

/// TwoNN and PCA-95 % on up to `sample` anchors of `db` (evenly spaced).
pub fn intrinsic_dimension(db: &AssociationDb, sample: usize) -> IntrinsicDimension {
    let w = db.width();
    let n = db.len();
    let step = (n / sample.max(1)).max(1);
    let pts: Vec<&[f32]> = db.anchors().chunks_exact(w).step_by(step).take(sample).collect();
    // TwoNN: μ = r2 / r1 over each point's two nearest distinct neighbours; d = m / Σ ln μ.
    use rayon::prelude::*;
    let logs: Vec<f64> = pts
        .par_iter()
        .enumerate()
        .filter_map(|(i, a)| {
            let (mut r1, mut r2) = (f32::INFINITY, f32::INFINITY);
            for (j, b) in pts.iter().enumerate() {
                if i == j {
                    continue;
                }
                let d = dist2(a, b);
                if d <= 1e-12 {
                    continue;
                }
                if d < r1 {
                    r2 = r1;
                    r1 = d;
                } else if d < r2 && d > r1 {
                    r2 = d;
                }
            }
            (r2.is_finite() && r1 > 0.0).then(|| 0.5 * (f64::from(r2) / f64::from(r1)).ln())
        })
        .collect();
    let sum: f64 = logs.iter().sum();
    let two_nn = if sum > 0.0 { logs.len() as f64 / sum } else { f64::NAN };
    // PCA: eigenvalues of the covariance (cyclic Jacobi).
    let m = pts.len().max(1) as f64;
    let mut mean = vec![0.0f64; w];
    for p in &pts {
        for (k, &x) in p.iter().enumerate() {
            mean[k] += f64::from(x) / m;
        }
    }
    let mut cov = vec![0.0f64; w * w];
    for p in &pts {
        for a in 0..w {
            let da = f64::from(p[a]) - mean[a];
            for b in a..w {
                cov[a * w + b] += da * (f64::from(p[b]) - mean[b]) / m;
            }
        }
    }
    for a in 0..w {
        for b in 0..a {
            cov[a * w + b] = cov[b * w + a];
        }
    }
    let mut ev = jacobi_eigenvalues(&mut cov, w);
    ev.sort_by(|a, b| b.total_cmp(a));
    let total: f64 = ev.iter().map(|v| v.max(0.0)).sum();
    let mut acc = 0.0;
    let mut pca95 = w;
    for (i, v) in ev.iter().enumerate() {
        acc += v.max(0.0);
        if acc >= 0.95 * total {
            pca95 = i + 1;
            break;
        }
    }
    IntrinsicDimension {
        sample: pts.len(),
        two_nn,
        pca95,
        width: w,
    }
}

/// Eigenvalues of the symmetric `n × n` matrix `a` (row-major; destroyed) by cyclic Jacobi.
pub fn jacobi_eigenvalues(a: &mut [f64], n: usize) -> Vec<f64> {
    for _sweep in 0..60 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j] * a[i * n + j])
            .sum();
        if off < 1e-22 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[i * n + i]).collect()
}

/// Sensory inner product of two anchors over the first `ws` coordinates (for the gut-feel
/// reference).
pub fn sensory_dot(a: &[f32], b: &[f32], ws: usize) -> f32 {
    dot(&a[..ws], &b[..ws])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_finds_known_eigenvalues() {
        // [[2,1],[1,2]] has eigenvalues 1 and 3.
        let mut a = vec![2.0, 1.0, 1.0, 2.0];
        let mut ev = jacobi_eigenvalues(&mut a, 2);
        ev.sort_by(f64::total_cmp);
        assert!((ev[0] - 1.0).abs() < 1e-9 && (ev[1] - 3.0).abs() < 1e-9);
    }
}
