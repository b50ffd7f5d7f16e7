//! Behavioural tests of the whole logic loop in a scripted corridor world (no physics):
//! the list — contextual selection by drive (Eq. 16), RBP's buffer (Eq. 18),
//! CS relaxation and tightening (M5.4), the threading lesion dissociation (S1 §5.5) and
//! determinism.

mod common;

use common::{LineWorld, agent, run};
use xmmm_core::agent::IfCause;
use xmmm_core::linking::ThreadingMode;
use xmmm_core::motion::ActionSource;
use xmmm_core::world::MotorAction;
use xmmm_core::{AssociationId, Params};

/// Train: tutor leads a hungry agent to food at place `food` and it eats.
fn trained(params: Params, food: usize, seed: u64) -> (xmmm_core::Agent, LineWorld) {
    let mut world = LineWorld::new(8, 2, Some(food), Some(0));
    let mut a = agent(params, &world, 0.8, 0.0, seed);
    let recs = run(&mut a, &mut world, 40, true);
    assert!(
        recs.iter().any(|r| r.rbp.is_some()),
        "training produced a satiation event"
    );
    (a, world)
}

fn first_learned(recs: &[xmmm_core::CycleRecord]) -> Option<(usize, MotorAction)> {
    recs.iter()
        .enumerate()
        .find_map(|(i, r)| matches!(r.source, ActionSource::Learned { .. }).then_some((i, r.action)))
}

#[test]
fn eq16_learned_action_is_selected_when_hungry_but_not_when_thirsty() {
    let (a, _) = trained(Params::default(), 5, 1);
    let state = a.state().clone();

    // Hungry again at the food place, tutor off: the learned association supplies Press.
    let mut hungry = agent(Params::default(), &LineWorld::new(8, 5, Some(5), Some(0)), 0.8, 0.0, 2);
    hungry.restore_state(state.clone()).unwrap();
    hungry_state(&mut hungry, 0.8, 0.0);
    let mut world = LineWorld::new(8, 5, Some(5), Some(0));
    let recs = run(&mut hungry, &mut world, 3, false);
    let (_, action) = first_learned(&recs).expect("a learned action when hungry");
    assert_eq!(action, MotorAction::Press);

    // Thirsty (not hungry) at the same place: the hunger association is not a candidate.
    let mut thirsty = agent(Params::default(), &LineWorld::new(8, 5, Some(5), Some(0)), 0.0, 0.8, 2);
    thirsty.restore_state(state).unwrap();
    hungry_state(&mut thirsty, 0.0, 0.8);
    let mut world = LineWorld::new(8, 5, Some(5), Some(0));
    let recs = run(&mut thirsty, &mut world, 3, false);
    let thirst = thirsty.drive_index("thirst").unwrap();
    assert_eq!(recs[0].prime_drive, thirst);
    assert!(
        !recs
            .iter()
            .any(|r| matches!(r.source, ActionSource::Learned { .. }) && r.action == MotorAction::Press),
        "the hunger-relieving press must not be retrieved when thirsty: {:?}",
        recs.iter().map(|r| (r.source.label(), r.action)).collect::<Vec<_>>()
    );
}

/// Set the CVs of a restored agent's hunger and thirst (proxy drives hold one CV).
fn hungry_state(a: &mut xmmm_core::Agent, hunger: f32, thirst: f32) {
    let mut s = a.state().clone();
    for (i, v) in [(0usize, hunger), (1, thirst)] {
        s.drives[i].cv[0] = v;
        s.drives[i].es = v;
        s.drives[i].es_prev = v;
        s.drives[i].des_prev = 0.0;
        s.drives[i].hold_cycles = 0;
    }
    s.previous_prime = None;
    s.bsor = Default::default();
    a.restore_state(s).unwrap();
}

