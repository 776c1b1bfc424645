def execute(self, inputs, outputs, gvm):
    self.preemptive_wait(0.3)
    self.logger.info("finished counting")
    gvm.set_variable("final_count", inputs["n"])
    return "success"
