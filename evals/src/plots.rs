//! PNG plots of a run, drawn with plotters' bitmap backend:
//!
//! - `path.png`: the robot's path over the arena, coloured by Prime Drive, with the arena
//!   wall and every object (solids filled, floor zones lighter);
//! - `drives.png`: every D_i over time, with satiation events marked in the drive's colour;
//! - `trials.png`: time-to-reward and tutor time per trial of the trial drive.
//!
//! Text (captions, axis labels, legends) needs a font; plotters' `ttf` feature finds one
//! through fontconfig. Where no font is found ([`fonts_available`] is false), the same
//! plots are drawn without text rather than failing.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontDesc, FontFamily, FontStyle};
use xmmm_sim::{Colour, Layout};

use crate::error::EvalError;
use crate::metrics::{Metrics, Trial};

/// File name of the path plot.
pub const PATH_PNG: &str = "path.png";
/// File name of the drives plot.
pub const DRIVES_PNG: &str = "drives.png";
/// File name of the trials plot.
pub const TRIALS_PNG: &str = "trials.png";

/// Whether plotters can render text on this machine.
pub fn fonts_available() -> bool {
    FontDesc::new(FontFamily::SansSerif, 12.0, FontStyle::Normal)
        .box_size("Ag")
        .is_ok()
}

fn rgb(c: Colour) -> RGBColor {
    match c {
        Colour::Red => RGBColor(220, 40, 40),
        Colour::Green => RGBColor(40, 170, 60),
        Colour::Blue => RGBColor(40, 80, 220),
        Colour::Yellow => RGBColor(230, 200, 30),
        Colour::Black => RGBColor(20, 20, 20),
        Colour::White => RGBColor(235, 235, 235),
        Colour::Brown => RGBColor(140, 90, 40),
        Colour::Grey => RGBColor(150, 150, 150),
        Colour::Orange => RGBColor(250, 150, 40),
        Colour::Cyan => RGBColor(40, 200, 220),
    }
}

/// The `i`-th colour of plotters' 99-colour palette (one per drive or series).
pub(crate) fn drive_colour(i: usize) -> RGBColor {
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// A plotting error naming the file.
pub(crate) fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> EvalError + '_ {
    move |e| EvalError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Draw to a temporary file and rename into place.
pub(crate) fn draw_png(
    path: &Path,
    size: (u32, u32),
    f: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), EvalError>,
) -> Result<(), EvalError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp: PathBuf = path.with_file_name(format!(".{name}.tmp.png"));
    let result = (|| {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(perr(path))?;
        f(&root)?;
        root.present().map_err(perr(path))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
        return result;
    }
    std::fs::rename(&tmp, path).map_err(|source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The robot's path over the arena, coloured by Prime Drive.
pub fn plot_path(path: &Path, layout: &Layout, metrics: &Metrics, text: bool) -> Result<(), EvalError> {
    let (hx, hy) = match (layout.arena.radius, layout.arena.size) {
        (Some(r), _) => (r, r),
        (None, Some([w, h])) => (w / 2.0, h / 2.0),
        _ => (1.0, 1.0),
    };
    let (hx, hy) = (f64::from(hx) * 1.05, f64::from(hy) * 1.05);
    let px = 800u32;
    let py = ((px as f64) * hy / hx) as u32;
    let legend_w = if text { 180 } else { 0 };
    draw_png(path, (px + legend_w, py.max(200)), |root| {
        let (plot, legend) = root.split_horizontally(px);
        let mut b = ChartBuilder::on(&plot);
        b.margin(10);
        if text {
            b.caption(
                format!("path over {} (colour: prime drive)", layout.name),
                ("sans-serif", 18),
            );
        }
        let mut chart = b.build_cartesian_2d(-hx..hx, -hy..hy).map_err(perr(path))?;
        // Arena wall.
        match (layout.arena.radius, layout.arena.size) {
            (Some(r), _) => {
                let pts: Vec<(f64, f64)> = (0..=128)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / 128.0;
                        (f64::from(r) * a.cos(), f64::from(r) * a.sin())
                    })
                    .collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(pts, BLACK.stroke_width(2))))
                    .map_err(perr(path))?;
            }
            (None, Some([w, h])) => {
                let (x, y) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
                let pts = vec![(-x, -y), (x, -y), (x, y), (-x, y), (-x, -y)];
                chart
                    .draw_series(std::iter::once(PathElement::new(pts, BLACK.stroke_width(2))))
                    .map_err(perr(path))?;
            }
            _ => {}
        }
        // Objects: zones first (underneath), then solids.
        for zones in [true, false] {
            for o in layout.objects.iter().filter(|o| o.kind.is_zone() == zones) {
                let c = rgb(o.colour);
                let style = if zones { c.mix(0.35).filled() } else { c.filled() };
                if let Some(r) = o.radius {
                    let pts: Vec<(f64, f64)> = (0..48)
                        .map(|i| {
                            let a = std::f64::consts::TAU * i as f64 / 48.0;
                            (f64::from(o.x + r * a.cos() as f32), f64::from(o.y + r * a.sin() as f32))
                        })
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(pts, style)))
                        .map_err(perr(path))?;
                } else {
                    let pts: Vec<(f64, f64)> = o.corners().iter().map(|&(x, y)| (f64::from(x), f64::from(y))).collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(pts, style)))
                        .map_err(perr(path))?;
                }
                if !zones {
                    let outline: Vec<(f64, f64)> = if let Some(r) = o.radius {
                        (0..=48)
                            .map(|i| {
                                let a = std::f64::consts::TAU * i as f64 / 48.0;
                                (f64::from(o.x + r * a.cos() as f32), f64::from(o.y + r * a.sin() as f32))
                            })
                            .collect()
                    } else {
                        let mut v: Vec<(f64, f64)> =
                            o.corners().iter().map(|&(x, y)| (f64::from(x), f64::from(y))).collect();
                        v.push(v[0]);
                        v
                    };
                    chart
                        .draw_series(std::iter::once(PathElement::new(outline, BLACK.stroke_width(1))))
                        .map_err(perr(path))?;
                }
            }
        }
        // The path, one segment per kept cycle, in its prime drive's colour.
        let s = &metrics.samples;
        chart
            .draw_series(s.windows(2).map(|w| {
                let (a, b) = (&w[0], &w[1]);
                PathElement::new(
                    vec![
                        (f64::from(a.pose.x), f64::from(a.pose.y)),
                        (f64::from(b.pose.x), f64::from(b.pose.y)),
                    ],
                    drive_colour(b.prime_drive).mix(0.6).stroke_width(1),
                )
            }))
            .map_err(perr(path))?;
        if let Some(first) = s.first() {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (f64::from(first.pose.x), f64::from(first.pose.y)),
                    5,
                    BLACK.filled(),
                )))
                .map_err(perr(path))?;
        }
        if text {
            // Legend: the drives that were ever prime.
            let mut used: Vec<usize> = s.iter().map(|x| x.prime_drive).collect();
            used.sort_unstable();
            used.dedup();
            for (row, &i) in used.iter().enumerate() {
                let y = 40 + 22 * row as i32;
                legend
                    .draw(&Rectangle::new([(5, y), (25, y + 12)], drive_colour(i).filled()))
                    .map_err(perr(path))?;
                let name = metrics.drive_names().get(i).cloned().unwrap_or_default();
                legend
                    .draw(&Text::new(name, (32, y - 1), ("sans-serif", 14)))
                    .map_err(perr(path))?;
            }
        }
        Ok(())
    })
}

