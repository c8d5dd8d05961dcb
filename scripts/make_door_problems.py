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

    scripts/make_door_problems.py [--count N] [--seed S] [--out DIR]
"""

import argparse
import random
from pathlib import Path

ROOM = (10.0, 4.0, 3.0)
WALLS_X = (2.5, 5.0, 7.5)
THICK = 0.2
DOOR_W, DOOR_H = 0.9, 2.0
MARGIN = 0.05


def problem(k, rng):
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
    lines = [
        f"# A door problem of scripts/make_door_problems.py (problem {k}): three walls, one",
        f"# {DOOR_W} m door each (at y = {', '.join(f'{d:.3f}' for d in doors)} m), a collision sphere",
        f"# of radius {radius:.4f} m: {slack * 100:.1f} cm narrower than the door with the {MARGIN} m margin.",
        f'name = "door problem {k}: three walls with a {DOOR_W} m door each"',
        "",
        "[quadrotor]",
        f"collision = {{ sphere = {radius:.4f} }}",
        "",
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
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "assets/bench/doors"))
    a = ap.parse_args()
    rng = random.Random(a.seed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    for k in range(a.count):
        (out / f"door-{k}.toml").write_text(problem(k, rng))
    print(f"wrote {a.count} problems to {out}")


if __name__ == "__main__":
    main()
