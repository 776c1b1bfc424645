def execute(self, inputs, outputs, gvm):
    world = inputs["world"]
    world.move()
    # Driving takes time; a preempted robot stops at once.
    if self.preemptive_wait(0.002):
        return "preempted"
    outputs["world"] = world
    return "success"
