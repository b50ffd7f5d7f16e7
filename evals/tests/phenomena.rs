//! The S3 phenomena experiments of `xmmm experiment` (gut feel, daydreaming, sleep dreaming,
//! entertainment, psychopathology) at reduced size (`Size::Quick`, three seeds): each runs,
//! writes its outputs, computes each pass criterion, and each verdict is the one pinned here.
//! A criterion the model as implemented does not meet is pinned as failing with a FIXME naming
//! the observed cause, so that a change that makes it hold fails here and is noticed. Nothing
//! here is timed.

mod common;

use common::{pin, quick_experiment};
use xmmm_evals::experiments::Report;

const SEEDS: usize = 3;

fn quick(name: &str) -> Report {
    quick_experiment(name, SEEDS)
}

#[test]
fn gut_feel_has_the_sign_of_the_stimulus_history_on_first_sight() {
    let r = quick("gut-feel");
    // FIXME: the band's first-cycle GF is positive, not negative. RBP at the pain drive's
    // satiation event (relief as the withdrawal reflex takes the robot off the band) re-tags
    // the pain associations' AS_j toward the relief SE, and S-match at s_match_threshold 0.6
    // is barely selective (GF ≈ 0.4 at every pose), so the aversion S3.3 predicts is not there
    // to recall. GF(food) − GF(band) is small but positive: +0.024 [0.010, 0.049] over three
    // seeds, +0.025 [0.020, 0.031] at full size.
    pin(&r, &[true, false, true, true]);
}

#[test]
fn daydreaming_follows_satiation() {
    let r = quick("daydreaming");
    pin(&r, &[true, true, true, true]);
}

#[test]
fn sleep_suppresses_motor_output_while_threading_goes_on() {
    let r = quick("sleep-dreaming");
    // FIXME: dream problem solving fails: RBP credits the temporal buffer (this sleep's own
    // stored snapshots, action Stop), never the associations recalled into the ECB, and the
    // dreamt-of need (hunger) cannot be satiated asleep, so no dream recall is reinforced.
    pin(&r, &[true, true, true, true, false]);
}

#[test]
fn entertainment_voluntary_deprivation_is_not_produced() {
    let r = quick("entertainment");
    // FIXME: S3.4's voluntary deprivation does not emerge: the core has no mechanism that
    // self-generates a deprivation. With every drive below θ_act the agent is in undirected
    // threading, whose recall supplies no action; it explores, its recall of the pain band is
    // tagged as relief (AS_j > 0, see gut-feel), and it has less self-generated AS than the
    // naive agent, not more. At full size (20 seeds) the trained agent spends more cycles in
    // the stressor zone (581 against 494) and gets more SE per cycle (0.033 against 0.024)
    // than the naive one, but neither CI clears 0.5 (both did before the Withdraw fix of 25
    // Dec 2026, docs/experiments.md); over three seeds neither does either.
    pin(&r, &[true, false, false, false]);
}

#[test]
fn psychopathology_derangements_against_control() {
    let r = quick("psychopathology");
    // FIXME: at full size (20 seeds) no arm shows its S3 signature. Depression: the κ+ cut
    // barely touches hunger's SE, which is mostly the raw recovery rate (its largest value is
    // already 1.0 in control), and arms diverge by trajectory — over these three seeds
    // learned helplessness happens to pass (P 0.89 [0.67, 1]); anxiety: recall in undirected threading does not
    // feed ES_AS (only the gut-feel term does, and the pain associations are tagged as
    // relief), so AS at rest is 0 in every arm; addiction: κ+ is one gain for every drive, SE
    // already exceeds the 0.3 ceiling in control, and a saturating BSOR does not raise IF
    // (RBP uses the unenhanced SE).
    pin(&r, &[false, true, false, false, false, false]);
}
