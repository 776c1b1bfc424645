def execute(self, inputs, outputs, gvm):
    outputs["start"] = 0
    self.preemptive_wait(0.3)
    return "success"
