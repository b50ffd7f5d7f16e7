//! Directed NAI queries against one index, repeated for a fixed time, for timing and for
//! attaching a profiler (`perf record -p PID`, the PID is printed when the queries start):
//! `cargo run --release -p xmmm-evals --example nai_query [-- N [SECONDS [PROFILE [ARM]]]]`
//! (default 10⁶, 10 s, no profiling window and the arm `nai-usearch-i8-m8`).
//!
//! The database and queries are `xmmm bench retrieval`'s on anchors of d = 64 (the scenario
//! `evals/scenarios/troopy-d64.toml` recorded for 3,000 cycles, then generated from it; seed
//! 1), and the NAI is that benchmark's `nai-usearch-i8-m8` arm: USearch with i8 storage and
//! M = 8, built by the benchmark's own `make_arm`. Each query is directed (its prime-drive
//! filter) with the benchmark's CS scale, IF floor and k; the 300 queries are asked in turn
//! until the time is up. Prints the build time (the first query's sync), the latency p50 and
//! p99 over every query and the arm's counters (how each answer was certified, and how many
//! copied IF-tier rows the reads covered and bounded one by one), then where the tail is: the
//! eight slowest queries by their median latency, and the median one, each with its prime
//! drive and what one more read of it did (index searches, copied tier rows covered and
//! bounded, members read from their anchors). With PROFILE seconds, it then asks only those
//! eight queries, in turn, for that long, after printing `profiling window` and its PID: a
//! profiler attached then sees the tail alone, and the timings above are not disturbed.
//!
//! ARM is any of the benchmark's NAI arms. `nai-flat` builds in seconds where USearch takes
//! most of an hour at 10⁷; it answers a query the tiers prove exactly as the others do (the
//! tiers are read before any search), so it times the tier read alone — the benchmark's
//! figures are the default arm's.

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, DecayTable};
use xmmm_core::seams::{AssociationView, ContextQuery};
use xmmm_evals::bench::data::{BenchQuery, d64_benchmark};
use xmmm_evals::bench::retrieval::{ArmCounts, RetrievalConfig, make_arm};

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
    let profile: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0.0);
    let arm_name = args.next().unwrap_or_else(|| "nai-usearch-i8-m8".to_string());
    let (db, queries) = d64_benchmark(n, 300)?;
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let cfg = RetrievalConfig::default();
    let mut arm = make_arm(&arm_name, &cfg, n).ok_or_else(|| format!("the benchmark has no arm {arm_name:?}"))?;
    let mut out: Vec<AssociationId> = Vec::new();
    let t = Instant::now();
    arm.retrieval.candidates(&view, &context(&queries[0], &cfg), &mut out);
    println!(
        "|A| = {n}, d = {}, {arm_name}: built in {:.1} s; querying for {secs} s (pid {})",
        db.width(),
        t.elapsed().as_secs_f64(),
        std::process::id()
    );
    let mut per_query: Vec<Vec<f64>> = vec![Vec::new(); queries.len()];
    let t = Instant::now();
    while t.elapsed().as_secs_f64() < secs {
        for (q, lat) in queries.iter().zip(&mut per_query) {
            out.clear();
            let s = Instant::now();
            arm.retrieval.candidates(&view, &context(q, &cfg), &mut out);
            lat.push(s.elapsed().as_secs_f64() * 1e6);
        }
    }
    let first: Vec<f64> = per_query.iter().map(|l| l[0]).collect();
    let mut lat: Vec<f64> = per_query.iter().flatten().copied().collect();
    lat.sort_by(f64::total_cmp);
    let at = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!("{} queries: p50 {:.0} µs, p99 {:.0} µs", lat.len(), at(0.5), at(0.99));
    let Some(counts) = &arm.counters else {
        return Ok(());
    };
    println!("{:?}", counts());
    // Where the tail is: each query's median latency beside what its read did (one more
    // pass, counters taken around each query).
    let mut rows: Vec<(f64, usize, ArmCounts)> = Vec::with_capacity(queries.len());
    for (i, (q, l)) in queries.iter().zip(&mut per_query).enumerate() {
        l.sort_by(f64::total_cmp);
        let before = counts();
        out.clear();
        arm.retrieval.candidates(&view, &context(q, &cfg), &mut out);
        let after = counts();
        let d = ArmCounts {
            queries: after.queries - before.queries,
            certified: after.certified - before.certified,
            fallbacks: after.fallbacks - before.fallbacks,
            tier_proofs: after.tier_proofs - before.tier_proofs,
            nearest_fallbacks: after.nearest_fallbacks - before.nearest_fallbacks,
            tier_rows: after.tier_rows - before.tier_rows,
            tier_rows_bounded: after.tier_rows_bounded - before.tier_rows_bounded,
            searches: after.searches - before.searches,
            tier_members_read: after.tier_members_read - before.tier_members_read,
        };
        rows.push((l[l.len() / 2], i, d));
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("query  median µs  prime drive  searches  tier rows  bounded  members read");
    let show = |(m, i, d): &(f64, usize, ArmCounts)| {
        println!(
            "{i:5}  {m:9.0}  {:>11}  {:8}  {:9}  {:7}  {:13}",
            queries[*i].prime_drive.map_or("-".to_string(), |p| p.to_string()),
            d.searches,
            d.tier_rows,
            d.tier_rows_bounded,
            d.tier_members_read
        );
    };
    rows.iter().take(8).for_each(show);
    println!("  (median query)");
    show(&rows[rows.len() / 2]);
    // Whether the tail is those queries or noise: the instances at or above p99, by query
    // and by round (the first round meets every row cold).
    let (p99, slow): (f64, Vec<usize>) = (at(0.99), rows.iter().take(8).map(|r| r.1).collect());
    let (mut tail, mut of_slowest, mut first_round) = (0usize, 0usize, 0usize);
    for (i, l) in per_query.iter().enumerate() {
        let over = l.iter().filter(|&&v| v >= p99).count();
        tail += over;
        if slow.contains(&i) {
            of_slowest += over;
        }
        first_round += usize::from(first[i] >= p99);
    }
    println!(
        "{tail} timings at or above p99: {of_slowest} of the eight slowest queries, {first_round} in the first round"
    );
    if profile > 0.0 {
        let slowest: Vec<&BenchQuery> = rows.iter().take(8).map(|r| &queries[r.1]).collect();
        println!(
            "profiling window: the eight slowest, {profile} s (pid {})",
            std::process::id()
        );
        let t = Instant::now();
        while t.elapsed().as_secs_f64() < profile {
            for q in &slowest {
                out.clear();
                arm.retrieval.candidates(&view, &context(q, &cfg), &mut out);
            }
        }
    }
    Ok(())
}
