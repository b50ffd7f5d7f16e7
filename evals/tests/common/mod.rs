//! Helpers shared by the evals integration tests: temporary directories and short scenarios.

#![allow(dead_code)]

use std::path::PathBuf;

use xmmm_evals::Scenario;

/// A fresh, empty temporary directory unique to `name` (removed first if it exists).
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xmmm-evals-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// The default scenario shortened to `cycles`, with seed `seed` and the given compression.
pub fn short(cycles: u64, seed: u64, compress: bool) -> Scenario {
    let mut s = Scenario::default_scenario().expect("default scenario parses");
    s.cycles = cycles;
    s.seed = seed;
    s.trace.compress = compress;
    s
}
