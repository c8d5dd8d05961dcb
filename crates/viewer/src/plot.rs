//! The plot canvas: what a view emitted as 2D series, one egui_plot per
//! panel, x axes linked, with the playback cursor.

use crate::canvas3d::{LayerCache, Series};
use eframe::egui;
use egui_plot::{Legend, Line, Plot, VLine};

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
    let height = (ui.available_height() / panels.len() as f32 - 12.0).max(60.0);
    let link = ui.scope_id().with("plot-x");
    let mut clicked = None;
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (panel, list) in &panels {
            ui.add_space(4.0);
            ui.label(egui::RichText::new(*panel).strong());
            let response = Plot::new(("plot", *panel))
                .height(height - 18.0)
                .legend(Legend::default())
                .link_axis(link, [true, false])
                .link_cursor(link, [true, false])
                .x_axis_label("t (s)")
                .show(ui, |plot_ui| {
                    for s in list {
                        plot_ui.line(Line::new(s.name.clone(), s.points.clone()));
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
