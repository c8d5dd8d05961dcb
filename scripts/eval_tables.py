#!/usr/bin/env python3
"""The tables of docs/evaluation.md, made from the benches' raw data.

scripts/evaluate.sh runs the benches and calls this script; it can also be
run on its own to re-make tables from the data already under
docs/evaluation/ (Python 3, standard library only):

    scripts/eval_tables.py write [--only NAME[,NAME]] [--doc FILE]
    scripts/eval_tables.py stamp NAME --commit C --dirty 0|1 --start EPOCH \\
        --load-start L --seeds N
    scripts/eval_tables.py check [--only NAME[,NAME]]
    scripts/eval_tables.py list

Every table sits in docs/evaluation.md between two marker comments,

    <!-- evaluate.sh: NAME -->
    ...
    <!-- /evaluate.sh: NAME -->

and `write` replaces only what is between them: one stamp line (the commit,
date and machine the data were made on), the table, and the figures the
document's readings quote, computed from the same data. The tables and
their data (paths relative to the repository root):

    results    docs/evaluation/results.csv (quadplan-cli bench, merged)
    ompl       docs/evaluation/ompl-peer/results.csv (ours and bench_ompl.py)
    dynobench  docs/evaluation/dynobench/results.csv (quadplan-cli bench)
    doors      docs/evaluation/doors/results.csv and the other passage
               families' folders (quadplan-cli bench)
    moving     docs/evaluation/moving/results.csv (quadplan-cli bench)
    limits     docs/evaluation/limits/limit-peaks.txt (scripts/limit-peaks.sh)
    overshoot  docs/evaluation/overshoot/overshoot.md (bench overshoot --out)
    maps       docs/evaluation/maps/seed-*.txt (quadplan-map-bench under
               /usr/bin/time -v)

Figures that README.md and the readings of docs/evaluation.md quote in
their sentences sit between inline markers,

    <!-- fig TABLE/KEY -->0.033 s<!-- /fig -->

and `write` puts in each the figure its table's maker computed from the
same data (every figure is kept in docs/evaluation/figures.json, which
tests/docs.rs compares each marked figure with), so a sentence cannot
quote a figure other than its table's.

`stamp` records how a table's data were made (evaluate.sh calls it after
each bench) in docs/evaluation/stamps.json; a table whose data have no
record there is stamped with the git commit that last changed its data
file ("from the committed data of ...").
"""

import argparse
import csv
import datetime
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EVAL = ROOT / "docs" / "evaluation"
STAMPS = EVAL / "stamps.json"

# name: (data file or glob, relative to docs/evaluation; seeds of a full run)
TABLES = {
    "results": ("results.csv", 10),
    "ompl": ("ompl-peer/results.csv", 5),
    "dynobench": ("dynobench/results.csv", 10),
    "improve": ("improve/results.csv", 10),
    "doors": ("doors/results.csv", 10),
    "moving": ("moving/results.csv", 3),
    "limits": ("limits/limit-peaks.txt", 10),
    "overshoot": ("overshoot/overshoot.md", 3),
    "maps": ("maps/seed-*.txt", 3),
}

# iDb-A*'s final published table (T-RO version, arXiv 2311.03553: 20 runs x
# 120 s on one core of an i9-14900KF): median time to the first solution (s),
# cost of the first and the final solution (s), the best final cost of any
# planner there (s). Published constants: a rerun does not change them.
IDBASTAR = {
    "empty_0_easy": (0.1, 1.4, 1.0, 1.0),
    "empty_1_easy": (0.3, 2.3, 1.4, 1.2),
    "quad_one_obs": (0.9, 6.7, 3.2, 3.2),
    "recovery": (0.5, 5.6, 2.6, 2.6),
    "recovery_with_obs": (0.6, 5.7, 3.6, 3.2),
    "window": (1.5, 4.4, 2.5, 2.5),
}

# What the runs behind the committed data were, for the stamp of a table
# re-made from them (keyed by table and the commit that last changed its
# data file; a new run's data carry their own record in stamps.json).
COMMITTED_NOTES = {
    ("results", "2f88f36"): "10 seeds, 5 s, 2 threads per run, every planner's "
    "defaults, on the seven problems of that day; the global-local rows rerun minutes "
    "after the first full run, after a fix to its rounds; the 2-core machine "
    "shared with other builds",
    ("ompl", "540ab45"): "5 seeds, 5 s; global-local 2 threads per run at 21:47:52–21:48:06 "
    "UTC at load 3.6, then OMPL two single-threaded runs at a time at 21:48–21:56 UTC "
    "at load 3.7 rising to 6; global-local as before the SQP on its structure (issue 10)",
    ("dynobench", "0008b8b"): "runs of 2026-12-17 23:04 UTC at the commit after 5f47b44, "
    "10 seeds, 30 s, 2 threads, the 2-core machine at load average about 9 (three "
    "other builds beside it)",
}

FIGURES_JSON = EVAL / "figures.json"
FIGURE_DOCS = (ROOT / "README.md", ROOT / "docs" / "evaluation.md")
FIGURE_MARK = re.compile(r"<!-- fig ([a-z0-9_./+-]+) -->(.*?)<!-- /fig -->", re.S)
# The figures the table makers computed in this run, by "TABLE/KEY".
FIGURES = {}


def figure(table, key, text):
    """Records `text` as the figure TABLE/KEY and returns it."""
    FIGURES[f"{table}/{key}"] = text
    return text


MARK_OPEN = "<!-- evaluate.sh: {} -->"
MARK_CLOSE = "<!-- /evaluate.sh: {} -->"
DASH = "–"


def fail(message):
    print(f"eval_tables: {message}", file=sys.stderr)
    sys.exit(2)


# ------------------------------------------------------------ numbers


