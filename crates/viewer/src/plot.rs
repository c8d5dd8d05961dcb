//! The plot canvas: what a view emitted as 2D series, one egui_plot per
//! panel, x axes linked, with the playback cursor; and the convergence
//! plots of a run's SQP iterations.
//!
//! Every axis gets labelled ticks on a 1–2–5 grid at least
//! [`MIN_TICK_SPACING`] points apart (egui_plot's default power-of-ten
//! grid left a short plot with only its `0` labelled), labelled by
//! [`tick_label`] so no two ticks read the same, and legends sit in a row
//! above each plot, off the data.

use crate::canvas3d::{LayerCache, Series};
use eframe::egui;
use egui_plot::{GridInput, GridMark, Line, Plot, PlotPoints, Points, VLine};
use quadplan_core::{StepEvent, StepKind};

/// Smallest distance between labelled ticks, points (egui_plot fades y
/// labels in from 20 to 30 points apart).
pub const MIN_TICK_SPACING: f64 = 32.0;

/// Colours of a panel's series, in order.
pub const PALETTE: [egui::Color32; 6] = [
    egui::Color32::from_rgb(230, 80, 70),
    egui::Color32::from_rgb(80, 180, 90),
    egui::Color32::from_rgb(80, 140, 240),
    egui::Color32::from_rgb(230, 170, 40),
    egui::Color32::from_rgb(180, 100, 220),
    egui::Color32::from_rgb(60, 200, 200),
];

/// The smallest of 1, 2 and 5 times a power of ten that is at least `x`.
pub fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// Grid marks on a 1–2–5 grid whose finest labelled step is at least
/// [`MIN_TICK_SPACING`] points; `integer` keeps steps whole (log axes).
pub fn marks(input: GridInput, integer: bool) -> Vec<GridMark> {
    // base_step_size is the value of egui_plot's minimum grid spacing (8 points).
    let per_point = input.base_step_size / 8.0;
    let mut step = nice_step(per_point * MIN_TICK_SPACING);
    if integer {
        step = step.max(1.0).round();
    }
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo || (hi - lo) / step > 1000.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi {
        // `+ 0.0` turns -0 into 0 (no "-0" tick).
        let value = k * step + 0.0;
        // Every fifth (or tenth) a thicker line.
        let major = if (k as i64).rem_euclid(5) == 0 {
            step * 5.0
        } else {
            step
        };
        out.push(GridMark {
            value,
            step_size: major,
        });
        k += 1.0;
    }
    out
}

/// The label of a linear axis's tick: its value with the fewest decimals
/// that write it exactly (to a millionth of the mark's step), so distinct
/// ticks never share a label. egui_plot's default gives every tick the
/// decimals of its step rounded (one for a step of 0.05), which labelled
/// 0.05, 0.10 and 0.15 "0.1", "0.1", "0.1" on the Convergence tab's
/// minimum-clearance axis.
pub fn tick_label(mark: GridMark) -> String {
    let v = mark.value;
    if !v.is_finite() {
        return String::new();
    }
    let tolerance = 1e-6 * mark.step_size.abs();
    let decimals = (0..=15)
        .find(|&d| {
            let p = 10f64.powi(d);
            ((v * p).round() / p - v).abs() <= tolerance
        })
        .unwrap_or(15);
    format!("{v:.*}", decimals as usize)
}

fn legend_row(ui: &mut egui::Ui, names: &[(&str, egui::Color32)]) {
    ui.horizontal_wrapped(|ui| {
        for (name, color) in names {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(14.0, 3.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 0.0, *color);
            ui.label(egui::RichText::new(*name).small());
            ui.add_space(6.0);
        }
    });
}

