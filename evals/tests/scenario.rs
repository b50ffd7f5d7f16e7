//! Scenario loading: errors name the file, the line and the problem; parameters name the key
//! and the range; layouts outside the arena come through sim's typed error; an existing run
//! directory is refused; the resolved scenario round-trips.

mod common;

use common::{short, temp_dir};
use xmmm_evals::error::EvalError;
use xmmm_evals::output::{RunOptions, execute};
use xmmm_evals::scenario::{DEFAULT_SCENARIO_NAME, LayoutSource, Scenario};
use xmmm_sim::{Layout, LayoutProblem, SimError};

#[test]
fn default_scenario_parses_and_resolves() {
    let s = Scenario::default_scenario().unwrap();
    assert_eq!(s.world, xmmm_sim::WorldKind::Troopy);
    assert!(s.tutor.config().enabled);
    let r = s.resolve(DEFAULT_SCENARIO_NAME).unwrap();
    assert_eq!(r.drive_names()[0], "hunger");
    assert_eq!(r.layout, Layout::troopy_default());
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let dir = temp_dir("unknown-key");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "world = \"troopy\"\ncycles = 10\n\n[tutor]\nenabled = true\nurgency = 0.2\n",
    )
    .unwrap();
    let err = Scenario::from_file(&file).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EvalError::Scenario { line: 6, .. }), "{msg}");
    assert!(msg.contains("bad.toml:6:"), "{msg}");
    assert!(msg.contains("urgency"), "{msg}");
}

