//! One full logic-loop cycle of the serial reference with N = 20 drives and |A| = 10⁴, 10⁵
//! and 10⁶ associations (issue: at least 100× the paper's 8 ms at 10⁴, i.e. under 80 µs).
//!
//! Run with `cargo bench -p xmmm-core --bench cycle`. The database is filled directly with
//! clustered synthetic associations (20 clusters of sensory states, skewed IF), so building
//! it does not take |A| cycles.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use xmmm_core::Agent;
use xmmm_core::synthetic::clustered_agent;
use xmmm_core::world::{NoTutor, Percept};

const SENSORY: usize = 44;
const DRIVES: usize = 20;

/// `dense`: every sensory channel active (the worst case for the column scan); otherwise the
/// cluster centres' own sparsity (about 30% of channels active, like a camera that sees a few
/// objects).
fn agent_with(n: usize, dense: bool) -> (Agent, Vec<Percept>) {
    let (agent, centres) = clustered_agent(n, SENSORY, DRIVES, 7);
    let percepts = (0..64)
        .map(|k| Percept {
            sensory: centres[k % centres.len()]
                .iter()
                .map(|&x| if dense { (x + 0.05).min(1.0) } else { x })
                .collect(),
            body: (0..DRIVES).map(|i| if (i + k) % 9 == 0 { 1.0 } else { 0.0 }).collect(),
        })
        .collect();
    (agent, percepts)
}

fn cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("cycle");
    group.sample_size(20);
    for (n, dense) in [
        (10_000usize, true),
        (10_000, false),
        (100_000, true),
        (100_000, false),
        (1_000_000, true),
    ] {
        let (agent, percepts) = agent_with(n, dense);
        let name = if dense { "serial_n20_dense" } else { "serial_n20_sparse" };
        let mut probe = agent_clone(&agent);
        for p in percepts.iter().take(20) {
            probe.step(p, &mut NoTutor).unwrap();
        }
        eprintln!(
            "|A| = {n}: stage times of one cycle {:?}, mode {:?}",
            probe.record().timings,
            probe.record().mode
        );
        group.throughput(Throughput::Elements(1));
        // One agent steps through a fixed cycle of percepts; it is re-cloned (untimed) every
        // 64 cycles so |A| stays within 64 of its nominal size.
        group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                let mut done = 0u64;
                while done < iters {
                    let mut a = agent_clone(&agent);
                    for (k, p) in percepts.iter().cycle().take(64).enumerate() {
                        if done == iters {
                            break;
                        }
                        // Warm the clone's scratch buffers with one untimed cycle.
                        if k == 0 {
                            a.step(p, &mut NoTutor).unwrap();
                            continue;
                        }
                        let t = std::time::Instant::now();
                        std::hint::black_box(a.step(p, &mut NoTutor).unwrap().action);
                        total += t.elapsed();
                        done += 1;
                    }
                }
                total
            })
        });
    }
    group.finish();
}

fn agent_clone(a: &Agent) -> Agent {
    let mut b = Agent::new(a.params().clone(), a.spec().clone(), a.percept_spec().clone(), 7).unwrap();
    b.restore_state(a.state().clone()).unwrap();
    b.reserve_associations(1 << 16);
    b
}

criterion_group!(benches, cycle);
criterion_main!(benches);
