//! Waiting for moving obstacles: the global search's candidate timed
//! against the scene's [moving obstacles](quadplan_core::moving).
//!
//! A candidate is a chain of segments whose starts are known states (pool
//! segments' starts are at rest and level; connectors interpolate). Its
//! *timeline* puts each segment's start at the durations before it summed
//! and the centre on the straight line between consecutive starts. Where
//! the body on that timeline meets a moving obstacle, the candidate waits:
//! it hovers at the latest start at rest before the meeting (the problem's
//! start, a pool segment's start) for the shortest of [`WAITS`] after
//! which the whole timeline is clear, the hover itself clear of every
//! moving obstacle meanwhile. The hover segments are ordinary segments
//! (hover actuators, at most `max_segment` seconds each), so the local
//! search may shorten or lengthen the wait; its clearance rows know when
//! each sample is flown. A heuristic only: the plan is still closed by the
//! local search and certified against the obstacles in continuous time.

use quadplan_core::moving::static_body_hit;
use quadplan_core::{Actuators, Problem, Segment, State};

/// The waits tried, shortest first, s.
pub const WAITS: [f64; 10] = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0];

/// Time between the timeline's checks, s.
const CHECK_EVERY: f64 = 0.02;

/// Where the timeline of `segs` first meets a moving obstacle (the body at
/// rest, grown by `margin`): the index of the segment it is in and the
/// time; `None` when it meets none.
fn first_meeting(problem: &Problem, segs: &[Segment], margin: f64) -> Option<(usize, f64)> {
    let scene = &problem.scene;
    let mut t0 = 0.0;
    for (i, g) in segs.iter().enumerate() {
        let a = g.start.pos_in_world;
        let b = segs
            .get(i + 1)
            .map_or(problem.goal.pos_in_world, |n| n.start.pos_in_world);
        let n = (g.duration / CHECK_EVERY).ceil().max(1.0) as usize;
        for k in 0..n {
            let f = k as f64 / n as f64;
            let t = t0 + f * g.duration;
            let mut x = g.start;
            x.pos_in_world = a + (b - a) * f;
            if scene.touches_moving_at(&problem.quadrotor, &x, margin, t) {
                return Some((i, t));
            }
        }
        t0 += g.duration;
    }
    None
}

/// Whether `x` is at rest and level (a hover can start there).
fn at_rest(x: &State) -> bool {
    x.vel_in_body.norm() < 1e-9
        && x.ang_vel_in_body.norm() < 1e-9
        && x.rotation.x.abs() < 1e-9
        && x.rotation.y.abs() < 1e-9
}

/// Hover segments at `x` lasting `wait` in all, each at most `max_segment`.
fn hover(x: &State, hover: f64, wait: f64, max_segment: f64) -> Vec<Segment> {
    let n = (wait / max_segment).ceil().max(1.0) as usize;
    let mut rest = *x;
    rest.vel_in_body = Default::default();
    rest.ang_vel_in_body = Default::default();
    (0..n)
        .map(|_| Segment {
            start: rest,
            actuators: Actuators::uniform(hover),
            duration: wait / n as f64,
        })
        .collect()
}

