"""`rafcon.core.execution.base_execution_history`: the base of RAFCON's execution history classes."""


class BaseExecutionHistory(object):
    def __init__(self, initial_prev=None, root_state_name="", consumer_manager=None):
        self.initial_prev = initial_prev
        self.root_state_name = root_state_name
        self.consumer_manager = consumer_manager

    def destroy(self):
        self.initial_prev = None

    def shutdown(self):
        pass

    def __len__(self):
        return 0

    def get_last_history_item(self):
        return None
