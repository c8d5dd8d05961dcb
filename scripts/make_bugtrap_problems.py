#!/usr/bin/env python3
"""Writes assets/bench/bugtraps/bugtrap-K.{toml,obj}, K = 0..N-1: bugtraps.

Each problem is a closed cubic shell floating in its bounds, with one
square exit in one of its four side faces; the start is at rest at the
shell's centre, the goal at rest outside, 0.75 m beyond the face opposite
the exit, so the way out runs away from the goal and back around the shell.
The shell is one closed, consistently wound triangle mesh (OBJ): the outer
cube, the inner cube (the cavity, wound inward) and the exit's tunnel,
every edge shared by exactly two triangles, so quadplan reads it as a solid.

Drawn from `random.Random(seed)`, uniform: the shell's outer side 1.6..2.4 m,
its wall 0.08..0.15 m thick, a collision sphere of radius 0.10..0.25 m, the
exit face (+x, -x, +y or -y), the exit's side (the grown sphere's diameter,
2(r + 0.05), plus a slack of 0.05..0.15 m) and its centre on the face (the
hole kept 0.05 m or more inside the cavity's face). The bounds are the
shell's box grown by 1.5 m on every side. So the same command writes the
same files:

    scripts/make_bugtrap_problems.py [--count N] [--seed S] [--out DIR]
"""

import argparse
import random
from pathlib import Path

MARGIN = 0.05
AROUND = 1.5


class Mesh:
    def __init__(self):
        self.vertices, self.index, self.triangles = [], {}, []

    def vertex(self, p):
        key = tuple(round(c, 6) for c in p)
        if key not in self.index:
            self.index[key] = len(self.vertices)
            self.vertices.append(key)
        return self.index[key]

    def quad(self, corners, normal):
        """A planar convex quad (corners in cyclic order) as two triangles
        wound so that their normal points along `normal`."""
        a, b, c, d = corners
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        if sum(n[i] * normal[i] for i in range(3)) < 0:
            a, b, c, d = d, c, b, a
        ids = [self.vertex(p) for p in (a, b, c, d)]
        self.triangles += [(ids[0], ids[1], ids[2]), (ids[0], ids[2], ids[3])]

    def obj(self, header):
        lines = [f"# {h}" for h in header]
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in self.vertices]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in self.triangles]
        return "\n".join(lines) + "\n"


def square(centre, axis, half, offset=(0.0, 0.0)):
    """The corners, in cyclic order, of a square normal to `axis` (0, 1, 2)
    centred at `centre` shifted by `offset` along the other two axes."""
    u, v = [k for k in range(3) if k != axis]
    out = []
    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        p = list(centre)
        p[u] += offset[0] + su * half
        p[v] += offset[1] + sv * half
        out.append(p)
    return out


def face(mesh, centre, axis, half, normal, hole=None):
    """A square face; with `hole` = (offset, half side) a square frame
    around that hole, as four trapezoids."""
    outer = square(centre, axis, half)
    if hole is None:
        mesh.quad(outer, normal)
        return
    inner = square(centre, axis, hole[1], hole[0])
    for i in range(4):
        j = (i + 1) % 4
        mesh.quad([outer[i], outer[j], inner[j], inner[i]], normal)


def shell(c, side, wall, exit_axis, exit_sign, hole):
    """The shell's mesh: a cube of `side` around `c`, its cavity `wall`
    inside, the exit through the face at `exit_sign` along `exit_axis`."""
    mesh = Mesh()
    for half, outward in ((side / 2, 1.0), (side / 2 - wall, -1.0)):
        for axis in range(3):
            for sign in (-1.0, 1.0):
                centre = list(c)
                centre[axis] += sign * half
                normal = [0.0, 0.0, 0.0]
                normal[axis] = sign * outward
                at_exit = axis == exit_axis and sign == exit_sign
                face(mesh, centre, axis, half, normal, hole if at_exit else None)
    # The tunnel between the outer and the inner hole, walls facing in.
    centre_out, centre_in = list(c), list(c)
    centre_out[exit_axis] += exit_sign * side / 2
    centre_in[exit_axis] += exit_sign * (side / 2 - wall)
    outer = square(centre_out, exit_axis, hole[1], hole[0])
    inner = square(centre_in, exit_axis, hole[1], hole[0])
    axis_point = lambda i: [
        (outer[0][k] + outer[2][k]) / 2 if k != exit_axis else outer[i][k] for k in range(3)
    ]
    for i in range(4):
        j = (i + 1) % 4
        mid = [(outer[i][k] + outer[j][k]) / 2 for k in range(3)]
        toward_axis = [axis_point(i)[k] - mid[k] for k in range(3)]
        mesh.quad([outer[i], outer[j], inner[j], inner[i]], toward_axis)
    return mesh


def problem(k, rng):
    side = rng.uniform(1.6, 2.4)
    wall = rng.uniform(0.08, 0.15)
    radius = rng.uniform(0.10, 0.25)
    exit_axis, exit_sign = rng.choice([(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)])
    hole_half = (2 * (radius + MARGIN) + rng.uniform(0.05, 0.15)) / 2
    room = side / 2 - wall - hole_half - 0.05
    offset = (rng.uniform(-room, room), rng.uniform(-room, room))
    c = [side / 2 + AROUND] * 3
    mesh = shell(c, side, wall, exit_axis, exit_sign, (offset, hole_half))
    goal = list(c)
    goal[exit_axis] -= exit_sign * (side / 2 + 0.75)
    face_name = ("+" if exit_sign > 0 else "-") + "xyz"[exit_axis]
    slack = 2 * hole_half - 2 * (radius + MARGIN)
    what = (
        f"a {side:.3f} m shell, walls {wall:.3f} m thick, a {2 * hole_half:.4f} m "
        f"square exit in its {face_name} face"
    )
    obj = mesh.obj([f"scripts/make_bugtrap_problems.py, bugtrap {k}: {what}."])
    fmt = lambda v: "[" + ", ".join(f"{x:.3f}" for x in v) + "]"
    extent = side + 2 * AROUND
    toml = "\n".join(
        [
            f"# A bugtrap of scripts/make_bugtrap_problems.py (problem {k}): {what};",
            f"# a collision sphere of radius {radius:.4f} m, {slack * 100:.1f} cm narrower than the exit with the",
            f"# {MARGIN} m margin. The start is at the shell's centre, the goal beyond the opposite face.",
            f'name = "bugtrap problem {k}: a closed shell with one {2 * hole_half:.3f} m exit"',
            "",
            "[quadrotor]",
            f"collision = {{ sphere = {radius:.4f} }}",
            "",
            "[start]",
            f"position = {fmt(c)}",
            "",
            "[goal]",
            f"position = {fmt(goal)}",
            "",
            "[scene]",
            f'file = "bugtrap-{k}.obj"',
            f"bounds = {{ min = [0.0, 0.0, 0.0], max = {fmt([extent] * 3)} }}",
            "",
        ]
    )
    return toml, obj


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", help="default assets/bench/bugtraps")
    a = ap.parse_args()
    out = Path(a.out or Path(__file__).resolve().parent.parent / "assets/bench/bugtraps")
    out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(a.seed)
    for k in range(a.count):
        toml, obj = problem(k, rng)
        (out / f"bugtrap-{k}.toml").write_text(toml)
        (out / f"bugtrap-{k}.obj").write_text(obj)
    print(f"wrote {a.count} problems to {out}")


if __name__ == "__main__":
    main()
