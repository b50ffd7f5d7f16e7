//! Benchmark outputs: CSV and JSON tables, and log-log PNG line plots (plotters).

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;
use serde_json::Value;

use crate::error::EvalError;

fn werr(path: &Path) -> impl Fn(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Write `value` as pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), EvalError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| EvalError::Protocol(e.to_string()))?;
    std::fs::write(path, text).map_err(werr(path))
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Null => out.push((prefix.to_string(), String::new())),
        Value::String(s) => out.push((prefix.to_string(), s.replace(',', ";"))),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// The rows as CSV lines (header first): nested fields become `parent.child` columns.
pub fn csv_lines<T: Serialize>(rows: &[T]) -> Vec<String> {
    let mut lines = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let v = serde_json::to_value(r).unwrap_or(Value::Null);
        let mut cells = Vec::new();
        flatten("", &v, &mut cells);
        if i == 0 {
            lines.push(cells.iter().map(|c| c.0.clone()).collect::<Vec<_>>().join(","));
        }
        lines.push(cells.iter().map(|c| c.1.clone()).collect::<Vec<_>>().join(","));
    }
    lines
}

/// Write the rows as CSV.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), EvalError> {
    let mut text = csv_lines(rows).join("\n");
    text.push('\n');
    std::fs::write(path, text).map_err(werr(path))
}

/// One line of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y), both > 0.
    pub points: Vec<(f64, f64)>,
    /// Dashed (peers, references).
    pub dashed: bool,
}

/// A plot with log axes (x log too when `log_x`).
#[derive(Debug, Clone)]
pub struct LogPlot<'a> {
    /// Caption.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Lines.
    pub series: Vec<Series>,
    /// Horizontal reference lines (label, y).
    pub hlines: Vec<(String, f64)>,
    /// Marked points (label, x, y).
    pub marks: Vec<(String, f64, f64)>,
    /// Whether x is logarithmic.
    pub log_x: bool,
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    (lo / 1.5, hi * 1.5)
}

/// Draw `plot` to `path` (PNG, 900 × 600); without text where `text` is false (no font).
pub fn draw(path: &Path, plot: &LogPlot<'_>, text: bool) -> Result<(), EvalError> {
    let perr = |e: &dyn std::fmt::Display| EvalError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let xs = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(plot.marks.iter().map(|m| m.1));
    let ys = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(plot.marks.iter().map(|m| m.2))
        .chain(plot.hlines.iter().map(|h| h.1));
    let (x0, x1) = range(xs);
    let (y0, y1) = range(ys);
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(45).y_label_area_size(70);
    if text {
        b.caption(plot.title, ("sans-serif", 20));
    }
    let colour = |i: usize| Palette99::pick(i).to_rgba();
    macro_rules! body {
        ($chart:ident) => {{
            if text {
                $chart
                    .configure_mesh()
                    .x_desc(plot.x_label)
                    .y_desc(plot.y_label)
                    .draw()
                    .map_err(|e| perr(&e))?;
            } else {
                $chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .disable_y_mesh()
                    .x_labels(0)
                    .y_labels(0)
                    .draw()
                    .map_err(|e| perr(&e))?;
            }
            for (i, s) in plot.series.iter().enumerate() {
                let c = colour(i);
                let style = c.stroke_width(2);
                let pts = s.points.clone();
                let line = if s.dashed {
                    $chart.draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
                } else {
                    $chart.draw_series(LineSeries::new(pts.clone(), style))
                }
                .map_err(|e| perr(&e))?;
                if text {
                    line.label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                }
                $chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| perr(&e))?;
            }
            for (i, (label, y)) in plot.hlines.iter().enumerate() {
                let c = if i == 0 { RED } else { MAGENTA };
                let l = $chart
                    .draw_series(DashedLineSeries::new(
                        vec![(x0, *y), (x1, *y)],
                        10,
                        6,
                        c.stroke_width(2),
                    ))
                    .map_err(|e| perr(&e))?;
                if text {
                    l.label(label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                }
            }
            for (label, x, y) in &plot.marks {
                let l = $chart
                    .draw_series(std::iter::once(TriangleMarker::new((*x, *y), 9, BLACK.filled())))
                    .map_err(|e| perr(&e))?;
                if text {
                    l.label(label.clone())
                        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
                }
            }
            if text {
                $chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| perr(&e))?;
            }
        }};
    }
    if plot.log_x {
        let mut chart = b
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| perr(&e))?;
        body!(chart);
    } else {
        let mut chart = b
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(|e| perr(&e))?;
        body!(chart);
    }
    root.present().map_err(|e| perr(&e))?;
    Ok(())
}

/// A number in a markdown table: three significant figures, or "—".
pub fn fmt(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(x) if !x.is_finite() => "—".into(),
        Some(0.0) => "0".into(),
        Some(x) if x.abs() >= 1e5 => format!("{x:.2e}"),
        Some(x) if x.abs() >= 100.0 => format!("{x:.0}"),
        Some(x) if x.abs() >= 1.0 => format!("{x:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string(),
        Some(x) => format!("{x:.3}"),
    }
}
