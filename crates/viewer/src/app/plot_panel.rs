//! The plot view: the selected view's series (state and actuators against
//! time; a click seeks the clock), the run's convergence, or its best exact
//! flight over time. [`PlotPanel`] owns which is shown.

use super::shared::Shared;
use crate::canvas3d::LayerCache;
use crate::series_plots::SeriesPlots;
use eframe::egui;

/// Label of the plot view's convergence tab.
pub const CONVERGENCE: &str = "Convergence";
/// Label of the plot view's state-and-actuators tab.
pub const STATE_PLOTS: &str = "State and actuators";
/// Label of the plot view's best-flight tab.
pub const BEST_FLIGHT: &str = "Best flight";

/// What the plot view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotTab {
    /// The view's series: state variables and actuators against time.
    State,
    /// The run's convergence against the SQP iteration.
    Convergence,
    /// The run's best exact flight against its time (improvement).
    BestFlight,
}

/// The plot view's tab.
pub(crate) struct PlotPanel {
    /// The tab shown.
    pub tab: PlotTab,
    /// The state plots: which are hidden, where each was drawn.
    pub series: SeriesPlots,
}

impl PlotPanel {
    /// On the state plots.
    pub fn new() -> Self {
        Self {
            tab: PlotTab::State,
            series: SeriesPlots::default(),
        }
    }

    /// Draws the tabs and the plots of `cache`'s series or of the run.
    pub fn ui(&mut self, ui: &mut egui::Ui, cache: &LayerCache, shared: &mut Shared) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tab, PlotTab::State, STATE_PLOTS);
            ui.selectable_value(&mut self.tab, PlotTab::Convergence, CONVERGENCE);
            ui.selectable_value(&mut self.tab, PlotTab::BestFlight, BEST_FLIGHT);
        });
        match self.tab {
            PlotTab::State => {
                if let Some(t) = self.series.ui(ui, cache) {
                    let d = shared.shown.duration_secs();
                    shared.shown.playback.seek(t, d);
                }
            }
            PlotTab::Convergence => {
                let rounds = crate::plot::convergence(&shared.run.steps);
                crate::plot::convergence_ui(ui, &rounds);
            }
            PlotTab::BestFlight => {
                let points = crate::plot::best_flight(&shared.run.steps);
                crate::plot::best_flight_ui(ui, &points);
            }
        }
    }
}
