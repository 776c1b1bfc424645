def execute(self, inputs, outputs, gvm):
    self.logger.warning("time is up: no red ball found")
    return "success"
