#!/usr/bin/env python3
"""Runs OMPL's control planners (peers/ompl/quadplan_ompl) on quadplan problems
and writes the runs as a quadplan bench directory: results.csv with the
columns of `quadplan-cli bench`, and ompl/<problem>.log (OMPL benchmark logs
in the same form as the bench's), so that `quadplan-cli bench merge` puts them
beside quadplan's own rows.

Every plan OMPL returns is re-simulated by `quadplan-cli check` (the adaptive
rk45 simulator): the goal error, largest gap and touching samples columns are
its findings. A run is a success when OMPL reports an exact solution (its goal
region, 0.5 m around the goal position, reached) and the re-simulation finds
no sample touching an obstacle or leaving the bounds, no actuator outside its
limits, and (where `check` certifies the motion between samples) a
certificate. The joint gaps are *not* held to the tolerance for these rows:
OMPL's plans are chains of RK4 steps of 0.02 s, whose integration error
(1e-5 to 1e-3 against the adaptive simulator) is far above 1e-6; the largest
gap column reports it.

    peers/ompl/bench_ompl.py assets/problems/*.toml --seeds 5 --time-limit 5 \\
        --out bench-ompl
    quadplan-cli bench merge bench-quadplan bench-ompl --out merged
"""

import argparse
import concurrent.futures
import datetime
from decimal import Decimal
import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PLANNERS = ["kpiece1", "pdst", "est", "rrt", "sst"]
SIMULATOR = "rk4-0.02"
COLUMNS = ("planner,simulator,problem,seed,status,success,wall_secs,first_plan_secs,solved_secs,"
           "plan_duration_secs,goal_error,max_gap,touching_samples,simulations,peak_memory_mib,timings")
RUN_PROPERTIES = sorted([
    "approximate solution BOOLEAN", "correct solution BOOLEAN", "goal error REAL",
    "graph states INTEGER", "largest gap REAL", "memory REAL", "seed INTEGER",
    "solution length REAL", "solved BOOLEAN", "status ENUM", "time REAL",
    "touching samples INTEGER", "time to first plan REAL",
])
STATUS_VALUES = ["Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
                 "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort"]


def fail(message):
    print(f"bench_ompl: {message}", file=sys.stderr)
    sys.exit(2)


def check(cli, plan, problem):
    """`quadplan-cli check` of a plan: its findings as a dict."""
    out = subprocess.run([str(cli), "check", str(plan), str(problem)],
                         capture_output=True, text=True)
    if out.returncode not in (0, 1):
        fail(f"check of {plan} against {problem} failed: {out.stderr.strip()}")
    found = {}
    patterns = {
        "start": r"^start gap\s+(\S+)",
        "joint": r"^largest joint gap\s+(\S+)",
        "goal": r"^goal gap\s+(\S+)",
        "colliding": r"^colliding samples\s+(\d+) of",
        "actuators": r"^actuators outside\s+(\d+) of",
        "outside": r"^outside bounds\s+(\d+) of",
    }
    for key, pattern in patterns.items():
        m = re.search(pattern, out.stdout, re.MULTILINE)
        if not m:
            fail(f"check of {plan}: no '{key}' line in its report:\n{out.stdout}")
        found[key] = float(m.group(1))
    # A check that certifies the motion between samples says so; one that
    # does not (older quadplan) has no such line.
    m = re.search(r"^certified\s+(\S+)", out.stdout, re.MULTILINE)
    found["certified"] = m is None or m.group(1).startswith("yes")
    return found


