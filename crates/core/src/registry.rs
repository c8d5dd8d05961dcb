//! The registry of modules by name, so front ends choose them by name.
//!
//! Core cannot know its siblings; `quadplan_builtin::builtin_registry()`
//! (crate `quadplan-builtin`) fills one with every built-in simulator and planner, and core's views.

use crate::params::{ParamDescriptor, ParamError, ParamValues};
use crate::planner::Planner;
use crate::simulator::Simulator;
use crate::view::{PlotView, Scene3dView, View};
use std::sync::Arc;

/// Name, description and parameters of a module.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleInfo {
    /// Registry name.
    pub name: String,
    /// A paragraph for the "?" button.
    pub description: String,
    /// Its parameters.
    pub parameters: Vec<ParamDescriptor>,
}

/// Builds a simulator from validated parameter values.
pub type SimulatorFactory = Arc<dyn Fn(&ParamValues) -> Box<dyn Simulator> + Send + Sync>;

struct SimulatorEntry {
    info: ModuleInfo,
    factory: SimulatorFactory,
}

/// Every module available, by name.
#[derive(Default)]
pub struct Registry {
    simulators: Vec<SimulatorEntry>,
    planners: Vec<Arc<dyn Planner>>,
    views: Vec<Arc<dyn View>>,
}

impl Registry {
    /// A registry holding core's views only.
    pub fn with_core_views() -> Self {
        let mut r = Self::default();
        r.add_view(Arc::new(Scene3dView));
        r.add_view(Arc::new(PlotView));
        r
    }

    /// Adds a simulator kind.
    pub fn add_simulator(&mut self, info: ModuleInfo, factory: SimulatorFactory) {
        self.simulators.push(SimulatorEntry { info, factory });
    }

    /// Adds a planner.
    pub fn add_planner(&mut self, planner: Arc<dyn Planner>) {
        self.planners.push(planner);
    }

    /// Adds a view.
    pub fn add_view(&mut self, view: Arc<dyn View>) {
        self.views.push(view);
    }

    /// The simulators' descriptions.
    pub fn simulators(&self) -> Vec<&ModuleInfo> {
        self.simulators.iter().map(|e| &e.info).collect()
    }

    /// The planners.
    pub fn planners(&self) -> &[Arc<dyn Planner>] {
        &self.planners
    }

    /// The views.
    pub fn views(&self) -> &[Arc<dyn View>] {
        &self.views
    }

    /// A planner by name.
    pub fn planner(&self, name: &str) -> Option<Arc<dyn Planner>> {
        self.planners.iter().find(|p| p.name() == name).cloned()
    }

    /// A view by name.
    pub fn view(&self, name: &str) -> Option<Arc<dyn View>> {
        self.views.iter().find(|v| v.name() == name).cloned()
    }

    /// The description of a simulator by name.
    pub fn simulator_info(&self, name: &str) -> Option<&ModuleInfo> {
        self.simulators
            .iter()
            .map(|e| &e.info)
            .find(|i| i.name == name)
    }

    /// Builds a simulator by name; validates `params` first, every error at once.
    pub fn simulator(
        &self,
        name: &str,
        params: &ParamValues,
    ) -> Result<Box<dyn Simulator>, Vec<ParamError>> {
        let entry = self
            .simulators
            .iter()
            .find(|e| e.info.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self
                    .simulators
                    .iter()
                    .map(|e| e.info.name.as_str())
                    .collect();
                vec![ParamError {
                    name: name.to_string(),
                    message: format!(
                        "unknown simulator {name:?} (available: {})",
                        names.join(", ")
                    ),
                }]
            })?;
        params.validate(&entry.info.parameters)?;
        Ok((entry.factory)(params))
    }
}
