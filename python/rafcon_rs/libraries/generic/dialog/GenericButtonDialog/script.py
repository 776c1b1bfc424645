def ask(self, title, text, options, entry=None, checkboxes=()):
    """The operator's answer (rafcon-rs: the terminal or the GUI of `rafcon serve`); None if preempted."""
    try:
        from rafcon_rs import ask_dialog
    except ImportError:
        self.logger.error("this dialog library needs rafcon-rs; under RAFCON use RAFCON's generic libraries")
        return {"option": None, "text": None, "checked": [False] * len(checkboxes)}
    return ask_dialog(str(title or ""), str(text or ""), [str(o) for o in options], entry,
                      [str(c) for c in checkboxes])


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
