"""RAFCON's logging conventions: the level VERBOSE (5, below DEBUG) with `Logger.verbose`, and loggers
under the `rafcon.` namespace."""

import logging

VERBOSE = 5

# Set by the bootstrap when the `rafcon` command runs in this process: logging goes to the engine's log.
COMMAND = False

# Set by `import rafcon_rs.compat`: the program uses RAFCON's API and gets RAFCON's logging configuration.
COMPAT = False

_configured = False


def add_verbose_level():
    """Adds VERBOSE as RAFCON's `rafcon.utils.log` does; a second call changes nothing."""
    logging.addLevelName(VERBOSE, "VERBOSE")
    if not hasattr(logging.getLoggerClass(), "verbose"):
        def verbose(self, message, *args, **kwargs):
            if self.isEnabledFor(VERBOSE):
                self._log(VERBOSE, message, args, **kwargs)
        logging.getLoggerClass().verbose = verbose
    if not hasattr(logging, "verbose"):
        logging.verbose = lambda message, *args, **kwargs: logging.log(VERBOSE, message, *args, **kwargs)
    logging.VERBOSE = VERBOSE


def rafcon_logger_name(name):
    """RAFCON's `get_logger` namespace: `rafcon.<name>` unless the name already starts with `rafcon.`."""
    return name if name.startswith("rafcon.") else "rafcon." + name


def configure_like_rafcon():
    """RAFCON's logging configuration for a program (not the `rafcon` command): `RAFCON_LOGGING_CONF` (a JSON
    dictConfig) if set, else the `rafcon` loggers from VERBOSE on to stdout, from ERROR on to stderr, with
    RAFCON's format."""
    import json
    import logging.config
    import os
    import sys
    global _configured
    if _configured:
        return
    _configured = True
    add_verbose_level()
    path = os.environ.get("RAFCON_LOGGING_CONF")
    if path:
        with open(path) as f:
            config = json.load(f)
        for handler in config.get("handlers", {}).values():
            if handler.get("()", "").startswith("rafcon."):
                handler["()"] = handler["()"].replace("rafcon.utils.log_helpers.", "rafcon_rs._logging.")
        logging.config.dictConfig(config)
        return
    logging.config.dictConfig({
        "version": 1,
        "disable_existing_loggers": False,
        "loggers": {
            "": {"level": "WARNING", "handlers": []},
            "rafcon": {"level": "VERBOSE", "propagate": True, "handlers": ["stdout", "stderr", "loggingView"]},
            "py": {"level": "WARNING", "propagate": True, "handlers": ["stdout", "stderr", "loggingView"]},
        },
        "handlers": {
            "stdout": {"formatter": "default", "class": "logging.StreamHandler", "level": "VERBOSE",
                       "stream": sys.stdout, "filters": ["belowErrorLevel"]},
            "stderr": {"formatter": "default", "class": "logging.StreamHandler", "level": "ERROR",
                       "stream": sys.stderr},
            "loggingView": {"()": LoggingViewHandler, "level": "VERBOSE"},
        },
        "formatters": {
            "default": {"datefmt": "%Y-%m-%d %H:%M:%S", "format": "%(asctime)s: %(levelname)8s - %(name)s:  %(message)s"},
        },
        "filters": {"belowErrorLevel": {"()": NoHigherLevelFilter, "level": logging.ERROR}},
    })


class NoHigherLevelFilter(object):
    """Lets records below `level` through (RAFCON's `log_helpers.NoHigherLevelFilter`)."""

    def __init__(self, level):
        self.level = level

    def filter(self, record):
        return record.levelno < self.level


class LoggingViewHandler(logging.Handler):
    """RAFCON's handler of the GUI's log view; without a GUI it shows nothing.

    RAFCON compat: it shortens the record's name (`rafcon.` removed) before the record propagates further, so a
    program's own handlers on the root logger see `core.states.state`, or a state's name, as in RAFCON."""

    def emit(self, record):
        record.name = record.name.replace("rafcon.", "")
