"""`rafcon.core.script`: `Script`, the script of an execution state (`state.script.script` is its text), and
the text a new execution state starts with."""

# RAFCON compat (spec 2.7): the script.py RAFCON gives a new execution state (written to every saved one
# that never got another).
DEFAULT_SCRIPT = ('\ndef execute(self, inputs, outputs, gvm):\n    self.logger.info("Hello {}".format(self.name))\n'
                  '    self.preemptive_wait(2)\n    return "success"\n')


class Script(object):
    """The script of a state: `script` (its text, read and written through the state), `filename`, `path`."""

    def __init__(self, path=None, filename=None, parent=None):
        self._state = parent
        self.filename = filename if filename is not None else "script.py"
        self._path = path

    @property
    def parent(self):
        return self._state

    @property
    def script(self):
        return self._state.script_text if self._state is not None else DEFAULT_SCRIPT

    @script.setter
    def script(self, text):
        if not isinstance(text, str):
            raise ValueError("The script text needs to be a string")
        self._state.script_text = text

    @property
    def path(self):
        if self._path is not None:
            return self._path
        return None if self._state is None else self._state.file_system_path

    def set_script_without_compilation(self, script_text):
        self.script = script_text

    def compile_module(self):
        """Compiles the text (as RAFCON does before a run); a `SyntaxError` is raised."""
        compile(self.script, self.filename, "exec")
