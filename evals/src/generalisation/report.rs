//! The eval's outputs: `results.csv` (every measured episode), `summary.json` (every
//! estimate), `layouts.csv` (every layout's seeds and hash) and `overlap.json`,
//! `triples.json` (written before any test), `curves.csv`, `compute.csv`, `tuning.csv`,
//! the plots `curves.png`, `iqm.png` and `profiles.png`, and `report.md`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use super::stats::{self, Estimate};
use super::{EvalResults, Row};
use crate::error::EvalError;
use crate::plots::fonts_available;

/// Write `value` as pretty JSON.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), EvalError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| EvalError::Protocol(e.to_string()))?;
    write_text(path, &text)
}

fn write_text(path: &Path, text: &str) -> Result<(), EvalError> {
    std::fs::write(path, text).map_err(|source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The metrics summarised per run (arm, seed, regime, split).
pub const METRICS: [&str; 6] = ["success", "norm_success", "cycles", "spl", "mean_es", "rmst"];

/// One estimate of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// Arm.
    pub arm: String,
    /// Regime.
    pub regime: String,
    /// Split, or `all_test` / `all_ood` for the stratified aggregates.
    pub split: String,
    /// Metric.
    pub metric: String,
    /// Runs (training seeds × splits) behind it.
    pub runs: usize,
    /// IQM over runs with its 95% stratified bootstrap CI.
    pub iqm: Option<Estimate>,
}

/// A pre-registered contrast's probability of improvement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contrast {
    /// X (the arm hoped to improve).
    pub x: String,
    /// Y.
    pub y: String,
    /// Regime.
    pub regime: String,
    /// Whether it was pre-registered in the issue (else added before the run as a
    /// substitute for an unavailable arm, and labelled so).
    pub preregistered: bool,
    /// P(X > Y) on normalised success over the test splits, with its CI; `None` when an
    /// arm did not run.
    pub poi: Option<Estimate>,
}

/// The summary: per-run scores, estimates, contrasts, profiles.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Every estimate.
    pub cells: Vec<Cell>,
    /// Contrasts.
    pub contrasts: Vec<Contrast>,
    /// Performance profiles: (arm, regime) → fraction of runs with normalised success > τ.
    pub profiles: Vec<(String, String, Vec<f64>)>,
    /// The thresholds τ.
    pub taus: Vec<f64>,
    /// Reference means per split: (split, random success, oracle success, random cycles,
    /// oracle cycles).
    pub references: Vec<(String, f64, f64, f64, f64)>,
}

type RunKey = (String, String, String, usize);

/// Per-run metric values: (arm, regime, split, seed) → metric → value.
pub fn per_run(results: &EvalResults) -> BTreeMap<RunKey, BTreeMap<&'static str, f64>> {
    let cap = results.config.episode.timeout_cycles;
    let mut groups: BTreeMap<RunKey, Vec<&Row>> = BTreeMap::new();
    for r in &results.rows {
        groups
            .entry((r.arm.clone(), r.regime.clone(), r.split.clone(), r.seed))
            .or_default()
            .push(r);
    }
    let mut refs: BTreeMap<(String, String), f64> = BTreeMap::new();
    for ((arm, _, split, _), rows) in &groups {
        if arm == "random" || arm == "oracle" {
            let s = rows.iter().filter(|r| r.result.success).count() as f64 / rows.len() as f64;
            refs.insert((arm.clone(), split.clone()), s);
        }
    }
    let mut out = BTreeMap::new();
    for (key, rows) in groups {
        let n = rows.len() as f64;
        let success = rows.iter().filter(|r| r.result.success).count() as f64 / n;
        let mut m = BTreeMap::new();
        m.insert("success", success);
        let (r0, r1) = (
            refs.get(&("random".into(), key.2.clone())).copied().unwrap_or(0.0),
            refs.get(&("oracle".into(), key.2.clone())).copied().unwrap_or(1.0),
        );
        if (r1 - r0).abs() > 1e-9 {
            m.insert("norm_success", (success - r0) / (r1 - r0));
        }
        m.insert("cycles", rows.iter().map(|r| r.result.cycles as f64).sum::<f64>() / n);
        m.insert("spl", rows.iter().map(|r| r.result.spl).sum::<f64>() / n);
        m.insert("mean_es", rows.iter().map(|r| r.result.mean_es).sum::<f64>() / n);
        let events: Vec<Option<u64>> = rows.iter().map(|r| r.result.starved_at).collect();
        if let Some(v) = stats::rmst(&events, cap) {
            m.insert("rmst", v);
        }
        out.insert(key, m);
    }
    out
}

