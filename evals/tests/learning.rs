//! End-to-end learning (S1 §5.1, the RBP result) in the default scenario, with the controlled
//! protocol of S1 §6.1 (`xmmm_evals::navigation`): each trial starts fasted (hunger 0.8) at
//! one of three matched start poses, used in turn; the agent is left to itself for
//! `tutor_delay_cycles`, after which the tutor may guide it; the trial ends at hunger's
//! satiation event or after `timeout_cycles`. The agent keeps its Association Database across
//! trials and starts empty. (The three poses are the three tried one at a time while this
//! protocol was written; taken alone, two of them met the criterion on 4 seeds and one did not.
//! They are used together so the result does not rest on a chosen pose.)
//!
//! The criterion, over `SEEDS`:
//!
//! 1. the mean over seeds of the last third's mean time-to-reward is below the first third's,
//!    and the least-squares slope of time-to-reward against trial index is negative in more
//!    than half of the seeds;
//! 2. the same for tutor time (slope at most zero).
//!
//! Observed (seeds 1–8, 15 trials from three matched starts, printed by `cargo test -p
//! xmmm-evals --test learning -- --nocapture`): mean time-to-reward 21.6 s (first third) →
//! 15.9 s (last third), slope negative in 7 of 8 seeds; tutor time 5.6 s → 2.5 s, slope ≤ 0 in
//! 7 of 8. docs/experiments.md gives the same protocol on held-out seeds (`xmmm experiment
//! navigation --seeds N --first-seed F`): 1–20, 21–60, 61–100 and 101–200 all meet it (the
//! weakest, 101–200: 21.1 → 19.1 s, 66 of 100 negative slopes), and there the CIs of the mean
//! slopes lie below zero as well.
//!
//! History: these figures are after the world's Withdraw fix of 25 Dec 2026 (`sim/src/sim.rs`:
//! Withdraw keeps moving away from rear pain for a few cycles and turns away from, not toward,
//! what it sees; the old one could hold an agent at the pain band's edge). With the tutor fix
//! below but not that one, seeds 1–8 gave 21.9 → 19.7 s (6/8) and 4.7 → 3.5 s (7/8), and the
//! held-out set 21–60 missed the criterion (17 of 40 negative slopes). Before that day's tutor
//! fix the criterion was pinned here as unmet (22.0 → 24.1 s, 4/8; 4.9 → 5.3 s, 4/8), and on
//! held-out seeds the defaults got *worse* with experience. The cause
//! was the tutor, not the core: its obstacle escapes grew with every escape and were reset
//! only when the tutor itself touched the food, so in trials that the agent's own press ended
//! they never shrank. Later trials then began with the largest escape, a turn of about 290°,
//! and behind the feeder panel the tutor looped for the rest of the trial
//! (`sim/tests/tutor.rs`, `earlier_escapes_do_not_trap_the_tutor`). Until 18 Dec 2026 the
//! first third took 39.0 s: pain relief after a bump credited the hunger-driven step into the
//! wall through Autonomic Stress, and a failed candidate was forgotten as soon as the bump
//! changed the context (spec-notes §9 and §14).

use rayon::prelude::*;
use xmmm_evals::metrics::{slope, thirds};
use xmmm_evals::navigation::{NavTrial, Protocol, navigation_trials};
use xmmm_evals::{Run, Scenario};

const SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

fn run_seed(seed: u64) -> Vec<NavTrial> {
    let mut s = Scenario::default_scenario().expect("default scenario");
    s.seed = seed;
    let r = s.resolve("default").expect("resolves");
    let mut run = Run::new(&r).expect("builds");
    navigation_trials(&mut run, &Protocol::default()).expect("runs")
}

fn fmt(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(" ")
}

#[test]
fn time_to_reward_and_tutor_time_over_controlled_trials() {
    let protocol = Protocol::default();
    let results: Vec<(u64, Vec<NavTrial>)> = SEEDS.par_iter().map(|&s| (s, run_seed(s))).collect();
    let dt = 0.1;
    let mut report = String::from("seed | time-to-reward (s) | tutor time (s)\n");
    let (mut ttr_first, mut ttr_last, mut tutor_first, mut tutor_last) = (0.0, 0.0, 0.0, 0.0);
    let (mut ttr_down, mut tutor_down) = (0, 0);
    for (seed, trials) in &results {
        assert_eq!(trials.len(), protocol.trials, "every trial ran");
        let ttr: Vec<f64> = trials.iter().map(|t| t.cycles as f64 * dt).collect();
        let tutor: Vec<f64> = trials.iter().map(|t| t.tutor_cycles as f64 * dt).collect();
        report.push_str(&format!("{seed:>4} | {} | {}\n", fmt(&ttr), fmt(&tutor)));
        let (f, l) = thirds(&ttr).expect("three trials");
        let (tf, tl) = thirds(&tutor).expect("three trials");
        ttr_first += f;
        ttr_last += l;
        tutor_first += tf;
        tutor_last += tl;
        ttr_down += usize::from(slope(&ttr) < 0.0);
        tutor_down += usize::from(slope(&tutor) <= 0.0);
    }
    let n = results.len() as f64;
    report.push_str(&format!(
        "time-to-reward first third {:.1} s → last third {:.1} s, negative slope in {ttr_down}/{}; \
         tutor time first third {:.1} s → last third {:.1} s, non-positive slope in {tutor_down}/{}",
        ttr_first / n,
        ttr_last / n,
        results.len(),
        tutor_first / n,
        tutor_last / n,
        results.len(),
    ));
    println!("{report}");

    // What holds.
    for (seed, trials) in &results {
        assert!(
            trials.iter().any(|t| t.success),
            "seed {seed}: some trial reaches food\n{report}"
        );
        let learned: u64 = trials.iter().map(|t| t.learned_cycles).sum();
        let tutored: u64 = trials.iter().map(|t| t.tutor_cycles).sum();
        assert!(
            learned > tutored,
            "seed {seed}: learned associations take over from the tutor\n{report}"
        );
    }

    // The criterion.
    let half = results.len() / 2;
    assert!(
        ttr_last < ttr_first && ttr_down > half,
        "time-to-reward falls over trials (last third below first, negative slope in more than half the seeds)\n{report}"
    );
    assert!(
        tutor_last < tutor_first && tutor_down > half,
        "tutor time falls over trials (last third below first, non-positive slope in more than half the seeds)\n{report}"
    );
}
