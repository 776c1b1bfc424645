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