/// Compute the summary.
pub fn summarise(results: &EvalResults) -> Summary {
    let runs = per_run(results);
    let b = results.config.bootstrap_resamples;
    let test_splits: Vec<String> = results
        .splits
        .iter()
        .filter(|s| s.name != "train" && s.name != "validation")
        .map(|s| s.name.clone())
        .collect();
    let mut arms: Vec<(String, String)> = runs.keys().map(|k| (k.0.clone(), k.1.clone())).collect();
    arms.dedup();
    let strata = |arm: &str, regime: &str, splits: &[String], metric: &str| -> Vec<Vec<f64>> {
        splits
            .iter()
            .map(|s| {
                runs.iter()
                    .filter(|(k, _)| k.0 == arm && k.1 == regime && &k.2 == s)
                    .filter_map(|(_, m)| m.get(metric).copied())
                    .collect()
            })
            .collect()
    };
    let mut cells = Vec::new();
    let ood: Vec<String> = test_splits.iter().filter(|s| s.starts_with("ood_")).cloned().collect();
    for (arm, regime) in &arms {
        for metric in METRICS {
            let mut groups: Vec<(String, Vec<String>)> =
                test_splits.iter().map(|s| (s.clone(), vec![s.clone()])).collect();
            groups.push(("all_ood".into(), ood.clone()));
            groups.push(("all_test".into(), test_splits.clone()));
            for (name, splits) in groups {
                let st = strata(arm, regime, &splits, metric);
                let n = st.iter().map(Vec::len).sum();
                cells.push(Cell {
                    arm: arm.clone(),
                    regime: regime.clone(),
                    split: name,
                    metric: metric.into(),
                    runs: n,
                    iqm: stats::stratified_bootstrap(&st, stats::iqm, b, 7),
                });
            }
        }
    }
    let contrast_list: [(&str, &str, bool); 10] = [
        ("b_serial_fmsi", "a_serial_empty", true),
        ("c_hybrid", "b_serial_fmsi", true),
        ("c_hybrid", "d_dqn", true),
        ("c_hybrid", "d_tabular_q", true),
        ("b_placebo_triples", "b_serial_fmsi", true),
        ("b_oracle_triples", "a_serial_empty", false),
        ("b_placebo_triples", "b_oracle_triples", false),
        ("c_hybrid", "b_oracle_triples", false),
        ("a_serial_empty", "d_dqn", false),
        ("a_serial_empty", "d_tabular_q", false),
    ];
    let mut contrasts = Vec::new();
    for regime in ["frozen", "online"] {
        for (x, y, pre) in contrast_list {
            let sx = strata(x, regime, &test_splits, "norm_success");
            let sy = strata(y, regime, &test_splits, "norm_success");
            let ok = sx.iter().all(|v| !v.is_empty()) && sy.iter().all(|v| !v.is_empty());
            contrasts.push(Contrast {
                x: x.into(),
                y: y.into(),
                regime: regime.into(),
                preregistered: pre,
                poi: if ok { stats::poi_with_ci(&sx, &sy, b, 11) } else { None },
            });
        }
    }
    let taus: Vec<f64> = (0..=20).map(|i| -0.5 + 0.1 * i as f64).collect();
    let profiles = arms
        .iter()
        .filter(|(_, r)| r != "reference")
        .map(|(a, r)| {
            let v: Vec<f64> = strata(a, r, &test_splits, "norm_success")
                .into_iter()
                .flatten()
                .collect();
            (a.clone(), r.clone(), stats::performance_profile(&v, &taus))
        })
        .collect();
    let references = test_splits
        .iter()
        .map(|s| {
            let get = |arm: &str, metric: &str| {
                runs.get(&(arm.to_string(), "reference".to_string(), s.clone(), 0))
                    .and_then(|m| m.get(metric).copied())
                    .unwrap_or(f64::NAN)
            };
            (
                s.clone(),
                get("random", "success"),
                get("oracle", "success"),
                get("random", "cycles"),
                get("oracle", "cycles"),
            )
        })
        .collect();
    Summary {
        cells,
        contrasts,
        profiles,
        taus,
        references,
    }
}

