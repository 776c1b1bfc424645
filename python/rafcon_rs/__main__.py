"""`rafcon` and `python -m rafcon_rs`: the `rafcon` command (every subcommand of the binary), run inside this
Python, so that scripts import what this environment has installed."""

import sys


def main():
    """Runs the command of `sys.argv` and exits with its status."""
    from rafcon_rs import _native
    sys.exit(_native.cli_main(["rafcon"] + sys.argv[1:]))


if __name__ == "__main__":
    main()
