def execute(self, inputs, outputs, gvm):
    self.preemptive_wait(inputs["duration"])
    return 0
