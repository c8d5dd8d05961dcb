//! Planner step events: what each step did, for the app's steps tab, the
//! CLI's step log (one JSON object per line) and replay.

use crate::plan::Plan;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What kind of step an event reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Global search: segments generated.
    Generation,
    /// Graph built and the cheapest candidate picked.
    ShortestPath,
    /// A local-search run on a candidate.
    LocalSearch,
    /// New segments added to the pool.
    AddSegments,
    /// A sampling planner's progress (tree growth, a better plan).
    Progress,
    /// The planner finished; the event carries its status.
    Finished,
}

/// Constraint violations of a candidate, each the max norm over the 12
/// state variables.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Violations {
    /// First segment's start vs the problem's start.
    pub start: f64,
    /// Each joint: segment `i`'s end vs segment `i + 1`'s start.
    pub joints: Vec<f64>,
    /// Last segment's end vs the goal.
    pub goal: f64,
}

impl Violations {
    /// The largest of all.
    pub fn max(&self) -> f64 {
        self.joints
            .iter()
            .copied()
            .fold(self.start.max(self.goal), f64::max)
    }

    /// The largest joint gap (0 without joints).
    pub fn max_joint(&self) -> f64 {
        self.joints.iter().copied().fold(0.0, f64::max)
    }
}

/// One step of a planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepEvent {
    /// Kind of step.
    pub kind: StepKind,
    /// Time since the planner started, s.
    pub elapsed_secs: f64,
    /// One line for a human: what the step did.
    pub description: String,
    /// Inner iterations of the step (e.g. SQP iterations), where it has any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
    /// The candidate's violations, where the step has a candidate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violations: Option<Violations>,
    /// The candidate's duration, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_duration_secs: Option<f64>,
    /// Whether the candidate is within tolerance.
    pub within_tolerance: bool,
    /// The candidate plan, where the step produced one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<Plan>,
    /// Where the time went so far, s by activity (e.g. `"qp"`), for planners
    /// that measure it; usually only on the `Finished` event.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub timings: BTreeMap<String, f64>,
}

impl StepEvent {
    /// An event without a candidate.
    pub fn note(kind: StepKind, elapsed_secs: f64, description: impl Into<String>) -> Self {
        Self {
            kind,
            elapsed_secs,
            description: description.into(),
            iterations: None,
            violations: None,
            plan_duration_secs: None,
            within_tolerance: false,
            plan: None,
            timings: BTreeMap::new(),
        }
    }

    /// One line of the step log.
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).expect("an event always serialises")
    }
}
