//! Motion planners for quadplan, and the registry of built-in modules.
//!
//! * [`GlobalLocal`] (`global-local`): the combined global and local search
//!   of Kuřátko and Ratschan, adapted to quadcopters.
//! * [`Rrt`] (`rrt`): kinodynamic RRT in the style of OMPL's `control::RRT`,
//!   to a goal region.
//! * [`Sst`] (`sst`): Stable Sparse RRT (Li, Littlefield, Bekris 2016),
//!   improving the plan's duration until the time limit.
//! * [`RrtSqp`] (`rrt+sqp`): an RRT plan snapped to the exact goal by the
//!   local search of `global-local`.

#![warn(missing_docs)]

pub mod global;
pub mod global_local;
pub mod kdtree;
pub mod local;
mod nn;
pub mod rng;
pub mod rrt;
pub mod rrt_sqp;
pub mod sst;

pub use global_local::{GlobalLocal, GlobalLocalSettings, TimeBreakdown};
pub use rrt::{GoalRegion, Rrt, SamplingSettings};
pub use rrt_sqp::{RrtSqp, RrtSqpSettings};
pub use sst::{Sst, SstSettings};

use quadplan_core::Registry;
use std::sync::Arc;

/// A registry of every built-in simulator, planner and view.
pub fn builtin_registry() -> Registry {
    let mut r = Registry::with_core_views();
    r.add_simulator(quadplan_sim::module_info(), quadplan_sim::factory());
    r.add_simulator(
        quadplan_sim::rk4::module_info(),
        quadplan_sim::rk4::factory(),
    );
    r.add_planner(Arc::new(GlobalLocal));
    r.add_planner(Arc::new(Rrt));
    r.add_planner(Arc::new(Sst));
    r.add_planner(Arc::new(RrtSqp));
    r
}
