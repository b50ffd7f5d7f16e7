//! Behavioural tests of the Troopy and Simmy worlds: camera, floor sensor, wheels, buttons,
//! body channels, determinism, the percept spec.

use std::f32::consts::FRAC_PI_2;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use xmmm_core::world::MotorAction;
use xmmm_sim::{
    CAMERA_PALETTE, Colour, GeneratorConfig, SimWorld, World, WorldConfig, WorldEvent, WorldKind, random_command,
};

fn sensory(w: &SimWorld, name: &str) -> f32 {
    w.sensory_value(name)
        .unwrap_or_else(|| panic!("no sensory channel {name}"))
}

fn body(w: &SimWorld, name: &str) -> f32 {
    w.body_value(name).unwrap_or_else(|| panic!("no body channel {name}"))
}

fn step(w: &mut SimWorld, a: MotorAction) -> xmmm_sim::Step {
    w.step(&a.command())
}

#[test]
fn centre_ray_sees_the_red_button_at_the_expected_distance() {
    let mut w = SimWorld::troopy();
    let layout = w.layout().clone();
    let b = &layout.objects[layout.object_index("button_red").unwrap()];
    let face = b.y - b.size.unwrap()[1] / 2.0;
    let r = layout.robot.radius;
    let range = layout.camera.range;
    let d = 0.2;
    w.place_robot(b.x, face - d - r, FRAC_PI_2);
    let centre = layout.camera.rays / 2;
    let v = sensory(&w, &format!("camera.{centre}.red"));
    assert!((v - (1.0 - d / range)).abs() < 1e-3, "centre ray red = {v}");
    for c in CAMERA_PALETTE {
        if c != Colour::Red {
            assert_eq!(sensory(&w, &format!("camera.{centre}.{c}")), 0.0, "{c}");
        }
    }
    for ray in (0..layout.camera.rays).filter(|&i| i != centre) {
        assert_eq!(sensory(&w, &format!("camera.{ray}.red")), 0.0, "ray {ray}");
    }
    // Turn to face the wall instead: the centre ray sees grey, not red.
    w.place_robot(0.0, 0.0, -FRAC_PI_2);
    assert_eq!(sensory(&w, &format!("camera.{centre}.red")), 0.0);
    let grey = sensory(&w, &format!("camera.{centre}.grey"));
    let expected = 1.0 - (layout.arena.radius.unwrap() - r) / range;
    assert!(
        (grey - expected).abs() < 0.01,
        "wall grey = {grey}, expected {expected}"
    );
}

#[test]
fn floor_sensor_reads_the_floor_under_the_robot() {
    let mut w = SimWorld::troopy();
    let l = w.layout().clone();
    let at = |name: &str| {
        let o = &l.objects[l.object_index(name).unwrap()];
        (o.x, o.y, o.angle_deg.to_radians())
    };
    let (x, y, a) = at("pain_band");
    w.place_robot(x, y, a);
    assert_eq!(sensory(&w, "floor.black"), 1.0);
    assert_eq!(sensory(&w, "floor.grey"), 0.0);
    assert_eq!(body(&w, "body.nociception.front"), 1.0);
    assert_eq!(body(&w, "body.nociception.rear"), 1.0);
    let (x, y, _) = at("feeder_contact");
    w.place_robot(x, y, 0.0);
    assert_eq!(sensory(&w, "floor.green"), 1.0);
    assert_eq!(body(&w, "body.contact.bonding"), 1.0);
    assert_eq!(body(&w, "body.nociception.front"), 0.0);
    let (x, y, _) = at("warm_zone");
    w.place_robot(x, y, 0.0);
    assert_eq!(sensory(&w, "floor.orange"), 1.0);
    assert_eq!(body(&w, "body.temperature"), 0.9);
    let (x, y, _) = at("cold_zone");
    w.place_robot(x, y, 0.0);
    assert_eq!(sensory(&w, "floor.cyan"), 1.0);
    assert_eq!(body(&w, "body.temperature"), 0.1);
    w.place_robot(0.0, 0.0, 0.0);
    assert_eq!(sensory(&w, "floor.grey"), 1.0);
    for c in ["green", "black", "orange", "cyan", "white"] {
        assert_eq!(sensory(&w, &format!("floor.{c}")), 0.0, "{c}");
    }
    assert_eq!(body(&w, "body.temperature"), 0.5);
    assert_eq!(body(&w, "body.contact.bonding"), 0.0);
}

