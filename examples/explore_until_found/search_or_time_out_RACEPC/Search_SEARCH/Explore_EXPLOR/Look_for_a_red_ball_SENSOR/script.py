def execute(self, inputs, outputs, gvm):
    world = inputs["world"]
    outputs["steps"] = world.steps
    for pos, colour in world.look().items():
        if colour == "red":
            self.logger.info("red ball at %s after %d steps", pos, world.steps)
            outputs["ball_at"] = pos
            return "found"
    return "nothing"
