"""`rafcon.core.start`: RAFCON's headless start-up, on rafcon-rs: `setup_environment`, `setup_configuration`,
`open_state_machine`, `start_state_machine`, `wait_for_state_machine_finished` and `main` (the
`rafcon_core` command line: `-o PATH... [-c CONFIG] [-s START_STATE_PATH] [-r]`)."""

import argparse
import os
import signal
import sys
import time

import rafcon.core.singleton as core_singletons
from rafcon.core.config import global_config
from rafcon.core.states.state import StateExecutionStatus
from rafcon.core.storage import storage
from rafcon.utils import log

logger = log.get_logger("rafcon.start.core")

_user_abort = False


def pre_setup_plugins():
    """RAFCON's plugins are not loaded by rafcon-rs."""


def post_setup_plugins(parser_result):
    """RAFCON's plugins are not loaded by rafcon-rs."""


def setup_environment():
    """Makes sure `RAFCON_LIB_PATH` is set (to rafcon-rs's libraries, which hold `generic`)."""
    if not os.environ.get("RAFCON_LIB_PATH", None):
        from rafcon_rs import _package_libraries
        folder = _package_libraries()
        if folder:
            os.environ["RAFCON_LIB_PATH"] = folder
        else:
            logger.warning("Could not find root directory of RAFCON libraries. Please specify manually using the "
                           "env var RAFCON_LIB_PATH")
    import builtins
    if "_" not in builtins.__dict__:
        builtins.__dict__["_"] = lambda s: s


def parse_state_machine_path(path):
    if os.path.exists(os.path.join(path, storage.STATEMACHINE_FILE)) or \
            os.path.exists(os.path.join(path, storage.STATEMACHINE_FILE_OLD)):
        return path
    raise argparse.ArgumentTypeError("Failed to open {0}: {1} not found in path".format(path,
                                                                                       storage.STATEMACHINE_FILE))


def setup_argument_parser():
    parser = argparse.ArgumentParser(description="Start RAFCON", fromfile_prefix_chars="@")
    parser.add_argument("-o", "--open", type=parse_state_machine_path, dest="state_machine_path", metavar="path",
                        nargs="+", help="the state machines to open (folders holding a statemachine.json)")
    parser.add_argument("-c", "--config", metavar="path", dest="config_path", default=None, nargs="?",
                        help="path to the configuration file config.yaml")
    parser.add_argument("-r", "--remote", action="store_true", help="remote control mode")
    parser.add_argument("-s", "--start_state_path", metavar="path", dest="start_state_path", default=None,
                        nargs="?", help="path of state ids to the state to start from")
    return parser


def setup_configuration(config_path):
    """Reads the config file `config_path` (or the default location when None) and initialises the library
    manager with its `LIBRARY_PATHS`."""
    if config_path is not None:
        folder, file_name = os.path.split(config_path)
        if not file_name:
            file_name = None
        global_config.load(config_file=file_name, path=folder or ".")
    else:
        global_config.load(path=config_path)
    core_singletons.library_manager.initialize()


def open_state_machine(state_machine_path):
    """Loads the machine in `state_machine_path` and registers it with the state machine manager."""
    sm = storage.load_state_machine_from_path(state_machine_path)
    core_singletons.state_machine_manager.add_state_machine(sm)
    return sm


def start_state_machine(sm, start_state_path=None):
    core_singletons.state_machine_execution_engine.start(sm.state_machine_id, start_state_path=start_state_path)


def wait_for_state_machine_finished(state_machine):
    """Waits until the machine's run has ended."""
    engine = core_singletons.state_machine_execution_engine
    while not engine.join(0.5):
        if _user_abort:
            return
    # the root's status is INACTIVE once the run has ended
    while state_machine.root_state.state_execution_status is not StateExecutionStatus.INACTIVE:
        time.sleep(0.01)


def signal_handler(signal_number, frame=None):
    global _user_abort
    engine = core_singletons.state_machine_execution_engine
    core_singletons.shut_down_signal = signal_number
    logger.info("Shutting down ...")
    try:
        if not engine.finished_or_stopped():
            engine.stop()
            engine.join(3)
    except Exception:
        logger.exception("Could not stop state machine")
    _user_abort = True


def register_signal_handlers(callback):
    for code in [signal.SIGHUP, signal.SIGINT, signal.SIGTERM]:
        signal.signal(code, callback)


def main(optional_args=None):
    """RAFCON's headless start: opens the machines given with `-o`, runs the first and waits for its end."""
    register_signal_handlers(signal_handler)
    logger.info("initialize RAFCON ... ")
    pre_setup_plugins()
    setup_environment()
    parser = setup_argument_parser()
    user_input = parser.parse_args(optional_args) if optional_args else parser.parse_args()
    if not user_input.state_machine_path:
        logger.error("You have to specify a valid state machine path")
        sys.exit(-1)
    setup_configuration(user_input.config_path)
    post_setup_plugins(user_input)
    first_sm = None
    for sm_path in user_input.state_machine_path:
        sm = open_state_machine(sm_path)
        if first_sm is None:
            first_sm = sm
    if not user_input.remote:
        start_state_machine(first_sm, user_input.start_state_path)
        wait_for_state_machine_finished(first_sm)
    else:
        while not _user_abort:
            time.sleep(1)
    logger.info("State machine execution finished!")
    core_singletons.global_variable_manager.destroy_all_variables()


if __name__ == "__main__":
    main()