/// A point just off the pain band's north-west edge (half the robot over it) and the direction
/// pointing away from the band across that edge.
fn off_the_band_edge(w: &SimWorld) -> (f32, f32, f32) {
    let l = w.layout();
    let band = &l.objects[l.object_index("pain_band").unwrap()];
    let n = (band.angle_deg + 90.0).to_radians();
    let off = band.size.unwrap()[1] / 2.0 + 0.5 * l.robot.radius - 0.01;
    (band.x + off * n.cos(), band.y + off * n.sin(), n)
}

#[test]
fn only_the_front_half_over_the_pain_band_hurts_the_front() {
    let mut w = SimWorld::troopy();
    // Band is rotated 45°; its short axis points at 135°. Stand just off its edge, facing it.
    let (x, y, n) = off_the_band_edge(&w);
    w.place_robot(x, y, n + std::f32::consts::PI);
    assert_eq!(body(&w, "body.nociception.front"), 1.0);
    assert_eq!(body(&w, "body.nociception.rear"), 0.0);
}

/// Seed 1's free arm, cycles 33,110–33,410, and seed 143 of the navigation protocol, trial 7
/// (docs/experiments.md): the rear over the pain band, the wall in front. Withdraw drove
/// forward into the wall, which lifted the rear off the band; the next Withdraw, with nothing
/// hurting, backed onto the band again, and a learned `withdraw` repeated the two for hundreds
/// of cycles. Now a withdrawal keeps moving away from rear pain for a few cycles after it, and
/// turns on the spot while something blocks the front.
#[test]
fn withdrawing_with_the_rear_in_pain_and_the_wall_in_front_leaves_the_band() {
    let mut w = SimWorld::troopy();
    w.place_robot(0.31, -0.39, (-4f32).to_radians());
    step(&mut w, MotorAction::Stop);
    assert_eq!(body(&w, "body.nociception.rear"), 1.0);
    assert_eq!(body(&w, "body.nociception.front"), 0.0);
    assert!(w.contacts().iter().any(|c| c.is_front()), "the wall touches the front");
    let off = |w: &SimWorld| body(w, "body.nociception.rear") == 0.0 && body(w, "body.nociception.front") == 0.0;
    let left = (1..=40).find(|_| {
        step(&mut w, MotorAction::Withdraw);
        off(&w)
    });
    let stayed = left.is_some()
        && (0..20).all(|_| {
            step(&mut w, MotorAction::Withdraw);
            off(&w)
        });
    assert!(
        left.is_some() && stayed,
        "left the band at {left:?}, stayed off for 20 cycles: {stayed}; pose {:?}",
        w.pose()
    );
}

