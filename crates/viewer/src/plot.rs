//! What every plot of the app shares: axes labelled on a 1–2–5 grid, the
//! palette, legends and heights; and the convergence and best-flight plots
//! of a run. The state plots are [`crate::series_plots`].
//!
//! Every axis gets labelled ticks on a 1–2–5 grid at least
//! [`MIN_TICK_SPACING`] points apart (egui_plot's default power-of-ten
//! grid left a short plot with only its `0` labelled), three of them where
//! a finer step still leaves [`MIN_FALLBACK_SPACING`] points between
//! labels, labelled by [`tick_label`] so no two ticks read the same.
//! Legends sit in one row (never wrapped) above each plot, off the data,
//! and a plot's data area is at least [`MIN_PLOT_HEIGHT`] high.

use eframe::egui;
use egui_plot::{GridInput, GridMark, Line, Plot, PlotPoints, Points};
use quadplan_core::{StepEvent, StepKind};

/// Smallest distance between labelled ticks, points (egui_plot fades y
/// labels in from 20 to 30 points apart).
pub const MIN_TICK_SPACING: f64 = 32.0;

/// Smallest distance between labelled ticks where the
/// [`MIN_TICK_SPACING`] grid would label fewer than three, points.
pub const MIN_FALLBACK_SPACING: f64 = 24.0;

/// egui_plot draws no tick label closer than this to the next, points
/// (its y axis's `label_spacing` starts there).
pub const LABEL_HIDDEN_BELOW: f64 = 20.0;

/// egui_plot's least grid spacing, points: its `GridInput::base_step_size`
/// is the value of this many points.
const GRID_SPACING_MIN: f64 = 8.0;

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

/// The next smaller step of the 1–2–5 ladder below `step` (one of them).
fn finer_step(step: f64) -> f64 {
    let p = 10f64.powf(step.log10().floor());
    match (step / p).round() as i64 {
        1 => 0.5 * p,
        2 => p,
        _ => 2.0 * p,
    }
}

/// Grid marks on a 1–2–5 grid whose finest labelled step is at least
/// [`MIN_TICK_SPACING`] points, or finer (down to [`MIN_FALLBACK_SPACING`])
/// where that would mark fewer than three values; `integer` keeps steps
/// whole (log axes).
pub fn marks(input: GridInput, integer: bool) -> Vec<GridMark> {
    let per_point = input.base_step_size / GRID_SPACING_MIN;
    let (lo, hi) = input.bounds;
    let mut step = nice_step(per_point * MIN_TICK_SPACING);
    let count = |s: f64| (hi / s).floor() - (lo / s).ceil() + 1.0;
    for _ in 0..3 {
        if count(step) >= 3.0 || finer_step(step) / per_point < MIN_FALLBACK_SPACING {
            break;
        }
        step = finer_step(step);
    }
    if integer {
        step = step.max(1.0).round();
    }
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

/// The least height of a plot's data area, points.
pub const MIN_PLOT_HEIGHT: f32 = 120.0;

/// What a plot's x axis takes below its data area (tick labels and the
/// axis's name), points, with a little to spare.
const X_AXIS_ROOM: f32 = 40.0;

/// The height (x axis included) of each of `n` plots sharing `available`
/// points, each under a header `header` points high: their share, but a
/// data area of at least [`MIN_PLOT_HEIGHT`] (more plots than fit scroll).
pub fn plot_height(available: f32, n: usize, header: f32) -> f32 {
    (available / n.max(1) as f32 - header).max(MIN_PLOT_HEIGHT + X_AXIS_ROOM)
}

/// How a legend entry's swatch shows its item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Swatch {
    /// A line: a series.
    Line,
    /// A shaded band edged top and bottom: a limit's allowed band.
    Band,
}

/// One entry of a plot's legend.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    /// What it reads.
    pub name: String,
    /// Its item's colour.
    pub color: egui::Color32,
    /// Line or band.
    pub swatch: Swatch,
    /// Shown on hover (a limit's values), if anything.
    pub hover: Option<String>,
}

/// The fill of a band in `color` (a limit's allowed band): faint enough
/// that several overlapping bands still show the lines over them.
pub fn band_fill(color: egui::Color32) -> egui::Color32 {
    color.gamma_multiply(0.08)
}

/// The edges of a band in `color`.
pub fn band_edge(color: egui::Color32) -> egui::Stroke {
    egui::Stroke::new(1.0, color.gamma_multiply(0.75))
}

const SWATCH: egui::Vec2 = egui::vec2(16.0, 10.0);
/// Between a swatch and its text.
const SWATCH_GAP: f32 = 4.0;

fn entry_galley(ui: &egui::Ui, name: &str) -> std::sync::Arc<egui::Galley> {
    let font = egui::TextStyle::Small.resolve(ui.style());
    ui.painter()
        .layout_no_wrap(name.to_string(), font, ui.visuals().text_color())
}

/// The width `legend` takes in one row.
pub fn legend_width(ui: &egui::Ui, legend: &[LegendEntry]) -> f32 {
    let gaps = ui.spacing().item_spacing.x * legend.len().saturating_sub(1) as f32;
    legend
        .iter()
        .map(|e| SWATCH.x + SWATCH_GAP + entry_galley(ui, &e.name).size().x)
        .sum::<f32>()
        + gaps
}

