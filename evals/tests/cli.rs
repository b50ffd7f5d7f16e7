//! The `xmmm` binary: exit codes and what it prints.

mod common;

use std::process::Command;

use common::temp_dir;

fn xmmm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xmmm"))
}

#[test]
fn run_replay_and_exit_codes() {
    let dir = temp_dir("cli");
    let out = dir.join("run");
    let ok = xmmm()
        .args(["run", "--cycles", "60", "--seed", "2", "--quiet", "--no-plots", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(out.join("trace.jsonl.zst").is_file());
    // An existing non-empty directory: exit code 3, unless --force.
    let again = xmmm()
        .args(["run", "--cycles", "10", "--quiet", "--no-plots", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        again.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let forced = xmmm()
        .args([
            "run",
            "--cycles",
            "60",
            "--seed",
            "2",
            "--quiet",
            "--no-plots",
            "--force",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(forced.status.success());
    let replay = xmmm()
        .arg("replay")
        .arg(&out)
        .args(["--from", "1", "--to", "2"])
        .output()
        .unwrap();
    assert!(replay.status.success());
    let text = String::from_utf8_lossy(&replay.stdout);
    assert_eq!(text.lines().filter(|l| l.starts_with("t=")).count(), 11, "{text}");
    // A bad scenario: exit code 2 and the file and line.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "world = \"troopy\"\ncycles = 5\n[params]\ngamma = 2.0\n").unwrap();
    let err = xmmm()
        .args(["run", "--quiet", "--scenario"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("x"))
        .output()
        .unwrap();
    assert_eq!(err.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&err.stderr);
    assert!(msg.contains("bad.toml:4:") && msg.contains("gamma"), "{msg}");
}

#[test]
fn params_prints_the_table() {
    let out = xmmm().arg("params").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for key in ["alpha", "beta", "gamma", "theta_act", "k_tc"] {
        assert!(text.lines().any(|l| l.starts_with(key)), "{key} missing:\n{text}");
    }
}

#[test]
fn set_reaches_the_agents_and_bad_settings_write_nothing() {
    let dir = temp_dir("cli-set");
    // rbp-delay measures RBP's credit at each lag: with K_TB set to 3 the credit at lag 4 is
    // gone, so the setting reached the agents, and the report says what was set.
    let gain_at_lag_4 = |settings: &[&str], out: &str| -> (f64, serde_json::Value) {
        let mut cmd = xmmm();
        cmd.args([
            "experiment",
            "rbp-delay",
            "--quick",
            "--seeds",
            "1",
            "--no-plots",
            "--out",
        ])
        .arg(dir.join(out));
        for s in settings {
            cmd.args(["--set", s]);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(dir.join(out).join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let lag4 = v["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == "IF gain at lag 4")
            .expect("the lag-4 metric")["mean"]
            .as_f64()
            .unwrap();
        (lag4, v["settings"].clone())
    };
    let (default, none) = gain_at_lag_4(&[], "default");
    let (k3, set) = gain_at_lag_4(&["k_tb=3"], "k3");
    assert!(
        default > 0.1 && k3 == 0.0,
        "lag-4 credit {default} at S0's K_TB, {k3} at 3"
    );
    assert_eq!(none, serde_json::json!([]));
    assert_eq!(set, serde_json::json!(["k_tb = 3"]));

    // `xmmm run --set`: the run directory's resolved scenario holds the value.
    let run = dir.join("run");
    let o = xmmm()
        .args([
            "run",
            "--cycles",
            "20",
            "--quiet",
            "--no-plots",
            "--set",
            "cs_default=0.3",
            "--out",
        ])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resolved = std::fs::read_to_string(run.join("scenario.toml")).unwrap();
    assert!(resolved.lines().any(|l| l == "cs_default = 0.3"), "{resolved}");

    // Bad settings: exit code 2, the key and what is allowed, and no output directory.
    for (args, wanted) in [
        (vec!["run", "--set", "cs_defualt=0.3"], vec!["cs_defualt", "cs_default"]),
        (vec!["run", "--set", "k_tb=many"], vec!["k_tb", "u32"]),
        (
            vec!["experiment", "navigation", "--set", "gamma=1.5"],
            vec!["gamma", "[0, 1]"],
        ),
        (
            vec!["experiment", "navigation", "--set", "if_init=0.2"],
            vec!["if_init", "if_retrieval_floor"],
        ),
    ] {
        let out = dir.join("bad");
        let o = xmmm().args(&args).arg("--out").arg(&out).output().unwrap();
        let msg = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
        for w in wanted {
            assert!(msg.contains(w), "{args:?}: {w:?} not in {msg}");
        }
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
