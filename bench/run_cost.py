#!/usr/bin/env python3
"""What `rafcon run` costs per state next to `rafcon bench`, interleaved, with RAFCON in the same session.

Each round runs, one after the other (so that a busy minute of the machine hits every variant alike):

* `bench`       — `rafcon bench DIR` (the benchmark runner: no log printer, no history file)
* `run`         — `rafcon run DIR --json` with the crash-safe history on (the default; a fresh file)
* `run-nohist`  — `rafcon run DIR --json --no-history`

with --python PY (the Python of a venv with the rafcon-rs package, e.g. `maturin develop --release`):

* `py-native`   — `rafcon_rs.load(DIR).run()` in that Python (bench/python_run.py native)
* `py-compat`   — RAFCON's headless recipe through `import rafcon_rs.compat` (bench/python_run.py compat)

(their µs/state is the wall time of the call that runs the machine, as the program sees it), and, with
--rafcon-python, RAFCON 2.5.2 on the same workload through ../shared/bench/run_rafcon.py (its default
logging). µs/state is the engine's own execution time (`exec_s`: start until the root finished) divided by
the states executed; "process s" is the whole process as seen from here (start-up, load, run, and for `run` the
history writer's last commit). Prints a Markdown table of min / median per variant.

    python3 bench/run_cost.py --rounds 7 /tmp/wl/chain-10000
    python3 bench/run_cost.py --rounds 3 --rafcon-python ../.venv-rafcon/bin/python /tmp/wl/chain-1000

Standard library only. The workloads come from ../shared/bench/gen_workloads.py.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
RUN_RAFCON = os.path.join(REPO, "..", "shared", "bench", "run_rafcon.py")


def run_json(cmd, env=None):
    """Runs cmd, returns (the last JSON line on stdout, wall seconds of the process)."""
    t = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.perf_counter() - t
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if not lines:
        sys.exit(f"{' '.join(cmd)}: no JSON line (exit {p.returncode})\n{p.stderr[-2000:]}")
    return json.loads(lines[-1]), wall


def us_per_state(line):
    return line["exec_s"] / line["states_executed"] * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("workload", help="a workload folder (gen_workloads.py)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--binary", default=os.path.join(REPO, "target", "release", "rafcon"))
    ap.add_argument("--compare", metavar="BINARY", help="another build (e.g. the one before a change): its "
                    "variants run in the same rounds, labelled `before`")
    ap.add_argument("--python", help="the Python of a venv with the rafcon-rs package: also run the machine "
                    "from Python each round (native API and RAFCON's API through rafcon_rs.compat)")
    ap.add_argument("--rafcon-python", help="the Python of RAFCON's venv: also run RAFCON each round")
    ap.add_argument("--rafcon-rounds", type=int, help="RAFCON only in the first N rounds (it is slow)")
    ap.add_argument("--realtime", action="store_true",
                    help="run every process under SCHED_FIFO (`chrt -f 1`, needs root): on a machine shared with "
                         "other work the runs then get the cores whenever they are ready and repeat far better "
                         "(other work waits for the length of each run; the kernel keeps 5 %% of each second for it)")
    ap.add_argument("--json-out", help="append every measurement here as JSON lines")
    args = ap.parse_args()

    expected = None
    manifest = os.path.join(args.workload, "bench_manifest.json")
    if os.path.exists(manifest):
        with open(manifest) as f:
            expected = json.load(f).get("expected_output")

    results = {}
    tmp = tempfile.mkdtemp(prefix="rafcon-run-cost-")
    # `rafcon run` looks for RAFCON's config under $HOME; an empty one gives the defaults.
    env = dict(os.environ, HOME=tmp)
    for r in range(args.rounds):
        variants = []
        for label, binary in [("", args.binary)] + ([("before ", args.compare)] if args.compare else []):
            variants += [
                (label + "bench", [binary, "bench", args.workload]),
                (label + "run", [binary, "run", args.workload, "--json", "--history",
                                 os.path.join(tmp, f"{label.strip()}h{r}.sqlite")]),
                (label + "run-nohist", [binary, "run", args.workload, "--json", "--no-history"]),
            ]
        if args.python:
            variants += [(f"py-{m}", [args.python, os.path.join(HERE, "python_run.py"), m, args.workload])
                         for m in ("native", "compat")]
        if args.rafcon_python and (args.rafcon_rounds is None or r < args.rafcon_rounds):
            variants.append(("RAFCON", [args.rafcon_python, RUN_RAFCON, args.workload]))
        for name, cmd in variants:
            line, wall = run_json((["chrt", "-f", "1"] if args.realtime else []) + cmd, env)
            if name.endswith("bench") or name == "RAFCON" or name.startswith("py-"):
                ok = line.get("correct")
            else:
                ok = expected is None or line.get("outputs", {}).get("y", line.get("outputs")) == expected
            if not ok:
                sys.exit(f"{name}: wrong result {line}")
            m = {"variant": name, "round": r, "us_per_state": us_per_state(line), "exec_s": line["exec_s"],
                 "process_s": wall, "states": line["states_executed"]}
            results.setdefault(name, []).append(m)
            if args.json_out:
                with open(args.json_out, "a") as f:
                    f.write(json.dumps(dict(m, workload=os.path.basename(args.workload.rstrip("/")))) + "\n")
            print(f"round {r} {name:17} {m['us_per_state']:10.2f} µs/state  process {wall:.3f} s", file=sys.stderr)

    def cell(values, fmt):
        return f"{fmt.format(min(values))} / {fmt.format(statistics.median(values))}"

    base = statistics.median(m["us_per_state"] for m in results["bench"])
    print(f"\n{os.path.basename(args.workload.rstrip('/'))}, {args.rounds} rounds, min / median:\n")
    print("| variant | runs | µs/state | median ÷ bench's | process s |")
    print("|---|---|---|---|---|")
    names = ["bench", "run-nohist", "run"]
    for name in names + ["before " + n for n in names] + ["py-native", "py-compat", "RAFCON"]:
        if name not in results:
            continue
        ms = results[name]
        us = [m["us_per_state"] for m in ms]
        print(f"| {name} | {len(ms)} | {cell(us, '{:.2f}')} | {statistics.median(us) / base:.2f} | "
              f"{cell([m['process_s'] for m in ms], '{:.3f}')} |")


if __name__ == "__main__":
    main()
