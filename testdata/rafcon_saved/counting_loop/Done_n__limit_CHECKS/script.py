def execute(self, inputs, outputs, gvm):
    return "done" if inputs["n"] >= inputs["limit"] else "again"