#[test]
fn eq18_rbp_gives_discounted_increments_to_the_buffer_and_nothing_beyond() {
    let params = Params::default();
    let mut world = LineWorld::new(8, 0, Some(7), None);
    let mut a = agent(params.clone(), &world, 0.8, 0.0, 3);
    let mut before: Vec<f32> = Vec::new();
    let mut tb: Vec<(AssociationId, u64)> = Vec::new();
    let mut hit = None;
    for _ in 0..30 {
        let percept = world.percept();
        before = (0..a.associations().len())
            .map(|j| a.view().impact(AssociationId(j as u32)))
            .collect();
        tb = a.state().temporal_buffer.entries().collect();
        let mut tutor = common::LineTutor {
            pos: world.pos,
            food: world.food,
            water: None,
            enabled: true,
        };
        let rec = a.step(&percept, &mut tutor).unwrap().clone();
        world.act(rec.action);
        if rec.rbp.is_some() {
            hit = Some(rec);
            break;
        }
    }
    let rec = hit.expect("a satiation event");
    let se = rec.rbp.unwrap().satiation;
    assert!(se > 0.5, "eating at full intake is a strong SE: {se}");
    assert_eq!(tb.len(), params.k_tb as usize);
    let backprops: Vec<_> = rec
        .if_updates
        .iter()
        .filter(|u| u.cause == IfCause::Backpropagation)
        .collect();
    assert_eq!(backprops.len(), tb.len(), "one increment per buffered snapshot");
    let t_star = rec.cycle;
    // Walk the buffer in order, applying Eq. 18–19 to a running copy of the IFs.
    let mut expect = before.clone();
    for (u, (id, t_j)) in backprops.iter().zip(&tb) {
        assert_eq!(u.id, *id);
        let delta = params.gamma.powi((t_star - t_j) as i32) * se;
        let old = expect[id.index()];
        assert!((u.old - old).abs() < 1e-6);
        expect[id.index()] = (old + delta * (1.0 - old)).clamp(0.0, 1.0);
        assert!(
            (u.new - expect[id.index()]).abs() < 1e-6,
            "Eq. 19 for {id:?}: {} vs {}",
            u.new,
            expect[id.index()]
        );
    }
    let in_buffer: Vec<AssociationId> = tb.iter().map(|e| e.0).collect();
    for (j, &b) in before.iter().enumerate() {
        let id = AssociationId(j as u32);
        if !in_buffer.contains(&id) && id != rec.stored {
            assert_eq!(
                a.view().impact(id),
                b,
                "association {j} outside the buffer is unchanged"
            );
        }
    }
}

#[test]
fn m54_failed_partial_match_relaxes_cs_and_successful_one_tightens_it() {
    let params = Params::default();
    let (trained_agent, _) = trained(params.clone(), 5, 4);
    let state = trained_agent.state().clone();

    // At place 6, never visited, the press-at-5 association is a partial match (the place
    // codes overlap): with food there it succeeds, without it fails.
    for (food_here, expect_tighter) in [(Some(6), true), (None, false)] {
        let mut world = LineWorld::new(8, 6, food_here, Some(0));
        let mut a = agent(params.clone(), &world, 0.8, 0.0, 5);
        a.restore_state(state.clone()).unwrap();
        hungry_state(&mut a, 0.8, 0.0);
        let recs = run(&mut a, &mut world, 12, false);
        let (i, action) = first_learned(&recs).expect("a partial match is retrieved");
        assert_eq!(action, MotorAction::Press);
        assert_eq!(
            recs[i].mode,
            ThreadingMode::Directed,
            "a partial match goes through the TC"
        );
        let ActionSource::Learned { association, .. } = recs[i].source else {
            unreachable!()
        };
        let cs_before = state.db.correlation_sensitivity(association);
        // The first outcome of that execution (later wanderings may update it again).
        let cs_after = recs
            .iter()
            .find_map(|r| r.cs_updates.iter().find(|u| u.0 == association).map(|u| u.1))
            .expect("the executed partial match got an outcome within the run");
        if expect_tighter {
            assert!(
                (cs_after - (cs_before + params.cs_tighten)).abs() < 1e-6,
                "tightened: {cs_before} → {cs_after}"
            );
        } else {
            assert!(
                (cs_after - (cs_before - params.cs_relax)).abs() < 1e-6,
                "relaxed: {cs_before} → {cs_after}"
            );
        }
    }
}

