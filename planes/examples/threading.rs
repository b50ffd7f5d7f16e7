//! S4 Step 3 on the core's scripted corridor worlds: task completion and threading latency of
//! the serial threading step against the NTA (Plane 3).
//!
//! `cargo run --release -p xmmm-planes --example threading [-- CYCLES SEEDS]`
//!
//! Tasks: a 12-place corridor (food 3 places from the start, water 5) and a 24-place one
//! (food 9 places away, water 10: longer chains of associations). The tutor guides the first
//! half of each run; the completion rate is intakes (a press at the food or water that
//! relieves) per 1000 cycles of the untutored second half. Arms: the serial agent; the NAI
//! (HNSW) with the serial threading step; the NAI with the NTA (K = 100, m = 10); the serial
//! retrieval with the NTA. Threading latency is the mean time of one threading call, timed
//! around the seam (the serial step is timed the same way, through the same seam).

#[path = "../../core/tests/common/mod.rs"]
mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use common::{LineTutor, LineWorld, agent};
use xmmm_core::Params;
use xmmm_core::agent::Planes;
use xmmm_core::association::AssociationId;
use xmmm_core::seams::{AssociationView, ContextQuery, SerialScan, Threading};
use xmmm_planes::{Nai, NaiConfig, Nta, NtaConfig};

/// A threading plane timed around the seam.
struct Timed {
    inner: Box<dyn Threading + Send>,
    ns: Arc<AtomicU64>,
    calls: Arc<AtomicU64>,
}

impl Threading for Timed {
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) {
        let t = Instant::now();
        self.inner.thread(view, seeds, query, out);
        self.ns.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
    }
}

#[derive(Clone, Copy, Debug)]
enum Arm {
    Serial,
    NaiSerialThreading,
    NaiNta,
    SerialNta,
}

fn planes(arm: Arm, ns: &Arc<AtomicU64>, calls: &Arc<AtomicU64>) -> Planes {
    let timed = |t: Box<dyn Threading + Send>| -> Option<Box<dyn Threading + Send>> {
        Some(Box::new(Timed {
            inner: t,
            ns: Arc::clone(ns),
            calls: Arc::clone(calls),
        }))
    };
    let nta = || -> Box<dyn Threading + Send> { Box::new(Nta::hnsw(NtaConfig::default())) };
    match arm {
        // The serial agent does not run the threading step beside exact retrieval (it cannot
        // add a candidate); timing it here would change nothing but is not what the agent does.
        Arm::Serial => Planes::default(),
        Arm::NaiSerialThreading => Planes {
            retrieval: Some(Box::new(Nai::hnsw(NaiConfig::default()))),
            threading: timed(Box::new(SerialScan::new())),
            ..Planes::default()
        },
        Arm::NaiNta => Planes {
            retrieval: Some(Box::new(Nai::hnsw(NaiConfig::default()))),
            threading: timed(nta()),
            ..Planes::default()
        },
        Arm::SerialNta => Planes {
            threading: timed(nta()),
            ..Planes::default()
        },
    }
}

/// (intakes in the untutored half, associations at the end, mean threading µs, calls).
fn run(arm: Arm, world: LineWorld, cycles: usize, seed: u64) -> (usize, usize, f64, u64) {
    let mut world = world;
    let mut a = agent(Params::default(), &world, 0.6, 0.4, seed);
    let (ns, calls) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    a.set_planes(planes(arm, &ns, &calls));
    let mut intakes = 0;
    for t in 0..cycles {
        let percept = world.percept();
        let mut tutor = LineTutor {
            pos: world.pos,
            food: world.food,
            water: world.water,
            enabled: t < cycles / 2,
        };
        let rec = a.step(&percept, &mut tutor).expect("step").clone();
        world.act(rec.action);
        if t >= cycles / 2 && world.percept().body.iter().any(|&v| v > 0.0) {
            intakes += 1;
        }
    }
    let c = calls.load(Ordering::Relaxed);
    let mean = if c == 0 {
        0.0
    } else {
        ns.load(Ordering::Relaxed) as f64 / c as f64 / 1e3
    };
    (intakes, a.state().db.len(), mean, c)
}

/// A task: its name and how to build its world.
type Task = (&'static str, fn() -> LineWorld);

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let cycles = args.first().copied().unwrap_or(4000);
    let seeds = args.get(1).copied().unwrap_or(3) as u64;
    let tasks: [Task; 2] = [
        ("corridor-12", || LineWorld::new(12, 6, Some(9), Some(1))),
        ("corridor-24", || LineWorld::new(24, 12, Some(21), Some(2))),
    ];
    for (name, make) in tasks {
        for arm in [Arm::Serial, Arm::NaiSerialThreading, Arm::NaiNta, Arm::SerialNta] {
            let (mut intakes, mut db, mut us, mut calls) = (0, 0, 0.0, 0);
            for seed in 1..=seeds {
                let (i, n, m, c) = run(arm, make(), cycles, seed);
                intakes += i;
                db += n;
                us += m * c as f64;
                calls += c;
            }
            let untutored = (cycles - cycles / 2) as f64 * seeds as f64;
            println!(
                "{name} {arm:?}: completion {:.1} intakes/1000 untutored cycles; |A| at end {:.0}; \
                 threading {:.1} µs/call over {calls} calls",
                intakes as f64 * 1000.0 / untutored,
                db as f64 / seeds as f64,
                if calls > 0 { us / calls as f64 } else { 0.0 },
            );
        }
    }
}
