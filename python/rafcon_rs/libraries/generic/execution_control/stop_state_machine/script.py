from rafcon.core.singleton import state_machine_execution_engine


def execute(self, inputs, outputs, gvm):
    """Stopping the state machine this state runs in, as RAFCON's execution engine does."""
    self.logger.info("Stopping the state machine")
    state_machine_execution_engine.stop()
    return "success"
