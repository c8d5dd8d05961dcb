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

# Each step's heading carries the UTC time it starts at, so a log gives the
# time of every step.
step() { echo "== $1 ($(date -u +%H:%M:%S) UTC)"; }

step "cargo fmt --check"
cargo fmt --all --check
cargo fmt --check --manifest-path examples/third-party-planner/Cargo.toml
step "cargo clippy"
cargo clippy --locked --workspace --all-targets -- -D warnings
step "cargo test"
cargo test --locked --workspace
step "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --locked --workspace --no-deps
# Each crate packaged as for crates.io and built from its package. The
# profile settings are the workspace's, so the build reuses its compiled
# dependencies.
step "cargo package"
# cargo verifies each crate against its workspace siblings through a local
# registry whose sources it unpacks under $CARGO_HOME/registry/src/-<hash>/,
# and it reuses an unpacked copy it finds there: with the version unchanged
# at 0.1.0, a copy from an older checkout (a machine image made after an
# earlier run) is built instead of this one, and fails on what is new.
# Those copies are only ever cargo package's own; remove them first. (Run
# twice in one target directory, the verify also reuses its build of the
# older copy, which cargo does not fingerprint: `cargo clean -p
# quadplan-core` first where that happens. CI's target is always new.)
rm -rf "${CARGO_HOME:-$HOME/.cargo}"/registry/src/-*/quadplan-* \
  "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/-*/quadplan-*
cargo package --locked --workspace --exclude quadplan-tests --allow-dirty \
  --config 'profile.dev.debug="line-tables-only"' \
  --config 'profile.dev.package."*".opt-level=2'
# docs/third-party-planner.md: a planner written outside the workspace.
step "third-party planner example"
cargo run --locked --manifest-path examples/third-party-planner/Cargo.toml --target-dir target
step "done"
