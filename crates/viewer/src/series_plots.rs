//! The plot view's state plots: what a view emitted as 2D series, one
//! egui_plot per panel, x axes linked, with the playback cursor.
//!
//! Each plot's data area is at least [`plot::MIN_PLOT_HEIGHT`] high and the
//! plots scroll (the mouse wheel scrolls the panel; ctrl and the wheel zoom
//! a plot); each plot's title is a checkbox that hides or shows it, and the
//! shown plots share the height. A limit the view emitted as lines at
//! `+limit` and `-limit` (`"p limit"` and `"-p limit"`) is drawn as one
//! shaded band between them, in its quantity's colour, with one legend
//! entry; so a legend has one entry per series and one per limit, in one
//! row.

use crate::canvas3d::{LayerCache, Series};
use crate::plot::{self, LegendEntry, PALETTE, Swatch};
use eframe::egui;
use eframe::egui::accesskit::Role;
use egui_plot::{FilledArea, Line, Plot, VLine};
use quadplan_core::view::LIMIT_SUFFIX;
use std::collections::BTreeSet;

/// A limit on a plotted quantity as one band: the values it may take.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitBand {
    /// The quantity's series name (`"p"`).
    pub quantity: String,
    /// The band's lower edge (`-limit`, or 0 for an unsigned quantity).
    pub low: f64,
    /// The band's upper edge.
    pub high: f64,
    /// The times it spans, s.
    pub times: [f64; 2],
}

/// A panel's series split into the quantities and their limits' bands:
/// each series named `"q limit"` or `"-q limit"` goes into `q`'s band
/// (which reaches to 0 where only one side is limited).
pub fn split_limits<'a>(list: &[&'a Series]) -> (Vec<&'a Series>, Vec<LimitBand>) {
    let mut series = Vec::new();
    let mut bands: Vec<LimitBand> = Vec::new();
    for s in list {
        let (Some(name), Some(first), Some(last)) = (
            s.name.strip_suffix(LIMIT_SUFFIX),
            s.points.first(),
            s.points.last(),
        ) else {
            series.push(*s);
            continue;
        };
        let (quantity, negative) = match name.strip_prefix('-') {
            Some(q) => (q, true),
            None => (name, false),
        };
        let i = match bands.iter().position(|b| b.quantity == quantity) {
            Some(i) => i,
            None => {
                bands.push(LimitBand {
                    quantity: quantity.to_string(),
                    low: 0.0,
                    high: 0.0,
                    times: [first[0], last[0]],
                });
                bands.len() - 1
            }
        };
        let b = &mut bands[i];
        let v = first[1];
        if negative {
            b.low = b.low.min(v);
        } else {
            b.high = b.high.max(v);
        }
        b.times = [b.times[0].min(first[0]), b.times[1].max(last[0])];
    }
    (series, bands)
}

/// The legend of a panel: one entry per series, then one per band, a band
/// in the colour of the series it limits.
pub fn legend(series: &[&Series], bands: &[LimitBand]) -> Vec<LegendEntry> {
    let color = |i: usize| PALETTE[i % PALETTE.len()];
    let mut entries: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .map(|(i, s)| LegendEntry {
            name: s.name.clone(),
            color: color(i),
            swatch: Swatch::Line,
            hover: None,
        })
        .collect();
    for (k, b) in bands.iter().enumerate() {
        let i = series
            .iter()
            .position(|s| s.name == b.quantity)
            .unwrap_or(series.len() + k);
        entries.push(LegendEntry {
            name: format!("{}{LIMIT_SUFFIX}", b.quantity),
            color: color(i),
            swatch: Swatch::Band,
            hover: Some(format!(
                "{} allowed from {:.4} to {:.4} (the shaded band)",
                b.quantity, b.low, b.high
            )),
        });
    }
    entries
}

/// Where a frame drew one state plot, as [`SeriesPlots::drawn`] keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnPlot {
    /// The panel's title.
    pub panel: String,
    /// The plot's data area; `None` where the user hid the plot.
    pub rect: Option<egui::Rect>,
    /// The legend's entries and where each went.
    pub legend: Vec<(String, egui::Rect)>,
    /// The y axis's labelled ticks ([`plot::labelled_ticks`] of the bounds
    /// drawn).
    pub y_ticks: Vec<String>,
}

/// The state plots: which the user hid, and where the last frame drew
/// each.
#[derive(Clone, Debug, Default)]
pub struct SeriesPlots {
    /// Titles of the panels whose checkbox is unticked.
    pub hidden: BTreeSet<String>,
    /// Every panel of the last frame, in order.
    pub drawn: Vec<DrawnPlot>,
}

/// How high a plot's header (title and legend) is, about, points.
const HEADER_HEIGHT: f32 = 28.0;

/// What one plot needs beside its own series.
struct PlotContext {
    height: f32,
    link: egui::Id,
    cursor: Option<f64>,
}