def one_run(args, problem, exported, planner, seed, plans_dir):
    stem = problem.stem
    plan = plans_dir / f"{stem}-{planner}-{seed}.json"
    cmd = [str(args.exe), str(exported), "--planner", planner, "--seed", str(seed),
           "--time-limit", str(args.time_limit), "--plan-out", str(plan)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.time_limit + 60)
    except subprocess.TimeoutExpired:
        return row(planner, stem, seed, status="hung", wall=args.time_limit + 60)
    if out.returncode != 0:
        return row(planner, stem, seed, status="error: " + out.stderr.strip().replace(",", ";"),
                   wall=0.0)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    # OMPL's exact solution is its goal region reached (quadplan's
    # `GoalRegion`), not the goal state (`Solved`).
    status = {"exact": "GoalRegion", "approximate": "Approximate", "timeout": "TimeLimit",
              "invalid start": "InvalidStart"}[result["status"]]
    r = row(planner, stem, seed, status=status, wall=result["time"],
            simulations=result["propagation_steps"], memory=result["peak_memory_mib"])
    if "segments" in result and plan.exists():
        c = check(args.cli, plan, problem)
        r["first_plan_secs"] = result["time"]
        r["plan_duration_secs"] = result["duration"]
        r["goal_error"] = c["goal"]
        r["max_gap"] = max(c["start"], c["joint"])
        r["touching_samples"] = int(c["colliding"] + c["outside"])
        if status == "GoalRegion":
            r["solved_secs"] = result["time"]
            r["success"] = r["touching_samples"] == 0 and c["actuators"] == 0 and c["certified"]
    return r


def row(planner, problem, seed, status, wall, simulations=0, memory=None):
    return {"planner": f"ompl-{planner}", "simulator": SIMULATOR, "problem": problem,
            "seed": seed, "status": status, "success": False, "wall_secs": wall,
            "first_plan_secs": None, "solved_secs": None, "plan_duration_secs": None,
            "goal_error": None, "max_gap": None, "touching_samples": None,
            "simulations": simulations, "peak_memory_mib": memory, "timings": ""}


def cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write(COLUMNS + "\n")
        for r in rows:
            f.write(",".join(cell(r[k]) for k in COLUMNS.split(",")) + "\n")


def status_of(r, tolerance):
    """The OMPL status of a row, as quadplan's bench_ompl.rs decides it: a
    plan that reaches only the goal region is approximate (5)."""
    if r["plan_duration_secs"] is not None:
        return 6 if r["status"] == "Solved" else 5
    if r["status"] in ("hung",):
        return 7
    if r["status"].startswith("error") or r["status"] == "InvalidStart":
        return 8
    return 4


def log_value(r, prop, tolerance):
    status = status_of(r, tolerance)
    has_plan = r["plan_duration_secs"] is not None
    boolean = lambda b: "1" if b else "0"
    real = lambda v: "" if v is None else repr(float(v))
    return {
        "approximate solution BOOLEAN": boolean(status == 5) if has_plan else "",
        "correct solution BOOLEAN": (boolean(r["touching_samples"] == 0 and r["max_gap"] <= tolerance)
                                     if r["touching_samples"] is not None else ""),
        "goal error REAL": real(r["goal_error"]),
        "graph states INTEGER": str(r["simulations"]),
        "largest gap REAL": real(r["max_gap"]),
        "memory REAL": real(r["peak_memory_mib"]),
        "seed INTEGER": str(r["seed"]),
        "solution length REAL": real(r["plan_duration_secs"]),
        "solved BOOLEAN": boolean(r["success"]),
        "status ENUM": str(status),
        "time REAL": real(r["wall_secs"]),
        "time to first plan REAL": real(r["first_plan_secs"]),
        "touching samples INTEGER": "" if r["touching_samples"] is None else str(r["touching_samples"]),
    }[prop]


