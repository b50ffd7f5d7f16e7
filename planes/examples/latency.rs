//! Per-query latency of candidate retrieval: the serial exact scan against the NAI (HNSW
//! backend), on clustered synthetic databases of 10⁴ and 10⁵ associations (anchor width
//! d = 48 sensory + 12 drives = 60), plus the NAI's build time (its first sync); the gut feel
//! (serial S-match sum against the NGA, one query and batched, and against the candle pass,
//! `NgaDevice`, on whatever device the build has); and threading (the serial
//! one-association step, and K of them, against the NTA with K threads of m = 10).
//!
//! `cargo run --release -p xmmm-planes --example latency [-- N... [nai] [nga] [nta]]`
//! (default sizes 10⁴ and 10⁵, every plane).
//!
//! Each query is a directed recall (prime-drive filter, CS floor at cs_scale 0.5, IF floor
//! 0.05, k = 10), then the same without the prime-drive filter (undirected), with a fresh
//! anchor, so the serial scan cannot reuse a cycle's cached
//! sensory products: this is the cost of one query, not of a cycle.

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::DecayTable;
use xmmm_core::association::{AssociationDb, AssociationId};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, GutFeel, SerialScan, Threading};
use xmmm_models::attention::{DType, Device};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Gate, Nai, NaiConfig, Nga, NgaConfig, NgaDevice, Nta, NtaConfig};

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sizes: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![10_000, 100_000] } else { sizes };
    let planes: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| a.parse::<usize>().is_err())
        .collect();
    let wants = |p: &str| planes.is_empty() || planes.contains(&p);
    for &n in &sizes {
        if wants("nga") {
            gut_feel(n);
        }
        if wants("nta") {
            threading(n);
        }
    }
    if wants("nai") {
        retrieval(&sizes);
    }
}