#[test]
fn s1_lesion_threading_disabled_keeps_exact_matches_but_loses_partial_ones() {
    let (intact_trained, _) = trained(Params::default(), 5, 6);
    let state = intact_trained.state().clone();
    let lesioned = Params {
        threading_enabled: false,
        ..Params::default()
    };

    // High-fidelity trained context: both arms press at once (no threading needed).
    for params in [Params::default(), lesioned.clone()] {
        let mut world = LineWorld::new(8, 5, Some(5), Some(0));
        let mut a = agent(params, &world, 0.8, 0.0, 7);
        a.restore_state(state.clone()).unwrap();
        hungry_state(&mut a, 0.8, 0.0);
        let recs = run(&mut a, &mut world, 3, false);
        let (_, action) = first_learned(&recs).expect("exact match executes");
        assert_eq!(action, MotorAction::Press);
        assert!(recs.iter().any(|r| r.mode == ThreadingMode::NoThreading));
    }

    // Partially familiar context (food one place further, agent there): intact finds it by
    // trying the partial match, lesioned does not.
    let mut outcomes = Vec::new();
    for params in [Params::default(), lesioned] {
        let mut world = LineWorld::new(8, 6, Some(6), Some(0));
        let mut a = agent(params, &world, 0.8, 0.0, 8);
        a.restore_state(state.clone()).unwrap();
        hungry_state(&mut a, 0.8, 0.0);
        let recs = run(&mut a, &mut world, 80, false);
        let fed = recs.iter().any(|r| r.rbp.is_some_and(|e| e.drive == 0));
        let blocked = recs.iter().any(|r| r.threading_blocked);
        let distress = recs
            .iter()
            .any(|r| matches!(&r.source, ActionSource::Reflex { name } if name == "hunger_distress"));
        outcomes.push((fed, blocked, distress));
    }
    assert!(outcomes[0].0, "intact agent solves the partially familiar context");
    assert!(!outcomes[0].1);
    assert!(!outcomes[1].0, "lesioned agent does not");
    assert!(outcomes[1].1, "lesioned agent needed threading and lacked it");
    assert!(outcomes[1].2, "lesioned agent falls back to the hunger distress reflex");
}

#[test]
fn determinism_same_seed_same_records() {
    let go = |seed| {
        let mut world = LineWorld::new(8, 2, Some(6), Some(0));
        let mut a = agent(Params::default(), &world, 0.5, 0.3, seed);
        let recs = run(&mut a, &mut world, 300, true);
        serde_json::to_string(&recs).unwrap()
    };
    assert_eq!(go(11), go(11));
    assert_ne!(go(11), go(12), "the seed matters (exploration)");
}

struct Seeds(Vec<xmmm_core::agent::SeedAssociation>);

impl xmmm_core::agent::SeedSource for Seeds {
    fn seeds(&mut self, _: &xmmm_core::agent::SeedContext<'_>) -> Vec<xmmm_core::agent::SeedAssociation> {
        std::mem::take(&mut self.0)
    }
}

#[test]
fn seeding_clamps_impact_keeps_provenance_and_skips_malformed_seeds() {
    use xmmm_core::association::{Origin, Provenance};
    let world = LineWorld::new(8, 5, Some(5), None);
    let mut a = agent(Params::default(), &world, 0.8, 0.0, 1);
    let good = xmmm_core::agent::SeedAssociation {
        sensory: world.percept().sensory,
        drives: vec![-0.8, 0.0, 0.0, 0.0, 0.0],
        action: MotorAction::Press,
        prime_drive: 0,
        autonomic: 0.0,
        emotions: vec![0.0; 10],
        impact: 0.9,
        provenance: Some(Provenance {
            source: "test".into(),
            context: "at the food".into(),
            action: "press".into(),
            outcome: "less hungry".into(),
            confidence: 0.9,
            context_score: 1.0,
            action_score: 1.0,
        }),
    };
    let wrong_shape = xmmm_core::agent::SeedAssociation {
        sensory: vec![0.0; 3],
        ..good.clone()
    };
    let nan = xmmm_core::agent::SeedAssociation {
        impact: f32::NAN,
        ..good.clone()
    };
    assert_eq!(
        a.seed(&mut Seeds(vec![good, wrong_shape, nan])),
        1,
        "only the well-formed seed enters"
    );
    let id = AssociationId(0);
    assert_eq!(a.associations().origin(id), Origin::Seed);
    assert_eq!(
        a.associations().impact_written(id),
        0.20,
        "IF_seed clamped into [0.05, 0.20] (H2.8)"
    );
    assert_eq!(a.associations().provenance(id).unwrap().context, "at the food");
    // The seed is a retrievable prior: hungry at the food, the agent presses from it.
    let mut world = world;
    let recs = run(&mut a, &mut world, 2, false);
    assert!(matches!(recs[0].source, ActionSource::Learned { association, .. } if association == id));
}

