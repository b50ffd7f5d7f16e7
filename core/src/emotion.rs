//! Emotion generation (S0 M3): Deprivation and Satiation Emotions, the signed drive value,
//! satiation-event detection, and the Body Map the executive reads.
//!
//! The executive never reads a raw control variable: it reads Body Map rows, each a region,
//! a modality, a signed value, a body location and a flag saying whether the row is a genuine
//! sense or a pseudo-somatosensory emotion (S0 M3.4), without needing to know which drive made
//! a row (the Epistemic Isolation Principle).

use serde::{Deserialize, Serialize};

use crate::world::Modality;

/// Below this magnitude a finite-difference derivative counts as zero (float noise).
pub const DERIVATIVE_EPSILON: f32 = 1e-6;

/// The emotions of one drive in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Emotion {
    /// DE_i ∈ [−1, 0] (S0 Eq. 6).
    pub deprivation: f32,
    /// SE_i ∈ [0, 1] (S0 Eq. 7).
    pub satiation: f32,
    /// D_i ∈ [−1, 1] (S0 Eq. 8).
    pub signed: f32,
    /// dES_i/dt over the last cycle.
    pub des: f32,
    /// A satiation event this cycle (S0 Eq. 28).
    pub satiation_event: bool,
}

/// S0 Eq. 6: DE_i = −ES_i.
pub fn deprivation_emotion(es: f32) -> f32 {
    -es.clamp(0.0, 1.0)
}

/// S0 Eq. 7: SE_i = min(|dES_i/dt| / ES_dot_max, 1) in the satiation regime (dES/dt < 0), else 0.
pub fn satiation_emotion(des: f32, es_dot_max: f32) -> f32 {
    if des < -DERIVATIVE_EPSILON {
        (des.abs() / es_dot_max).min(1.0)
    } else {
        0.0
    }
}

/// S0 Eq. 28: dES(t)/dt < 0 and dES(t−1)/dt ≥ 0.
pub fn is_satiation_event(des: f32, des_prev: f32) -> bool {
    first_fall(des, des_prev, -DERIVATIVE_EPSILON)
}

/// Eq. 28 with "a fall" meaning dES/dt below `falling` (≤ 0).
fn first_fall(des: f32, des_prev: f32, falling: f32) -> bool {
    des < falling && des_prev >= falling
}

/// S0 Eq. 6–8 and 28 for one drive, from ES(t), ES(t−1) and dES(t−1)/dt.
///
/// `complement` selects S1.5's SE = 1 − ES (social bonding's alternative reading).
pub fn emotion(es: f32, es_prev: f32, des_prev: f32, es_dot_max: f32, complement: bool) -> Emotion {
    perceived_emotion(es, es_prev, des_prev, es_dot_max, complement, 0.0)
}

/// [`emotion`] where a fall of ES slower than `perceptible` (a fraction of ES_dot_max, the SE
/// it would give; S0 M3.2: "+0.01 represents the slowest perceptible improvement") leaves
/// the drive in the deprivation regime: Eq. 8 and Eq. 28 read "dES/dt < 0" as a perceptible
/// fall. At 0 it is [`emotion`].
pub fn perceived_emotion(
    es: f32,
    es_prev: f32,
    des_prev: f32,
    es_dot_max: f32,
    complement: bool,
    perceptible: f32,
) -> Emotion {
    let des = es - es_prev;
    let falling = -(perceptible * es_dot_max).max(DERIVATIVE_EPSILON);
    let deprivation = deprivation_emotion(es);
    let satiation = if des >= falling {
        0.0
    } else if complement {
        1.0 - es.clamp(0.0, 1.0)
    } else {
        satiation_emotion(des, es_dot_max)
    };
    // S0 Eq. 8: D = DE if dES/dt ≥ 0, SE if dES/dt < 0.
    let signed = if des < falling { satiation } else { deprivation };
    Emotion {
        deprivation,
        satiation,
        signed,
        des,
        // S0 Eq. 28 with the same reading of a fall.
        satiation_event: first_fall(des, des_prev, falling),
    }
}