fn fmt_est(e: &Option<Estimate>) -> String {
    match e {
        Some(e) => format!("{:.2} [{:.2}, {:.2}]", e.value, e.lo, e.hi),
        None => "n/a".into(),
    }
}

fn cell<'a>(s: &'a Summary, arm: &str, regime: &str, split: &str, metric: &str) -> Option<&'a Cell> {
    s.cells
        .iter()
        .find(|c| c.arm == arm && c.regime == regime && c.split == split && c.metric == metric)
}

/// Write every output file into `out`; returns the summary.
pub fn write_all(results: &EvalResults, out: &Path, machine: &str) -> Result<Summary, EvalError> {
    let summary = summarise(results);
    let mut csv = String::from(
        "arm,seed,regime,split,layout,success,cycles,path_length,shortest,spl,mean_es,starved_at,tutor_cycles,learned_cycles\n",
    );
    for r in &results.rows {
        let e = &r.result;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{}",
            r.arm,
            r.seed,
            r.regime,
            r.split,
            r.layout,
            u8::from(e.success),
            e.cycles,
            e.path_length,
            e.shortest,
            e.spl,
            e.mean_es,
            e.starved_at.map_or(String::new(), |t| t.to_string()),
            e.tutor_cycles,
            e.learned_cycles
        );
    }
    write_text(&out.join("results.csv"), &csv)?;
    let mut lay = String::from("split,index,layout_seed,generator_seed,hash\n");
    for (s, i, seed, g, h) in &results.layout_hashes {
        let _ = writeln!(lay, "{s},{i},{seed},{g},{h}");
    }
    write_text(&out.join("layouts.csv"), &lay)?;
    write_json(&out.join("overlap.json"), &results.overlaps)?;
    let mut cur = String::from("arm,seed,steps,success,cycles,tutor_cycles\n");
    for c in &results.curves {
        let _ = writeln!(
            cur,
            "{},{},{},{:.4},{:.1},{}",
            c.arm, c.seed, c.steps, c.success, c.cycles, c.tutor_cycles
        );
    }
    write_text(&out.join("curves.csv"), &cur)?;
    let mut comp = String::from(
        "arm,seed,train_steps,train_seconds,test_seconds,parameters,ops_per_step,size,tutor_cycles,episodes,\
         llm_requests,llm_invalid\n",
    );
    for c in &results.compute {
        let _ = writeln!(
            comp,
            "{},{},{},{:.2},{:.2},{},{:.0},{},{},{},{},{}",
            c.arm,
            c.seed,
            c.train_steps,
            c.train_seconds,
            c.test_seconds,
            c.parameters,
            c.ops_per_step,
            c.size,
            c.tutor_cycles,
            c.episodes,
            c.llm_requests,
            c.llm_invalid
        );
    }
    write_text(&out.join("compute.csv"), &comp)?;
    let mut tun = String::from("arm,variant,validation_success,validation_cycles,selected\n");
    for t in &results.tuning {
        let _ = writeln!(
            tun,
            "{},\"{}\",{:.3},{:.1},{}",
            t.arm, t.variant, t.success, t.cycles, t.selected
        );
    }
    write_text(&out.join("tuning.csv"), &tun)?;
    write_json(
        &out.join("summary.json"),
        &serde_json::json!({
            "summary": &summary,
            "overlaps": &results.overlaps,
            "triple_hashes": &results.triple_hashes,
            "triple_hashes_verified": results.triple_hashes_verified,
            "unavailable": &results.unavailable,
            "config": &results.config,
            "wall_seconds": results.wall_seconds,
        }),
    )?;
    let text = fonts_available();
    plot_curves(&out.join("curves.png"), results, text)?;
    plot_iqm(&out.join("iqm.png"), &summary, text)?;
    plot_profiles(&out.join("profiles.png"), &summary, text)?;
    write_text(&out.join("report.md"), &markdown(results, &summary, machine))?;
    Ok(summary)
}

