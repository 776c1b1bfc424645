def execute(self, inputs, outputs, gvm):
    outputs["bottles_left"] = inputs["bottles"]
    self.logger.info("The fridge holds %d bottles of lemonade", inputs["bottles"])
    return "success"
