//! Motion planners for quadplan.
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
pub mod metric;
pub mod passage;
pub mod rng;
pub mod rrt;
pub mod rrt_sqp;
pub mod sst;
mod tree;

pub use global_local::{GlobalLocal, GlobalLocalSettings};
pub use rrt::{GoalRegion, Rrt, SamplingSettings};
pub use rrt_sqp::{RrtSqp, RrtSqpSettings};
pub use sst::{Sst, SstSettings};

use quadplan_core::Registry;
use std::sync::Arc;

/// Adds this crate's planners to `registry`: `global-local`, `rrt`, `sst`
/// and `rrt+sqp`, in that order (`quadplan_builtin::builtin_registry`
/// puts them beside the simulators and views).
pub fn register(registry: &mut Registry) {
    registry.add_planner(Arc::new(GlobalLocal));
    registry.add_planner(Arc::new(Rrt));
    registry.add_planner(Arc::new(Sst));
    registry.add_planner(Arc::new(RrtSqp));
}
