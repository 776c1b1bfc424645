from rafcon.core.states.execution_state import ExecutionState

def execute(self, inputs, outputs, gvm):
    added = ExecutionState("Added")
    added.script_text = "def execute(self, inputs, outputs, gvm):\n    self.logger.info(\"the added state ran\")\n    return 0\n"
    new_id = self.parent.add_state(added)
    self.parent.add_transition(self.state_id, 0, new_id, None)
    self.parent.add_transition(new_id, 0, self.parent.state_id, 0)
    return 0
