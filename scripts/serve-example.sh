#!/usr/bin/env bash
# Builds the GUI and the release binary, then serves the example machines: open the printed URL in a
# browser. Extra arguments go to `rafcon serve` (e.g. --bind 0.0.0.0:8766).
set -euo pipefail
cd "$(dirname "$0")/.."
(cd gui && npm ci --no-audit --no-fund --loglevel=error && npm run build)
cargo build --release
exec ./target/release/rafcon serve examples/bottles examples/explore_until_found "$@"
