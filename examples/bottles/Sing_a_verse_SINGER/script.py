def plural(n):
    return "1 bottle" if n == 1 else "%d bottles" % n


def execute(self, inputs, outputs, gvm):
    n = inputs["bottles_left"]
    self.logger.info("%s of lemonade in the fridge, %s of lemonade.", plural(n), plural(n))
    outputs["verses_sung"] = inputs["verses_sung"] + 1
    return "success"
