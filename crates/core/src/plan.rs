//! Segments and motion plans, and the plan file format (JSON).

use crate::problem::LoadError;
use crate::quadrotor::Actuators;
use crate::state::State;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A piece of a plan: from `start`, hold `actuators` for `duration` seconds.
/// Its end state is the simulation `Φ(duration, start, actuators)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Start state.
    pub start: State,
    /// Constant rotor commands.
    pub actuators: Actuators,
    /// Duration, s.
    pub duration: f64,
}

/// A sampled point of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSample {
    /// Time from the plan's (or the segment's) start, s.
    pub time_secs: f64,
    /// Index of the segment this sample belongs to.
    pub segment: usize,
    /// State at that time.
    pub state: State,
    /// Actuators held at that time.
    pub actuators: Actuators,
}

/// Quality figures of a plan, filled in by whoever checked it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanMetrics {
    /// Max-norm gap between the first segment's start and the problem's start.
    pub start_gap: Option<f64>,
    /// Largest max-norm gap between a segment's end and the next start.
    pub max_joint_gap: Option<f64>,
    /// Max-norm gap between the last segment's end and the goal.
    pub goal_gap: Option<f64>,
    /// Sampled states where the body touches an obstacle or leaves the bounds.
    pub touching_samples: Option<usize>,
}

/// A motion plan: a chain of segments plus what it carries along.
///
/// Only `segments` is required in a plan file; anyone can re-simulate a plan
/// from each segment's `start`, `actuators` and `duration`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The segments, in order.
    pub segments: Vec<Segment>,
    /// Sampled points along the plan (may be empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub samples: Vec<PlanSample>,
    /// Quality figures.
    #[serde(default)]
    pub metrics: PlanMetrics,
    /// Name of the planner that made it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<String>,
    /// Seed it was made with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Name of the problem it solves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub problem: Option<String>,
    /// Whether the planner found it within tolerance (`false`: best candidate only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_tolerance: Option<bool>,
    /// Whether the continuous-time check proved it free of collisions and
    /// inside the bounds between its samples as well as at them (see
    /// [`motion`](crate::motion)), when it was checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified: Option<bool>,
}

impl Plan {
    /// A plan of just these segments.
    pub fn from_segments(segments: Vec<Segment>) -> Self {
        Self {
            segments,
            ..Self::default()
        }
    }

    /// Total duration, s.
    pub fn duration_secs(&self) -> f64 {
        Self::duration_of(&self.segments)
    }

    /// Total duration of a chain of segments, s (a plan's
    /// [`duration_secs`](Self::duration_secs) without building the plan).
    pub fn duration_of(segments: &[Segment]) -> f64 {
        segments.iter().map(|s| s.duration).sum()
    }

    /// Parses a plan from JSON text; `file` names it in errors.
    pub fn from_json_str(text: &str, file: &Path) -> Result<Self, LoadError> {
        let plan: Plan = serde_json::from_str(text)
            // serde_json counts columns from 1 but says 0 at the start of
            // a line (an empty file, an end inside a line break).
            .map_err(|e| {
                LoadError::at(
                    file,
                    Some((e.line().max(1), e.column().max(1))),
                    e.to_string(),
                )
            })?;
        for (i, s) in plan.segments.iter().enumerate() {
            let bad = !s.start.is_finite()
                || s.actuators.0.iter().any(|d| !d.is_finite() || *d < 0.0)
                || !s.duration.is_finite()
                || s.duration < 0.0;
            if bad {
                return Err(LoadError::at(
                    file,
                    None,
                    format!(
                        "segments[{i}]: start must be finite, actuators finite and >= 0, duration finite and >= 0"
                    ),
                ));
            }
        }
        Ok(plan)
    }

    /// Reads a plan file.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| LoadError::at(path, None, format!("cannot read: {e}")))?;
        Self::from_json_str(&text, path)
    }

    /// The plan as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a plan always serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn sample_plan() -> Plan {
        let s0 = State::at_rest(Vec3::new(6.0, 1.0, 1.0));
        let mut s1 = s0;
        s1.vel_in_body = Vec3::new(0.1, -0.2, 0.3);
        Plan {
            segments: vec![
                Segment {
                    start: s0,
                    actuators: Actuators([2.2, 2.3, 2.1, 2.0]),
                    duration: 0.75,
                },
                Segment {
                    start: s1,
                    actuators: Actuators::uniform(2.20725),
                    duration: 1.0 / 3.0,
                },
            ],
            planner: Some("global-local".into()),
            seed: Some(7),
            ..Plan::default()
        }
    }

    #[test]
    fn json_round_trip_is_exact() {
        let plan = sample_plan();
        let back = Plan::from_json_str(&plan.to_json(), Path::new("p.json")).unwrap();
        assert_eq!(back, plan);
        assert!((back.duration_secs() - (0.75 + 1.0 / 3.0)).abs() < 1e-15);
    }

    #[test]
    fn minimal_plan_with_extra_fields_reads() {
        let text = r#"{"segments":[{"start":[0,0,0,0,0,0,0,0,0,0,0,0],"actuators":[1,1,1,1],"duration":2.0}],"anything":"else"}"#;
        let plan = Plan::from_json_str(text, Path::new("min.json")).unwrap();
        assert_eq!(plan.segments.len(), 1);
    }

    #[test]
    fn short_state_is_reported_with_file_and_line() {
        let text =
            "{\"segments\": [\n {\"start\": [0,0,0], \"actuators\": [1,1,1,1], \"duration\": 1}]}";
        let err = Plan::from_json_str(text, Path::new("bad.json")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("bad.json:2:"), "{msg}");
    }

    #[test]
    fn an_empty_or_cut_off_file_names_a_real_column() {
        // serde_json says column 0 here (found by fuzzing).
        for text in ["", "{\"segments\": [\n"] {
            let err = Plan::from_json_str(text, Path::new("cut.json")).unwrap_err();
            let (place, _) = &err.errors[0];
            let (line, column) = place.unwrap();
            assert!(line >= 1 && column >= 1, "{err}");
        }
    }

    #[test]
    fn negative_duration_is_refused() {
        let text = r#"{"segments":[{"start":[0,0,0,0,0,0,0,0,0,0,0,0],"actuators":[1,1,1,1],"duration":-2.0}]}"#;
        let msg = Plan::from_json_str(text, Path::new("neg.json"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("segments[0]"), "{msg}");
    }
}
