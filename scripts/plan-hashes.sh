#!/usr/bin/env bash
# Golden plans. `scripts/plan-hashes.sh --update` rewrites the committed
# tests/golden/plan-hashes.txt (every planner on every demo problem, two
# seeds, runs cut by budgets not the clock; the runs are in
# tests/golden_plans.rs, which compares them on every `cargo test`). A
# commit that changes plans on purpose runs it and says why.
#
# `scripts/plan-hashes.sh PATH/TO/quadplan-cli` compares two builds more
# widely, through the command line: it plans every demo and dynobench
# problem with fixed seeds and prints one line per run: problem, planner, seed, the first 16 hex digits of the
# SHA-256 of the plan file ("noplan" when none was written), and the
# planner's last line. Two builds that plan the same bit for bit print the
# same first four columns:
#
#   scripts/plan-hashes.sh OLD/quadplan-cli > old.txt
#   scripts/plan-hashes.sh NEW/quadplan-cli > new.txt
#   diff <(cut -d' ' -f1-4 old.txt) <(cut -d' ' -f1-4 new.txt)
#
# Every run is cut by a node or iteration limit, not by the clock, so it is
# deterministic (global-local is, whatever its threads, for a run the
# deadline does not cut; rrt and sst stop at max_nodes; rrt+sqp's tree stops
# at max_nodes before its own time limit). Runs that still end on their time
# limit say so in the last column; they are the exception to compare.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [[ "${1:-}" == "--update" ]]; then
  cd "$root"
  QUADPLAN_UPDATE_PLAN_HASHES=1 exec cargo test --locked --workspace --test golden_plans
fi
cli=${1:?usage: scripts/plan-hashes.sh --update | PATH/TO/quadplan-cli}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
runs=(
  "global-local 0 --threads 2"
  "global-local 1 --threads 2"
  "global-local 2 --threads 2"
  "rrt+sqp 0 --param max_nodes=1500 --param rrt_time_limit=30"
  "rrt+sqp 1 --param max_nodes=1500 --param rrt_time_limit=30"
  "rrt 0 --param max_nodes=1500"
  "sst 0 --param max_nodes=1500"
)
for problem in "$root"/assets/problems/*.toml "$root"/assets/problems/dynobench/*.toml; do
  name=$(basename "$(dirname "$problem")")/$(basename "$problem" .toml)
  for run in "${runs[@]}"; do
    read -r planner seed extra <<<"$run"
    plan="$out/plan.json"
    rm -f "$plan"
    # shellcheck disable=SC2086 # $extra is a list of options
    last=$("$cli" plan "$problem" --planner "$planner" --seed "$seed" --time-limit 60 \
      $extra --out "$plan" --quiet 2>&1 | tail -n 1) || true
    hash=noplan
    [[ -f "$plan" ]] && hash=$(sha256sum "$plan" | cut -c1-16)
    echo "$name $planner $seed $hash :: $last"
  done
done
