def execute(self, inputs, outputs, gvm):
    """Waits until the state is preempted (a concurrency sibling finishes, or the machine stops)."""
    self.preemptive_wait()
    return "preempted"
