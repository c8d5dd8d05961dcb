#!/usr/bin/env bash
# Regenerates the bench behind docs/evaluation.md: every built-in planner on
# every problem of assets/problems/, 10 seeds each, 2 threads per run, and
# global-local with the fixed-step rk4 simulator beside rk45. Writes
# docs/evaluation/{results.csv,summary.md,*.png,*.svg}. Takes about a quarter of an
# hour on 2 cores. Extra arguments go to `quadplan-cli bench` (e.g.
# `--seeds 3` for a quick look, or `--shard 2/8` on a cluster, then
# `quadplan-cli bench merge DIR... --out docs/evaluation`).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p quadplan-cli
out=docs/evaluation
tmp="$(mktemp -d)"
target/release/quadplan-cli bench assets/problems/*.toml \
  --planners global-local,rrt,sst,rrt+sqp --seeds 10 --threads 2 --time-limit 5 \
  --out "$tmp/planners" "$@"
target/release/quadplan-cli bench assets/problems/*.toml \
  --planners global-local --simulators rk4 --seeds 10 --threads 2 --time-limit 5 \
  --out "$tmp/rk4" "$@"
target/release/quadplan-cli bench merge "$tmp/planners" "$tmp/rk4" --out "$out"
rm -rf "$tmp"
echo "wrote $out"
