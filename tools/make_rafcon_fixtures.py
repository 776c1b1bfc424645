"""Builds small state machines of our own with RAFCON's Python API and saves them with RAFCON itself, so
that testdata/rafcon_saved/ holds files exactly as RAFCON writes them (for the byte-identical round-trip
tests). Needs the RAFCON venv of ../shared/bench (install_rafcon.sh); not run in CI.

    <venv>/bin/python tools/make_rafcon_fixtures.py testdata/rafcon_saved
"""
import builtins
import os
import shutil
import sys

builtins.__dict__.setdefault("_", lambda s: s)

from rafcon.core.state_machine import StateMachine  # noqa: E402
from rafcon.core.states.execution_state import ExecutionState  # noqa: E402
from rafcon.core.states.hierarchy_state import HierarchyState  # noqa: E402
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState  # noqa: E402
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState  # noqa: E402
from rafcon.core.states.library_state import LibraryState  # noqa: E402
from rafcon.core.storage import storage  # noqa: E402
from rafcon.core.state_elements.logical_port import Outcome  # noqa: E402
from rafcon.core.singleton import library_manager  # noqa: E402
import rafcon.core.config  # noqa: E402

SCRIPT_ADD = 'def execute(self, inputs, outputs, gvm):\n    outputs["y"] = inputs["x"] + 1\n    return "success"\n'


def save(sm, out, name):
    path = os.path.join(out, name)
    shutil.rmtree(path, ignore_errors=True)
    storage.save_state_machine_to_path(sm, path, delete_old_state_machine=True)
    # Fixed creation time, so that regenerating gives the same files.
    sj = os.path.join(path, "statemachine.json")
    text = open(sj).read()
    import re
    text = re.sub(r'"creation_time": "[^"]*"', '"creation_time": "2024-01-01 00:00:00"', text)
    open(sj, "w").write(text)
    return path


def counting_loop():
    root = HierarchyState("counting loop", state_id="LOOPRT")
    root.add_input_data_port("limit", "int", 3, data_port_id=0)
    root.add_output_data_port("result", "int", None, data_port_id=1)
    root.add_scoped_variable("count", "int", 0, scoped_variable_id=2)
    init = ExecutionState("Init", state_id="INITST")
    init.add_output_data_port("start", "int", 0, data_port_id=0)
    init.script_text = 'def execute(self, inputs, outputs, gvm):\n    outputs["start"] = 0\n    return 0\n'
    inc = ExecutionState("Count up", state_id="COUNTU")
    inc.add_input_data_port("n", "int", 0, data_port_id=0)
    inc.add_output_data_port("n", "int", 0, data_port_id=1)
    inc.script_text = 'def execute(self, inputs, outputs, gvm):\n    outputs["n"] = inputs["n"] + 1\n    return "success"\n'
    check = ExecutionState("Done? (n ≥ limit)", state_id="CHECKS", outcomes={0: Outcome(0, "done"), 1: Outcome(1, "again")})
    check.add_input_data_port("n", "int", 0, data_port_id=0)
    check.add_input_data_port("limit", "int", 3, data_port_id=1)
    check.script_text = 'def execute(self, inputs, outputs, gvm):\n    return "done" if inputs["n"] >= inputs["limit"] else "again"\n'
    check.semantic_data = {"tags": {"kind": "check"}, "owner": "tests"}
    for s in (init, inc, check):
        root.add_state(s)
    root.set_start_state(init)
    root.add_transition("INITST", 0, "COUNTU", None)
    root.add_transition("COUNTU", 0, "CHECKS", None)
    root.add_transition("CHECKS", 1, "COUNTU", None)
    root.add_transition("CHECKS", 0, "LOOPRT", 0)
    root.add_data_flow("INITST", 0, "LOOPRT", 2)
    root.add_data_flow("LOOPRT", 2, "COUNTU", 0)
    root.add_data_flow("COUNTU", 1, "LOOPRT", 2)
    root.add_data_flow("COUNTU", 1, "CHECKS", 0)
    root.add_data_flow("LOOPRT", 0, "CHECKS", 1)
    root.add_data_flow("LOOPRT", 2, "LOOPRT", 1)
    return StateMachine(root)


