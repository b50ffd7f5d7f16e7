//! The Linking Algorithm's decisions that are pure functions of the Body Map (S0 M8):
//! Prime Drive selection with both tie-breaks (Eq. 26, M8.2), Focus (Eq. 35), the net-stress
//! modulation of θ_act (M8.3), and the threading mode (Eq. 27, 36; the four modes of M8.3).
//! Retrieval through the Threading Cache and ECB is orchestrated by [`crate::agent`].

use serde::{Deserialize, Serialize};

use crate::drive::DriveClass;

/// The four threading modes of S0 M8.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThreadingMode {
    /// (1) Focus < θ_act: drive-agnostic, IF-weighted sampling; mind-wandering, dreaming.
    Undirected,
    /// (2) Focus ≥ θ_act, only the Prime Drive ID constrains candidates (goal identification,
    /// WHAT?): no candidate passes CS_eff yet.
    PartiallyDirected,
    /// (3) Partial matches (sim < 0.90) through the Threading Cache (route inference, HOW?).
    Directed,
    /// (4) An exact or near-exact match (sim ≥ 0.90): executed directly, no TC.
    NoThreading,
}

impl ThreadingMode {
    /// Stable snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            ThreadingMode::Undirected => "undirected",
            ThreadingMode::PartiallyDirected => "partially_directed",
            ThreadingMode::Directed => "directed",
            ThreadingMode::NoThreading => "no_threading",
        }
    }
}

/// S0 Eq. 26 with the tie-breaks of M8.2: the drive with the largest |D_i|; on a tie,
/// allostatic before homeostatic; then the fastest-rising d|D_i|/dt; then the lowest index.
pub fn prime_drive(values: &[f32], previous: &[f32], classes: &[DriveClass]) -> usize {
    let mut best = 0;
    for i in 1..values.len() {
        let (a, b) = (values[i].abs(), values[best].abs());
        if a > b {
            best = i;
        } else if a == b {
            let allo = |k: usize| classes[k] == DriveClass::Allostatic;
            if allo(i) != allo(best) {
                if allo(i) {
                    best = i;
                }
            } else {
                let rise = |k: usize| values[k].abs() - previous[k].abs();
                if rise(i) > rise(best) {
                    best = i;
                }
            }
        }
    }
    best
}

/// S0 Eq. 35: Focus(t) = |D_PD(t)| (|DE_PD| in deprivation, SE_PD in satiation), or the clamp.
pub fn focus(d_pd: f32, clamp: Option<f32>) -> f32 {
    clamp.unwrap_or(d_pd.abs()).clamp(0.0, 1.0)
}

/// θ_act modulated by net stress (S0 M8.3): θ_eff = θ_act·(1 + g·(ref − ES_AS)), so high
/// stress lowers the threshold and safety raises it; clamped to [0, 1].
pub fn modulated_theta(theta_act: f32, gain: f32, reference: f32, es_as: f32) -> f32 {
    (theta_act * (1.0 + gain * (reference - es_as))).clamp(0.0, 1.0)
}

/// S0 Eq. 27 / 36: directed when Focus ≥ θ.
pub fn is_directed(focus: f32, theta: f32) -> bool {
    focus >= theta
}

#[cfg(test)]
mod tests {
    use super::*;
    use DriveClass::*;

    #[test]
    fn eq26_largest_magnitude_either_sign() {
        assert_eq!(
            prime_drive(&[-0.3, 0.7, -0.5], &[0.0; 3], &[Homeostatic; 3]),
            1,
            "a strong SE can be prime"
        );
        assert_eq!(prime_drive(&[-0.3, 0.2, -0.5], &[0.0; 3], &[Homeostatic; 3]), 2);
    }

    #[test]
    fn eq26_tie_breaks_allostatic_then_fastest_rising() {
        assert_eq!(prime_drive(&[-0.5, -0.5], &[0.0, 0.0], &[Homeostatic, Allostatic]), 1);
        assert_eq!(
            prime_drive(&[-0.5, -0.5], &[-0.4, -0.2], &[Homeostatic, Homeostatic]),
            1,
            "rising faster"
        );
        assert_eq!(
            prime_drive(&[-0.5, -0.5], &[-0.4, -0.4], &[Allostatic, Allostatic]),
            0,
            "full tie: lowest index"
        );
    }

    #[test]
    fn eq35_focus_and_clamp() {
        assert_eq!(focus(-0.6, None), 0.6);
        assert_eq!(focus(0.3, None), 0.3);
        assert_eq!(focus(-0.6, Some(0.2)), 0.2);
    }

    #[test]
    fn theta_modulation_by_stress() {
        assert!((modulated_theta(0.1, 0.5, 0.25, 0.25) - 0.1).abs() < 1e-6);
        assert!(modulated_theta(0.1, 0.5, 0.25, 1.0) < 0.1, "stress lowers θ");
        assert!(modulated_theta(0.1, 0.5, 0.25, 0.0) > 0.1, "safety raises θ");
        assert_eq!(modulated_theta(0.1, 0.0, 0.25, 1.0), 0.1, "gain 0: the fixed reading");
    }

    #[test]
    fn eq27_mode_threshold_is_inclusive() {
        assert!(is_directed(0.1, 0.1));
        assert!(!is_directed(0.099, 0.1));
    }
}
