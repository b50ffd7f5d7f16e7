//! Every implemented experiment of `xmmm experiment` at reduced size (`Size::Quick`, few
//! seeds): it runs, writes its outputs, computes each pass criterion, and each verdict is the
//! one pinned here. A criterion the model as implemented does not meet is pinned as failing
//! with a FIXME naming the observed cause (docs/experiments.md has the figures), so that a
//! change that makes it hold fails here and is noticed — then the pin becomes the real
//! assertion. Nothing here is timed.

mod common;

use common::{pin, quick_experiment as quick};
use xmmm_evals::experiments::registry;

#[test]
fn the_registry_lists_every_issue_experiment_and_marks_the_missing_ones() {
    let names: Vec<&str> = registry().iter().map(|e| e.name).collect();
    for n in [
        "navigation",
        "problem-solving",
        "nta-validation",
        "fear",
        "bonding-dominant",
        "bonding-naturalistic",
        "lesion",
        "focus-clamp",
        "generalisation-urgency",
        "drive-constraints",
        "rbp-delay",
        "cycle-rate",
        "gut-feel",
        "daydreaming",
        "sleep-dreaming",
        "entertainment",
        "psychopathology",
    ] {
        assert!(names.contains(&n), "{n} listed");
    }
    let mut out = Vec::new();
    let args = xmmm_evals::experiments::cli::ExperimentArgs {
        name: None,
        list: true,
        seeds: None,
        first_seed: 1,
        out: None,
        force: false,
        quick: false,
        no_plots: false,
        settings: Vec::new(),
    };
    xmmm_evals::experiments::cli::run(&args, &mut out).expect("lists");
    let text = String::from_utf8(out).expect("utf-8");
    for e in registry() {
        let line = text
            .lines()
            .find(|l| l.starts_with(e.name))
            .expect("a line per experiment");
        assert_eq!(line.contains("[not implemented]"), !e.implemented(), "{line}");
    }
}

#[test]
fn rbp_delay_is_a_step_not_an_exponential() {
    let r = quick("rbp-delay", 3);
    pin(&r, &[true, true, true]);
}

#[test]
fn navigation_trends_and_if_gradient() {
    let r = quick("navigation", 3);
    // FIXME(core): over three seeds the matched time-to-reward and tutor-time slopes and the IF
    // gradient hold, but the path-length slope's CI reaches above zero, the free arm's later
    // hunger trials take longer (slope +7.3 [2.0, 12.4] s per trial) and its tutor-time CI
    // reaches above zero (−0.44 [−1.11, 0.05]); at full size (docs/experiments.md) every
    // matched criterion, the free tutor time and the IF gradient hold, and the free arm's
    // time-to-reward still rises (+0.75 [0.23, 1.33]).
    pin(&r, &[true, false, true, false, false, true]);
}

#[test]
fn problem_solving_search_after_the_button_moves() {
    let r = quick("problem-solving", 3);
    // FIXME(core): after the switch the trained agent executes many stored candidates
    // (directed threading runs) but rarely presses the new button within the limit: the
    // stored candidates are route fragments toward the old button and no association couples
    // "button panel" with "try another button" (docs/experiments.md).
    // Directed threading does try many stored candidates (the pin's one pass).
    pin(&r, &[false, true, false]);
}

#[test]
fn nta_validation_completion_and_latency() {
    let r = quick("nta-validation", 3);
    // The NTA only adds candidates that the Linking Algorithm re-scores beside the exact top-k,
    // so its task completion equals the serial agent's on every task (the three completion
    // criteria pass, and every seed's two arms run identical trials); the ≥ 10× latency
    // criterion fails at these database sizes (a few thousand associations), where one serial
    // step is a scan of microseconds and K = 100 index queries are not.
    pin(&r, &[true, true, true, false]);
    let identical = r
        .metrics
        .iter()
        .find(|m| m.name == "seeds whose two arms ran identical trials")
        .expect("the identity metric");
    assert_eq!(identical.mean, 1.0, "{identical:?}");
}

#[test]
fn fear_acquired_phobia_and_extinction() {
    let r = quick("fear", 3);
    // FIXME(core): conditioning leaves pain-tagged associations whose recall does not reach
    // the sight pose (no S-match, AS on sight ≈ 0), so acquired fear shows neither elevated
    // AS on sight nor avoidance. Phobia seeding, the phobia's resistance to extinction and the
    // acquired fear's IF decay hold (as at full size).
    pin(&r, &[false, false, true, true, true]);
}

