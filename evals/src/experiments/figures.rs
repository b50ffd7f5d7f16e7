//! PNG figures for experiments, drawn with plotters like [`crate::plots`] (and without text
//! where no font is found, [`crate::plots::fonts_available`]): lines with confidence bands,
//! scatter plots with fitted curves, histograms, and a heat map over the arena.

use std::path::Path;

use plotters::prelude::*;
use xmmm_sim::Layout;

use crate::error::EvalError;
use crate::plots::{draw_png, drive_colour as colour, fonts_available, perr};

/// A series of a line or scatter plot.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// The points (x, y).
    pub points: Vec<(f64, f64)>,
    /// A band (x, low, high) drawn under the line, e.g. a 95% CI.
    pub band: Vec<(f64, f64, f64)>,
    /// Draw as markers only (a scatter) rather than a line with markers.
    pub markers_only: bool,
    /// Draw as a line only (a fitted curve).
    pub line_only: bool,
}

fn range(values: impl Iterator<Item = f64>, pad_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if pad_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if hi - lo < 1e-12 {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Axes of a chart: labels and whether x and y are logarithmic.
#[derive(Clone, Debug, Default)]
pub struct Axes {
    /// Caption.
    pub title: String,
    /// x label.
    pub x: String,
    /// y label.
    pub y: String,
    /// Include zero in the y range.
    pub y_zero: bool,
}

/// Lines (with optional bands), scatters and fitted curves on one pair of axes.
pub fn lines(path: &Path, axes: &Axes, series: &[Series]) -> Result<(), EvalError> {
    let text = fonts_available();
    let xs = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0).chain(s.band.iter().map(|b| b.0)));
    let (x0, x1) = range(xs, false);
    let ys = series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|p| p.1)
            .chain(s.band.iter().flat_map(|b| [b.1, b.2]))
    });
    let (y0, y1) = range(ys, axes.y_zero);
    draw_png(path, (900, 560), |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(12);
        if text {
            b.caption(&axes.title, ("sans-serif", 18))
                .x_label_area_size(38)
                .y_label_area_size(60);
        }
        let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(perr(path))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc(&axes.x).y_desc(&axes.y);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(perr(path))?;
        for (i, s) in series.iter().enumerate() {
            let c = colour(i);
            if !s.band.is_empty() {
                let mut poly: Vec<(f64, f64)> = s.band.iter().map(|b| (b.0, b.1)).collect();
                poly.extend(s.band.iter().rev().map(|b| (b.0, b.2)));
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))
                    .map_err(perr(path))?;
            }
            let anno = if s.markers_only {
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.mix(0.7).filled())))
                    .map_err(perr(path))?
            } else if s.line_only {
                chart
                    .draw_series(LineSeries::new(s.points.clone(), c.stroke_width(2)))
                    .map_err(perr(path))?
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.clone(), c.stroke_width(2)))
                    .map_err(perr(path))?;
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(perr(path))?
            };
            if text && !s.name.is_empty() {
                anno.label(s.name.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 14, y + 4)], c.filled()));
            }
        }
        if text && series.iter().any(|s| !s.name.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(perr(path))?;
        }
        Ok(())
    })
}

/// Histograms of several groups over shared bins of width `bin`.
pub fn histogram(path: &Path, axes: &Axes, groups: &[(String, Vec<f64>)], bin: f64) -> Result<(), EvalError> {
    let all: Vec<f64> = groups.iter().flat_map(|g| g.1.iter().copied()).collect();
    let (lo, hi) = range(all.iter().copied(), false);
    let bin = bin.max(1e-9);
    let start = (lo / bin).floor() * bin;
    let bins = (((hi - start) / bin).ceil() as usize).max(1);
    let counts: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| {
            let mut c = vec![0.0; bins];
            for v in &g.1 {
                let k = (((v - start) / bin).floor() as usize).min(bins - 1);
                c[k] += 1.0;
            }
            c
        })
        .collect();
    let series: Vec<Series> = groups
        .iter()
        .zip(&counts)
        .map(|(g, c)| Series {
            name: g.0.clone(),
            points: c
                .iter()
                .enumerate()
                .flat_map(|(k, &n)| {
                    let x = start + k as f64 * bin;
                    [(x, n), (x + bin, n)]
                })
                .collect(),
            line_only: true,
            ..Default::default()
        })
        .collect();
    lines(
        path,
        &Axes {
            y_zero: true,
            ..axes.clone()
        },
        &series,
    )
}

