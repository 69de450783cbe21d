#!/usr/bin/env bash
# The whole test suite: formatting, lints, unit, property, integration and golden tests.
# Installs nothing beyond crates: the tests need no models, keys or network.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets --all-features -- -D warnings
cargo test --all-targets
