def execute(self, inputs, outputs, gvm):
    self.preemptive_wait(0.3)
    return "success"
