"""`rafcon.core.execution.execution_history_factory`: RAFCON's factory of execution histories (in memory)."""

from rafcon.core.execution.in_memory_execution_history import InMemoryExecutionHistory


class ExecutionHistoryFactory(object):
    @staticmethod
    def get_execution_history(initial_prev=None, root_state_name="", consumer_manager=None):
        return InMemoryExecutionHistory(initial_prev, root_state_name, consumer_manager)
