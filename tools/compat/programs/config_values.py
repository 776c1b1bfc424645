"""global_config: defaults of the core configuration, set_config_value/get_config_value, a default for unknown
keys, loading a config.yaml of the program's own."""
import os

from rafcon.core.config import global_config

from _helpers import fmt, show

KEYS = ["IN_MEMORY_EXECUTION_HISTORY_ENABLE", "FILE_SYSTEM_EXECUTION_HISTORY_ENABLE", "LOAD_SM_WITH_CHECKS",
        "STORAGE_PATH_WITH_STATE_NAME", "MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH", "LIBRARY_RECOVERY_MODE",
        "SCRIPT_RECOMPILATION_ON_STATE_EXECUTION", "NO_PROGRAMMATIC_CHANGE_OF_LIBRARY_STATES_PERFORMED", "TYPE"]
for k in KEYS:
    show(k, fmt(global_config.get_config_value(k)))
show("unknown", global_config.get_config_value("NO_SUCH_KEY"), global_config.get_config_value("NO_SUCH_KEY", 42))
show("library path keys", sorted(global_config.get_config_value("LIBRARY_PATHS")))
global_config.set_config_value("MY_SETTING", {"a": [1, 2]})
show("set MY_SETTING", fmt(global_config.get_config_value("MY_SETTING")))
global_config.set_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE", False)
show("set history off", global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE"))
os.makedirs("conf")
with open("conf/config.yaml", "w") as f:
    f.write("TYPE: SM_CONFIG\nSTORAGE_PATH_WITH_STATE_NAME: False\nLIBRARY_PATHS: {lib: ./somewhere}\n")
global_config.load(config_file="config.yaml", path="conf")
show("loaded: storage names", global_config.get_config_value("STORAGE_PATH_WITH_STATE_NAME"),
     "libraries", fmt(global_config.get_config_value("LIBRARY_PATHS")),
     "history (default again)", global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE"))
