"""`rafcon.core.storage.storage`: state machine folders read and written as RAFCON writes them (byte for
byte), by rafcon-rs's loader and saver."""

import os

import rafcon
from rafcon_rs import _native
from rafcon.utils import log

logger = log.get_logger(__name__)

FILE_NAME_META_DATA = "meta_data.json"
FILE_NAME_META_DATA_SM = "sm_meta_data.json"
FILE_NAME_CORE_DATA = "core_data.json"
FILE_NAME_CORE_DATA_OLD = "meta.json"
SCRIPT_FILE = "script.py"
SEMANTIC_DATA_FILE = "semantic_data.json"
STATEMACHINE_FILE = "statemachine.json"
STATEMACHINE_FILE_OLD = "statemachine.yaml"
ID_NAME_DELIMITER = "_"


def save_state_machine_to_path(state_machine, base_path, delete_old_state_machine=False, as_copy=False):
    """Writes `state_machine` to the folder `base_path` (made if missing); unless `as_copy`, the machine's
    `file_system_path` is then `base_path`."""
    import errno
    import shutil
    from rafcon.core.config import global_config
    if delete_old_state_machine and os.path.exists(base_path):
        shutil.rmtree(base_path)
    # as RAFCON: the folder is made first, then the machine is written into it
    if not os.path.exists(base_path):
        os.makedirs(base_path)
    if not os.path.isdir(base_path):
        raise NotADirectoryError(errno.ENOTDIR, "cannot save a state machine into a file", base_path)
    doc = state_machine._doc()
    if doc is None:
        raise AttributeError("the state machine has no root state")
    _native.set_header(doc, None if state_machine.version is None else str(state_machine.version),
                       state_machine.creation_time, rafcon.__version__)
    max_length = global_config.get_config_value("MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH")
    _native.save(doc, base_path, bool(global_config.get_config_value("STORAGE_PATH_WITH_STATE_NAME", True)),
                 None if max_length in (None, "None") else int(max_length))
    if not as_copy:
        state_machine.file_system_path = base_path
        state_machine.marked_dirty = False


def load_state_machine_from_path(base_path, state_machine_id=None):
    """Reads the machine in `base_path` (the folder or its statemachine.json) with the library manager's
    roots; `ValueError` if there is none there, `ValueError` naming the problem if it cannot be read."""
    from rafcon.core.state_machine import StateMachine
    path = base_path
    if os.path.isfile(path):
        path = os.path.dirname(path)
    if not os.path.exists(os.path.join(path, STATEMACHINE_FILE)) and \
            not os.path.exists(os.path.join(path, STATEMACHINE_FILE_OLD)):
        raise ValueError("Provided path doesn't contain a valid state machine: {0}".format(base_path))
    if os.path.exists(os.path.join(path, STATEMACHINE_FILE)):
        import json
        with open(os.path.join(path, STATEMACHINE_FILE)) as f:
            header = json.load(f)  # RAFCON's class for a broken file: json.JSONDecodeError
        root_id = header.get("root_state_storage_id", header.get("root_state_id", "")) \
            if isinstance(header, dict) else ""
        root_folder = os.path.join(path, root_id) if root_id else path
        if not any(os.path.exists(os.path.join(root_folder, f)) for f in (FILE_NAME_CORE_DATA,
                                                                         FILE_NAME_CORE_DATA_OLD)):
            # RAFCON compat: RAFCON logs the missing root state's file and returns None
            logger.error("Data file not found: {0}".format(os.path.join(root_folder, FILE_NAME_CORE_DATA)))
            return None
    doc, diagnostics = _native.load(path, process_roots=True)
    errors = [d for d in diagnostics if d["severity"] == "error"]
    for d in diagnostics:
        if d["severity"] != "error" and d["rule"].startswith("library"):
            logger.warning(d["message"])
    if doc is None:
        raise ValueError("State machine {0} could not be loaded: {1}".format(
            base_path, "; ".join(e["message"] for e in errors) or "no root state"))
    for e in errors:
        logger.error(e["message"])
    sm = StateMachine._of_doc(doc, state_machine_id)
    sm.file_system_path = base_path
    sm.marked_dirty = False
    return sm


def get_storage_id_for_state(state):
    """The folder name of a state: its name (cut and cleaned as RAFCON does) and id, or its id alone."""
    from rafcon.core.config import global_config
    if global_config.get_config_value("STORAGE_PATH_WITH_STATE_NAME"):
        max_length = global_config.get_config_value("MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH")
        if max_length == "None":
            max_length = None
        return _native.storage_id(state.name, state.state_id, True, max_length)
    return state.state_id


def clean_path(base_path):
    return base_path


def find_library_dependencies_via_grep(library_root_path, library_path=None, library_name=None):
    import subprocess
    library_dependencies = []
    args = ["grep", "-rl", "library_name\": \"{}\"".format(library_name), library_root_path] if library_name else \
        ["grep", "-rl", "library_path\": \"{}\"".format(library_path), library_root_path]
    try:
        out = subprocess.run(args, capture_output=True, text=True).stdout
    except OSError:
        return library_dependencies
    for line in out.splitlines():
        if line.endswith(FILE_NAME_CORE_DATA):
            library_dependencies.append(os.path.dirname(line))
    return library_dependencies
