//! The fuzz targets of `fuzz/` (bodies in `xmmm_evals::fuzzing`), run for a bounded number of
//! mutations in the test suite: a seeded mutational fuzzer over seed inputs (a real checkpoint
//! of an agent that has lived, the default scenario, a parameter table). A panic anywhere in a
//! loader fails the test and prints the input that caused it. The longer coverage-guided runs
//! with `cargo fuzz` are in `docs/reliability.md`.

mod common;

use common::{short, temp_dir};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_evals::{Run, checkpoint, fuzzing};

/// Mutations per target: enough to exercise every parser path the seeds reach, small enough
/// to keep the suite fast.
const ROUNDS: usize = 1500;

/// One random edit of `input`: a bit flip, an interesting byte, a deletion, an insertion, a
/// duplicated range or a truncation (libFuzzer's basic mutators).
fn mutate(input: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    if input.is_empty() {
        input.push(rng.random());
        return;
    }
    let len = input.len();
    let at = rng.random_range(0..len);
    match rng.random_range(0..6) {
        0 => input[at] ^= 1 << rng.random_range(0..8),
        1 => input[at] = [0u8, 1, 0x7f, 0x80, 0xff, b'"', b'[', b'}', b'-', b'9'][rng.random_range(0..10)],
        2 => {
            let n = rng.random_range(1..=(len - at).min(64));
            input.drain(at..at + n);
        }
        3 => {
            let n = rng.random_range(1..16);
            let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
            input.splice(at..at, bytes);
        }
        4 => {
            let n = rng.random_range(1..=(len - at).min(64));
            let copy = input[at..at + n].to_vec();
            let to = rng.random_range(0..len);
            input.splice(to..to, copy);
        }
        _ => input.truncate(at),
    }
}

/// Run `target` on `ROUNDS` inputs, each one to four mutations away from a seed.
fn fuzz(name: &str, seeds: &[Vec<u8>], target: fn(&[u8]), seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for round in 0..ROUNDS {
        let mut input = seeds[round % seeds.len()].clone();
        for _ in 0..rng.random_range(1..=4) {
            mutate(&mut input, &mut rng);
        }
        let result = std::panic::catch_unwind(|| target(&input));
        if result.is_err() {
            let dir = temp_dir(&format!("fuzz-crash-{name}"));
            let file = dir.join(format!("crash-{round}"));
            std::fs::write(&file, &input).unwrap();
            panic!("{name}: round {round} panicked; input saved to {}", file.display());
        }
    }
}

fn checkpoint_seed() -> Vec<u8> {
    let dir = temp_dir("fuzz-seed");
    let path = dir.join("agent.ckpt");
    let resolved = short(400, 3, false).resolve("short").unwrap();
    let mut run = Run::new(&resolved).unwrap();
    run.run(400, &mut |_: &xmmm_evals::CycleView<'_>| Ok(())).unwrap();
    assert!(
        !run.agent().associations().is_empty(),
        "the seed agent should have learned something"
    );
    checkpoint::save(&path, run.agent(), "short", 3).unwrap();
    std::fs::read(&path).unwrap()
}

#[test]
fn checkpoint_loader_survives_mutations() {
    let file = checkpoint_seed();
    // The unmutated seeds are accepted, so the mutations start from inputs that go deep.
    assert!(checkpoint::decode(&file, "seed".as_ref()).is_ok());
    fuzz(
        "checkpoint_bytes",
        std::slice::from_ref(&file),
        fuzzing::checkpoint_bytes,
        1,
    );
    fuzz(
        "checkpoint_framed",
        &[fuzzing::framed_input(&file)],
        fuzzing::checkpoint_framed,
        2,
    );
}

#[test]
fn scenario_and_params_loaders_survive_mutations() {
    let scenario = include_str!("../scenarios/default.toml").as_bytes().to_vec();
    let params = "alpha = 0.9\nk_tc = 5\nif_init = 0.01\n".as_bytes().to_vec();
    fuzz("scenario_text", &[scenario], fuzzing::scenario_text, 3);
    fuzz("params_text", &[params], fuzzing::params_text, 4);
}

#[test]
fn triple_parser_survives_mutations() {
    let good = concat!(
        r#"{"context": "hungry, brown food ahead", "action": "forward", "outcome": "hunger relieved", "confidence": 0.8}"#,
        "\n# a comment\n\n",
        r#"{"context": "thirsty", "action": "press", "outcome": "water drunk", "confidence": 0.6, "percepts": ["camera.3.white"], "valence": 0.5}"#,
        "\n",
        r#"{"context": "cold", "action": "stop""#,
        "\n"
    );
    fuzz("triple_lines", &[good.as_bytes().to_vec()], fuzzing::triple_lines, 5);
}