/// One row of the Body Map (S0 M3.4): `region_id`, `modality_id`, `signal_strength`,
/// `signed_value`, `body_location_x/y/z` and the pseudo-somatosensory flag.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyMapRow {
    /// Body region.
    pub region: String,
    /// Modality.
    pub modality: Modality,
    /// |signed_value|.
    pub signal_strength: f32,
    /// Signed value: sensory values are ≥ 0; emotions are DE < 0 or SE > 0.
    pub signed_value: f32,
    /// Location on the body (metres in a body frame: x forward, y left, z up).
    pub location: [f32; 3],
    /// True for pseudo-somatosensory (emotion) rows, false for genuine senses.
    pub pseudo: bool,
}

/// A nominal body-frame location for a region name (x forward, y left, z up).
pub fn region_location(region: &str) -> [f32; 3] {
    match region {
        "head" | "eyes" => [0.05, 0.0, 0.1],
        "throat" => [0.03, 0.0, 0.07],
        "chest" | "thorax" => [0.0, 0.0, 0.05],
        "gut" | "epigastrium" => [-0.01, 0.0, 0.03],
        "front" => [0.05, 0.0, 0.0],
        "rear" => [-0.05, 0.0, 0.0],
        "hand" => [0.04, 0.04, 0.04],
        "foot" => [0.0, 0.02, -0.05],
        "underside" => [0.0, 0.0, -0.02],
        "wheels" => [0.0, 0.05, -0.02],
        _ => [0.0, 0.0, 0.0],
    }
}

/// The Body Map: the single table the executive reads. Emotion rows come first, one per
/// drive in drive order; sense rows follow for every sensory channel above threshold.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyMap {
    rows: Vec<BodyMapRow>,
    emotion_rows: usize,
}

