"""Which robot is this? Robot descriptions as data files, and their loader.

A robot is a YAML file (`ers210.yaml`, `go1.yaml`, ...) whose every number carries its source in
a comment. `description` holds the schema (`Robot`, `Leg`, `Joint`, ...); `loader` finds and
validates the files (`load`, `available`).

    >>> from quadgait import robots
    >>> spec = robots.load("ers210")
    >>> spec.legs["fl"].l2
    0.064
"""

from quadgait.files import DataFileError
from quadgait.robots.description import (
    LEG_NAMES,
    Body,
    Chain,
    GaitLimits,
    Joint,
    Leg,
    Robot,
    Servo,
)
from quadgait.robots.loader import available, load

__all__ = [
    "LEG_NAMES",
    "Body",
    "Chain",
    "DataFileError",
    "GaitLimits",
    "Joint",
    "Leg",
    "Robot",
    "Servo",
    "available",
    "load",
]
