//! The vocabulary of quadplan and the three module traits.
//!
//! # Conventions
//!
//! Written once here; every other crate links to this section.
//!
//! * **World frame**: right-handed, `z` up (`x` east, `y` north); gravity
//!   acts along `-z`.
//! * **Body frame**: `x` forward (towards rotor 1), `y` left, `z` up (the
//!   thrust direction).
//! * **Rotors**: 1 front (`+x` body), 2 right (`-y`), 3 back (`-x`), 4 left
//!   (`+y`), each at the arm length `l` from the centre. Actuator values
//!   `d1..d4 >= 0` are rotor commands; thrust is `k1 * d`.
//! * **Attitude**: Euler angles roll `φ`, pitch `θ`, yaw `ψ`, radians, with
//!   `world_from_body = Rz(ψ)·Ry(θ)·Rx(φ)`.
//! * **State**: 12 numbers in this order: position in world (x, y, z);
//!   roll, pitch, yaw; body-frame velocity (u, v, w); body angular rate
//!   (p, q, r). See [`State`].
//! * Units are SI throughout: metres, seconds, kilograms, radians.
//!
//! # Invariants
//!
//! This crate knows no solver, no GPU and no sibling crate. Reading files
//! happens only in [`problem::load_problem`] (and the map readers of
//! [`maps`] it calls) and [`plan::Plan::load`], which the front ends call;
//! simulators and planners never touch the file system.

#![warn(missing_docs)]

pub mod check;
pub mod event;
pub mod hover;
pub mod limits;
pub mod maps;
pub mod math;
pub mod motion;
pub mod outcome;
pub mod params;
pub mod plan;
pub mod planner;
pub mod primitive_set;
pub mod problem;
pub mod quadrotor;
pub mod registry;
pub mod scene;
pub mod simulator;
pub mod state;
pub mod table_planner;
pub mod termination;
pub mod validity;
pub mod view;

pub use event::{Exploration, ExplorationLayer, StepEvent, StepKind, Violations};
pub use hover::hover_actuator_by_bisection;
pub use limits::{Limited, Limits};
pub use motion::{Certificate, MotionValidator};
pub use moving::{MovingObstacle, MovingShape, Repeat, Waypoint};
pub use params::{ParamDescriptor, ParamError, ParamKind, ParamValues};
pub use plan::{Plan, PlanSample, Segment};
pub use planner::{Capabilities, EventSink, PlanOutcome, PlanStatus, Planner, PlannerError};
pub use problem::{LoadError, Problem, load_problem};
pub use quadrotor::{Actuators, CollisionShape, Quadrotor};
pub use registry::{ModuleInfo, Registry};
/// Obstacles that move on known paths (a part of [`scene`]).
pub use scene::moving;
pub use scene::{Bounds, Clearance, Obstacle, ObstacleShape, Scene, Transform};
pub use simulator::{Sensitivities, SimError, Simulator};
pub use state::State;
pub use table_planner::{CrossCheck, TablePlanner};
pub use termination::{CancelToken, DEFAULT_TIME_LIMIT_SECS, Stop, Termination};
pub use validity::ValidityRule;
pub use view::{Canvas, Color, Layer, View, ViewInput, ViewStyle};
