//! Cycles per second of the default scenario as |𝒜| grows: the agent is seeded with `n`
//! random associations (S4 Plane 4's entry point) and run for a few thousand cycles, printing
//! throughput and the core's stage timings (`cargo run -p xmmm-evals --release --example scaling`).
//!
//! Each size runs twice: the serial agent, and the same scenario with the planes that return
//! the serial answers (`retrieval = "nai"`, proven by its IF tiers or falling back to the scan;
//! `gut_feel = "smatch-index"`; spec-notes §29–30). The second must take the same decisions;
//! the example checks the two traces' actions and sources cycle by cycle and says so.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_core::agent::{SeedAssociation, SeedContext, SeedSource};
use xmmm_core::world::MotorAction;
use xmmm_evals::bench::cycle::decision;
use xmmm_evals::planes::{GutFeelArm, RetrievalArm};
use xmmm_evals::run::{CycleView, Observer};
use xmmm_evals::{Metrics, Run, Scenario};

struct RandomSeeds(usize, ChaCha8Rng);

impl SeedSource for RandomSeeds {
    fn seeds(&mut self, c: &SeedContext<'_>) -> Vec<SeedAssociation> {
        let (ws, nd) = (c.percept_spec.sensory.len(), c.drive_names.len());
        let rng = &mut self.1;
        (0..self.0)
            .map(|_| SeedAssociation {
                sensory: (0..ws)
                    .map(|_| if rng.random::<f32>() < 0.2 { rng.random() } else { 0.0 })
                    .collect(),
                drives: (0..nd).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect(),
                action: MotorAction::LOCOMOTION[rng.random_range(0..4)],
                prime_drive: rng.random_range(0..nd),
                autonomic: 0.0,
                emotions: (0..2 * nd).map(|_| rng.random()).collect(),
                impact: 0.1,
                provenance: None,
            })
            .collect()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cycles = 3000;
    // `scaling [SIZE…] [--serial]`: the seeded sizes (default 0, 10³, 10⁴, 10⁵), and whether
    // to skip the planes' run (for profiling the serial agent alone).
    let args: Vec<String> = std::env::args().skip(1).collect();
    let serial_only = args.iter().any(|a| a == "--serial");
    let mut sizes = Vec::new();
    for a in args.iter().filter(|a| *a != "--serial") {
        let n: f64 = a
            .parse()
            .map_err(|e| format!("size {a:?}: {e} (sizes are numbers such as 1e5)"))?;
        sizes.push(n as usize);
    }
    if sizes.is_empty() {
        sizes = vec![0, 1_000, 10_000, 100_000];
    }
    let arms: &[bool] = if serial_only { &[false] } else { &[false, true] };
    for n in sizes {
        let mut decisions: Vec<Vec<String>> = Vec::new();
        for &exact_planes in arms {
            let mut s = Scenario::default_scenario()?;
            s.cycles = cycles;
            if exact_planes {
                s.planes.retrieval = RetrievalArm::Nai;
                s.planes.gut_feel = GutFeelArm::SMatchIndex;
            }
            let r = s.resolve("default")?;
            let mut run = Run::new(&r)?;
            let seeded = run.agent_mut().seed(&mut RandomSeeds(n, ChaCha8Rng::seed_from_u64(9)));
            let names = r.drive_names();
            let mut m = Metrics::new(names, 0, 0.1, cycles);
            let mut seen = Vec::with_capacity(cycles as usize);
            run.run(cycles, &mut |v: &CycleView<'_>| {
                seen.push(decision(v.record));
                m.on_cycle(v)
            })?;
            decisions.push(seen);
            let sm = m.summary("scaling", 1);
            let st = sm.stages;
            let label = if exact_planes { "nai + smatch-index" } else { "serial" };
            println!(
                "|A| seeded {seeded:>6} → {:>6}, {label:>18}: {:>7.0} cycles/s; per cycle µs: drives {:.1}, \
                 gut feel {:.1}, emotion {:.1}, retrieval {:.1}, learning {:.1}, outside the agent {:.1}",
                sm.associations,
                sm.cycles_per_second,
                st.drives_ns / 1e3,
                st.gut_feel_ns / 1e3,
                st.emotion_ns / 1e3,
                st.retrieval_ns / 1e3,
                st.learning_ns / 1e3,
                st.other_ns / 1e3
            );
        }
        if let [serial, planes] = &decisions[..] {
            let same = serial.iter().zip(planes).filter(|(a, b)| a == b).count();
            println!("    decisions equal on {same} of {} cycles", serial.len());
        }
    }
    Ok(())
}
