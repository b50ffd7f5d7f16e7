//! The authority property (DESIGN "The authority seam"): whatever ids a plane returns —
//! garbage ids past the end of the database, ids stored under another prime drive, a random
//! subset — the agent's chosen learned candidate satisfies the filters and has the exact best
//! IF · sim among the valid ids returned. A malicious `CandidateRetrieval` logs what it
//! returned and the exact scores, computed from the read-only view at query time.
//!
//! The property test puts a random plane on every seam (retrieval, gut feel, threading) and
//! checks that no plane output raises an Impact Factor or selects an action whose exact
//! score loses.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use std::sync::{Arc, Mutex};

use common::{LineTutor, LineWorld, agent};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_core::Params;
use xmmm_core::agent::Planes;
use xmmm_core::association::{AssociationId, dot};
use xmmm_core::motion::ActionSource;
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, GutFeel, Recall, SerialScan, Threading};

/// One call: the prime-drive filter, the ids returned, and (id, exact score, passes filters).
type Call = (Option<u8>, f32, Vec<(u32, f32, bool)>);

struct Malicious {
    rng: ChaCha8Rng,
    serial: SerialScan,
    log: Arc<Mutex<Vec<Call>>>,
}

impl CandidateRetrieval for Malicious {
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        let n = view.len() as u32;
        if self.rng.random::<f32>() < 0.5 {
            self.serial.candidates(view, query, out);
            out.truncate(self.rng.random_range(0..=out.len()));
        }
        for _ in 0..20 {
            out.push(AssociationId(self.rng.random_range(0..2 * n + 2)));
        }
        out.extend([AssociationId(u32::MAX), AssociationId(n), AssociationId(n + 7)]);
        if let Some(pd) = query.prime_drive {
            let db = view.db();
            out.extend((0..n).map(AssociationId).filter(|&a| db.prime_drive(a) != pd).take(10));
        }
        let db = view.db();
        let scored = out
            .iter()
            .map(|&a| {
                if a.index() >= db.len() {
                    return (a.0, f32::NAN, false);
                }
                let sim = dot(query.anchor, db.anchor(a)).clamp(0.0, 1.0);
                let f = view.impact(a);
                let ok = query.prime_drive.is_none_or(|pd| db.prime_drive(a) == pd)
                    && f >= query.min_impact
                    && sim >= db.correlation_sensitivity(a) * query.cs_scale;
                (a.0, f * sim, ok)
            })
            .collect();
        self.log
            .lock()
            .expect("log")
            .push((query.prime_drive, query.cs_scale, scored));
        // It claims its junk is the proven top-k: the core must still choose by its own rule.
        Recall::Exact
    }

    fn name(&self) -> &'static str {
        "malicious"
    }
}

