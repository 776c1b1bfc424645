"""RAFCON's default logging set-up (its logging.conf: the corpus's RAFCON_LOGGING_CONF is dropped before the first
`rafcon` import) as a program sees it: the levels and handlers of the `rafcon` and root loggers after it, a program's own handler added on the root logger afterwards (the record names it gets from
a script's `self.logger` and from `rafcon.utils.log.get_logger`, shortened by RAFCON's log view handler), the
VERBOSE level by name and number."""
import logging
import os

os.environ.pop("RAFCON_LOGGING_CONF", None)
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine
from rafcon.utils import log

from _helpers import outcome, run, setup, show

rafcon_logger = logging.getLogger("rafcon")
show("rafcon logger: level", logging.getLevelName(rafcon_logger.level), "propagate", rafcon_logger.propagate)
show("rafcon handlers", [(type(h).__name__, logging.getLevelName(h.level)) for h in rafcon_logger.handlers])
show("root: level", logging.getLevelName(logging.getLogger().level))
show("VERBOSE", logging.VERBOSE, logging.getLevelName(5))


class Collect(logging.Handler):
    def __init__(self):
        logging.Handler.__init__(self, level=logging.DEBUG)
        self.seen = []

    def emit(self, record):
        if record.name in ("talker", "program part", "rafcon.talker", "rafcon.program part"):
            self.seen.append((record.name, record.levelname, record.getMessage()))


collect = Collect()
logging.getLogger().addHandler(collect)
logging.getLogger().setLevel(logging.DEBUG)
setup()
s = ExecutionState("talker", state_id="TALKER")
s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    self.logger.verbose('a verbose line')\n"
                 "    self.logger.debug('a debug line')\n"
                 "    self.logger.info('an info line')\n"
                 "    self.logger.warning('a warning')\n"
                 "    return 0\n")
run(StateMachine(s))
log.get_logger("program part").info("from the program")
show("run:", outcome(s))
for entry in collect.seen:
    show("root handler got", entry)
