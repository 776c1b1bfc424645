"""`rafcon.core.id_generator`: the ids and default names RAFCON gives new elements, drawn as RAFCON draws
them (process-wide counters; state ids from Python's `random`), so that a program that builds a machine gets
the same ids and names with rafcon-rs as with RAFCON (and `random.seed` makes them repeatable in both)."""

import random
import string
import uuid

STATE_ID_LENGTH = 6
experiment_id = str(uuid.uuid1())

state_name_counter = 0
state_machine_id_counter = 0
transition_id_counter = 0
data_flow_id_counter = 0
script_id_counter = 0
run_id_counter = 0
history_item_id_counter = 0

used_global_variable_ids = []


def generate_state_name_id():
    """The number in the default name of a new state (`ExecutionState 3`)."""
    global state_name_counter
    state_name_counter += 1
    return state_name_counter


def generate_state_machine_id():
    global state_machine_id_counter
    state_machine_id_counter += 1
    return state_machine_id_counter


def generate_transition_id():
    global transition_id_counter
    transition_id_counter += 1
    return transition_id_counter


def generate_data_flow_id():
    global data_flow_id_counter
    data_flow_id_counter += 1
    return data_flow_id_counter


def generate_script_id():
    global script_id_counter
    script_id_counter += 1
    return script_id_counter


def _smallest_unused(used):
    candidate = 0
    taken = set(used)
    while candidate in taken:
        candidate += 1
    return candidate


def generate_outcome_id(used_outcome_ids):
    """The smallest non-negative id not in `used_outcome_ids`."""
    return _smallest_unused(used_outcome_ids)


def generate_data_port_id(used_data_port_ids):
    """The smallest non-negative id not in `used_data_port_ids`."""
    return _smallest_unused(used_data_port_ids)


def generate_semantic_data_key(used_semantic_keys):
    n = 0
    while "semantic data key " + str(n) in used_semantic_keys:
        n += 1
    return "semantic data key " + str(n)


def run_id_generator():
    global run_id_counter
    run_id_counter += 1
    return experiment_id + ".run_id." + "%020d" % run_id_counter


def history_item_id_generator():
    global history_item_id_counter
    history_item_id_counter += 1
    return experiment_id + ".history_item_id." + "%020d" % history_item_id_counter


def state_id_generator(size=STATE_ID_LENGTH, chars=string.ascii_uppercase, used_state_ids=None):
    """`size` random letters of `chars` (Python's `random`), not in `used_state_ids`."""
    new_id = "".join(random.choice(chars) for _ in range(size))
    while used_state_ids is not None and new_id in used_state_ids:
        new_id = "".join(random.choice(chars) for _ in range(size))
    return new_id


def global_variable_id_generator(size=10, chars=string.ascii_uppercase):
    new_id = "".join(random.choice(chars) for _ in range(size))
    while new_id in used_global_variable_ids:
        new_id = "".join(random.choice(chars) for _ in range(size))
    used_global_variable_ids.append(new_id)
    return new_id
