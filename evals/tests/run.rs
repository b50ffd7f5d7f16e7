//! Runs: a short run writes every file and a trace with one line per cycle; the same seed
//! gives a byte-identical trace; replay prints the cycles asked for; the observer hook sees
//! every cycle.

mod common;

use common::{short, temp_dir};
use xmmm_evals::output::{RunOptions, SCENARIO_TOML, SUMMARY_JSON, execute};
use xmmm_evals::plots::{DRIVES_PNG, PATH_PNG, TRIALS_PNG};
use xmmm_evals::replay::replay;
use xmmm_evals::trace::{TRACE_PLAIN, TRACE_ZSTD, read_trace};
use xmmm_evals::{CycleView, Run, Summary};

fn run_into(dir: &std::path::Path, cycles: u64, seed: u64, compress: bool, plots: bool) -> Summary {
    let r = short(cycles, seed, compress).resolve("short").unwrap();
    let options = RunOptions {
        out: dir.to_path_buf(),
        force: true,
        no_plots: !plots,
        ..Default::default()
    };
    execute(&r, &options, &mut |_, _| Ok(())).unwrap().summary
}

#[test]
fn short_run_writes_every_file_and_one_trace_line_per_cycle() {
    let dir = temp_dir("files");
    let summary = run_into(&dir, 400, 3, true, true);
    for f in [
        SCENARIO_TOML,
        TRACE_ZSTD,
        SUMMARY_JSON,
        PATH_PNG,
        DRIVES_PNG,
        TRIALS_PNG,
    ] {
        let p = dir.join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 0,
            "{f} missing or empty"
        );
    }
    assert!(!dir.join(TRACE_PLAIN).exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let mut cycles = Vec::new();
    let n = read_trace(&dir.join(TRACE_ZSTD), |l| {
        cycles.push(l.record.cycle);
        true
    })
    .unwrap();
    assert_eq!(n, 400);
    assert_eq!(cycles, (0..400).collect::<Vec<_>>());
    let text = std::fs::read_to_string(dir.join(SUMMARY_JSON)).unwrap();
    let parsed: Summary = serde_json::from_str(&text).unwrap();
    // Floats need not round-trip through JSON bit for bit; the counts and trials do.
    assert_eq!(parsed.trials.len(), summary.trials.len());
    assert_eq!(parsed.satiation_events, summary.satiation_events);
    assert_eq!(parsed.action_sources, summary.action_sources);
    assert_eq!(parsed.cycles, 400);
    assert_eq!(parsed.drive_names.len(), 12);
    assert_eq!(parsed.satiation_events.len(), 12);
    assert!((parsed.simulated_seconds - 40.0).abs() < 1e-3);
    // The resolved scenario repeats the run.
    let again = xmmm_evals::Scenario::from_file(dir.join(SCENARIO_TOML)).unwrap();
    assert_eq!(again.cycles, 400);
    assert_eq!(again.seed, 3);
}

/// A hunger trial is a pursuit: it opens on a cycle where hunger is the prime drive in
/// deprivation. Until 25 Dec 2026 it opened on the cycle after the satiation event, with hunger
/// prime in satiation, so every trial after the first counted the meal, the gustatory delay
/// and hunger's rise back to urgency (seed 1: 1,124 cycles against the first trial's 28).
#[test]
fn hunger_trials_open_in_deprivation() {
    let dir = temp_dir("trials");
    let summary = run_into(&dir, 4000, 1, false, false);
    assert!(summary.trials.len() >= 2, "{:?}", summary.trials);
    let hunger = summary.drive_names.iter().position(|n| n == "hunger").unwrap();
    let starts: Vec<u64> = summary.trials.iter().map(|t| t.start_cycle).collect();
    let mut seen = Vec::new();
    read_trace(&dir.join(TRACE_PLAIN), |l| {
        if starts.contains(&l.record.cycle) {
            seen.push((l.record.cycle, l.record.prime_drive, l.record.drives[hunger].d));
        }
        true
    })
    .unwrap();
    assert_eq!(seen.len(), starts.len());
    for (cycle, prime, d) in seen {
        assert!(
            prime == hunger && d < 0.0,
            "trial opening at cycle {cycle}: prime drive {prime}, hunger D {d}"
        );
    }
}

#[test]
fn same_seed_gives_a_byte_identical_trace() {
    let (a, b) = (temp_dir("det-a"), temp_dir("det-b"));
    run_into(&a, 600, 11, false, false);
    run_into(&b, 600, 11, false, false);
    let ta = std::fs::read(a.join(TRACE_PLAIN)).unwrap();
    let tb = std::fs::read(b.join(TRACE_PLAIN)).unwrap();
    assert_eq!(ta.iter().filter(|&&c| c == b'\n').count(), 600);
    assert!(ta == tb, "traces of the same seed differ");
    let sa = std::fs::read_to_string(a.join(SCENARIO_TOML)).unwrap();
    assert_eq!(sa, std::fs::read_to_string(b.join(SCENARIO_TOML)).unwrap());
}

#[test]
fn replay_prints_the_cycles_of_the_window() {
    let dir = temp_dir("replay");
    run_into(&dir, 300, 2, false, false);
    let mut out = Vec::new();
    let n = replay(&dir, Some(10.0), Some(12.0), &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let heads: Vec<&str> = text.lines().filter(|l| l.starts_with("t=")).collect();
    assert_eq!(n, 21);
    assert_eq!(heads.len(), 21);
    assert!(heads[0].starts_with("t=10.0s cycle 100:"), "{}", heads[0]);
    assert!(heads[20].starts_with("t=12.0s cycle 120:"), "{}", heads[20]);
    assert!(
        heads
            .iter()
            .all(|l| l.contains("PD ") && l.contains("mode ") && l.contains(" ← ")),
        "{text}"
    );
    // The whole run, compressed or not.
    let mut all = Vec::new();
    assert_eq!(replay(&dir, None, None, &mut all).unwrap(), 300);
}

#[test]
fn observer_sees_every_cycle_in_order() {
    let r = short(50, 5, false).resolve("short").unwrap();
    let mut run = Run::new(&r).unwrap();
    let mut seen = Vec::new();
    let mut obs = |v: &CycleView<'_>| {
        assert_eq!(
            v.step.info.cycle,
            v.record.cycle + 1,
            "the world has stepped once per agent cycle"
        );
        seen.push(v.record.cycle);
        Ok(())
    };
    run.run(50, &mut obs).unwrap();
    assert_eq!(seen, (0..50).collect::<Vec<_>>());
}
