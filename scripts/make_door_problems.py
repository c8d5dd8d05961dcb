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


def airframe(rng, slack):
    """The [quadrotor] keys of a random airframe with the default box body
    whose grown side 2(l + MARGIN) is `slack` narrower than the door."""
    return {
        "arm_length": (DOOR_W - slack) / 2 - MARGIN,
        "height": rng.uniform(0.08, 0.15),
        "center_radius": rng.uniform(0.10, 0.20),
        "center_mass": rng.uniform(0.8, 2.0),
        "rotor_mass": rng.uniform(0.05, 0.20),
        "k1": rng.uniform(0.8, 1.2),
        "k2": rng.uniform(0.8, 1.2),
    }


def problem(k, rng, frame_rng=None):
    """Problem k; a box-body airframe from `frame_rng` when given, else the sphere."""
    lx, ly, lz = ROOM
    slack = rng.uniform(0.10, 0.15)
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
    fmt = lambda v: "[" + ", ".join(f"{c:.3f}" for c in v) + "]"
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
        q = airframe(frame_rng, slack)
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
    lines += [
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
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--body", choices=("sphere", "box"), default="sphere",
                    help="collision body: the sphere, or random airframes with the default box")
    ap.add_argument("--out", help="default assets/bench/doors (sphere) or assets/bench/doors-box (box)")
    a = ap.parse_args()
    bench = Path(__file__).resolve().parent.parent / "assets/bench"
    out = Path(a.out or bench / ("doors" if a.body == "sphere" else "doors-box"))
    rng = random.Random(a.seed)
    frame_rng = random.Random(f"airframe {a.seed}") if a.body == "box" else None
    out.mkdir(parents=True, exist_ok=True)
    for k in range(a.count):
        (out / f"door-{k}.toml").write_text(problem(k, rng, frame_rng))
    print(f"wrote {a.count} problems to {out}")


if __name__ == "__main__":
    main()
