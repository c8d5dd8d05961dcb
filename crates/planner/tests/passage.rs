//! The passage analysis: its proof that no path exists is never wrong
//! (checked against rooms whose answer is known exactly), it proves what
//! it should (a door 1 cm too narrow on each side, a sealed goal), and
//! global-local ends at once with status `Infeasible` and the proof in
//! words, or flies through the door its corridor found.

use quadplan_core::math::Vec3;
use quadplan_core::{
    Bounds, CollisionShape, PlanStatus, Planner, Problem, Quadrotor, State, StepKind, Termination,
};
use quadplan_planner::GlobalLocal;
use quadplan_planner::passage::{Need, Passage, PassageLimits, analyse};

mod common;
use common::{assert_exact_and_certified, params, sealed, sim, solved_run, within};

/// A room 4 × 2 × 2 m (its bounds; no floor) split at x = 2 by a wall
/// 0.1 m thick with one rectangular opening `w` wide (along y) and `h`
/// high, its centre at (2, `y`, `z`); a collision sphere of radius `r`.
/// Start and goal at (0.6, 1, 1) and (3.4, 1, 1), at rest.
fn room(w: f64, h: f64, y: f64, z: f64, r: f64) -> Problem {
    let (y0, y1, z0, z1) = (y - w / 2.0, y + w / 2.0, z - h / 2.0, z + h / 2.0);
    let b = |min: [f64; 3], max: [f64; 3]| Bounds { min, max };
    let mut boxes = vec![
        b([1.95, 0.0, 0.0], [2.05, y0, 2.0]),
        b([1.95, y1, 0.0], [2.05, 2.0, 2.0]),
        b([1.95, y0, 0.0], [2.05, y1, z0]),
        b([1.95, y0, z1], [2.05, y1, 2.0]),
    ];
    // An opening at the room's edge leaves no wall on that side.
    boxes.retain(|x| (0..3).all(|k| x.max[k] - x.min[k] > 1e-9));
    Problem::new(
        "room with an opening",
        Quadrotor {
            collision: Some(CollisionShape::Sphere(r)),
            ..Quadrotor::default()
        },
        State::at_rest(Vec3::new(0.6, 1.0, 1.0)),
        State::at_rest(Vec3::new(3.4, 1.0, 1.0)),
        boxes,
        Some(b([0.0, 0.0, 0.0], [4.0, 2.0, 2.0])),
    )
    .unwrap()
}

fn passage(problem: &Problem, margin: f64) -> Passage {
    analyse(
        problem,
        Need::of(problem, margin),
        &PassageLimits::default(),
        &Termination::never(),
    )
}

/// A small deterministic generator (the test's cases depend on nothing
/// else).
struct Lcg(u64);
impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
}

#[test]
fn the_proof_never_calls_a_passable_room_infeasible_and_proves_the_clearly_closed_ones() {
    // Each room has one opening of random size and place in its wall, a
    // random sphere and margin. The exact answer: the centre of a ball of
    // radius c passes a rectangular opening (through a wall, the room's
    // bounds holding only the centre) exactly when the opening is at least
    // 2c wide and 2c high, c = radius + margin − contact tolerance; the
    // straight way through its middle then keeps c. The proof must never
    // say "infeasible" of a passable room, and must prove every room whose
    // opening is 2 cm or more too narrow (1 cm on each side).
    let mut rng = Lcg(7);
    let (mut proved, mut passable, mut tight) = (0, 0, 0);
    for case in 0..40 {
        let r = rng.range(0.08, 0.2);
        let margin = if case % 4 == 0 {
            0.0
        } else {
            rng.range(0.0, 0.08)
        };
        let c = r + margin - quadplan_core::validity::CONTACT_TOLERANCE;
        // The shorter side of the opening decides; it is off by -4..+4 cm.
        let short = 2.0 * c + rng.range(-0.04, 0.04);
        let long = 2.0 * c + rng.range(0.05, 0.5);
        let (w, h) = if case % 2 == 0 {
            (short, long)
        } else {
            (long, short)
        };
        let y = rng.range(w / 2.0, 2.0 - w / 2.0);
        let z = rng.range(h / 2.0, 2.0 - h / 2.0);
        let p = room(w, h, y, z, r);
        let verdict = passage(&p, margin);
        let open = short >= 2.0 * c + 1e-4;
        let info = format!("case {case}: opening {w:.4} × {h:.4} at ({y:.3}, {z:.3}), c = {c:.4}");
        if open {
            passable += 1;
            assert!(
                !matches!(verdict, Passage::Infeasible(_)),
                "{info}: a passable room proved infeasible"
            );
        } else if short <= 2.0 * c - 0.02 {
            let Passage::Infeasible(proof) = verdict else {
                panic!("{info}: not proved ({verdict:?})")
            };
            assert!(proof.widest < proof.needed, "{info}: {proof:?}");
            proved += 1;
        } else {
            tight += 1;
        }
    }
    // The cases cover both answers.
    assert!(
        proved >= 5 && passable >= 10,
        "{proved} proved, {passable} passable, {tight} tight"
    );
}

#[test]
fn a_door_two_centimetres_too_narrow_ends_infeasible_at_once_with_the_proof_in_words() {
    // The grown sphere needs 2 × (0.15 + 0.05) = 0.40 m; the door is 0.38
    // m wide and 1.6 m high.
    let p = room(0.38, 1.6, 1.0, 0.9, 0.15);
    let mut events = Vec::new();
    let outcome = GlobalLocal
        .solve(&p, sim().as_ref(), &params(&[]), &within(30.0), &mut events)
        .unwrap();
    assert_eq!(
        outcome.status,
        PlanStatus::Infeasible,
        "{:?}",
        outcome.reason
    );
    assert!(outcome.plan.is_none());
    let reason = outcome.reason.unwrap();
    assert!(
        reason.starts_with("no path for the grown body: it needs 0.200 m of clearance"),
        "{reason}"
    );
    // No local search ran: the first round without a clear path asked
    // for the proof.
    assert!(!events.iter().any(|e| e.kind == StepKind::LocalSearch));
    assert!(events.iter().any(|e| e.kind == StepKind::Passage));
    let last = events.last().unwrap();
    assert_eq!(last.kind, StepKind::Finished);
    assert!(
        last.description.contains("Infeasible"),
        "{}",
        last.description
    );
}

#[test]
fn a_door_two_centimetres_wide_enough_is_flown_through_along_the_corridor() {
    let p = room(0.42, 1.6, 1.0, 0.9, 0.15);
    let (outcome, events) = solved_run(&p, &[("seed", 0.0)], &within(60.0));
    assert_exact_and_certified(&p, outcome.plan.as_ref().unwrap());
    let passage = events.iter().find(|e| e.kind == StepKind::Passage).unwrap();
    assert!(
        passage.description.contains("corridor"),
        "{}",
        passage.description
    );
}

#[test]
fn a_sealed_goal_is_proved_unreachable_and_the_switch_turns_the_analysis_off() {
    let p = sealed();
    let run = |pairs: &[(&str, f64)], secs: f64| {
        GlobalLocal
            .solve(
                &p,
                sim().as_ref(),
                &params(pairs),
                &within(secs),
                &mut Vec::new(),
            )
            .unwrap()
    };
    let outcome = run(&[], 30.0);
    assert_eq!(
        outcome.status,
        PlanStatus::Infeasible,
        "{:?}",
        outcome.reason
    );
    // Without the analysis the search can only run out of time.
    let outcome = run(&[("passage_analysis", 0.0)], 0.5);
    assert_eq!(outcome.status, PlanStatus::NotFound, "{:?}", outcome.reason);
}
