//! The registry of quadplan's built-in modules, in one place.
//!
//! Each module crate registers its own modules ([`quadplan_sim::register`],
//! [`quadplan_planner::register`]); this crate only puts them together with
//! core's views, so that no module crate depends on another for wiring.
//! The app and `quadplan-cli` start from [`builtin_registry`].

#![warn(missing_docs)]

use quadplan_core::Registry;

/// A registry of every built-in simulator, planner and view.
///
/// ```
/// let registry = quadplan_builtin::builtin_registry();
/// let names: Vec<_> = registry.planners().iter().map(|p| p.name().to_string()).collect();
/// assert_eq!(names, ["global-local", "rrt", "sst", "rrt+sqp"]);
/// ```
pub fn builtin_registry() -> Registry {
    let mut r = Registry::with_core_views();
    quadplan_sim::register(&mut r);
    quadplan_planner::register(&mut r);
    r
}