/// Draws every panel of `cache` into the rest of `ui`. Returns a time the
/// user clicked in a plot (to scrub there).
pub fn plots_ui(ui: &mut egui::Ui, cache: &LayerCache) -> Option<f64> {
    let mut panels: Vec<(&str, Vec<&Series>)> = Vec::new();
    for s in cache.series() {
        match panels.iter_mut().find(|(p, _)| *p == s.panel) {
            Some((_, list)) => list.push(s),
            None => panels.push((&s.panel, vec![s])),
        }
    }
    if panels
        .iter()
        .all(|(_, list)| list.iter().all(|s| s.points.is_empty()))
    {
        ui.centered_and_justified(|ui| {
            ui.label("No plan to plot yet: press Start, or Play a step with a plan.");
        });
        return None;
    }
    let cursor = cache.cursor();
    let height = (ui.available_height() / panels.len() as f32 - 14.0).max(80.0);
    let link = ui.scope_id().with("plot-x");
    let mut clicked = None;
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (panel, list) in &panels {
            ui.add_space(4.0);
            ui.horizontal(|ui| {
                ui.label(egui::RichText::new(*panel).strong());
                ui.add_space(12.0);
                let names: Vec<(&str, egui::Color32)> = list
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (s.name.as_str(), PALETTE[i % PALETTE.len()]))
                    .collect();
                legend_row(ui, &names);
            });
            let response = linear_axes(Plot::new(("plot", *panel)), "t (s)")
                .height(height - 22.0)
                .link_axis(link, [true, false])
                .link_cursor(link, [true, false])
                .y_axis_min_width(36.0)
                .show(ui, |plot_ui| {
                    for (i, s) in list.iter().enumerate() {
                        plot_ui.line(
                            Line::new(s.name.clone(), s.points.clone())
                                .color(PALETTE[i % PALETTE.len()]),
                        );
                    }
                    if let Some(t) = cursor {
                        plot_ui.vline(
                            VLine::new("now", t)
                                .color(egui::Color32::from_rgb(250, 200, 60))
                                .width(1.5),
                        );
                    }
                    if plot_ui.response().clicked() {
                        plot_ui.pointer_coordinate().map(|p| p.x)
                    } else {
                        None
                    }
                });
            clicked = clicked.or(response.inner);
        }
    });
    clicked
}

/// One local search's iterations: `(iteration, largest gap, min clearance,
/// plan duration)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConvergenceRound {
    /// Which local search of the run (from 1).
    pub round: usize,
    /// Its iterates.
    pub points: Vec<ConvergencePoint>,
}

/// One SQP iterate's figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergencePoint {
    /// SQP iterations done (0: the candidate).
    pub iteration: usize,
    /// Largest gap, max norm over the 12 variables.
    pub largest_gap: f64,
    /// Smallest clearance at the sample points, m.
    pub min_clearance: f64,
    /// Plan duration, s.
    pub duration: f64,
}

/// The convergence of every local search in `steps`: their `sqp_iteration`
/// events, a new round where the numbering starts again.
pub fn convergence(steps: &[StepEvent]) -> Vec<ConvergenceRound> {
    let mut rounds: Vec<ConvergenceRound> = Vec::new();
    let mut previous_kind = None;
    for e in steps {
        if e.kind == StepKind::SqpIteration {
            let iteration = e.iterations.unwrap_or(0);
            let new_round = previous_kind != Some(StepKind::SqpIteration)
                || rounds
                    .last()
                    .and_then(|r| r.points.last())
                    .is_none_or(|p| iteration <= p.iteration);
            if new_round {
                rounds.push(ConvergenceRound {
                    round: rounds.len() + 1,
                    points: Vec::new(),
                });
            }
            if let Some(r) = rounds.last_mut() {
                r.points.push(ConvergencePoint {
                    iteration,
                    largest_gap: e.violations.as_ref().map_or(f64::NAN, |v| v.max()),
                    min_clearance: e.min_clearance_m.unwrap_or(f64::NAN),
                    duration: e.plan_duration_secs.unwrap_or(f64::NAN),
                });
            }
        }
        previous_kind = Some(e.kind);
    }
    rounds
}

/// Titles of the three convergence plots.
pub const CONVERGENCE_PANELS: [&str; 3] = [
    "largest gap (log scale)",
    "min clearance (m)",
    "plan duration (s)",
];

