//! The agreement test: a core `Agent` with the serial reference and an identical agent whose
//! candidate retrieval is the NAI (HNSW backend) see the same percept sequence (the scripted
//! corridor world of the core's tests, driven by the serial agent's actions, the tutor on for
//! the first half). Their chosen actions and action sources must agree on ≥ 99 % of cycles, and
//! on every cycle where every NAI query was certified.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use common::{LineTutor, LineWorld, agent};
use xmmm_core::Params;
use xmmm_core::agent::Planes;
use xmmm_planes::{HnswParams, Nai, NaiConfig};

fn run_pair(config: NaiConfig, cycles: usize, seed: u64) -> (usize, usize, usize, usize, xmmm_planes::NaiStats) {
    let mut world = LineWorld::new(12, 6, Some(9), Some(1));
    let mut serial = agent(Params::default(), &world, 0.6, 0.4, seed);
    let mut hybrid = agent(Params::default(), &world, 0.6, 0.4, seed);
    let nai = Nai::hnsw(config);
    let stats = nai.stats_handle();
    hybrid.set_planes(Planes {
        retrieval: Some(Box::new(nai)),
        ..Planes::default()
    });
    let (mut agree, mut certified_cycles, mut certified_disagree) = (0, 0, 0);
    for t in 0..cycles {
        let percept = world.percept();
        let tutor = |w: &LineWorld| LineTutor {
            pos: w.pos,
            food: w.food,
            water: w.water,
            enabled: t < cycles / 2,
        };
        let a = serial.step(&percept, &mut tutor(&world)).expect("step").clone();
        let before = stats.get();
        let b = hybrid.step(&percept, &mut tutor(&world)).expect("step").clone();
        let after = stats.get();
        let all_certified = after.queries - before.queries == after.certified - before.certified
            && after.nearest_queries - before.nearest_queries == after.nearest_certified - before.nearest_certified;
        let same = a.action == b.action && a.source == b.source;
        if std::env::var("NAI_DEBUG").is_ok() && (!same || a.stored != b.stored || a.tc != b.tc) {
            eprintln!(
                "t={t} same={same} cert={all_certified} stored {:?}/{:?} new {}/{} tc {:?} / {:?} src {:?}/{:?}",
                a.stored, b.stored, a.stored_new, b.stored_new, a.tc, b.tc, a.source, b.source
            );
        }
        agree += usize::from(same);
        if all_certified {
            certified_cycles += 1;
            certified_disagree += usize::from(!same);
        }
        world.act(a.action);
    }
    (
        agree,
        certified_cycles,
        certified_disagree,
        serial.state().db.len(),
        stats.get(),
    )
}

#[test]
fn nai_agent_agrees_with_the_serial_agent() {
    let cycles = 3000;
    // A tiny mutable segment, so that most associations live in the HNSW segment.
    let config = NaiConfig {
        segment_cap: 16,
        hnsw: HnswParams {
            ef_search: 32,
            ..HnswParams::default()
        },
        ..NaiConfig::default()
    };
    let (agree, certified_cycles, certified_disagree, n, s) = run_pair(config, cycles, 7);
    eprintln!(
        "agreement over {cycles} cycles ({n} associations): {:.4}; cycles with every NAI query \
         certified: {:.4} ({certified_disagree} of them disagree); queries {} certified {} \
         ({:.4}) fallbacks {}; nearest {} certified {} fallbacks {}; searches {}",
        agree as f64 / cycles as f64,
        certified_cycles as f64 / cycles as f64,
        s.queries,
        s.certified,
        s.certified_fraction(),
        s.fallbacks,
        s.nearest_queries,
        s.nearest_certified,
        s.nearest_fallbacks,
        s.searches,
    );
    assert!(agree as f64 >= 0.99 * cycles as f64, "agreement {agree}/{cycles}");
    assert_eq!(
        certified_disagree, 0,
        "a certified decision differs from the serial one"
    );
}
