//! Conventional baselines for the four-way generalisation eval (arm d): tabular Q-learning
//! over a discretised observation ([`tabular`]) and a DQN written with candle ([`dqn`]),
//! both driven through the same Gymnasium-style loop as the XMMM arms and rewarded with the
//! homeostatic drive reduction of Keramati & Gutkin (2014), r_t = D(H_t) − D(H_{t+1})
//! ([`drive_distance`]); and a five-by-five door-and-key gridworld of our own
//! ([`gridworld`]) on which both are checked against the published anchors before they are
//! trusted on the arena.
//!
//! With an OpenAI-compatible endpoint configured, [`llm`] adds a zero-shot LLM policy over the
//! percept descriptions. These stand in for the paper's "RLHF-augmented LLM" (S4 Step 5),
//! which cannot run here.

pub mod dqn;
pub mod gridworld;
pub mod llm;
pub mod tabular;

use rand::Rng;
use serde::{Deserialize, Serialize};

/// The Keramati & Gutkin (2014) drive D(H) = (Σ_i |h*_i − h_i|^n)^{1/m} with the set point
/// h* = 0 of every Extent of Stimulation (ES ∈ [0, 1] is already a deviation from the set
/// point), n = 4 and m = 2 (n > m > 1, as the paper requires).
pub fn drive_distance(es: &[f32]) -> f32 {
    es.iter().map(|e| e.abs().powi(4)).sum::<f32>().powf(0.5)
}

/// The homeostatic reward for a transition: D(H_t) − D(H_{t+1}).
pub fn drive_reduction(es_before: &[f32], es_after: &[f32]) -> f32 {
    drive_distance(es_before) - drive_distance(es_after)
}

/// A linear ε schedule: from `start` to `end` over the first `fraction` of `budget` steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpsilonSchedule {
    /// ε at step 0.
    pub start: f64,
    /// ε after the decay.
    pub end: f64,
    /// Fraction of the budget over which ε decays.
    pub fraction: f64,
}

impl Default for EpsilonSchedule {
    fn default() -> Self {
        Self {
            start: 1.0,
            end: 0.05,
            fraction: 0.3,
        }
    }
}

impl EpsilonSchedule {
    /// ε at `step` of a `budget`-step run.
    pub fn at(&self, step: u64, budget: u64) -> f64 {
        let span = (self.fraction * budget as f64).max(1.0);
        let f = (step as f64 / span).min(1.0);
        self.start + f * (self.end - self.start)
    }
}

/// Index of the largest value (first on ties).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// ε-greedy choice among `values.len()` actions.
pub fn epsilon_greedy(values: &[f32], epsilon: f64, rng: &mut impl Rng) -> usize {
    if rng.random::<f64>() < epsilon {
        rng.random_range(0..values.len())
    } else {
        argmax(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drive_reduction_is_positive_when_deviation_falls() {
        assert!(drive_reduction(&[0.8, 0.1], &[0.5, 0.1]) > 0.0);
        assert!(drive_reduction(&[0.5, 0.1], &[0.8, 0.1]) < 0.0);
        assert_eq!(drive_reduction(&[0.3], &[0.3]), 0.0);
        // (0.5^4 + 0.5^4)^(1/2) = 0.3535…
        assert!((drive_distance(&[0.5, 0.5]) - 0.353_553_4).abs() < 1e-5);
    }

    #[test]
    fn epsilon_decays_linearly_then_holds() {
        let s = EpsilonSchedule::default();
        assert_eq!(s.at(0, 1000), 1.0);
        assert!((s.at(150, 1000) - 0.525).abs() < 1e-9);
        assert!((s.at(900, 1000) - 0.05).abs() < 1e-9);
    }
}

/// Errors of the baseline learners.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// A tensor operation failed.
    #[error("DQN tensor operation failed: {0}")]
    Candle(#[from] candle_core::Error),
}
