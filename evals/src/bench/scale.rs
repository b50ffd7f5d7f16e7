//! `xmmm scale`: one agent living in the simulator while its Association Database grows, for
//! the serial agent and each hybrid (S4's planes; the same with the S-match index) in turn.
//!
//! Lifetimes of 10⁶–10⁷ cycles do not fit in a benchmark, so the life is sped up: between
//! stages the database is grown with associations generated from the agent's own recorded
//! experience (the [`ExperienceModel`], fitted to what the agent stored in its first
//! stretch), and at each stage the agent lives `cycles` real cycles in the world (physics,
//! sensors, tutor), storing and updating associations as it goes. Each stage reports the
//! cycle time (the agent's own step, and the whole loop with the world), the resident
//! memory, the rate at which the bulk growth was absorbed (database inserts plus, for the
//! hybrid, the index's catch-up in the next cycle) and the associations the agent stored
//! itself. The growth exponent of cycle time is fitted per agent (S2 prediction 1: serial
//! ≈ |A| log |A|; the hybrid should grow no faster than log |A|).

use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use xmmm_planes::{HnswParams, Storage};

use super::cycle::{HybridGut, hybrid_planes};
use super::data::ExperienceModel;
use super::machine::rss_bytes;
use super::stats::{growth_exponent, log_n_exponent, median, n_log_n_exponent};
use crate::error::EvalError;
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;

/// Settings.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleConfig {
    /// |A| at each stage (increasing).
    pub stages: Vec<usize>,
    /// Real cycles lived per stage.
    pub cycles: u64,
    /// HNSW parameters of the hybrid's NAI.
    #[serde(skip)]
    pub hnsw: HnswParams,
    /// The hybrids to run after the serial agent, by their gut feel.
    pub hybrids: Vec<HybridGut>,
    /// Seed.
    pub seed: u64,
    /// Show a progress bar.
    pub progress: bool,
}

impl Default for ScaleConfig {
    fn default() -> Self {
        Self {
            stages: vec![3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000],
            cycles: 200,
            hnsw: HnswParams::default(),
            hybrids: vec![HybridGut::Nga, HybridGut::SMatchIndex],
            seed: 1,
            progress: true,
        }
    }
}

/// One stage of one agent.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRow {
    /// "serial", "hybrid" or "hybrid-smatch" (see [`HybridGut::agent`]).
    pub agent: String,
    /// |A| after the stage.
    pub associations: usize,
    /// Median agent step, ms (stage timers summed).
    pub cycle_p50_ms: f64,
    /// Median whole-loop cycle (agent + world), ms.
    pub loop_p50_ms: f64,
    /// Resident memory after the stage, MB.
    pub rss_mb: f64,
    /// Bulk growth absorbed, associations/s (inserts, and the hybrid's index catch-up).
    pub grow_per_s: f64,
    /// Associations the agent itself stored as new during the stage.
    pub stored_new: u64,
    /// Simulated seconds lived so far.
    pub simulated_s: f64,
}

/// The fitted growth exponents of one agent.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    /// "serial", "hybrid" or "hybrid-smatch" (see [`HybridGut::agent`]).
    pub agent: String,
    /// Exponent b of cycle ≈ c·|A|^b over the stages with |A| ≥ 10⁴.
    pub exponent: f64,
    /// The exponent |A| log |A| has over the same range.
    pub n_log_n: f64,
    /// The exponent log |A| has over the same range.
    pub log_n: f64,
}

/// Run both agents through the stages; returns rows and fits.
pub fn run_scale(
    cfg: &ScaleConfig,
    resolved: &ResolvedScenario,
    model: &ExperienceModel,
) -> Result<(Vec<ScaleRow>, Vec<Fit>), EvalError> {
    let mut rows = Vec::new();
    let mut fits = Vec::new();
    let agents: Vec<Option<HybridGut>> = std::iter::once(None)
        .chain(cfg.hybrids.iter().copied().map(Some))
        .collect();
    let total: u64 = agents.len() as u64 * cfg.stages.len() as u64 * cfg.cycles;
    let bar = if cfg.progress {
        ProgressBar::new(total)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30.cyan/blue} {pos}/{len} cycles {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    for gut in agents {
        let agent_kind = gut.map_or("serial", HybridGut::agent);
        let mut run = Run::new(resolved)?;
        if let Some(gut) = gut {
            let cap = cfg.stages.last().copied().unwrap_or(0) + 1024;
            run.agent_mut()
                .set_planes(hybrid_planes(cfg.hnsw, Storage::F16, cap, gut).0);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5ca1e);
        let mut mine = Vec::new();
        for &target in &cfg.stages {
            // Grow (sped-up life), timed with the next cycle's index catch-up.
            let have = run.agent().associations().len();
            let add = target.saturating_sub(have);
            let t = Instant::now();
            if add > 0 {
                bar.set_message(format!("{agent_kind}: growing to |A| = {target}"));
                let mut state = run.agent().state().clone();
                model.extend(&mut state.db, add, &mut rng);
                run.agent_mut().restore_state(state)?;
            }
            let mut grow_s = t.elapsed().as_secs_f64();
            bar.set_message(format!("{agent_kind}: living at |A| ≈ {target}"));
            let mut agent_ms = Vec::new();
            let mut loop_ms = Vec::new();
            let mut stored = 0u64;
            let mut first = true;
            let mut last = Instant::now();
            let mut obs = |v: &CycleView<'_>| -> Result<(), EvalError> {
                let now = Instant::now();
                let dt = (now - last).as_secs_f64();
                last = now;
                if first {
                    // The first cycle after growth carries the hybrid's index catch-up.
                    grow_s += dt;
                    first = false;
                    return Ok(());
                }
                let s = v.record.timings;
                let ns = s.drives_ns + s.gut_feel_ns + s.emotion_ns + s.retrieval_ns + s.learning_ns;
                agent_ms.push(ns as f64 / 1e6);
                loop_ms.push(dt * 1e3);
                stored += u64::from(v.record.stored_new);
                bar.inc(1);
                Ok(())
            };
            run.run(cfg.cycles + 1, &mut obs)?;
            let a = run.agent();
            let row = ScaleRow {
                agent: agent_kind.into(),
                associations: a.associations().len(),
                cycle_p50_ms: median(&agent_ms),
                loop_p50_ms: median(&loop_ms),
                rss_mb: rss_bytes() as f64 / 1e6,
                grow_per_s: if add > 0 { add as f64 / grow_s.max(1e-12) } else { 0.0 },
                stored_new: stored,
                simulated_s: a.state().cycle as f64 * f64::from(a.params().cycle_seconds),
            };
            mine.push(row);
        }
        let big: Vec<&ScaleRow> = mine.iter().filter(|r| r.associations >= 10_000).collect();
        let n: Vec<f64> = big.iter().map(|r| r.associations as f64).collect();
        let t: Vec<f64> = big.iter().map(|r| r.cycle_p50_ms).collect();
        fits.push(Fit {
            agent: agent_kind.into(),
            exponent: growth_exponent(&n, &t),
            n_log_n: n_log_n_exponent(&n),
            log_n: log_n_exponent(&n),
        });
        rows.extend(mine);
    }
    bar.finish_and_clear();
    Ok((rows, fits))
}
