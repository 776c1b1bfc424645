#!/usr/bin/env python3
"""Checks that rafcon-rs's generic libraries (libraries/generic) have the interface of RAFCON's own (the
`share/rafcon/libraries/generic` of the installed RAFCON): the same libraries (library_path and
library_name), and for each the same input and output ports (id, name, type) and outcomes (id, name).
A machine that uses a RAFCON generic library then runs with ours mounted under `generic`.

    <venv>/bin/python tools/check_generic_interface.py
"""
import json
import os
import pathlib
import sys

import rafcon

OURS = pathlib.Path(__file__).resolve().parent.parent / "libraries/generic"
THEIRS = pathlib.Path(rafcon.__file__).parent / "share/rafcon/libraries/generic"


def libraries(root):
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and d != "__pycache__")
        if "statemachine.json" in filenames:
            out[str(pathlib.Path(dirpath).relative_to(root))] = pathlib.Path(dirpath)
            dirnames[:] = []
    return out


def interface(folder):
    core = json.loads((folder / "core_data.json").read_text())
    ports = lambda key: sorted((int(i), p["name"], p["data_type"]["__type__"]) for i, p in core.get(key, {}).items())
    return {
        "inputs": ports("input_data_ports"),
        "outputs": ports("output_data_ports"),
        "outcomes": sorted((int(i), o["name"]) for i, o in core["outcomes"].items()),
    }


def main():
    ours, theirs = libraries(OURS), libraries(THEIRS)
    problems = []
    for name in sorted(set(theirs) - set(ours)):
        problems.append(f"missing library generic/{name}")
    for name in sorted(set(ours) & set(theirs)):
        a, b = interface(ours[name]), interface(theirs[name])
        for part in ("inputs", "outputs", "outcomes"):
            if a[part] != b[part]:
                problems.append(f"generic/{name}: {part} differ:\n  ours   {a[part]}\n  RAFCON {b[part]}")
    for p in problems:
        print(p)
    print(f"{len(set(ours) & set(theirs))} of {len(theirs)} RAFCON generic libraries with the same interface"
          if not problems else f"{len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
