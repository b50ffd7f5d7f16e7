//! The Body State Override Reflex (S0 M7): the limbic model. A running prediction of the
//! change in autonomic stress, its prediction error, activation, the signed override that
//! enhances satiation (BSOR+) or deprivation (BSOR−) emotions for τ_BSOR cycles, and
//! habituation as the prediction catches up with a repeated reward.
//!
//! ΔAS is taken on the calm level −ES_AS, so a better-than-expected change (stress falling
//! faster than predicted) is a positive prediction error and gives BSOR+ (see spec-notes).

use serde::{Deserialize, Serialize};

use crate::params::Params;

/// The sign of an active override.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BsorSign {
    /// Better than expected: satiation emotions enhanced (Eq. 23).
    Positive,
    /// Worse than expected: deprivation emotions enhanced (Eq. 24).
    Negative,
}

/// BSOR state carried between cycles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BsorState {
    /// ΔAS_pred(t − 1).
    pub predicted: f32,
    /// ΔAS_obs(t − 1).
    pub last_observed: f32,
    /// The calm level −ES_AS(t − 1).
    pub last_autonomic: f32,
    /// The active override: its magnitude, sign and cycles left (including this one).
    pub active: Option<(f32, BsorSign, u32)>,
    /// Whether the first cycle has been seen (no ΔAS before it).
    pub primed: bool,
}

/// One cycle's BSOR outcome.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BsorOutput {
    /// ΔAS_obs(t).
    pub observed: f32,
    /// ΔAS_pred(t).
    pub predicted: f32,
    /// δ(t) (Eq. 21).
    pub delta: f32,
    /// BSOR(t) activation this cycle (Eq. 22); 0 if none fired this cycle.
    pub activation: f32,
    /// The override in force this cycle (fired now or within τ_BSOR): magnitude and sign.
    pub in_force: Option<(f32, BsorSign)>,
}

/// S0 Eq. 20: ΔAS_pred(t) = η·ΔAS_pred(t−1) + (1 − η)·ΔAS_obs(t−1).
pub fn predict(eta: f32, predicted_prev: f32, observed_prev: f32) -> f32 {
    eta * predicted_prev + (1.0 - eta) * observed_prev
}

/// S0 Eq. 22: BSOR = min(|δ|/δ_max, 1) · 1[|δ| ≥ θ_BSOR].
pub fn activation(delta: f32, delta_max: f32, theta: f32) -> f32 {
    if delta.abs() >= theta {
        (delta.abs() / delta_max).min(1.0)
    } else {
        0.0
    }
}

/// S0 Eq. 23: SE^BSOR = min(SE + BSOR·κ+, 1).
pub fn enhance_satiation(se: f32, bsor: f32, kappa_plus: f32) -> f32 {
    (se + bsor * kappa_plus).min(1.0)
}

/// S0 Eq. 24: DE^BSOR = max(DE − BSOR·κ−, −1).
pub fn enhance_deprivation(de: f32, bsor: f32, kappa_minus: f32) -> f32 {
    (de - bsor * kappa_minus).max(-1.0)
}

/// S0 Eq. 25: τ_hab ≈ 1 / (1 − η) cycles.
pub fn habituation_cycles(eta: f32) -> f32 {
    1.0 / (1.0 - eta)
}

