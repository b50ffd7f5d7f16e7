//! Virtual tutor tests: followed from the default start, the tutor brings the robot to what
//! relieves the prime drive.

use xmmm_core::world::{MotorAction, Tutor};
use xmmm_sim::{GeneratorConfig, SimWorld, SimmyTutor, TroopyTutor, TutorConfig, World, WorldConfig, WorldKind};

/// Follow the tutor for at most `cycles`; the cycle at which `channel` first reads 1.
fn follow(world: &mut SimWorld, tutor: &mut dyn Tutor, drive: &str, channel: &str, cycles: usize) -> Option<usize> {
    for i in 0..cycles {
        let action = tutor.guide(drive, 1.0).unwrap_or(MotorAction::Stop);
        world.step(&action.command());
        if world.body_value(channel) == Some(1.0) {
            return Some(i);
        }
    }
    None
}

#[test]
fn troopy_tutor_brings_the_robot_to_the_food_source() {
    let mut w = SimWorld::troopy();
    w.reset(0);
    let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
    assert_eq!(w.body_value("body.intake.food"), Some(0.0));
    let reached = follow(&mut w, &mut t, "hunger", "body.intake.food", 300);
    assert!(reached.is_some(), "tutor did not reach food; pose {:?}", w.pose());
    // Touching food, the tutor presses.
    assert_eq!(t.guide("hunger", 1.0), Some(MotorAction::Press));
}

#[test]
fn troopy_tutor_reaches_water_feeder_and_warmth() {
    for (drive, channel) in [("thirst", "body.intake.water"), ("bonding", "body.contact.bonding")] {
        let mut w = SimWorld::troopy();
        w.reset(0);
        let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
        assert!(
            follow(&mut w, &mut t, drive, channel, 400).is_some(),
            "{drive}: pose {:?}",
            w.pose()
        );
    }
    let mut w = SimWorld::troopy();
    w.reset(0);
    let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
    let mut warm = false;
    for _ in 0..400 {
        let a = t.guide("cold", 1.0).unwrap_or(MotorAction::Stop);
        w.step(&a.command());
        if w.body_value("body.temperature") == Some(0.9) {
            warm = true;
            break;
        }
    }
    assert!(warm);
    assert_eq!(
        t.guide("cold", 1.0),
        Some(MotorAction::Stop),
        "stops once on the warm zone"
    );
}

#[test]
fn tutor_uses_the_rewarding_button_when_there_is_no_food_source() {
    let mut layout = xmmm_sim::Layout::troopy_default();
    layout.objects.retain(|o| o.name != "food");
    let mut w = SimWorld::new(layout, WorldConfig::default()).unwrap();
    w.reset(0);
    let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
    assert!(
        follow(&mut w, &mut t, "hunger", "body.intake.food", 400).is_some(),
        "pose {:?}",
        w.pose()
    );
}

#[test]
fn tutor_leads_the_robot_off_the_pain_band() {
    let mut w = SimWorld::troopy();
    let l = w.layout().clone();
    let band = &l.objects[l.object_index("pain_band").unwrap()];
    w.place_robot(band.x, band.y, 0.3);
    let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
    assert_eq!(w.body_value("body.nociception.front"), Some(1.0));
    let mut left = false;
    for _ in 0..50 {
        let a = t.guide("pain_front", 1.0).unwrap_or(MotorAction::Stop);
        w.step(&a.command());
        if w.body_value("body.nociception.front") == Some(0.0) && w.body_value("body.nociception.rear") == Some(0.0) {
            left = true;
            break;
        }
    }
    assert!(left);
    assert_eq!(t.guide("pain_front", 1.0), None, "no pain, no guidance");
}

