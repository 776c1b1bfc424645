def execute(self, inputs, outputs, gvm):
    self.preemptive_wait(0.3)
    outputs["n"] = inputs["n"] + 1
    self.logger.info("counting")
    return "success"
