//! Motion planners for quadplan, and the registry of built-in modules.
//!
//! * [`GlobalLocal`] (`global-local`): the combined global and local search
//!   of Kuřátko and Ratschan, adapted to quadcopters.

pub mod global;
pub mod global_local;
pub mod kdtree;
pub mod local;
pub mod rng;

pub use global_local::{GlobalLocal, GlobalLocalSettings, TimeBreakdown};

use quadplan_core::Registry;
use std::sync::Arc;

/// A registry of every built-in simulator, planner and view.
pub fn builtin_registry() -> Registry {
    let mut r = Registry::with_core_views();
    r.add_simulator(quadplan_sim::module_info(), quadplan_sim::factory());
    r.add_planner(Arc::new(GlobalLocal));
    r
}
