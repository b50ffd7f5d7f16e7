//! The planes on a recorded run of a world (S4 Step 2's "representative test set"): the serial
//! agent runs the default Troopy scenario and drives the world; a shadow agent with the NGA
//! (and one with every plane) steps on exactly the same percepts, with its own copy of the
//! tutor. Their prime drives must agree on ≥ 99 % of cycles; the GF error distributions (the
//! shadow's against the serial agent's, and the NGA's against the serial sum on the serial
//! agent's own database each cycle) and the action agreement are printed (`--nocapture`) for
//! docs/planes.md.

mod common;

use common::short;
use xmmm_core::Agent;
use xmmm_core::association::push_sensory_part;
use xmmm_core::seams::{GutFeel, SerialScan};
use xmmm_evals::Run;
use xmmm_evals::bench::cycle::decision;
use xmmm_evals::planes::{GutFeelArm, PlanesSection, RetrievalArm, ThreadingArm, build_planes};
use xmmm_planes::{Nga, SMatchIndex};
use xmmm_sim::World;

fn pct(v: &mut [f32], p: f64) -> f32 {
    v.sort_by(f32::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

/// What a shadow run measured: PD agreement, action+source agreement (the source's score
/// included, so an IF that differs in its last bits counts), the |GF error| of the shadow
/// agent against the serial one (their databases drift apart), the |GF error| of the plane
/// against the serial sum on the serial agent's own database each cycle (p50, p99, max), and
/// the agreement of the decision itself (`decision`: the action and its source with the
/// score left out).
type Shadow = (f64, f64, [f32; 3], [f32; 3], f64);

/// `planes` against the serial agent over `cycles` cycles of the default scenario with `seed`;
/// `plane` is the gut feel measured against the serial sum on the serial agent's database.
fn shadow(planes: &PlanesSection, plane: &mut dyn GutFeel, cycles: u64, seed: u64) -> Shadow {
    let r = short(cycles, seed, false).resolve("short").expect("resolves");
    let mut run = Run::new(&r).expect("run");
    let s = &r.scenario;
    let mut hybrid = Agent::new(
        s.params.clone(),
        r.spec.clone(),
        run.world().percept_spec().clone(),
        s.seed,
    )
    .expect("agent");
    hybrid.set_planes(build_planes(planes));
    let mut tutor = run.tutor_mut().clone();
    let (mut pd, mut act, mut decided) = (0u64, 0u64, 0u64);
    let mut err = Vec::new();
    let mut same_db = Vec::new();
    let mut serial = SerialScan::new();
    let channels = run.world().percept_spec().sensory.clone();
    let (lambda, thr) = (s.params.sensory_weight, s.params.s_match_threshold);
    let mut q = Vec::new();
    for _ in 0..cycles {
        let percept = run.last_step().observation.clone();
        let b = hybrid.step(&percept, &mut tutor).expect("step").clone();
        run.step(&mut |_: &xmmm_evals::CycleView<'_>| Ok(())).expect("step");
        let a = run.agent().record();
        pd += u64::from(a.prime_drive == b.prime_drive);
        act += u64::from(a.action == b.action && a.source == b.source);
        decided += u64::from(decision(a) == decision(&b));
        err.push((a.gut_feel - b.gut_feel).abs());
        // Sensing as the core does it, then both gut feels on the serial agent's database.
        let sensed: Vec<f32> = percept
            .sensory
            .iter()
            .zip(&channels)
            .map(|(&v, c)| if v >= c.threshold { v.clamp(0.0, 1.0) } else { 0.0 })
            .collect();
        q.clear();
        push_sensory_part(lambda, &sensed, &mut q);
        let view = run.agent().view();
        if !view.is_empty() {
            same_db.push((plane.gut_feel(&view, &q, thr) - serial.gut_feel(&view, &q, thr)).abs());
        }
    }
    let three = |v: &mut Vec<f32>| [pct(v, 0.5), pct(v, 0.99), pct(v, 1.0)];
    (
        pd as f64 / cycles as f64,
        act as f64 / cycles as f64,
        three(&mut err),
        three(&mut same_db),
        decided as f64 / cycles as f64,
    )
}

#[test]
fn nga_prime_drive_agrees_on_a_troopy_run() {
    let nga = PlanesSection {
        gut_feel: GutFeelArm::Nga,
        ..PlanesSection::default()
    };
    let all = PlanesSection {
        retrieval: RetrievalArm::Nai,
        gut_feel: GutFeelArm::Nga,
        threading: ThreadingArm::Nta,
        ..PlanesSection::default()
    };
    for (name, planes) in [("nga", &nga), ("nai+nga+nta", &all)] {
        let cycles = 3000;
        let (pd, act, e, same, decided) = shadow(planes, &mut Nga::new(planes.nga.config()), cycles, 3);
        eprintln!(
            "troopy {name}: {cycles} cycles: PD agree {pd:.4}, action+source agree {act:.4} \
             (score left out {decided:.4}); \
             |GF shadow − serial| p50 {:.2e} p99 {:.2e} max {:.2e}; \
             |GF NGA − serial| on the serial agent's DB p50 {:.2e} p99 {:.2e} max {:.2e}",
            e[0], e[1], e[2], same[0], same[1], same[2]
        );
        assert!(pd >= 0.99, "{name}: prime-drive agreement {pd}");
    }
}

/// The S-match index is the serial sum (spec-notes §29): on a live Troopy run, where the
/// database grows and its IFs and AS values are written every cycle, it stays within 10⁻⁴ of
/// the serial sum on the serial agent's own database, and an agent with it makes the serial
/// agent's decisions (the action and its source; the source's score, IF · sim, may differ in
/// its last bits, since the two sums round differently and the IFs they reinforce follow).
#[test]
fn smatch_index_is_the_serial_gut_feel_on_a_troopy_run() {
    let planes = PlanesSection {
        gut_feel: GutFeelArm::SMatchIndex,
        ..PlanesSection::default()
    };
    let cycles = 3000;
    let mut index = SMatchIndex::new(planes.smatch.config());
    let (pd, act, e, same, decided) = shadow(&planes, &mut index, cycles, 3);
    let stats = index.stats();
    eprintln!(
        "troopy smatch-index: {cycles} cycles: PD agree {pd:.4}, action+source agree {act:.4} \
         (score left out {decided:.4}); \
         |GF shadow − serial| p50 {:.2e} p99 {:.2e} max {:.2e}; |GF index − serial| on the \
         serial agent's DB p50 {:.2e} p99 {:.2e} max {:.2e}; {} cones, {stats:?}",
        e[0],
        e[1],
        e[2],
        same[0],
        same[1],
        same[2],
        index.cones()
    );
    assert!(same[2] <= 1e-4, "the index left the serial sum by {}", same[2]);
    assert!(
        decided >= 0.99,
        "decision agreement {decided} (action+source with the score: {act})"
    );
    assert!(pd >= 0.99, "prime-drive agreement {pd}");
}
