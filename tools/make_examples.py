"""Builds the runnable example machines of examples/ with RAFCON's Python API and saves them with RAFCON
itself, so that they are RAFCON machines in every respect. Needs the RAFCON venv of ../shared/bench
(install_rafcon.sh); not run in CI.

    <venv>/bin/python tools/make_examples.py examples
"""
import builtins
import os
import re
import shutil
import sys

builtins.__dict__.setdefault("_", lambda s: s)

from rafcon.core.state_machine import StateMachine  # noqa: E402
from rafcon.core.states.execution_state import ExecutionState  # noqa: E402
from rafcon.core.states.hierarchy_state import HierarchyState  # noqa: E402
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState  # noqa: E402
from rafcon.core.state_elements.logical_port import Outcome  # noqa: E402
from rafcon.core.storage import storage  # noqa: E402


def save(sm, out, name):
    path = os.path.join(out, name)
    shutil.rmtree(path, ignore_errors=True)
    storage.save_state_machine_to_path(sm, path, delete_old_state_machine=True)
    sj = os.path.join(path, "statemachine.json")
    text = open(sj).read()
    text = re.sub(r'"creation_time": "[^"]*"', '"creation_time": "2024-01-01 00:00:00"', text)
    open(sj, "w").write(text)
    return path


def script(text):
    return text.strip("\n") + "\n"


def bottles():
    """The tutorial: a counting loop with a scoped variable, in the spirit of RAFCON's 99 bottles."""
    root = HierarchyState("bottles of lemonade", state_id="BOTTLE")
    root.add_input_data_port("bottles", "int", 5, data_port_id=0)
    root.add_output_data_port("verses", "int", 0, data_port_id=1)
    root.add_scoped_variable("bottles_left", "int", 0, scoped_variable_id=2)
    root.add_scoped_variable("verses_sung", "int", 0, scoped_variable_id=3)

    fill = ExecutionState("Fill the fridge", state_id="FILLUP")
    fill.add_input_data_port("bottles", "int", 5, data_port_id=0)
    fill.add_output_data_port("bottles_left", "int", 0, data_port_id=1)
    fill.script_text = script('''
def execute(self, inputs, outputs, gvm):
    outputs["bottles_left"] = inputs["bottles"]
    self.logger.info("The fridge holds %d bottles of lemonade", inputs["bottles"])
    return "success"
''')

    sing = ExecutionState("Sing a verse", state_id="SINGER")
    sing.add_input_data_port("bottles_left", "int", 0, data_port_id=0)
    sing.add_input_data_port("verses_sung", "int", 0, data_port_id=1)
    sing.add_output_data_port("verses_sung", "int", 0, data_port_id=2)
    sing.script_text = script('''
def plural(n):
    return "1 bottle" if n == 1 else "%d bottles" % n


def execute(self, inputs, outputs, gvm):
    n = inputs["bottles_left"]
    self.logger.info("%s of lemonade in the fridge, %s of lemonade.", plural(n), plural(n))
    outputs["verses_sung"] = inputs["verses_sung"] + 1
    return "success"
''')

    drink = ExecutionState("Take one out", state_id="DRINKS")
    drink.add_input_data_port("bottles_left", "int", 0, data_port_id=0)
    drink.add_output_data_port("bottles_left", "int", 0, data_port_id=1)
    drink.script_text = script('''
def execute(self, inputs, outputs, gvm):
    left = inputs["bottles_left"] - 1
    outputs["bottles_left"] = left
    self.logger.info("Take one out, share it around: %d left.", left)
    # The global variable counts bottles across runs of the machine in one process.
    gvm.set_variable("bottles_drunk", gvm.get_variable("bottles_drunk", default=0) + 1)
    return "success"
''')

    check = ExecutionState("Any left?", state_id="ANYLFT", outcomes={0: Outcome(0, "empty"), 1: Outcome(1, "more")})
    check.add_input_data_port("bottles_left", "int", 0, data_port_id=0)
    check.script_text = script('''
def execute(self, inputs, outputs, gvm):
    return "more" if inputs["bottles_left"] > 0 else "empty"
''')

    for s in (fill, sing, drink, check):
        root.add_state(s)
    root.set_start_state(fill)
    root.add_transition("FILLUP", 0, "SINGER", None)
    root.add_transition("SINGER", 0, "DRINKS", None)
    root.add_transition("DRINKS", 0, "ANYLFT", None)
    root.add_transition("ANYLFT", 1, "SINGER", None)
    root.add_transition("ANYLFT", 0, "BOTTLE", 0)
    root.add_data_flow("BOTTLE", 0, "FILLUP", 0)
    root.add_data_flow("FILLUP", 1, "BOTTLE", 2)
    root.add_data_flow("BOTTLE", 2, "SINGER", 0)
    root.add_data_flow("BOTTLE", 3, "SINGER", 1)
    root.add_data_flow("SINGER", 2, "BOTTLE", 3)
    root.add_data_flow("BOTTLE", 2, "DRINKS", 0)
    root.add_data_flow("DRINKS", 1, "BOTTLE", 2)
    root.add_data_flow("BOTTLE", 2, "ANYLFT", 0)
    root.add_data_flow("BOTTLE", 3, "BOTTLE", 1)
    return StateMachine(root)


