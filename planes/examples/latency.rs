//! Per-query latency of candidate retrieval: the serial exact scan against the NAI (HNSW
//! backend), on clustered synthetic databases of 10⁴ and 10⁵ associations (anchor width
//! d = 48 sensory + 12 drives = 60), plus the NAI's build time (its first sync).
//!
//! `cargo run --release -p xmmm-planes --example latency [-- N...]`
//!
//! Each query is a directed recall (prime-drive filter, CS floor at cs_scale 0.5, IF floor
//! 0.05, k = 10), then the same without the prime-drive filter (undirected), with a fresh
//! anchor, so the serial scan cannot reuse a cycle's cached
//! sensory products: this is the cost of one query, not of a cycle.

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::DecayTable;
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig};

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![10_000, 100_000] } else { sizes };
    let decay = DecayTable::new(&Params::default());
    for (n, directed) in sizes.iter().flat_map(|&n| [(n, true), (n, false)]) {
        let mut synth = Synth::new(SynthSpec::default(), 1);
        let mut db = synth.empty_db();
        synth.fill(&mut db, n);
        let view = AssociationView::new(&db, &decay, 0, 0);
        let mut nai = Nai::hnsw(NaiConfig::default());
        let t = Instant::now();
        nai.sync(&view);
        let build = t.elapsed().as_secs_f64();
        let mut serial = SerialScan::new();
        let queries = 500;
        let (mut ts, mut tn) = (Vec::new(), Vec::new());
        let mut agree = 0;
        for i in 0..queries {
            let q = synth.anchor(&db);
            let query = ContextQuery {
                anchor: &q,
                prime_drive: directed.then_some((i % 4) as u8),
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
            agree += usize::from(a.iter().all(|x| b.contains(x)));
        }
        let s = nai.stats();
        println!(
            "n={n} d={} {}: NAI build {build:.2} s; serial p50 {:.0} µs p99 {:.0} µs; NAI p50 {:.0} µs p99 {:.0} µs; \
             certified {:.3}, fallbacks {}, searches/query {:.2}, exact top-10 contained {agree}/{queries}",
            db.width(),
            if directed { "directed" } else { "undirected" },
            pct(&mut ts, 0.5),
            pct(&mut ts, 0.99),
            pct(&mut tn, 0.5),
            pct(&mut tn, 0.99),
            s.certified_fraction(),
            s.fallbacks,
            s.searches as f64 / s.queries as f64,
        );
    }
}
