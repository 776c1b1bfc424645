def execute(self, inputs, outputs, gvm):
    """Waits `time` seconds; a preemption ends the wait at once."""
    if self.preemptive_wait(inputs["time"]):
        return "preempted"
    return "end"
