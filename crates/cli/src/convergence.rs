//! The bench's convergence plots: for the median run of each problem, the
//! largest gap (log scale), the minimum clearance and the plan duration
//! against the SQP iteration, one curve per local search of the run
//! (`DIR/convergence_PROBLEM.{png,svg}`).

use crate::plot::PALETTE;
use crate::results::RunResult;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use quadplan_core::{StepEvent, StepKind};
use std::path::Path;

/// One SQP iterate of a run: `(local search from 1, iteration, largest gap,
/// min clearance m, plan duration s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iterate {
    /// Which local search of the run (from 1).
    pub round: usize,
    /// SQP iterations done (0: the candidate).
    pub iteration: usize,
    /// Largest gap, max norm over the 12 variables.
    pub largest_gap: f64,
    /// Smallest clearance at the sample points, m.
    pub min_clearance: f64,
    /// Plan duration, s.
    pub duration: f64,
}

/// The `sqp_iteration` events of a run, a new round where the numbering
/// starts again or another step came between.
pub fn iterates(events: &[StepEvent]) -> Vec<Iterate> {
    let mut out: Vec<Iterate> = Vec::new();
    let mut round = 0;
    let mut previous = None;
    for e in events {
        if e.kind == StepKind::SqpIteration {
            let iteration = e.iterations.unwrap_or(0);
            let continues = previous == Some(StepKind::SqpIteration)
                && out.last().is_some_and(|p| iteration > p.iteration);
            if !continues {
                round += 1;
            }
            out.push(Iterate {
                round,
                iteration,
                largest_gap: e.violations.as_ref().map_or(f64::NAN, |v| v.max()),
                min_clearance: e.min_clearance_m.unwrap_or(f64::NAN),
                duration: e.plan_duration_secs.unwrap_or(f64::NAN),
            });
        }
        previous = Some(e.kind);
    }
    out
}

/// For each problem, the run whose iterates are plotted: of the first
/// planner and simulator (in bench order) with SQP iterations on it, the
/// run of median wall time. Returns `(problem, index into results, runs
/// it is the median of)`.
pub fn median_runs(
    results: &[RunResult],
    iterates: &[Vec<Iterate>],
) -> Vec<(String, usize, usize)> {
    let mut problems: Vec<&str> = Vec::new();
    for r in results {
        if !problems.contains(&r.problem.as_str()) {
            problems.push(&r.problem);
        }
    }
    let mut out = Vec::new();
    for p in problems {
        let Some(first) =
            (0..results.len()).find(|&i| results[i].problem == p && !iterates[i].is_empty())
        else {
            continue;
        };
        let (planner, sim) = (&results[first].planner, &results[first].simulator);
        let mut runs: Vec<usize> = (0..results.len())
            .filter(|&i| {
                results[i].problem == p
                    && &results[i].planner == planner
                    && &results[i].simulator == sim
                    && !iterates[i].is_empty()
            })
            .collect();
        runs.sort_by(|&a, &b| results[a].wall_secs.total_cmp(&results[b].wall_secs));
        out.push((p.to_string(), runs[(runs.len() - 1) / 2], runs.len()));
    }
    out
}

/// A file name part from a problem name: letters, digits, `-` and `_`.
fn file_part(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The colour of local-search round `round` (from 1): the first five of
/// the bench plots' palette, in turn.
fn color(round: usize) -> RGBColor {
    let colors = &PALETTE[..5];
    colors[(round - 1) % colors.len()]
}

/// `(iteration, f)` of round `round`'s iterates, where `f` is finite.
fn series(its: &[Iterate], round: usize, f: fn(&Iterate) -> f64) -> Vec<(f64, f64)> {
    its.iter()
        .filter(|p| p.round == round)
        .map(|p| (p.iteration as f64, f(p)))
        .filter(|(_, y)| y.is_finite())
        .collect()
}

/// The finite values of `f` over `its`.
fn finite(its: &[Iterate], f: fn(&Iterate) -> f64) -> Vec<f64> {
    its.iter().map(f).filter(|v| v.is_finite()).collect()
}

/// `[lo, hi]` of `v` widened by `pad` of its span (`[0, 1]` when empty).
fn range(v: &[f64], pad: f64) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() && hi.is_finite() {
        let d = (hi - lo).max(1e-3) * pad;
        (lo - d, hi + d)
    } else {
        (0.0, 1.0)
    }
}

/// The x range of every panel, `0..last`, and the rounds drawn, `1..=rounds`.
struct Axes {
    last: f64,
    rounds: usize,
}