impl SeriesPlots {
    /// Draws every panel of `cache` into the rest of `ui`. Returns a time
    /// the user clicked in a plot (to scrub there).
    pub fn ui(&mut self, ui: &mut egui::Ui, cache: &LayerCache) -> Option<f64> {
        self.drawn.clear();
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
        let shown = panels
            .iter()
            .filter(|(p, _)| !self.hidden.contains(*p))
            .count();
        let context = PlotContext {
            height: plot::plot_height(ui.available_height(), shown, HEADER_HEIGHT),
            link: ui.scope_id().with("plot-x"),
            cursor: cache.cursor(),
        };
        let mut clicked = None;
        egui::ScrollArea::vertical().show(ui, |ui| {
            for (panel, list) in &panels {
                let (drawn, click) = panel_ui(ui, panel, list, &mut self.hidden, &context);
                self.drawn.push(drawn);
                clicked = clicked.or(click);
            }
        });
        clicked
    }
}

/// One panel: its header (a checkbox titled `panel`, the legend) and,
/// unless hidden, its plot. Returns where it went and a time clicked.
fn panel_ui(
    ui: &mut egui::Ui,
    panel: &str,
    list: &[&Series],
    hidden: &mut BTreeSet<String>,
    context: &PlotContext,
) -> (DrawnPlot, Option<f64>) {
    let (series, bands) = split_limits(list);
    let mut shown = !hidden.contains(panel);
    let entries = legend(&series, &bands);
    // A hidden plot's header is its checkbox only.
    let header_legend: &[LegendEntry] = if shown { &entries } else { &[] };
    ui.add_space(4.0);
    let rects = plot::header_ui(
        ui,
        |ui| {
            ui.checkbox(&mut shown, egui::RichText::new(panel).strong())
                .on_hover_text("Show or hide this plot");
        },
        header_legend,
    );
    let mut drawn = DrawnPlot {
        panel: panel.to_string(),
        rect: None,
        legend: entries.iter().map(|e| e.name.clone()).zip(rects).collect(),
        y_ticks: Vec::new(),
    };
    if !shown {
        hidden.insert(panel.to_string());
        return (drawn, None);
    }
    hidden.remove(panel);
    let response = plot::linear_axes(Plot::new(("plot", panel)), "t (s)")
        .height(context.height)
        .link_axis(context.link, [true, false])
        .link_cursor(context.link, [true, false])
        .allow_scroll(false)
        .y_axis_min_width(36.0)
        .show(ui, |plot_ui| {
            let (lines, limits) = entries.split_at(series.len());
            for (b, e) in bands.iter().zip(limits) {
                plot_ui.add(
                    FilledArea::new(&e.name, &b.times, &[b.low; 2], &[b.high; 2])
                        .fill_color(plot::band_fill(e.color))
                        .stroke(plot::band_edge(e.color)),
                );
            }
            for (s, e) in series.iter().zip(lines) {
                plot_ui.line(Line::new(s.name.clone(), s.points.clone()).color(e.color));
            }
            if let Some(t) = context.cursor {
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
    response
        .response
        .widget_info(|| egui::WidgetInfo::labeled(Role::Figure, true, format!("{panel} plot")));
    let frame = *response.transform.frame();
    let bounds = response.transform.bounds();
    drawn.rect = Some(frame);
    drawn.y_ticks = plot::labelled_ticks(bounds.min()[1], bounds.max()[1], frame.height().into());
    (drawn, response.inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(name: &str, points: &[[f64; 2]]) -> Series {
        Series {
            panel: "body rate (rad/s)".into(),
            name: name.into(),
            points: points.to_vec(),
        }
    }

    #[test]
    fn a_limit_and_its_negative_make_one_band_with_one_legend_entry() {
        let p = series("p", &[[0.0, 0.1], [2.0, 0.3]]);
        let r = series("r", &[[0.0, 0.0], [2.0, 0.1]]);
        let plus = series("p limit", &[[0.0, 3.0], [2.0, 3.0]]);
        let minus = series("-p limit", &[[0.0, -3.0], [2.0, -3.0]]);
        let tilt = series("tilt limit", &[[0.0, 0.5], [2.0, 0.5]]);
        let (lines, bands) = split_limits(&[&p, &plus, &minus, &r, &tilt]);
        assert_eq!(lines, vec![&p, &r]);
        assert_eq!(
            bands,
            vec![
                LimitBand {
                    quantity: "p".into(),
                    low: -3.0,
                    high: 3.0,
                    times: [0.0, 2.0],
                },
                LimitBand {
                    quantity: "tilt".into(),
                    low: 0.0,
                    high: 0.5,
                    times: [0.0, 2.0],
                },
            ]
        );
        let entries = legend(&lines, &bands);
        let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["p", "r", "p limit", "tilt limit"]);
        assert_eq!(entries[2].color, entries[0].color, "p's band in p's colour");
        assert_eq!(entries[2].swatch, Swatch::Band);
        assert_eq!(
            entries[3].color, PALETTE[3],
            "no series: a colour of its own"
        );
    }
}
