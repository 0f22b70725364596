"""Who drives the joints this frame, the walk or a fixed motion? Handing over between them.

A robot either walks (`quadgait.engine`) or plays a fixed motion (`quadgait.motion`). The
`Conductor` decides, one motion frame at a time, which of the two gives the twelve targets, for
the robot link's control loop and the simulation's benches alike:

* walking -> a motion (`play`): the walk finishes the stride it is in (the gait clock completes
  its period, `Engine.frames_left_in_stride`; at once when the legs are at rest), then the
  motion starts from the targets the walk left (it blends in within its first key pose's time);
* the motion plays through the servo limits, and its last pose is held (`holding`) when it is
  done, until the next walk command that is not zero;
* a motion -> walking: the robot goes to the gait's standing pose (`motion.to_standing`), and the
  engine takes over from there (its servo limits start at that pose) with the command it has; a
  motion stopped on the way (`stop_motion`) goes there at once;
* a fall: when the body lies on its side or back (`motion.lying`, from the torso's tilt) or, while
  walking, has fallen by the walk's measure (`measure.has_fallen`), the robot waits for its body
  to come to rest (`SETTLE_MOVE`, `SETTLE_TURN` over `SETTLE_WINDOW`), plays the get-up that fits
  how it lies (`motion.get_up`: side, mirrored side or back; `stand` if it lies upright enough),
  and stands in the gait's pose; if it still lies fallen after the get-up, it tries again. The
  torso's pose is needed for this (simulation, motion capture); a body that does not report it
  only reports its fall (`fallen`).

The walk command is zero from the moment a motion takes over (a robot that got up does not walk
off by itself); `accepts_command` says when a new one is taken: while walking, holding a done
motion, or standing up (then it is kept for when the robot stands). While a motion plays
(handing over, playing, settling after a fall, getting up) commands are refused by the caller.
"""

from __future__ import annotations

import enum
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgait import motion as motion_module
from quadgait.backend import BodyState
from quadgait.command import Command
from quadgait.engine import Engine
from quadgait.motion import Motion, MotionPlayer
from quadgait.robots import Robot

SETTLE_WINDOW = 0.1
"""s over which a fallen body must have kept still before a get-up starts (0.2 s, 4 mm and 3°
before: over 100 falls, 73% up within 3 s against 80% with 0.1 s; 0.05 s gave 78%)."""
SETTLE_MOVE = 0.002
"""Kept still: the torso moved less than this over the window, m (20 mm/s)."""
SETTLE_TURN = np.radians(1.5)
"""... and turned less than this, rad."""
SETTLE_LONGEST = 1.5
"""s after which a get-up starts even if the body still rocks."""
_STILL = Command()

STANDING_PACE = 0.6
"""rad/s: the move to the gait's standing pose after a motion takes its largest joint change at
this mean pace (at least `STANDING_LEAST`): from `sit` (1.54 rad) 2.6 s; in 1.25 s the body
tips over backwards. Slower where a joint would need it (`motion.plan`)."""
STANDING_LEAST = 0.05
"""s: the shortest move to the standing pose (a get-up ends in it: then the move is only this)."""


class Phase(enum.StrEnum):
    """What drives the joints."""

    WALKING = "walking"
    """The engine, with the walk command."""
    HANDING_OVER = "handing_over"
    """The engine, finishing the stride it is in before a motion starts."""
    PLAYING = "playing"
    """A motion asked for (`play`)."""
    HOLDING = "holding"
    """A motion is done; its last pose is held until a walk command."""
    SETTLING = "settling"
    """Fallen: the servos hold their targets while the body comes to rest."""
    GETTING_UP = "getting_up"
    """Fallen: the get-up that fits how the body lies."""
    STANDING = "standing"
    """To the gait's standing pose, then walking."""


PLAYING_PHASES = frozenset({Phase.HANDING_OVER, Phase.PLAYING, Phase.SETTLING, Phase.GETTING_UP})
"""While in these the robot refuses walk commands."""


@dataclass(frozen=True)
class MotionStatus:
    """What the robot is doing besides walking, for telemetry (`as_dict`).

    `name`: the motion asked for, or the get-up (`stand` back to the gait's pose after a motion
    keeps the name of the motion it follows); `phase`; `progress`: share of that phase's motion
    played, 0 to 1 (0 while handing over or settling); `done`: the motion asked for has played
    to its end (a stopped one has not); `attempts`: get-ups tried since the fall.
    """

    name: str
    phase: Phase
    progress: float
    done: bool
    attempts: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "phase": self.phase.value,
            "progress": round(self.progress, 6),
            "done": self.done,
            "attempts": self.attempts,
        }


