def execute(self, inputs, outputs, gvm):
    return "more" if inputs["bottles_left"] > 0 else "empty"