/// Three panels over the SQP iterations, one line per local-search round:
/// the largest gap (log scale), the minimum clearance, the plan duration.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    its: &[Iterate],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let panels = root.split_evenly((3, 1));
    let axes = Axes {
        last: its.iter().map(|p| p.iteration).max().unwrap_or(1).max(1) as f64,
        rounds: its.iter().map(|p| p.round).max().unwrap_or(0),
    };
    draw_gaps(&panels[0], its, &axes)?;
    for (k, (desc, f)) in [
        (
            "min clearance, m",
            (|p: &Iterate| p.min_clearance) as fn(&Iterate) -> f64,
        ),
        ("plan duration, s", |p: &Iterate| p.duration),
    ]
    .into_iter()
    .enumerate()
    {
        draw_linear(&panels[k + 1], its, &axes, desc, f, k == 1)?;
    }
    root.present().map_err(err)
}

/// The largest gap per iteration on a log scale, with the rounds' legend.
fn draw_gaps<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    its: &[Iterate],
    axes: &Axes,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let gaps: Vec<f64> = finite(its, |p| p.largest_gap)
        .into_iter()
        .filter(|g| *g > 0.0)
        .collect();
    let glo = gaps
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(1e-16);
    let ghi = gaps.iter().copied().fold(0.0, f64::max).max(glo * 10.0);
    let mut chart = ChartBuilder::on(panel)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..axes.last, (glo / 3.0..ghi * 3.0).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .y_desc("largest gap")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(err)?;
    for r in 1..=axes.rounds {
        let pts: Vec<(f64, f64)> = series(its, r, |p| p.largest_gap)
            .into_iter()
            .filter(|(_, y)| *y > 0.0)
            .collect();
        let c = color(r);
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(err)?
            .label(format!("local search {r}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}

/// `f` per iteration on a linear scale labelled `desc`; the `bottom`
/// panel carries the x label.
fn draw_linear<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    its: &[Iterate],
    axes: &Axes,
    desc: &str,
    f: fn(&Iterate) -> f64,
    bottom: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let (lo, hi) = range(&finite(its, f), 0.1);
    let mut chart = ChartBuilder::on(panel)
        .margin(10)
        .x_label_area_size(if bottom { 40 } else { 30 })
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..axes.last, lo..hi)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(desc).x_label_formatter(&|v| format!("{v:.0}"));
    if bottom {
        mesh.x_desc("SQP iteration");
    }
    mesh.draw().map_err(err)?;
    for r in 1..=axes.rounds {
        let pts = series(its, r, f);
        let c = color(r);
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map_err(err)?;
    }
    Ok(())
}

/// Writes `convergence_PROBLEM.{png,svg}` for the median run of each
/// problem that has SQP iterations; returns the files written.
pub fn write_convergence_plots(
    dir: &Path,
    results: &[RunResult],
    iterates: &[Vec<Iterate>],
) -> Result<Vec<String>> {
    crate::plot::register_font();
    let mut written = Vec::new();
    for (problem, i, of) in median_runs(results, iterates) {
        let r = &results[i];
        let title = format!(
            "{problem}: {} ({}), seed {}: median wall time of {of} runs, {:.3} s",
            r.planner, r.simulator, r.seed, r.wall_secs
        );
        let stem = format!("convergence_{}", file_part(&problem));
        let size = (900, 900);
        let ctx = |name: &str, e: String| anyhow!("drawing {}: {e}", dir.join(name).display());
        let png = format!("{stem}.png");
        draw(
            &BitMapBackend::new(&dir.join(&png), size).into_drawing_area(),
            &title,
            &iterates[i],
        )
        .map_err(|e| ctx(&png, e))?;
        let svg = format!("{stem}.svg");
        draw(
            &SVGBackend::new(&dir.join(&svg), size).into_drawing_area(),
            &title,
            &iterates[i],
        )
        .map_err(|e| ctx(&svg, e))?;
        written.push(png);
        written.push(svg);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn it(k: usize) -> StepEvent {
        let mut e = StepEvent::note(StepKind::SqpIteration, 0.0, "");
        e.iterations = Some(k);
        e
    }

    #[test]
    fn iterates_split_into_local_searches() {
        let events = vec![
            StepEvent::note(StepKind::Generation, 0.0, ""),
            it(0),
            it(1),
            it(2),
            StepEvent::note(StepKind::LocalSearch, 0.0, ""),
            it(0),
            it(1),
        ];
        let its = iterates(&events);
        let rounds: Vec<usize> = its.iter().map(|p| p.round).collect();
        assert_eq!(rounds, vec![1, 1, 1, 2, 2]);
    }
}
