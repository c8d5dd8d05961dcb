//! The plan being shown: its samples, segment ends and the playback clock.

use quadplan_core::check::sample_plan;
use quadplan_core::view::sample_at;
use quadplan_core::{Plan, PlanSample, Problem, Simulator, State};

/// A plan prepared for the views: sampled along every segment from its own
/// start (so gaps between segments stay visible), with each segment's end.
#[derive(Clone, Debug)]
pub struct ShownPlan {
    /// What the plan is, for titles ("step 4: local search").
    pub label: String,
    /// The plan.
    pub plan: Plan,
    /// Samples, times from the plan's start.
    pub samples: Vec<PlanSample>,
    /// Each segment's simulated end state.
    pub segment_ends: Vec<State>,
    /// Why the plan could not be simulated, if it could not (then the
    /// plan's own samples are shown, if it carries any).
    pub error: Option<String>,
}

impl ShownPlan {
    /// Simulates `plan` against `problem` for display.
    pub fn new(label: String, plan: Plan, problem: &Problem, simulator: &dyn Simulator) -> Self {
        match sample_plan(problem, simulator, &plan) {
            Ok((samples, segment_ends)) => Self {
                label,
                plan,
                samples,
                segment_ends,
                error: None,
            },
            Err(e) => Self {
                label,
                samples: plan.samples.clone(),
                plan,
                segment_ends: Vec::new(),
                error: Some(format!("cannot simulate the plan: {e}")),
            },
        }
    }

    /// Duration of the samples (the plan's duration when simulated), s.
    pub fn duration_secs(&self) -> f64 {
        self.samples
            .last()
            .map_or_else(|| self.plan.duration_secs(), |s| s.time_secs)
    }

    /// The sample at or just before `time_secs`.
    pub fn sample_at(&self, time_secs: f64) -> Option<&PlanSample> {
        sample_at(&self.samples, time_secs)
    }
}

/// The playback clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    /// Time from the plan's start, s.
    pub time_secs: f64,
    /// Whether the clock runs.
    pub playing: bool,
    /// Plan seconds per wall-clock second.
    pub speed: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            time_secs: 0.0,
            playing: false,
            speed: 1.0,
        }
    }
}

impl Playback {
    /// Plays from the start.
    pub fn play_from_start(&mut self) {
        self.time_secs = 0.0;
        self.playing = true;
    }

    /// Advances the clock by `dt_secs` of wall-clock time; stops at the end.
    pub fn advance(&mut self, dt_secs: f64, duration_secs: f64) {
        if !self.playing {
            return;
        }
        self.time_secs += dt_secs.clamp(0.0, 0.25) * self.speed;
        if self.time_secs >= duration_secs {
            self.time_secs = duration_secs;
            self.playing = false;
        }
    }

    /// Jumps to `time_secs` (scrubbing), clamped to the plan.
    pub fn seek(&mut self, time_secs: f64, duration_secs: f64) {
        self.time_secs = time_secs.clamp(0.0, duration_secs.max(0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playback_stops_at_the_end_and_seek_clamps() {
        let mut p = Playback::default();
        p.play_from_start();
        for _ in 0..100 {
            p.advance(0.1, 2.0);
        }
        assert_eq!(p.time_secs, 2.0);
        assert!(!p.playing);
        p.seek(-1.0, 2.0);
        assert_eq!(p.time_secs, 0.0);
        p.seek(1.5, 2.0);
        assert_eq!(p.time_secs, 1.5);
    }
}
