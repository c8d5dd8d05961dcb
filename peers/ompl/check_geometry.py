#!/usr/bin/env python3
"""Compares quadplan_ompl's collision test with quadplan's own scene code.

Samples random states (position in a box, roll and pitch within 1.2 rad, any
yaw, at rest), asks `quadplan_ompl PROBLEM.json --collision-test` whether the
body touches an obstacle, and `quadplan-cli check` of a one-sample plan
whether it penetrates one, and reports how often they agree. Exit code 1 on
any disagreement.

    peers/ompl/check_geometry.py assets/problems/wall.toml --around 3.4,-0.5,-0.2,4.7,2.5,2.4
    peers/ompl/check_geometry.py assets/problems/room.toml
"""

import argparse
import json
import random
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", type=Path)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--around", help="xmin,ymin,zmin,xmax,ymax,zmax to sample in (default: the bounds)")
    ap.add_argument("--exe", type=Path, default=HERE / "build" / "quadplan_ompl")
    ap.add_argument("--cli", type=Path, default=ROOT / "target" / "release" / "quadplan-cli")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exported = Path(tmp) / "problem.json"
        subprocess.run([str(args.cli), "export-json", str(args.problem), "--out", str(exported)], check=True)
        bounds = json.loads(exported.read_text())["bounds"]
        lo, hi = bounds["min"], bounds["max"]
        if args.around:
            v = [float(x) for x in args.around.split(",")]
            if len(v) != 6:
                sys.exit("--around: six numbers")
            lo, hi = v[:3], v[3:]
        rng = random.Random(args.seed)
        states = [[rng.uniform(lo[k], hi[k]) for k in range(3)]
                  + [rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-3.2, 3.2)] + [0.0] * 6
                  for _ in range(args.samples)]
        peer = subprocess.run([str(args.exe), str(exported), "--collision-test"], check=True,
                              input="".join(" ".join(map(repr, s)) + "\n" for s in states),
                              capture_output=True, text=True).stdout.split()
        plan = Path(tmp) / "plan.json"
        disagree = 0
        for s, p in zip(states, peer):
            plan.write_text(json.dumps({"segments": [{"start": s, "actuators": [0.0] * 4, "duration": 0.0}]}))
            out = subprocess.run([str(args.cli), "check", str(plan), str(args.problem)],
                                 capture_output=True, text=True).stdout
            ours = int(re.search(r"colliding samples\s+(\d+) of", out).group(1)) > 0
            if ours != (p == "1"):
                disagree += 1
                print(f"disagree at {s[:6]}: quadplan {ours}, quadplan_ompl {p == '1'}")
        touching = peer.count("1")
        print(f"{args.problem}: {args.samples - disagree} of {args.samples} agree ({touching} touching)")
        sys.exit(1 if disagree else 0)


if __name__ == "__main__":
    main()
