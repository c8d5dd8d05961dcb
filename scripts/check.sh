#!/usr/bin/env bash
# What CI checks, in order: formatting, lints, every test (the README's test
# command), the docs, the crates' packages and the third-party planner
# example. Run from anywhere; stops at the first failure. Every cargo
# command is `--locked`: CI builds what Cargo.lock pins, never a newer
# resolution, and each step runs once.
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
cargo fmt --check --manifest-path examples/third-party-planner/Cargo.toml
echo "== cargo clippy"
cargo clippy --locked --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --locked --workspace
echo "== cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --locked --workspace --no-deps
# Each crate packaged as for crates.io and built from its package. The
# profile settings are the workspace's, so the build reuses its compiled
# dependencies.
echo "== cargo package"
cargo package --locked --workspace --exclude quadplan-tests --allow-dirty \
  --config 'profile.dev.debug="line-tables-only"' \
  --config 'profile.dev.package."*".opt-level=2'
# docs/third-party-planner.md: a planner written outside the workspace.
echo "== third-party planner example"
cargo run --locked --manifest-path examples/third-party-planner/Cargo.toml --target-dir target
