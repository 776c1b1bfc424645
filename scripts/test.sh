#!/usr/bin/env bash
# Runs every test of the project, installing what it needs: formatting and lints, the Rust tests, the
# GUI's type check and unit tests, the GUI's end-to-end tests in headless Chromium against the real
# `rafcon serve`, and the differential test against the real RAFCON (its core installed from PyPI).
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
echo "== fuzzing the loader and the protocol: mutated real machines and hostile commands (2 x 20 s)"
RAFCON_FUZZ_SECONDS=20 cargo test -p rafcon-server --test mutations -- --nocapture

echo "== gui: end-to-end tests against rafcon serve"
cargo build -p rafcon-cli
(cd gui && RAFCON_BIN="$PWD/../target/debug/rafcon" RAFCON_GUI_FROM_SERVER=1 npm run e2e)

echo "== differential test against the real RAFCON: random machines run by both and saved back"
install_rafcon=../shared/bench/install_rafcon.sh
if [ -f "$install_rafcon" ]; then
  venv=target/rafcon-venv
  if ! [ -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import rafcon" >/dev/null 2>&1; then
    echo "   installing RAFCON's core into $venv"
    bash "$install_rafcon" "$venv" >target/rafcon-install.log 2>&1 || { cat target/rafcon-install.log; exit 1; }
  fi
  "$venv/bin/python" tools/differential.py --count 40 --seed 30000 --rafcon target/debug/rafcon
  echo "== differential debugger test: the same commands through RAFCON's engine and rafcon debug --json"
  "$venv/bin/python" tools/differential_debug.py --count 15 --seed 1 --rafcon target/debug/rafcon
  echo "== our config reading against PyYAML, our generic libraries' interface against RAFCON's"
  "$venv/bin/python" tools/yaml_expected.py --check
  "$venv/bin/python" tools/check_generic_interface.py
else
  echo "   skipped: $install_rafcon is not there (RAFCON is installed from ../shared)"
fi
echo "== python package: the extension built into target/py-venv (maturin develop), pytest on examples/testing"
py_venv=target/py-venv
[ -x "$py_venv/bin/python" ] || python3 -m venv "$py_venv"
"$py_venv/bin/pip" install -q "maturin>=1.5,<2" pytest
VIRTUAL_ENV="$PWD/$py_venv" CARGO_TARGET_DIR="$PWD/target/py" "$py_venv/bin/maturin" develop -q
# One process per test for now: a breakpoint run after three runs in the same process hangs (a thread holding
# the interpreter lock while it waits for a lock; to be fixed in rafcon-python, see docs/python.md).
for t in $("$py_venv/bin/python" -m pytest -q -p no:cacheprovider --collect-only examples/testing | grep '::'); do
  "$py_venv/bin/python" -m pytest -q -p no:cacheprovider "$t"
done

echo "== all tests passed"