/// Only the rear in pain and a solid seen ahead on the right: the withdrawal drives forward
/// and turns left, away from it. (Its wheel speeds once mirrored the reverse branch's, and a
/// forward arc with the same wheel ordering turns the other way, toward the object.)
#[test]
fn a_forward_withdrawal_turns_away_from_what_it_sees() {
    let mut w = SimWorld::troopy();
    // Just past the band's north-west edge, facing away from it, the rear over it.
    let (x, y, n) = off_the_band_edge(&w);
    // The water source 0.3 m ahead, 20° to the right.
    let b = n - 20f32.to_radians();
    w.move_object("water", x + 0.3 * b.cos(), y + 0.3 * b.sin(), 0.0)
        .unwrap();
    w.place_robot(x, y, n);
    step(&mut w, MotorAction::Stop);
    assert_eq!(body(&w, "body.nociception.rear"), 1.0);
    assert_eq!(body(&w, "body.nociception.front"), 0.0);
    assert!(w.contacts().is_empty());
    let right_rays = (4..7).any(|ray| sensory(&w, &format!("camera.{ray}.white")) > 0.0);
    assert!(right_rays, "the water is seen on the right");
    let h0 = w.pose().heading;
    step(&mut w, MotorAction::Withdraw);
    let p = w.pose();
    let turned = (p.heading - h0 + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    let ahead = (p.x - x) * n.cos() + (p.y - y) * n.sin();
    assert!(
        turned > 0.0 && ahead > 0.0,
        "turned {:.1}° (left is positive), moved {ahead:.3} m ahead",
        turned.to_degrees()
    );
}

#[test]
fn wheels_move_and_turn_the_body_as_commanded() {
    let mut w = SimWorld::troopy();
    w.place_robot(0.0, 0.0, 0.0);
    for _ in 0..10 {
        step(&mut w, MotorAction::Forward);
    }
    let p = w.pose();
    let speed = w.layout().robot.max_wheel_speed;
    assert!((p.x - speed * 1.0).abs() < 0.01, "forward x = {}", p.x);
    assert!(p.y.abs() < 1e-3 && p.heading.abs() < 1e-3);
    assert_eq!(body(&w, "body.exertion"), 1.0);
    assert_eq!(body(&w, "body.rest"), 0.0);
    assert_eq!(sensory(&w, "proprio.left_wheel"), 1.0);

    let h0 = w.pose().heading;
    step(&mut w, MotorAction::TurnLeft);
    let h1 = w.pose().heading;
    assert!(h1 > h0 + 0.05, "turn left {h0} -> {h1}");
    assert!((w.pose().x - p.x).abs() < 1e-3, "turning on the spot");
    step(&mut w, MotorAction::TurnRight);
    step(&mut w, MotorAction::TurnRight);
    assert!(w.pose().heading < h1 - 0.1);

    let before = w.pose();
    step(&mut w, MotorAction::Stop);
    assert_eq!(w.pose(), before);
    assert_eq!(body(&w, "body.rest"), 1.0);
    assert_eq!(body(&w, "body.exertion"), 0.0);
    assert_eq!(sensory(&w, "proprio.left_wheel"), 0.5);

    let before = w.pose();
    step(&mut w, MotorAction::Reverse);
    let after = w.pose();
    let along = (after.x - before.x) * before.heading.cos() + (after.y - before.y) * before.heading.sin();
    assert!(along < -0.005, "reverse moved {along}");
}

#[test]
fn the_wall_stops_the_robot() {
    let mut w = SimWorld::troopy();
    w.place_robot(0.0, 0.0, -FRAC_PI_2);
    let mut bumped = false;
    for _ in 0..100 {
        let s = step(&mut w, MotorAction::Forward);
        bumped |= s
            .info
            .events
            .iter()
            .any(|e| matches!(e, WorldEvent::Bumped { object, front: true } if object == "wall"));
    }
    let p = w.pose();
    let r = (p.x * p.x + p.y * p.y).sqrt();
    assert!(r < 0.56 - 0.06 + 0.005, "inside the wall, r = {r}");
    assert!(r > 0.56 - 0.06 - 0.02, "against the wall, r = {r}");
    assert!(bumped);
    assert_eq!(sensory(&w, "bump.front"), 1.0);
    assert_eq!(sensory(&w, "bump.rear"), 0.0);
}

fn press_button(w: &mut SimWorld, colour: &str, cycles: usize) -> (bool, Vec<WorldEvent>) {
    let l = w.layout().clone();
    let b = &l.objects[l.object_index(&format!("button_{colour}")).unwrap()];
    let face = b.y - b.size.unwrap()[1] / 2.0;
    w.place_robot(b.x, face - l.robot.radius - 0.001, FRAC_PI_2);
    let mut food = false;
    let mut events = Vec::new();
    for _ in 0..cycles {
        let s = step(w, MotorAction::Press);
        food |= w.body_value("body.intake.food") == Some(1.0);
        events.extend(s.info.events);
    }
    (food, events)
}

#[test]
fn the_rewarding_button_dispenses_food_and_can_be_changed_mid_run() {
    let mut w = SimWorld::troopy();
    assert_eq!(w.layout().buttons.rewarding, Some(Colour::Red));
    let (food, events) = press_button(&mut w, "red", 3);
    assert!(food, "red is rewarding");
    assert!(events.contains(&WorldEvent::PressedButton {
        colour: Colour::Red,
        rewarding: true
    }));
    // Dispensing lasts a few cycles, then stops.
    for _ in 0..10 {
        step(&mut w, MotorAction::Stop);
    }
    assert_eq!(body(&w, "body.intake.food"), 0.0);

    let (food, events) = press_button(&mut w, "green", 3);
    assert!(!food, "green is not rewarding");
    assert!(events.contains(&WorldEvent::PressedButton {
        colour: Colour::Green,
        rewarding: false
    }));

    w.set_rewarding_button(Some(Colour::Green)).unwrap();
    let (food, _) = press_button(&mut w, "green", 3);
    assert!(food, "green rewards after the change");
    for _ in 0..10 {
        step(&mut w, MotorAction::Stop);
    }
    let (food, _) = press_button(&mut w, "red", 3);
    assert!(!food, "red no longer rewards");
    assert!(w.set_rewarding_button(Some(Colour::Brown)).is_err());
}

#[test]
fn touching_food_water_and_feeder_sets_intake() {
    let mut w = SimWorld::troopy();
    let l = w.layout().clone();
    let r = l.robot.radius;
    for (name, channel) in [("food", "body.intake.food"), ("water", "body.intake.water")] {
        let o = &l.objects[l.object_index(name).unwrap()];
        w.place_robot(o.x - o.radius.unwrap() - r - 0.01, o.y, 0.0);
        assert_eq!(body(&w, channel), 0.0);
        for _ in 0..5 {
            step(&mut w, MotorAction::Press);
        }
        assert_eq!(body(&w, channel), 1.0, "{name}");
    }
    let zone = &l.objects[l.object_index("feeder_contact").unwrap()];
    w.place_robot(zone.x, zone.y, 0.0);
    step(&mut w, MotorAction::Stop);
    assert_eq!(body(&w, "body.intake.food"), 0.0);
    w.set_feeder_also_food(true);
    step(&mut w, MotorAction::Stop);
    assert_eq!(body(&w, "body.intake.food"), 1.0);
}

#[test]
fn moving_an_object_moves_what_the_camera_sees() {
    let mut w = SimWorld::troopy();
    w.place_robot(0.0, 0.0, 0.0);
    let centre = w.layout().camera.rays / 2;
    assert_eq!(sensory(&w, &format!("camera.{centre}.brown")), 0.0);
    w.move_object("food", 0.3, 0.0, 0.0).unwrap();
    assert!(sensory(&w, &format!("camera.{centre}.brown")) > 0.5);
    assert!(w.move_object("food", 2.0, 0.0, 0.0).is_err());
    assert!(w.move_object("nothing", 0.0, 0.0, 0.0).is_err());
}

fn trace(w: &mut SimWorld, seed: u64, steps: usize) -> Vec<xmmm_core::world::Percept> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = vec![w.reset(seed)];
    for _ in 0..steps {
        out.push(w.step(&random_command(&mut rng)).observation);
    }
    out
}

