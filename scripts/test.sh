#!/usr/bin/env bash
# Runs every test of the project, installing what it needs: formatting and lints, the Rust tests, the
# GUI's type check and unit tests, and the GUI's end-to-end tests in headless Chromium against the real
# `rafcon serve`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1; then
  echo "== installing Debian's chromium for the browser tests"
  if [ "$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; fi
fi

if ! python3 -c "import websockets" >/dev/null 2>&1; then
  echo "== installing the websockets package for the example client"
  python3 -m pip install --quiet websockets
fi

echo "== gui: npm ci, type check and build (embedded by the server), unit tests"
(cd gui && npm ci --no-audit --no-fund --loglevel=error && npm run build && npm test)

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace

echo "== gui: end-to-end tests against rafcon serve"
cargo build -p rafcon-cli
(cd gui && RAFCON_BIN="$PWD/../target/debug/rafcon" RAFCON_GUI_FROM_SERVER=1 npm run e2e)
echo "== all tests passed"
