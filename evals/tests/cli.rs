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
