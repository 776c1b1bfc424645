#!/usr/bin/env bash
# Runs the benchmark matrix of ../shared/bench for RAFCON and for rafcon-rs in the same run and prints both
# tables. Workloads and results go to a temporary folder (../shared is read-only).
#
#   bench/run.sh [--only REGEX] [--runs N] [--out DIR] [--no-rafcon]
#
# RAFCON comes from ../shared/bench/install_rafcon.sh (venv in ../.venv-rafcon, or RAFCON_VENV).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
shared="$here/../../shared/bench"
only="."; runs=3; out=""; rafcon=1
while [ $# -gt 0 ]; do
  case "$1" in
    --only) only="$2"; shift 2;;
    --runs) runs="$2"; shift 2;;
    --out) out="$2"; shift 2;;
    --no-rafcon) rafcon=0; shift;;
    *) echo "unknown option $1" >&2; exit 2;;
  esac
done
out="${out:-$(mktemp -d "${TMPDIR:-/tmp}/rafcon-bench-XXXXXX")}"
mkdir -p "$out/workloads"
(cd "$here/.." && cargo build --release -q)
if [ "$rafcon" = 1 ]; then
  python3 "$shared/bench_baseline.py" --workloads "$out/workloads" --results "$out/rafcon.jsonl" \
    --runs "$runs" --variants default --only "$only" --table "$out/rafcon.md"
fi
python3 "$shared/bench_baseline.py" --workloads "$out/workloads" --results "$out/rafcon-rs.jsonl" \
  --runs "$runs" --variants plain --only "$only" --runner "$here/rafcon-rs-bench" --table "$out/rafcon-rs.md"
echo "results in $out"
