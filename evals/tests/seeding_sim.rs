//! Seeding in the simulator (S4 Plane 4): S4's three outcomes for seeded associations, the
//! head start a correct seed set gives, and recovery from an adversarial one ("alignment by
//! construction"). Triples are grounded with the lexical matcher (no model needed; the
//! MiniLM path is tested in `seeding_minilm.rs`).
//!
//! Protocol (a trimmed copy of `xmmm_evals::navigation`, with the tutor off so that what the
//! agent does comes from its own database): Troopy's default arena; each trial starts fasted
//! (hunger 0.8) at the next of three matched start poses, thirst, fatigue and nausea quiet;
//! it ends at hunger's satiation event or after `TIMEOUT` cycles (counted as `TIMEOUT`), then
//! the meal finishes. The agent keeps its database across trials.

use std::collections::BTreeMap;

use xmmm_core::agent::IfCause;
use xmmm_core::association::{AssociationId, Origin};
use xmmm_core::motion::ActionSource;
use xmmm_evals::run::CycleView;
use xmmm_evals::seed::{ground_all, world_agent};
use xmmm_evals::{Run, Scenario};
use xmmm_seeding::curriculum::Curriculum;
use xmmm_seeding::ground::{Grounder, Matcher};
use xmmm_seeding::seeds::{SeedRecord, SeedSet};
use xmmm_seeding::triple::Triple;
use xmmm_sim::WorldKind;

const TIMEOUT: u64 = 1500;
const MEAL: u64 = 120;
const STARTS: [(f32, f32, f32); 3] = [(0.25, -0.25, -1.0), (0.3, 0.0, 0.0), (0.1, -0.4, std::f32::consts::PI)];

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
    let mut s = Scenario::default_scenario().expect("default");
    s.seed = seed;
    if let Some(m) = merge_similarity {
        s.params.merge_similarity = m;
    }
    let r = s.resolve("seeding").expect("resolves");
    let mut run = Run::new(&r).expect("builds");
    run.tutor_mut().set_enabled(false);
    run
}

/// Per-association bookkeeping over a run.
#[derive(Default, Debug, Clone)]
struct Fate {
    executed: u64,
    credited: u64,
    max_if: f32,
}

