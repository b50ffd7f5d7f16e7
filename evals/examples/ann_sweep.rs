//! The retrieval benchmark's index-level section alone: our indexes' ef sweep on one size of
//! its data, and with `peers` hnswlib's and FAISS's on the same vectors, queries and ground
//! truth, without the arms, the gut-feel and the threading tables that `xmmm bench retrieval`
//! runs at the same size (at 10⁶ the threading table's hnsw_rs and USearch builds are most of
//! its 35 minutes).
//!
//! ```text
//! cargo run --release -p xmmm-evals --example ann_sweep -- [N [LIBS [EFS]]] [peers] [shuffled] [d64]
//! ```
//!
//! N defaults to 10⁶, LIBS (our indexes, as `--ann-libs`) to `graph`, EFS to the benchmark's
//! sweep `10,16,32,64,128,256`; `peers` runs hnswlib and FAISS too (`--peers`), `shuffled`
//! gives every index the vectors in a seeded random order (`--ann-shuffle`). The data are
//! `xmmm bench retrieval`'s with its defaults (the default scenario recorded for 3,000
//! cycles, then generated from it; seed 1, 300 queries, M = 16, ef_construction = 100), or
//! with `d64` those of its d = 64 arms (`evals/scenarios/troopy-d64.toml`, as
//! `examples/nai_query`). Prints the sweep's rows and, with the peers, a table of the ratios
//! of our p50 to hnswlib's and FAISS's at equal recall.
//!
//! The database is dropped once its distinct anchors are taken, before any index is built.
//! The process's resident peak is 0.88 GB at 10⁶ on the default data and 7.4 GB at 10⁷ with
//! `d64` (docs/benchmarks.md, twenty-second run).

use xmmm_evals::bench::data::{d64_benchmark, default_benchmark};
use xmmm_evals::bench::peers::{ratios, run_peers, setup};
use xmmm_evals::bench::retrieval::{AnnRow, PeerRunner, RetrievalConfig, index_level_data, index_level_on};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (flags, mut args): (Vec<String>, Vec<String>) = std::env::args()
        .skip(1)
        .partition(|a| a == "peers" || a == "shuffled" || a == "d64");
    args.reverse();
    let n = args
        .pop()
        .map(|a| a.parse::<f64>().map_err(|e| format!("N `{a}`: {e}")))
        .transpose()?
        .map_or(1_000_000, |x| x as usize);
    let libs: Vec<String> = args
        .pop()
        .unwrap_or_else(|| "graph".into())
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cfg = RetrievalConfig {
        ann_libs: libs,
        ann_shuffle: flags.iter().any(|f| f == "shuffled"),
        progress: false,
        ..RetrievalConfig::default()
    };
    if let Some(efs) = args.pop() {
        cfg.ef_sweep = efs
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("EFS `{efs}`: {e}"))?;
    }
    if let Some(extra) = args.pop() {
        return Err(format!(
            "unexpected argument `{extra}` (after N, LIBS and EFS only `peers`, `shuffled` and `d64`)"
        )
        .into());
    }
    let python = if flags.iter().any(|f| f == "peers") {
        Some(setup()?)
    } else {
        None
    };
    let (db, queries) = if flags.iter().any(|f| f == "d64") {
        d64_benchmark(n, cfg.queries)?
    } else {
        default_benchmark(n, cfg.queries)?
    };
    let (base, qv) = index_level_data(&db, &queries, &cfg);
    drop((db, queries));
    let dir = std::env::temp_dir().join(format!("xmmm-ann-sweep-{}", std::process::id()));
    let peers = |n: usize, base: &[Vec<f32>], q: &[Vec<f32>], t: &[Vec<(u32, f32)>], p: &[u32]| -> Vec<AnnRow> {
        let py = python.as_ref().expect("the runner is passed only with the peers");
        let rows = run_peers(
            py,
            &dir.join(format!("n{n}")),
            base,
            q,
            t,
            p,
            &cfg.ef_sweep,
            cfg.hnsw.max_connections,
            cfg.hnsw.ef_construction,
        );
        let _ = std::fs::remove_dir_all(&dir);
        rows.unwrap_or_else(|e| {
            eprintln!("peers: {e}");
            Vec::new()
        })
    };
    let export: Option<&PeerRunner<'_>> = python.is_some().then_some(&peers);
    let rows = index_level_on(n, &base, &qv, &cfg, export);
    println!("| lib | ef | recall@10 | p50 µs | p99 µs | build s | bytes/point | self-reach |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.3} | {:.1} | {:.1} | {:.1} | {:.0} | {:.3} |",
            r.lib, r.ef, r.recall10, r.p50_us, r.p99_us, r.build_s, r.bytes_per_point, r.self_reach
        );
    }
    let pr = ratios(&rows, &[0.9, 0.95, 0.99]);
    if !pr.is_empty() {
        println!("\n| ours | peer | recall ≥ | ours p50 µs | peer p50 µs | ours / peer |");
        println!("|---|---|---|---|---|---|");
    }
    let us = |v: Option<f64>| v.map_or("never".to_string(), |x| format!("{x:.1}"));
    for r in &pr {
        let ratio = r.ratio.map_or("—".to_string(), |x| format!("{x:.2}"));
        println!(
            "| {} | {} | {} | {} | {} | {ratio} |",
            r.ours,
            r.peer,
            r.recall,
            us(r.ours_p50_us),
            us(r.peer_p50_us)
        );
    }
    Ok(())
}
