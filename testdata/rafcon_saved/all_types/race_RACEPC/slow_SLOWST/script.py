def execute(self, inputs, outputs, gvm):
    self.preemptive_wait()
    return 0