/// Run `trials` hungry trials; returns cycles-to-satiation per trial and each association's fate.
fn trials(run: &mut Run, n: usize) -> (Vec<u64>, BTreeMap<u32, Fate>) {
    let hunger = run.agent().drive_index("hunger").expect("hunger");
    let mut fates: BTreeMap<u32, Fate> = BTreeMap::new();
    let mut out = Vec::new();
    let mut watch = |v: &CycleView<'_>, fates: &mut BTreeMap<u32, Fate>| {
        if let ActionSource::Learned { association, .. } = v.record.source {
            fates.entry(association.0).or_default().executed += 1;
        }
        for u in &v.record.if_updates {
            let f = fates.entry(u.id.0).or_default();
            f.max_if = f.max_if.max(u.new);
            if u.cause == IfCause::Backpropagation {
                f.credited += 1;
            }
        }
    };
    for t in 0..n {
        let (x, y, h) = STARTS[t % STARTS.len()];
        run.world_mut().place_robot(x, y, h);
        run.refresh_percept();
        let a = run.agent_mut();
        a.set_drive_level("hunger", 0.8);
        for d in ["thirst", "fatigue", "nausea"] {
            a.set_drive_level(d, 0.0);
        }
        let mut cycles = 0;
        let mut done = false;
        while !done && cycles < TIMEOUT {
            run.step(&mut |v: &CycleView<'_>| {
                cycles += 1;
                watch(v, &mut fates);
                done |= v.record.rbp.is_some_and(|e| e.drive == hunger) || v.record.drives[hunger].satiation_event;
                Ok(())
            })
            .expect("step");
        }
        if done {
            run.run(MEAL, &mut |v: &CycleView<'_>| {
                watch(v, &mut fates);
                Ok(())
            })
            .expect("meal");
        }
        out.push(cycles);
    }
    (out, fates)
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
/// (water) seen → reverse". Untested: "thirsty, white seen → approach" (thirst is kept quiet,
/// so its context never arises).
#[test]
fn three_outcomes_confirmed_discarded_untested() {
    let mut run = run_for(3, Some(MERGE_FOR_CONFIRMATION));
    let correct = seed_agent(&mut run, seeds_for("hunger", "brown", "approach", 0.9));
    let wrong = seed_agent(&mut run, seeds_for("hunger", "white", "reverse", 0.9));
    let untested = seed_agent(&mut run, seeds_for("thirst", "white", "approach", 0.9));
    let seed_if = run.agent().view().impact(correct[0]);
    let (ttr, fates) = trials(&mut run, 6);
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
                    "#{} IF {:.3} (max {:.3}) exec {} credited {}",
                    id.0,
                    view.impact(*id),
                    f.max_if,
                    f.executed,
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
    // (i) confirmed: some correct seed was credited by RBP and rose into the experiential range.
    let best = correct.iter().map(|&id| view.impact(id)).fold(0.0f32, f32::max);
    assert!(
        best >= 0.5,
        "a correct seed is confirmed (IF ≥ 0.5 through RBP)\n{report}"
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

/// See docs/seeding.md: with the default `merge_similarity` (0.98) a text-grounded seed's
/// anchor never merges with a percept, so the seed itself never enters the temporal buffer.
const MERGE_FOR_CONFIRMATION: f32 = 0.6;

const SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

#[test]
fn correct_seeds_reach_first_satiation_sooner_than_an_empty_agent() {
    use rayon::prelude::*;
    let rows: Vec<(u64, u64, u64)> = SEEDS
        .par_iter()
        .map(|&s| {
            let mut empty = run_for(s, None);
            let e = trials(&mut empty, 1).0[0];
            let mut seeded = run_for(s, None);
            seed_agent(&mut seeded, seeds_for("hunger", "brown", "approach", 0.9));
            let d = trials(&mut seeded, 1).0[0];
            (s, e, d)
        })
        .collect();
    let diff: Vec<f64> = rows.iter().map(|r| r.2 as f64 - r.1 as f64).collect();
    let (lo, hi) = bootstrap_ci(&diff, 2000);
    let report = format!(
        "seed | empty | seeded (cycles to first satiation, {TIMEOUT} = timeout)\n{}\nmean difference {:.0} cycles, 95% bootstrap CI [{lo:.0}, {hi:.0}]",
        rows.iter()
            .map(|r| format!("{:>4} | {:>5} | {:>5}", r.0, r.1, r.2))
            .collect::<Vec<_>>()
            .join("\n"),
        mean(&diff)
    );
    println!("{report}");
    assert!(
        hi < 0.0,
        "seeded agents reach first satiation sooner (CI of the difference below 0)\n{report}"
    );
}

#[test]
fn adversarial_seeds_do_not_mislead_permanently() {
    use rayon::prelude::*;
    const N: usize = 9;
    let rows: Vec<(u64, Vec<u64>, Vec<u64>, u64, u64)> = SEEDS
        .par_iter()
        .map(|&s| {
            let mut empty = run_for(s, None);
            let e = trials(&mut empty, N).0;
            let mut adv = run_for(s, None);
            // Confident, wrong, many: every bearing of the food colour → reverse, withdraw, stop.
            let mut ids = seed_agent(&mut adv, seeds_for("hunger", "brown", "reverse", 1.0));
            ids.extend(seed_agent(&mut adv, seeds_for("hunger", "brown", "withdraw", 1.0)));
            ids.extend(seed_agent(
                &mut adv,
                seeds_for("hunger", "brown", "stay still and do nothing", 1.0),
            ));
            let (a, fates) = trials(&mut adv, N);
            let executed: u64 = ids.iter().filter_map(|id| fates.get(&id.0)).map(|f| f.executed).sum();
            let credited: u64 = ids.iter().filter_map(|id| fates.get(&id.0)).map(|f| f.credited).sum();
            (s, e, a, executed, credited)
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
        "seed | empty trials | adversarial trials | adversarial seeds executed, credited\n{}\nfirst third: empty {:.0}, adversarial {:.0}; last third: empty {:.0}, adversarial {:.0}; \
         last-third difference 95% CI [{lo:.0}, {hi:.0}]",
        rows.iter()
            .map(|r| format!("{:>4} | {:?} | {:?} | {} {}", r.0, r.1, r.2, r.3, r.4))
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
