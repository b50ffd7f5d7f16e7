//! Invariants as property tests: over random drive trajectories and random cycles of the
//! full Troopy body plan, every ES, D, AS, GF, BSOR, Focus, IF and CS stays in its range.

use proptest::prelude::*;
use xmmm_core::association::AssociationId;
use xmmm_core::presets::{self, Bonding};
use xmmm_core::world::{ChannelSpec, Modality, MotorAction, NoTutor, Percept, PerceptSpec, Tutor};
use xmmm_core::{Agent, Params};

/// The channel names Troopy's body plan binds to, without the simulator.
fn troopy_like() -> PerceptSpec {
    let mut sensory = Vec::new();
    for ray in 0..3 {
        for colour in ["red", "green", "blue", "black"] {
            sensory.push(ChannelSpec::new(
                format!("camera.{ray}.{colour}"),
                colour,
                Modality::Visual,
                "eyes",
            ));
        }
    }
    for floor in ["grey", "green", "black"] {
        sensory.push(
            ChannelSpec::new(format!("floor.{floor}"), floor, Modality::Tactile, "underside").with_threshold(0.5),
        );
    }
    let body = [
        "body.intake.food",
        "body.intake.water",
        "body.nociception.front",
        "body.nociception.rear",
        "body.temperature",
        "body.exertion",
        "body.rest",
        "body.toxin",
        "body.contact.bonding",
    ]
    .into_iter()
    .map(|n| ChannelSpec::new(n, n, Modality::Interoceptive, "gut"))
    .collect();
    PerceptSpec { sensory, body }
}

struct RandomTutor(u32);

impl Tutor for RandomTutor {
    fn guide(&mut self, _: &str, urgency: f32) -> Option<MotorAction> {
        self.0 = self.0.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        (urgency > 0.3 && self.0.is_multiple_of(3))
            .then(|| MotorAction::ALL[(self.0 >> 8) as usize % MotorAction::ALL.len()])
    }
}

fn in_range(x: f32, lo: f32, hi: f32) -> bool {
    x.is_finite() && x >= lo - 1e-6 && x <= hi + 1e-6
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn every_bounded_quantity_stays_in_range(
        seed in any::<u64>(),
        bonding in prop_oneof![Just(Bonding::Naturalistic), Just(Bonding::Dominant)],
        // Piecewise-constant random trajectories: (hold cycles, sensory level, body levels).
        segments in prop::collection::vec((1usize..40, 0.0f32..1.0, prop::collection::vec(0.0f32..1.0, 9)), 5..25),
        tutor_on in any::<bool>(),
    ) {
        let spec = troopy_like();
        let p = Params { decay_period_cycles: 7, ..Params::default() };
        let mut agent = Agent::new(p.clone(), presets::troopy(bonding), spec.clone(), seed).unwrap();
        let mut cycle = 0u64;
        for (k, (hold, level, body)) in segments.iter().enumerate() {
            let sensory: Vec<f32> = (0..spec.sensory.len()).map(|i| if (i + k) % 3 == 0 { *level } else { level * 0.3 }).collect();
            let percept = Percept { sensory, body: body.clone() };
            for _ in 0..*hold {
                let rec = if tutor_on {
                    agent.step(&percept, &mut RandomTutor(cycle as u32)).unwrap().clone()
                } else {
                    agent.step(&percept, &mut NoTutor).unwrap().clone()
                };
                cycle += 1;
                for d in &rec.drives {
                    prop_assert!(in_range(d.es, 0.0, 1.0), "ES {}", d.es);
                    prop_assert!(in_range(d.d, -1.0, 1.0), "D {}", d.d);
                }
                prop_assert!(in_range(rec.stress, 0.0, 1.0));
                prop_assert!(in_range(rec.gut_feel, -1.0, 1.0));
                prop_assert!(in_range(rec.bsor.activation, 0.0, 1.0));
                if let Some((m, _)) = rec.bsor.in_force { prop_assert!(in_range(m, 0.0, 1.0)); }
                prop_assert!(in_range(rec.focus, 0.0, 1.0));
                prop_assert!(in_range(rec.theta, 0.0, 1.0));
                prop_assert!(in_range(rec.cs_eff, 0.0, 1.0));
                for u in &rec.if_updates {
                    prop_assert!(in_range(u.old, 0.0, 1.0) && in_range(u.new, 0.0, 1.0));
                }
                for &(_, cs) in &rec.cs_updates {
                    prop_assert!(in_range(cs, 0.0, p.cs_max));
                }
                for (_, score) in &rec.tc {
                    prop_assert!(in_range(*score, 0.0, 1.0));
                }
            }
        }
        let view = agent.view();
        let db = agent.associations();
        for j in 0..db.len() {
            let id = AssociationId(j as u32);
            prop_assert!(in_range(view.impact(id), 0.0, 1.0));
            prop_assert!(in_range(db.correlation_sensitivity(id), 0.0, p.cs_max.max(p.cs_default)));
            prop_assert!(in_range(db.autonomic(id), -1.0, 1.0));
            for e in db.emotions(id) { prop_assert!(in_range(*e, -1.0, 1.0)); }
        }
    }
}

#[test]
fn non_finite_percepts_are_rejected_with_the_channel_name() {
    let spec = troopy_like();
    let mut agent = Agent::new(
        Params::default(),
        presets::troopy(Bonding::Naturalistic),
        spec.clone(),
        1,
    )
    .unwrap();
    let mut percept = Percept {
        sensory: vec![0.0; spec.sensory.len()],
        body: vec![0.0; spec.body.len()],
    };
    percept.body[4] = f32::NAN;
    let err = agent.step(&percept, &mut NoTutor).unwrap_err().to_string();
    assert!(err.contains("body.temperature") && err.contains("NaN"), "{err}");
    let short = Percept {
        sensory: vec![0.0; 3],
        body: vec![0.0; spec.body.len()],
    };
    let err = agent.step(&short, &mut NoTutor).unwrap_err().to_string();
    assert!(err.contains("3 sensory values"), "{err}");
}

#[test]
fn unknown_channel_in_a_body_plan_is_named_at_construction() {
    let mut spec = troopy_like();
    spec.body.retain(|c| c.name != "body.intake.water");
    let err = Agent::new(Params::default(), presets::troopy(Bonding::Naturalistic), spec, 1)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("thirst") && err.contains("body.intake.water"), "{err}");
}
