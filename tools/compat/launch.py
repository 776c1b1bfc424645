"""Runs one acceptance program as a plain script: `launch.py [--compat] PROGRAM`.

With --compat, `import rafcon_rs.compat` comes first (issue #13: it is placed before any `rafcon` import), so the
program's `rafcon.*` imports resolve to rafcon-rs. The program's folder is put first on sys.path (as `python
PROGRAM` does) for its helpers. An exception the program lets escape is printed as its class name on stdout, so
both sides compare it; the process then ends at once, so threads a program left running cannot keep it alive.
"""

import os
import runpy
import sys
import traceback


def main():
    args = sys.argv[1:]
    if args and args[0] == "--compat":
        args = args[1:]
        try:
            import rafcon_rs.compat  # noqa: F401  (the point of the launcher)
        except BaseException:
            traceback.print_exc()
            sys.stdout.write("COMPAT-IMPORT-FAILED\n")
            sys.stdout.flush()
            os._exit(3)
    program = os.path.abspath(args[0])
    sys.argv = [program] + args[1:]
    sys.path.insert(0, os.path.dirname(program))
    code = 0
    try:
        runpy.run_path(program, run_name="__main__")
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException as e:
        traceback.print_exc()
        sys.stdout.write("uncaught exception: %s\n" % type(e).__name__)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
