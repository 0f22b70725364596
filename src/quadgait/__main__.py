"""`python -m quadgait`, and the `quadgait` console script: the `quadgait` command."""

import sys

from quadgait import stopping


def main() -> int:
    stopping.catch_early()  # a Ctrl-C during the imports below (seconds) is held, not lost
    from quadgait.cli import main as command

    return command()


if __name__ == "__main__":
    sys.exit(main())
