//! End-to-end learning (S1 §5.1, the RBP result): in the default scenario, an agent with an
//! empty Association Database and the virtual tutor reaches the food source with decreasing
//! time-to-reward and decreasing tutor time over trials.
//!
//! Criterion, over `SEEDS` seeds of `CYCLES` cycles each (two simulated hours):
//!
//! 1. every seed completes at least `MIN_TRIALS` hunger trials;
//! 2. the mean over seeds of the last third's mean time-to-reward is below the mean over seeds
//!    of the first third's;
//! 3. the least-squares slope of time-to-reward against trial index is negative in more than
//!    half of the seeds;
//! 4. the same two statements (2, 3 with "at most zero" for the slope) hold for tutor time.
//!
//! The observed numbers are printed (`cargo test -p xmmm-evals --test learning -- --nocapture`).

use rayon::prelude::*;
use xmmm_evals::metrics::{slope, thirds};
use xmmm_evals::{Metrics, Run, Scenario};

const SEEDS: [u64; 6] = [1, 2, 3, 4, 5, 6];
const CYCLES: u64 = 72_000;
const MIN_TRIALS: usize = 3;

struct SeedResult {
    seed: u64,
    ttr: Vec<f64>,
    tutor: Vec<f64>,
    satiation: u64,
}

fn run_seed(seed: u64) -> SeedResult {
    let mut s = Scenario::default_scenario().expect("default scenario");
    s.seed = seed;
    s.cycles = CYCLES;
    let r = s.resolve("default").expect("resolves");
    let mut run = Run::new(&r).expect("builds");
    let names = r.drive_names();
    let k = names.iter().position(|n| n == "hunger").expect("hunger");
    let mut m = Metrics::new(names, k, f64::from(s.params.cycle_seconds), CYCLES);
    run.run(CYCLES, &mut m).expect("runs");
    let dt = f64::from(s.params.cycle_seconds);
    SeedResult {
        seed,
        ttr: m.trials().iter().map(|t| t.seconds).collect(),
        tutor: m.trials().iter().map(|t| t.tutor_cycles as f64 * dt).collect(),
        satiation: m.satiation_counts()[k],
    }
}

fn fmt(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(" ")
}

// FIXME(core): with the model as it stands this test fails. Observed (2 h per seed): the
// first hunger trial is tutor-led and short (≈ 3 s); afterwards learned associations win
// every directed cycle (the tutor, last in the Motion priority, is never consulted again), so
// tutor time drops to zero but time-to-reward rises to minutes, and some seeds stop completing
// trials at all (pinned between the pain band and the wall, `pain_rear_withdrawal` driving
// Forward into the wall). The criterion is the issue's; it stays as it is until the core learns.
#[test]
fn time_to_reward_and_tutor_time_fall_over_trials() {
    let results: Vec<SeedResult> = SEEDS.par_iter().map(|&s| run_seed(s)).collect();
    let mut report = String::from("seed trials hunger-satiations | time-to-reward (s) | tutor time (s)\n");
    let (mut ttr_first, mut ttr_last, mut tutor_first, mut tutor_last) = (0.0, 0.0, 0.0, 0.0);
    let (mut ttr_down, mut tutor_down, mut enough) = (0, 0, 0);
    for r in &results {
        report.push_str(&format!(
            "{:>4} {:>6} {:>3} | {} | {}\n",
            r.seed,
            r.ttr.len(),
            r.satiation,
            fmt(&r.ttr),
            fmt(&r.tutor)
        ));
        if r.ttr.len() < MIN_TRIALS {
            continue;
        }
        enough += 1;
        let (f, l) = thirds(&r.ttr).expect("three trials");
        let (tf, tl) = thirds(&r.tutor).expect("three trials");
        ttr_first += f;
        ttr_last += l;
        tutor_first += tf;
        tutor_last += tl;
        ttr_down += usize::from(slope(&r.ttr) < 0.0);
        tutor_down += usize::from(slope(&r.tutor) <= 0.0);
    }
    let n = enough.max(1) as f64;
    report.push_str(&format!(
        "seeds with ≥ {MIN_TRIALS} trials: {enough}/{}; time-to-reward first third {:.1} s → last third {:.1} s, \
         negative slope in {ttr_down}; tutor time first third {:.1} s → last third {:.1} s, non-positive slope in {tutor_down}",
        results.len(),
        ttr_first / n,
        ttr_last / n,
        tutor_first / n,
        tutor_last / n,
    ));
    println!("{report}");
    let half = results.len() / 2;
    assert_eq!(
        enough,
        results.len(),
        "every seed completes {MIN_TRIALS} trials\n{report}"
    );
    assert!(
        ttr_last < ttr_first,
        "time-to-reward falls from the first third to the last\n{report}"
    );
    assert!(
        ttr_down > half,
        "time-to-reward slope is negative in most seeds\n{report}"
    );
    assert!(
        tutor_last < tutor_first,
        "tutor time falls from the first third to the last\n{report}"
    );
    assert!(
        tutor_down > half,
        "tutor-time slope is non-positive in most seeds\n{report}"
    );
}