def explore_until_found():
    """The RAFCON paper's figure 2: explore until a red ball is found, or a timer preempts the search."""
    root = HierarchyState("find the red ball", state_id="FINDRB",
                          outcomes={0: Outcome(0, "success"), 1: Outcome(1, "gave up")})
    root.add_input_data_port("time_limit", "float", 3.0, data_port_id=0)
    root.add_input_data_port("seed", "int", 7, data_port_id=1)
    root.add_output_data_port("ball_at", "object", None, data_port_id=2)
    root.add_output_data_port("steps", "int", 0, data_port_id=3)

    race = PreemptiveConcurrencyState("search or time out", state_id="RACEPC",
                                      outcomes={0: Outcome(0, "found"), 1: Outcome(1, "timeout")})
    race.add_input_data_port("time_limit", "float", 3.0, data_port_id=0)
    race.add_input_data_port("seed", "int", 7, data_port_id=1)
    race.add_output_data_port("ball_at", "object", None, data_port_id=2)
    race.add_output_data_port("steps", "int", 0, data_port_id=3)

    explore = HierarchyState("Explore", state_id="EXPLOR", outcomes={0: Outcome(0, "found")})
    explore.add_input_data_port("seed", "int", 7, data_port_id=0)
    explore.add_output_data_port("ball_at", "object", None, data_port_id=1)
    explore.add_output_data_port("steps", "int", 0, data_port_id=2)
    explore.add_scoped_variable("world", "object", None, scoped_variable_id=3)

    make_world = ExecutionState("Make world", state_id="WORLDS")
    make_world.add_input_data_port("seed", "int", 7, data_port_id=0)
    make_world.add_output_data_port("world", "object", None, data_port_id=1)
    make_world.script_text = script('''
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
''')

    move = ExecutionState("Move", state_id="MOVEON")
    move.add_input_data_port("world", "object", None, data_port_id=0)
    move.add_output_data_port("world", "object", None, data_port_id=1)
    move.script_text = script('''
def execute(self, inputs, outputs, gvm):
    world = inputs["world"]
    world.move()
    # Driving takes time; a preempted robot stops at once.
    if self.preemptive_wait(0.002):
        return "preempted"
    outputs["world"] = world
    return "success"
''')

    sense = ExecutionState("Look for a red ball", state_id="SENSOR",
                           outcomes={0: Outcome(0, "found"), 1: Outcome(1, "nothing")})
    sense.add_input_data_port("world", "object", None, data_port_id=0)
    sense.add_output_data_port("ball_at", "object", None, data_port_id=1)
    sense.add_output_data_port("steps", "int", 0, data_port_id=2)
    sense.script_text = script('''
def execute(self, inputs, outputs, gvm):
    world = inputs["world"]
    outputs["steps"] = world.steps
    for pos, colour in world.look().items():
        if colour == "red":
            self.logger.info("red ball at %s after %d steps", pos, world.steps)
            outputs["ball_at"] = pos
            return "found"
    return "nothing"
''')

    stop = ExecutionState("Stop the motors", state_id="STOPMO")
    stop.script_text = script('''
def execute(self, inputs, outputs, gvm):
    # A preemption handler: runs after Explore was preempted, also on a stop of the whole machine.
    self.logger.info("search preempted: motors stopped")
    gvm.set_variable("motors_stopped", True)
    return "success"
''')

    for s in (make_world, move, sense):
        explore.add_state(s)
    explore.set_start_state(make_world)
    explore.add_transition("WORLDS", 0, "MOVEON", None)
    explore.add_transition("MOVEON", 0, "SENSOR", None)
    explore.add_transition("SENSOR", 1, "MOVEON", None)
    explore.add_transition("SENSOR", 0, "EXPLOR", 0)
    explore.add_data_flow("EXPLOR", 0, "WORLDS", 0)
    explore.add_data_flow("WORLDS", 1, "EXPLOR", 3)
    explore.add_data_flow("EXPLOR", 3, "MOVEON", 0)
    explore.add_data_flow("MOVEON", 1, "EXPLOR", 3)
    explore.add_data_flow("EXPLOR", 3, "SENSOR", 0)
    explore.add_data_flow("SENSOR", 1, "EXPLOR", 1)
    explore.add_data_flow("SENSOR", 2, "EXPLOR", 2)

    # Explore, wrapped so that its preemption handler runs inside the concurrency branch.
    searcher = HierarchyState("Search", state_id="SEARCH", outcomes={0: Outcome(0, "found")})
    searcher.add_input_data_port("seed", "int", 7, data_port_id=0)
    searcher.add_output_data_port("ball_at", "object", None, data_port_id=1)
    searcher.add_output_data_port("steps", "int", 0, data_port_id=2)
    searcher.add_state(explore)
    searcher.add_state(stop)
    searcher.set_start_state(explore)
    searcher.add_transition("EXPLOR", 0, "SEARCH", 0)
    searcher.add_transition("EXPLOR", -2, "STOPMO", None)
    searcher.add_transition("STOPMO", 0, "SEARCH", -2)
    searcher.add_data_flow("SEARCH", 0, "EXPLOR", 0)
    searcher.add_data_flow("EXPLOR", 1, "SEARCH", 1)
    searcher.add_data_flow("EXPLOR", 2, "SEARCH", 2)

    timer = ExecutionState("Timer", state_id="TIMERS", outcomes={0: Outcome(0, "timeout")})
    timer.add_input_data_port("time_limit", "float", 3.0, data_port_id=0)
    timer.script_text = script('''
def execute(self, inputs, outputs, gvm):
    if self.preemptive_wait(inputs["time_limit"]):
        return "preempted"
    self.logger.info("no red ball within %.1f s", inputs["time_limit"])
    return "timeout"
''')

    race.add_state(searcher)
    race.add_state(timer)
    race.add_transition("SEARCH", 0, "RACEPC", 0)
    race.add_transition("TIMERS", 0, "RACEPC", 1)
    race.add_data_flow("RACEPC", 1, "SEARCH", 0)
    race.add_data_flow("RACEPC", 0, "TIMERS", 0)
    race.add_data_flow("SEARCH", 1, "RACEPC", 2)
    race.add_data_flow("SEARCH", 2, "RACEPC", 3)

    grasp = ExecutionState("Grasp the ball", state_id="GRASPS")
    grasp.add_input_data_port("ball_at", "object", None, data_port_id=0)
    grasp.script_text = script('''
def execute(self, inputs, outputs, gvm):
    self.logger.info("grasping the red ball at %s", inputs["ball_at"])
    gvm.set_variable("ball_grasped", True)
    return "success"
''')

    report = ExecutionState("Report failure", state_id="REPORT")
    report.script_text = script('''
def execute(self, inputs, outputs, gvm):
    self.logger.warning("time is up: no red ball found")
    return "success"
''')

    for s in (race, grasp, report):
        root.add_state(s)
    root.set_start_state(race)
    root.add_transition("RACEPC", 0, "GRASPS", None)
    root.add_transition("RACEPC", 1, "REPORT", None)
    root.add_transition("GRASPS", 0, "FINDRB", 0)
    root.add_transition("REPORT", 0, "FINDRB", 1)
    root.add_data_flow("FINDRB", 0, "RACEPC", 0)
    root.add_data_flow("FINDRB", 1, "RACEPC", 1)
    root.add_data_flow("RACEPC", 2, "GRASPS", 0)
    root.add_data_flow("RACEPC", 2, "FINDRB", 2)
    root.add_data_flow("RACEPC", 3, "FINDRB", 3)
    return StateMachine(root)


def ask_the_operator():
    """RAFCON's generic libraries in use: print_info, a dialog with two options, wait. Built against RAFCON's
    own generic libraries; runs with rafcon-rs's (libraries/generic) mounted under the same key."""
    import rafcon
    from rafcon.core.config import global_config
    from rafcon.core.singleton import library_manager
    from rafcon.core.states.library_state import LibraryState
    generic = os.path.join(os.path.dirname(rafcon.__file__), "share", "rafcon", "libraries", "generic")
    global_config.set_config_value("LIBRARY_PATHS", {"generic": generic})
    library_manager.initialize()

    root = HierarchyState("ask the operator", state_id="ASKOPR",
                          outcomes={0: Outcome(0, "went on"), 1: Outcome(1, "stopped")})
    root.add_input_data_port("pause", "float", 0.1, data_port_id=0)
    hello = LibraryState("generic", "print_info", state_id="HELLOS", name="Say hello")
    ask = LibraryState("generic/dialog", "Dialog [2 options]", state_id="ASKDLG", name="Go on?")
    wait = LibraryState("generic", "wait", state_id="WAITAB", name="Wait a bit")
    for s in (hello, ask, wait):
        root.add_state(s)
    hello.input_data_port_runtime_values[0] = "Hello from a generic library"
    hello.use_runtime_value_input_data_ports[0] = True
    for port_id, value in ((1, "Go on?"), (2, "The robot waits for your decision"), (3, "go on"), (4, "stop")):
        ask.input_data_port_runtime_values[port_id] = value
        ask.use_runtime_value_input_data_ports[port_id] = True
    root.set_start_state(hello)
    root.add_transition("HELLOS", 0, "ASKDLG", None)
    root.add_transition("ASKDLG", 0, "WAITAB", None)
    root.add_transition("ASKDLG", 1, "ASKOPR", 1)
    root.add_transition("ASKDLG", -1, "ASKOPR", 1)
    root.add_transition("WAITAB", 0, "ASKOPR", 0)
    root.add_data_flow("ASKOPR", 0, "WAITAB", 27)
    return StateMachine(root)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "examples"
    print(save(bottles(), out, "bottles"))
    print(save(explore_until_found(), out, "explore_until_found"))
    print(save(ask_the_operator(), out, "ask_the_operator"))
