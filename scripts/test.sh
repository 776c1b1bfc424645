#!/usr/bin/env bash
# Runs every test of the project, installing what it needs: formatting and lints, the Rust tests, the
# GUI's type check and unit tests, the GUI's end-to-end tests in headless Chromium against the real
# `rafcon serve`, and the differential test against the real RAFCON (its core installed from PyPI).
#
# One Rust build serves every step: clippy lints our crates while `cargo test` compiles them (clippy-driver
# is cargo's compiler for the workspace's own crates), and the end-to-end and differential tests run the
# binary that build made (target/debug/rafcon). Python packages go into the virtual environment
# target/rafcon-venv, never into the system's Python. Each step is a section that starts with an
# `echo "== …"` line; new steps are appended the same way.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p target

if ! command -v chromium >/dev/null 2>&1; then
  echo "== installing Debian's chromium for the browser tests"
  if [ "$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; fi
fi

echo "== python: target/rafcon-venv (websockets and eclipse-zenoh for the example clients, RAFCON's core for the differential test)"
venv=target/rafcon-venv
install_rafcon=../shared/bench/install_rafcon.sh
if [ -f "$install_rafcon" ] && ! "$venv/bin/python" -c "import rafcon" >/dev/null 2>&1; then
  echo "   installing RAFCON's core into $venv"
  bash "$install_rafcon" "$venv" >target/rafcon-install.log 2>&1 || { cat target/rafcon-install.log; exit 1; }
fi
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! "$venv/bin/python" -c "import websockets.asyncio.client" >/dev/null 2>&1; then
  echo "   installing websockets into $venv"
  "$venv/bin/python" -m pip install --quiet "websockets>=13"
fi
if ! "$venv/bin/python" -c "import zenoh" >/dev/null 2>&1; then
  echo "   installing eclipse-zenoh into $venv (examples/clients/fleet_monitor.py)"
  "$venv/bin/python" -m pip install --quiet "eclipse-zenoh>=1.10,<2"
fi
export RAFCON_TEST_PYTHON="$PWD/$venv/bin/python"

# Runs a GUI build command in gui/. When gui/dist comes out as it was, the earlier copy (with its file
# times) is put back, so that the server, which embeds gui/dist, is not compiled again for the same GUI.
gui_build() {
  local before=target/gui-dist.before
  rm -rf "$before"
  if [ -d gui/dist ]; then cp -a gui/dist "$before"; fi
  (cd gui && "$@")
  if [ -d "$before" ] && diff -rq gui/dist "$before" >/dev/null 2>&1; then
    rm -rf gui/dist && mv "$before" gui/dist
  else
    rm -rf "$before"
  fi
}

echo "== gui: npm ci, type check and build (embedded by the server), unit tests"
# `npm ci` again only when package-lock.json changed since the last one.
if ! cmp -s gui/package-lock.json gui/node_modules/.ci-package-lock.json; then
  (cd gui && npm ci --no-audit --no-fund --loglevel=error && cp package-lock.json node_modules/.ci-package-lock.json)
fi
gui_build npm run build
(cd gui && npm test)

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== import graph: no circle of module imports in the crates that have none left"
python3 tools/import_graph.py --strict rafcon-engine --strict rafcon-format --strict rafcon-history --strict rafcon-cli --strict rafcon-server --strict rafcon-python --strict rafcon-model
echo "== import graph of the GUI: no circle of module imports (gui/tools/import-circles.mjs)"
node gui/tools/import-circles.mjs

echo "== cargo clippy -D warnings, in the build of the tests"
# What `cargo clippy --workspace --all-targets -- -D warnings` checks (the libraries, binaries, tests and
# examples of our crates), in the same compilation as the test binaries rather than in a check build of
# its own: dependencies are compiled by rustc as usual, our crates by clippy-driver.
export RUSTC_WORKSPACE_WRAPPER=clippy-driver CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
cargo test --workspace --no-run

echo "== cargo test"
cargo test --workspace
echo "== fuzzing the loader and the protocol: mutated real machines and hostile commands (2 x 20 s)"
# `--workspace` rather than `-p rafcon-server`: the dependencies' features stay the workspace's, so the test
# binary built above is run (with `-p`, cargo would compile tokio, serde and our crates again).
RAFCON_FUZZ_SECONDS=20 cargo test --workspace --test mutations -- --nocapture

echo "== gui: end-to-end tests against rafcon serve (target/debug/rafcon, built by the tests)"
gui_build env RAFCON_BIN="$PWD/target/debug/rafcon" RAFCON_GUI_FROM_SERVER=1 npm run e2e

echo "== differential test against the real RAFCON: random machines run by both and saved back"
if "$venv/bin/python" -c "import rafcon" >/dev/null 2>&1; then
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
"$py_venv/bin/pip" install -q "maturin>=1.5,<2" pytest mypy
VIRTUAL_ENV="$PWD/$py_venv" CARGO_TARGET_DIR="$PWD/target/py" "$py_venv/bin/maturin" develop -q
echo "== python package: the stubs (python/rafcon_rs/*.pyi) match the built module (mypy's stubtest)"
"$py_venv/bin/python" -m mypy.stubtest --mypy-config-file tools/stubtest/mypy.ini rafcon_rs._native
"$py_venv/bin/python" -m mypy.stubtest --ignore-missing-stub --mypy-config-file tools/stubtest/mypy.ini \
  --allowlist tools/stubtest/allowlist.txt rafcon_rs
# Under a time limit: a process that hangs at its end (an engine dropped under the interpreter lock did) fails.
timeout 600 "$py_venv/bin/python" -m pytest -q -p no:cacheprovider examples/testing
if "$venv/bin/python" -c "import rafcon" >/dev/null 2>&1; then
  echo "== differential test through rafcon_rs.compat: RAFCON's API generator in both, saved folders byte for byte, runs alike"
  "$venv/bin/python" tools/differential.py --count 20 --seed 30000 --rafcon target/debug/rafcon \
    --compat-python "$PWD/$py_venv/bin/python"
fi

echo "== all tests passed"
