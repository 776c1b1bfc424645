"""Builds rafcon-rs's own `generic` library set (libraries/generic) with RAFCON's Python API and saves it with
RAFCON itself. The interface of every library (folder, port names, ids, types and defaults, outcome ids
and names) is that of RAFCON's generic libraries, so that a machine using `generic/...` runs with ours
mounted under the same root key; the scripts are rafcon-rs's own. Dialogs go through rafcon-rs's
`rafcon_rs.ask_dialog` (the terminal, the GUI of `rafcon serve`, or closed unanswered with a warning).
Needs the RAFCON venv; not run in CI.

    <venv>/bin/python tools/make_generic_libraries.py libraries/generic
"""
import builtins
import os
import re
import shutil
import sys

builtins.__dict__.setdefault("_", lambda s: s)

from rafcon.core.state_machine import StateMachine  # noqa: E402
from rafcon.core.states.execution_state import ExecutionState  # noqa: E402
from rafcon.core.state_elements.logical_port import Outcome  # noqa: E402
from rafcon.core.storage import storage  # noqa: E402


def save(root, out, folder):
    sm = StateMachine(root)
    path = os.path.join(out, folder)
    shutil.rmtree(path, ignore_errors=True)
    storage.save_state_machine_to_path(sm, path, delete_old_state_machine=True)
    sj = os.path.join(path, "statemachine.json")
    text = open(sj).read()
    text = re.sub(r'"creation_time": "[^"]*"', '"creation_time": "2024-01-01 00:00:00"', text)
    open(sj, "w").write(text)


def state(name, state_id, outcomes, inputs=(), outputs=(), script="", description=None):
    """An execution state; `outcomes` = [(id, name)], ports = [(id, name, type, default)]."""
    s = ExecutionState(name, state_id=state_id, outcomes={i: Outcome(i, n) for i, n in outcomes})
    for pid, pname, ptype, default in inputs:
        s.add_input_data_port(pname, ptype, default, data_port_id=pid)
    for pid, pname, ptype, default in outputs:
        s.add_output_data_port(pname, ptype, default, data_port_id=pid)
    s.script_text = script.strip("\n") + "\n"
    if description:
        s.description = description
    return s


# The part every dialog script shares: ask, and tell a preemption from an unanswered close.
ASK = '''
def ask(self, title, text, options, entry=None, checkboxes=()):
    """The operator's answer (rafcon-rs: the terminal or the GUI of `rafcon serve`); None if preempted."""
    try:
        from rafcon_rs import ask_dialog
    except ImportError:
        self.logger.error("this dialog library needs rafcon-rs; under RAFCON use RAFCON's generic libraries")
        return {"option": None, "text": None, "checked": [False] * len(checkboxes)}
    return ask_dialog(str(title or ""), str(text or ""), [str(o) for o in options], entry,
                      [str(c) for c in checkboxes])
'''


def button_dialog(name, state_id, n):
    """2ButtonDialog / 3ButtonDialog: exactly n buttons, one outcome each."""
    outcomes = [(i, "button_%d" % (i + 1)) for i in range(n)]
    default_buttons = ["Ok", "Cancel", "Do nothing"][:n]
    return state(name, state_id, outcomes,
                 inputs=[(0, "abort_on_quit", "bool", False), (2, "message_text", "str", "Text"),
                         (3, "buttons", "list", default_buttons)],
                 script=ASK + '''

def execute(self, inputs, outputs, gvm):
    buttons = inputs["buttons"] or []
    if len(buttons) != %d:
        self.logger.error("give exactly %d buttons as a list, not %%r" %% (buttons,))
        return "aborted"
    answer = ask(self, "", inputs["message_text"], buttons)
    if answer is None:
        return "preempted"
    if answer["option"] is not None:
        return answer["option"]
    # Closed without a button: aborted if asked to, else the second button (the cancel button).
    return "aborted" if inputs["abort_on_quit"] else 1
''' % (n, n))


