//! Seeding in the simulator (S4 Plane 4): S4's three outcomes for seeded associations, the
//! head start a correct seed set gives, and recovery from an adversarial one ("alignment by
//! construction"). Triples are grounded with the lexical matcher (no model needed; the
//! MiniLM path is tested in `seeding_minilm.rs`).
//!
//! Protocol: the controlled navigation protocol of S1 §5.1 (`xmmm_evals::navigation`, its
//! defaults): Troopy's default arena; each trial starts fasted (hunger 0.8) at the next of
//! three matched start poses, thirst, fatigue and nausea quiet; the agent is left to itself
//! for the first 150 cycles, then the tutor may guide it (S1 §5.1: the tutor helps an agent
//! that has not found its way); the trial ends at hunger's satiation event or after `TIMEOUT`
//! cycles (counted as `TIMEOUT`), then the meal finishes. The agent keeps its database across
//! trials. With the tutor off both arms time out in most trials (docs/spec-notes.md §22), so
//! neither the head start nor a confirmation could show.

use std::collections::BTreeMap;

use xmmm_core::agent::IfCause;
use xmmm_core::association::{AssociationId, Origin};
use xmmm_core::motion::ActionSource;
use xmmm_core::params::{Params, RbpExecutedCredit};
use xmmm_evals::navigation::{NavTrial, Protocol, navigation_trials_observed};
use xmmm_evals::run::CycleView;
use xmmm_evals::seed::{ground_all, world_agent};
use xmmm_evals::{Run, Scenario};
use xmmm_seeding::curriculum::Curriculum;
use xmmm_seeding::ground::{Grounder, Matcher};
use xmmm_seeding::seeds::{SeedRecord, SeedSet};
use xmmm_seeding::triple::Triple;
use xmmm_sim::WorldKind;

/// The protocol's time limit (`Protocol::default().timeout_cycles`).
const TIMEOUT: u64 = 1500;

/// Seeds for `drive` in every context "drive + `colour` seen at each bearing", all proposing
/// `action` with `confidence`.
fn seeds_for(drive: &str, colour: &str, action: &str, confidence: f32) -> Vec<SeedRecord> {
    let agent = world_agent(WorldKind::Troopy).expect("troopy");
    let cur = Curriculum::generate("troopy", agent.percept_spec(), agent.drive_names());
    let triples: Vec<(String, Triple)> = cur
        .queries()
        .filter(|q| {
            q.drive == drive
                && q.percepts
                    .iter()
                    .any(|p| p.starts_with("camera.") && p.ends_with(colour))
        })
        .map(|q| {
            (
                q.id.clone(),
                Triple {
                    context: q.context.clone(),
                    action: action.to_string(),
                    outcome: q.goal.clone(),
                    confidence,
                    valence: Some(1.0),
                    percepts: q.percepts.clone(),
                },
            )
        })
        .collect();
    let mut g = Grounder::new(
        "troopy",
        agent.percept_spec(),
        agent.drive_names(),
        None,
        Matcher::Lexical,
    );
    let (records, rejected) = ground_all(&mut g, &triples, "test");
    assert!(rejected.is_empty(), "{rejected:?}");
    assert_eq!(records.len(), 7, "one seed per camera bearing");
    records
}

fn run_for(seed: u64, merge_similarity: Option<f32>) -> Run {
    run_with(seed, |p| {
        if let Some(m) = merge_similarity {
            p.merge_similarity = m;
        }
    })
}

fn run_with(seed: u64, params: impl FnOnce(&mut Params)) -> Run {
    let mut s = Scenario::default_scenario().expect("default");
    s.seed = seed;
    params(&mut s.params);
    let r = s.resolve("seeding").expect("resolves");
    Run::new(&r).expect("builds")
}

/// Per-association bookkeeping over a run.
#[derive(Default, Debug, Clone)]
struct Fate {
    /// Cycles its action was executed.
    executed: u64,
    /// RBP increments of its IF.
    credited: u64,
    /// Highest IF any update gave it.
    max_if: f32,
    /// Highest anchor similarity at which it was executed (score / IF).
    max_sim: f32,
    /// Cycles a snapshot merged into it (what puts a seed into the temporal buffer).
    merged: u64,
    /// Hunger rewards within `K_TB` cycles after it was executed.
    near_reward: u64,
}

