"""`rafcon.utils.log`: RAFCON's loggers. `get_logger(name)` returns the logger `rafcon.<name>`: in a script of
the `rafcon` command it prints from INFO (the `--log-level` of `rafcon run`) into the engine's log, tagged with
the running state; in a program it logs as the program's logging configuration says (RAFCON's own after
`import rafcon_rs.compat`)."""

import logging
import warnings

from rafcon_rs import _logging

_logging.add_verbose_level()

VERBOSE = _logging.VERBOSE

# the loggers made so far, by the name asked for
existing_loggers = {}

# root namespace of RAFCON's loggers
rafcon_root = "rafcon"


class RAFCONDeprecationWarning(DeprecationWarning):
    pass


def add_logging_level(level_name, level_num, method_name=None):
    """Adds a logging level to `logging` and a method of that name to its logger class, as RAFCON's
    function does: refused with `AttributeError` if the name is taken."""
    if not method_name:
        method_name = level_name.lower()
    if hasattr(logging, level_name):
        raise AttributeError("{} already defined in logging module".format(level_name))
    if hasattr(logging, method_name):
        raise AttributeError("{} already defined in logging module".format(method_name))
    if hasattr(logging.getLoggerClass(), method_name):
        raise AttributeError("{} already defined in logger class".format(method_name))

    def log_for_level(self, message, *args, **kwargs):
        if self.isEnabledFor(level_num):
            self._log(level_num, message, args, **kwargs)

    def log_to_root(message, *args, **kwargs):
        logging.log(level_num, message, *args, **kwargs)

    logging.addLevelName(level_num, level_name)
    setattr(logging, level_name, level_num)
    setattr(logging.getLoggerClass(), method_name, log_for_level)
    setattr(logging, method_name, log_to_root)


def get_logger(name):
    """The logger `rafcon.<name>` (`name` itself if it starts with `rafcon.`), propagating to the engine's
    log."""
    if name in existing_loggers:
        return existing_loggers[name]
    logger = logging.getLogger(_logging.rafcon_logger_name(name))
    logger.propagate = True
    existing_loggers[name] = logger
    return logger


class log_exceptions(object):
    """Decorator: logs an exception escaping the decorated function (with its traceback) instead of
    raising it; `quit_gui` is accepted and ignored (rafcon-rs has no GTK GUI)."""

    def __init__(self, logger=None, print_stack=True, quit_gui=False):
        self.logger = logger if logger is not None else get_logger("utils.log")
        self.print_stack = print_stack

    def __call__(self, function):
        import functools
        import traceback

        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            try:
                return function(*args, **kwargs)
            except Exception as e:
                if self.print_stack:
                    self.logger.error("Unexpected error: {}\n{}".format(e, traceback.format_exc()))
                else:
                    self.logger.error("Unexpected error: {}".format(e))
        return wrapper


warnings.simplefilter("once", RAFCONDeprecationWarning)
logging.captureWarnings(True)

# A program using RAFCON's API (`import rafcon_rs.compat`) gets RAFCON's logging configuration when it first
# imports a `rafcon` module, as RAFCON configures at its first import; the `rafcon` command logs to its engine;
# a program using only `rafcon_rs` keeps its own logging.
if _logging.COMPAT and not _logging.COMMAND:
    _logging.configure_like_rafcon()