#[test]
fn tutor_is_silent_below_threshold_when_disabled_or_without_target() {
    let w = SimWorld::troopy();
    let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
    assert_eq!(t.guide("hunger", 0.1), None);
    assert!(t.guide("hunger", 0.5).is_some());
    assert_eq!(t.guide("anger", 1.0), None);
    assert_eq!(t.guide("autonomic_stress", 1.0), None);
    assert_eq!(t.guide("no_such_drive", 1.0), None);
    assert_eq!(t.guide("nausea", 1.0), Some(MotorAction::Stop));
    assert_eq!(t.guide("fatigue", 1.0), Some(MotorAction::Stop));
    t.config_mut().enabled = false;
    assert_eq!(t.guide("hunger", 1.0), None);
    assert!(SimmyTutor::new(&w, TutorConfig::default()).is_err());
}

#[test]
fn simmy_tutor_brings_the_robot_to_food_and_water() {
    for (drive, channel) in [("hunger", "body.intake.food"), ("thirst", "body.intake.water")] {
        let mut w = SimWorld::simmy();
        w.reset(0);
        let mut t = SimmyTutor::new(&w, TutorConfig::default()).unwrap();
        assert!(
            follow(&mut w, &mut t, drive, channel, 600).is_some(),
            "{drive}: pose {:?}",
            w.pose()
        );
        assert_eq!(w.body_value("body.toxin"), Some(0.0), "{drive}: not the spoiled food");
    }
}

#[test]
fn troopy_tutor_reaches_food_in_most_generated_arenas() {
    let mut w = SimWorld::generated(WorldKind::Troopy, GeneratorConfig::default(), WorldConfig::default()).unwrap();
    let mut reached = 0;
    for seed in 0..20 {
        w.reset(seed);
        let mut t = TroopyTutor::new(&w, TutorConfig::default()).unwrap();
        reached += usize::from(follow(&mut w, &mut t, "hunger", "body.intake.food", 600).is_some());
    }
    assert!(reached >= 16, "reached food in {reached}/20 generated arenas");
}

/// Seed 102 of the navigation protocol, trial 11 (docs/experiments.md): escapes in earlier
/// trials had grown the tutor's manoeuvre to its largest, a 30-cycle turn of about 290°, and
/// it never shrank again, because the agent's own press, not the tutor's, ended those trials.
/// From beside the feeder panel each escape then ended pointing back into the panel or the
/// wall, and the tutor did not reach the food in 1,340 cycles. Once saturated, the turn also
/// stopped alternating sides. Here the tutor is blocked at the water source eight times, the
/// agent acts on its own for 60 cycles (as in a trial before the tutor is allowed in), and the
/// robot is placed anywhere in the arena: the tutor must reach the food from every pose.
#[test]
fn earlier_escapes_do_not_trap_the_tutor() {
    let mut w = SimWorld::troopy();
    let config = TutorConfig {
        max_escape_scale: 6,
        ..TutorConfig::default()
    };
    let (mut starts, mut slow) = (0, Vec::new());
    for ix in -7..=7 {
        for iy in -7..=7 {
            let (x, y) = (ix as f32 * 0.06, iy as f32 * 0.06);
            if x.hypot(y) > 0.42 {
                continue;
            }
            for h in 0..8 {
                w.reset(0);
                let mut t = TroopyTutor::new(&w, config.clone()).unwrap();
                // East of the water source, facing the food beyond it.
                for _ in 0..8 {
                    w.place_robot(0.5, 0.2, std::f32::consts::PI);
                    follow(&mut w, &mut t, "hunger", "body.intake.food", 40);
                }
                for _ in 0..60 {
                    w.step(&MotorAction::Stop.command());
                }
                w.place_robot(x, y, h as f32 * std::f32::consts::FRAC_PI_4);
                if !w.contacts().is_empty() || w.body_value("body.intake.food") == Some(1.0) {
                    continue;
                }
                starts += 1;
                let reached = follow(&mut w, &mut t, "hunger", "body.intake.food", 300);
                if reached.is_none() {
                    slow.push((x, y, h * 45));
                }
            }
        }
    }
    assert!(starts > 1000, "{starts} start poses");
    assert!(
        slow.is_empty(),
        "{} of {starts} starts (x, y, heading°) took over 300 cycles: {slow:?}",
        slow.len()
    );
}