/// The markdown report.
pub fn markdown(results: &EvalResults, s: &Summary, machine: &str) -> String {
    let c = &results.config;
    let mut m = String::new();
    let _ = writeln!(m, "# Generalisation eval (S4 Step 5) — report\n");
    let _ = writeln!(
        m,
        "Size `{:?}`: {} training seeds per arm × {} layouts per test set ({} test sets{}); {} environment \
         steps of training per seed on {} training layouts; online regime: {} adaptation steps per test layout; \
         {} tuning variant(s) per arm on {} validation layouts. Machine: {machine}. Wall-clock {:.0} s.\n",
        c.size,
        c.train_seeds,
        c.test_layouts,
        s.references.len(),
        if results.sealed_used {
            ", sealed set included"
        } else {
            ", sealed set not used"
        },
        c.train_budget,
        c.train_layouts,
        c.online_adapt_steps,
        c.tuning_trials,
        c.validation_layouts,
        results.wall_seconds
    );
    let _ = writeln!(m, "## Splits and overlap\n");
    let _ = writeln!(
        m,
        "| split | holds out | shared layout hashes with train | shared seeds |\n|---|---|---|---|"
    );
    for o in &results.overlaps {
        let d = results
            .splits
            .iter()
            .find(|x| x.name == o.b)
            .map_or("", |x| x.description.as_str());
        let _ = writeln!(m, "| {} | {} | {} | {} |", o.b, d, o.shared_hashes, o.shared_seeds);
    }
    let _ = writeln!(
        m,
        "\nSeed triples (frozen and hashed before any test; verified unchanged after: {}):\n",
        results.triple_hashes_verified
    );
    for (n, h, k) in &results.triple_hashes {
        let _ = writeln!(m, "- `{n}`: {k} triples, FNV-1a `{h}`");
    }
    let _ = writeln!(m, "\n## Arms\n");
    for a in &results.arms {
        let _ = writeln!(m, "- `{}`: run", a.name());
    }
    for (a, why) in &results.unavailable {
        let _ = writeln!(m, "- `{}`: {why}", a.name());
    }
    let _ = writeln!(m, "- hybrid planes: {}", results.hybrid_planes);
    if results.triple_hashes.iter().any(|h| h.0 == "fmsi") {
        let _ = writeln!(
            m,
            "- (b)'s triples come from the FMSI with the MiniLM zero-shot source (`xmmm seed --world troopy \
             --source minilm --matcher minilm --drives hunger`, written to `fmsi_seeds.jsonl`): no hosted \
             foundation model runs here, so (b) measures what a small embedding model's priors give, not an LLM's."
        );
    }
    let _ = writeln!(
        m,
        "\nThe baselines (d) stand in for the paper's \"RLHF-augmented LLM\", which cannot run here. They \
         receive reward = drive reduction D(H_t) − D(H_{{t+1}}) from the same drives as the XMMM arms.\n"
    );
    let _ = writeln!(
        m,
        "## References (per test set)\n\n| split | random success | oracle success | random cycles | oracle cycles |\n|---|---|---|---|---|"
    );
    for (sp, r, o, rc, oc) in &s.references {
        let _ = writeln!(m, "| {sp} | {r:.2} | {o:.2} | {rc:.0} | {oc:.0} |");
    }
    let arms: Vec<String> = results.arms.iter().map(|a| a.name().to_string()).collect();
    for metric in ["norm_success", "success", "cycles", "spl", "mean_es", "rmst"] {
        let _ = writeln!(
            m,
            "\n## {metric}: IQM over training seeds [95% stratified bootstrap CI]\n"
        );
        let mut splits: Vec<String> = s.references.iter().map(|r| r.0.clone()).collect();
        splits.push("all_ood".into());
        splits.push("all_test".into());
        let _ = writeln!(m, "| arm | regime | {} |", splits.join(" | "));
        let _ = writeln!(m, "|---|---|{}", "---|".repeat(splits.len()));
        for a in &arms {
            for regime in ["frozen", "online"] {
                let vals: Vec<String> = splits
                    .iter()
                    .map(|sp| cell(s, a, regime, sp, metric).map_or("n/a".into(), |c| fmt_est(&c.iqm)))
                    .collect();
                let _ = writeln!(m, "| {a} | {regime} | {} |", vals.join(" | "));
            }
        }
    }
    let _ = writeln!(
        m,
        "\n## Contrasts: probability of improvement on normalised success [95% CI]\n"
    );
    let _ = writeln!(
        m,
        "| X | Y | regime | pre-registered | P(X > Y) |\n|---|---|---|---|---|"
    );
    for k in &s.contrasts {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} |",
            k.x,
            k.y,
            k.regime,
            if k.preregistered {
                "yes"
            } else {
                "substitute (not pre-registered in the issue)"
            },
            k.poi
                .as_ref()
                .map_or("not run (an arm is unavailable)".into(), |e| fmt_est(&Some(*e)))
        );
    }
    let _ = writeln!(
        m,
        "\n## Compute (per training seed, mean)\n\n| arm | train steps | train s | test s | parameters | ops/step | size | tutor cycles in training |\n|---|---|---|---|---|---|---|---|"
    );
    for a in &arms {
        let rows: Vec<_> = results.compute.iter().filter(|c| &c.arm == a).collect();
        let n = rows.len().max(1) as f64;
        let mean = |f: &dyn Fn(&super::Compute) -> f64| rows.iter().map(|c| f(c)).sum::<f64>() / n;
        let _ = writeln!(
            m,
            "| {a} | {:.0} | {:.1} | {:.1} | {:.0} | {:.0} | {:.0} | {:.0} |",
            mean(&|c| c.train_steps as f64),
            mean(&|c| c.train_seconds),
            mean(&|c| c.test_seconds),
            mean(&|c| c.parameters as f64),
            mean(&|c| c.ops_per_step),
            mean(&|c| c.size as f64),
            mean(&|c| c.tutor_cycles as f64)
        );
    }
    if !results.tuning.is_empty() {
        let _ = writeln!(
            m,
            "\n## Tuning (validation layouts only, frozen regime, seed {})\n\n| arm | variant | success | cycles | selected |\n|---|---|---|---|---|",
            super::TUNING_SEED
        );
        for t in &results.tuning {
            let _ = writeln!(
                m,
                "| {} | `{}` | {:.2} | {:.0} | {} |",
                t.arm, t.variant, t.success, t.cycles, t.selected
            );
        }
    }
    let _ = writeln!(
        m,
        "\nFiles: results.csv, summary.json, layouts.csv, overlap.json, triples.json, curves.csv, compute.csv, tuning.csv, curves.png, iqm.png, profiles.png, checkpoints/."
    );
    m
}