def build(out):
    save(state("wait", "WAITTM", [(0, "end")], inputs=[(27, "time", "float", 0.0)], script='''
def execute(self, inputs, outputs, gvm):
    """Waits `time` seconds; a preemption ends the wait at once."""
    if self.preemptive_wait(inputs["time"]):
        return "preempted"
    return "end"
''', description="Waits for `time` seconds (0: returns at once); ends early when preempted."), out, "wait")

    save(state("wait infinitely", "WAITIN", [(0, "end")], script='''
def execute(self, inputs, outputs, gvm):
    """Waits until the state is preempted (a concurrency sibling finishes, or the machine stops)."""
    self.preemptive_wait()
    return "preempted"
''', description="Waits until preempted."), out, "wait infinitely")

    save(state("print info", "PRINTI", [(0, "success")], inputs=[(0, "info_message", "str", None)], script='''
def execute(self, inputs, outputs, gvm):
    """Logs `info_message` at level INFO as this state's logger."""
    self.logger.info(inputs["info_message"])
    return "success"
''', description="Logs info_message (level INFO)."), out, "print_info")

    for folder, verb, call in (("pause_state_machine", "Pausing", "pause"), ("stop_state_machine", "Stopping", "stop")):
        save(state(folder.replace("_", " "), "EXC" + call[:3].upper(), [(0, "success")], script='''
from rafcon.core.singleton import state_machine_execution_engine


def execute(self, inputs, outputs, gvm):
    """%s the state machine this state runs in, as RAFCON's execution engine does."""
    self.logger.info("%s the state machine")
    state_machine_execution_engine.%s()
    return "success"
''' % (verb, verb, call)), out, os.path.join("execution_control", folder))

    d = os.path.join(out, "dialog")
    save(state("Message dialog", "DLGMSG", [(0, "success")],
               inputs=[(0, "abort_on_quit", "bool", False), (1, "message_text", "str", "Text")],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    answer = ask(self, "", inputs["message_text"], ["OK"])
    if answer is None:
        return "preempted"
    if answer["option"] is None and inputs["abort_on_quit"]:
        return "aborted"
    return "success"
'''), d, "MessageDialog")

    save(button_dialog("Two button dialog", "DLGTWO", 2), d, "2ButtonDialog")
    save(button_dialog("Three button dialog", "DLGTRI", 3), d, "3ButtonDialog")

    save(state("Generic button dialog", "DLGGEN", [(0, "reponded")],
               inputs=[(0, "abort_on_quit", "bool", False), (2, "message_text", "str", "Text"),
                       (3, "buttons", "list", ["Ok"])],
               outputs=[(1, "response_id", "int", 0)],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    """response_id: 1 for the first button, 2 for the second, ...; -4 if closed without one."""
    answer = ask(self, "", inputs["message_text"], inputs["buttons"] or [])
    if answer is None:
        return "preempted"
    if answer["option"] is None:
        outputs["response_id"] = -4
        return "aborted" if inputs["abort_on_quit"] else 0
    outputs["response_id"] = answer["option"] + 1
    return 0
'''), d, "GenericButtonDialog")

    save(state("Input dialog", "DLGINP", [(0, "button_1"), (1, "button_2")],
               inputs=[(0, "abort_on_quit", "bool", False), (1, "message_text", "str", "Text"),
                       (2, "buttons", "list", ["Ok", "Cancel"]),
                       (3, "checkbox_text", "str", "Something to check? Leave Empty if not needed.")],
               outputs=[(4, "entered_text", "str", None), (5, "checkbox_state", "bool", False)],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    buttons = inputs["buttons"] or []
    if len(buttons) != 2:
        self.logger.error("give exactly 2 buttons as a list, not %r" % (buttons,))
        return "aborted"
    checkbox = inputs["checkbox_text"]
    answer = ask(self, "", inputs["message_text"], buttons, entry="", checkboxes=[checkbox] if checkbox else [])
    if answer is None:
        return "preempted"
    outputs["entered_text"] = answer["text"] if answer["text"] is not None else ""
    outputs["checkbox_state"] = bool(answer["checked"] and answer["checked"][0])
    if answer["option"] is not None:
        return answer["option"]
    return "aborted" if inputs["abort_on_quit"] else 1
'''), d, "InputDialog")

    save(state("Column checkbox dialog", "DLGCHK", [(0, "button_1"), (1, "button_2")],
               inputs=[(0, "abort_on_quit", "bool", False), (1, "message_text", "str", "Text"),
                       (2, "buttons", "list", ["Ok", "Cancel"]), (3, "checkbox_texts", "list", ["check_1", "check_2"])],
               outputs=[(4, "checkbox_states", "list", None)],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    buttons = inputs["buttons"] or []
    if len(buttons) != 2:
        self.logger.error("give exactly 2 buttons as a list, not %r" % (buttons,))
        return "aborted"
    checkboxes = inputs["checkbox_texts"] or []
    answer = ask(self, "", inputs["message_text"], buttons, checkboxes=checkboxes)
    if answer is None:
        return "preempted"
    outputs["checkbox_states"] = list(answer["checked"])
    if answer["option"] is not None:
        return answer["option"]
    return "aborted" if inputs["abort_on_quit"] else 1
'''), d, "ColumnCheckboxDialog")

    save(state("Show dialog", "DLGSHW", [(0, "done")],
               inputs=[(1, "text", "str", "Decide wisely"), (2, "subtext", "str", "You only have this one chance"),
                       (3, "options", "list", ["Blue pill", "Red pill", "Call Mum"]),
                       (5, "key_mapping", "list", [["1", "kp_1"], ["2", "kp_2"], ["3", "kp_3"]])],
               outputs=[(4, "option", "int", 0)],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    """option: the index of the chosen option (0 = the first); closed without one: aborted. key_mapping
    (keys per option) is for RAFCON's GTK dialog; rafcon-rs's terminal takes the option's number."""
    options = inputs["options"] or []
    answer = ask(self, inputs["text"], inputs["subtext"] or inputs["text"], options)
    if answer is None:
        return "preempted"
    if answer["option"] is None:
        return "aborted"
    outputs["option"] = answer["option"]
    self.logger.debug("User decided: %d => %s" % (answer["option"], options[answer["option"]]))
    return "done"
'''), d, "Show dialog")

    for n in (2, 3):
        inputs = [(1, "text", "str", "Please decide wisely"), (2, "subtext", "str", "You only have this one chance"),
                  (3, "option 1", "str", "Blue pill"), (4, "option 2", "str", "Red pill")]
        if n == 3:
            inputs.append((15, "option 3", "str", "Call Mum"))
        save(state("Dialog [%d options]" % n, "DLGOP%d" % n, [(i, "option %d" % (i + 1)) for i in range(n)],
                   inputs=inputs, script=ASK + '''

def execute(self, inputs, outputs, gvm):
    options = [inputs["option %%d" %% (i + 1)] for i in range(%d)]
    answer = ask(self, inputs["text"], inputs["subtext"] or inputs["text"], options)
    if answer is None:
        return "preempted"
    if answer["option"] is None:
        return "aborted"
    return answer["option"]
''' % n), d, "Dialog [%d options]" % n)

    save(state("Dialog [Info]", "DLGINF", [(0, "done")],
               inputs=[(1, "text", "str", "Information"), (2, "subtext", "str", "... to be filled in"),
                       (3, "button label", "str", "OK")],
               script=ASK + '''

def execute(self, inputs, outputs, gvm):
    """Shows the information until acknowledged (closing the dialog acknowledges it too)."""
    answer = ask(self, inputs["text"], inputs["subtext"] or inputs["text"], [inputs["button label"] or "OK"])
    if answer is None:
        return "preempted"
    return "done"
'''), d, "Dialog [Info]")


if __name__ == "__main__":
    build(sys.argv[1] if len(sys.argv) > 1 else "libraries/generic")
