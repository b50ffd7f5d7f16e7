//! The S-match index against the serial gut feel on `xmmm bench retrieval`'s data, in one run
//! (`cargo run --release -p xmmm-evals --example smatch [-- N [RADIUS ...]]`, default
//! N = 10⁵ and radii 0.1, 0.2, 0.3).
//!
//! The database and queries are the benchmark's (the default scenario recorded for 3000
//! cycles, then generated from it; seed 1). For each radius: the build, the cones, and over
//! the queries the median time of the index and of the serial S-match sum, alternating, the
//! largest |GF| difference, the cones in / out / cut and the rows whose similarity was
//! computed.

use std::time::Instant;

use xmmm_core::Params;
use xmmm_core::association::DecayTable;
use xmmm_core::seams::{AssociationView, GutFeel, SerialScan};
use xmmm_evals::bench::data::{ExperienceModel, record_experience};
use xmmm_planes::{SMatchConfig, SMatchIndex};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let n = args.first().map_or(100_000, |&x| x as usize);
    let radii: Vec<f32> = if args.len() > 1 {
        args[1..].iter().map(|&r| r as f32).collect()
    } else {
        vec![0.1, 0.2, 0.3]
    };
    let rec = record_experience(3000, 1)?;
    let model = ExperienceModel::fit(&rec.db)?;
    let db = model.database(n, 1 ^ n as u64);
    let queries = model.queries(200, 1 ^ (n as u64).rotate_left(17));
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let threshold = Params::default().s_match_threshold;
    let ws = db.sensory_width();
    println!("|A| = {n}, sensory width {ws}, {} queries", queries.len());
    let mut serial = SerialScan::new();
    serial.gut_feel(&view, &queries[0].anchor[..ws], threshold);
    for radius in radii {
        let mut index = SMatchIndex::new(SMatchConfig {
            radius,
            ..SMatchConfig::default()
        });
        let t = Instant::now();
        index.sync(&view);
        let build = t.elapsed().as_secs_f64();
        let (mut ti, mut ts, mut err) = (Vec::new(), Vec::new(), 0.0f32);
        for q in &queries {
            let q = &q.anchor[..ws];
            let t = Instant::now();
            let a = index.gut_feel(&view, q, threshold);
            ti.push(t.elapsed().as_secs_f64() * 1e6);
            let t = Instant::now();
            let b = serial.gut_feel(&view, q, threshold);
            ts.push(t.elapsed().as_secs_f64() * 1e6);
            err = err.max((a - b).abs());
        }
        let s = index.stats();
        let per = |x: u64| x as f64 / s.queries as f64;
        println!(
            "radius {radius}: build {build:.2} s ({} rebuilds), {} cones, {:.1} B/assoc; index p50 {:.0} µs, serial p50 {:.0} µs ({:.1}×); max |GF diff| {err:.2e}; per query: cones in {:.0} / out {:.0} / cut {:.0}, rows scanned {:.0} ({:.1} % of |A|), exact {:.1}",
            s.rebuilds,
            index.cones(),
            index.bytes() as f64 / n as f64,
            median(&mut ti),
            median(&mut ts),
            median(&mut ts.clone()) / median(&mut ti.clone()),
            per(s.cones_in),
            per(s.cones_out),
            per(s.cones_scanned),
            per(s.rows_scanned),
            100.0 * per(s.rows_scanned) / n as f64,
            per(s.rows_exact),
        );
    }
    Ok(())
}