impl BsorState {
    /// Advance one cycle given the calm level −ES_AS(t).
    pub fn step(&mut self, autonomic: f32, p: &Params) -> BsorOutput {
        let observed = if self.primed {
            autonomic - self.last_autonomic
        } else {
            0.0
        };
        self.primed = true;
        let predicted = predict(p.eta, self.predicted, self.last_observed);
        let delta = observed - predicted; // S0 Eq. 21
        let act = activation(delta, p.delta_max, p.theta_bsor);
        if act > 0.0 {
            let sign = if delta > 0.0 {
                BsorSign::Positive
            } else {
                BsorSign::Negative
            };
            // In force for this cycle and the following τ_BSOR cycles.
            self.active = Some((act, sign, p.tau_bsor + 1));
        }
        let in_force = match &mut self.active {
            Some((m, s, left)) if *left > 0 => {
                *left -= 1;
                Some((*m, *s))
            }
            _ => None,
        };
        if matches!(self.active, Some((_, _, 0))) {
            self.active = None;
        }
        self.predicted = predicted;
        self.last_observed = observed;
        self.last_autonomic = autonomic;
        BsorOutput {
            observed,
            predicted,
            delta,
            activation: act,
            in_force,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq20_eq21_prediction_and_error() {
        assert!((predict(0.9, 0.0, 0.5) - 0.05).abs() < 1e-6);
        assert!((predict(0.9, 0.05, 0.5) - 0.095).abs() < 1e-6);
    }

    #[test]
    fn eq22_activation_threshold_and_saturation() {
        assert_eq!(activation(0.04, 0.5, 0.05), 0.0, "below θ_BSOR");
        assert!((activation(0.1, 0.5, 0.05) - 0.2).abs() < 1e-6);
        assert!(
            (activation(-0.25, 0.5, 0.05) - 0.5).abs() < 1e-6,
            "magnitude of a negative error"
        );
        assert_eq!(activation(2.0, 0.5, 0.05), 1.0, "clipped");
    }

    #[test]
    fn eq23_eq24_enhancement_clips() {
        assert!((enhance_satiation(0.3, 0.5, 0.6) - 0.6).abs() < 1e-6);
        assert_eq!(enhance_satiation(0.9, 1.0, 0.6), 1.0);
        assert!((enhance_deprivation(-0.3, 0.5, 0.6) + 0.6).abs() < 1e-6);
        assert_eq!(enhance_deprivation(-0.9, 1.0, 0.6), -1.0);
    }

    #[test]
    fn positive_surprise_gives_bsor_plus_for_tau_plus_one_cycles() {
        // θ_BSOR above the small negative error that follows (pred 0.05 vs obs 0).
        let p = Params {
            theta_bsor: 0.1,
            ..Params::default()
        };
        let mut s = BsorState::default();
        s.step(-0.5, &p);
        let out = s.step(0.0, &p); // stress relieved by 0.5 unexpectedly
        assert!(out.delta > 0.4);
        assert_eq!(out.in_force.map(|x| x.1), Some(BsorSign::Positive));
        let mut cycles = 1;
        while s.step(0.0, &p).in_force.is_some() {
            cycles += 1;
        }
        assert_eq!(cycles, p.tau_bsor + 1, "current cycle and τ_BSOR more");
    }

    #[test]
    fn eq25_habituation_over_repeated_identical_rewards() {
        // A reward that relieves AS by the same amount every cycle: the prediction catches up
        // with time constant 1/(1 − η) = 10 cycles and BSOR falls silent.
        let p = Params::default();
        let mut s = BsorState::default();
        let mut level = -1.0f32;
        s.step(level, &p);
        let mut deltas = Vec::new();
        for _ in 0..60 {
            level += 0.02;
            deltas.push(s.step(level, &p).delta);
        }
        let d0 = deltas[0];
        assert!((d0 - 0.02).abs() < 1e-6);
        // After τ_hab cycles the error has fallen by ≈ e⁻¹ (0.9^10 = 0.349).
        let ratio = deltas[10] / d0;
        assert!((ratio - 0.9f32.powi(10)).abs() < 0.05, "{ratio}");
        assert!(deltas[59] / d0 < 0.01);
        assert!((habituation_cycles(0.9) - 10.0).abs() < 1e-4);
    }

    #[test]
    fn habituation_silences_activation() {
        let p = Params {
            theta_bsor: 0.05,
            ..Params::default()
        };
        let mut s = BsorState::default();
        let mut level = -1.0;
        s.step(level, &p);
        let mut fired = Vec::new();
        for _ in 0..40 {
            level += 0.1;
            level = f32::min(level, 1.0);
            fired.push(s.step(level, &p).activation > 0.0);
            if level >= 1.0 {
                break;
            }
        }
        assert!(fired[0], "the first relief surprises");
        assert!(
            !fired[fired.len() - 1] || fired.len() < 15,
            "a repeated relief stops surprising: {fired:?}"
        );
    }
}
