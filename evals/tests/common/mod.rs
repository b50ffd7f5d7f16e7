//! Helpers shared by the evals integration tests: temporary directories and short scenarios.

#![allow(dead_code)]

use std::path::PathBuf;

use xmmm_evals::Scenario;
use xmmm_evals::experiments::{Config, Report, Size, find};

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

/// Run experiment `name` at reduced size (`Size::Quick`) over `seeds` seeds, writing into a
/// temporary directory, and check its outputs: summary.json/csv, criteria.csv, one JSON per
/// seed, plots that exist, criteria and metrics. Prints the rendered report.
pub fn quick_experiment(name: &str, seeds: usize) -> Report {
    let info = find(name).unwrap_or_else(|| panic!("{name} is registered"));
    assert!(info.implemented(), "{name} is implemented");
    let dir = temp_dir(&format!("experiment-{name}"));
    let mut config = Config::new(seeds, Size::Quick);
    config.out = Some(dir.clone());
    let report = info.execute(&config).unwrap_or_else(|e| panic!("{name} runs: {e}"));
    for f in ["summary.json", "summary.csv", "criteria.csv"] {
        assert!(dir.join(f).is_file(), "{name} wrote {f}");
    }
    assert_eq!(
        std::fs::read_dir(dir.join("seeds")).map(|d| d.count()).unwrap_or(0),
        seeds,
        "{name}: one JSON per seed"
    );
    assert!(!report.plots.is_empty(), "{name} drew plots");
    for p in &report.plots {
        assert!(dir.join(p).is_file(), "{name}: {p} exists");
    }
    assert!(!report.criteria.is_empty(), "{name} has criteria");
    assert!(
        !report.metrics.is_empty() && report.metrics.iter().all(|m| m.n > 0),
        "{name}: metrics"
    );
    let _ = std::fs::remove_dir_all(&dir);
    println!("{}", xmmm_evals::experiments::render(&report));
    report
}

/// Assert each criterion's verdict (by position) and that `passed` follows from them.
pub fn pin(report: &Report, verdicts: &[bool]) {
    let got: Vec<bool> = report.criteria.iter().map(|c| c.held).collect();
    assert_eq!(
        got,
        verdicts,
        "{}: verdicts changed — update the pins and docs/experiments.md\n{}",
        report.experiment,
        xmmm_evals::experiments::render(report)
    );
    assert_eq!(report.passed, verdicts.iter().all(|v| *v));
}
