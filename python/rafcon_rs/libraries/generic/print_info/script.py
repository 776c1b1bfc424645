def execute(self, inputs, outputs, gvm):
    """Logs `info_message` at level INFO as this state's logger."""
    self.logger.info(inputs["info_message"])
    return "success"
