def execute(self, inputs, outputs, gvm):
    if self.preemptive_wait(inputs["time_limit"]):
        return "preempted"
    self.logger.info("no red ball within %.1f s", inputs["time_limit"])
    return "timeout"
