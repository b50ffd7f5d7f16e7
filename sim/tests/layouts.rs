//! Layout tests: TOML round trips, typed errors naming line and object, generator factors.

use xmmm_sim::{Colour, GeneratorConfig, Layout, LayoutProblem, ObjectKind, SimError, generate_simmy, generate_troopy};

#[test]
fn default_layouts_round_trip_through_toml() {
    for layout in [Layout::troopy_default(), Layout::simmy_default()] {
        let text = layout.to_toml_string().unwrap();
        let back = Layout::from_toml_str(&text, "round_trip.toml").unwrap();
        assert_eq!(back, layout);
        assert_eq!(back.content_hash(), layout.content_hash());
    }
    let g = generate_troopy(5, &GeneratorConfig::default()).unwrap();
    let back = Layout::from_toml_str(&g.to_toml_string().unwrap(), "gen.toml").unwrap();
    assert_eq!(back, g);
}

#[test]
fn unknown_key_names_the_file_and_line() {
    let text = xmmm_sim::layout::TROOPY_DEFAULT_TOML.replace("radius = 0.56", "radius = 0.56\ncolour = \"red\"");
    let line = text.lines().position(|l| l.starts_with("colour = \"red\"")).unwrap() + 1;
    match Layout::from_toml_str(&text, "bad.toml") {
        Err(e @ SimError::Parse { .. }) => {
            let SimError::Parse {
                ref file,
                line: got,
                ref message,
            } = e
            else {
                unreachable!()
            };
            assert_eq!(file, "bad.toml");
            assert_eq!(got, line, "{message}");
            assert!(message.contains("colour"), "{message}");
            assert!(e.to_string().starts_with(&format!("bad.toml:{line}:")));
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn object_outside_the_arena_names_the_object_position_and_bounds() {
    let text = xmmm_sim::layout::TROOPY_DEFAULT_TOML.replace("x = 0.35\ny = 0.2", "x = 0.6\ny = 0.2");
    let err = Layout::from_toml_str(&text, "out.toml").unwrap_err();
    let msg = err.to_string();
    match &err {
        SimError::Invalid {
            line,
            problem: LayoutProblem::OutsideArena { name, x, .. },
            ..
        } => {
            assert_eq!(name, "water");
            assert_eq!(*x, 0.6);
            let expected = text.lines().position(|l| l.contains("\"water\"")).unwrap() + 1;
            assert_eq!(*line, expected);
        }
        other => panic!("expected OutsideArena, got {other:?}"),
    }
    assert!(
        msg.contains("water") && msg.contains("0.600") && msg.contains("radius 0.560"),
        "{msg}"
    );
}

#[test]
fn other_validation_errors() {
    let mut l = Layout::troopy_default();
    l.buttons.rewarding = Some(Colour::Brown);
    assert!(matches!(
        l.validate(),
        Err(SimError::Invalid {
            problem: LayoutProblem::NoRewardingButton(Colour::Brown),
            ..
        })
    ));
    let mut l = Layout::troopy_default();
    l.objects[1].name = l.objects[0].name.clone();
    assert!(matches!(
        l.validate(),
        Err(SimError::Invalid {
            problem: LayoutProblem::DuplicateName(_),
            ..
        })
    ));
    let mut l = Layout::troopy_default();
    l.objects[0].size = Some([0.1, 0.1]);
    assert!(matches!(
        l.validate(),
        Err(SimError::Invalid {
            problem: LayoutProblem::BadShape(_),
            ..
        })
    ));
    let mut l = Layout::troopy_default();
    let zone = l.objects.iter().position(|o| o.kind == ObjectKind::WarmZone).unwrap();
    l.objects[zone].colour = Colour::Red;
    assert!(matches!(
        l.validate(),
        Err(SimError::Invalid {
            problem: LayoutProblem::BadColour { .. },
            ..
        })
    ));
    let mut l = Layout::troopy_default();
    l.robot.x = 0.55;
    assert!(matches!(
        l.validate(),
        Err(SimError::Invalid {
            problem: LayoutProblem::RobotOutside { .. },
            ..
        })
    ));
    assert!(matches!(
        Layout::from_file("/nonexistent/layout.toml"),
        Err(SimError::Io { .. })
    ));
}

fn aabb(o: &xmmm_sim::ObjectSpec) -> [f32; 4] {
    match o.radius {
        Some(r) => [o.x - r, o.y - r, o.x + r, o.y + r],
        None => {
            let c = o.corners();
            let xs = c.map(|p| p.0);
            let ys = c.map(|p| p.1);
            let min = |v: [f32; 4]| v.into_iter().fold(f32::MAX, f32::min);
            let max = |v: [f32; 4]| v.into_iter().fold(f32::MIN, f32::max);
            [min(xs), min(ys), max(xs), max(ys)]
        }
    }
}

fn disjoint(a: [f32; 4], b: [f32; 4]) -> bool {
    a[2] <= b[0] || b[2] <= a[0] || a[3] <= b[1] || b[3] <= a[1]
}

fn no_overlap(l: &Layout) {
    let r = l.robot.radius;
    let robot = [l.robot.x - r, l.robot.y - r, l.robot.x + r, l.robot.y + r];
    for (i, a) in l.objects.iter().enumerate() {
        assert!(disjoint(aabb(a), robot), "{}: robot starts on {}", l.name, a.name);
        for b in &l.objects[i + 1..] {
            let same_group = (a.kind == ObjectKind::Button && b.kind == ObjectKind::Button)
                || (matches!(a.kind, ObjectKind::FeederPanel | ObjectKind::ContactZone)
                    && matches!(b.kind, ObjectKind::FeederPanel | ObjectKind::ContactZone));
            if !same_group {
                assert!(disjoint(aabb(a), aabb(b)), "{}: {} overlaps {}", l.name, a.name, b.name);
            }
        }
    }
}

#[test]
fn generator_varies_the_configured_factors_only() {
    let cfg = GeneratorConfig::default();
    let a = generate_troopy(1, &cfg).unwrap();
    let b = generate_troopy(2, &cfg).unwrap();
    assert_ne!(a.content_hash(), b.content_hash());
    assert_eq!(generate_troopy(1, &cfg).unwrap(), a, "same seed, same layout");
    let mut rewarding = std::collections::HashSet::new();
    let mut orders = std::collections::HashSet::new();
    for seed in 0..40 {
        let l = generate_troopy(seed, &cfg).unwrap();
        l.validate().unwrap();
        no_overlap(&l);
        rewarding.insert(l.buttons.rewarding);
        let order: Vec<Colour> = l
            .objects
            .iter()
            .filter(|o| o.kind == ObjectKind::Button)
            .map(|o| o.colour)
            .collect();
        orders.insert(order);
        // The feeder's contact floor stays in front of its panel (nearer the centre).
        let panel = l.objects.iter().find(|o| o.kind == ObjectKind::FeederPanel).unwrap();
        let zone = l.objects.iter().find(|o| o.kind == ObjectKind::ContactZone).unwrap();
        assert!(zone.x.hypot(zone.y) < panel.x.hypot(panel.y), "seed {seed}");
    }
    assert_eq!(rewarding.len(), 4);
    assert!(orders.len() > 5);
    for seed in 0..20 {
        let l = generate_simmy(seed, &cfg).unwrap();
        no_overlap(&l);
    }
    // Holding every factor fixed reproduces the template.
    let fixed = GeneratorConfig {
        vary_positions: false,
        vary_rewarding_button: false,
        vary_button_colours: false,
        vary_robot_start: false,
        ..cfg.clone()
    };
    let mut t = Layout::troopy_default();
    let g = generate_troopy(9, &fixed).unwrap();
    t.name = g.name.clone();
    assert_eq!(g, t);
    // A range of arena radii.
    let ranged = GeneratorConfig {
        arena_radius: [0.5, 0.7],
        ..cfg
    };
    let radii: Vec<f32> = (0..10)
        .map(|s| generate_troopy(s, &ranged).unwrap().arena.radius.unwrap())
        .collect();
    assert!(radii.iter().all(|r| (0.5..=0.7).contains(r)));
    assert!(radii.iter().any(|&r| (r - radii[0]).abs() > 1e-3));
}

#[test]
fn generator_reports_an_impossible_arena() {
    let cfg = GeneratorConfig {
        arena_radius: [0.2, 0.2],
        ..GeneratorConfig::default()
    };
    assert!(matches!(generate_troopy(0, &cfg), Err(SimError::Generation { .. })));
    let bad = GeneratorConfig {
        arena_radius: [0.7, 0.5],
        ..GeneratorConfig::default()
    };
    assert!(matches!(generate_troopy(0, &bad), Err(SimError::Parameter { .. })));
}

#[test]
fn default_layouts_have_free_start_and_no_overlapping_groups() {
    no_overlap(&Layout::troopy_default());
    no_overlap(&Layout::simmy_default());
}