/// The convergence plots of `rounds` against the SQP iteration, filling
/// the rest of `ui`.
pub fn convergence_ui(ui: &mut egui::Ui, rounds: &[ConvergenceRound]) {
    if rounds.iter().all(|r| r.points.is_empty()) {
        ui.centered_and_justified(|ui| {
            ui.label(
                "No SQP iterations in this run: global-local and rrt+sqp report one step per iteration.",
            );
        });
        return;
    }
    let height = (ui.available_height() / 3.0 - 14.0).max(80.0);
    let link = ui.scope_id().with("convergence-x");
    let names: Vec<String> = rounds
        .iter()
        .map(|r| format!("local search {}", r.round))
        .collect();
    for (k, panel) in CONVERGENCE_PANELS.iter().enumerate() {
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            ui.label(egui::RichText::new(*panel).strong());
            ui.add_space(12.0);
            let legend: Vec<(&str, egui::Color32)> = names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.as_str(), PALETTE[i % PALETTE.len()]))
                .collect();
            legend_row(ui, &legend);
        });
        let log = k == 0;
        let mut plot = Plot::new(("convergence", k))
            .height(height - 22.0)
            .link_axis(link, [true, false])
            .x_grid_spacer(|i| marks(i, true))
            .y_grid_spacer(move |i| marks(i, log))
            .x_axis_formatter(|m, _| tick_label(m))
            .y_axis_formatter(|m, _| tick_label(m))
            .y_axis_min_width(40.0)
            .x_axis_label("SQP iteration");
        if log {
            plot = plot.y_axis_formatter(|m, _| {
                if (m.value - m.value.round()).abs() < 1e-9 {
                    format!("1e{}", m.value.round() as i64)
                } else {
                    String::new()
                }
            });
        }
        plot.show(ui, |plot_ui| {
            for (i, r) in rounds.iter().enumerate() {
                let pts: Vec<[f64; 2]> = r
                    .points
                    .iter()
                    .map(|p| {
                        let y = match k {
                            0 => p.largest_gap.max(1e-300).log10(),
                            1 => p.min_clearance,
                            _ => p.duration,
                        };
                        [p.iteration as f64, y]
                    })
                    .filter(|p| p[1].is_finite())
                    .collect();
                let color = PALETTE[i % PALETTE.len()];
                plot_ui.line(Line::new(names[i].clone(), pts.clone()).color(color));
                plot_ui.points(
                    Points::new(names[i].clone(), PlotPoints::from(pts))
                        .color(color)
                        .radius(2.5),
                );
            }
        });
    }
}

/// `plot` with linear axes: grid lines at round values, ticks labelled
/// without repeats ([`marks`], [`tick_label`]), the x axis named `x_label`.
fn linear_axes<'a>(plot: Plot<'a>, x_label: &str) -> Plot<'a> {
    plot.x_grid_spacer(|i| marks(i, false))
        .y_grid_spacer(|i| marks(i, false))
        .x_axis_formatter(|m, _| tick_label(m))
        .y_axis_formatter(|m, _| tick_label(m))
        .x_axis_label(x_label)
}

/// The best exact plan's flight over the run, `[elapsed s, flight s]`: at
/// the first plan within tolerance and at each `improved` step (an
/// optimizing run: global-local with `improve`).
pub fn best_flight(steps: &[StepEvent]) -> Vec<[f64; 2]> {
    quadplan_core::event::best_exact_flight(steps)
        .into_iter()
        .map(|(t, d)| [t, d])
        .collect()
}

/// Title of the best-flight plot.
pub const BEST_FLIGHT_PANEL: &str = "best exact flight (s) against the run's time (s)";

