def execute(self, inputs, outputs, gvm):
    left = inputs["bottles_left"] - 1
    outputs["bottles_left"] = left
    self.logger.info("Take one out, share it around: %d left.", left)
    # The global variable counts bottles across runs of the machine in one process.
    gvm.set_variable("bottles_drunk", gvm.get_variable("bottles_drunk", default=0) + 1)
    return "success"
