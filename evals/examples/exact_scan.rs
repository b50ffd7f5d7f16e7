//! The full undirected exact scan against the machine's read bandwidth, in one run: the
//! benchmark's `exact-scan` (rows scored four at a time with `dot4`, a row passed over on its
//! written IF when it cannot enter the top k) beside the scan it replaced (one row at a time
//! with `dot`, every column of every row read) (`cargo run --release -p xmmm-evals --example
//! exact_scan [-- N [d64]]`, default N = 10⁶).
//!
//! The database and queries are `xmmm bench retrieval`'s (the default scenario recorded for
//! 3000 cycles, then generated from it, d = 80; seed 1), or with `d64` those of its d = 64
//! arms (`evals/scenarios/troopy-d64.toml`). The two must keep the same top 10 (checked);
//! each is timed over the first 20 queries, alternating with a plain read of the same anchors,
//! and the medians are printed as GB/s of anchors and IF (the bytes every row's test needs)
//! against that read's median and the bandwidth measured at the start (best of five).

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, DecayTable, dot};
use xmmm_core::seams::{AssociationView, ContextQuery};
use xmmm_evals::bench::data::{d64_benchmark, default_benchmark};
use xmmm_evals::bench::machine::{measure_bandwidth, time_read};
use xmmm_evals::bench::retrieval::{exact_top_k, undirected};

/// The scan one row at a time (the benchmark's before `dot4`).
fn row_by_row(view: &AssociationView<'_>, q: &ContextQuery<'_>) -> Vec<(u32, f32)> {
    let db = view.db();
    let (w, cs, anchors) = (db.width(), db.cs_raw(), db.anchors());
    let mut all: Vec<(u32, f32)> = Vec::with_capacity(q.k + 1);
    for j in 0..db.len() {
        let f = view.impact(AssociationId(j as u32));
        if f < q.min_impact {
            continue;
        }
        let s = dot(q.anchor, &anchors[j * w..(j + 1) * w]).clamp(0.0, 1.0);
        if s < cs[j] * q.cs_scale {
            continue;
        }
        all.push((j as u32, f * s));
        if all.len() > 4 * q.k {
            all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            all.truncate(q.k);
        }
    }
    all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    all.truncate(q.k);
    all
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n = args
        .iter()
        .find_map(|a| a.parse::<f64>().ok())
        .map_or(1_000_000, |x| x as usize);
    let (db, queries) = if args.iter().any(|a| a == "d64") {
        d64_benchmark(n, 20)?
    } else {
        default_benchmark(n, 20)?
    };
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let bw = measure_bandwidth(256 << 20, 5);
    let (mut four, mut one, mut read) = (Vec::new(), Vec::new(), Vec::new());
    for q in &queries {
        read.push(time_read(db.anchors(), false));
        let cq = undirected(&q.anchor, 10);
        let t = Instant::now();
        let a = std::hint::black_box(exact_top_k(&view, &cq));
        four.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let b = std::hint::black_box(row_by_row(&view, &cq));
        one.push(t.elapsed().as_secs_f64());
        assert_eq!(a, b, "the two scans keep the same top 10");
    }
    let bytes = (db.len() * (db.width() * 4 + 4)) as f64;
    let (f, o) = (median(&mut four), median(&mut one));
    let paired = (db.anchors().len() * 4) as f64 / median(&mut read) / 1e9;
    println!(
        "|A| = {n}, d = {}: {:.1} MB per scan; read bandwidth {:.1} GB/s at the start, {paired:.1} GB/s paired (one thread)",
        db.width(),
        bytes / 1e6,
        bw.one_thread_gbs
    );
    for (name, s) in [("dot4 and the IF bound", f), ("dot, one row at a time", o)] {
        let gbs = bytes / s / 1e9;
        println!(
            "  {name:<26} {:8.3} ms  {gbs:5.1} GB/s  {:3.0} % of bandwidth, {:3.0} % of the paired read",
            s * 1e3,
            100.0 * gbs / bw.one_thread_gbs,
            100.0 * gbs / paired
        );
    }
    println!("  ratio one-row / four-row: {:.2}", o / f);
    Ok(())
}
