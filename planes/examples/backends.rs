//! The two approximate index backends side by side: hnsw_rs and usearch (f16 and f32), on the
//! NAI's own vectors (clustered synthetic anchors, d = 60), at the sizes given.
//!
//! `cargo run --release -p xmmm-planes --example backends [-- [--no-nai] [--only hnsw|usearch] N...]`
//!
//! For each backend and size it reports: the batch build rate (parallel, 2 cores here) and the
//! single-thread incremental insert rate (1000 more points, one by one, into the built index);
//! bytes per point (the process's resident-set growth over the build, and, for usearch, the
//! library's own count); p50/p99 latency of one k = 10 search at the default ef; recall@10
//! against the exact top-10 (ties at the 10th similarity count as hits); self-reachability
//! (an inserted vector is its own nearest neighbour, 1000 probes). Then, unless `--no-nai`,
//! the NAI on that backend: p50/p99 of a directed contextual query (prime-drive filter, CS
//! floor at cs_scale 0.5, IF floor 0.05, k = 10), its certified fraction, and how often its
//! candidates contain the serial scan's exact top-10.

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable, dot};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{HnswIndex, HnswParams, Nai, NaiConfig, Storage, UsearchIndex, UsearchParams, VectorIndex};

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn rss() -> usize {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<usize>().ok()))
        .map_or(0, |pages| pages * 4096)
}

fn exact_top(db: &AssociationDb, n: usize, q: &[f32], k: usize) -> Vec<f32> {
    let mut s: Vec<f32> = (0..n as u32).map(|j| dot(q, db.anchor(AssociationId(j)))).collect();
    s.select_nth_unstable_by(k - 1, |a, b| b.total_cmp(a));
    s.truncate(k);
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

fn measure<I: VectorIndex>(label: &str, mut index: I, db: &AssociationDb, n: usize, queries: &[Vec<f32>]) {
    let before = rss();
    let items: Vec<(u32, &[f32])> = (0..n as u32).map(|j| (j, db.anchor(AssociationId(j)))).collect();
    let t = Instant::now();
    index.insert_batch(&items);
    let build = t.elapsed().as_secs_f64();
    let grown = rss().saturating_sub(before);
    let extra = 1000.min(db.len() - n);
    let t = Instant::now();
    for j in n..n + extra {
        index.insert(j as u32, db.anchor(AssociationId(j as u32)));
    }
    let incr = extra as f64 / t.elapsed().as_secs_f64();
    let total = n + extra;
    let lib = index
        .memory_bytes()
        .map_or(String::from("-"), |b| format!("{:.0}", b as f64 / total as f64));
    let k = 10;
    let mut lat = Vec::with_capacity(queries.len());
    let mut hits = 0usize;
    for q in queries {
        let t = Instant::now();
        let r = index.search(q, k);
        lat.push(t.elapsed().as_secs_f64() * 1e6);
        let exact = exact_top(db, total, q, k);
        let kth = exact[k - 1];
        hits += r
            .iter()
            .filter(|a| dot(q, db.anchor(AssociationId(a.0))) >= kth - 1e-6)
            .count()
            .min(k);
    }
    let recall = hits as f64 / (queries.len() * k) as f64;
    let probes = 1000.min(total);
    let mut found = 0;
    for p in 0..probes {
        let j = (p * total / probes) as u32;
        let a = db.anchor(AssociationId(j));
        let own = dot(a, a);
        let r = index.search(a, 1);
        if r.first()
            .is_some_and(|&(id, _)| id == j || dot(a, db.anchor(AssociationId(id))) >= own - 1e-6)
        {
            found += 1;
        }
    }
    println!(
        "{label:>12} n={n:>8}: build {build:7.1} s ({:6.0}/s batch), incremental {incr:6.0}/s (1 thread); \
         bytes/pt rss {:5.0} lib {lib:>5}; search p50 {:6.0} µs p99 {:6.0} µs; recall@10 {recall:.4}; \
         self-reach {found}/{probes}",
        n as f64 / build,
        grown as f64 / n as f64,
        pct(&mut lat, 0.5),
        pct(&mut lat, 0.99),
    );
}

fn nai<I: VectorIndex + Send + Sync>(label: &str, mut nai: Nai<I>, db: &AssociationDb, synth: &mut Synth) {
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(db, &decay, 0, 0);
    let t = Instant::now();
    nai.sync(&view);
    let build = t.elapsed().as_secs_f64();
    let mut serial = SerialScan::new();
    let (mut ts, mut tn) = (Vec::new(), Vec::new());
    let (queries, mut contained) = (300, 0);
    for i in 0..queries {
        let q = synth.anchor(db);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: Some((i % 4) as u8),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let t = Instant::now();
        serial.candidates(&view, &query, &mut a);
        ts.push(t.elapsed().as_secs_f64() * 1e6);
        let t = Instant::now();
        nai.candidates(&view, &query, &mut b);
        tn.push(t.elapsed().as_secs_f64() * 1e6);
        contained += usize::from(a.iter().all(|x| b.contains(x)));
    }
    let s = nai.stats();
    println!(
        "{label:>12} NAI n={:>8}: build {build:.1} s; serial p50 {:.0} µs p99 {:.0} µs; NAI p50 {:.0} µs p99 {:.0} µs; \
         certified {:.3}, fallbacks {}, searches/query {:.2}, exact top-10 contained {contained}/{queries}",
        db.len(),
        pct(&mut ts, 0.5),
        pct(&mut ts, 0.99),
        pct(&mut tn, 0.5),
        pct(&mut tn, 0.99),
        s.certified_fraction(),
        s.fallbacks,
        s.searches as f64 / s.queries as f64,
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let with_nai = !args.iter().any(|a| a == "--no-nai");
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1).cloned());
    let sizes: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![10_000, 100_000] } else { sizes };
    let run = |b: &str| only.as_deref().is_none_or(|o| b.starts_with(o));
    for &n in &sizes {
        let mut synth = Synth::new(SynthSpec::default(), 1);
        let mut db = synth.empty_db();
        synth.fill(&mut db, n + 1000);
        let w = db.width();
        let queries: Vec<Vec<f32>> = (0..200).map(|_| synth.anchor(&db)).collect();
        let hp = HnswParams {
            capacity: n + 1000,
            ..HnswParams::default()
        };
        let up = |storage| UsearchParams {
            capacity: n + 1000,
            storage,
            ..UsearchParams::default()
        };
        if run("hnsw") {
            measure("hnsw_rs", HnswIndex::new(w, hp), &db, n, &queries);
        }
        if run("usearch") {
            for (label, s) in [("usearch-f16", Storage::F16), ("usearch-f32", Storage::F32)] {
                measure(
                    label,
                    UsearchIndex::new(w, up(s)).expect("usearch index"),
                    &db,
                    n,
                    &queries,
                );
            }
        }
        if with_nai {
            let mut db = synth.empty_db();
            let mut synth = Synth::new(SynthSpec::default(), 1);
            synth.fill(&mut db, n);
            if run("hnsw") {
                nai("hnsw_rs", Nai::hnsw(NaiConfig::default()), &db, &mut synth);
            }
            if run("usearch") {
                nai("usearch-f16", Nai::usearch(NaiConfig::default()), &db, &mut synth);
            }
        }
    }
}
