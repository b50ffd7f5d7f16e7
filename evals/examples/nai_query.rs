//! Directed NAI queries against one index, repeated for a fixed time, for timing and for
//! attaching a profiler (`perf record -p PID`, the PID is printed when the queries start):
//! `cargo run --release -p xmmm-evals --example nai_query [-- N [SECONDS]]` (default 10⁶ and
//! 10 s).
//!
//! The database and queries are `xmmm bench retrieval`'s on anchors of d = 64 (the scenario
//! `evals/scenarios/troopy-d64.toml` recorded for 3,000 cycles, then generated from it; seed
//! 1), and the NAI is that benchmark's `nai-usearch-i8-m8` arm: USearch with i8 storage and
//! M = 8, built by the benchmark's own `make_arm`. Each query is directed (its prime-drive
//! filter) with the benchmark's CS scale, IF floor and k; the 300 queries are asked in turn
//! until the time is up. Prints the build time (the first query's sync), the latency p50 and
//! p99 over every query and the arm's counters (how each answer was certified, and how many
//! copied IF-tier rows the reads covered and bounded one by one).

use std::path::Path;
use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, DecayTable};
use xmmm_core::seams::{AssociationView, ContextQuery};
use xmmm_evals::Scenario;
use xmmm_evals::bench::data::{BenchQuery, ExperienceModel, record_scenario};
use xmmm_evals::bench::retrieval::{RetrievalConfig, make_arm};

fn context<'a>(q: &'a BenchQuery, cfg: &RetrievalConfig) -> ContextQuery<'a> {
    ContextQuery {
        anchor: &q.anchor,
        prime_drive: q.prime_drive,
        cs_scale: cfg.cs_scale,
        min_impact: cfg.min_impact,
        k: cfg.k,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n = args
        .next()
        .and_then(|a| a.parse::<f64>().ok())
        .map_or(1_000_000, |x| x as usize);
    let secs: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let scenario = Scenario::from_file(Path::new("evals/scenarios/troopy-d64.toml"))?;
    let rec = record_scenario(scenario, 3000, 1)?;
    let model = ExperienceModel::fit(&rec.db)?;
    let db = model.database(n, 1 ^ n as u64);
    let queries = model.queries(300, 1 ^ (n as u64).rotate_left(17));
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let cfg = RetrievalConfig::default();
    let mut arm = make_arm("nai-usearch-i8-m8", &cfg, n).ok_or("the benchmark has no nai-usearch-i8-m8 arm")?;
    let mut out: Vec<AssociationId> = Vec::new();
    let t = Instant::now();
    arm.retrieval.candidates(&view, &context(&queries[0], &cfg), &mut out);
    println!(
        "|A| = {n}, d = {}: built in {:.1} s; querying for {secs} s (pid {})",
        db.width(),
        t.elapsed().as_secs_f64(),
        std::process::id()
    );
    let mut lat = Vec::new();
    let t = Instant::now();
    while t.elapsed().as_secs_f64() < secs {
        for q in &queries {
            out.clear();
            let s = Instant::now();
            arm.retrieval.candidates(&view, &context(q, &cfg), &mut out);
            lat.push(s.elapsed().as_secs_f64() * 1e6);
        }
    }
    lat.sort_by(f64::total_cmp);
    let at = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!("{} queries: p50 {:.0} µs, p99 {:.0} µs", lat.len(), at(0.5), at(0.99));
    if let Some(counts) = &arm.counters {
        println!("{:?}", counts());
    }
    Ok(())
}
