//! Agent checkpoints: resuming is exact, bad files give the right typed error (and never a
//! panic), a save killed at random instants always leaves a loadable file, and `xmmm
//! inspect` / `xmmm run --load-agent` behave.
//!
//! How the world is restored for the resume test: the world (rapier state) and the tutor are
//! not part of an agent checkpoint. Both are deterministic functions of the scenario and of
//! the commands they were given, so the resumed run re-creates them by running the same
//! scenario from the same seed for the first N cycles (with a throwaway agent, which the test
//! checks reaches exactly the saved state), then swaps in a fresh agent built only from the
//! checkpoint file and runs N more cycles.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{short, temp_dir};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_core::association::{AssociationDb, Origin, Snapshot};
use xmmm_core::world::MotorAction;
use xmmm_evals::checkpoint::{self, CheckpointError, FORMAT_VERSION, Fnv1a, HEADER_LEN};
use xmmm_evals::planes::{GutFeelArm, PlanesSection, RetrievalArm, ThreadingArm};
use xmmm_evals::{CycleView, Run};
use xmmm_sim::Pose;

type Cycle = (String, Pose);

fn record(out: &mut Vec<Cycle>) -> impl FnMut(&CycleView<'_>) -> Result<(), xmmm_evals::EvalError> + '_ {
    |v| {
        out.push((serde_json::to_string(v.record).unwrap(), v.step.info.pose));
        Ok(())
    }
}

/// Whether `2n` straight cycles equal `n` cycles, a save, a load into a fresh agent and `n`
/// more, with the scenario's planes (`None`: serial). Returns the loaded checkpoint's planes.
fn resume_is_exact(seed: u64, n: u64, planes: Option<PlanesSection>) -> checkpoint::PlanesSection {
    let hybrid = planes.is_some();
    let dir = temp_dir(&format!("resume-{seed}-{hybrid}"));
    let path = dir.join("agent.ckpt");
    let mut scenario = short(2 * n, seed, false);
    if let Some(p) = planes {
        scenario.planes = p;
    }
    let resolved = scenario.resolve("short").unwrap();

    let mut straight = Vec::new();
    Run::new(&resolved)
        .unwrap()
        .run(2 * n, &mut record(&mut straight))
        .unwrap();

    let mut first = Vec::new();
    let mut a = Run::new(&resolved).unwrap();
    a.run(n, &mut record(&mut first)).unwrap();
    checkpoint::save(&path, a.agent(), "short", seed).unwrap();
    drop(a);
    let ck = checkpoint::load(&path).unwrap();
    let saved_planes = ck.meta.planes.clone();

    let mut b = Run::new(&resolved).unwrap();
    b.run(n, &mut |_: &CycleView<'_>| Ok(())).unwrap();
    assert!(
        *b.agent().state() == ck.state,
        "the loaded state is not the state at cycle {n}"
    );
    b.replace_agent(ck.into_agent().unwrap()).unwrap();
    let mut second = Vec::new();
    b.run(n, &mut record(&mut second)).unwrap();

    assert_eq!(first.len() + second.len(), straight.len());
    for (i, (got, want)) in first.iter().chain(&second).zip(&straight).enumerate() {
        assert_eq!(got.0, want.0, "cycle {i}: records differ (seed {seed})");
        assert_eq!(got.1, want.1, "cycle {i}: world poses differ (seed {seed})");
    }
    saved_planes
}

#[test]
fn resume_from_a_checkpoint_is_exact() {
    let serial = resume_is_exact(3, 700, None);
    assert!(serial.planes.is_empty(), "a serial agent records no planes");
    resume_is_exact(8, 400, None);
}

/// A hybrid agent (NAI, NGA, NTA) resumes exactly too: its planes are rebuilt from the loaded
/// database, and what they return depends only on the database.
#[test]
fn resume_of_a_hybrid_agent_is_exact() {
    let planes = PlanesSection {
        retrieval: RetrievalArm::Nai,
        gut_feel: GutFeelArm::Nga,
        threading: ThreadingArm::Nta,
        ..PlanesSection::default()
    };
    let saved = resume_is_exact(5, 600, Some(planes));
    let seams: Vec<&str> = saved.planes.iter().map(|r| r.seam.as_str()).collect();
    assert_eq!(seams, ["retrieval", "gut_feel", "threading"], "{saved:?}");
}

fn good_checkpoint(dir: &Path) -> (std::path::PathBuf, Vec<u8>) {
    let path = dir.join("good.ckpt");
    let resolved = short(200, 4, false).resolve("short").unwrap();
    let mut run = Run::new(&resolved).unwrap();
    run.run(200, &mut |_: &CycleView<'_>| Ok(())).unwrap();
    checkpoint::save(&path, run.agent(), "short", 4).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

/// Recompute the header's checksum so that a corruption reaches the parsers behind it.
fn reseal(bytes: &mut [u8]) {
    if bytes.len() >= HEADER_LEN {
        let mut h = Fnv1a::default();
        h.update(&bytes[HEADER_LEN..]);
        bytes[32..40].copy_from_slice(&h.finish().to_le_bytes());
    }
}

fn load_bytes(dir: &Path, name: &str, bytes: &[u8]) -> Result<checkpoint::Checkpoint, CheckpointError> {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    checkpoint::load(&p)
}

#[test]
fn bad_files_give_the_right_error_naming_the_file() {
    let dir = temp_dir("bad");
    let (path, good) = good_checkpoint(&dir);
    assert!(checkpoint::load(&path).is_ok());

    let e = load_bytes(&dir, "truncated.ckpt", &good[..good.len() - 7]).unwrap_err();
    assert!(matches!(e, CheckpointError::Truncated { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("truncated.ckpt") && msg.contains("truncated"), "{msg}");
    let e = load_bytes(&dir, "header-only.ckpt", &good[..20]).unwrap_err();
    assert!(matches!(e, CheckpointError::Truncated { .. }), "{e}");

    for at in [HEADER_LEN + 5, good.len() / 2, good.len() - 1] {
        let mut b = good.clone();
        b[at] ^= 0x10;
        let e = load_bytes(&dir, "flipped.ckpt", &b).unwrap_err();
        assert!(matches!(e, CheckpointError::Checksum { .. }), "byte {at}: {e}");
        assert!(e.to_string().contains("flipped.ckpt"));
    }

    let mut b = good.clone();
    b[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let e = load_bytes(&dir, "future.ckpt", &b).unwrap_err();
    match &e {
        CheckpointError::Version { found, supported, .. } => {
            assert_eq!((*found, *supported), (FORMAT_VERSION + 1, FORMAT_VERSION));
        }
        other => panic!("expected a version error, got {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("version {}", FORMAT_VERSION + 1)) && msg.contains(&format!("up to {FORMAT_VERSION}")),
        "{msg}"
    );

    let mut b = good.clone();
    b[0] = b'Y';
    let e = load_bytes(&dir, "magic.ckpt", &b).unwrap_err();
    assert!(matches!(e, CheckpointError::Magic { .. }), "{e}");
    assert!(e.to_string().contains("not an xmmm checkpoint"));
    let e = load_bytes(&dir, "empty.ckpt", &[]).unwrap_err();
    assert!(matches!(e, CheckpointError::Magic { .. }), "{e}");
    let e = load_bytes(&dir, "long.ckpt", &[good.as_slice(), b"extra"].concat()).unwrap_err();
    assert!(matches!(e, CheckpointError::Malformed { .. }), "{e}");
    // A state that refers to an association the database lacks is refused when the agent is
    // built, not at some later cycle.
    let mut ck = checkpoint::load(&path).unwrap();
    ck.state
        .threading
        .cache
        .push((xmmm_core::AssociationId(1_000_000), 0.5));
    let Err(e) = ck.into_agent() else {
        panic!("a dangling id was accepted")
    };
    assert!(
        e.to_string().contains("Threading Cache refers to association 1000000"),
        "{e}"
    );
    let e = checkpoint::load(&dir.join("missing.ckpt")).unwrap_err();
    assert!(matches!(e, CheckpointError::Io { .. }) && e.to_string().contains("missing.ckpt"));
}

/// A poor man's fuzzer (cargo fuzz is not set up): random corruptions with the checksum
/// recomputed, so they reach the JSON and column parsers. Loading must return, never panic.
#[test]
fn corrupted_content_never_panics() {
    let dir = temp_dir("mutate");
    let (_, good) = good_checkpoint(&dir);
    let json_len = u64::from_le_bytes(good[16..24].try_into().unwrap()) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut rejected = 0;
    for i in 0..300 {
        let mut b = good.clone();
        match i % 4 {
            // A byte in the binary part.
            0 => {
                let at = rng.random_range(HEADER_LEN + json_len..b.len());
                b[at] = rng.random();
            }
            // A byte in the readable part.
            1 => {
                let at = rng.random_range(HEADER_LEN..HEADER_LEN + json_len);
                b[at] = rng.random();
            }
            // The header's lengths.
            2 => {
                let at = rng.random_range(16..32);
                b[at] = rng.random();
            }
            // A cut anywhere.
            _ => {
                let at = rng.random_range(0..b.len());
                b.truncate(at);
            }
        }
        reseal(&mut b);
        // What loads must also build an agent (or be refused) without panicking.
        if load_bytes(&dir, "mutated.ckpt", &b)
            .and_then(|ck| ck.into_agent())
            .is_err()
        {
            rejected += 1;
        }
    }
    assert!(rejected > 200, "only {rejected} of 300 corruptions rejected");
}

const CHILD_ENV: &str = "XMMM_CHECKPOINT_CRASH_CHILD";

/// A Troopy agent with `n` synthetic associations (built directly, as core's bench does).
fn large_agent(n: usize) -> xmmm_core::Agent {
    let resolved = short(10, 1, false).resolve("short").unwrap();
    let run = Run::new(&resolved).unwrap();
    let mut agent = xmmm_core::Agent::new(
        run.agent().params().clone(),
        run.agent().spec().clone(),
        run.agent().percept_spec().clone(),
        1,
    )
    .unwrap();
    let (ws, nd) = (agent.percept_spec().sensory.len(), agent.drive_names().len());
    let mut db = AssociationDb::new(ws, nd, agent.params().sensory_weight);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut anchor, emotions) = (Vec::new(), vec![0.1; 2 * nd]);
    for j in 0..n {
        let s: Vec<f32> = (0..ws).map(|_| rng.random::<f32>()).collect();
        let d: Vec<f32> = (0..nd).map(|_| -rng.random::<f32>()).collect();
        db.build_anchor(&s, &d, &mut anchor);
        let snap = Snapshot {
            anchor: &anchor,
            action: MotorAction::ALL[j % 10],
            prime_drive: (j % nd) as u8,
            autonomic: -0.3,
            emotions: &emotions,
        };
        db.insert(&snap, rng.random::<f32>().powi(4), 0.1, j as u64, 0, Origin::Experience);
    }
    let mut state = agent.state().clone();
    state.db = db;
    agent.restore_state(state).unwrap();
    agent
}

/// The child half of the crash test: save a large checkpoint to the same path over and over
/// (the save count goes in the seed field), touching `ready` after the first. Does nothing
/// unless started by [`a_save_killed_at_random_instants_leaves_the_last_good_checkpoint`].
#[test]
fn crash_test_child() {
    let Ok(path) = std::env::var(CHILD_ENV) else { return };
    let path = std::path::PathBuf::from(path);
    let agent = large_agent(100_000);
    for k in 1.. {
        checkpoint::save(&path, &agent, "crash", k).unwrap();
        if k == 1 {
            std::fs::write(path.with_extension("ready"), b"").unwrap();
        }
    }
}

#[test]
fn a_save_killed_at_random_instants_leaves_the_last_good_checkpoint() {
    let dir = temp_dir("crash");
    let path = dir.join("agent.ckpt");
    let ready = path.with_extension("ready");
    checkpoint::save(&path, &large_agent(10), "crash", 0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut mid_save, mut last) = (0, 0);
    for round in 0..6 {
        let _ = std::fs::remove_file(&ready);
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "crash_test_child", "--nocapture", "--test-threads", "1"])
            .env(CHILD_ENV, &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while !ready.exists() {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "the child never finished a save"
            );
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the child exited early: {status}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(rng.random_range(1..400)));
        child.kill().unwrap();
        child.wait().unwrap();
        if checkpoint::temp_path(&path).exists() {
            mid_save += 1;
        }
        let ck = checkpoint::load(&path).unwrap_or_else(|e| panic!("round {round}: {e}"));
        assert_eq!(ck.state.db.len(), 100_000, "round {round}");
        assert!(ck.meta.seed >= 1, "round {round}: a child save completed");
        last = ck.meta.seed;
    }
    eprintln!("killed mid-save {mid_save} of 6 times; last good save #{last}");
    assert!(mid_save >= 1, "no kill landed inside a save");
}

fn xmmm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xmmm"))
}

#[test]
fn inspect_prints_its_sections_and_load_agent_checks_the_world() {
    let dir = temp_dir("inspect");
    let ckpt = dir.join("agent.ckpt");
    let run = xmmm()
        .args([
            "run",
            "--cycles",
            "300",
            "--seed",
            "2",
            "--quiet",
            "--no-plots",
            "--out",
        ])
        .arg(dir.join("run"))
        .arg("--save-agent")
        .arg(&ckpt)
        .args(["--save-every", "100"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let out = xmmm().arg("inspect").arg(&ckpt).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for section in [
        "format version 1",
        "cycle 300",
        "planes: none (serial on every seam)",
        "associations by prime drive:",
        "associations by origin:",
        "experience",
        "impact factor (IF at cycle 300",
        "median",
        "p99",
        "strongest associations:",
    ] {
        assert!(text.contains(section), "{section:?} missing:\n{text}");
    }
    let top: Vec<&str> = text.lines().filter(|l| l.starts_with("  #")).collect();
    assert_eq!(top.len(), 10, "{text}");
    assert!(
        top.iter()
            .all(|l| l.contains(" PD ") && l.contains(" action ") && l.contains("senses:")),
        "{text}"
    );

    // Continue it in the same world: the cycle count carries on.
    let cont = xmmm()
        .args(["run", "--cycles", "50", "--quiet", "--no-plots", "--out"])
        .arg(dir.join("run2"))
        .arg("--load-agent")
        .arg(&ckpt)
        .arg("--save-agent")
        .arg(dir.join("after.ckpt"))
        .output()
        .unwrap();
    assert!(cont.status.success(), "{}", String::from_utf8_lossy(&cont.stderr));
    assert_eq!(checkpoint::load(&dir.join("after.ckpt")).unwrap().meta.cycle, 350);
    let note = std::fs::read_to_string(dir.join("run2").join("loaded_agent.json")).unwrap();
    assert!(note.contains("agent.ckpt") && note.contains("\"cycle\": 300"), "{note}");

    // A world with other channels: exit code 2 and the channels named.
    let simmy = dir.join("simmy.toml");
    std::fs::write(&simmy, "world = \"simmy\"\ncycles = 5\n").unwrap();
    let bad = xmmm()
        .args(["run", "--quiet", "--no-plots", "--scenario"])
        .arg(&simmy)
        .arg("--out")
        .arg(dir.join("run3"))
        .arg("--load-agent")
        .arg(&ckpt)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(msg.contains("agent.ckpt") && msg.contains("channel"), "{msg}");

    // A corrupt file: exit code 2.
    let mut b = std::fs::read(&ckpt).unwrap();
    let last = b.len() - 1;
    b[last] ^= 1;
    std::fs::write(dir.join("corrupt.ckpt"), &b).unwrap();
    let bad = xmmm().arg("inspect").arg(dir.join("corrupt.ckpt")).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("checksum"));
}
