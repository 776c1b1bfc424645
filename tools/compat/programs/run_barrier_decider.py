"""A barrier concurrency state: every branch runs, the decider reads their outcomes, errors and outputs
(get_outcome_for_state_name, get_errors_for_state_name, get_outcome_for_state_id) and picks the outcome."""
from rafcon.core.state_elements.data_port import OutputDataPort
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import executed, outcome, result, run, setup, show

setup()
root = HierarchyState("root", state_id="ROOTBA")
root.add_output_data_port("total", "int", 0)
root.add_output_data_port("verdict", "str", "")
b = BarrierConcurrencyState("Both arms", state_id="BOTHAR")
b.add_output_data_port("total", "int", 0)
b.add_output_data_port("verdict", "str", "")
b.add_outcome("partial")
branches = [("LEFTAR", "left", "    outputs['v'] = 3\n    return 0\n"),
            ("RIGHTA", "right", "    outputs['v'] = 4\n    return 'done'\n"),
            ("BROKEN", "broken", "    outputs['v'] = 100\n    return 1 // 0\n")]
decider = b.states[UNIQUE_DECIDER_STATE_ID]
for i, (sid, name, body) in enumerate(branches):
    s = ExecutionState(name, state_id=sid)
    s.add_output_data_port("v", "int", 0)
    s.add_outcome("done")
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + body
    b.add_state(s)
    port = decider.add_input_data_port("v_" + name, "int", 0)
    b.add_data_flow(sid, s.get_io_data_port_id_from_name_and_type("v", OutputDataPort), UNIQUE_DECIDER_STATE_ID, port)
decider.add_output_data_port("total", "int", 0)
decider.add_output_data_port("verdict", "str", "")
decider.add_outcome("partial")
decider.script_text = (
    "def execute(self, inputs, outputs, gvm):\n"
    "    outputs['total'] = sum(v for k, v in inputs.items() if k.startswith('v_') and v is not None)\n"
    "    parts = []\n"
    "    for n in ('left', 'right', 'broken'):\n"
    "        o = self.get_outcome_for_state_name(n)\n"
    "        e = self.get_errors_for_state_name(n)\n"
    "        parts.append('%s=%s/%s' % (n, None if o is None else o.name, type(e).__name__))\n"
    "    o = self.get_outcome_for_state_id('RIGHTA')\n"
    "    parts.append('by id: %s' % o.name)\n"
    "    outputs['verdict'] = ', '.join(parts)\n"
    "    return 'partial' if self.get_errors_for_state_name('broken') is not None else 0\n")
dec_out = {p.name: k for k, p in decider.output_data_ports.items()}
b_out = {p.name: k for k, p in b.output_data_ports.items()}
for n in ("total", "verdict"):
    b.add_data_flow(UNIQUE_DECIDER_STATE_ID, dec_out[n], "BOTHAR", b_out[n])
b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BOTHAR", 0)
b.add_transition(UNIQUE_DECIDER_STATE_ID, 1, "BOTHAR", 1)
root.add_state(b)
root.set_start_state(b)
root.add_transition("BOTHAR", 0, "ROOTBA", 0)
root.add_transition("BOTHAR", 1, "ROOTBA", 0)
root.add_data_flow("BOTHAR", b_out["total"], "ROOTBA", 0)
root.add_data_flow("BOTHAR", b_out["verdict"], "ROOTBA", 1)
sm = StateMachine(root)
run(sm)
result(sm)
show("barrier outcome", outcome(b))
for sid, _, _ in branches:
    show(sid, "outcome", outcome(b.states[sid]))
show("executed (sorted, branches run concurrently):", sorted(executed(sm)))