#[test]
fn bad_parameter_names_key_range_and_line() {
    let text = "world = \"troopy\"\ncycles = 10\n[params]\nalpha = 0.9\ngamma = 1.5\n";
    let err = Scenario::from_toml_str(text, "p.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EvalError::Param { line: 5, .. }), "{msg}");
    assert!(msg.contains("p.toml:5:"), "{msg}");
    assert!(msg.contains("`gamma`") && msg.contains("[0, 1]"), "{msg}");
    // NaN is out of range too, and an unknown parameter is an unknown key with its line.
    let err = Scenario::from_toml_str("world = \"troopy\"\ncycles = 10\n[params]\neta = nan\n", "p.toml").unwrap_err();
    assert!(err.to_string().contains("`eta`"), "{err}");
    let err =
        Scenario::from_toml_str("world = \"troopy\"\ncycles = 10\n[params]\nalphaa = 0.5\n", "p.toml").unwrap_err();
    assert!(matches!(err, EvalError::Scenario { line: 4, .. }), "{err}");
    assert!(err.to_string().contains("alphaa"), "{err}");
}

#[test]
fn zero_cycles_and_unknown_trial_drive_are_errors() {
    let err = Scenario::from_toml_str("world = \"troopy\"\ncycles = 0\n", "z.toml").unwrap_err();
    assert!(matches!(err, EvalError::Scenario { line: 2, .. }), "{err}");
    let s = Scenario::from_toml_str(
        "world = \"troopy\"\ncycles = 5\n[trials]\ndrive = \"boredom\"\n",
        "t.toml",
    )
    .unwrap();
    let err = s.resolve("t.toml").unwrap_err();
    assert!(err.to_string().contains("boredom"), "{err}");
}

#[test]
fn layout_outside_the_arena_is_sims_typed_error() {
    let dir = temp_dir("outside");
    let mut layout = Layout::troopy_default();
    layout.objects[0].x = 0.9;
    std::fs::write(dir.join("arena.toml"), layout.to_toml_string().unwrap()).unwrap();
    let file = dir.join("scenario.toml");
    std::fs::write(
        &file,
        "world = \"troopy\"\ncycles = 10\nlayout = { file = \"arena.toml\" }\n",
    )
    .unwrap();
    let s = Scenario::from_file(&file).unwrap();
    assert!(matches!(&s.layout, LayoutSource::File(p) if p == &dir.join("arena.toml")));
    let err = s.resolve(&file.display().to_string()).unwrap_err();
    match &err {
        EvalError::Sim {
            source:
                SimError::Invalid {
                    problem: LayoutProblem::OutsideArena { name, .. },
                    line,
                    ..
                },
            ..
        } => {
            assert_eq!(name, "food");
            assert!(*line > 0);
        }
        other => panic!("expected an OutsideArena layout error, got {other}"),
    }
    assert!(err.to_string().contains("arena.toml"), "{err}");
}

#[test]
fn generated_layout_resolves_inline_and_round_trips() {
    let text = "name = \"gen\"\nworld = \"troopy\"\ncycles = 10\nseed = 4\nlayout = { generated = { seed = 7 } }\n";
    let s = Scenario::from_toml_str(text, "g.toml").unwrap();
    let r = s.resolve("g.toml").unwrap();
    assert_eq!(r.layout, xmmm_sim::generate_troopy(7, &Default::default()).unwrap());
    let resolved_text = r.to_toml_string().unwrap();
    let again = Scenario::from_toml_str(&resolved_text, "resolved.toml").unwrap();
    assert_eq!(again, r.scenario, "the resolved scenario parses back to itself");
    let r2 = again.resolve("resolved.toml").unwrap();
    assert_eq!(r2.layout, r.layout);
    assert_eq!(r2.tutor, r.tutor);
    assert_eq!(r2.world_config, r.world_config);
    for key in ["alpha", "gamma", "k_tc", "theta_act", "urgency_threshold", "substeps"] {
        assert!(
            resolved_text.contains(&format!("{key} = ")),
            "resolved scenario lacks {key}"
        );
    }
}

#[test]
fn existing_output_directory_is_refused_unless_forced() {
    let dir = temp_dir("exists");
    std::fs::write(dir.join("keep.txt"), "x").unwrap();
    let r = short(5, 1, false).resolve("short").unwrap();
    let options = RunOptions {
        out: dir.clone(),
        no_plots: true,
        ..Default::default()
    };
    let err = execute(&r, &options, &mut |_, _| Ok(())).unwrap_err();
    assert!(matches!(&err, EvalError::OutDirExists { dir: d } if d == &dir), "{err}");
    assert!(
        !dir.join("scenario.toml").exists(),
        "nothing written into a refused directory"
    );
    let forced = RunOptions { force: true, ..options };
    execute(&r, &forced, &mut |_, _| Ok(())).unwrap();
    assert!(dir.join("summary.json").is_file());
}

/// A hybrid scenario (every seam a plane, the NAI on the exact flat index so the test is
/// quick) runs, its run directory's resolved scenario holds the `[planes]` table with every
/// key, and it parses back to the same planes.
#[test]
fn hybrid_planes_scenario_runs_and_resolves() {
    let text = "world = \"troopy\"\ncycles = 60\nseed = 2\n\n[planes]\nretrieval = \"nai\"\nnai_backend = \"flat\"\n\
                gut_feel = \"nga\"\nthreading = \"nta\"\n\n[planes.nga]\ngate = \"threshold\"\n\n\
                [planes.nta]\nthreads = 12\nbackend = \"flat\"\n";
    let s = Scenario::from_toml_str(text, "hybrid.toml").unwrap();
    assert_eq!(s.planes.describe(), "retrieval=nai(flat) gut_feel=nga threading=nta");
    assert_eq!(s.planes.nta.threads, 12);
    let r = s.resolve("hybrid.toml").unwrap();
    let dir = temp_dir("hybrid");
    let options = RunOptions {
        out: dir.clone(),
        no_plots: true,
        force: true,
        ..Default::default()
    };
    execute(&r, &options, &mut |_, _| Ok(())).unwrap();
    let written = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    for key in [
        "[planes]",
        "retrieval = \"nai\"",
        "gut_feel = \"nga\"",
        "threading = \"nta\"",
        "[planes.nga]",
        "sharpness = ",
        "[planes.nta]",
        "threads = 12",
        "[planes.smatch]",
        "max_cones = ",
        "[planes.nai]",
        "ef_search = ",
        "storage = \"f16\"",
        "storage = \"f32\"",
    ] {
        assert!(written.contains(key), "resolved scenario lacks {key}:\n{written}");
    }
    // The summary names the plane that served each seam.
    let summary: xmmm_evals::Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let planes: Vec<(&str, &str)> = summary.planes.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    assert_eq!(
        planes,
        [("gut_feel", "nga"), ("retrieval", "nai"), ("threading", "nta")]
    );
    let again = Scenario::from_toml_str(&written, "resolved.toml").unwrap();
    assert_eq!(again.planes, s.planes);
    // The S-match index resolves with its own table.
    let text =
        "world = \"troopy\"\ncycles = 10\n[planes]\ngut_feel = \"smatch-index\"\n[planes.smatch]\nradius = 0.1\n";
    let s = Scenario::from_toml_str(text, "smatch.toml").unwrap();
    assert_eq!(
        s.planes.describe(),
        "retrieval=serial gut_feel=smatch-index threading=serial"
    );
    assert_eq!(s.planes.smatch.config().radius, 0.1);
    // The default scenario is serial on every seam.
    let d = Scenario::default_scenario().unwrap();
    assert_eq!(d.planes.describe(), "retrieval=serial gut_feel=serial threading=serial");
}

/// A bad `[planes]` value names the key, the allowed values and the line; a bad number names
/// its key; an unknown key is refused.
#[test]
fn bad_planes_value_names_the_key() {
    let text = "world = \"troopy\"\ncycles = 10\n[planes]\ngut_feel = \"attention\"\n";
    let err = Scenario::from_toml_str(text, "p.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EvalError::Scenario { line: 4, .. }), "{msg}");
    assert!(
        msg.contains("planes.gut_feel") && msg.contains("\"serial\", \"nga\"") && msg.contains("attention"),
        "{msg}"
    );
    let text = "world = \"troopy\"\ncycles = 10\n[planes]\nnai_backend = \"faiss\"\n";
    let msg = Scenario::from_toml_str(text, "p.toml").unwrap_err().to_string();
    assert!(
        msg.contains("planes.nai_backend") && msg.contains("\"hnsw\", \"graph\", \"flat\""),
        "{msg}"
    );
    let text = "world = \"troopy\"\ncycles = 10\n[planes.nta]\nbackend = \"usearch\"\nstorage = \"i8\"\n";
    let err = Scenario::from_toml_str(text, "p.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EvalError::Scenario { line: 5, .. }), "{msg}");
    assert!(
        msg.contains("planes.nta.storage") && msg.contains("\"f16\", \"f32\"") && msg.contains("i8"),
        "{msg}"
    );
    let text = "world = \"troopy\"\ncycles = 10\n[planes.nta]\nper_thread = 4\nthreads = 0\n";
    let err = Scenario::from_toml_str(text, "p.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EvalError::Scenario { line: 5, .. }), "{msg}");
    assert!(msg.contains("planes.nta.threads"), "{msg}");
    let text = "world = \"troopy\"\ncycles = 10\n[planes.nga]\ngate = \"sigmoid\"\nsharpness = -1.0\n";
    let msg = Scenario::from_toml_str(text, "p.toml").unwrap_err().to_string();
    assert!(
        msg.contains("planes.nga.sharpness") && msg.contains("p.toml:5:"),
        "{msg}"
    );
    let text =
        "world = \"troopy\"\ncycles = 10\n[planes]\ngut_feel = \"smatch-index\"\n[planes.smatch]\nradius = 0.0\n";
    let msg = Scenario::from_toml_str(text, "p.toml").unwrap_err().to_string();
    assert!(
        msg.contains("planes.smatch.radius") && msg.contains("p.toml:6:"),
        "{msg}"
    );
    let text = "world = \"troopy\"\ncycles = 10\n[planes]\nthreads = 4\n";
    let msg = Scenario::from_toml_str(text, "p.toml").unwrap_err().to_string();
    assert!(msg.contains("threads") && msg.contains("p.toml:4:"), "{msg}");
}
