//! The settings every sampling planner shares ([`SamplingSettings`], with
//! its [`GoalRegion`]), declared once, and their check beyond each
//! parameter's range.

use quadplan_core::State;
use quadplan_core::table_planner::{CrossCheck, at_most};

quadplan_core::settings_table! {
    /// The goal region: a ball of positions, a ball of body velocities and a
    /// box of attitudes around the goal state. In [`SamplingSettings`] its
    /// parameters are named `goal_` and the field's name.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct GoalRegion {
        pub radius: f64 {
            default: 0.5, range: [1e-6, 100.0], unit: "m",
            about: "Goal region: largest distance of the position from the goal's.",
        },
        pub velocity_tolerance: f64 {
            default: 1.0, range: [1e-6, 100.0], unit: "m/s",
            about: "Goal region: largest difference of the body velocity from the goal's (Euclidean).",
        },
        pub attitude_tolerance: f64 {
            default: 0.5, range: [1e-6, 10.0], unit: "rad",
            about: "Goal region: largest difference of roll, pitch and yaw each from the goal's.",
        },
    }
}

impl GoalRegion {
    /// Whether `s` lies in the region around `goal`.
    pub fn contains(&self, goal: &State, s: &State) -> bool {
        (s.pos_in_world - goal.pos_in_world).norm() <= self.radius
            && (s.vel_in_body - goal.vel_in_body).norm() <= self.velocity_tolerance
            && (s.rotation - goal.rotation).amax() <= self.attitude_tolerance
    }
}

quadplan_core::settings_table! {
    /// Settings shared by the sampling planners: the run, the goal region, the
    /// state sampler and the propagation. One field per parameter, same name.
    #[derive(Clone, Debug, PartialEq)]
    pub struct SamplingSettings {
        pub seed: u64 {
            default: 0, range: [0, u64::from(u32::MAX)],
            about: "Seed of the random stream; the same seed gives the same tree and plan.",
        },
        /// The goal region (parameters `goal_radius`, `goal_velocity_tolerance`,
        /// `goal_attitude_tolerance`).
        pub goal: GoalRegion { nested, prefix: "goal_" },
        pub goal_bias: f64 {
            default: 0.05, range: [0.0, 1.0],
            about: "Probability of sampling the goal state instead of a random state.",
        },
        pub min_duration: f64 {
            default: 0.1, range: [0.001, 10.0], unit: "s",
            about: "Shortest random propagation.",
        },
        pub max_duration: f64 {
            default: 0.5, range: [0.001, 10.0], unit: "s",
            about: "Longest random propagation.",
        },
        /// Collective, roll, pitch and yaw changes are mixed as
        /// `d = hover × (1 + c + (−p + y, −r − y, p + y, r − y))`.
        pub actuator_variation: f64 {
            default: 0.05, range: [0.0, 1.0],
            about: "Collective variation: all rotors get hover × (1 + c), c uniform in ± this.",
        },
        pub tilt_variation: f64 {
            default: 0.02, range: [0.0, 1.0],
            about: "Roll and pitch variation: opposite rotors of each axis differ by 2 × hover × r, r uniform in ± this.",
        },
        /// With the default model the yaw torque coefficient `k2` is about
        /// 7 × the roll lever `l·k1`, and larger values spin the tree's states
        /// in yaw.
        pub yaw_variation: f64 {
            default: 0.0005, range: [0.0, 1.0],
            about: "Yaw variation: rotors 1 and 3 get + hover × y, 2 and 4 get − hover × y, y uniform in ± this.",
        },
        /// As OMPL's `SimpleDirectedControlSampler` does.
        pub controls_per_extension: usize {
            default: 1, range: [1, 100],
            about: "Random controls tried per extension; the one ending nearest the sampled state is kept.",
        },
        pub goal_controls: usize {
            default: 10, range: [1, 1000],
            about: "Random controls tried when the sampled state is the goal; the one ending nearest the goal is kept.",
        },
        pub clearance_margin: f64 {
            default: 0.05, range: [0.0, 1.0], unit: "m",
            about: "Clearance kept from obstacles at every sample along a segment.",
        },
        pub max_tilt: f64 {
            default: 0.8, range: [0.01, 1.5], unit: "rad",
            about: "States with |roll| or |pitch| above this are invalid.",
        },
        pub sample_tilt: f64 {
            default: 0.3, range: [0.0, 1.5], unit: "rad",
            about: "Sampled roll and pitch are uniform in ± this; yaw in the start's and goal's range widened by it.",
        },
        pub sample_speed: f64 {
            default: 1.5, range: [0.0, 100.0], unit: "m/s",
            about: "Sampled body velocity components are uniform in ± this.",
        },
        pub sample_rate: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "rad/s",
            about: "Sampled body rate components are uniform in ± this.",
        },
        /// The metric of [`global`](crate::global)
        /// ([`Metric::GLOBAL`](crate::metric::Metric::GLOBAL): 0.3, 0.3, 0.1)
        /// suits a local search that closes velocity and attitude gaps itself;
        /// a tree must reach the goal region in every variable. With those
        /// weights the node of `rrt` nearest the goal of `clear.toml` after
        /// 10 s was 1.2–3.5 off in the weighted distance on the seeds tried,
        /// with these 0.4–0.9.
        pub attitude_weight: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "1/rad",
            about: "Weight of attitude in the state distance (position: 1 per m).",
        },
        pub velocity_weight: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "s/m",
            about: "Weight of body velocity in the state distance (position: 1 per m).",
        },
        pub rate_weight: f64 {
            default: 0.3, range: [0.0, 100.0], unit: "s/rad",
            about: "Weight of body rate in the state distance (position: 1 per m).",
        },
        /// A level state at rest stays in place under the hover actuators: the
        /// tree's way to wait for a moving obstacle to pass (elsewhere the
        /// state coasts). Without moving obstacles the sampler never draws it,
        /// so those runs are as before.
        pub wait_bias: f64 {
            default: 0.1, range: [0.0, 1.0],
            about: "With moving obstacles: probability that a random control is the hover actuators (a wait), held for a random duration.",
        },
        /// The trees' points carry the plan time (`time_weight × t`) as a
        /// 13th coordinate with moving obstacles, so that a node's later
        /// copy (after a wait) is another node to extend and another
        /// witness of `sst`; 0 without moving obstacles. On a sliding door
        /// (4 seeds, 10 s, debug build on a loaded machine, before the goal
        /// bias's target took the time of the node nearest the goal) `rrt`
        /// reached the goal region on 4 seeds at 1.0, 2–3 at 0.2, 0.5 and
        /// 2.0; `sst` on 2 at 1.0, none at 0.
        pub time_weight: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "1/s",
            about: "With moving obstacles: weight of plan time in the state distance (position: 1 per m).",
        },
        /// See module `kdtree`.
        pub nearest_checks: usize {
            default: 256, range: [0, 100_000_000],
            about: "Distance evaluations of one nearest-node search at most (approximate beyond); 0 for an exact search.",
        },
        pub max_nodes: usize {
            default: 1_000_000, range: [2, 100_000_000],
            about: "Most tree nodes; the run ends at this size.",
        },
        pub progress_every: usize {
            default: 2000, range: [1, 100_000_000],
            about: "A progress event every this many iterations.",
        },
    }
}

