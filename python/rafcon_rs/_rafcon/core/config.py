"""`rafcon.core.config`: `global_config`, RAFCON's core configuration (its keys and defaults, a config.yaml
read as RAFCON reads it). The keys rafcon-rs acts on: `LIBRARY_PATHS` (with `library_manager.initialize()`),
`IN_MEMORY_EXECUTION_HISTORY_ENABLE`, `SCRIPT_RECOMPILATION_ON_STATE_EXECUTION`, `STORAGE_PATH_WITH_STATE_NAME`,
`MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH`."""

import copy
import os

from rafcon.utils import log

logger = log.get_logger(__name__)

CONFIG_FILE = "config.yaml"
RELATIVE_PATH_KEYWORD = "$RELATIVE_PATH"

# RAFCON's default core configuration (its keys and values).
_DEFAULTS = {
    "TYPE": "SM_CONFIG",
    "LIBRARY_PATHS": {
        "generic": "${RAFCON_LIB_PATH}/generic",
        "tutorials": "${RAFCON_LIB_PATH}/../examples/tutorials",
        "ros2": "${RAFCON_LIB_PATH}/../examples/ros2_libraries",
        "advanced_examples": "${RAFCON_LIB_PATH}/../examples/functionality_examples",
    },
    "LIBRARY_RECOVERY_MODE": False,
    "LOAD_SM_WITH_CHECKS": True,
    "STORAGE_PATH_WITH_STATE_NAME": True,
    "MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH": "None",  # RAFCON compat: its default config file reads as the string
    "NO_PROGRAMMATIC_CHANGE_OF_LIBRARY_STATES_PERFORMED": False,
    "IN_MEMORY_EXECUTION_HISTORY_ENABLE": True,
    "FILE_SYSTEM_EXECUTION_HISTORY_ENABLE": False,
    "EXECUTION_LOG_PATH": "%RAFCON_TEMP_PATH_BASE/execution_logs",
    "EXECUTION_LOG_SET_READ_AND_WRITABLE_FOR_ALL": False,
    "SCRIPT_RECOMPILATION_ON_STATE_EXECUTION": True,
}

DEFAULT_CONFIG = "TYPE: SM_CONFIG\n"


class ConfigError(Exception):
    pass


class Config(object):
    """Key → value, starting from RAFCON's defaults; `load` reads a config.yaml over them."""

    keys_requiring_state_machine_refresh = set()
    keys_requiring_restart = ()

    def __init__(self, logger_object=None):
        self._config_dict = copy.deepcopy(_DEFAULTS)
        self.path = None
        self.config_file_path = None
        self.keys_not_to_fill_up = set()
        self.default_config = DEFAULT_CONFIG

    def load(self, config_file=None, path=None):
        """Reads `path/config_file` (default `config.yaml`); keys it does not set keep their defaults. A
        missing file leaves the defaults (as RAFCON does, which would also write them there)."""
        from rafcon_rs import _native
        if config_file is None:
            config_file = CONFIG_FILE
        if path is None:
            path = os.path.join(os.path.expanduser("~"), ".config", "rafcon")
        file_path = os.path.join(path, config_file)
        self._config_dict = copy.deepcopy(_DEFAULTS)
        self.path = path
        self.config_file_path = file_path
        if not os.path.isfile(file_path):
            return
        with open(file_path) as f:
            text = f.read()
        loaded = _native.load_yaml(text)
        if loaded is None:
            return
        if not isinstance(loaded, dict):
            raise ConfigError("The config file {0} holds no mapping".format(file_path))
        if loaded.get("TYPE", "SM_CONFIG") != "SM_CONFIG":
            raise ConfigError("Type should be SM_CONFIG for state machine configuration. "
                              "Please add \"TYPE: SM_CONFIG\" to your config.yaml file.")
        self._config_dict.update(loaded)

    def get_config_value(self, key, default=None):
        value = self._config_dict.get(key, default)
        if self.path is not None and isinstance(value, str) and RELATIVE_PATH_KEYWORD in value:
            value = value.replace(RELATIVE_PATH_KEYWORD + "{", self.path + os.path.sep).replace("}", "")
        return value

    def set_config_value(self, key, value):
        self._config_dict[key] = value

    def as_dict(self):
        return dict(self._config_dict)

    @property
    def keys(self):
        return set(self._config_dict.keys())

    def is_config_loaded_from_file(self):
        return self.path is not None

    def save_configuration(self):
        """rafcon-rs does not write config files."""


global_config = Config(logger)
