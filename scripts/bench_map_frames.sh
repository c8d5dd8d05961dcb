#!/usr/bin/env bash
# The app's frame time with the million-point cloud (docs/evaluation.md,
# "Maps: a million points"): writes the cloud with quadplan-map-bench
# (QUADPLAN_MAP_BENCH_KEEP), then runs `quadplan PROBLEM --bench-frames N`
# (the camera orbits every frame, vsync off) under xvfb-run on the
# software Vulkan driver, on the cloud and, as the baseline of the same
# run, on the built-in demo problem.
#
# Needs (Debian): xvfb xauth libvulkan1 mesa-vulkan-drivers and the app's
#   X11 libraries (.ci/run's list).
# Usage: scripts/bench_map_frames.sh [FRAMES] [SPACING_M]
# Environment: PROFILE (cargo profile of the bench and the app, default
#   release; `test` reuses the test build's artifacts, opt-level 2).
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-100}
spacing=${2:-0.01}
profile=${PROFILE:-release}
target=${CARGO_TARGET_DIR:-target}
dir=$(pwd)/$target/map-frames
# --workspace: the features every test build resolves, so a `test` build
# reuses the test run's artifacts.
cargo build --profile "$profile" --workspace --bin quadplan-map-bench --bin quadplan
case $profile in dev | test) out=debug ;; *) out=$profile ;; esac
mkdir -p "$dir"
QUADPLAN_MAP_BENCH_KEEP=$dir "$target/$out/quadplan-map-bench" "$spacing" 0
export WGPU_BACKEND=${WGPU_BACKEND:-vulkan}
XDG_RUNTIME_DIR=$(mktemp -d)
export XDG_RUNTIME_DIR
chmod 700 "$XDG_RUNTIME_DIR"
for problem in "$dir/wall_surfaces.toml" ""; do
    echo "== ${problem:-the built-in demo problem} ($profile build)"
    # shellcheck disable=SC2086
    xvfb-run -a -s "-screen 0 1280x800x24" "$target/$out/quadplan" $problem --bench-frames "$frames"
done