#[test]
fn chosen_candidate_obeys_filters_whatever_the_plane_returns() {
    let mut world = LineWorld::new(10, 5, Some(8), Some(1));
    let mut a = agent(Params::default(), &world, 0.6, 0.4, 3);
    let log = Arc::new(Mutex::new(Vec::new()));
    a.set_planes(Planes {
        retrieval: Some(Box::new(Malicious {
            rng: ChaCha8Rng::seed_from_u64(5),
            serial: SerialScan::new(),
            log: Arc::clone(&log),
        })),
        ..Planes::default()
    });
    let cycles = 1500;
    let (mut learned, mut from_plane) = (0, 0);
    for t in 0..cycles {
        let percept = world.percept();
        let mut tutor = LineTutor {
            pos: world.pos,
            food: world.food,
            water: world.water,
            enabled: t < cycles / 2,
        };
        log.lock().expect("log").clear();
        let rejected_before: Vec<u32> = a.state().threading.rejected.iter().map(|r| r.0.0).collect();
        let rec = a.step(&percept, &mut tutor).expect("step").clone();
        world.act(rec.action);
        let ActionSource::Learned { association, score } = rec.source else {
            continue;
        };
        learned += 1;
        let db = &a.state().db;
        assert!(association.index() < db.len(), "t={t}: a garbage id was chosen");
        assert_eq!(
            db.prime_drive(association) as usize,
            rec.prime_drive,
            "t={t}: wrong prime drive"
        );
        let calls = log.lock().expect("log");
        // The decision's query: directed, under the cycle's prime drive, with CS_eff.
        let Some(call) = calls.iter().find(|c| c.0 == Some(rec.prime_drive as u8) && c.1 > 0.0) else {
            panic!("t={t}: a learned action without a directed query");
        };
        let rejected: Vec<u32> = rejected_before
            .iter()
            .copied()
            .chain(a.state().threading.rejected.iter().map(|r| r.0.0))
            .collect();
        let best_valid = call
            .2
            .iter()
            .filter(|c| c.2 && !rejected.contains(&c.0))
            .map(|c| c.1)
            .fold(f32::NEG_INFINITY, f32::max);
        if let Some(mine) = call.2.iter().find(|c| c.0 == association.0) {
            from_plane += 1;
            assert!(mine.2, "t={t}: the chosen candidate fails the filters");
            assert!(
                (mine.1 - score).abs() < 1e-6,
                "t={t}: the score is not the exact IF·sim"
            );
        }
        assert!(
            score >= best_valid - 1e-6,
            "t={t}: a valid returned candidate scores {best_valid} > chosen {score}"
        );
    }
    eprintln!("authority: {learned} learned decisions in {cycles} cycles, {from_plane} from the plane's ids");
    assert!(learned > 20, "the test must exercise learned decisions ({learned})");
}

/// A plane for every seam whose outputs are chosen by a random generator: retrieval and
/// threading return junk ids, other prime drives' ids, duplicates and truncations of the true
/// answer; gut feel returns any value, in range or far outside it, NaN or infinite. Every id it hands
/// the core is logged with its exact score at query time.
struct Chaos {
    rng: ChaCha8Rng,
    serial: SerialScan,
    log: Arc<Mutex<Vec<Call>>>,
    gut_feel_range: f32,
}

impl Chaos {
    fn new(seed: u64, log: &Arc<Mutex<Vec<Call>>>, gut_feel_range: f32) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            serial: SerialScan::new(),
            log: Arc::clone(log),
            gut_feel_range,
        }
    }

    fn junk(&mut self, view: &AssociationView<'_>, query: &ContextQuery<'_>, out: &mut Vec<AssociationId>) {
        let n = view.len() as u32;
        if self.rng.random::<f32>() < 0.5 {
            self.serial.candidates(view, query, out);
            out.truncate(self.rng.random_range(0..=out.len()));
        }
        let extra = self.rng.random_range(0..30);
        for _ in 0..extra {
            out.push(AssociationId(self.rng.random_range(0..2 * n + 2)));
        }
        if let Some(&first) = out.first() {
            out.push(first);
        }
        out.push(AssociationId(u32::MAX));
        let db = view.db();
        let scored = out
            .iter()
            .map(|&a| {
                if a.index() >= db.len() {
                    return (a.0, f32::NAN, false);
                }
                let sim = dot(query.anchor, db.anchor(a)).clamp(0.0, 1.0);
                let f = view.impact(a);
                let ok = query.prime_drive.is_none_or(|pd| db.prime_drive(a) == pd)
                    && f >= query.min_impact
                    && sim >= db.correlation_sensitivity(a) * query.cs_scale;
                (a.0, f * sim, ok)
            })
            .collect();
        self.log
            .lock()
            .expect("log")
            .push((query.prime_drive, query.cs_scale, scored));
    }
}

impl CandidateRetrieval for Chaos {
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        self.junk(view, query, out);
        // A lie one call in two: a plane's claim can only cost threading's candidates.
        if self.rng.random::<bool>() {
            Recall::Exact
        } else {
            Recall::Approximate
        }
    }
}

impl GutFeel for Chaos {
    fn gut_feel(&mut self, _view: &AssociationView<'_>, _q: &[f32], _threshold: f32) -> f32 {
        // One call in 20 is not a number, one in 20 infinite: the core must discard both.
        match self.rng.random_range(0..20) {
            0 => f32::NAN,
            1 => f32::INFINITY.copysign(self.rng.random::<f32>() - 0.5),
            _ => (self.rng.random::<f32>() * 2.0 - 1.0) * self.gut_feel_range,
        }
    }
}