#[test]
fn same_seed_same_percepts() {
    let cfg = WorldConfig {
        randomise_start: true,
        ..WorldConfig::default()
    };
    let mut a = SimWorld::new(xmmm_sim::Layout::troopy_default(), cfg.clone()).unwrap();
    let mut b = SimWorld::new(xmmm_sim::Layout::troopy_default(), cfg).unwrap();
    let ta = trace(&mut a, 7, 400);
    let tb = trace(&mut b, 7, 400);
    assert_eq!(ta, tb);
    // Reset and replay on the same world.
    assert_eq!(trace(&mut a, 7, 400), ta);
    // A different seed differs (start pose and actions).
    assert_ne!(trace(&mut a, 8, 400), ta);
    // Something actually happened.
    assert!(ta.windows(2).any(|p| p[0].sensory != p[1].sensory));
}

#[test]
fn generated_worlds_are_deterministic_per_seed() {
    let mut a = SimWorld::generated(WorldKind::Troopy, GeneratorConfig::default(), WorldConfig::default()).unwrap();
    let mut b = SimWorld::generated(WorldKind::Troopy, GeneratorConfig::default(), WorldConfig::default()).unwrap();
    let ta = trace(&mut a, 3, 300);
    let ha = a.layout().content_hash();
    assert_eq!(trace(&mut b, 3, 300), ta);
    assert_eq!(b.layout().content_hash(), ha);
    trace(&mut b, 4, 1);
    assert_ne!(b.layout().content_hash(), ha);
}

#[test]
fn truncation_and_termination_follow_the_config() {
    let cfg = WorldConfig {
        max_cycles: Some(5),
        terminate_when: xmmm_sim::TerminateWhen::AteFood,
        ..WorldConfig::default()
    };
    let mut w = SimWorld::new(xmmm_sim::Layout::troopy_default(), cfg).unwrap();
    w.reset(0);
    for i in 1..=5 {
        let s = step(&mut w, MotorAction::Stop);
        assert_eq!(s.truncated, i == 5);
        assert!(!s.terminated);
        assert_eq!(s.info.cycle, i);
        assert!((s.info.time - 0.1 * i as f64).abs() < 1e-6);
    }
    let (food, _) = press_button(&mut w, "red", 2);
    assert!(food);
    let s = step(&mut w, MotorAction::Stop);
    assert!(s.terminated);
}