impl BodyMap {
    /// Rebuild the map in place (reusing its storage).
    pub(crate) fn rebuild<'a>(
        &mut self,
        emotions: impl Iterator<Item = (&'a str, f32)>,
        senses: impl Iterator<Item = (&'a str, Modality, f32)>,
    ) {
        let mut n = 0;
        let put = |rows: &mut Vec<BodyMapRow>, n: usize, region: &str, modality, value: f32, pseudo| {
            if n < rows.len() {
                let r = &mut rows[n];
                if r.region != region {
                    r.region.clear();
                    r.region.push_str(region);
                    r.location = region_location(region);
                }
                r.modality = modality;
                r.signal_strength = value.abs();
                r.signed_value = value;
                r.pseudo = pseudo;
            } else {
                rows.push(BodyMapRow {
                    region: region.to_string(),
                    modality,
                    signal_strength: value.abs(),
                    signed_value: value,
                    location: region_location(region),
                    pseudo,
                });
            }
        };
        for (region, value) in emotions {
            put(&mut self.rows, n, region, Modality::Interoceptive, value, true);
            n += 1;
        }
        self.emotion_rows = n;
        for (region, modality, value) in senses {
            put(&mut self.rows, n, region, modality, value, false);
            n += 1;
        }
        self.rows.truncate(n);
    }

    /// Every row.
    pub fn rows(&self) -> &[BodyMapRow] {
        &self.rows
    }

    /// The signed emotion values, one per drive, as the executive reads them.
    pub fn emotion_values(&self) -> impl ExactSizeIterator<Item = f32> + '_ {
        self.rows[..self.emotion_rows].iter().map(|r| r.signed_value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq6_deprivation_is_negated_error() {
        assert_eq!(deprivation_emotion(0.0), 0.0);
        assert_eq!(deprivation_emotion(0.7), -0.7);
        assert_eq!(deprivation_emotion(1.3), -1.0, "clipped to −1");
    }

    #[test]
    fn eq7_satiation_is_normalised_recovery_rate() {
        assert_eq!(satiation_emotion(0.01, 0.02), 0.0, "rising ES gives no SE");
        assert_eq!(satiation_emotion(-0.01, 0.02), 0.5);
        assert_eq!(satiation_emotion(-0.05, 0.02), 1.0, "clipped to 1");
    }

    #[test]
    fn eq8_signed_value_switches_with_the_derivative() {
        let e = emotion(0.6, 0.5, 0.1, 0.2, false);
        assert_eq!(e.signed, -0.6, "rising: D = DE");
        let e = emotion(0.5, 0.5, 0.1, 0.2, false);
        assert_eq!(e.signed, -0.5, "flat (dES/dt = 0) counts as deprivation");
        let e = emotion(0.4, 0.5, 0.0, 0.2, false);
        assert!((e.signed - 0.5).abs() < 1e-6, "falling by 0.1 of max 0.2: D = SE = 0.5");
        assert!(e.satiation_event);
        let e = emotion(0.3, 0.4, -0.1, 0.2, false);
        assert!(!e.satiation_event, "second falling cycle is not a new event");
        let e = emotion(0.4, 0.5, 0.0, 0.2, true);
        assert!((e.signed - 0.6).abs() < 1e-6, "S1.5 complement: SE = 1 − ES");
    }

    #[test]
    fn an_imperceptible_fall_leaves_the_drive_deprived() {
        // Hunger at 0.97 whose coupled ES creeps down by 1e-5 a cycle (ES_dot_max 0.025).
        let creep = emotion(0.96999, 0.97, -1e-5, 0.025, false);
        assert!(
            creep.signed > 0.0 && creep.signed < 0.001,
            "Eq. 8 as written: {creep:?}"
        );
        let felt = perceived_emotion(0.96999, 0.97, -1e-5, 0.025, false, 0.01);
        assert_eq!(felt.signed, felt.deprivation);
        assert!(!felt.satiation_event && felt.satiation == 0.0);
        // Eating after the creep: a perceptible fall is a satiation event, which Eq. 28 as
        // written misses (dES/dt was already negative).
        let eat = perceived_emotion(0.945, 0.96999, -1e-5, 0.025, false, 0.01);
        assert!(eat.satiation_event && eat.signed > 0.9, "{eat:?}");
        assert!(!emotion(0.945, 0.96999, -1e-5, 0.025, false).satiation_event);
        // At 0 the two are the same function.
        for (es, prev, dp) in [
            (0.4, 0.5, 0.0),
            (0.5, 0.5, 0.1),
            (0.3, 0.4, -0.1),
            (0.96999, 0.97, -1e-5),
        ] {
            assert_eq!(
                perceived_emotion(es, prev, dp, 0.2, false, 0.0),
                emotion(es, prev, dp, 0.2, false)
            );
            assert_eq!(
                perceived_emotion(es, prev, dp, 0.2, true, 0.0),
                emotion(es, prev, dp, 0.2, true)
            );
        }
    }

    #[test]
    fn eq28_satiation_event_detection() {
        assert!(is_satiation_event(-0.1, 0.0));
        assert!(is_satiation_event(-0.1, 0.2));
        assert!(!is_satiation_event(-0.1, -0.1));
        assert!(!is_satiation_event(0.0, 0.1));
    }

    #[test]
    fn body_map_orders_emotions_then_senses_and_flags_them() {
        let mut bm = BodyMap::default();
        bm.rebuild(
            [("gut", -0.5f32), ("throat", 0.2)].into_iter(),
            [("eyes", Modality::Visual, 0.9f32)].into_iter(),
        );
        assert_eq!(bm.rows().len(), 3);
        assert!(bm.rows()[0].pseudo && bm.rows()[1].pseudo && !bm.rows()[2].pseudo);
        assert_eq!(bm.emotion_values().collect::<Vec<_>>(), vec![-0.5, 0.2]);
        assert_eq!(bm.rows()[0].signal_strength, 0.5);
        bm.rebuild([("gut", -0.1f32)].into_iter(), std::iter::empty());
        assert_eq!(bm.rows().len(), 1);
    }
}