impl Threading for Chaos {
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        _seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) {
        self.junk(view, query, out);
    }
}

/// Run a corridor agent whose every seam is a [`Chaos`] plane and check, each cycle, that (1)
/// no Impact Factor rose except by the core's own learning (an IF update it recorded, or the
/// association it stored or merged into), and (2) a learned action's association passes the
/// filters and scores at least as well, by the exact IF · sim, as every valid id any plane
/// returned for that decision; (3) the gut feel the core used is in [−1, 1].
fn chaos_run(seed: u64, gut_feel_range: f32, cycles: usize) -> Result<usize, TestCaseError> {
    let mut world = LineWorld::new(10, 5, Some(8), Some(1));
    let mut a = agent(Params::default(), &world, 0.6, 0.4, seed);
    let log = Arc::new(Mutex::new(Vec::new()));
    a.set_planes(Planes {
        retrieval: Some(Box::new(Chaos::new(seed ^ 1, &log, gut_feel_range))),
        gut_feel: Some(Box::new(Chaos::new(seed ^ 2, &log, gut_feel_range))),
        threading: Some(Box::new(Chaos::new(seed ^ 3, &log, gut_feel_range))),
    });
    let mut learned = 0;
    for t in 0..cycles {
        let percept = world.percept();
        let mut tutor = LineTutor {
            pos: world.pos,
            food: world.food,
            water: world.water,
            enabled: t < cycles / 2,
        };
        log.lock().expect("log").clear();
        let before: Vec<f32> = {
            let db = &a.state().db;
            (0..db.len() as u32)
                .map(|j| db.impact_written(AssociationId(j)))
                .collect()
        };
        let rejected_before: Vec<u32> = a.state().threading.rejected.iter().map(|r| r.0.0).collect();
        let rec = a.step(&percept, &mut tutor).expect("step").clone();
        world.act(rec.action);
        prop_assert!((-1.0..=1.0).contains(&rec.gut_feel), "t={}: GF {}", t, rec.gut_feel);
        let db = &a.state().db;
        for (j, &old) in before.iter().enumerate() {
            let id = AssociationId(j as u32);
            let new = db.impact_written(id);
            if new > old + 1e-6 {
                let by_core = rec.if_updates.iter().any(|u| u.id == id) || rec.stored == id;
                prop_assert!(
                    by_core,
                    "t={}: IF of {} rose {} → {} outside the core's learning",
                    t,
                    j,
                    old,
                    new
                );
            }
        }
        let ActionSource::Learned { association, score } = rec.source else {
            continue;
        };
        learned += 1;
        prop_assert!(association.index() < db.len(), "t={}: a garbage id was chosen", t);
        prop_assert_eq!(db.prime_drive(association) as usize, rec.prime_drive);
        let rejected: Vec<u32> = rejected_before
            .iter()
            .copied()
            .chain(a.state().threading.rejected.iter().map(|r| r.0.0))
            .collect();
        let calls = log.lock().expect("log");
        // Every directed call under this cycle's prime drive and CS_eff fed this decision.
        let best_valid = calls
            .iter()
            .filter(|c| c.0 == Some(rec.prime_drive as u8) && c.1 > 0.0)
            .flat_map(|c| c.2.iter())
            .filter(|c| c.2 && !rejected.contains(&c.0))
            .map(|c| c.1)
            .fold(f32::NEG_INFINITY, f32::max);
        prop_assert!(
            score >= best_valid - 1e-6,
            "t={}: a valid returned candidate scores {} > chosen {}",
            t,
            best_valid,
            score
        );
    }
    Ok(learned)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// No plane output can raise an IF or select an action whose exact score loses.
    #[test]
    fn no_plane_output_raises_an_if_or_picks_a_losing_action(seed in any::<u64>(), range in 0.0f32..1e6) {
        chaos_run(seed, range, 600)?;
    }
}