/// A heat map over the arena: `cells[row][col]` (row 0 at the bottom) spans the arena's
/// bounding box; `None` cells are left blank. Objects of the layout are outlined, and the
/// values are coloured from blue (low) to red (high).
pub fn arena_heatmap(path: &Path, title: &str, layout: &Layout, cells: &[Vec<Option<f64>>]) -> Result<(), EvalError> {
    let text = fonts_available();
    let (hx, hy) = match (layout.arena.radius, layout.arena.size) {
        (Some(r), _) => (f64::from(r), f64::from(r)),
        (None, Some([w, h])) => (f64::from(w) / 2.0, f64::from(h) / 2.0),
        _ => (1.0, 1.0),
    };
    let vals: Vec<f64> = cells.iter().flatten().flatten().copied().collect();
    let (vmin, vmax) = range(vals.iter().copied(), false);
    let rows = cells.len().max(1);
    let cols = cells.first().map_or(1, Vec::len).max(1);
    draw_png(path, (760, 720), |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(12);
        if text {
            b.caption(title, ("sans-serif", 17))
                .x_label_area_size(30)
                .y_label_area_size(40);
        }
        let mut chart = b.build_cartesian_2d(-hx..hx, -hy..hy).map_err(perr(path))?;
        if text {
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc("y (m)")
                .draw()
                .map_err(perr(path))?;
        }
        let (dx, dy) = (2.0 * hx / cols as f64, 2.0 * hy / rows as f64);
        for (r, row) in cells.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                let Some(v) = v else { continue };
                let t = ((v - vmin) / (vmax - vmin)).clamp(0.0, 1.0);
                let col = RGBColor(
                    (40.0 + 215.0 * t) as u8,
                    (60.0 + 80.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
                    (255.0 * (1.0 - t)) as u8,
                );
                let x = -hx + c as f64 * dx;
                let y = -hy + r as f64 * dy;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, y), (x + dx, y + dy)],
                        col.filled(),
                    )))
                    .map_err(perr(path))?;
            }
        }
        if let Some(rad) = layout.arena.radius {
            let pts: Vec<(f64, f64)> = (0..=128)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 128.0;
                    (f64::from(rad) * a.cos(), f64::from(rad) * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(pts, BLACK.stroke_width(2))))
                .map_err(perr(path))?;
        }
        for o in &layout.objects {
            let mut pts: Vec<(f64, f64)> = if let Some(r) = o.radius {
                (0..48)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / 48.0;
                        (
                            f64::from(o.x) + f64::from(r) * a.cos(),
                            f64::from(o.y) + f64::from(r) * a.sin(),
                        )
                    })
                    .collect()
            } else {
                o.corners().iter().map(|&(x, y)| (f64::from(x), f64::from(y))).collect()
            };
            pts.push(pts[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(pts, BLACK.stroke_width(2))))
                .map_err(perr(path))?;
            if text {
                chart
                    .draw_series(std::iter::once(Text::new(
                        o.name.clone(),
                        (f64::from(o.x), f64::from(o.y)),
                        ("sans-serif", 11),
                    )))
                    .map_err(perr(path))?;
            }
        }
        if text {
            root.draw(&Text::new(
                format!("colour: blue {vmin:.3} → red {vmax:.3}"),
                (20, 700),
                ("sans-serif", 13),
            ))
            .map_err(perr(path))?;
        }
        Ok(())
    })
}

/// The PNG files directly under `dir`, sorted.
pub fn list_pngs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".png") && !n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Mean and 95% CI per x of per-seed series (each `Vec` indexed by x = 1, 2, …), as a
/// [`Series`] with its band.
pub fn mean_band(name: &str, per_seed: &[Vec<f64>], bootstrap: &crate::stats::Bootstrap) -> Series {
    let len = per_seed.iter().map(Vec::len).max().unwrap_or(0);
    let mut s = Series {
        name: name.to_string(),
        ..Default::default()
    };
    for k in 0..len {
        let col: Vec<f64> = per_seed.iter().filter_map(|v| v.get(k).copied()).collect();
        let small = crate::stats::Bootstrap {
            reps: bootstrap.reps.min(2000),
            ..*bootstrap
        };
        if let Some(ci) = small.ci(&col, crate::stats::mean) {
            let x = k as f64 + 1.0;
            s.points.push((x, ci.estimate));
            s.band.push((x, ci.low, ci.high));
        }
    }
    s
}