def all_types():
    """Every state type, unusual values (tuples, int keys, floats, unicode, None) and an explicit decider."""
    root = HierarchyState("all types: é & ∑", state_id="ALLTYP")
    root.description = "Root with \"quotes\", tabs\tand unicode ✓"
    root.add_input_data_port("x", "int", 1, data_port_id=0)
    root.add_input_data_port("pair", "tuple", (1, 2.5), data_port_id=1)
    root.add_input_data_port("table", "dict", {1: "one", 10: {"two": [2, 2.0, None]}, 2: "x"}, data_port_id=2)
    root.add_input_data_port("f", "float", 1e-05, data_port_id=3)
    root.add_input_data_port("anything", "object", None, data_port_id=4)
    root.add_output_data_port("y", "int", None, data_port_id=5)
    root.add_scoped_variable("big", "float", 12345678901234567.0, scoped_variable_id=6)
    root.add_scoped_variable("flag", "bool", True, scoped_variable_id=7)
    barrier = BarrierConcurrencyState("barrier", state_id="BARRIR")
    barrier.add_input_data_port("x", "int", 0, data_port_id=0)
    barrier.add_output_data_port("y", "int", 0, data_port_id=1)
    b1 = ExecutionState("branch 1", state_id="BRANC1")
    b1.add_input_data_port("x", "int", 0, data_port_id=0)
    b1.add_output_data_port("y", "int", 0, data_port_id=1)
    b1.script_text = SCRIPT_ADD
    b2 = ExecutionState("branch 2", state_id="BRANC2", outcomes={0: Outcome(0, "success"), 3: Outcome(3, "odd")})
    b2.script_text = 'def execute(self, inputs, outputs, gvm):\n    return 3\n'
    barrier.add_state(b1)
    barrier.add_state(b2)
    decider = barrier.states["unique_decider_state_id"]
    decider.add_output_data_port("y", "int", 0, data_port_id=1)
    decider.script_text = 'def execute(self, inputs, outputs, gvm):\n    return 0\n'
    barrier.add_data_flow("BARRIR", 0, "BRANC1", 0)
    barrier.add_data_flow("BRANC1", 1, "BARRIR", 1)
    barrier.add_transition("unique_decider_state_id", 0, "BARRIR", 0)
    barrier.add_transition("unique_decider_state_id", -1, "BARRIR", -1)
    pre = PreemptiveConcurrencyState("race", state_id="RACEPC")
    fast = ExecutionState("fast", state_id="FASTST")
    fast.script_text = 'def execute(self, inputs, outputs, gvm):\n    return 0\n'
    slow = ExecutionState("slow", state_id="SLOWST")
    slow.script_text = 'def execute(self, inputs, outputs, gvm):\n    self.preemptive_wait()\n    return 0\n'
    pre.add_state(fast)
    pre.add_state(slow)
    pre.add_transition("FASTST", 0, "RACEPC", 0)
    pre.add_transition("SLOWST", 0, "RACEPC", 0)
    root.add_state(barrier)
    root.add_state(pre)
    root.set_start_state(barrier)
    root.add_transition("BARRIR", 0, "RACEPC", None)
    root.add_transition("RACEPC", 0, "ALLTYP", 0)
    root.add_transition("BARRIR", -1, "ALLTYP", -1)
    root.add_data_flow("ALLTYP", 0, "BARRIR", 0)
    root.add_data_flow("BARRIR", 1, "ALLTYP", 5)
    sm = StateMachine(root)
    sm.version = "1.2"
    return sm


def library_user(lib_path):
    """A machine using the counting loop as a library, with a runtime value."""
    rafcon.core.config.global_config.set_config_value("LIBRARY_PATHS", {"fixtures": lib_path})
    library_manager.initialize()
    root = HierarchyState("uses a library", state_id="LIBUSR")
    lib = LibraryState("fixtures", "counting_loop", "None", "counting loop instance", state_id="LIBINS")
    lib.input_data_port_runtime_values[0] = 5
    lib.use_runtime_value_input_data_ports[0] = True
    root.add_state(lib)
    root.set_start_state(lib)
    root.add_transition("LIBINS", 0, "LIBUSR", 0)
    return StateMachine(root)


def main():
    out = os.path.abspath(sys.argv[1])
    os.makedirs(out, exist_ok=True)
    save(counting_loop(), out, "counting_loop")
    save(all_types(), out, "all_types")
    save(library_user(out), out, "library_user")
    print("written to", out)


if __name__ == "__main__":
    main()
