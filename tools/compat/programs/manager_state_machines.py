"""The state machine manager: add_state_machine, state_machines, get_state_machine, get_sm_id_for_root_state_id,
active_state_machine_id, get_active_state_machine, remove_state_machine, delete_all_state_machines; machine ids
count up from 1 in a fresh process."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import setup, show, try_call

setup()
smm = core.state_machine_manager
show("initially", sorted(smm.state_machines), "active", smm.active_state_machine_id,
     "get_active", smm.get_active_state_machine())
sms = []
for i, sid in enumerate(("FIRSTM", "SECOND", "THIRDM")):
    root = HierarchyState("machine %d" % i, state_id=sid) if i != 1 else ExecutionState("machine 1", state_id=sid)
    sm = StateMachine(root)
    sms.append(sm)
    show("machine", i, "id", sm.state_machine_id, "add ->", smm.add_state_machine(sm))
show("state_machines", sorted(smm.state_machines), "values are the machines",
     all(smm.state_machines[s.state_machine_id] is s for s in sms))
show("get_state_machine", smm.get_state_machine(sms[1].state_machine_id).root_state.name,
     "unknown", smm.get_state_machine(99))
show("get_sm_id_for_root_state_id", smm.get_sm_id_for_root_state_id("THIRDM"),
     smm.get_sm_id_for_root_state_id("NOPEXX"))
show("active after adding", smm.active_state_machine_id)
smm.active_state_machine_id = sms[1].state_machine_id
show("active set", smm.active_state_machine_id, smm.get_active_state_machine().root_state.name)
try_call("add the same machine again", smm.add_state_machine, sms[0])
try_call("add a non-machine", smm.add_state_machine, "x")
removed = smm.remove_state_machine(sms[1].state_machine_id)
show("removed", removed is sms[1], "left", sorted(smm.state_machines), "active", smm.active_state_machine_id)
try_call("remove unknown", smm.remove_state_machine, 99)
smm.delete_all_state_machines()
show("after delete_all", sorted(smm.state_machines), "active", smm.active_state_machine_id)
sm = StateMachine(HierarchyState("later", state_id="LATERX"))
show("a later machine's id", sm.state_machine_id)
