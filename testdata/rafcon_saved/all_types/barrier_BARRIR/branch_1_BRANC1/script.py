def execute(self, inputs, outputs, gvm):
    outputs["y"] = inputs["x"] + 1
    return "success"
