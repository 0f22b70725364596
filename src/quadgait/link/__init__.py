"""The robot link: the real-time control loop and the live-tuning TCP protocol (paper §5).

* `quadgait.link.protocol` — the JSON-lines messages, version 1, and their validation.
* `quadgait.link.robot` — the control loop: engine + a `quadgait.backend.Backend` (the
  simulated body, `quadgait.sim.backend`, or hardware: docs/hardware.md), every motion frame.
* `quadgait.link.server` — the TCP server in front of it.
* `quadgait.link.client` — `RobotClient`, a method per message and a telemetry iterator.
"""

from quadgait.link.client import RobotClient, RobotError

__all__ = ["RobotClient", "RobotError"]
