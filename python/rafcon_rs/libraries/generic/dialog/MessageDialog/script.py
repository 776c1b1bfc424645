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
    answer = ask(self, "", inputs["message_text"], ["OK"])
    if answer is None:
        return "preempted"
    if answer["option"] is None and inputs["abort_on_quit"]:
        return "aborted"
    return "success"
