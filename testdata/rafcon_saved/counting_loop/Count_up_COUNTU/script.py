def execute(self, inputs, outputs, gvm):
    outputs["n"] = inputs["n"] + 1
    return "success"