/// The best exact flight against the run's time, as a staircase, filling
/// the rest of `ui`; a hint where the run has no exact plan yet.
pub fn best_flight_ui(ui: &mut egui::Ui, points: &[[f64; 2]]) {
    if points.is_empty() {
        ui.centered_and_justified(|ui| {
            ui.label(
                "No exact plan in this run yet. With global-local's improve parameter (its gear) the run keeps shortening its flight, and each shorter plan is a point here.",
            );
        });
        return;
    }
    ui.add_space(4.0);
    ui.label(egui::RichText::new(BEST_FLIGHT_PANEL).strong());
    let mut stairs: Vec<[f64; 2]> = Vec::with_capacity(2 * points.len());
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            stairs.push([p[0], points[i - 1][1]]);
        }
        stairs.push(*p);
    }
    linear_axes(Plot::new("best-flight"), "run time (s)")
        .height((ui.available_height() - 8.0).max(80.0))
        .y_axis_min_width(40.0)
        .show(ui, |plot_ui| {
            plot_ui.line(Line::new("best flight", stairs).color(PALETTE[0]));
            plot_ui.points(
                Points::new("best flight", PlotPoints::from(points.to_vec()))
                    .color(PALETTE[0])
                    .radius(3.0),
            );
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_flight_is_the_first_exact_plan_then_each_improvement() {
        let mut iterate = StepEvent::note(StepKind::SqpIteration, 0.1, "");
        iterate.within_tolerance = true;
        iterate.plan_duration_secs = Some(9.0);
        let mut first = StepEvent::note(StepKind::LocalSearch, 0.2, "");
        first.within_tolerance = true;
        first.plan_duration_secs = Some(3.0);
        let mut later = StepEvent::note(StepKind::LocalSearch, 0.3, "");
        later.within_tolerance = true;
        later.plan_duration_secs = Some(3.5);
        let mut improved = StepEvent::note(StepKind::Improved, 0.4, "");
        improved.within_tolerance = true;
        improved.plan_duration_secs = Some(2.5);
        let steps = [iterate, first, later, improved];
        assert_eq!(best_flight(&steps), vec![[0.2, 3.0], [0.4, 2.5]]);
        assert!(
            best_flight(&steps[..1]).is_empty(),
            "an iterate is not a plan"
        );
    }

    #[test]
    fn nice_steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(2.0), 2.0);
        assert_eq!(nice_step(3.1), 5.0);
        assert_eq!(nice_step(0.031), 0.05);
        assert_eq!(nice_step(60.0), 100.0);
    }

    #[test]
    fn a_six_metre_axis_in_a_short_plot_gets_several_labelled_ticks() {
        // 0..6 m over 100 points: 0.06 m a point, egui_plot's base step is 8 points.
        let m = marks(
            GridInput {
                bounds: (-0.1, 6.1),
                base_step_size: 0.062 * 8.0,
            },
            false,
        );
        let values: Vec<f64> = m.iter().map(|g| g.value).collect();
        assert_eq!(values, vec![0.0, 2.0, 4.0, 6.0]);
        let log = marks(
            GridInput {
                bounds: (-7.5, 0.5),
                base_step_size: 0.01 * 8.0,
            },
            true,
        );
        assert!(log.iter().all(|g| g.value.fract() == 0.0) && log.len() == 8);
    }

    /// The labels of the marks of `bounds` drawn at `points_per_unit`.
    fn labels(bounds: (f64, f64), points_per_unit: f64) -> Vec<String> {
        let input = GridInput {
            bounds,
            base_step_size: 8.0 / points_per_unit,
        };
        marks(input, false).into_iter().map(tick_label).collect()
    }

    #[test]
    fn ticks_of_a_fine_grid_get_enough_decimals_to_differ() {
        // The Convergence tab's minimum-clearance axis: a 0.05 step, which
        // egui_plot's default wrote with one decimal ("0.1" three times).
        let clearance = labels((0.03, 0.21), 700.0);
        assert_eq!(clearance, ["0.05", "0.1", "0.15", "0.2"]);
        assert_eq!(labels((-0.1, 6.1), 1.0 / 0.062), ["0", "2", "4", "6"]);
        // Every scale from 1e-7 to 1e7, with offsets: no label repeats.
        for exp in -7..=7 {
            for (offset, ppu) in [(0.0, 1.0), (0.37, 3.0), (-12.3, 0.4), (1e3, 11.0)] {
                let scale = 10f64.powi(exp);
                let lo = (offset - 1.0) * scale;
                let ls = labels((lo, lo + 10.0 * scale), ppu * 32.0 / scale);
                let mut unique = ls.clone();
                unique.sort();
                unique.dedup();
                assert!(
                    ls.len() >= 2 && unique.len() == ls.len(),
                    "{exp} {offset}: {ls:?}"
                );
            }
        }
    }

    #[test]
    fn iterations_split_into_rounds_where_the_numbering_restarts() {
        let it = |k: usize, gap: f64| {
            let mut e = StepEvent::note(StepKind::SqpIteration, 0.0, "");
            e.iterations = Some(k);
            e.violations = Some(quadplan_core::Violations {
                start: gap,
                joints: vec![],
                goal: 0.0,
            });
            e.min_clearance_m = Some(0.1);
            e.plan_duration_secs = Some(3.0);
            e
        };
        let steps = vec![
            StepEvent::note(StepKind::Generation, 0.0, ""),
            it(0, 1.0),
            it(1, 0.1),
            StepEvent::note(StepKind::LocalSearch, 0.0, ""),
            StepEvent::note(StepKind::AddSegments, 0.0, ""),
            it(0, 2.0),
            it(1, 1e-3),
            it(2, 1e-8),
        ];
        let rounds = convergence(&steps);
        assert_eq!(rounds.len(), 2);
        assert_eq!(rounds[0].points.len(), 2);
        assert_eq!(rounds[1].round, 2);
        assert_eq!(rounds[1].points[2].largest_gap, 1e-8);
    }
}
