"""RAFCON's logging conventions: the level VERBOSE (5, below DEBUG) with `Logger.verbose`, and loggers
under the `rafcon.` namespace."""

import logging

VERBOSE = 5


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
