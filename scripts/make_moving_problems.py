#!/usr/bin/env python3
"""Writes assets/bench/moving/*.toml: problems with obstacles on known paths.

Three kinds, COUNT problems of each (default 10), made from the seed alone
(Python's `random.Random(f"{kind} {seed}")`, one stream per kind), so the
same command writes the same files:

    scripts/make_moving_problems.py [--count N] [--seed S] [--out DIR]

* crossing-K: a corridor 6 m long, 2 m wide and 2.5 m high (its walls are
  the workspace bounds), start at x = 0.75, goal at x = 5.25, crossed by 1
  to 4 boxes (0.3..0.4 m square, floor to ceiling) at four stations 1 m
  apart (x = 1.5..4.5; 0.6 m or more between two boxes), each going from
  wall to wall and back at 0.5..2 m/s from a random place on its way
  (`repeat = "loop"` through both walls and back to where it started).
* door-K: a room 4.5 x 3 x 2.5 m crossed at x = 2.25 by a wall 0.1 m thick with
  a door 1 m wide at a random place along it, closed by a panel in the
  wall's plane that starts to slide aside (into the wall, to either side)
  at a random time uniform in 1..4 s and is open 0.5 s later; start at
  x = 0.75, goal at x = 3.75, both on the door's line.
* room-K: a room 5 x 5 x 3 m with one sphere (radius 0.3..0.6 m) on a
  random closed loop of 3 to 5 waypoints over the middle 3 x 3 m at
  0.5..2 m/s per leg (`repeat = "loop"`); start and goal in opposite
  corners, 1 m above the floor. A loop that comes within the sphere's
  radius + 0.6 m of the goal, or a first waypoint that near the start, is
  drawn again: the goal is never blocked and the start is clear at t = 0.

Every start, goal and body is the default quadrotor's at rest. Loading
every file (`quadplan-cli check`, or the test in
crates/planner/tests/moving_bench.rs) checks that it is valid: the start
clear at t = 0, the goal not permanently blocked.
"""

import argparse
import math
import random
from pathlib import Path

CORRIDOR = (6.0, 2.0, 2.5)
DOOR_ROOM = (4.5, 3.0, 2.5)
ROOM = (5.0, 5.0, 3.0)


def fmt(v):
    return "[" + ", ".join(f"{c:.3f}" for c in v) + "]"


def path_lines(waypoints, repeat):
    """The `path` and `repeat` lines of a moving obstacle: (t, position) pairs."""
    pts = ", ".join(f"{{ t = {t:.3f}, position = {fmt(p)} }}" for t, p in waypoints)
    return [f"path = [ {pts} ]", f'repeat = "{repeat}"']


def header(kind, k, about, name):
    return [
        f"# A {kind} problem of scripts/make_moving_problems.py (problem {k}):",
        *[f"# {line}" for line in about],
        f'name = "{name}"',
        "",
    ]


def start_goal(start, goal):
    return ["[start]", f"position = {fmt(start)}", "", "[goal]", f"position = {fmt(goal)}", ""]


def crossing(k, rng):
    """Crossing problem k: 1..4 boxes across the corridor, back and forth."""
    lx, ly, lz = CORRIDOR
    n = rng.randint(1, 4)
    # Distinct stations along x, 1 m apart (0.6 m or more between boxes).
    slots = rng.sample([1.5, 2.5, 3.5, 4.5], n)
    lines = []
    about = []
    for x in sorted(slots):
        side = rng.uniform(0.3, 0.4)
        speed = rng.uniform(0.5, 2.0)
        lo, hi = side / 2, ly - side / 2
        y0 = rng.uniform(lo, hi)
        up = rng.random() < 0.5
        # From y0 to one wall, to the other, back to y0.
        ends = [hi, lo] if up else [lo, hi]
        ys = [y0, *ends, y0]
        t, waypoints = 0.0, []
        for i, y in enumerate(ys):
            if i > 0:
                t += abs(y - ys[i - 1]) / speed
            waypoints.append((t, (x, y, lz / 2)))
        lines += ["[[scene.moving]]", f"box = {{ size = {fmt((side, side, lz))} }}"]
        lines += path_lines(waypoints, "loop") + [""]
        about.append(f"a {side:.2f} m box at x = {x:.1f} m, {speed:.2f} m/s, from y = {y0:.2f} m")
    name = f"crossing problem {k}: a corridor crossed by {n} box{'es' if n > 1 else ''}"
    text = header("crossing", k, about, name)
    text += start_goal((0.75, ly / 2, 1.25), (5.25, ly / 2, 1.25))
    text += ["[scene]", f"bounds = {{ min = [0.0, 0.0, 0.0], max = {fmt(CORRIDOR)} }}", ""]
    return "\n".join(text + lines)