#[test]
fn seeded_phobia_gives_immediate_withdrawal_and_does_not_extinguish() {
    // Affective template: an association formed in pain (here, any stored association).
    let mut world = LineWorld::new(8, 2, None, None);
    let mut a = agent(
        Params {
            decay_period_cycles: 1,
            ..Params::default()
        },
        &world,
        0.3,
        0.0,
        2,
    );
    run(&mut a, &mut world, 3, false);
    let template = AssociationId(0);
    // Sensory substitution: the stimulus is place 6, never visited.
    let stimulus = LineWorld::new(8, 6, None, None).percept().sensory;
    let phobia = a.seed_phobia(template, &stimulus).expect("template exists");
    assert!(!a.associations().is_modifiable(phobia));
    let mut world = LineWorld::new(8, 6, None, None);
    let recs = run(&mut a, &mut world, 200, false);
    assert!(matches!(recs[0].source, ActionSource::Phobia { association } if association == phobia));
    assert_eq!(recs[0].action, MotorAction::Withdraw);
    // 200 cycles of decay periods later, still at full strength (the non-modifiable partition).
    assert_eq!(a.view().impact(phobia), 1.0);
    assert!(
        recs.iter()
            .filter(|r| matches!(r.source, ActionSource::Phobia { .. }))
            .count()
            > 100
    );
}

#[test]
fn sleep_suppresses_motor_output_while_rbp_continues() {
    let mut world = LineWorld::new(8, 5, Some(5), None);
    let mut a = agent(Params::default(), &world, 0.8, 0.0, 3);
    // Awake, the tutor presses at the food; then asleep while still eating: no motor output,
    // but the satiation event still triggers RBP.
    let mut tutor = common::LineTutor {
        pos: 5,
        food: Some(5),
        water: None,
        enabled: true,
    };
    let rec = a.step(&world.percept(), &mut tutor).unwrap().clone();
    world.act(rec.action);
    a.set_asleep(true);
    let rec = a.step(&world.percept(), &mut tutor).unwrap().clone();
    assert_eq!(rec.source, ActionSource::Sleep);
    assert_eq!(rec.command.effector, xmmm_core::world::Effector::None);
    assert!(rec.asleep);
    assert!(rec.rbp.is_some(), "RBP runs during sleep");
}

/// A gut-feel plane that answers NaN (or ±∞) is ignored: the serial S-match sum serves, so
/// the agent's trace equals the serial agent's cycle for cycle.
#[test]
fn a_gut_feel_plane_returning_nan_is_replaced_by_the_serial_sum() {
    use xmmm_core::agent::Planes;
    use xmmm_core::seams::{AssociationView, GutFeel};
    struct Broken(u32);
    impl GutFeel for Broken {
        fn gut_feel(&mut self, _: &AssociationView<'_>, _: &[f32], _: f32) -> f32 {
            self.0 += 1;
            [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][self.0 as usize % 3]
        }
    }
    let (trained_agent, _) = trained(Params::default(), 5, 4);
    let state = trained_agent.state().clone();
    let traces: Vec<Vec<String>> = [false, true]
        .into_iter()
        .map(|broken| {
            let mut world = LineWorld::new(8, 1, Some(5), Some(0));
            let mut a = agent(Params::default(), &world, 0.8, 0.0, 9);
            a.restore_state(state.clone()).unwrap();
            if broken {
                a.set_planes(Planes {
                    gut_feel: Some(Box::new(Broken(0))),
                    ..Planes::default()
                });
            }
            run(&mut a, &mut world, 60, false)
                .iter()
                .map(|r| format!("{:?} {:?} {} {:?}", r.action, r.source, r.gut_feel, r.prime_drive))
                .collect()
        })
        .collect();
    assert!(traces[1].iter().all(|line| !line.contains("NaN")));
    assert_eq!(traces[0], traces[1]);
}

