def execute(self, inputs, outputs, gvm):
    self.logger.info("grasping the red ball at %s", inputs["ball_at"])
    gvm.set_variable("ball_grasped", True)
    return "success"
