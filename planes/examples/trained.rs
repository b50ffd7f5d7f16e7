//! Untrained against trained encoders in the NAI, on clustered synthetic databases:
//! recall@10 of the exact top-10 (the fraction of the serial scan's top-10 ids present in the
//! NAI's candidates), the certified fraction, query latency, and the cost of one background
//! round (training, re-embedding, index build).
//!
//! `cargo run --release -p xmmm-planes --example trained [-- N...]`
//!
//! Arms: the untrained encoder (the anchor itself; `Nai` on usearch), the learned encoder with
//! random initial weights (0 training steps), the trained encoder (default `TrainConfig`: 150
//! steps of B = 256) with pure learned codes, and the trained encoder with mixed codes
//! (m = 0.05, certified). Every trained arm runs its round synchronously once, on the whole
//! database, before the queries (directed: prime-drive filter, cs_scale 0.5, IF ≥ 0.05, k = 10).

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::{AssociationDb, DecayTable};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan};
use xmmm_models::TrainConfig;
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig, TrainedConfig, TrainedNai, UsearchIndex, UsearchParams};

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn run(label: &str, plane: &mut dyn CandidateRetrieval, db: &AssociationDb, queries: &[Vec<f32>], extra: &str) {
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(db, &decay, 0, 0);
    let mut serial = SerialScan::new();
    let (mut hit, mut total, mut lat) = (0usize, 0usize, Vec::new());
    for (i, q) in queries.iter().enumerate() {
        let query = ContextQuery {
            anchor: q,
            prime_drive: Some((i % 4) as u8),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        let (mut want, mut got) = (Vec::new(), Vec::new());
        serial.candidates(&view, &query, &mut want);
        let t = Instant::now();
        plane.candidates(&view, &query, &mut got);
        lat.push(t.elapsed().as_secs_f64() * 1e6);
        hit += want.iter().filter(|w| got.contains(w)).count();
        total += want.len();
    }
    println!(
        "{label:>22} n={:>7}: recall@10 {:.4}; NAI p50 {:.0} µs p99 {:.0} µs; {extra}",
        db.len(),
        hit as f64 / total.max(1) as f64,
        pct(&mut lat, 0.5),
        pct(&mut lat, 0.99),
    );
}

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![10_000, 100_000] } else { sizes };
    let decay = DecayTable::new(&Params::default());
    for n in sizes {
        let mut synth = Synth::new(SynthSpec::default(), 1);
        let mut db = synth.empty_db();
        synth.fill(&mut db, n);
        let queries: Vec<Vec<f32>> = (0..300).map(|_| synth.anchor(&db)).collect();
        let view = AssociationView::new(&db, &decay, 0, 0);

        let mut nai = Nai::usearch(NaiConfig::default());
        nai.sync(&view);
        run("untrained (anchor)", &mut nai, &db, &queries, "");
        let s = nai.stats();
        println!(
            "{:>22}   certified {:.3}, fallbacks {}",
            "",
            s.certified_fraction(),
            s.fallbacks
        );

        let p = UsearchParams::default();
        for (label, steps, mix) in [
            ("learned, random init", 0, None),
            ("learned, trained", 150, None),
            ("mixed m=0.05, trained", 150, Some(0.05)),
        ] {
            let config = TrainedConfig {
                train: TrainConfig {
                    steps,
                    ..TrainConfig::default()
                },
                mix,
                synchronous: true,
                ..TrainedConfig::default()
            };
            let mut t = TrainedNai::new(config, UsearchIndex::factory(p));
            t.sync(&view);
            let r = t.stats();
            run(
                label,
                &mut t,
                &db,
                &queries,
                &format!(
                    "round {:.1} s (training {:.1} s), loss {:.3} -> {:.3}, positive cos {:.3} -> {:.3}",
                    r.last_round_seconds,
                    r.last_train_seconds,
                    r.last_loss.0,
                    r.last_loss.1,
                    r.last_positive.0,
                    r.last_positive.1
                ),
            );
            let s = t.stats();
            println!(
                "{:>22}   certified {:.3}, uncertified {}, fallbacks {}",
                "",
                s.certified_fraction(),
                s.uncertified,
                s.fallbacks
            );
        }
    }
}