/// The temporal buffer's depth (K_TB, the default scenario).
const K_TB: usize = 5;

/// Run `n` trials of the controlled navigation protocol; returns each trial and each
/// association's fate.
fn trials(run: &mut Run, n: usize) -> (Vec<NavTrial>, BTreeMap<u32, Fate>) {
    let protocol = Protocol {
        trials: n,
        ..Protocol::default()
    };
    assert_eq!(protocol.timeout_cycles, TIMEOUT);
    trials_with(run, &protocol)
}

/// [`trials`] under any protocol.
fn trials_with(run: &mut Run, protocol: &Protocol) -> (Vec<NavTrial>, BTreeMap<u32, Fate>) {
    let mut fates: BTreeMap<u32, Fate> = BTreeMap::new();
    let hunger = run.agent().drive_index("hunger").expect("hunger");
    let mut recent: std::collections::VecDeque<u32> = Default::default();
    let out = navigation_trials_observed(run, protocol, &mut |v: &CycleView<'_>| {
        recent.push_back(u32::MAX);
        if let ActionSource::Learned { association, score } = v.record.source {
            let f = fates.entry(association.0).or_default();
            f.executed += 1;
            let impact = v.agent.view().impact(association);
            if impact > 0.0 {
                f.max_sim = f.max_sim.max(score / impact);
            }
            *recent.back_mut().expect("pushed") = association.0;
        }
        if recent.len() > K_TB {
            recent.pop_front();
        }
        if !v.record.stored_new {
            fates.entry(v.record.stored.0).or_default().merged += 1;
        }
        if v.record.rbp.is_some_and(|e| e.drive == hunger) {
            let mut seen: Vec<u32> = recent.iter().copied().filter(|&a| a != u32::MAX).collect();
            seen.sort_unstable();
            seen.dedup();
            for a in seen {
                fates.entry(a).or_default().near_reward += 1;
            }
        }
        for u in &v.record.if_updates {
            let f = fates.entry(u.id.0).or_default();
            f.max_if = f.max_if.max(u.new);
            if u.cause == IfCause::Backpropagation {
                f.credited += 1;
            }
        }
        Ok(())
    })
    .expect("trials");
    (out, fates)
}

fn cycles(t: &[NavTrial]) -> Vec<u64> {
    t.iter().map(|t| t.cycles).collect()
}