/// Draws `legend` as one row (never wrapped) in the horizontal `ui`;
/// returns where each entry went. Each entry is one widget labelled by
/// its name (for screen readers and UI tests).
fn legend_row(ui: &mut egui::Ui, legend: &[LegendEntry]) -> Vec<egui::Rect> {
    let mut rects = Vec::with_capacity(legend.len());
    for e in legend {
        let galley = entry_galley(ui, &e.name);
        let size = egui::vec2(
            SWATCH.x + SWATCH_GAP + galley.size().x,
            galley.size().y.max(SWATCH.y),
        );
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::hover());
        let swatch = egui::Rect::from_center_size(
            egui::pos2(rect.left() + SWATCH.x / 2.0, rect.center().y),
            match e.swatch {
                Swatch::Line => egui::vec2(SWATCH.x, 3.0),
                Swatch::Band => SWATCH,
            },
        );
        let painter = ui.painter();
        match e.swatch {
            Swatch::Line => {
                painter.rect_filled(swatch, 0.0, e.color);
            }
            Swatch::Band => {
                painter.rect_filled(swatch, 0.0, band_fill(e.color));
                let edge = band_edge(e.color);
                painter.hline(swatch.x_range(), swatch.top(), edge);
                painter.hline(swatch.x_range(), swatch.bottom(), edge);
            }
        }
        let text_pos = egui::pos2(
            swatch.right() + SWATCH_GAP,
            rect.center().y - galley.size().y / 2.0,
        );
        painter.galley(text_pos, galley, ui.visuals().text_color());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, &e.name));
        if let Some(hover) = &e.hover {
            response.on_hover_text(hover);
        }
        rects.push(rect);
    }
    rects
}

/// A plot's header: `title` (drawn by the closure), then `legend` in one
/// row, beside the title where it fits, else on a row of its own below.
/// Returns where each legend entry went.
pub fn header_ui(
    ui: &mut egui::Ui,
    title: impl FnOnce(&mut egui::Ui),
    legend: &[LegendEntry],
) -> Vec<egui::Rect> {
    let width = legend_width(ui, legend);
    let mut rects = Vec::new();
    ui.horizontal(|ui| {
        title(ui);
        ui.add_space(12.0);
        if width <= ui.available_width() {
            rects = legend_row(ui, legend);
        }
    });
    if rects.is_empty() && !legend.is_empty() {
        ui.horizontal(|ui| {
            ui.add_space(24.0);
            rects = legend_row(ui, legend);
        });
    }
    rects
}

/// The tick labels egui_plot writes on a linear axis from `lo` to `hi`
/// drawn over `points`: the [`marks`] of that axis that are more than
/// [`LABEL_HIDDEN_BELOW`] points apart, each as [`tick_label`] writes it.
pub fn labelled_ticks(lo: f64, hi: f64, points: f64) -> Vec<String> {
    if !(hi > lo && points > 0.0) {
        return Vec::new();
    }
    let per_point = (hi - lo) / points;
    let input = GridInput {
        bounds: (lo, hi),
        base_step_size: per_point * GRID_SPACING_MIN,
    };
    marks(input, false)
        .into_iter()
        .filter(|m| m.step_size / per_point > LABEL_HIDDEN_BELOW)
        .map(tick_label)
        .collect()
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
    let height = plot_height(ui.available_height(), CONVERGENCE_PANELS.len(), 24.0);
    let link = ui.scope_id().with("convergence-x");
    let legend: Vec<LegendEntry> = rounds
        .iter()
        .enumerate()
        .map(|(i, r)| LegendEntry {
            name: format!("local search {}", r.round),
            color: PALETTE[i % PALETTE.len()],
            swatch: Swatch::Line,
            hover: None,
        })
        .collect();
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (k, panel) in CONVERGENCE_PANELS.iter().enumerate() {
            ui.add_space(4.0);
            header_ui(
                ui,
                |ui| {
                    ui.label(egui::RichText::new(*panel).strong());
                },
                &legend,
            );
            let log = k == 0;
            let mut plot = Plot::new(("convergence", k))
                .height(height)
                .link_axis(link, [true, false])
                .allow_scroll(false)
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
                for (r, entry) in rounds.iter().zip(&legend) {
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
                    let name = entry.name.clone();
                    plot_ui.line(Line::new(name.clone(), pts.clone()).color(entry.color));
                    plot_ui.points(
                        Points::new(name, PlotPoints::from(pts))
                            .color(entry.color)
                            .radius(2.5),
                    );
                }
            });
        }
    });
}

/// `plot` with linear axes: grid lines at round values, ticks labelled
/// without repeats ([`marks`], [`tick_label`]), the x axis named `x_label`.
pub fn linear_axes<'a>(plot: Plot<'a>, x_label: &str) -> Plot<'a> {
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
        .height((ui.available_height() - 8.0).max(MIN_PLOT_HEIGHT + X_AXIS_ROOM))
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
    fn a_plot_120_points_high_labels_three_ticks_or_more() {
        // The recovery plan's plots as drawn before: a 0..1 position and a
        // -3.08..0.78 rad attitude (with egui_plot's margins) labelled
        // "0", "1" and "0" alone in 42 points; at 126 points the attitude's
        // 2 rad grid (two ticks) gives way to a 1 rad one.
        assert_eq!(labelled_ticks(-0.05, 1.05, 126.0), ["0", "0.5", "1"]);
        assert_eq!(labelled_ticks(-3.27, 0.97, 126.0), ["-3", "-2", "-1", "0"]);
        assert_eq!(labelled_ticks(-0.005, 0.114, 126.0), ["0", "0.05", "0.1"]);
        for span in [0.3, 1.0, 2.2, 4.3, 7.7, 13.0, 23.0] {
            let t = labelled_ticks(-span / 2.0, span / 2.0, f64::from(MIN_PLOT_HEIGHT));
            assert!(t.len() >= 3, "{span}: {t:?}");
        }
        // Where the plot is too short for three labels 24 points apart,
        // fewer (as before) rather than labels egui_plot would hide.
        assert_eq!(labelled_ticks(-0.05, 1.05, 42.0), ["0", "1"]);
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
