//! The passage analysis: its proof that no path exists is never wrong
//! (checked against rooms whose answer is known exactly), it proves what
//! it should (a door 1 cm too narrow on each side, a sealed goal), and
//! global-local ends at once with status `Infeasible` and the proof in
//! words, or flies through the door its corridor found.

use quadplan_core::math::Vec3;
use quadplan_core::{
    Bounds, CollisionShape, PlanStatus, Problem, Quadrotor, State, StepKind, Termination,
};
use quadplan_planner::passage::{Need, Passage, PassageLimits, analyse};

mod common;
use common::{assert_exact_and_certified, global_local_run, sealed, solved_run, within};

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

/// Whether a brute-force search finds a path for the centre of a ball of
/// radius `r` (margin 0): a lattice of spacing `h` over the bounds, a point
/// kept when it is at least `r + h·√3/2` from every obstacle, so that a
/// straight move to any of its 26 neighbours (at most `h·√3` long) keeps
/// every point at least `r` away; the start and the goal join the lattice
/// point of their own cell. A path it finds is a valid one.
fn brute_force_finds_a_path(p: &Problem, r: f64, h: f64) -> bool {
    let b = p.bounds;
    let n: [usize; 3] = std::array::from_fn(|k| ((b.max[k] - b.min[k]) / h).floor() as usize);
    let at = |i: usize, j: usize, k: usize| {
        Vec3::new(
            b.min[0] + (i as f64 + 0.5) * h,
            b.min[1] + (j as f64 + 0.5) * h,
            b.min[2] + (k as f64 + 0.5) * h,
        )
    };
    let keep = r + 0.5 * h * 3f64.sqrt();
    let index = |i: usize, j: usize, k: usize| i + n[0] * (j + n[1] * k);
    let mut ok = vec![false; n[0] * n[1] * n[2]];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                ok[index(i, j, k)] = p.scene.point_distance(&at(i, j, k), keep + 0.01) >= keep;
            }
        }
    }
    let cell = |q: &Vec3| -> Option<[usize; 3]> {
        let c: [usize; 3] = std::array::from_fn(|a| ((q[a] - b.min[a]) / h).floor() as usize);
        let near = (at(c[0], c[1], c[2]) - q).norm() <= 0.5 * h * 3f64.sqrt() + 1e-12;
        (c.iter().zip(&n).all(|(c, n)| c < n) && near && ok[index(c[0], c[1], c[2])]).then_some(c)
    };
    let (Some(s), Some(g)) = (cell(&p.start.pos_in_world), cell(&p.goal.pos_in_world)) else {
        return false;
    };
    let mut seen = vec![false; ok.len()];
    let mut queue = std::collections::VecDeque::from([s]);
    seen[index(s[0], s[1], s[2])] = true;
    while let Some(c) = queue.pop_front() {
        if c == g {
            return true;
        }
        for dk in -1i64..=1 {
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let m = [c[0] as i64 + di, c[1] as i64 + dj, c[2] as i64 + dk];
                    if (0..3).any(|a| m[a] < 0 || m[a] >= n[a] as i64) {
                        continue;
                    }
                    let m = m.map(|v| v as usize);
                    let x = index(m[0], m[1], m[2]);
                    if ok[x] && !seen[x] {
                        seen[x] = true;
                        queue.push_back(m);
                    }
                }
            }
        }
    }
    false
}