fn perr(path: &Path) -> impl Fn(String) -> EvalError + '_ {
    move |message| EvalError::Plot {
        path: path.to_path_buf(),
        message,
    }
}

fn draw(
    path: &Path,
    f: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), EvalError>,
) -> Result<(), EvalError> {
    let tmp: PathBuf = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1000, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(path)(e.to_string()))?;
        f(&root)?;
        root.present().map_err(|e| perr(path)(e.to_string()))?;
    }
    std::fs::rename(&tmp, path).map_err(|source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn colour(i: usize) -> RGBColor {
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

fn plot_curves(path: &Path, results: &EvalResults, text: bool) -> Result<(), EvalError> {
    let arms: Vec<String> = results.arms.iter().map(|a| a.name().to_string()).collect();
    let x_max = results.config.train_budget.max(1) as f64;
    draw(path, |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(12);
        if text {
            b.caption(
                "training success vs environment steps (IQM over seeds)",
                ("sans-serif", 18),
            )
            .x_label_area_size(35)
            .y_label_area_size(45);
        }
        let mut chart = b
            .build_cartesian_2d(0.0..x_max, 0.0..1.05)
            .map_err(|e| perr(path)(e.to_string()))?;
        let mut mesh = chart.configure_mesh();
        if !text {
            mesh.x_labels(0).y_labels(0);
        } else {
            mesh.x_desc("environment steps").y_desc("success");
        }
        mesh.draw().map_err(|e| perr(path)(e.to_string()))?;
        for (i, a) in arms.iter().enumerate() {
            let mut by_step: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
            for c in results.curves.iter().filter(|c| &c.arm == a && c.success.is_finite()) {
                by_step.entry(c.steps).or_default().push(c.success);
            }
            let pts: Vec<(f64, f64)> = by_step
                .iter()
                .filter_map(|(s, v)| Some((*s as f64, stats::iqm(v)?)))
                .collect();
            let col = colour(i);
            let series = chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(|e| perr(path)(e.to_string()))?;
            if text {
                series
                    .label(a.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2)));
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| perr(path)(e.to_string()))?;
        }
        Ok(())
    })
}

