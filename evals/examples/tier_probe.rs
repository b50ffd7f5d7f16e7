//! How tightly the copied IF tiers' row bounds separate a directed query's k-th score from
//! the members below it (spec-notes §34): `cargo run --release -p xmmm-evals --example
//! tier_probe [-- N]` (default 10⁶).
//!
//! The database and queries are `examples/nai_query`'s (the benchmark's, on d = 64). For each
//! directed query, every member of the copied tiers of its prime drive is scored exactly
//! (IF now × sim, with the query's IF floor and CS filter) and bounded from its row
//! ([`CodedRows::score_bounds`]); the k-th exact score is taken over those members. Printed
//! per query (the first 20, then every one whose bounds reach the k-th score for more than
//! 300 members): the copied rows, the k-th score, how many members' bounds reach it (each
//! must be read exactly by the tier read, whatever its order), the mean slack of those bounds
//! over the exact score, and how many eligible members score within 10⁻⁴ … 10⁻⁶ of the k-th.
//! Then the ten queries with the most rows in blocks whose block bound
//! ([`CodedRows::block_bounds`]) reaches the k-th score: the rows any tier read must bound one
//! by one, however it orders the blocks of all the copied tiers.
//! No index is built, so this runs in seconds at 10⁶ and minutes at 10⁷.

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, CodedRows, DecayTable, ImpactTiers, dot};
use xmmm_core::seams::AssociationView;
use xmmm_evals::bench::data::d64_benchmark;
use xmmm_evals::bench::retrieval::RetrievalConfig;

/// Distances below the k-th score counted ("within").
const WITHIN: [f32; 5] = [1e-4, 3e-5, 1e-5, 3e-6, 1e-6];

/// One copied-tier member against one query.
struct Member {
    /// The row's bound on the score.
    bound: f32,
    /// The exact score, as the tier read computes it.
    score: f32,
    /// Whether it passes the query's IF floor and CS filter.
    eligible: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse::<f64>().ok())
        .map_or(1_000_000, |x| x as usize);
    let (db, queries) = d64_benchmark(n, 300)?;
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let cfg = RetrievalConfig::default();
    let tiers = db.impact_tiers();
    let copied: usize = (0..db.drive_count().min(256))
        .map(|pd| {
            (0..ImpactTiers::COPIED)
                .map(|t| tiers.members(pd as u8, t).len())
                .sum::<usize>()
        })
        .sum();
    println!(
        "|A| = {n}, d = {}: {copied} copied tier rows ({:.2} %), tiers hold {:.1} MB",
        db.width(),
        100.0 * copied as f64 / n as f64,
        tiers.bytes() as f64 / 1e6
    );
    println!("query  pd  copied rows  k-th score  bounds reaching it  mean slack  within {WITHIN:?}");
    let mut reaching = Vec::new();
    let mut in_blocks: Vec<(usize, usize, usize)> = Vec::new();
    let mut bounds = Vec::new();
    for (qi, q) in queries.iter().enumerate() {
        let Some(pd) = q.prime_drive else { continue };
        let q_norm = CodedRows::query_norm(&q.anchor);
        let mut members = Vec::new();
        for t in 0..ImpactTiers::COPIED {
            let ids = tiers.members(pd, t);
            let rows = tiers.member_codes(pd, t).ok_or("tier not copied")?;
            rows.score_bounds(&q.anchor, q_norm, &decay, 0, &mut bounds);
            for (&j, &bound) in ids.iter().zip(&bounds) {
                let a = AssociationId(j);
                let s = dot(&q.anchor, db.anchor(a)).clamp(0.0, 1.0);
                let f = view.impact(a);
                let eligible = f >= cfg.min_impact && s >= db.correlation_sensitivity(a) * cfg.cs_scale;
                members.push(Member {
                    bound,
                    score: f * s,
                    eligible,
                });
            }
        }
        let mut scores: Vec<f32> = members.iter().filter(|m| m.eligible).map(|m| m.score).collect();
        scores.sort_by(|a, b| b.total_cmp(a));
        let kth = scores.get(cfg.k - 1).copied().unwrap_or(0.0);
        let reach: Vec<&Member> = members.iter().filter(|m| m.bound >= kth).collect();
        let mut rows_reached = 0usize;
        for t in 0..ImpactTiers::COPIED {
            let rows = tiers.member_codes(pd, t).ok_or("tier not copied")?;
            rows.block_bounds(&q.anchor, q_norm, &decay, 0, &mut bounds);
            rows_reached += (0..rows.block_count())
                .filter(|&b| bounds[b] >= kth)
                .map(|b| rows.block_rows(b).len())
                .sum::<usize>();
        }
        in_blocks.push((rows_reached, qi, reach.len()));
        let slack = reach.iter().map(|m| f64::from(m.bound - m.score)).sum::<f64>() / reach.len().max(1) as f64;
        let within = WITHIN.map(|d| scores.iter().filter(|&&s| s >= kth - d).count());
        reaching.push(reach.len());
        if qi < 20 || reach.len() > 300 {
            println!(
                "{qi:5}  {pd:2}  {:11}  {kth:10.5}  {:18}  {slack:10.2e}  {within:?}",
                members.len(),
                reach.len()
            );
        }
    }
    in_blocks.sort_unstable_by(|a, b| b.cmp(a));
    println!("query  rows in blocks reaching the k-th  members reaching it");
    for (rows, qi, reach) in in_blocks.iter().take(10) {
        println!("{qi:5}  {rows:32}  {reach:19}");
    }
    reaching.sort_unstable();
    if let (Some(mid), Some(max)) = (reaching.get(reaching.len() / 2), reaching.last()) {
        println!(
            "members whose bound reaches the k-th score: median {mid}, max {max} ({} directed queries)",
            reaching.len()
        );
    }
    Ok(())
}
