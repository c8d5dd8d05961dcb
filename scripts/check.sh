#!/usr/bin/env bash
# What CI checks, in order: formatting, lints, then every test (the README's
# test command). Run from anywhere; stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."

# Snapshot tests of the app render on Mesa's software Vulkan driver.
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  XDG_RUNTIME_DIR="$(mktemp -d)"
  chmod 700 "$XDG_RUNTIME_DIR"
  export XDG_RUNTIME_DIR
fi

echo "== cargo fmt --check"
cargo fmt --all --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace
