import random


class World:
    """A simulated arena: coloured balls on a grid and a robot walking through it."""

    def __init__(self, seed):
        rng = random.Random(seed)
        self.rng = rng
        self.balls = {(rng.randrange(20), rng.randrange(20)): rng.choice(["blue", "green", "yellow"])
                      for _ in range(12)}
        self.balls[(rng.randrange(20), rng.randrange(20))] = "red"
        self.robot = (10, 10)
        self.steps = 0

    def move(self):
        x, y = self.robot
        dx, dy = self.rng.choice([(1, 0), (-1, 0), (0, 1), (0, -1)])
        self.robot = (min(19, max(0, x + dx)), min(19, max(0, y + dy)))
        self.steps += 1

    def look(self):
        """Balls within two cells of the robot."""
        x, y = self.robot
        return {pos: colour for pos, colour in self.balls.items() if abs(pos[0] - x) <= 2 and abs(pos[1] - y) <= 2}


def execute(self, inputs, outputs, gvm):
    outputs["world"] = World(inputs["seed"])
    return "success"