class MotionBusyError(RuntimeError):
    """A request the conductor cannot take now (a motion plays, or the robot gets up); the
    message says why."""


class Conductor:
    """The walk and the fixed motions of one robot, frame by frame: `step(state)` each frame.

    `engine`: the robot's walking engine (kept: its gait, clock and frame count run on while a
    motion plays, so that frame numbers stay continuous). `recover`: get up after a fall (where
    the torso pose is known).
    """

    def __init__(self, robot: Robot, engine: Engine, recover: bool = True) -> None:
        self.robot = robot
        self.engine = engine
        # Getting up needs the robot's get-ups (and `stand`) among its shipped motions.
        needed = {*motion_module.GET_UPS.values(), "stand"}
        self.recover = recover and needed <= set(motion_module.shipped(robot.name))
        self.phase = Phase.WALKING
        self.command = Command()
        self.targets = engine.targets.copy()
        self.player: MotionPlayer | None = None
        self.name: str | None = None
        self.done = False
        self.attempts = 0
        self.falls = 0
        self._queued: Motion | None = None
        self._queued_angles: np.ndarray | None = None
        self._stride_left = 0
        self._settle: deque[np.ndarray] = deque(maxlen=max(2, round(SETTLE_WINDOW / engine.frame)))
        self._settled_for = 0

    # -- requests ----------------------------------------------------------------------------------

    @property
    def accepts_command(self) -> bool:
        """Whether a new walk command is taken now (see the module's docstring)."""
        return self.phase not in PLAYING_PHASES

    def set_command(self, command: Command) -> None:
        """The walk command from the next frame; raises `MotionBusyError` while a motion plays."""
        if not self.accepts_command:
            raise MotionBusyError(
                f"motion {self.name!r} is {self.phase.value.replace('_', ' ')}: walk commands "
                "are refused until it is done (or stop it with stop_motion)"
            )
        self.command = command
        if self.phase is Phase.HOLDING and command != _STILL:
            self._stand()  # a motion done: to the standing pose, then walk with this command

    def play(self, motion: Motion, angles: np.ndarray | None = None) -> None:
        """Play a motion: after the stride under way, or at once when not walking. Raises
        `MotionBusyError` while the robot has fallen and is getting up. `angles`: the motion's key
        poses as `motion.key_angles` gives them, where the caller has them."""
        if self.phase in (Phase.SETTLING, Phase.GETTING_UP):
            raise MotionBusyError(
                f"the robot is getting up after a fall ({self.phase.value.replace('_', ' ')})"
            )
        self.name, self.done, self.attempts = motion.name, False, 0
        if self.phase in (Phase.WALKING, Phase.HANDING_OVER):
            self._queued, self._queued_angles = motion, angles
            self._stride_left = self.engine.frames_left_in_stride()
            self.phase = Phase.HANDING_OVER
            if self._stride_left == 0:
                self._start_queued()
            return
        self._start(Phase.PLAYING, motion, angles)

    def stop_motion(self) -> str | None:
        """Stop the motion asked for (handing over, playing or held): the robot goes to the
        gait's standing pose, then walks on its next command. The motion's name, or None if
        none was playing. A get-up after a fall is not stopped (`reset` is the test's way)."""
        if self.phase in (Phase.WALKING, Phase.SETTLING, Phase.GETTING_UP):
            return None
        name = self.name
        if self.phase is Phase.HANDING_OVER:
            self._queued = None
            self._walk()
        elif self.phase in (Phase.PLAYING, Phase.HOLDING):
            self.command = Command()
            self._stand()
        return name

    def reset(self) -> np.ndarray:
        """Drop any motion and walk on: the pose (12,) to put the body back in by hand, the
        walk's targets while walking, else the gait's standing pose."""
        if self.phase is not Phase.WALKING:
            self.targets = motion_module.standing_pose(self.robot, self.engine.gait)
        self._queued, self.player, self.name = None, None, None
        self.attempts = 0
        self._walk()
        return self.targets.copy()

    # -- state -------------------------------------------------------------------------------------

    @property
    def fallen(self) -> bool:
        """Whether the robot lies fallen and is getting up."""
        return self.phase in (Phase.SETTLING, Phase.GETTING_UP)

    def status(self) -> MotionStatus | None:
        """What the robot does besides walking, or None while it walks."""
        if self.phase is Phase.WALKING or self.name is None:
            return None
        progress = 0.0
        if self.phase in (Phase.PLAYING, Phase.GETTING_UP, Phase.STANDING) and self.player:
            progress = self.player.progress
        elif self.phase is Phase.HOLDING:
            progress = 1.0
        return MotionStatus(self.name, self.phase, progress, self.done, self.attempts)

    # -- the motion frame --------------------------------------------------------------------------

    def step(self, state: BodyState | None) -> np.ndarray:
        """This frame's twelve targets (rad), from the body's last state (None before any)."""
        if state is not None and self.recover and state.torso is not None:
            self._watch_for_fall(state)
        phase = self.phase
        if phase in (Phase.WALKING, Phase.HANDING_OVER):
            self.targets = self.engine.step(self.command)
            if phase is Phase.HANDING_OVER:
                self._stride_left -= 1
                if self._stride_left <= 0:
                    self._start_queued()
            return self.targets
        # A motion (or the hold, or the settling) drives the joints; the engine's clock runs on
        # at a zero command, its servo limits kept at the targets sent, for the hand-back.
        self.engine.step(_STILL)
        if phase is Phase.SETTLING:
            self._settling(state)
        elif phase is not Phase.HOLDING and self.player is not None:
            self.targets = self.player.step()
            if self.player.done:
                self._finished(state)
        self.engine.targets[:] = self.targets
        return self.targets

    # -- the phases --------------------------------------------------------------------------------

    def _start(self, phase: Phase, motion: Motion, angles: np.ndarray | None = None) -> None:
        self.player = MotionPlayer(self.robot, motion, self.targets, angles=angles)
        self.phase = phase

    def _start_queued(self) -> None:
        motion, self._queued = self._queued, None
        self.command = Command()
        if motion is not None:
            self._start(Phase.PLAYING, motion, self._queued_angles)

    def _stand(self) -> None:
        """To the gait's standing pose, then walking."""
        pose = motion_module.standing_pose(self.robot, self.engine.gait)
        seconds = max(STANDING_LEAST, float(np.abs(pose - self.targets).max()) / STANDING_PACE)
        to_standing = motion_module.to_standing(self.robot, self.engine.gait, seconds)
        self._start(Phase.STANDING, to_standing)

    def _walk(self) -> None:
        self.phase, self.player = Phase.WALKING, None
        self.engine.targets[:] = self.targets

    def _finished(self, state: BodyState | None) -> None:
        if self.phase is Phase.PLAYING:
            self.done = True
            self.phase = Phase.HOLDING
        elif self.phase is Phase.GETTING_UP:
            if state is not None and state.torso is not None and self._lies_fallen(state):
                self._fell()  # still down: settle and try again
            else:
                self._stand()
        elif self.phase is Phase.STANDING:
            self._walk()

    def _lies_fallen(self, state: BodyState) -> bool:
        """Lying on its side or back, or (walking, getting up) fallen by the walk's measure
        (`BodyState.fallen`: `measure.has_fallen` against the height it stood at). While a
        motion asked for plays or is held the height is not judged (`lie`, `sit`)."""
        if motion_module.lying(state.torso) is not None:
            return True
        return self.phase in (Phase.WALKING, Phase.HANDING_OVER, Phase.GETTING_UP) and bool(
            state.fallen
        )

    def _watch_for_fall(self, state: BodyState) -> None:
        if self.phase in (Phase.SETTLING, Phase.GETTING_UP):
            return
        if self._lies_fallen(state):
            self.falls += 1
            self._queued = None
            self.name = None
            self.done = False
            self.attempts = 0
            self._fell()

    def _fell(self) -> None:
        self.command = Command()
        self.phase, self.player = Phase.SETTLING, None
        self.name = self.name or "fallen"
        self._settle.clear()
        self._settled_for = 0

    def _settling(self, state: BodyState | None) -> None:
        if state is None or state.torso is None:
            return
        self._settled_for += 1
        self._settle.append(np.asarray(state.torso, dtype=float).copy())
        window = self._settle
        still = False
        if len(window) == window.maxlen:
            first, last = window[0], window[-1]
            moved = float(np.linalg.norm(last[:3] - first[:3]))
            turned = 2.0 * float(np.arccos(min(1.0, abs(float(np.dot(first[3:], last[3:]))))))
            still = moved < SETTLE_MOVE and turned < SETTLE_TURN
        if still or self._settled_for * self.engine.frame >= SETTLE_LONGEST:
            get_up = motion_module.get_up(self.robot, state.torso)
            if get_up is None:
                get_up = motion_module.resolve("stand", self.robot)
            self.attempts += 1
            self.name = get_up.name
            self._start(Phase.GETTING_UP, get_up)
