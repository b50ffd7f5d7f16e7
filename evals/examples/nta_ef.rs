//! The NTA's search beam against its latency and its threads' recall, on experience-shaped
//! data (`cargo run --release -p xmmm-evals --example nta_ef [-- N [EF...]]`, default
//! N = 10⁶ and ef 16, 24, 32).
//!
//! The database and queries are `xmmm bench retrieval`'s (the default scenario recorded for
//! 3000 cycles, then generated from it; seed 1); the seeds of each call are the query's exact
//! top 10, as in the benchmark's threading table. For each ef, an NTA on USearch f32 (K = 100,
//! m = 10) is built and timed over 300 calls; the recall of its returned candidates is measured
//! against an NTA on the exact flat index on the first 20 calls (the same rounds with exact
//! threads, so a miss is a thread's ANN miss or where it led).

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, DecayTable};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan, Threading};
use xmmm_evals::bench::data::{ExperienceModel, record_experience};
use xmmm_planes::{Nta, NtaConfig, UsearchParams};

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let n = args.first().copied().unwrap_or(1_000_000);
    let efs = if args.len() > 1 {
        args[1..].to_vec()
    } else {
        vec![16, 24, 32]
    };
    let rec = record_experience(3000, 1)?;
    let model = ExperienceModel::fit(&rec.db)?;
    let db = model.database(n, 1 ^ n as u64);
    let queries = model.queries(300, 1 ^ (n as u64).rotate_left(17));
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let context = |anchor| ContextQuery {
        anchor,
        prime_drive: None,
        cs_scale: 0.5,
        min_impact: 0.0,
        k: 10,
    };
    let mut serial = SerialScan::new();
    let seeds: Vec<Vec<AssociationId>> = queries
        .iter()
        .map(|q| {
            let mut out = Vec::new();
            serial.candidates(
                &view,
                &ContextQuery {
                    prime_drive: q.prime_drive,
                    ..context(&q.anchor)
                },
                &mut out,
            );
            out
        })
        .collect();
    let call = |nta: &mut dyn Threading, i: usize| {
        let mut out = Vec::new();
        let q = ContextQuery {
            prime_drive: queries[i].prime_drive,
            ..context(&queries[i].anchor)
        };
        nta.thread(&view, &seeds[i], &q, &mut out);
        out
    };
    let checked = 20.min(queries.len());
    let mut flat = Nta::flat(NtaConfig::default());
    flat.sync(&db);
    let want: Vec<Vec<AssociationId>> = (0..checked).map(|i| call(&mut flat, i)).collect();
    println!(
        "|A| = {n}: {} queries, recall on the first {checked} against the flat NTA",
        queries.len()
    );
    for ef in efs {
        let config = NtaConfig::default();
        let mut nta = Nta::usearch(NtaConfig {
            usearch: UsearchParams {
                expansion_search: ef,
                capacity: n,
                ..config.usearch
            },
            ..config
        });
        let t = Instant::now();
        nta.sync(&db);
        let build = t.elapsed().as_secs_f64();
        let (mut hit, mut total) = (0usize, 0usize);
        let mut ms = Vec::new();
        for i in 0..queries.len() {
            let t = Instant::now();
            let got = call(&mut nta, i);
            ms.push(t.elapsed().as_secs_f64() * 1e3);
            if let Some(w) = want.get(i) {
                total += w.len();
                hit += w.iter().filter(|x| got.contains(x)).count();
            }
        }
        println!(
            "ef = {ef}: build {build:.0} s; p50 {:.2} ms, p99 {:.2} ms; recall of the flat NTA's candidates {:.3}",
            pct(&mut ms, 0.5),
            pct(&mut ms, 0.99),
            hit as f64 / total.max(1) as f64
        );
    }
    Ok(())
}