/// The candidate `segs` with waits where its timeline meets a moving
/// obstacle (see the module docs), and the time waited in all; `segs` as
/// it is without moving obstacles or where no wait clears it.
pub fn with_waits(
    problem: &Problem,
    segs: Vec<Segment>,
    hover_actuator: f64,
    margin: f64,
    max_segment: f64,
) -> (Vec<Segment>, f64) {
    let moving = problem.scene.moving();
    if moving.is_empty() {
        return (segs, 0.0);
    }
    let mut segs = segs;
    let mut waited = 0.0;
    // Each wait clears one meeting; a few meetings at most.
    for _ in 0..4 {
        let Some((at, met)) = first_meeting(problem, &segs, margin) else {
            return (segs, waited);
        };
        let Some(r) = (0..=at).rev().find(|&i| at_rest(&segs[i].start)) else {
            return (segs, waited);
        };
        let t_rest: f64 = segs[..r].iter().map(|g| g.duration).sum();
        let x = segs[r].start;
        // The shortest wait that clears the whole timeline; else the one
        // that puts the first meeting latest past where this one was.
        let mut progress: Option<(Vec<Segment>, f64, f64)> = None;
        let mut found = None;
        for &w in &WAITS {
            let quad = &problem.quadrotor;
            if moving
                .iter()
                .any(|o| static_body_hit(quad, &x, margin, o, t_rest, t_rest + w).is_some())
            {
                continue;
            }
            let mut trial = segs[..r].to_vec();
            trial.extend(hover(&x, hover_actuator, w, max_segment));
            trial.extend_from_slice(&segs[r..]);
            match first_meeting(problem, &trial, margin) {
                None => {
                    found = Some((trial, w));
                    break;
                }
                Some((_, t)) if t > met + w && progress.as_ref().is_none_or(|p| t > p.2) => {
                    progress = Some((trial, w, t));
                }
                Some(_) => {}
            }
        }
        let Some((trial, w)) = found.or(progress.map(|(s, w, _)| (s, w))) else {
            return (segs, waited);
        };
        segs = trial;
        waited += w;
    }
    (segs, waited)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A panel closes a 1 m door in a wall at x = 3 until t = 4 s.
    fn door() -> Problem {
        Problem::from_toml_str(
            "[start]\nposition = [0.5, 0, 1.0]\n[goal]\nposition = [5.5, 0, 1.0]\n\
             [scene]\nboxes = [ { min = [3.0, -3.0, 0.0], max = [3.1, -0.5, 2.2] },\
             { min = [3.0, 0.5, 0.0], max = [3.1, 3.0, 2.2] } ]\n\
             bounds = { min = [0.0, -3.0, 0.0], max = [6.0, 3.0, 2.2] }\n\
             [[scene.moving]]\nbox = { size = [0.1, 1.2, 2.2] }\n\
             path = [ { t = 0, position = [2.85, 0, 1.1] }, { t = 4.0, position = [2.85, 0, 1.1] },\
             { t = 5.0, position = [2.85, 1.3, 1.1] } ]\n",
            Path::new("door.toml"),
        )
        .expect("a valid problem")
    }

    #[test]
    fn a_candidate_through_a_closed_door_waits_at_the_start_until_it_opens() {
        let p = door();
        let hover = p.quadrotor.hover_actuator();
        let straight = vec![Segment {
            start: p.start,
            actuators: Actuators::uniform(hover),
            duration: 2.5,
        }];
        assert!(first_meeting(&p, &straight, 0.05).is_some());
        let (segs, waited) = with_waits(&p, straight, hover, 0.05, 0.4);
        assert!(
            first_meeting(&p, &segs, 0.05).is_none(),
            "clear after waiting"
        );
        // The door is passed at 2.5·(2.85 − 0.5)/5 ≈ 1.2 s into the flight;
        // it is open from about t = 4.9 s for the body.
        assert!((3.0..=6.0).contains(&waited), "waited {waited} s");
        let hovering: f64 = segs[..segs.len() - 1].iter().map(|g| g.duration).sum();
        assert!((hovering - waited).abs() < 1e-12, "{hovering} vs {waited}");
        assert!(segs[..segs.len() - 1].iter().all(|g| g.start == p.start));
    }

    #[test]
    fn without_moving_obstacles_the_candidate_is_untouched() {
        let p = Problem::from_toml_str(
            "[start]\nposition = [0.5, 0, 1.0]\n[goal]\nposition = [5.5, 0, 1.0]\n",
            Path::new("clear.toml"),
        )
        .expect("a valid problem");
        let g = vec![Segment {
            start: p.start,
            actuators: Actuators::uniform(1.0),
            duration: 1.0,
        }];
        assert_eq!(with_waits(&p, g.clone(), 1.0, 0.05, 0.4), (g, 0.0));
    }
}
