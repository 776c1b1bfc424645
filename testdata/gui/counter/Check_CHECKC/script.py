def execute(self, inputs, outputs, gvm):
    self.preemptive_wait(0.3)
    if inputs["n"] >= inputs["limit"]:
        return "done"
    return "again"
