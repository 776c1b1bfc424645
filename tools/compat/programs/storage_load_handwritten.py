"""A machine folder written by hand in RAFCON's format (statemachine.json, core_data.json, script.py per state, no
meta data): loaded, its tree, run, saved again (what the saver adds or changes)."""
import json
import os

from rafcon.core.storage import storage

import rafcon.core.singleton as core
from _helpers import digest, executed, result, run, setup, show, tree

Q = "rafcon.core.state_elements."


def outcomes(extra=()):
    out = {str(i): {"__jsonqualname__": Q + "logical_port.Outcome", "name": n, "outcome_id": i}
           for i, n in [(-2, "preempted"), (-1, "aborted"), (0, "success")] + list(extra)}
    return out


def port(kind, pid, name, dtype, default):
    return {"__jsonqualname__": Q + "data_port." + kind, "data_port_id": pid, "data_type":
            {"__type__": "__builtin__." + dtype}, "default_value": default, "name": name}


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(data, f, indent=4)


write("hand/statemachine.json", {"creation_time": "2020-02-02 10:00:00", "state_machine_version": None,
                                 "used_rafcon_version": "2.5.2"})
write("hand/core_data.json", {
    "__jsonqualname__": "rafcon.core.states.hierarchy_state.HierarchyState", "data_flows": {
        "1": {"__jsonqualname__": Q + "data_flow.DataFlow", "data_flow_id": 1, "from_key": 0,
              "from_state": "HANDRT", "to_key": 0, "to_state": "DOUBLE"},
        "2": {"__jsonqualname__": Q + "data_flow.DataFlow", "data_flow_id": 2, "from_key": 1,
              "from_state": "DOUBLE", "to_key": 1, "to_state": "HANDRT"}},
    "description": "written by hand", "income": {"__jsonqualname__": Q + "logical_port.Income"},
    "input_data_ports": {"0": port("InputDataPort", 0, "x", "int", 21)}, "name": "hand made",
    "outcomes": outcomes([(1, "odd")]), "output_data_ports": {"1": port("OutputDataPort", 1, "y", "int", None)},
    "scoped_variables": {}, "state_id": "HANDRT", "transitions": {
        "7": {"__jsonqualname__": Q + "transition.Transition", "from_outcome": None, "from_state": None,
              "to_outcome": None, "to_state": "DOUBLE", "transition_id": 7},
        "8": {"__jsonqualname__": Q + "transition.Transition", "from_outcome": 0, "from_state": "DOUBLE",
              "to_outcome": 0, "to_state": "HANDRT", "transition_id": 8},
        "9": {"__jsonqualname__": Q + "transition.Transition", "from_outcome": 1, "from_state": "DOUBLE",
              "to_outcome": 1, "to_state": "HANDRT", "transition_id": 9}}})
write("hand/double_DOUBLE/core_data.json", {
    "__jsonqualname__": "rafcon.core.states.execution_state.ExecutionState", "description": None,
    "income": {"__jsonqualname__": Q + "logical_port.Income"}, "name": "double",
    "input_data_ports": {"0": port("InputDataPort", 0, "x", "int", 0)}, "outcomes": outcomes([(1, "odd")]),
    "output_data_ports": {"1": port("OutputDataPort", 1, "y", "int", 0)}, "state_id": "DOUBLE"})
with open("hand/double_DOUBLE/script.py", "w") as f:
    f.write("def execute(self, inputs, outputs, gvm):\n"
            "    outputs['y'] = inputs['x'] * 2\n"
            "    return 'odd' if inputs['x'] % 2 else 'success'\n")
setup()
sm = storage.load_state_machine_from_path("hand")
tree(sm.root_state)
show("description", sm.root_state.description, "script", repr(sm.root_state.states["DOUBLE"].script_text))
run(sm)
result(sm)
show("executed", executed(sm))
core.state_machine_manager.remove_state_machine(sm.state_machine_id)
storage.save_state_machine_to_path(sm, "resaved")
digest("resaved")
