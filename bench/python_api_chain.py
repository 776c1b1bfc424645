#!/usr/bin/env python3
"""Building a chain of N execution states through RAFCON's API and saving it: the same program run by RAFCON
(its Python) and by rafcon-rs (`--rafcon-rs`: `import rafcon_rs.compat` first; `--native`: rafcon-rs's own API,
`rafcon_rs.ExecutionState`, `rafcon_rs.new(root)` and `sm.save(folder)`). Prints one JSON line per N:
{"impl", "n", "build_s", "save_s"}; the folder is made in $TMPDIR (`TMPDIR=/dev/shm` measures the
implementations rather than the disk). docs/benchmarks.md has the numbers.

    ../.venv-rafcon/bin/python bench/python_api_chain.py 1000 10000
    VENV/bin/python bench/python_api_chain.py --rafcon-rs 1000 10000
    VENV/bin/python bench/python_api_chain.py --native 1000 10000
"""
import json
import shutil
import sys
import tempfile
import time

args = sys.argv[1:]
impl = "RAFCON"
if args and args[0] == "--rafcon-rs":
    import rafcon_rs.compat  # noqa: F401
    impl = "rafcon-rs"
    args = args[1:]
elif args and args[0] == "--native":
    import rafcon_rs
    impl = "rafcon-rs-native"
    args = args[1:]

import logging  # noqa: E402

logging.getLogger("rafcon").setLevel(logging.WARNING)

from rafcon.core.states.execution_state import ExecutionState  # noqa: E402
from rafcon.core.states.hierarchy_state import HierarchyState  # noqa: E402
from rafcon.core.state_machine import StateMachine  # noqa: E402
from rafcon.core.storage import storage  # noqa: E402

SCRIPT = "def execute(self, inputs, outputs, gvm):\n    return 0\n"


def chain(n):
    if impl == "rafcon-rs-native":
        return native_chain(n)
    root = HierarchyState("chain %d" % n, state_id="CHAINR")
    previous = None
    for i in range(n):
        s = ExecutionState("s%d" % i, state_id="S%05d" % i)
        s.script_text = SCRIPT
        root.add_state(s)
        if previous is None:
            root.set_start_state(s)
        else:
            root.add_transition(previous.state_id, 0, s.state_id, None)
        previous = s
    root.add_transition(previous.state_id, 0, root.state_id, 0)
    return StateMachine(root)


def native_chain(n):
    root = rafcon_rs.HierarchyState("chain %d" % n, state_id="CHAINR")
    previous = None
    for i in range(n):
        s = rafcon_rs.ExecutionState("s%d" % i, state_id="S%05d" % i)
        s.script_text = SCRIPT
        root.add_state(s)
        if previous is None:
            root.set_start_state(s)
        else:
            root.add_transition(previous.state_id, 0, s.state_id, None)
        previous = s
    root.add_transition(previous.state_id, 0, root.state_id, 0)
    return rafcon_rs.new(root)


for n in (int(a) for a in args or ["1000"]):
    folder = tempfile.mkdtemp(prefix="chain-")
    t0 = time.perf_counter()
    sm = chain(n)
    t1 = time.perf_counter()
    if impl == "rafcon-rs-native":
        sm.save(folder + "/sm")
    else:
        storage.save_state_machine_to_path(sm, folder + "/sm")
    t2 = time.perf_counter()
    shutil.rmtree(folder)
    print(json.dumps({"impl": impl, "n": n, "build_s": round(t1 - t0, 3), "save_s": round(t2 - t1, 3)}), flush=True)