def door(k, rng):
    """Door problem k: a wall with a door whose panel slides aside at 1..4 s."""
    lx, ly, lz = DOOR_ROOM
    width, thick, wall_x = 1.0, 0.1, 2.25
    y0 = rng.uniform(0.3, ly - 0.3 - width)  # the door's lower edge
    opens = rng.uniform(1.0, 4.0)
    side = 1 if rng.random() < 0.5 else -1
    centre = (wall_x, y0 + width / 2, lz / 2)
    # The panel overlaps the wall 0.05 m on each side; open, it lies in the wall.
    panel = (thick, width + 0.1, lz)
    shift = (width + 0.1) * side
    opened = (wall_x, centre[1] + shift, lz / 2)
    waypoints = [(0.0, centre), (opens, centre), (opens + 0.5, opened)]
    boxes = [
        ((wall_x - thick / 2, 0.0, 0.0), (wall_x + thick / 2, y0, lz)),
        ((wall_x - thick / 2, y0 + width, 0.0), (wall_x + thick / 2, ly, lz)),
    ]
    about = [
        f"a wall at x = {wall_x} m with a {width} m door at y = {y0:.3f}..{y0 + width:.3f} m; its panel",
        f"slides {'up' if side > 0 else 'down'} y from t = {opens:.3f} s and is open at {opens + 0.5:.3f} s",
    ]
    text = header("door", k, about, f"door problem {k}: a sliding door opening at {opens:.2f} s")
    text += start_goal((0.75, centre[1], 1.0), (3.75, centre[1], 1.0))
    text += ["[scene]", "boxes = ["]
    text += [f"  {{ min = {fmt(a)}, max = {fmt(b)} }}," for a, b in boxes]
    text += ["]", f"bounds = {{ min = [0.0, 0.0, 0.0], max = {fmt(DOOR_ROOM)} }}", ""]
    text += ["[[scene.moving]]", f"box = {{ size = {fmt(panel)} }}"]
    text += path_lines(waypoints, "hold") + [""]
    return "\n".join(text)


def segment_distance(p, a, b):
    """Distance from point p to the segment a-b."""
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    n2 = sum(c * c for c in ab)
    f = 0.0 if n2 == 0 else max(0.0, min(1.0, sum(ab[i] * ap[i] for i in range(3)) / n2))
    return math.dist(p, [a[i] + f * ab[i] for i in range(3)])


def room(k, rng):
    """Room problem k: a sphere on a random loop between the corners."""
    lx, ly, lz = ROOM
    start, goal = (1.0, 1.0, 1.0), (4.0, 4.0, 1.0)
    while True:
        radius = rng.uniform(0.3, 0.6)
        n = rng.randint(3, 5)
        pts = [(rng.uniform(1.0, 4.0), rng.uniform(1.0, 4.0), rng.uniform(0.6, 2.4)) for _ in range(n)]
        ring = pts + [pts[0]]
        keep = radius + 0.6
        near_goal = min(segment_distance(goal, ring[i], ring[i + 1]) for i in range(n))
        if near_goal > keep and math.dist(start, pts[0]) > keep:
            break
    t, waypoints, speeds = 0.0, [], []
    for i, p in enumerate(ring):
        if i > 0:
            speed = rng.uniform(0.5, 2.0)
            speeds.append(speed)
            t += math.dist(p, ring[i - 1]) / speed
        waypoints.append((t, p))
    about = [
        f"a sphere of radius {radius:.3f} m on a loop of {n} waypoints, {t:.2f} s round,",
        f"legs at {', '.join(f'{s:.2f}' for s in speeds)} m/s",
    ]
    text = header("room", k, about, f"room problem {k}: a sphere on a loop of {n} waypoints")
    text += start_goal(start, goal)
    text += ["[scene]", f"bounds = {{ min = [0.0, 0.0, 0.0], max = {fmt(ROOM)} }}", ""]
    text += ["[[scene.moving]]", f"sphere = {radius:.4f}"]
    text += path_lines(waypoints, "loop") + [""]
    return "\n".join(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10, help="problems of each kind")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", help="default assets/bench/moving")
    a = ap.parse_args()
    out = Path(a.out or Path(__file__).resolve().parent.parent / "assets/bench/moving")
    out.mkdir(parents=True, exist_ok=True)
    for kind, make in (("crossing", crossing), ("door", door), ("room", room)):
        rng = random.Random(f"{kind} {a.seed}")
        for k in range(a.count):
            (out / f"{kind}-{k}.toml").write_text(make(k, rng))
    print(f"wrote {3 * a.count} problems to {out}")


if __name__ == "__main__":
    main()