def quantile(sorted_values, q):
    """Linear interpolation between closest ranks (as `quadplan-cli bench`)."""
    if not sorted_values:
        return None
    pos = q * (len(sorted_values) - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    return sorted_values[lo] + (sorted_values[hi] - sorted_values[lo]) * (pos - lo)


def median(values):
    return quantile(sorted(values), 0.5)


def rust_e(x):
    """Rust's `{:.1e}`: 9.3e-8, 0.0e0, 1.1e0."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def sci(x, digits=2):
    """Scientific with `digits` significant figures, Rust-style exponent: 1.8e-4."""
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def secs(x):
    """Seconds: three decimals below 1 s, else three significant figures."""
    if x < 1:
        return f"{x:.3f}"
    return f"{x:.{max(0, 2 - math.floor(math.log10(x)))}f}"


def sig2(x):
    """Two significant figures, for ratios: 8.3, 18, 1600."""
    if x <= 0 or not math.isfinite(x):
        return str(x)
    digits = 1 - math.floor(math.log10(x))
    value = round(x, digits)
    return f"{value:.{max(0, digits)}f}"


def count(x):
    """A count of simulations: 3.9 k, 48 k, 1.3 M."""
    if x >= 1e6:
        return f"{x / 1e6:.1f} M"
    if x >= 1e4:
        return f"{x / 1e3:.0f} k"
    if x >= 1e3:
        return f"{x / 1e3:.1f} k"
    return f"{x:.0f}"


def span(values, fmt):
    """min–max of values, or the one value when they print the same."""
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return lo if lo == hi else f"{lo}–{hi}"


def plain(x):
    """A limit as given: 4, 5.657, 0.61."""
    return f"{x:.3f}".rstrip("0").rstrip(".")


# ------------------------------------------------------------ bench rows


def read_rows(path):
    if not path.is_file():
        fail(f"{path.relative_to(ROOT)}: missing (run scripts/evaluate.sh for this table)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["ok"] = r["success"] == "true"
        for key in ("first_plan_secs", "solved_secs", "plan_duration_secs", "goal_error", "max_gap"):
            r[key] = float(r[key]) if r[key] not in ("", None) else None
        r["simulations"] = float(r["simulations"])
        r["touching_samples"] = int(r["touching_samples"] or 0)
        r["sqp_iterations"] = [int(n) for n in (r.get("sqp_iterations") or "").split(";") if n]
        # A column newer than the file reads as absent (as `counts` does).
        waiting = r.get("waiting_secs")
        r["waiting_secs"] = float(waiting) if waiting not in ("", None) else None
    return rows


def iterations(rows):
    """Every local search's SQP iterations over the rows, sorted."""
    return sorted(n for r in rows for n in r["sqp_iterations"])


def groups(rows, key):
    """Rows grouped by key(row), in first-seen order."""
    out = {}
    for r in rows:
        out.setdefault(key(r), []).append(r)
    return out


def solved_at(r):
    """Time to the first plan within tolerance; for a successful run whose
    row has none (a goal-region plan the bench did not mark), its first plan."""
    return r["solved_secs"] if r["solved_secs"] is not None else r["first_plan_secs"]


def times(rows):
    return sorted(solved_at(r) for r in rows if r["ok"] and solved_at(r) is not None)


def durations(rows):
    return sorted(r["plan_duration_secs"] for r in rows if r["ok"] and r["plan_duration_secs"] is not None)


def breakdown(rows):
    """Median of each timing over the runs that report it, as `bench` does."""
    parts = {}
    for r in rows:
        for kv in (r.get("timings") or "").split(";"):
            if "=" in kv:
                k, v = kv.split("=", 1)
                try:
                    parts.setdefault(k, []).append(float(v))
                except ValueError:
                    pass
    return {k: median(v) for k, v in sorted(parts.items())}


def bench_table(rows):
    """The table of `quadplan-cli bench`'s summary.md, from its results.csv."""
    fmt = lambda v: DASH if v is None else f"{v:.3f} s"
    fmt_e = lambda v: DASH if v is None else rust_e(v)
    lines = [
        "| planner | simulator | problem | runs | success | median time | p90 time | worst time "
        "| median plan duration | median goal error | median largest gap | median simulations "
        "| median SQP iterations per local search "
        "| QPs by solver: active set / interior point / Clarabel |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (planner, simulator, problem), rs in groups(
            rows, lambda r: (r["planner"], r["simulator"], r["problem"])).items():
        ok = [r for r in rs if r["ok"]]
        t = times(rs)
        sims = quantile(sorted(r["simulations"] for r in rs), 0.5)
        its = quantile(iterations(rs), 0.5)
        lines.append(
            f"| {planner} | {simulator} | {problem} | {len(rs)} | {100 * len(ok) / len(rs):.0f}% "
            f"| {fmt(quantile(t, 0.5))} | {fmt(quantile(t, 0.9))} | {fmt(t[-1] if t else None)} "
            f"| {fmt(quantile(durations(rs), 0.5))} "
            f"| {fmt_e(quantile(sorted(r['goal_error'] for r in rs if r['goal_error'] is not None), 0.5))} "
            f"| {fmt_e(quantile(sorted(r['max_gap'] for r in rs if r['max_gap'] is not None), 0.5))} "
            f"| {DASH if sims is None else f'{sims:.0f}'} "
            f"| {DASH if its is None else f'{its:.0f}'} | {qp_solvers(rs)} |")
    return lines


def qp_solvers(rows):
    """The rows' QPs by solver, summed (active set / interior point /
    Clarabel), as bench's summary.md has them; a dash where none counted."""
    sums, seen = {"qp_active_set": 0, "qp_interior": 0, "qp_clarabel": 0}, False
    for r in rows:
        for kv in (r.get("counts") or "").split(";"):
            k, _, v = kv.partition("=")
            if k in sums and v.isdigit():
                sums[k] += int(v)
                seen = True
    if not seen:
        return DASH
    return " / ".join(str(sums[k]) for k in ("qp_active_set", "qp_interior", "qp_clarabel"))


# ------------------------------------------------------------ the tables


def table_results(data):
    rows = read_rows(data)
    out = bench_table(rows)
    by_planner = groups(rows, lambda r: (r["planner"], r["simulator"]))
    out += [
        "",
        "Over all problems, per planner (the figures the readings below quote):",
        "",
        "| planner | simulator | successes | median time, per problem | worst time | median plan "
        "duration, per problem | median goal error of its successes | median simulations per run "
        "| where the time goes (median over runs, s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (planner, simulator), rs in by_planner.items():
        per = groups(rs, lambda r: r["problem"])
        med = {p: quantile(times(v), 0.5) for p, v in per.items()}
        solved = {p: m for p, m in med.items() if m is not None}
        none = [p for p, m in med.items() if m is None]
        ok = [r for r in rs if r["ok"]]
        cell = f"{len(ok)}/{len(rs)} ({100 * len(ok) / len(rs):.0f}%)"
        run = f"{planner}.{simulator}"
        figure("results", f"{run}.successes", f"{len(ok)}/{len(rs)}")
        figure("results", f"{run}.success-share", f"{100 * len(ok) / len(rs):.0f}%")
        if solved:
            figure("results", f"{run}.medians",
                   f"{min(solved.values()):.3f}–{max(solved.values()):.3f} s")
        wall = per.get("wall", [])
        if quantile(times(wall), 0.5) is not None:
            figure("results", f"{run}.wall-median", f"{quantile(times(wall), 0.5):.3f} s")
        if quantile(iterations(wall), 0.5) is not None:
            figure("results", f"{run}.wall-iterations", f"{quantile(iterations(wall), 0.5):.0f}")
        if none and len(none) > len(solved):
            cell += "; only on " + ", ".join(solved)
        elif none:
            cell += "; none on " + ", ".join(none)
        if solved:
            lo, hi = min(solved, key=solved.get), max(solved, key=solved.get)
            spread = f"{solved[lo]:.3f} s ({lo}) to {solved[hi]:.3f} s ({hi})"
        else:
            spread = DASH
        worst = times(rs)[-1] if times(rs) else None
        dur = [quantile(durations(v), 0.5) for v in per.values()]
        dur = [d for d in dur if d is not None]
        goals = [r["goal_error"] for r in ok if r["goal_error"] is not None]
        parts = breakdown(rs)
        total = parts.pop("total", None)
        spent = ", ".join(f"{k} {v:.3f}" for k, v in sorted(parts.items(), key=lambda kv: -kv[1]))
        if total is not None:
            spent = f"{spent} (total {total:.3f})" if spent else f"total {total:.3f}"
        out.append(
            f"| {planner} | {simulator} | {cell} | {spread} | "
            f"{DASH if worst is None else f'{worst:.3f} s'} | "
            f"{f'{min(dur):.3f}–{max(dur):.3f} s' if dur else DASH} | "
            f"{rust_e(median(goals)) if goals else DASH} | "
            f"{count(median([r['simulations'] for r in rs]))} | {spent or DASH} |")
    notes = []
    gl = by_planner.get(("global-local", "rk45"))
    sqp = by_planner.get(("rrt+sqp", "rk45"))
    if gl and sqp:
        g, s = groups(gl, lambda r: r["problem"]), groups(sqp, lambda r: r["problem"])
        ratio = {}
        shorter, longer, same = [], [], []
        for p in g:
            tg, ts = quantile(times(g[p]), 0.5), quantile(times(s.get(p, [])), 0.5)
            if tg and ts:
                ratio[p] = ts / tg
            dg, ds = quantile(durations(g[p]), 0.5), quantile(durations(s.get(p, [])), 0.5)
            if dg is not None and ds is not None:
                kind = same if f"{ds:.2f}" == f"{dg:.2f}" else shorter if ds < dg else longer
                kind.append(f"{p} ({ds:.2f} against {dg:.2f} s)")
        if ratio:
            lo, hi = min(ratio, key=ratio.get), max(ratio, key=ratio.get)
            sims = median([r["simulations"] for r in sqp]) / median([r["simulations"] for r in gl])
            notes.append(
                f"- *rrt+sqp against global-local* (rk45): median time {sig2(ratio[lo])}× ({lo}) "
                f"to {sig2(ratio[hi])}× ({hi}) global-local's; {sig2(sims)}× its median "
                f"simulations per run; its median plan duration shorter on {len(shorter)} of "
                f"{len(shorter) + len(longer) + len(same)} problems"
                + (f": {', '.join(shorter)}" if shorter else "")
                + (f"; longer on {', '.join(longer)}" if longer else "")
                + (f"; the same on {', '.join(same)}" if same else "") + ".")
    rk4 = by_planner.get(("global-local", "rk4"))
    if rk4:
        bad = [r for r in rk4 if not r["ok"]]
        line = (f"- *rk4:* {len(rk4) - len(bad)} of global-local's {len(rk4)} runs with rk4 end in a "
                f"plan that passes the check with the adaptive rk45 simulator at 1e-6")
        if bad:
            gap = lambda r: DASH if r["max_gap"] is None else sci(r["max_gap"], 3)
            line += "; not: " + ", ".join(
                f"{r['problem']} seed {r['seed']} (largest gap {gap(r)})" for r in bad)
        notes.append(line + ".")
    if gl:
        wall = quantile(times([r for r in gl if r["problem"] == "wall"]), 0.5)
        if wall:
            notes.append(
                f"- *The earlier tool:* its 413 s on the wall task (tolerance 0.1, positions only) "
                f"is {sig2(413 / wall)}× global-local's median here ({wall:.3f} s, tolerance "
                f"1e-6 on all 12 variables).")
    if notes:
        out += [""] + notes
    return out


def table_ompl(data):
    rows = read_rows(data)
    planners = list(groups(rows, lambda r: r["planner"]))
    ours = [p for p in planners if not p.startswith("ompl-")]
    theirs = [p for p in planners if p.startswith("ompl-")]
    order = ours + theirs
    problems = list(groups(rows, lambda r: r["problem"]))
    cells = groups(rows, lambda r: (r["problem"], r["planner"]))
    head = [f"{p} (exact goal, 1e-6)" if p == "global-local" else p for p in order]
    out = ["| problem | " + " | ".join(head) + " |", "|---" * (len(order) + 1) + "|"]
    med = {}
    for problem in problems:
        line = [problem]
        for p in order:
            rs = cells.get((problem, p), [])
            t = times(rs)
            med[(problem, p)] = quantile(t, 0.5)
            line.append(f"{len(t)}/{len(rs)}" + (f", {quantile(t, 0.5):.2f} s" if t else ""))
        out.append("| " + " | ".join(line) + " |")
    totals = []
    for p in order:
        rs = [r for r in rows if r["planner"] == p]
        totals.append(f"{sum(r['ok'] for r in rs)}/{len(rs)}")
    out.append("| all | " + " | ".join(totals) + " |")

    om = [r for r in rows if r["planner"] in theirs]
    gl = [r for r in rows if r["planner"] == "global-local"]
    if not om or not gl:
        return out
    reached = [r for r in om if r["status"] == "GoalRegion"]
    ok = [r for r in om if r["ok"]]
    figure("ompl", "ompl.goal-region", f"{len(reached)} of {len(om)}")
    figure("ompl", "global-local.exact", f"{sum(r['ok'] for r in gl)} of {len(gl)}")
    figure("ompl", "problems", f"{len(problems)}")
    touching = sum(1 for r in reached if not r["ok"] and r["touching_samples"] > 0)
    notes = [
        "",
        "The figures the reading quotes:",
        "",
        f"- *Goal region:* OMPL's planners reached theirs in {len(reached)} of {len(om)} runs; "
        f"{len(ok)} of those pass the re-simulation"
        + (f" ({touching} {'touches' if touching == 1 else 'touch'} an obstacle when "
           f"re-simulated)" if touching else "") + ".",
    ]
    if ok:
        gaps = [r["max_gap"] for r in ok if r["max_gap"] is not None]
        notes.append(
            f"- *Precision:* over OMPL's successful runs, the plan's end a median {median([r['goal_error'] for r in ok]):.2g} "
            f"(max norm over the state) from the goal state, against global-local's "
            f"{rust_e(median([r['goal_error'] for r in gl if r['goal_error'] is not None]))}; "
            f"joints, re-simulated, a median {sci(median(gaps))} apart ({sci(min(gaps))} to "
            f"{sci(max(gaps))}); a median plan duration of {median(durations(ok)):.2g} s, against "
            f"global-local's {min(durations(gl)):.2g}–{max(durations(gl)):.2g} s.")
    notes.append(
        f"- *Propagation:* per run (median), OMPL {count(median([r['simulations'] for r in om]))} RK4 "
        f"steps of 0.02 s; global-local {count(median([r['simulations'] for r in gl]))} "
        f"simulated segments.")
    ratios = {}
    for problem in problems:
        ours_t = med.get((problem, "global-local"))
        for p in theirs:
            t = med.get((problem, p))
            if ours_t and t:
                ratios[(problem, p)] = t / ours_t
    above = {k: v for k, v in ratios.items() if v >= 1}
    below = {k: v for k, v in ratios.items() if v < 1}
    if above:
        lo, hi = min(above, key=above.get), max(above, key=above.get)
        line = (f"- *Medians:* an OMPL planner's median over its successes, against global-local's median on "
                f"the same problem: {sig2(above[lo])}× ({lo[1]} on {lo[0]}) to {sig2(above[hi])}× "
                f"({hi[1]} on {hi[0]})")
        if below:
            line += "; below ours: " + ", ".join(
                f"{p} on {problem} ({med[(problem, p)]:.2f} against {med[(problem, 'global-local')]:.2f} s)"
                for (problem, p) in below)
        notes.append(line + ".")
    beat = []
    for problem in problems:
        ours_fast = times(cells.get((problem, "global-local"), []))
        if not ours_fast:
            continue
        quick = [f"{p} {times(cells[(problem, p)])[0]:.3f} s" for p in theirs
                 if times(cells.get((problem, p), [])) and times(cells[(problem, p)])[0] < ours_fast[0]]
        if quick:
            beat.append(f"{problem} ({', '.join(quick)}; ours {ours_fast[0]:.3f} s)")
    notes.append("- *Fastest runs:* OMPL runs faster than global-local's fastest on the same problem: "
                 + ("; ".join(beat) if beat else "none") + ".")
    return out + notes


def table_dynobench(data):
    rows = read_rows(data)
    rows = [r for r in rows if r["planner"] == "global-local"]
    out = [
        "| problem | ours: success | ours: median / worst time to a certified plan at 1e-6 | ours: "
        "median plan duration | iDb-A*: median time to first solution | iDb-A*: cost of first / "
        "final solution | best final cost of any planner there |",
        "|---|---|---|---|---|---|---|",
    ]
    ratios = []
    lengths = []
    for problem, rs in groups(rows, lambda r: r["problem"]).items():
        t = times(rs)
        d = quantile(durations(rs), 0.5)
        idb = IDBASTAR.get(problem)
        ok = len(t)
        ours = f"{secs(quantile(t, 0.5))} / {secs(t[-1])} s" if t else DASH
        theirs = (f"{idb[0]} s | {idb[1]} / {idb[2]} s | {idb[3]} s" if idb
                  else f"{DASH} | {DASH} | {DASH}")
        out.append(f"| {problem} | {ok}/{len(rs)} | {ours} | "
                   f"{DASH if d is None else secs(d) + ' s'} | {theirs} |")
        if idb and t:
            m = quantile(t, 0.5)
            ratios.append(f"{problem} {sig2(idb[0] / m)}× below" if m < idb[0]
                          else f"{problem} {sig2(m / idb[0])}× above")
        if idb and d is not None:
            lengths.append(f"{problem} {secs(d)} against {idb[1]} / {idb[2]} s")
    notes = []
    if ratios:
        notes.append("- *Times:* our median time against iDb-A*'s published median time to a first "
                     "solution: " + ", ".join(ratios) + ".")
    if lengths:
        notes.append("- *Durations:* our median plan duration against iDb-A*'s first / final solution: "
                     + ", ".join(lengths) + ".")
    return out + ([""] + notes if notes else [])


def table_improve(data):
    """The anytime runs on the dynobench problems: the first exact plan's
    time and the final flight, p10 / p50 / p90, against iDb-A*'s figures."""
    rows = [r for r in read_rows(data) if r["planner"] == "global-local"]
    p3 = lambda v: DASH if not v else " / ".join(secs(quantile(v, q)) for q in (0.1, 0.5, 0.9))
    out = [
        "| problem | success | time to the first exact plan, p10 / p50 / p90 (s) | iDb-A*: median "
        "time to first solution (s) | flight after 10 s of improvement, p10 / p50 / p90 (s) | best "
        "published median final cost (s) | SQP iterations per local search, median |",
        "|---|---|---|---|---|---|---|",
    ]
    verdicts_t, verdicts_d, all_its = [], [], []
    for problem, rs in groups(rows, lambda r: r["problem"]).items():
        t, d = times(rs), durations(rs)
        its = iterations(rs)
        all_its += its
        idb = IDBASTAR.get(problem)
        if t:
            figure("improve", f"{problem}.first-median", secs(quantile(t, 0.5)))
        if d:
            figure("improve", f"{problem}.flight-median", secs(quantile(d, 0.5)))
        out.append(f"| {problem} | {len(t)}/{len(rs)} | {p3(t)} | {idb[0] if idb else DASH} | {p3(d)} "
                   f"| {idb[3] if idb else DASH} | {DASH if not its else f'{median(its):.0f}'} |")
        if idb and t:
            m = quantile(t, 0.5)
            verdicts_t.append(f"{problem} {secs(m)} ≤ {idb[0]}" if m <= idb[0]
                              else f"{problem} {secs(m)} > {idb[0]} ({sig2(m / idb[0])}×)")
        if idb and d:
            m = quantile(d, 0.5)
            verdicts_d.append(f"{problem} {secs(m)} ≤ {idb[3]}" if m <= idb[3]
                              else f"{problem} {secs(m)} > {idb[3]} (+{secs(m - idb[3])} s)")
    firsts = [quantile(times(rs), 0.5) for rs in groups(rows, lambda r: r["problem"]).values()
              if times(rs)]
    if firsts:
        figure("improve", "first-medians", f"{secs(min(firsts))}–{secs(max(firsts))} s")
    notes = []
    if verdicts_t:
        notes.append("- *First plan against iDb-A*'s median first solution (s):* " + ", ".join(verdicts_t) + ".")
    if verdicts_d:
        notes.append("- *Flight after 10 s against the best published median final cost (s):* "
                     + ", ".join(verdicts_d) + ".")
    if all_its:
        notes.append(f"- *SQP iterations:* median {median(all_its):.0f} per local search over "
                     f"{len(all_its)} local searches (the first plan's and every improvement's).")
    return out + ([""] + notes if notes else [])


# The narrow-passage families (scripts/make_door_problems.py and
# make_bugtrap_problems.py): label, data directory under docs/evaluation/,
# and issue 27's goal: the median under this (s, or None), no run over this
# (s, or None); every family must also solve every run.
PASSAGE_FAMILIES = [
    ("doors, sphere (assets/bench/doors)", "doors", 0.1, 1.0),
    ("doors, box airframes (assets/bench/doors-box)", "doors-box", 0.3, 2.0),
    ("doors 5 cm wider, sphere (assets/bench/doors-5cm)", "doors-5cm", None, None),
    ("windows, sphere (assets/bench/windows)", "windows", 0.3, 2.0),
    ("windows, box airframes (assets/bench/windows-box)", "windows-box", 0.3, 2.0),
    ("bugtrap shells, sphere (assets/bench/bugtraps)", "bugtraps", None, 10.0),
]


def global_share(r):
    """The share of a run's time in the global search (pool generation,
    graph and passage analysis), or None without timings."""
    total = timing(r, "total") or 0.0
    if total <= 0:
        return None
    return sum(timing(r, k) or 0.0 for k in ("generation", "graph", "passage")) / total


def table_doors(data):
    """The narrow-passage families, one row per family whose data is there
    (doors/ always): the distribution of the time to a certified plan over
    every problem and seed, the median share of the global search, and
    issue 27's goal for the family."""
    out = [
        "| family | problems | runs | success | p10 / median / p90 time to a certified plan | worst "
        "| global search share (median) | goal | runs that miss it | median SQP iterations per local search |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for name, folder, goal_median, goal_max in PASSAGE_FAMILIES:
        path = data.parent.parent / folder / "results.csv"
        if folder != "doors" and not path.is_file():
            continue
        rows = [r for r in read_rows(path) if r["planner"] == "global-local"]
        t = times(rows)
        failed = [r for r in rows if not r["ok"]]
        slow = [] if goal_max is None else [r for r in rows if r["ok"] and solved_at(r) > goal_max]
        shares = sorted(x for x in map(global_share, rows) if x is not None)
        its = iterations(rows)
        problems = len({r["problem"] for r in rows})
        q = lambda x: DASH if not t else secs(quantile(t, x))
        goal = ["all solved"]
        if goal_median is not None:
            goal.append(f"median < {goal_median:g} s")
        if goal_max is not None:
            goal.append(f"none over {goal_max:g} s")
        out.append(
            f"| {name} | {problems} | {len(rows)} | {len(t)}/{len(rows)} | {q(0.1)} / {q(0.5)} / {q(0.9)} s "
            f"| {DASH if not t else secs(t[-1]) + ' s'} "
            f"| {DASH if not shares else f'{100 * quantile(shares, 0.5):.0f}%'} "
            f"| {', '.join(goal)} | {len(slow) + len(failed)} "
            f"| {DASH if not its else f'{median(its):.0f}'} |"
        )
        figure("doors", f"{folder}/success", f"{len(t)}/{len(rows)}")
        if t:
            figure("doors", f"{folder}/p50", secs(quantile(t, 0.5)) + " s")
            figure("doors", f"{folder}/worst", secs(t[-1]) + " s")
        m = quantile(t, 0.5) if t else None
        met = not failed and not slow and (goal_median is None or (m is not None and m < goal_median))
        detail = f"{len(t)}/{len(rows)} solved"
        if goal_median is not None and m is not None:
            detail += f", median {secs(m)} s"
        if goal_max is not None:
            detail += f", {len(slow)} solved runs over {goal_max:g} s"
        notes.append(f"- *Goal, {name.split(' (')[0]}* ({', '.join(goal)}): {detail}: "
                     f"{'met' if met else 'missed'}.")
        passage = [p for p in map(lambda r: timing(r, "passage"), rows) if p is not None]
        hard = [r for r in rows if not r["ok"] or solved_at(r) > 2]
        where = ""
        if hard:
            total = sum(timing(r, "total") or 0.0 for r in hard)
            qp = sum(timing(r, "qp") or 0.0 for r in hard)
            where = (f"; QP time is {100 * qp / total:.0f}% of the time of its {len(hard)} runs "
                     f"slower than 2 s or failed" if total > 0 else "")
        if passage:
            detail = f"the passage analysis at most {secs(max(passage))} s"
            notes.append(f"- *Where the time goes, {name.split(' (')[0]}:* {detail}{where}.")
    return out + [""] + notes


# The kinds of assets/bench/moving/ (scripts/make_moving_problems.py), by
# the prefix of their problems' names.
MOVING_KINDS = [
    ("crossing", "corridor crossed by 1–4 boxes"),
    ("door", "sliding door opening at 1–4 s"),
    ("room", "room with a sphere on a loop"),
]


def triple(values):
    """p10 / p50 / p90 of values (sorted), in seconds, or a dash."""
    if not values:
        return DASH
    return " / ".join(secs(quantile(values, q)) for q in (0.1, 0.5, 0.9)) + " s"


def table_moving(data):
    """The moving-obstacle family, one row per kind and planner: success,
    and over the successful runs the time to the first plan, the flight's
    duration and its waiting time (the `waiting_secs` column: how long,
    before arrival, the centre moves slower than 0.05 m/s)."""
    rows = read_rows(data)
    out = [
        "| kind | planner | problems | runs | success | time to first plan, p10 / p50 / p90 "
        "| flight duration, p10 / p50 / p90 | waiting in the plan, p10 / p50 / p90 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    for kind, about in MOVING_KINDS:
        for planner in planners:
            mine = [r for r in rows if r["planner"] == planner and r["problem"].startswith(f"{kind}-")]
            if not mine:
                continue
            ok = [r for r in mine if r["ok"]]
            first = sorted(r["first_plan_secs"] for r in ok if r["first_plan_secs"] is not None)
            flight = durations(mine)
            waiting = sorted(r["waiting_secs"] for r in ok if r["waiting_secs"] is not None)
            problems = len({r["problem"] for r in mine})
            figure("moving", f"{kind}/{planner}/success", f"{len(ok)}/{len(mine)}")
            if first:
                figure("moving", f"{kind}/{planner}/p50", secs(quantile(first, 0.5)) + " s")
                figure("moving", f"{kind}/{planner}/worst", secs(first[-1]) + " s")
            out.append(
                f"| {kind} ({about}) | {planner} | {problems} | {len(mine)} | {len(ok)}/{len(mine)} "
                f"| {triple(first)} | {triple(flight)} | {triple(waiting)} |"
            )
    missing = sum(1 for r in rows if r["ok"] and r["waiting_secs"] is None)
    notes = [
        "- *Waiting*: the time, before the plan's arrival, during which the centre moves slower "
        "than 0.05 m/s (the intervals between `check_plan`'s samples at both of whose ends it "
        "does; the start at rest counts until it moves off, the hover after arrival does not).",
    ]
    if missing:
        notes.append(f"- {missing} successful runs come from a file without the waiting column.")
    return out + [""] + notes


def timing(r, key):
    """One entry of a row's `timings` (s), or None."""
    for kv in (r.get("timings") or "").split(";"):
        k, _, v = kv.partition("=")
        if k == key:
            return float(v)
    return None


UNITS = [("velocity", "m/s"), ("speed", "m/s"), ("rate", "rad/s"), ("tilt", "rad")]


def table_limits(data):
    if not data.is_file():
        fail(f"{data.relative_to(ROOT)}: missing (run scripts/evaluate.sh --only limits)")
    plans, passing, unsolved = 0, 0, 0
    peaks = {}
    line_re = re.compile(r"^(\S+) seed (\d+): (.*)$")
    for line in data.read_text().splitlines():
        m = line_re.match(line)
        if not m:
            continue
        plans += 1
        rest = m.group(3)
        if rest.startswith("not solved"):
            unsolved += 1
            continue
        verdict, _, found = rest.partition(";")
        passing += verdict.strip() == "ok"
        for item in found.split(";"):
            if "=" not in item:
                continue
            name, value = item.strip().rsplit("=", 1)
            v, limit = value.split("/")
            v, limit = float(v), float(limit)
            if name not in peaks or v > peaks[name][0]:
                peaks[name] = (v, limit, f"{m.group(1)} seed {m.group(2)}")
    out = ["| limited quantity | largest over all plans | limit | largest share of its limit | in |",
           "|---|---|---|---|---|"]
    for name, (v, limit, where) in peaks.items():
        unit = next((u for k, u in UNITS if k in name), "")
        shown = name.replace("|", "\\|")  # a bar inside a cell ends it
        out.append(f"| {shown} | {v:.3f} {unit} | {plain(limit)} {unit} | {100 * v / limit:.1f}% | {where} |")
    out += ["", f"{passing} of {plans} plans pass `check` with every limit held"
            + (f"; {unsolved} runs found no plan" if unsolved else "") + "."]
    return out


def table_overshoot(data):
    if not data.is_file():
        fail(f"{data.relative_to(ROOT)}: missing (run scripts/evaluate.sh --only overshoot)")
    lines = [l for l in data.read_text().splitlines() if l.startswith("|")]
    if len(lines) < 3:
        fail(f"{data.relative_to(ROOT)}: no table in it")
    worst = None
    for l in lines[2:]:
        cells = [c.strip() for c in l.strip("|").split("|")]
        try:
            p99 = float(cells[6])
        except (IndexError, ValueError):
            continue
        if worst is None or p99 > worst[0]:
            worst = (p99, cells[0], cells[1])
    out = list(lines)
    if worst:
        figure("overshoot", "worst-p99", f"{worst[0]:.1f} ms")
        out += ["", f"The largest 99th percentile: {worst[0]:.1f} ms ({worst[1]} at a limit of "
                f"{worst[2]} s); the issue asks 50 ms."]
    return out


def table_maps(data):
    files = sorted(data.parent.glob(data.name), key=lambda p: int(re.sub(r"\D", "", p.stem) or 0))
    if not files:
        fail(f"{data.parent.relative_to(ROOT)}/: no seed-*.txt (run scripts/evaluate.sh --only maps)")
    out = ["| seed | load | plan | plan checked | whole process (wall) | peak RSS |",
           "|---|---|---|---|---|---|"]
    cloud = None
    shares, walls, rss_all = [], [], []
    for f in files:
        text = f.read_text()
        seed = re.sub(r"\D", "", f.stem)
        load = re.search(r"^load\s+([0-9.]+) s", text, re.M)
        plan = re.search(r"^plan\s+([0-9.]+) s \(([^)]*)\), (.*)$", text, re.M)
        wall = re.search(r"Elapsed \(wall clock\) time \([^)]*\): (?:(\d+):)?(\d+):([0-9.]+)", text)
        rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
        points = re.search(r"^points (\d+) \(spacing ([0-9.]+) m\), file ([0-9.]+) MB", text, re.M)
        if points:
            cloud = points.groups()
        verdict = DASH
        if plan:
            verdict = {"passes check at 1e-6": "passes at 1e-6"}.get(plan.group(3), plan.group(3))
            if plan.group(2) != "Solved":
                verdict += f" ({plan.group(2)})"
        w = None
        if wall:
            h, m, s = wall.groups()
            w = int(h or 0) * 3600 + int(m) * 60 + float(s)
            walls.append(w)
        if load and plan:
            shares.append(float(plan.group(1)) / (float(load.group(1)) + float(plan.group(1))))
        r = int(rss.group(1)) / 1024 if rss else None
        if r is not None:
            rss_all.append(r)
        out.append(f"| {seed} | {load.group(1) + ' s' if load else DASH} | "
                   f"{plan.group(1) + ' s' if plan else DASH} | {verdict} | "
                   f"{DASH if w is None else f'{w:.2f} s'} | {DASH if r is None else f'{r:.0f} MiB'} |")
    notes = []
    if cloud:
        n, spacing, mb = cloud
        notes.append(f"The cloud: {int(n):,} points".replace(",", " ")
                     + f" (spacing {spacing} m), a {mb} MB binary PCD.")
    if walls and rss_all:
        notes.append(f"Whole process {span(walls, '{:.2f}')} s, peak RSS at most "
                     f"{max(rss_all):.0f} MiB.")
    if shares:
        notes.append(f"Planning's share of load and plan: {span([100 * x for x in shares], '{:.0f}')}%.")
    return out + ([""] + [" ".join(notes)] if notes else [])


MAKERS = {
    "results": table_results,
    "ompl": table_ompl,
    "dynobench": table_dynobench,
    "improve": table_improve,
    "doors": table_doors,
    "moving": table_moving,
    "limits": table_limits,
    "overshoot": table_overshoot,
    "maps": table_maps,
}


# ------------------------------------------------------------ stamps


def git(*args):
    out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else ""


def utc(epoch, fmt="%Y-%m-%d %H:%M"):
    return datetime.datetime.fromtimestamp(epoch, datetime.timezone.utc).strftime(fmt)


def load_stamps():
    if STAMPS.is_file():
        return json.loads(STAMPS.read_text())
    return {}


def data_files(name):
    pattern = TABLES[name][0]
    return sorted(EVAL.glob(pattern))


def stamp_line(name):
    record = load_stamps().get(name)
    if record:
        seeds, full = record["seeds"], TABLES[name][1]
        start, end = record["start"], record["end"]
        if utc(start) == utc(end):
            when = f"{utc(start)} UTC"
        elif utc(start, "%d") == utc(end, "%d"):
            when = f"{utc(start)}–{utc(end, '%H:%M')} UTC"
        else:
            when = f"{utc(start)} – {utc(end)} UTC"
        quick = "" if seeds == full else (
            f"Quick look, not for quoting: {seeds} seed{'s' if seeds != 1 else ''} instead of "
            f"{full}. ")
        dirty = " (with uncommitted changes)" if record["dirty"] else ""
        cpu = f" ({record['cpu']})" if record.get("cpu") else ""
        count_ = "" if quick else f", {seeds} seeds"
        return (f"*{quick}Made by scripts/evaluate.sh at commit {record['commit']}{dirty}, "
                f"{when}{count_}, on a {record['cores']}-core "
                f"machine{cpu} at load average {record['load_start']} at the start and "
                f"{record['load_end']} at the end.*")
    files = data_files(name)
    if not files:
        fail(f"{name}: no data under docs/evaluation/ ({TABLES[name][0]})")
    rel = [str(f.relative_to(ROOT)) for f in files]
    changed = git("status", "--porcelain", "--", *rel)
    if changed:
        return (f"*Made by scripts/evaluate.sh from uncommitted data with no record of the run "
                f"({', '.join(rel)}).*")
    log = git("log", "-1", "--format=%h %ct", "--", *rel).split()
    if not log:
        fail(f"{name}: {', '.join(rel)} has no record in stamps.json and no git history")
    commit, when = log[0], int(log[1])
    note = COMMITTED_NOTES.get((name, commit))
    shown = rel[0] if len(rel) == 1 else f"{Path(rel[0]).parent}/"
    return (f"*Made by scripts/evaluate.sh from the committed data of {utc(when)} UTC "
            f"(`{shown}` as of commit {commit}" + (f": {note}" if note else "") + ").*")


def cmd_stamp(args):
    if args.name not in TABLES:
        fail(f"unknown table {args.name!r}; the tables: {', '.join(TABLES)}")
    stamps = load_stamps()
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = re.sub(r"\s+", " ", line.split(":", 1)[1]).strip()
                break
    except OSError:
        pass
    try:
        load_end = Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        load_end = "?"
    stamps[args.name] = {
        "commit": args.commit,
        "dirty": args.dirty == "1",
        "start": args.start,
        "end": int(datetime.datetime.now(datetime.timezone.utc).timestamp()),
        "load_start": args.load_start,
        "load_end": load_end,
        "cores": os.cpu_count(),
        "cpu": cpu,
        "seeds": args.seeds,
    }
    STAMPS.write_text(json.dumps(stamps, indent=1, sort_keys=True) + "\n")


# ------------------------------------------------------------ the document


def replace_block(doc, name, body, path="docs/evaluation.md"):
    open_mark, close_mark = MARK_OPEN.format(name), MARK_CLOSE.format(name)
    if doc.count(open_mark) != 1 or doc.count(close_mark) != 1:
        fail(f"{path} needs exactly one {open_mark} and one {close_mark}")
    start = doc.index(open_mark) + len(open_mark)
    end = doc.index(close_mark)
    if end < start:
        fail(f"{close_mark} comes before {open_mark}")
    # A blank line before the closing marker, so that no renderer takes it
    # for a row of the table above it.
    return doc[:start] + "\n" + body.rstrip("\n") + "\n\n" + doc[end:]


def cmd_check(args):
    doc = Path(args.doc).read_text()
    names = args.only.split(",") if args.only else list(TABLES)
    for name in names:
        if name not in TABLES:
            fail(f"unknown table {name!r}; the tables: {', '.join(TABLES)}")
        replace_block(doc, name, "", args.doc)


def cmd_write(args):
    doc_path = Path(args.doc)
    doc = doc_path.read_text()
    names = args.only.split(",") if args.only else list(TABLES)
    for name in names:
        if name not in TABLES:
            fail(f"unknown table {name!r}; the tables: {', '.join(TABLES)}")
    for name in names:
        if not data_files(name):
            if args.only and not args.skip_missing:
                fail(f"{name}: no data under docs/evaluation/ ({TABLES[name][0]}); "
                     f"run scripts/evaluate.sh --only {name}")
            print(f"eval_tables: {name}: no data ({TABLES[name][0]}), its table left as it is",
                  file=sys.stderr)
            continue
        table = MAKERS[name](EVAL / TABLES[name][0])
        doc = replace_block(doc, name, "\n".join([stamp_line(name), ""] + table), args.doc)
        print(f"eval_tables: {name}: table written", file=sys.stderr)
    doc_path.write_text(doc)
    write_figures()


def write_figures():
    """Merges this run's figures into figures.json (a table not remade keeps
    its own) and puts each in the markers of README.md and evaluation.md."""
    figures = json.loads(FIGURES_JSON.read_text()) if FIGURES_JSON.exists() else {}
    figures.update(FIGURES)
    FIGURES_JSON.write_text(json.dumps(figures, indent=2, sort_keys=True, ensure_ascii=False) + "\n")
    for path in FIGURE_DOCS:
        text = path.read_text()

        def put(m):
            if m.group(1) not in figures:
                fail(f"{path.relative_to(ROOT)}: no figure {m.group(1)!r}; the figures: "
                     + ", ".join(sorted(figures)))
            return f"<!-- fig {m.group(1)} -->{figures[m.group(1)]}<!-- /fig -->"

        new = FIGURE_MARK.sub(put, text)
        if new != text:
            path.write_text(new)
            print(f"eval_tables: {path.relative_to(ROOT)}: figures written", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    w = sub.add_parser("write", help="write tables into docs/evaluation.md from their data")
    w.add_argument("--only", help="comma-separated table names (default: every table with data)")
    w.add_argument("--doc", default=str(ROOT / "docs" / "evaluation.md"))
    w.add_argument("--skip-missing", action="store_true",
                   help="leave a table with no data as it is, even if --only names it")
    s = sub.add_parser("stamp", help="record how a table's data were made")
    s.add_argument("name")
    s.add_argument("--commit", required=True)
    s.add_argument("--dirty", choices=("0", "1"), required=True)
    s.add_argument("--start", type=int, required=True, help="UTC seconds since the epoch")
    s.add_argument("--load-start", required=True)
    s.add_argument("--seeds", type=int, required=True)
    c = sub.add_parser("check", help="check that the document has each table's markers")
    c.add_argument("--only", help="comma-separated table names (default: every table)")
    c.add_argument("--doc", default=str(ROOT / "docs" / "evaluation.md"))
    sub.add_parser("list", help="the tables and their data")
    args = ap.parse_args()
    if args.command == "write":
        cmd_write(args)
    elif args.command == "stamp":
        cmd_stamp(args)
    elif args.command == "check":
        cmd_check(args)
    else:
        for name, (pattern, seeds) in TABLES.items():
            print(f"{name:10} docs/evaluation/{pattern} ({seeds} seeds in a full run)")


if __name__ == "__main__":
    main()
