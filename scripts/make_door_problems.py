#!/usr/bin/env python3
"""Writes assets/bench/doors/door-K.toml, K = 0..N-1: narrow-passage problems.

A room 10 m x 4 m x 3 m with a floor, crossed by three walls (at x = 2.5,
5 and 7.5 m, 0.2 m thick), each with one door 0.9 m wide and 2 m high at a
random place along it; the start is at one end, the goal at the other,
both 1 m above the floor and at rest. The quadrotor is the default one
with a collision sphere whose diameter, with the 0.05 m clearance margin on
both sides, is 10 to 15 cm narrower than the door (radius 0.325 to 0.35 m).
The problems are made from the seed alone (Python's `random.Random(seed)`),
so the same command writes the same files:

    scripts/make_door_problems.py [--count N] [--seed S] [--out DIR] [--body sphere|box]
                                  [--opening door|window] [--slack LO HI]

`--slack LO HI` draws the slack (how much narrower the grown body is than
the opening) uniform in LO..HI m instead of 0.10..0.15; `--slack 0.05 0.05`
writes the family whose doors are 5 cm wider than the grown body
(assets/bench/doors-5cm/).

`--opening window` (default out dirs assets/bench/windows/ and
windows-box/, default slack 0.05..0.15) writes the same room with a square
opening in each wall instead of a door, at a random place along the wall
and a random height (its bottom 0.3 m above the floor or more, its top
0.3 m below the ceiling or more). The body comes first: a sphere of
radius 0.15..0.35 m, or an airframe as below with arm_length 0.15..0.35 m;
the window's side is the grown body's width (2(r + 0.05), or the grown
box's side 2(l + 0.05), more than its grown height h + 0.1) plus the slack,
so it is that much wider than the grown body in both directions.

`--body box` (default out dir assets/bench/doors-box/) writes the same rooms
instead with random airframes whose collision body is the default one, the
box 2l x 2l x h turned with the attitude (no `collision` key). The validity
rule grows that box by the clearance margin on every side (half sides
l + 0.05, l + 0.05, h/2 + 0.05) and tests it exactly against the walls, so
the width it needs in a door is its extent across the door: the grown side
2(l + 0.05) when level and yawed square to the wall (the start's and the
goal's yaw is 0, square to these walls); rolling by phi makes it
2(l + 0.05) cos(phi) + (h + 0.1) sin(phi), yawing by psi
2(l + 0.05)(|cos(psi)| + |sin(psi)|), up to the grown diagonal
2 sqrt(2) (l + 0.05), about 1.1 m, wider than the door. "10 to 15 cm
narrower" is the grown side: arm_length l = (0.9 - slack) / 2 - 0.05 with
slack uniform in 0.10..0.15 m (l = 0.325 to 0.35 m, as the sphere's
radius). Problem K has the same doors and slack as the sphere family's
problem K (same draws from `random.Random(seed)`); the other airframe
values come from a second generator, `random.Random(f"airframe {seed}")`,
uniform in: height 0.08..0.15 m, center_radius 0.10..0.20 m, center_mass
0.8..2.0 kg, rotor_mass 0.05..0.20 kg, k1 and k2 0.8..1.2. No `inertia`
or `max_actuator` key: the planner derives them from these (SPEC's
inertia formula; twice the hover thrust).
"""

import argparse
import random
from pathlib import Path

ROOM = (10.0, 4.0, 3.0)
WALLS_X = (2.5, 5.0, 7.5)
THICK = 0.2
DOOR_W, DOOR_H = 0.9, 2.0
MARGIN = 0.05


def airframe(rng, arm_length):
    """The [quadrotor] keys of a random airframe with the default box body
    of this arm length (its grown side is 2(arm_length + MARGIN))."""
    return {
        "arm_length": arm_length,
        "height": rng.uniform(0.08, 0.15),
        "center_radius": rng.uniform(0.10, 0.20),
        "center_mass": rng.uniform(0.8, 2.0),
        "rotor_mass": rng.uniform(0.05, 0.20),
        "k1": rng.uniform(0.8, 1.2),
        "k2": rng.uniform(0.8, 1.2),
    }


def window_problem(k, rng, frame_rng, slack_range):
    """Window problem k: the body first (a sphere, or an airframe from
    `frame_rng` when given), then each wall's square opening."""
    lx, ly, lz = ROOM
    half = rng.uniform(0.15, 0.35)  # the sphere's radius or the arm length
    slack = rng.uniform(*slack_range)
    side = 2 * (half + MARGIN) + slack
    boxes = [((0.0, 0.0, -0.1), (lx, ly, 0.0))]  # the floor
    windows = []
    for x in WALLS_X:
        y0 = rng.uniform(0.2, ly - 0.2 - side)
        z0 = rng.uniform(0.3, lz - 0.3 - side)
        x0, x1 = x - THICK / 2, x + THICK / 2
        boxes.append(((x0, 0.0, 0.0), (x1, y0, lz)))  # beside the window
        boxes.append(((x0, y0 + side, 0.0), (x1, ly, lz)))  # the other side
        boxes.append(((x0, y0, 0.0), (x1, y0 + side, z0)))  # below it
        boxes.append(((x0, y0, z0 + side), (x1, y0 + side, lz)))  # above it
        windows.append(f"y = {y0:.3f}, z = {z0:.3f}")
    at = "; ".join(windows)
    if frame_rng is None:
        body = [
            f"# A window problem of scripts/make_door_problems.py --opening window (problem {k}):",
            f"# three walls, one square window {side:.4f} m wide each (corners at {at} m),",
            f"# a collision sphere of radius {half:.4f} m: {slack * 100:.1f} cm narrower than the window with the {MARGIN} m margin.",
            f'name = "window problem {k}: three walls with a {side:.3f} m window each"',
            "",
            "[quadrotor]",
            f"collision = {{ sphere = {half:.4f} }}",
            "",
        ]
    else:
        q = airframe(frame_rng, half)
        body = [
            f"# A window problem of scripts/make_door_problems.py --opening window --body box (problem {k}):",
            f"# three walls, one square window {side:.4f} m wide each (corners at {at} m), a random",
            f"# airframe with the default collision box 2l x 2l x h: grown by the {MARGIN} m margin its side is",
            f"# {slack * 100:.1f} cm narrower than the window across and more in height.",
            f'name = "window problem {k} (box body): three walls with a {side:.3f} m window each"',
            "",
            "[quadrotor]",
        ]
        body += [f"{key} = {v:.4f}" for key, v in q.items()]
        body += [""]
    return body + rest(boxes)


