#!/usr/bin/env python3
"""Mutation check of the loader against the real RAFCON: what RAFCON cannot load must not be called valid.

Takes real machines (our examples and testdata/rafcon_saved by default), changes their files one field at a
time (a key removed, a value replaced by null, by a value of another type, by an odd value; an object's
`__jsonqualname__` changed or removed), and loads every mutant with RAFCON
(`rafcon.core.storage.storage.load_state_machine_from_path`) and with `rafcon validate --json`. A mutant
RAFCON refuses (an exception, or no machine) that `rafcon validate` calls valid is a bug; so is a diagnostic
read from a state's `core_data.json` without the state's path. Mutants RAFCON loads and we refuse are listed
as "stricter" (some on purpose, see docs/compatibility.md).

Needs RAFCON's core (`../shared/bench/install_rafcon.sh`); run it with that environment's Python:

    ../.venv-rafcon/bin/python tools/mutate_check.py [--rafcon target/debug/rafcon] [MACHINE_DIR ...]

Not part of CI (a few thousand loads); it exits 1 if it found a bug.
"""

import argparse
import builtins
import copy
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
QUIET = os.path.join(REPO, "..", "shared", "bench", "rafcon_logging_quiet.json")
if os.path.exists(QUIET):
    os.environ.setdefault("RAFCON_LOGGING_CONF", QUIET)
builtins.__dict__.setdefault("_", lambda s: s)

DEFAULT_MACHINES = ["examples/bottles", "examples/counting_loop", "examples/explore_until_found",
                    "testdata/rafcon_saved/all_types", "testdata/rafcon_saved/counting_loop",
                    "testdata/rafcon_saved/library_user"]
# library_user's library, mounted for both
DEFAULT_LIBRARIES = {"fixtures": os.path.join(REPO, "testdata", "rafcon_saved")}

# Replacement values: one of every JSON type, and odd values of the common ones.
REPLACEMENTS = [None, True, 7, -1, 1.5, "", "x y", [], [1], {}, {"k": 1}]
ODD_STRINGS = ["", "/", "not a version", "None", "1.2.3.4.5"]
ODD_QUALNAMES = ["rafcon.core.states.no_such.State", "rafcon.core.states.state.State", "no.such.Class", "",
                 "rafcon.core.state_elements.logical_port.Income", "rafcon.core.state_elements.data_flow.DataFlow"]


def walk(node, path=()):
    """Every (path, value) in a JSON tree, the root included."""
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, path + (i,))


def pattern(path):
    """A path with ids (numeric keys, list positions) generalised, so that one field of a kind is mutated once."""
    return tuple("#" if isinstance(p, int) or (isinstance(p, str) and p.lstrip("-").isdigit()) else p for p in path)


def mutations(doc):
    """(description, mutated document) for one JSON document."""
    seen = set()
    for path, value in walk(doc):
        pat = pattern(path)
        if pat in seen:
            continue
        seen.add(pat)
        where = "/".join(str(p) for p in path) or "<root>"
        if path:
            yield "%s removed" % where, edit(doc, path, delete=True)
        for r in REPLACEMENTS:
            if type(r) is type(value) and r == value:
                continue
            yield "%s = %s" % (where, json.dumps(r)), edit(doc, path, r)
        if isinstance(value, str):
            for s in ODD_STRINGS:
                if s != value:
                    yield "%s = %s" % (where, json.dumps(s)), edit(doc, path, s)
        if isinstance(value, dict) and "__jsonqualname__" in value:
            for q in ODD_QUALNAMES:
                if q != value["__jsonqualname__"]:
                    yield "%s qualname %s" % (where, q), edit(doc, path + ("__jsonqualname__",), q)


def edit(doc, path, value=None, delete=False):
    if not path:
        return copy.deepcopy(value)
    out = copy.deepcopy(doc)
    node = out
    for p in path[:-1]:
        node = node[p]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


def json_files(machine):
    for dirpath, dirs, files in os.walk(machine):
        dirs.sort()
        for f in sorted(files):
            if f.endswith(".json"):
                yield os.path.relpath(os.path.join(dirpath, f), machine)


def rafcon_loads(folder):
    """None if RAFCON loads the machine, else why not."""
    import logging
    from rafcon.core.storage import storage

    logging.disable(logging.CRITICAL)  # RAFCON logs every failure; the result is what counts
    try:
        sm = storage.load_state_machine_from_path(folder)
    except BaseException as e:  # noqa: B902 - every failure counts, also SystemExit from deep inside
        return "%s: %s" % (type(e).__name__, str(e).splitlines()[0][:160] if str(e) else "")
    return None if sm is not None else "no machine returned"


def mount(libraries):
    """Makes RAFCON find the library roots (name -> folder)."""
    from rafcon.core.config import global_config
    import rafcon.core.singleton as core

    global_config.set_config_value("LIBRARY_PATHS", dict(libraries))
    core.library_manager.initialize()


def ours(binary, folder, libraries):
    """(exit code, diagnostics) of `rafcon validate --json`."""
    mounts = [a for name, path in libraries.items() for a in ("--library-path", "%s=%s" % (name, path))]
    p = subprocess.run([binary, "validate", folder, "--json"] + mounts, capture_output=True, text=True, timeout=60)
    try:
        diags = json.loads(p.stdout)
    except ValueError:
        diags = []
    return p.returncode, diags


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("machines", nargs="*")
    ap.add_argument("--rafcon", default=os.path.join(REPO, "target", "debug", "rafcon"))
    ap.add_argument("--show-stricter", action="store_true", help="list the mutants only we refuse")
    a = ap.parse_args()
    machines = a.machines or [os.path.join(REPO, m) for m in DEFAULT_MACHINES]
    libraries = DEFAULT_LIBRARIES
    mount(libraries)
    work = tempfile.mkdtemp(prefix="rafcon-mutate-")
    total = bugs = stricter = unnamed = 0
    try:
        for machine in machines:
            for rel in json_files(machine):
                with open(os.path.join(machine, rel)) as f:
                    doc = json.load(f)
                for what, mutant in mutations(doc):
                    total += 1
                    folder = os.path.join(work, "m")
                    shutil.rmtree(folder, ignore_errors=True)
                    shutil.copytree(machine, folder)
                    with open(os.path.join(folder, rel), "w") as f:
                        json.dump(mutant, f, indent=4)
                    theirs = rafcon_loads(folder)
                    code, diags = ours(a.rafcon, folder, libraries)
                    label = "%s: %s: %s" % (os.path.basename(machine), rel, what)
                    if theirs is not None and code == 0:
                        bugs += 1
                        print("BUG     %s | RAFCON: %s" % (label, theirs))
                    elif theirs is None and code != 0:
                        stricter += 1
                        if a.show_stricter:
                            errors = [d["code"] for d in diags if d["severity"] == "error"]
                            print("STRICT  %s | ours: %s" % (label, ", ".join(errors)))
                    # a diagnostic about a state names its path, when the state still has a readable id
                    has_id = isinstance(mutant, dict) and isinstance(mutant.get("state_id"), str) and mutant["state_id"]
                    if os.path.basename(rel) == "core_data.json" and has_id:
                        for d in diags:
                            if d.get("file", "").endswith(rel) and not d.get("state_path"):
                                unnamed += 1
                                print("NO PATH %s | %s: %s" % (label, d["code"], d["message"]))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("%d mutants: %d valid for us but refused by RAFCON, %d refused only by us, %d diagnostics without "
          "state path" % (total, bugs, stricter, unnamed))
    return 1 if bugs or unnamed else 0


if __name__ == "__main__":
    sys.exit(main())