impl SamplingSettings {
    /// The budget of a nearest-node search (`usize::MAX`: exact).
    pub fn nearest_budget(&self) -> usize {
        if self.nearest_checks == 0 {
            usize::MAX
        } else {
            self.nearest_checks
        }
    }

    /// Checks that go beyond each parameter's range (`min_duration ≤
    /// max_duration`), every failed one (the table is nested without a
    /// prefix wherever it is nested, so the names are its own).
    pub(crate) fn cross_check(&self) -> Vec<CrossCheck> {
        at_most(
            ("min_duration", self.min_duration),
            ("max_duration", self.max_duration),
        )
        .into_iter()
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::table_planner::settings_from;
    use quadplan_core::{ParamValues, PlannerError};

    fn errors_of(pairs: &[(&str, f64)]) -> Vec<String> {
        let mut v = ParamValues::default();
        for (k, x) in pairs {
            v.set(k, *x);
        }
        match settings_from::<SamplingSettings>(&v, SamplingSettings::cross_check) {
            Ok(_) => Vec::new(),
            Err(PlannerError::Params(list)) => list.into_iter().map(|e| e.message).collect(),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn ranges_and_checks_across_fields_are_reported_at_once_without_repeats() {
        assert!(errors_of(&[("min_duration", 0.2), ("max_duration", 0.3)]).is_empty());
        let e = errors_of(&[
            ("min_duration", 2.0),
            ("max_duration", 1.0),
            ("goal_bias", 3.0),
        ]);
        assert_eq!(
            e,
            [
                "goal_bias = 3 is outside its range [0, 1]",
                "min_duration = 2 is above max_duration = 1"
            ]
        );
        // A check that read a value already wrong would only repeat it.
        let e = errors_of(&[("min_duration", 20.0), ("max_duration", 1.0)]);
        assert_eq!(e, ["min_duration = 20 is outside its range [0.001, 10]"]);
    }
}