def problem(k, rng, frame_rng, slack_range):
    """Door problem k; a box-body airframe from `frame_rng` when given, else the sphere."""
    lx, ly, lz = ROOM
    slack = rng.uniform(*slack_range)
    radius = (DOOR_W - slack) / 2 - MARGIN
    boxes = [((0.0, 0.0, -0.1), (lx, ly, 0.0))]  # the floor
    doors = []
    for x in WALLS_X:
        y0 = rng.uniform(0.2, ly - 0.2 - DOOR_W)
        x0, x1 = x - THICK / 2, x + THICK / 2
        boxes.append(((x0, 0.0, 0.0), (x1, y0, lz)))  # beside the door
        boxes.append(((x0, y0 + DOOR_W, 0.0), (x1, ly, lz)))  # the other side
        boxes.append(((x0, y0, DOOR_H), (x1, y0 + DOOR_W, lz)))  # above it
        doors.append(y0)
    at = ", ".join(f"{d:.3f}" for d in doors)
    if frame_rng is None:
        lines = [
            f"# A door problem of scripts/make_door_problems.py (problem {k}): three walls, one",
            f"# {DOOR_W} m door each (at y = {at} m), a collision sphere",
            f"# of radius {radius:.4f} m: {slack * 100:.1f} cm narrower than the door with the {MARGIN} m margin.",
            f'name = "door problem {k}: three walls with a {DOOR_W} m door each"',
            "",
            "[quadrotor]",
            f"collision = {{ sphere = {radius:.4f} }}",
            "",
        ]
    else:
        q = airframe(frame_rng, (DOOR_W - slack) / 2 - MARGIN)
        side = 2 * (round(q["arm_length"], 4) + MARGIN)
        lines = [
            f"# A door problem of scripts/make_door_problems.py --body box (problem {k}): three walls,",
            f"# one {DOOR_W} m door each (at y = {at} m), a random airframe with the",
            f"# default collision box 2l x 2l x h: grown by the {MARGIN} m margin its side is {side:.4f} m,",
            f"# {(DOOR_W - side) * 100:.1f} cm narrower than the door when level and square to the wall.",
            f'name = "door problem {k} (box body): three walls with a {DOOR_W} m door each"',
            "",
            "[quadrotor]",
        ]
        lines += [f"{key} = {v:.4f}" for key, v in q.items()]
        lines += [""]
    return "\n".join(lines + rest(boxes))


def rest(boxes):
    """The lines after [quadrotor]: the start, the goal and the scene."""
    fmt = lambda v: "[" + ", ".join(f"{c:.3f}" for c in v) + "]"
    lines = [
        "[start]",
        "position = [1.0, 2.0, 1.0]",
        "",
        "[goal]",
        "position = [9.0, 2.0, 1.0]",
        "",
        "[scene]",
        "boxes = [",
    ]
    lines += [f"  {{ min = {fmt(a)}, max = {fmt(b)} }}," for a, b in boxes]
    lines += ["]", f"bounds = {{ min = [0.0, 0.0, 0.0], max = {fmt(ROOM)} }}", ""]
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--body", choices=("sphere", "box"), default="sphere",
                    help="collision body: the sphere, or random airframes with the default box")
    ap.add_argument("--opening", choices=("door", "window"), default="door")
    ap.add_argument("--slack", type=float, nargs=2, metavar=("LO", "HI"),
                    help="the slack's range, m (default 0.10 0.15 for doors, 0.05 0.15 for windows)")
    ap.add_argument("--out", help="default assets/bench/doors, doors-box, doors-5cm, windows or windows-box")
    a = ap.parse_args()
    bench = Path(__file__).resolve().parent.parent / "assets/bench"
    window = a.opening == "window"
    slack = tuple(a.slack or ((0.05, 0.15) if window else (0.10, 0.15)))
    name = "windows" if window else "doors-5cm" if slack == (0.05, 0.05) else "doors"
    out = Path(a.out or bench / (name if a.body == "sphere" else f"{name}-box"))
    rng = random.Random(a.seed)
    frame_rng = random.Random(f"airframe {a.seed}") if a.body == "box" else None
    out.mkdir(parents=True, exist_ok=True)
    for k in range(a.count):
        if window:
            text = "\n".join(window_problem(k, rng, frame_rng, slack))
            (out / f"window-{k}.toml").write_text(text)
        else:
            (out / f"door-{k}.toml").write_text(problem(k, rng, frame_rng, slack))
    print(f"wrote {a.count} problems to {out}")


if __name__ == "__main__":
    main()