/// The gut feel: the serial S-match sum (a fresh query each time) against the NGA with each
/// gate, one query per pass and 16 per pass; the NGA's |GF error| against the serial value.
fn gut_feel(n: usize) {
    let mut synth = Synth::new(SynthSpec::default(), 1);
    let mut db = synth.empty_db();
    synth.fill(&mut db, n);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let ws = db.sensory_width();
    let queries: Vec<Vec<f32>> = (0..64).map(|_| synth.anchor(&db)[..ws].to_vec()).collect();
    let mut serial = SerialScan::new();
    let (mut ts, mut want) = (Vec::new(), Vec::new());
    for q in &queries {
        let t = Instant::now();
        want.push(serial.gut_feel(&view, q, 0.6));
        ts.push(t.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "n={n} gut feel: serial p50 {:.2} ms p99 {:.2} ms",
        pct(&mut ts, 0.5),
        pct(&mut ts, 0.99)
    );
    let softmax = Gate::Softmax {
        temperature: 0.05,
        sink: 1e-4,
    };
    for gate in [Gate::Threshold, Gate::default(), softmax] {
        let mut nga = Nga::new(NgaConfig {
            gate,
            ..NgaConfig::default()
        });
        let t = Instant::now();
        nga.sync(&db);
        let sync = t.elapsed().as_secs_f64();
        let (mut tn, mut err) = (Vec::new(), Vec::new());
        for (q, w) in queries.iter().zip(&want) {
            let t = Instant::now();
            let g = nga.gut_feel(&view, q, 0.6);
            tn.push(t.elapsed().as_secs_f64() * 1e3);
            err.push(f64::from((g - w).abs()));
        }
        let refs: Vec<&[f32]> = queries.iter().map(Vec::as_slice).collect();
        let mut tb = Vec::new();
        for batch in refs.chunks(16) {
            let t = Instant::now();
            let _ = nga.gut_feel_batch(&view, batch, 0.6);
            tb.push(t.elapsed().as_secs_f64() * 1e3 / batch.len() as f64);
        }
        println!(
            "n={n} gut feel: NGA {gate:?} (keys {:.1} MB f16, first sync {sync:.2} s): p50 {:.2} ms p99 {:.2} ms; \
             batched B=16: {:.2} ms/query; |GF error| p50 {:.1e} p99 {:.1e} max {:.1e}",
            nga.key_bytes() as f64 / 1e6,
            pct(&mut tn, 0.5),
            pct(&mut tn, 0.99),
            pct(&mut tb, 0.5),
            pct(&mut err, 0.5),
            pct(&mut err, 0.99),
            pct(&mut err, 1.0),
        );
    }
    // The candle pass on the device this build has (the CPU here; CUDA with `--features cuda`).
    for (gate, dtype) in [
        (Gate::Threshold, DType::F32),
        (Gate::default(), DType::F32),
        (Gate::default(), DType::F16),
    ] {
        let config = NgaConfig {
            gate,
            ..NgaConfig::default()
        };
        let mut nga = match NgaDevice::best_available(config) {
            Ok(d) if d.device().is_cuda() => d,
            _ => NgaDevice::new(config, Device::Cpu, dtype).expect("threshold and sigmoid gates"),
        };
        let t = Instant::now();
        let _ = nga.sync(&db);
        let sync = t.elapsed().as_secs_f64();
        let (mut tn, mut err) = (Vec::new(), Vec::new());
        for (q, w) in queries.iter().zip(&want) {
            let t = Instant::now();
            let g = nga.gut_feel(&view, q, 0.6);
            tn.push(t.elapsed().as_secs_f64() * 1e3);
            err.push(f64::from((g - w).abs()));
        }
        println!(
            "n={n} gut feel: NgaDevice {gate:?} on {:?} ({:.1} MB on the device, first sync {sync:.2} s): \
             p50 {:.2} ms p99 {:.2} ms; |GF error| p50 {:.1e} p99 {:.1e} max {:.1e}",
            nga.device(),
            nga.device_bytes() as f64 / 1e6,
            pct(&mut tn, 0.5),
            pct(&mut tn, 0.99),
            pct(&mut err, 0.5),
            pct(&mut err, 0.99),
            pct(&mut err, 1.0),
        );
    }
}

/// Threading: one serial step (an exact scan from the first seed), K serial steps (the serial
/// model explores one association per step), and the NTA with K threads, m = 10 (HNSW).
fn threading(n: usize) {
    let mut synth = Synth::new(SynthSpec::default(), 1);
    let mut db: AssociationDb = synth.empty_db();
    synth.fill(&mut db, n);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let mut serial = SerialScan::new();
    let calls = 40;
    let anchors: Vec<Vec<f32>> = (0..calls).map(|_| synth.anchor(&db)).collect();
    let mut nta = Nta::hnsw(NtaConfig {
        hnsw: xmmm_planes::HnswParams {
            capacity: n,
            ..xmmm_planes::HnswParams::default()
        },
        ..NtaConfig::default()
    });
    let t = Instant::now();
    nta.sync(&db);
    let build = t.elapsed().as_secs_f64();
    let mut step = Vec::new();
    let mut seeds_of = Vec::new();
    for (i, a) in anchors.iter().enumerate() {
        let q = ContextQuery {
            anchor: a,
            prime_drive: Some((i % 4) as u8),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        let mut seeds: Vec<AssociationId> = Vec::new();
        serial.candidates(&view, &q, &mut seeds);
        let mut out = Vec::new();
        let t = Instant::now();
        serial.thread(&view, &seeds, &q, &mut out);
        step.push(t.elapsed().as_secs_f64() * 1e3);
        seeds_of.push(seeds);
    }
    let one = pct(&mut step, 0.5);
    println!("n={n} threading: NTA build (HNSW, 4 parts) {build:.1} s; serial one step p50 {one:.2} ms");
    for k in [10, 100] {
        nta.config_mut().threads = k;
        let mut tn = Vec::new();
        let before = nta.stats();
        for (i, a) in anchors.iter().enumerate() {
            let q = ContextQuery {
                anchor: a,
                prime_drive: Some((i % 4) as u8),
                cs_scale: 0.5,
                min_impact: 0.05,
                k: 10,
            };
            let mut out = Vec::new();
            let t = Instant::now();
            nta.thread(&view, &seeds_of[i], &q, &mut out);
            tn.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let s = nta.stats();
        println!(
            "n={n} threading: NTA K={k} m=10: p50 {:.2} ms p99 {:.2} ms; {:.0} queries and {:.0} candidates per call; \
             serial K steps ≈ {:.1} ms (K × one step): NTA {:.1}× faster per explored thread",
            pct(&mut tn, 0.5),
            pct(&mut tn, 0.99),
            (s.queries - before.queries) as f64 / calls as f64,
            (s.explored - before.explored) as f64 / calls as f64,
            one * k as f64,
            one * k as f64 / pct(&mut tn, 0.5),
        );
    }
}

fn retrieval(sizes: &[usize]) {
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
