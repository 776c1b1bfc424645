#!/usr/bin/env python3
"""The acceptance corpus of issue #13: RAFCON-API programs (tools/compat/programs/*.py) run by RAFCON 2.5.2 and
by rafcon-rs (`import rafcon_rs.compat` first), compared result for result.

    tools/compat/run.py --rs-python VENV/bin/python [-k NAME] [--rafcon-python PY] [-j 2] [--timeout 60]
    tools/compat/run.py --only-rafcon          # every program runs under RAFCON, twice, alike (stable)

Each run gets a fresh temporary folder as working directory and HOME (RAFCON writes ~/.config/rafcon there),
RAFCON's logging sent to stderr, and a timeout. What is compared is a program's stdout (lines in RAFCON's log
format dropped, in case a logger writes there) and its exit code. Per program it reports `same`, `differs`
(with a unified diff, RAFCON's output first), `error` (the program failed under RAFCON, or rafcon_rs.compat could
not be imported) or `timeout`; it exits 1 unless all are `same`.
"""

import argparse
import concurrent.futures
import difflib
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PROGRAMS = os.path.join(HERE, "programs")
LAUNCH = os.path.join(HERE, "launch.py")
# RAFCON's core as installed beside the worktrees (../shared/bench/install_rafcon.sh)
DEFAULT_RAFCON_PYTHON = os.environ.get(
    "RAFCON_PYTHON", os.path.normpath(os.path.join(HERE, "..", "..", "..", ".venv-rafcon", "bin", "python")))
LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d: +[A-Z]+ - ")
# RAFCON logs to stdout by default: everything of WARNING and above goes to stderr instead
LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "loggers": {
        "": {"level": "WARNING", "handlers": []},
        "rafcon": {"level": "WARNING", "propagate": True, "handlers": ["stderr"]},
        "py": {"level": "WARNING", "propagate": True, "handlers": ["stderr"]},
    },
    "handlers": {"stderr": {"formatter": "default", "class": "logging.StreamHandler", "level": "WARNING",
                            "stream": "ext://sys.stderr"}},
    "formatters": {"default": {"datefmt": "%Y-%m-%d %H:%M:%S",
                               "format": "%(asctime)s: %(levelname)8s - %(name)s:  %(message)s"}},
}


class Run:
    def __init__(self, code=None, out="", err="", timeout=False):
        self.code, self.out, self.err, self.timeout = code, out, err, timeout

    def text(self):
        return self.out + "exit code: %s\n" % self.code


def run_program(python, program, compat, timeout, keep):
    """One run of a program in a fresh folder."""
    folder = tempfile.mkdtemp(prefix="rafcon-compat-")
    with open(os.path.join(folder, "logging.json"), "w") as f:
        json.dump(LOGGING, f)
    env = dict(os.environ)
    env.update({"HOME": folder, "RAFCON_LOGGING_CONF": os.path.join(folder, "logging.json"),
                "PYTHONHASHSEED": "0", "PYTHONDONTWRITEBYTECODE": "1", "TMPDIR": folder})
    for name in ("RAFCON_LIBRARY_PATH", "RAFCON_LIB_PATH", "XDG_CONFIG_HOME"):
        env.pop(name, None)
    cmd = [python, LAUNCH] + (["--compat"] if compat else []) + [program]
    try:
        p = subprocess.run(cmd, cwd=folder, env=env, capture_output=True, timeout=timeout, stdin=subprocess.DEVNULL)
        out = "".join(line for line in p.stdout.decode("utf-8", "replace").splitlines(True)
                      if not LOG_LINE.match(line))
        r = Run(p.returncode, out, p.stderr.decode("utf-8", "replace"))
    except subprocess.TimeoutExpired as e:
        r = Run(None, (e.stdout or b"").decode("utf-8", "replace"), (e.stderr or b"").decode("utf-8", "replace"),
                timeout=True)
    if keep:
        r.err += "\n(kept %s)" % folder
    else:
        shutil.rmtree(folder, ignore_errors=True)
    return r


