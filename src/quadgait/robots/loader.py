"""Where do robot descriptions come from? The files shipped beside this module, or any path.

`load` validates a file against the schema (`quadgait.robots.description`) and names the file
and each offending field when it does not fit.
"""

from __future__ import annotations

import os
from pathlib import Path

from quadgait.files import DataFileError, load_model
from quadgait.robots.description import Robot

SHIPPED_DIR = Path(__file__).parent
"""Where the shipped robot files are (`<name>.yaml`)."""


def available() -> list[str]:
    """Names of the robots shipped with quadgait."""
    return sorted(path.stem for path in SHIPPED_DIR.glob("*.yaml"))


def load(name_or_path: str | os.PathLike[str]) -> Robot:
    """Load a shipped robot by name (`"ers210"`) or any robot file by path.

    Raises `DataFileError` naming the file and each offending field.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = SHIPPED_DIR / f"{name_or_path}.yaml"
        if not path.exists():
            raise DataFileError(
                f"unknown robot {str(name_or_path)!r}: shipped robots are {', '.join(available())}"
                " (or give the path of a .yaml file)"
            )
    return load_model(Robot, path)
