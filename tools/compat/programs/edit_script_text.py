"""script_text: the default script of a new execution state, setting and reading it back, a decider's default."""
import hashlib

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID

from _helpers import show

s = ExecutionState("scripted", state_id="SCRIPT")
default = s.script_text
show("default script lines", len(default.splitlines()), hashlib.sha256(default.encode()).hexdigest()[:16])
show(default)
s.script_text = "def execute(self, inputs, outputs, gvm):\n    return 'success'\n"
show("set:", repr(s.script_text))
b = BarrierConcurrencyState("b", state_id="BARRIE")
d = b.states[UNIQUE_DECIDER_STATE_ID].script_text
show("decider default", hashlib.sha256(d.encode()).hexdigest()[:16])
show(d)
