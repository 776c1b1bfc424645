"""History items of a preemptive concurrency state whose winner writes outputs and whose loser is preempted:
the branches' return items with the concurrency state's scoped data, the container items, the outputs."""
from rafcon.core.execution.execution_history_items import CallItem, ConcurrencyItem, ReturnItem
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

from _helpers import fmt, result, run, setup, show

setup()
root = HierarchyState("root", state_id="ROOTPS")
root.add_output_data_port("res", "int", 0)
p = PreemptiveConcurrencyState("race", state_id="RACEXX")
p.add_output_data_port("res", "int", -1)
p.add_scoped_variable("sv", "int", 11)
win = ExecutionState("winner", state_id="WINNER")
win.add_output_data_port("r", "int", 0)
win.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                   "    while not gvm.variable_exist('loser_waits'):\n        self.preemptive_wait(0.01)\n"
                   "    outputs['r'] = 42\n    return 0\n")
lose = ExecutionState("loser", state_id="LOSERX")
lose.add_output_data_port("r", "int", 0)
lose.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    outputs['r'] = 7\n    gvm.set_variable('loser_waits', True)\n"
                    "    self.preemptive_wait()\n    return 0\n")
p.add_state(win)
p.add_state(lose)
p.add_transition("WINNER", 0, "RACEXX", 0)
p.add_data_flow("WINNER", 0, "RACEXX", 0)
p.add_data_flow("LOSERX", 0, "RACEXX", 1)
root.add_state(p)
root.set_start_state("RACEXX")
root.add_transition("RACEXX", 0, "ROOTPS", 0)
root.add_data_flow("RACEXX", 0, "ROOTPS", 0)
sm = StateMachine(root)
run(sm)
result(sm)


def walk(history, indent):
    for item in history:
        pad = "  " * indent
        if isinstance(item, (CallItem, ReturnItem)):
            o = getattr(item, "outcome", None)
            show(pad + type(item).__name__, item.path, item.call_type.name,
                 "outcome", None if o is None else "%d:%s" % (o.outcome_id, o.name),
                 "scoped", fmt({k: (v.name, v.value) for k, v in item.scoped_data.items()}),
                 "io", fmt(dict(item.child_state_input_output_data)))
        else:
            show(pad + type(item).__name__, item.path)
        if isinstance(item, ConcurrencyItem):
            for i, branch in enumerate(item.execution_histories):
                show(pad + "  branch", i, len(branch))
                walk(branch, indent + 2)


walk(sm.execution_histories[0], 0)
show("race scoped data after the run", fmt({k: (v.name, v.value) for k, v in p.scoped_data.items()}))
