#!/usr/bin/env bash
# Takes docs/screenshot.png (or $1) from the real `quadplan` binary under
# xvfb-run: the app starts the planner on the demo problem and shows the
# result paused mid-flight, then the X screen is captured.
#
# Needs (Debian): xvfb xauth imagemagick libvulkan1 mesa-vulkan-drivers
#   libx11-6 libx11-xcb1 libxcursor1 libxi6 libxkbcommon0 libxkbcommon-x11-0
#   libfontconfig1
# Environment: QUADPLAN_BIN (default: builds target/release/quadplan),
#   SETTLE_SECS (time before the capture, default 15), WGPU_BACKEND (vulkan),
#   QUADPLAN_ARGS (the app's arguments, default "--start --at 2.3"; e.g.
#   "--start --exploration" or "--start --convergence").
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/screenshot.png}
target=${CARGO_TARGET_DIR:-target}
bin=${QUADPLAN_BIN:-$target/release/quadplan}
if [ ! -x "$bin" ]; then
    cargo build --release --bin quadplan
fi
mkdir -p "$(dirname "$out")"
export WGPU_BACKEND=${WGPU_BACKEND:-vulkan}
XDG_RUNTIME_DIR=$(mktemp -d)
export XDG_RUNTIME_DIR
chmod 700 "$XDG_RUNTIME_DIR"
# ImageMagick 6 and 7 both have `import`; call it by path where a shell
# function or stand-in shadows it.
import_cmd=$(command -v import || echo /usr/bin/import)
args=${QUADPLAN_ARGS:---start --at 2.3}
xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
    # shellcheck disable=SC2086
    "$1" $5 &
    app=$!
    sleep "$3"
    "$4" -window root "$2"
    kill "$app" 2>/dev/null || true
    wait "$app" 2>/dev/null || true
' capture "$bin" "$out" "${SETTLE_SECS:-15}" "$import_cmd" "$args"
echo "wrote $out"