#[test]
fn proprioceptive_weight_scales_those_channels_in_the_anchor() {
    // Place 0 of the corridor declared proprioceptive; the agent stands at place 1, so the
    // percept lights places 0, 1 and 2.
    let world = LineWorld::new(8, 1, Some(5), Some(0));
    let mut percepts = world.spec();
    percepts.sensory[0].modality = xmmm_core::world::Modality::Proprioceptive;
    let stored_anchor = |w: f32| -> Vec<f32> {
        let params = Params {
            proprioceptive_weight: w,
            ..Params::default()
        };
        let mut a = xmmm_core::Agent::new(params, common::spec(0.8, 0.0), percepts.clone(), 1).unwrap();
        let rec = a
            .step(&world.percept(), &mut xmmm_core::world::NoTutor)
            .unwrap()
            .clone();
        a.associations().anchor(rec.stored)[..8].to_vec()
    };
    let (full, half, none) = (stored_anchor(1.0), stored_anchor(0.5), stored_anchor(0.0));
    assert!(full[0] > 0.0 && full[1] > 0.0 && full[2] > 0.0, "{full:?}");
    assert_eq!(none[0], 0.0, "{none:?}");
    assert!(none[1] > full[1], "the other channels take the norm: {none:?} {full:?}");
    // Place 0 and place 2 carry the same value in the percept; at 0.5 place 0 carries half.
    assert!((half[0] - 0.5 * half[2]).abs() < 1e-6 && (full[0] - full[2]).abs() < 1e-6);
}

#[test]
fn a_starving_drive_suppressed_by_a_hair_stays_prime_above_the_perceptibility_floor() {
    // Hunger saturated at 1, thirst rising 0.002 a cycle and suppressing hunger (M2.5-i,
    // α 0.05): hunger's coupled ES falls by 1e-4 a cycle, SE 0.001 of its maximum rate.
    let world = LineWorld::new(8, 1, Some(6), Some(7));
    let mut spec = common::spec(1.0, 0.2);
    spec.couplings.push(xmmm_core::drive::Coupling {
        from: "thirst".into(),
        to: "hunger".into(),
        alpha: 0.05,
    });
    let records = |perceptible: f32| -> Vec<xmmm_core::CycleRecord> {
        let params = Params {
            satiation_perceptible_se: perceptible,
            ..Params::default()
        };
        let mut a = xmmm_core::Agent::new(params, spec.clone(), world.spec(), 1).unwrap();
        let mut w = LineWorld::new(8, 1, Some(6), Some(7));
        run(&mut a, &mut w, 20, false)
    };
    let hunger = 0;
    let literal = records(0.0);
    let felt = records(0.01);
    // Eq. 8 as written: the starving drive reads a satiation and loses the prime drive.
    assert!(
        literal[1..]
            .iter()
            .all(|r| r.drives[hunger].es > 0.9 && r.drives[hunger].d > 0.0),
        "{:?}",
        literal.iter().map(|r| r.drives[hunger].d).collect::<Vec<_>>()
    );
    assert!(literal[1..].iter().all(|r| r.prime_drive != hunger));
    // Read as a perceptible fall: it stays deprived and prime (after the first cycle, where
    // the coupling's onset lowers hunger by 0.01 at once, a perceptible fall).
    assert!(
        felt[1..]
            .iter()
            .all(|r| r.drives[hunger].d < -0.9 && r.prime_drive == hunger),
        "{:?}",
        felt.iter()
            .map(|r| (r.drives[hunger].d, r.prime_drive))
            .collect::<Vec<_>>()
    );
    assert!(felt[1..].iter().all(|r| !r.satiation_events.contains(&hunger)));
}