#[test]
fn drive_constraints_gustatory_delay_and_inhibition() {
    let r = quick("drive-constraints", 3);
    // FIXME(core): with the 20 s gustatory delay the agent still returns to food about twice
    // per window (the delay only postpones the rise; after it the tutor brings the agent back
    // to an unfinished meal); without the delay it returns more often, but the CI over three
    // seeds includes 0.5. The thirst→hunger inhibition holds.
    pin(&r, &[false, true]);
}

#[test]
fn lesion_dissociation() {
    let r = quick("lesion", 3);
    // FIXME(core): at full size (20 seeds) the lesioned agent fails in the *familiar*
    // condition too: back at a training start pose the agent's percepts are never an exact
    // match of a stored anchor state (continuous pose, camera and drive values), so the
    // Linking Algorithm's mode is a partial match and needs threading; S1 §5.5's "previously
    // trained sensory context at high fidelity" does not arise in this world. Over three seeds
    // the familiar difference's CI happens to reach 0 (a pass) and the distress-reflex fallback
    // holds, while the changed-condition difference, which holds at full size, does not clear
    // 0 (0.22 [−0.33, 0.67]).
    pin(&r, &[true, false, true]);
}

#[test]
fn focus_clamp_performance_against_focus() {
    let r = quick("focus-clamp", 3);
    // FIXME(core): performance is a step, not a line (quick, seeds 1–3: success 0.11 at Focus
    // 0, 0.33 at 0.5 and 1.0, identical trials at every Focus ≥ 0.2 in the 0.2-step run): in
    // this core Focus only switches undirected → directed threading at θ_act = 0.10 and scales
    // CS_eff, and above θ_act the trained candidates pass the Linking Algorithm's filter at
    // every Focus value, so nothing of S0 Eq. 35's graded "deliberative capacity" reaches
    // behaviour (docs/experiments.md).
    pin(&r, &[false, false]);
}

#[test]
fn cycle_rate_falls_with_database_size() {
    let r = quick("cycle-rate", 1);
    // Only the criteria's computation is asserted: the verdicts are wall-clock figures.
    assert_eq!(r.criteria.len(), 2);
}

#[test]
fn generalisation_urgency_rises_with_deprivation() {
    let r = quick("generalisation-urgency", 3);
    // FIXME(core): with the food moved 0.16 m, success does not rise with |DE_PD|: over three
    // seeds the per-level success is 0.44, 0.44, 0.56 at 0.15/0.50/0.85, so the three means
    // are ordered (Spearman ρ 0.87, the monotonic criterion passes) while both slope CIs
    // include 0; at full size success falls at the highest level (0.79 at 0.75, 0.32 at 0.90)
    // and all three criteria fail. The partial matches that CS_eff (S3.1) admits at higher
    // deprivation are route fragments toward the old place (docs/experiments.md).
    pin(&r, &[false, false, true]);
}

#[test]
fn bonding_dominant_proximity_pain_conflict_compound() {
    let r = quick("bonding-dominant", 3);
    // FIXME(core): (1) proximity: the innate search-and-approach reflex reaches the contact
    // floor in every seed (about 4 s from birth), but the agent then stays within 0.15 m only
    // 19–92% of the time. Once SB is satiated on the floor (ES below θ_act after about 7 s)
    // every drive is below θ_act and the undirected exploration walk takes it off; when SB is
    // prime again, learned Approach associations (RBP-reinforced copies of the reflex's action,
    // scoring above `reflex_override_score`) pre-empt the search, and the world's Approach
    // heads for the nearest coloured object in view, which away from the floor is often not
    // the panel. (4) compound reward: associations stored on the contact floor have a
    // *lower* mean IF when the feeder also feeds (−0.027): eating there makes hunger the prime
    // drive of the floor snapshots, and hunger's RBP credits only its own snapshots
    // (`rbp_prime_drive_only`), so the two drives' satiation events do not compound on one
    // association. Pain sub-test and existential conflict hold.
    pin(&r, &[false, true, true, false]);
}

#[test]
fn bonding_naturalistic_secure_base_fear_compound_swap() {
    let r = quick("bonding-naturalistic", 3);
    // FIXME(core): sorties do not lengthen in time or space (CIs include 0): in undirected
    // threading the agent's sorties are the exploration random walk, which nothing in the
    // core lengthens. Compound reward fails as in bonding-dominant. Fear-conditioned
    // inhibition and the swapped-panel preference hold at full size (20 seeds) but their CIs
    // do not clear 0.5 / 0 over three seeds.
    pin(&r, &[false, false, false, false, false]);
}