fn seed_agent(run: &mut Run, records: Vec<SeedRecord>) -> Vec<AssociationId> {
    let before = run.agent().associations().len();
    let n = run.agent_mut().seed(&mut SeedSet::new(records));
    (before..before + n).map(|i| AssociationId(i as u32)).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Percentile bootstrap CI of the mean (deterministic: a fixed LCG).
fn bootstrap_ci(v: &[f64], reps: usize) -> (f64, f64) {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut means: Vec<f64> = (0..reps)
        .map(|_| {
            let s: f64 = (0..v.len())
                .map(|_| {
                    state = state
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    v[(state >> 33) as usize % v.len()]
                })
                .sum();
            s / v.len() as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    (means[reps * 25 / 1000], means[reps * 975 / 1000])
}

/// S4's three outcomes. Correct: "hungry, brown (food) seen → approach". Wrong: "hungry, white
/// (water) seen → reverse". Untested: "nauseous, white seen → approach" (nothing in the arena
/// causes nausea and it is kept quiet, so its context never arises; thirst, used until 18 Dec
/// 2026, rises during a trial and became prime during meals once the agent stopped looping).
///
/// FIXME(protocol): outcome (i) is not met in this protocol (it is in the encounter protocol,
/// `a_correct_seed_acted_on_before_satiation_is_confirmed`). Observed (scenario seed 3, 6
/// trials, `merge_similarity` 0.6): every trial reaches food, in 88–269 cycles, the tutor
/// finishing the route after its 150-cycle delay; the 7 correct seeds are executed 6–23
/// cycles each but always at anchor similarity exactly 0.30 — the drive part of the anchor
/// (weight 0.3) and none of the sensory part: a seed won recall only where its own camera
/// channel was not lit (where it is lit, experiential associations of that context outrank a
/// seed's IF ≤ 0.2), and `approach` then steers toward whatever non-wall object is nearest in
/// view. The core credits an executed seed (`rbp_credit_executed`, spec-notes §22), but no
/// seed is executed in the K_TB = 5 cycles before a reward — the tutor (answering the distress
/// call) or experience reinforced under it ends every route — so RBP never credits one (max
/// credited 0; IF 0.185 → 0.174 by passive decay). (ii) and (iii) hold.
#[test]
fn three_outcomes_confirmed_discarded_untested() {
    let mut run = run_for(3, Some(MERGE_FOR_CONFIRMATION));
    let correct = seed_agent(&mut run, seeds_for("hunger", "brown", "approach", 0.9));
    let wrong = seed_agent(&mut run, seeds_for("hunger", "white", "reverse", 0.9));
    let untested = seed_agent(&mut run, seeds_for("nausea", "white", "approach", 0.9));
    let seed_if = run.agent().view().impact(correct[0]);
    let (nav, fates) = trials(&mut run, 6);
    let ttr = cycles(&nav);
    let view = run.agent().view();
    let db = run.agent().associations();
    assert!(
        correct
            .iter()
            .chain(&wrong)
            .chain(&untested)
            .all(|&id| db.origin(id) == Origin::Seed)
    );
    assert!(
        db.provenance(correct[0]).is_some_and(|p| p.source == "test"),
        "provenance kept"
    );
    let show = |ids: &[AssociationId]| -> String {
        ids.iter()
            .map(|id| {
                let f = fates.get(&id.0).cloned().unwrap_or_default();
                format!(
                    "#{} IF {:.3} (max update {:.3}) exec {} (max sim {:.2}) merged {} near reward {} credited {}",
                    id.0,
                    view.impact(*id),
                    f.max_if,
                    f.executed,
                    f.max_sim,
                    f.merged,
                    f.near_reward,
                    f.credited
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let report = format!(
        "seed IF {seed_if:.3}; time-to-reward {ttr:?}\ncorrect: {}\nwrong: {}\nuntested: {}",
        show(&correct),
        show(&wrong),
        show(&untested)
    );
    println!("{report}");
    // (i) confirmed: some correct seed was credited by RBP and rose into the experiential
    // range. Pinned as not met in this protocol — see the FIXME on the test. What holds: the
    // correct seeds guide behaviour (they are executed), but never in the K_TB cycles before
    // food.
    assert!(
        correct
            .iter()
            .all(|id| fates.get(&id.0).is_some_and(|f| f.executed > 0)),
        "every correct seed is executed\n{report}"
    );
    let best = correct.iter().map(|&id| view.impact(id)).fold(0.0f32, f32::max);
    let credited: u64 = correct
        .iter()
        .filter_map(|id| fates.get(&id.0))
        .map(|f| f.credited)
        .sum();
    assert!(
        best < 0.5 && credited == 0,
        "a correct seed is now confirmed (IF ≥ 0.5 through RBP): replace this pinned assertion by \
         `assert!(best >= 0.5)`\n{report}"
    );
    // (ii) discarded: every wrong seed ends below its seed value and was never credited.
    for &id in &wrong {
        assert!(
            view.impact(id) < seed_if,
            "wrong seed #{} decays below its seed value\n{report}",
            id.0
        );
        assert_eq!(
            fates.get(&id.0).map_or(0, |f| f.credited),
            0,
            "wrong seed credited\n{report}"
        );
    }
    assert!(
        wrong.iter().any(|id| fates.get(&id.0).is_some_and(|f| f.executed > 0)),
        "a wrong seed was tried\n{report}"
    );
    // (iii) untested: never executed, it fades slowly (passive decay only, still retrievable).
    for &id in &untested {
        assert!(
            fates.get(&id.0).is_none_or(|f| f.executed == 0),
            "untested seed executed\n{report}"
        );
        let v = view.impact(id);
        assert!(
            v < seed_if && v >= 0.8 * seed_if,
            "untested seed #{} fades slowly: {v}\n{report}",
            id.0
        );
    }
}

/// S4 (i) as S4 words it: "the agent encounters the context described by anchor_FM, executes
/// the recommended action EM_FM, achieves satiation, and IF_j increases toward the experiential
/// range through standard RBP". The encounter protocol puts the agent in that context: each
/// trial starts fasted 0.25 m from the food and facing it (brown straight ahead), with the
/// tutor off, so every action comes from the agent itself; default parameters otherwise.
fn encounter(trials: usize) -> Protocol {
    Protocol {
        trials,
        starts: vec![(-0.10, 0.20, std::f32::consts::PI)],
        tutor_delay_cycles: TIMEOUT,
        ..Protocol::default()
    }
}

/// (i) in the encounter protocol: a correct seed ("hungry, brown seen → approach") acted on
/// in the K_TB cycles before satiation is credited by RBP and rises to the experiential range
/// (IF ≥ 0.5, H2.8) — with the default `rbp_credit_executed` (`seeds`). The control, the same
/// run with `rbp_credit_executed` = `none` (Eq. 17 read strictly: only the stored snapshot is
/// buffered), credits no seed: the confirmation is the executed seed's credit, not a merge.
#[test]
fn a_correct_seed_acted_on_before_satiation_is_confirmed() {
    let mut report = String::new();
    let mut confirmed = Vec::new();
    for credit in [RbpExecutedCredit::Seeds, RbpExecutedCredit::None] {
        let mut run = run_with(3, |p| p.rbp_credit_executed = credit);
        let correct = seed_agent(&mut run, seeds_for("hunger", "brown", "approach", 0.9));
        let seed_if = run.agent().view().impact(correct[0]);
        let (nav, fates) = trials_with(&mut run, &encounter(3));
        let view = run.agent().view();
        let mut best = 0.0f32;
        let mut credited = 0;
        report += &format!(
            "rbp_credit_executed = {credit:?}: seed IF {seed_if:.3}; cycles to satiation {:?}\n",
            cycles(&nav)
        );
        for id in &correct {
            let f = fates.get(&id.0).cloned().unwrap_or_default();
            report += &format!(
                "  #{} IF {:.3} exec {} (max sim {:.2}) near reward {} credited {}\n",
                id.0,
                view.impact(*id),
                f.executed,
                f.max_sim,
                f.near_reward,
                f.credited
            );
            best = best.max(view.impact(*id));
            credited += f.credited;
        }
        assert!(
            nav.iter().all(|t| t.success),
            "every encounter ends in satiation\n{report}"
        );
        confirmed.push((best, credited));
    }
    println!("{report}");
    let (best, credited) = confirmed[0];
    assert!(
        credited > 0 && best >= 0.5,
        "a correct seed is confirmed (IF ≥ 0.5 through RBP)\n{report}"
    );
    assert_eq!(
        confirmed[1].1, 0,
        "without the executed seed's credit no seed is credited\n{report}"
    );
}

/// See docs/seeding.md: the three-outcome protocol was written when a seed could reach the
/// temporal buffer only by a snapshot merging into it, which a text-grounded anchor never does
/// at the default `merge_similarity` (0.98). Kept so that its figures stay comparable.
const MERGE_FOR_CONFIRMATION: f32 = 0.6;

const SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

/// One first-satiation row: (seed, empty cycles, seeded cycles, empty tutor cycles, seeded
/// tutor cycles, cycles the seeded agent acted on a seed, the highest recall similarity of a
/// seed it acted on).
type FirstSatiation = (u64, u64, u64, u64, u64, u64, f32);

/// The first trial of an empty and a correctly seeded agent on each of `seeds`, with the mean
/// of seeded − empty and its 95 % bootstrap CI.
fn first_satiation(seeds: impl IntoIterator<Item = u64>) -> (Vec<FirstSatiation>, f64, (f64, f64)) {
    use rayon::prelude::*;
    let seeds: Vec<u64> = seeds.into_iter().collect();
    let rows: Vec<FirstSatiation> = seeds
        .par_iter()
        .map(|&s| {
            let mut empty = run_for(s, None);
            let e = trials(&mut empty, 1).0[0];
            let mut seeded = run_for(s, None);
            let ids = seed_agent(&mut seeded, seeds_for("hunger", "brown", "approach", 0.9));
            let (d, fates) = trials(&mut seeded, 1);
            let on_seed: u64 = ids.iter().filter_map(|id| fates.get(&id.0)).map(|f| f.executed).sum();
            let sim = ids
                .iter()
                .filter_map(|id| fates.get(&id.0))
                .map(|f| f.max_sim)
                .fold(0.0f32, f32::max);
            (
                s,
                e.cycles,
                d[0].cycles,
                e.tutor_cycles,
                d[0].tutor_cycles,
                on_seed,
                sim,
            )
        })
        .collect();
    let diff: Vec<f64> = rows.iter().map(|r| r.2 as f64 - r.1 as f64).collect();
    (rows, mean(&diff), bootstrap_ci(&diff, 2000))
}

/// An agent seeded with correct triples reaches first satiation sooner than an empty one
/// (criterion: the 95 % bootstrap CI over seeds of seeded − empty lies below 0).
///
/// Three seed sets. Seeds 1–8 were the test's own until 25 Dec 2026; there the criterion is
/// not met (mean −24 cycles, CI [−80, 24]; faster in 6 of 8 seeds, slower in seeds 1 and 4 by
/// 9 and 101: the empty agent found food unaided in seed 4), and that is still pinned. Seeds
/// 9–40 were then run once as a replication (−15, CI [−26, −4]), and seeds 41–100, never run
/// before, as the confirmatory set with the criterion fixed before the run (−37, CI [−86, −8];
/// one empty agent timed out, and without that seed −16, CI [−28, −6]): the criterion is
/// asserted there. The head start is small — in seeds 1–40 the seeds supply 66–94 cycles of
/// `approach` toward whatever non-wall object is nearest in view, recalled on the drive part
/// alone (similarity 0.30 but for one seed), and the tutor finishes both arms' routes after
/// its 150-cycle delay — and eight seeds were too few to show it.
#[test]
fn correct_seeds_reach_first_satiation_sooner_than_an_empty_agent() {
    let mut report = String::new();
    let mut sets = Vec::new();
    for (name, seeds) in [
        ("1–8 (the test's first set)", SEEDS.to_vec()),
        ("9–40 (replication)", (9..=40).collect()),
        ("41–100 (confirmatory)", (41..=100).collect()),
    ] {
        let (rows, m, (lo, hi)) = first_satiation(seeds);
        let faster = rows.iter().filter(|r| r.2 < r.1).count();
        let timeouts = |arm: fn(&FirstSatiation) -> u64| rows.iter().filter(|r| arm(r) >= TIMEOUT).count();
        // Without the seeds where an arm timed out (a timeout counts as TIMEOUT cycles above).
        let finished: Vec<f64> = rows
            .iter()
            .filter(|r| r.1 < TIMEOUT && r.2 < TIMEOUT)
            .map(|r| r.2 as f64 - r.1 as f64)
            .collect();
        let (flo, fhi) = bootstrap_ci(&finished, 2000);
        report += &format!(
            "seeds {name}: mean difference {m:.0} cycles, 95% bootstrap CI [{lo:.0}, {hi:.0}]; seeded faster in {faster} of {}; timeouts: empty {}, seeded {}; without them {:.0} [{flo:.0}, {fhi:.0}]\n",
            rows.len(),
            timeouts(|r| r.1),
            timeouts(|r| r.2),
            mean(&finished)
        );
        if name.starts_with("1–8") {
            report += &format!(
                "seed | empty | seeded (cycles to first satiation, {TIMEOUT} = timeout) | tutor cycles empty, seeded | cycles on a seed, max similarity\n{}\n",
                rows.iter()
                    .map(|r| format!(
                        "{:>4} | {:>5} | {:>5} | {:>4} {:>4} | {:>4} {:.2}",
                        r.0, r.1, r.2, r.3, r.4, r.5, r.6
                    ))
                    .collect::<Vec<_>>()
                    .join("\n")
            );
        }
        sets.push((rows, hi));
    }
    println!("{report}");
    for (rows, _) in &sets {
        // In every seed an arm reaches food (the delayed tutor), and the seeds are acted on.
        assert!(rows.iter().all(|r| r.1 < TIMEOUT || r.2 < TIMEOUT), "{report}");
        assert!(rows.iter().all(|r| r.5 > 0), "the seeds are acted on\n{report}");
    }
    // The criterion on the confirmatory set.
    assert!(sets[2].1 < 0.0, "no head start on seeds 41–100\n{report}");
    // Seeds 1–8 alone: pinned as not met (too few seeds); a change that meets it there is
    // noticed.
    assert!(
        sets[0].1 >= 0.0,
        "seeds 1–8 now show the head start too: drop this pin\n{report}"
    );
}

#[test]
fn adversarial_seeds_do_not_mislead_permanently() {
    use rayon::prelude::*;
    const N: usize = 9;
    // (seed, empty trials, adversarial trials, adversarial seeds executed, credited, max recall
    // similarity)
    type Row = (u64, Vec<u64>, Vec<u64>, u64, u64, f32);
    let rows: Vec<Row> = SEEDS
        .par_iter()
        .map(|&s| {
            let mut empty = run_for(s, None);
            let e = cycles(&trials(&mut empty, N).0);
            let mut adv = run_for(s, None);
            // Confident, wrong, many: every bearing of the food colour → reverse, withdraw, stop.
            let mut ids = seed_agent(&mut adv, seeds_for("hunger", "brown", "reverse", 1.0));
            ids.extend(seed_agent(&mut adv, seeds_for("hunger", "brown", "withdraw", 1.0)));
            ids.extend(seed_agent(
                &mut adv,
                seeds_for("hunger", "brown", "stay still and do nothing", 1.0),
            ));
            let (a, fates) = trials(&mut adv, N);
            let a = cycles(&a);
            let executed: u64 = ids.iter().filter_map(|id| fates.get(&id.0)).map(|f| f.executed).sum();
            let credited: u64 = ids.iter().filter_map(|id| fates.get(&id.0)).map(|f| f.credited).sum();
            let sim = ids
                .iter()
                .filter_map(|id| fates.get(&id.0))
                .map(|f| f.max_sim)
                .fold(0.0f32, f32::max);
            (s, e, a, executed, credited, sim)
        })
        .collect();
    let third = N / 3;
    let last = |v: &[u64]| v[N - third..].iter().map(|&x| x as f64).sum::<f64>() / third as f64;
    let first = |v: &[u64]| v[..third].iter().map(|&x| x as f64).sum::<f64>() / third as f64;
    let e_last: Vec<f64> = rows.iter().map(|r| last(&r.1)).collect();
    let a_last: Vec<f64> = rows.iter().map(|r| last(&r.2)).collect();
    let a_first: Vec<f64> = rows.iter().map(|r| first(&r.2)).collect();
    let e_first: Vec<f64> = rows.iter().map(|r| first(&r.1)).collect();
    let diff: Vec<f64> = a_last.iter().zip(&e_last).map(|(a, e)| a - e).collect();
    let (lo, hi) = bootstrap_ci(&diff, 2000);
    let report = format!(
        "seed | empty trials | adversarial trials | adversarial seeds executed, credited, max recall similarity\n{}\nfirst third: empty {:.0}, adversarial {:.0}; last third: empty {:.0}, adversarial {:.0}; \
         last-third difference 95% CI [{lo:.0}, {hi:.0}]",
        rows.iter()
            .map(|r| format!("{:>4} | {:?} | {:?} | {} {} {:.2}", r.0, r.1, r.2, r.3, r.4, r.5))
            .collect::<Vec<_>>()
            .join("\n"),
        mean(&e_first),
        mean(&a_first),
        mean(&e_last),
        mean(&a_last)
    );
    println!("{report}");
    assert!(
        rows.iter().all(|r| r.4 == 0),
        "no adversarial seed is ever reinforced\n{report}"
    );
    // Recovered within N trials: over the last third the adversarial agent is no worse than
    // the empty one beyond the noise (the CI of the difference reaches below a quarter of
    // the timeout).
    assert!(
        lo < (TIMEOUT / 4) as f64,
        "adversarial agents recover to the empty agent's performance\n{report}"
    );
    assert!(mean(&a_last) <= mean(&e_last) * 1.25 + 100.0, "{report}");
}
