//! The bench's plots (PNG and SVG, with plotters): time to solution per
//! planner and problem (a strip plot), and success rate against time.

use crate::results::RunResult;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid; if registering failed, text would be missing, not wrong.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The plots' colours, one per planner (in turn).
pub(crate) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The distinct values of `key` over `results`, in the order they first
/// appear.
fn first_seen<K: PartialEq>(results: &[RunResult], key: impl Fn(&RunResult) -> K) -> Vec<K> {
    let mut out: Vec<K> = Vec::new();
    for r in results {
        let k = key(r);
        if !out.contains(&k) {
            out.push(k);
        }
    }
    out
}

/// `name`, with the simulator in brackets when it is not the default.
pub(crate) fn with_simulator(name: &str, simulator: &str) -> String {
    if simulator == "rk45" {
        name.to_string()
    } else {
        format!("{name} ({simulator})")
    }
}

fn time_range(results: &[RunResult]) -> (f64, f64) {
    let times: Vec<f64> = results
        .iter()
        .filter_map(|r| r.solved_secs)
        .chain(results.iter().map(|r| r.wall_secs))
        .filter(|t| *t > 0.0)
        .collect();
    let lo = times
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(1e-2);
    let hi = times.iter().copied().fold(0.0, f64::max).max(1.0);
    (lo / 2.0, hi * 2.0)
}

/// The problems and simulators, in the order they first appear: one column
/// each in the strip plot.
fn columns(results: &[RunResult]) -> Vec<(String, String)> {
    first_seen(results, |r| (r.problem.clone(), r.simulator.clone()))
}

fn strip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    results: &[RunResult],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    root.fill(&WHITE).map_err(err)?;
    let cols = columns(results);
    let names = first_seen(results, |r| r.planner.clone());
    let (lo, hi) = time_range(results);
    let labels: Vec<String> = cols.iter().map(|(pr, s)| with_simulator(pr, s)).collect();
    let mut chart = ChartBuilder::on(root)
        .caption(
            "time to a plan within tolerance (x: failed run, at its wall time)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(cols.len() as f64 - 0.5), (lo..hi).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(cols.len().max(1))
        .disable_x_mesh()
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_label_style(("sans-serif", 14))
        .y_desc("seconds")
        .draw()
        .map_err(err)?;
    let slots = names.len().max(1) as f64;
    for (pi, name) in names.iter().enumerate() {
        let color = PALETTE[pi % PALETTE.len()];
        let mut points = Vec::new();
        let mut failures = Vec::new();
        for (ci, (problem, sim)) in cols.iter().enumerate() {
            let rows: Vec<&RunResult> = results
                .iter()
                .filter(|r| &r.planner == name && &r.problem == problem && &r.simulator == sim)
                .collect();
            let n = rows.len().max(1) as f64;
            // Each planner gets a slot of the column; its runs spread across the slot.
            let left = ci as f64 - 0.4 + 0.8 * pi as f64 / slots;
            for (k, r) in rows.iter().enumerate() {
                let x = left + 0.8 / slots * (k as f64 + 0.5) / n;
                match (r.success, r.solved_secs) {
                    (true, Some(t)) => points.push((x, t)),
                    _ => failures.push((x, r.wall_secs.clamp(lo, hi))),
                }
            }
        }
        chart
            .draw_series(
                points
                    .into_iter()
                    .map(|p| Circle::new(p, 4, color.filled())),
            )
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
        chart
            .draw_series(
                failures
                    .into_iter()
                    .map(|p| Cross::new(p, 5, color.stroke_width(2))),
            )
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

fn success_curve<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    results: &[RunResult],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (lo, hi) = time_range(results);
    let mut chart = ChartBuilder::on(root)
        .caption(
            "share of runs solved within a time budget (all problems)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((lo..hi).log_scale(), 0f64..1.02)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time budget, s")
        .y_desc("success rate")
        .draw()
        .map_err(err)?;
    // One curve per planner and simulator (the simulator named when it is
    // not the default).
    let curves = first_seen(results, |r| (r.planner.clone(), r.simulator.clone()));
    for (i, (planner, sim)) in curves.iter().enumerate() {
        let name = with_simulator(planner, sim);
        let rows: Vec<&RunResult> = results
            .iter()
            .filter(|r| &r.planner == planner && &r.simulator == sim)
            .collect();
        let mut times: Vec<f64> = rows
            .iter()
            .filter(|r| r.success)
            .filter_map(|r| r.solved_secs)
            .collect();
        times.sort_by(f64::total_cmp);
        let n = rows.len().max(1) as f64;
        let mut pts = vec![(lo, 0.0)];
        for (k, t) in times.iter().enumerate() {
            pts.push((t.max(lo), k as f64 / n));
            pts.push((t.max(lo), (k + 1) as f64 / n));
        }
        pts.push((hi, times.len() as f64 / n));
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Writes `time_to_solution.{png,svg}` and `success_vs_time.{png,svg}`.
pub fn write_plots(dir: &Path, results: &[RunResult]) -> Result<()> {
    register_font();
    // Wide enough for a column label per problem.
    let size = (1000.max(90 * columns(results).len() as u32 + 120), 700);
    let ctx = |name: &str, e: String| anyhow!("drawing {}: {e}", dir.join(name).display());
    let p = dir.join("time_to_solution.png");
    strip(&BitMapBackend::new(&p, size).into_drawing_area(), results)
        .map_err(|e| ctx("time_to_solution.png", e))?;
    let p = dir.join("time_to_solution.svg");
    strip(&SVGBackend::new(&p, size).into_drawing_area(), results)
        .map_err(|e| ctx("time_to_solution.svg", e))?;
    let p = dir.join("success_vs_time.png");
    success_curve(&BitMapBackend::new(&p, size).into_drawing_area(), results)
        .map_err(|e| ctx("success_vs_time.png", e))?;
    let p = dir.join("success_vs_time.svg");
    success_curve(&SVGBackend::new(&p, size).into_drawing_area(), results)
        .map_err(|e| ctx("success_vs_time.svg", e))?;
    Ok(())
}
