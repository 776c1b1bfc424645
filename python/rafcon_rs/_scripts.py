"""What the script host asks Python about a `script.py` text: whether running its module again would give
the same globals (then one run's globals serve every run), and whether it compiles (`rafcon validate`)."""

import ast

_DYNAMIC_NAMES = {"globals", "vars", "locals", "exec", "eval", "__file__", "__builtins__", "__import__",
                  "setattr", "delattr", "sys"}


def definitions_only(source):
    """True if running the module again would give the same globals: its body only imports modules and
    defines undecorated functions with constant defaults, and no code can rebind a global, reach the
    globals dict, use __file__ or change a function object."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return False
    functions = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, ast.FunctionDef) and not node.decorator_list and node.returns is None:
            a = node.args
            defaults = list(a.defaults) + [d for d in a.kw_defaults if d is not None]
            annotated = [x for x in a.posonlyargs + a.args + a.kwonlyargs if x.annotation is not None]
            if a.vararg is not None and a.vararg.annotation is not None:
                annotated.append(a.vararg)
            if a.kwarg is not None and a.kwarg.annotation is not None:
                annotated.append(a.kwarg)
            if not annotated and all(isinstance(d, ast.Constant) for d in defaults):
                functions.add(node.name)
                continue
        return False
    for node in ast.walk(tree):
        if isinstance(node, (ast.Global, ast.Nonlocal)):
            return False
        if isinstance(node, ast.Name) and node.id in _DYNAMIC_NAMES:
            return False
        if isinstance(node, ast.Attribute) and node.attr.startswith("__"):
            return False
        if (isinstance(node, ast.Attribute) and isinstance(node.ctx, (ast.Store, ast.Del))
                and isinstance(node.value, ast.Name) and node.value.id in functions):
            return False
    return True


def compile_error(source, filename):
    """`None` if `source` compiles, else (message, line, column) of the error, as Python reports it."""
    try:
        compile(source, filename, "exec", dont_inherit=True)
    except SyntaxError as e:
        return ("%s: %s" % (type(e).__name__, e.msg), e.lineno or 0, e.offset or 0)
    except (ValueError, TypeError) as e:  # e.g. a NUL byte in the source
        return ("%s: %s" % (type(e).__name__, e), 0, 0)
    return None
