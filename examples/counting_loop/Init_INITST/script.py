def execute(self, inputs, outputs, gvm):
    outputs["start"] = 0
    return 0
