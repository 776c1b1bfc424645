def execute(self, inputs, outputs, gvm):
    # A preemption handler: runs after Explore was preempted, also on a stop of the whole machine.
    self.logger.info("search preempted: motors stopped")
    gvm.set_variable("motors_stopped", True)
    return "success"