def write_log(path, problem, rows, args, started):
    """An OMPL benchmark log of one problem, in the form quadplan's bench writes."""
    host = re.sub(r"\s", "_", socket.gethostname()) or "UNKNOWN"
    cpu = "unknown"
    try:
        text = Path("/proc/cpuinfo").read_text()
        m = re.search(r"^model name\s*:\s*(.*)$", text, re.MULTILINE)
        cpu = f"model name: {m.group(1).strip() if m else 'unknown'}\n" \
              f"logical processors: {text.count('processor')}\n"
    except OSError:
        pass
    lines = [f"OMPL version {args.ompl_version}", f"Experiment {problem.stem}",
             "1 experiment properties", f"tolerance REAL = {format(Decimal(repr(args.tolerance)), 'f')}",
             f"Running on {host}", f"Starting at {started}", "<<<|",
             "peers/ompl/bench_ompl.py", f"problem: {problem}",
             "planners: " + ",".join(f"ompl-{p}" for p in args.planners),
             f"propagator: RK4, step 0.02 s, 2 to 25 steps per control",
             f"seeds: 0..{args.seeds}", f"time limit: {args.time_limit:g} s", "|>>>",
             "<<<|", cpu.rstrip("\n"), "|>>>", "0 is the random seed",
             f"{args.time_limit:g} seconds per run", "0 MB per run",
             f"{args.seeds} runs per planner",
             f"{sum(r['wall_secs'] for r in rows)} seconds spent to collect the data",
             "1 enum type", "status|" + "|".join(STATUS_VALUES)]
    planners = [p for p in dict.fromkeys(r["planner"] for r in rows)]
    lines.append(f"{len(planners)} planners")
    for p in planners:
        runs = [r for r in rows if r["planner"] == p]
        lines += [f"{p} ({SIMULATOR})", "3 common properties",
                  "goal_radius = 0.5", "propagation_step = 0.02", f"time_limit = {args.time_limit:g}",
                  f"{len(RUN_PROPERTIES)} properties for each run"] + RUN_PROPERTIES
        lines.append(f"{len(runs)} runs")
        for r in runs:
            lines.append("".join(log_value(r, prop, args.tolerance) + "; " for prop in RUN_PROPERTIES))
        lines.append(".")
    path.write_text("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problems", nargs="+", type=Path, help="problem files (TOML)")
    ap.add_argument("--planners", default=",".join(PLANNERS),
                    help="comma-separated, of " + ", ".join(PLANNERS) + " (default: all)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N (default 10)")
    ap.add_argument("--time-limit", type=float, default=5.0, help="seconds per run (default 5)")
    ap.add_argument("--tolerance", type=float, default=1e-6,
                    help="the merged bench's tolerance, for the logs' header (default 1e-6)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--out", type=Path, default=Path("bench-ompl"), help="output directory")
    ap.add_argument("--exe", type=Path, default=HERE / "build" / "quadplan_ompl",
                    help="the quadplan_ompl program (default peers/ompl/build/quadplan_ompl)")
    ap.add_argument("--cli", type=Path, default=ROOT / "target" / "release" / "quadplan-cli",
                    help="quadplan-cli (default target/release/quadplan-cli)")
    ap.add_argument("--ompl-version", default="1.5.2", help="for the logs' version line")
    args = ap.parse_args()
    args.planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    for p in args.planners:
        if p not in PLANNERS:
            fail(f"--planners: unknown planner {p!r} (of {', '.join(PLANNERS)})")
    if args.seeds < 1 or args.time_limit <= 0 or args.jobs < 1:
        fail("--seeds and --jobs must be >= 1, --time-limit > 0")
    for tool, what in ((args.exe, "build it: see peers/ompl/README.md"),
                       (args.cli, "cargo build --release -p quadplan-cli")):
        if not os.access(tool, os.X_OK):
            fail(f"{tool} is not an executable ({what})")
    for problem in args.problems:
        if not problem.is_file():
            fail(f"{problem}: no such problem file")
    started = datetime.datetime.now().isoformat()
    problems_dir, plans_dir = args.out / "problems", args.out / "plans"
    for d in (problems_dir, plans_dir, args.out / "ompl"):
        d.mkdir(parents=True, exist_ok=True)
    exported = {}
    for problem in args.problems:
        target = problems_dir / f"{problem.stem}.json"
        out = subprocess.run([str(args.cli), "export-json", str(problem), "--out", str(target)],
                             capture_output=True, text=True)
        if out.returncode != 0:
            fail(out.stderr.strip())
        exported[problem] = target
    jobs = [(problem, planner, seed) for problem in args.problems for planner in args.planners
            for seed in range(args.seeds)]
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(lambda j: one_run(args, j[0], exported[j[0]], j[1], j[2], plans_dir), jobs))
    write_csv(args.out / "results.csv", rows)
    for problem in args.problems:
        write_log(args.out / "ompl" / f"{problem.stem}.log", problem,
                  [r for r in rows if r["problem"] == problem.stem], args, started)
    solved = sum(r["success"] for r in rows)
    print(f"{len(rows)} runs, {solved} successful; wrote {args.out}/results.csv and {args.out}/ompl/")


if __name__ == "__main__":
    main()