def diff(a, b, name_a, name_b):
    return "".join(difflib.unified_diff(a.text().splitlines(True), b.text().splitlines(True), name_a, name_b))


def tail(text, n=15):
    return "\n".join("      " + line for line in text.strip().splitlines()[-n:])


def judge(name, first, second, label_second, compat):
    """(verdict, details) for two runs of a program: RAFCON's and rafcon-rs's (or RAFCON's twice)."""
    if first.timeout or second.timeout:
        who = "RAFCON" if first.timeout else label_second
        return "timeout", "    %s did not finish\n%s" % (who, tail((first if first.timeout else second).err))
    if first.code != 0:
        return "error", "    fails under RAFCON (exit %s):\n%s\n%s" % (first.code, tail(first.out, 5), tail(first.err))
    if compat and "COMPAT-IMPORT-FAILED" in second.out:
        return "error", "    import rafcon_rs.compat failed:\n%s" % tail(second.err)
    if first.text() != second.text():
        details = diff(first, second, "RAFCON 2.5.2", label_second)
        if second.code != 0:
            details += "  %s stderr:\n%s\n" % (label_second, tail(second.err))
        return "differs", details
    return "same", ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-k", action="append", default=[], metavar="NAME",
                    help="only programs whose name contains NAME (repeatable)")
    ap.add_argument("--rafcon-python", default=DEFAULT_RAFCON_PYTHON, help="the Python of RAFCON 2.5.2's venv")
    ap.add_argument("--rs-python", help="the Python of a venv where rafcon-rs's package is installed")
    ap.add_argument("--only-rafcon", action="store_true",
                    help="run every program twice under RAFCON and report the ones whose output is not stable")
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=90)
    ap.add_argument("--keep", action="store_true", help="keep each run's folder (named on stderr of errors)")
    ap.add_argument("--show", action="store_true", help="print RAFCON's output of every program")
    a = ap.parse_args()
    if not a.only_rafcon and not a.rs_python:
        ap.error("give --rs-python (or --only-rafcon)")
    for python in [a.rafcon_python] + ([] if a.only_rafcon else [a.rs_python]):
        if not shutil.which(python):
            ap.error("no Python at %s (RAFCON's: --rafcon-python or $RAFCON_PYTHON)" % python)
    programs = sorted(p for p in glob.glob(os.path.join(PROGRAMS, "*.py"))
                      if not os.path.basename(p).startswith("_")
                      and (not a.k or any(k in os.path.basename(p) for k in a.k)))
    if not programs:
        ap.error("no program matches")
    label = "RAFCON 2.5.2 (again)" if a.only_rafcon else "rafcon-rs"

    def one(program):
        first = run_program(a.rafcon_python, program, False, a.timeout, a.keep)
        if a.only_rafcon:
            second = run_program(a.rafcon_python, program, False, a.timeout, a.keep)
        else:
            second = run_program(a.rs_python, program, True, a.timeout, a.keep)
        return first, second

    counts = {}
    with concurrent.futures.ThreadPoolExecutor(max(1, a.jobs)) as pool:
        for program, (first, second) in zip(programs, pool.map(one, programs)):
            name = os.path.basename(program)[:-3]
            verdict, details = judge(name, first, second, label, not a.only_rafcon)
            counts[verdict] = counts.get(verdict, 0) + 1
            shown = "stable" if a.only_rafcon and verdict == "same" else verdict
            print("%-8s %s" % (shown, name), flush=True)
            if details:
                print(details.rstrip("\n"), flush=True)
            if a.show:
                print(tail(first.out, 10 ** 6), flush=True)
    passed = counts.get("same", 0)
    failed = len(programs) - passed
    print("compat (%s): %s" % ("RAFCON twice" if a.only_rafcon else "RAFCON vs rafcon-rs",
                                ", ".join("%d %s" % (n, v) for v, n in sorted(counts.items()))))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