#[test]
fn the_proof_never_calls_a_room_infeasible_where_a_brute_force_search_finds_a_path() {
    // Rooms 3 × 2 × 2 m: a wall 0.1 m thick at x = 1.5 with two random
    // rectangular holes, and three random boxes about the room; a sphere
    // of random radius, margin 0. Wherever the brute-force search finds a
    // valid path, the analysis must not say "infeasible"; a corridor it
    // finds is one the ball fits along; the cases hold both answers.
    let mut rng = Lcg(11);
    let (mut found, mut proved, mut corridors) = (0, 0, 0);
    for case in 0..24 {
        let r = rng.range(0.06, 0.14);
        let mut boxes = vec![];
        let mut holes = vec![];
        for _ in 0..2 {
            let (w, hh) = (rng.range(0.1, 0.45), rng.range(0.1, 0.45));
            let (y, z) = (
                rng.range(w / 2.0, 2.0 - w / 2.0),
                rng.range(hh / 2.0, 2.0 - hh / 2.0),
            );
            holes.push([y - w / 2.0, y + w / 2.0, z - hh / 2.0, z + hh / 2.0]);
        }
        // The wall as slabs between the holes' edges along y and z: every
        // slab that no hole covers is solid.
        let mut ys = vec![0.0, 2.0];
        let mut zs = vec![0.0, 2.0];
        for h in &holes {
            ys.extend([h[0], h[1]]);
            zs.extend([h[2], h[3]]);
        }
        ys.sort_by(f64::total_cmp);
        zs.sort_by(f64::total_cmp);
        for y in ys.windows(2) {
            for z in zs.windows(2) {
                let (cy, cz) = (0.5 * (y[0] + y[1]), 0.5 * (z[0] + z[1]));
                let open = holes
                    .iter()
                    .any(|h| h[0] < cy && cy < h[1] && h[2] < cz && cz < h[3]);
                if !open && y[1] - y[0] > 1e-9 && z[1] - z[0] > 1e-9 {
                    boxes.push(Bounds {
                        min: [1.45, y[0], z[0]],
                        max: [1.55, y[1], z[1]],
                    });
                }
            }
        }
        for _ in 0..3 {
            let c = [
                rng.range(0.3, 2.7),
                rng.range(0.0, 2.0),
                rng.range(0.0, 2.0),
            ];
            let e = [
                rng.range(0.05, 0.25),
                rng.range(0.05, 0.4),
                rng.range(0.05, 0.4),
            ];
            let bx = Bounds {
                min: std::array::from_fn(|k| c[k] - e[k]),
                max: std::array::from_fn(|k| c[k] + e[k]),
            };
            // Keep the start's and the goal's surroundings free.
            let far =
                |q: [f64; 3]| (0..3).any(|k| q[k] < bx.min[k] - 0.3 || q[k] > bx.max[k] + 0.3);
            if far([0.4, 1.0, 1.0]) && far([2.6, 1.0, 1.0]) {
                boxes.push(bx);
            }
        }
        let p = Problem::new(
            "random room",
            Quadrotor {
                collision: Some(CollisionShape::Sphere(r)),
                ..Quadrotor::default()
            },
            State::at_rest(Vec3::new(0.4, 1.0, 1.0)),
            State::at_rest(Vec3::new(2.6, 1.0, 1.0)),
            boxes,
            Some(Bounds {
                min: [0.0, 0.0, 0.0],
                max: [3.0, 2.0, 2.0],
            }),
        )
        .unwrap();
        let verdict = passage(&p, 0.0);
        if brute_force_finds_a_path(&p, r, 0.04) {
            found += 1;
            assert!(
                !matches!(verdict, Passage::Infeasible(_)),
                "case {case}: holes {holes:?}, r = {r:.3}: a path exists, proved infeasible"
            );
        }
        match verdict {
            Passage::Infeasible(_) => proved += 1,
            Passage::Corridor(points) => {
                corridors += 1;
                // Every move of the corridor keeps the ball clear (sampled
                // every 5 mm) and its centre inside the bounds.
                for q in samples(&points) {
                    let d = p.scene.point_distance(&q, r + 0.01);
                    assert!(
                        d >= r - 1e-3 && p.bounds.contains(&q),
                        "case {case}: the corridor passes {q:?} at {d:.4} m (r = {r:.3})"
                    );
                }
            }
            Passage::Unknown { .. } => {}
        }
    }
    // Every room is decided, both ways.
    assert!(
        found >= 8 && proved >= 5 && proved + corridors == 24,
        "{found} found, {proved} proved, {corridors} corridors"
    );
}

#[test]
fn a_door_two_centimetres_too_narrow_ends_infeasible_at_once_with_the_proof_in_words() {
    // The grown sphere needs 2 × (0.15 + 0.05) = 0.40 m; the door is 0.38
    // m wide and 1.6 m high.
    let p = room(0.38, 1.6, 1.0, 0.9, 0.15);
    let (outcome, events) = global_local_run(&p, &[], &within(30.0));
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
    let run = |pairs: &[(&str, f64)], secs: f64| global_local_run(&p, pairs, &within(secs)).0;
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

#[test]
fn a_corridor_through_three_windows_in_thin_walls_keeps_the_ball_clear_at_every_step() {
    // windows/window-7 (scripts/make_door_problems.py --opening window): a
    // 0.157 m sphere through three 0.488 m windows at different heights in
    // 0.2 m walls. Coarse cells on either side of a wall have clear
    // centres; joining them crossed the wall and the analysis ran out of
    // cells. The corridor must pass the windows and keep the grown ball
    // (0.207 m) clear along every move.
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/bench/windows/window-7.toml");
    let p = quadplan_core::load_problem(&path).unwrap();
    let Passage::Corridor(points) = passage(&p, 0.05) else {
        panic!("no corridor through window-7");
    };
    let need = 0.1569 + 0.05;
    for q in samples(&points) {
        // Within 0.5 m of an endpoint the margin ramps down.
        let near = (q - p.start.pos_in_world)
            .norm()
            .min((q - p.goal.pos_in_world).norm());
        let required = if near < 0.5 { 0.1569 } else { need };
        let d = p.scene.point_distance(&q, need + 0.01);
        assert!(
            d >= required - 1e-3,
            "the corridor passes {q:?} at {d:.4} m"
        );
    }
}

/// Points along a corridor's straight moves, every 5 mm or closer, both
/// ends of each move included.
fn samples(points: &[Vec3]) -> Vec<Vec3> {
    points
        .windows(2)
        .flat_map(|w| {
            let n = ((w[1] - w[0]).norm() / 0.005).ceil().max(1.0) as usize;
            (0..=n).map(move |k| w[0] + (w[1] - w[0]) * (k as f64 / n as f64))
        })
        .collect()
}