/// Every D_i over time, with satiation events marked.
pub fn plot_drives(path: &Path, metrics: &Metrics, text: bool) -> Result<(), EvalError> {
    let s = &metrics.samples;
    let t_max = s.last().map_or(1.0, |x| x.time_s).max(1.0) / 60.0;
    let n = metrics.drive_names().len();
    draw_png(path, (1200, 600), |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(10);
        if text {
            b.caption("drives D_i over time (markers: satiation events)", ("sans-serif", 18))
                .x_label_area_size(35)
                .y_label_area_size(45);
        }
        let mut chart = b
            .build_cartesian_2d(0.0..t_max, -1.05f64..1.15f64)
            .map_err(perr(path))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("simulated minutes").y_desc("D_i");
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(perr(path))?;
        for i in 0..n {
            let series = chart
                .draw_series(LineSeries::new(
                    s.iter()
                        .map(|x| (x.time_s / 60.0, f64::from(x.d.get(i).copied().unwrap_or(0.0)))),
                    drive_colour(i).stroke_width(1),
                ))
                .map_err(perr(path))?;
            if text {
                let name = metrics.drive_names()[i].clone();
                series
                    .label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], drive_colour(i).stroke_width(2)));
            }
        }
        chart
            .draw_series(metrics.events.iter().map(|&(t, i)| {
                let y = 1.02 + 0.1 * (i as f64 / n.max(1) as f64);
                TriangleMarker::new((t / 60.0, y), 4, drive_colour(i).filled())
            }))
            .map_err(perr(path))?;
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(perr(path))?;
        }
        Ok(())
    })
}

/// Time-to-reward and tutor time per trial.
pub fn plot_trials(path: &Path, trials: &[Trial], drive: &str, text: bool) -> Result<(), EvalError> {
    let y_max = trials.iter().map(|t| t.seconds).fold(1.0, f64::max) * 1.1;
    let x_max = (trials.len().max(1)) as f64 + 0.5;
    draw_png(path, (900, 500), |root| {
        let mut b = ChartBuilder::on(root);
        b.margin(10);
        if text {
            b.caption(
                format!("{drive} trials: time-to-reward and tutor time"),
                ("sans-serif", 18),
            )
            .x_label_area_size(35)
            .y_label_area_size(50);
        }
        let mut chart = b.build_cartesian_2d(0.5..x_max, 0.0..y_max).map_err(perr(path))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("trial").y_desc("simulated seconds");
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(perr(path))?;
        let cycle_s = |t: &Trial| {
            if t.cycles > 0 { t.seconds / t.cycles as f64 } else { 0.0 }
        };
        let ttr: Vec<(f64, f64)> = trials
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64 + 1.0, t.seconds))
            .collect();
        let tutor: Vec<(f64, f64)> = trials
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64 + 1.0, t.tutor_cycles as f64 * cycle_s(t)))
            .collect();
        for (data, colour, name) in [(ttr, BLUE, "time-to-reward"), (tutor, RED, "tutor time")] {
            chart
                .draw_series(LineSeries::new(data.clone(), colour.stroke_width(2)))
                .map_err(perr(path))?;
            let pts = chart
                .draw_series(data.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(perr(path))?;
            if text {
                pts.label(name)
                    .legend(move |(x, y)| Circle::new((x + 7, y), 4, colour.filled()));
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(perr(path))?;
        }
        Ok(())
    })
}