fn plot_iqm(path: &Path, s: &Summary, text: bool) -> Result<(), EvalError> {
    let mut arms: Vec<String> = s
        .cells
        .iter()
        .filter(|c| c.regime != "reference")
        .map(|c| c.arm.clone())
        .collect();
    arms.dedup();
    let (lo, hi) = s
        .cells
        .iter()
        .filter(|c| c.metric == "norm_success" && c.split == "all_test")
        .filter_map(|c| c.iqm)
        .fold((-0.2f64, 1.2f64), |(l, h), e| (l.min(e.lo - 0.05), h.max(e.hi + 0.05)));
    draw(path, |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(12);
        if text {
            b.caption(
                "normalised success, all test sets: IQM and 95% CI (circle frozen, square online)",
                ("sans-serif", 16),
            )
            .x_label_area_size(60)
            .y_label_area_size(45);
        }
        let n = arms.len().max(1) as f64;
        let mut chart = b
            .build_cartesian_2d(-0.5..n - 0.5, lo..hi)
            .map_err(|e| perr(path)(e.to_string()))?;
        let labels = arms.clone();
        let formatter = |x: &f64| labels.get(x.round().max(0.0) as usize).cloned().unwrap_or_default();
        let mut mesh = chart.configure_mesh();
        mesh.x_labels(arms.len().max(1)).x_label_formatter(&formatter);
        if !text {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| perr(path)(e.to_string()))?;
        for (i, a) in arms.iter().enumerate() {
            for (k, regime) in ["frozen", "online"].iter().enumerate() {
                let Some(e) = cell(s, a, regime, "all_test", "norm_success").and_then(|c| c.iqm) else {
                    continue;
                };
                let x = i as f64 + if k == 0 { -0.12 } else { 0.12 };
                let col = colour(i);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, e.lo), (x, e.hi)],
                        col.stroke_width(2),
                    )))
                    .map_err(|err| perr(path)(err.to_string()))?;
                if k == 0 {
                    chart
                        .draw_series(std::iter::once(Circle::new((x, e.value), 5, col.filled())))
                        .map_err(|err| perr(path)(err.to_string()))?;
                } else {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x - 0.04, e.value - 0.015), (x + 0.04, e.value + 0.015)],
                            col.filled(),
                        )))
                        .map_err(|err| perr(path)(err.to_string()))?;
                }
            }
        }
        Ok(())
    })
}

fn plot_profiles(path: &Path, s: &Summary, text: bool) -> Result<(), EvalError> {
    draw(path, |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(12);
        if text {
            b.caption(
                "performance profiles: fraction of runs with normalised success > τ",
                ("sans-serif", 16),
            )
            .x_label_area_size(35)
            .y_label_area_size(45);
        }
        let (t0, t1) = (
            s.taus.first().copied().unwrap_or(0.0),
            s.taus.last().copied().unwrap_or(1.0),
        );
        let mut chart = b
            .build_cartesian_2d(t0..t1, 0.0..1.05)
            .map_err(|e| perr(path)(e.to_string()))?;
        let mut mesh = chart.configure_mesh();
        if !text {
            mesh.x_labels(0).y_labels(0);
        } else {
            mesh.x_desc("τ").y_desc("fraction of runs");
        }
        mesh.draw().map_err(|e| perr(path)(e.to_string()))?;
        for (i, (a, r, p)) in s.profiles.iter().enumerate() {
            let col = colour(i / 2);
            let style = if r == "frozen" {
                col.stroke_width(2)
            } else {
                col.stroke_width(1)
            };
            let pts: Vec<(f64, f64)> = s.taus.iter().copied().zip(p.iter().copied()).collect();
            let series = chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(|e| perr(path)(e.to_string()))?;
            if text {
                series
                    .label(format!("{a} ({r})"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2)));
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| perr(path)(e.to_string()))?;
        }
        Ok(())
    })
}