#[test]
fn percept_spec_is_complete_and_in_range() {
    for mut w in [SimWorld::troopy(), SimWorld::simmy()] {
        let spec = w.percept_spec().clone();
        let mut names: Vec<_> = spec.sensory.iter().chain(&spec.body).map(|c| c.name.clone()).collect();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "unique channel names");
        for c in spec.sensory.iter().chain(&spec.body) {
            assert!(!c.description.is_empty(), "{}", c.name);
        }
        for c in spec.sensory.iter().filter(|c| c.name.starts_with("camera.")) {
            let colour = c.name.rsplit('.').next().unwrap();
            assert!(c.description.contains(colour), "{}: {}", c.name, c.description);
            assert!(
                ["left", "right", "ahead"].iter().any(|d| c.description.contains(d)),
                "{}: {}",
                c.name,
                c.description
            );
        }
        assert_eq!(spec.sensory.len(), 7 * 8 + 6 + 2 + 4);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        w.reset(11);
        for _ in 0..500 {
            let s = w.step(&random_command(&mut rng));
            assert_eq!(s.observation.sensory.len(), spec.sensory.len());
            assert_eq!(s.observation.body.len(), spec.body.len());
            for (v, c) in s.observation.sensory.iter().zip(&spec.sensory) {
                assert!((0.0..=1.0).contains(v), "{} = {v}", c.name);
            }
            for (v, c) in s.observation.body.iter().zip(&spec.body) {
                assert!((0.0..=1.0).contains(v), "{} = {v}", c.name);
            }
            let floor: f32 = s.observation.sensory[56..62].iter().sum();
            assert_eq!(floor, 1.0, "floor one-hot");
        }
    }
}

#[test]
fn body_channel_names_are_the_contract() {
    let troopy: Vec<_> = SimWorld::troopy()
        .percept_spec()
        .body
        .iter()
        .map(|c| c.name.clone())
        .collect();
    assert_eq!(
        troopy,
        [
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
    );
    let simmy: Vec<_> = SimWorld::simmy()
        .percept_spec()
        .body
        .iter()
        .map(|c| c.name.clone())
        .collect();
    assert_eq!(
        simmy,
        [
            "body.intake.food",
            "body.intake.water",
            "body.temperature",
            "body.nociception.hand",
            "body.nociception.foot",
            "body.exertion",
            "body.rest",
            "body.toxin",
            "body.contact.person",
        ]
    );
}

#[test]
fn simmy_props_act_on_the_body() {
    let mut w = SimWorld::simmy();
    let l = w.layout().clone();
    let r = l.robot.radius;
    let approach = |w: &mut SimWorld, name: &str| {
        let o = &l.objects[l.object_index(name).unwrap()];
        let half = o.radius.unwrap_or_else(|| o.size.unwrap()[0] / 2.0);
        w.place_robot(o.x - half - r - 0.01, o.y, 0.0);
        for _ in 0..5 {
            w.step(&MotorAction::Press.command());
        }
    };
    approach(&mut w, "stove");
    assert_eq!(body(&w, "body.nociception.hand"), 1.0);
    approach(&mut w, "person");
    assert_eq!(body(&w, "body.contact.person"), 1.0);
    assert_eq!(body(&w, "body.nociception.hand"), 0.0);
    approach(&mut w, "sink");
    assert_eq!(body(&w, "body.intake.water"), 1.0);
    approach(&mut w, "fruit");
    assert_eq!(body(&w, "body.intake.food"), 1.0);
    assert_eq!(body(&w, "body.toxin"), 0.0);
    approach(&mut w, "spoiled_food");
    assert_eq!(body(&w, "body.intake.food"), 1.0);
    assert!(body(&w, "body.toxin") > 0.3);
    let sharp = &l.objects[l.object_index("sharp_object").unwrap()];
    w.place_robot(sharp.x, sharp.y, 0.0);
    assert_eq!(body(&w, "body.nociception.foot"), 1.0);
    assert_eq!(sensory(&w, "floor.black"), 1.0);
    let bed = &l.objects[l.object_index("bed").unwrap()];
    w.place_robot(bed.x, bed.y, 0.0);
    assert_eq!(sensory(&w, "floor.white"), 1.0);
    let warm = &l.objects[l.object_index("heater_warmth").unwrap()];
    w.place_robot(warm.x, warm.y, 0.0);
    assert_eq!(body(&w, "body.temperature"), 0.9);
}
