"""What are the twelve joint targets this motion frame? The motion engine.

One motion frame (8 ms on the ERS-210), following the paper from the walk command to the servos:

    clock        the gait clock advances by frame / period (so a new period keeps the phase)
    gait         each leg's phase = clock + its α/φ offset (paper §5)
    walk         command -> per-leg stroke vectors, scaled into the step limits (paper §6):
                 one product with a matrix made with the gait, and a table lookup per leg
                 (`feasibility.ScaleTable`), so a new command every frame (a joystick) costs
                 a few microseconds, not a recomputation
    stroke       where each paw is along its stroke at that phase (paper §4), by shape
                 (`GaitArrays.progress`), and the paw there (`stroke.on_stroke`)
    posture      ... in each leg's frame (FH/BH pitch, right side and rear mirrored): the
                 stroke's terms are mapped there once per command, the paw formula then gives
                 the target in the leg's frame directly
    kinematics   closed-form inverse kinematics (paper §3) -> 12 angles
    servo limits each target moves at most max_speed × frame from the last one and stays in
                 its joint range; a non-finite result gives a target inside that window (the
                 window's edge), never a NaN

At a zero command the legs come to rest: the swing's lift fades out over half a period, so the
paws stay on the floor at their stroke centres and the joints hold still (a robot stepping in
place drifts: the tuned trots made 0.6-1.2 m a minute at a zero command). The gait clock runs
on; a command that is not zero lifts the swing paws again from the next frame (the servo limits
make that smooth), so a walk starts within a frame as before. `resting` says how far the legs
are at rest (1: standing, paws down).

A gait's `front_lead` and `back_lead` (s) make the targets lead the clock: each stroke is
evaluated that much later in its period, to make up for the servos' lag behind their targets.

`BatchEngine` runs N robots at once with arrays (for the simulator and the tuner); `Engine` is
the same code for one robot. Gait and command changes take effect at the next frame; the rate
limit makes them smooth (no target jumps), and the clock stays continuous.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadgait import feasibility, kinematics, stroke
from quadgait.command import COMMAND_BOUNDS, Command, CommandError, check_field
from quadgait.feasibility import ScaleTable, StepLimits, check_gaits, step_limits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import Robot
from quadgait.walk import stroke_map, stroke_vectors

_COMMAND_BOUND = np.array([bound.limit for bound in COMMAND_BOUNDS.values()])
_ONE = np.array(1.0)


@dataclass(frozen=True)
class PreparedGaits:
    """Gaits validated for a robot, with their arrays and step limits (`prepare_gaits`)."""

    arrays: GaitArrays
    limits: StepLimits

    @property
    def gaits(self) -> tuple[Gait, ...]:
        return self.arrays.gaits


class BatchEngine:
    """The motion engine for N robots of one kind, each with its own gait and command."""

    def __init__(
        self,
        robot: Robot,
        gaits: Sequence[Gait],
        frame: float | None = None,
        limits: StepLimits | None = None,
    ) -> None:
        """`limits`: the gaits' step limits where the caller has them (a robot sent them, a
        figure already computed them); computed here otherwise (tens of ms)."""
        if not gaits:
            raise ValueError("a BatchEngine needs at least one gait")
        self.robot = robot
        self.frame = float(frame if frame is not None else robot.motion_frame)
        if not self.frame > 0:
            raise ValueError(f"frame must be a positive number of seconds, got {frame!r}")
        self.joint_names = robot.joint_names
        self.size = len(gaits)
        legs = kinematics.LegSet.of(list(robot.legs.values()))
        self.legs = legs
        # Per-leg figures repeated to (N, 4): the frame's arrays then all share one shape.
        self._legs = legs.tiled((self.size, 4))
        self._knee = None if np.all(legs.knee == 1) else self._legs.knee
        self._speed_step = (self._legs.max_speed * self.frame).reshape(self.size, 12)
        self._lower = self._legs.lower.reshape(self.size, 12)
        self._upper = self._legs.upper.reshape(self.size, 12)
        self.frame_index = 0
        self.time = 0.0
        self._phase = np.zeros((self.size, 4))
        self._angles = np.empty((self.size, 4, 3))
        self._angles_flat = self._angles.reshape(self.size, 12)
        self._requested: np.ndarray | None = np.zeros((self.size, 3))
        self._requested_values = (0.0, 0.0, 0.0)  # one robot's, when that array is not made
        # The share of the swing's lift the legs use (N, 1): 1 walking, 0 at rest (see the
        # module's docstring); the command is zero at the start, so the legs start at rest.
        self._lift = np.zeros((self.size, 1))
        self._moving = np.zeros(self.size, dtype=bool)
        self.apply_gaits(self.prepare_gaits(gaits, limits))
        # Start in the pose of the current phase, inside the joint ranges.
        self.targets = np.empty((self.size, 12))
        self.targets[:] = self._frame_targets()
        np.clip(self.targets, self._lower, self._upper, out=self.targets)

    # -- changes -------------------------------------------------------------------------------

    def set_gaits(self, gaits: Sequence[Gait]) -> None:
        """Replace every robot's gait from the next frame on (validated; on error nothing changes).

        Raises `GaitError` if a gait lies outside the robot's ranges, or if at its posture some
        leg cannot even step in place (`quadgait.feasibility.why_stuck` says why). The gait
        clock keeps running: each leg's phase becomes the clock plus its new α/φ offset.
        """
        self.apply_gaits(self.prepare_gaits(gaits))

    def prepare_gaits(
        self, gaits: Sequence[Gait], provisional: StepLimits | None = None
    ) -> PreparedGaits:
        """Validate gaits and compute their step limits, without touching the running engine.

        The costly half of `set_gaits` (tens of ms, nearly all in the step limits): a real-time
        caller does it outside its control loop, then `apply_gaits` in the loop takes well under
        a frame. With `provisional` limits (the running ones, say) the step limits are not
        computed: the gait is only validated (a few ms), and the caller sends the real limits
        later with `update_step_limits`.
        """
        gaits = tuple(gaits)
        if len(gaits) != self.size:
            raise ValueError(f"expected {self.size} gaits, got {len(gaits)}")
        arrays = check_gaits(self.robot, gaits)
        limits = provisional if provisional is not None else step_limits(self.robot, arrays)
        return PreparedGaits(arrays, limits)

    def update_step_limits(self, limits: StepLimits) -> None:
        """Replace the step limits of the running gaits (see `prepare_gaits`)."""
        self.step_limits = limits
        self._tables(limits)
        self._apply_command(self.requested)

    def _tables(self, limits: StepLimits) -> None:
        """The gauges a command is scaled by: the shares', and the whole reach's where a gait
        turns on a larger share than it translates (`feasibility.command_gauge`)."""
        self._table = ScaleTable.of(limits)
        self._reach = (
            ScaleTable.of(StepLimits(limits.directions, limits.reach))
            if self._turning and limits.reach is not None
            else None
        )

    def apply_gaits(self, prepared: PreparedGaits) -> None:
        """Switch to gaits made ready by `prepare_gaits` (from the next frame on)."""
        arrays, limits = prepared.arrays, prepared.limits
        clock = self.clock
        self.gaits = arrays
        self.step_limits = limits
        shape = (self.size, 4)
        self._phase = np.ascontiguousarray((clock[:, None] + arrays.offsets) % 1.0)
        self._phase_step = np.ascontiguousarray(
            np.broadcast_to((self.frame / arrays.period)[:, None], shape)
        )
        # Targets lead the gait clock by `front_lead` / `back_lead` seconds (servo-lag
        # compensation): the paw is commanded where its stroke will be then, so that the
        # lagging paw is there on time. Stance and swing (the `stance` flags, telemetry) follow
        # the clock itself.
        lead = arrays.lead / arrays.period[:, None]
        self._lead = np.ascontiguousarray(lead) if lead.any() else None
        # The paw formula, landing + along·step + height·ẑ (`stroke.on_stroke`), is affine, and
        # so are the landing and the step in the command: in each leg's frame the landing is
        # the stroke centre's point plus s·D·command and the step −2·s·D·command, s the
        # command's scale into the step limits. So a gait makes, once, the stroke centres and ẑ
        # in the leg frames and one matrix taking a command to its stroke vectors (to scale
        # them) and to D·command; a new command is then one product and a few operations.
        # Per leg-frame axis and leg: (N, 3, 4) arrays, contiguous.
        posture = arrays.posture
        self._centre = np.ascontiguousarray(np.swapaxes(posture.leg_frame(posture.neutral), 1, 2))
        self._up = np.ascontiguousarray(np.swapaxes(posture.to_leg[..., 2], 1, 2))
        to_stroke = stroke_map(arrays.centres, arrays.stance_time)  # (N, 3, 8)
        # Half the stroke vector (x, y, 0) mapped into the leg frame: (N, 3 commands, 3, 4).
        to_leg = posture.to_leg  # (N, 4 legs, 3 axes, 3)
        half = 0.5 * (
            to_leg[:, None, :, :, 0] * to_stroke[:, :, :4, None]
            + to_leg[:, None, :, :, 1] * to_stroke[:, :, 4:, None]
        )
        half = np.swapaxes(half, 2, 3).reshape(self.size, 3, 12)
        matrix = np.concatenate((to_stroke, half, -2.0 * half), axis=-1)  # (N, 3, 32)
        self._turning = bool(np.any(feasibility.turn_scales(arrays) != 1.0))
        self._tables(limits)
        if self._turning:  # 8 more: the stroke vectors held to the shares
            shared = feasibility.shared_map(to_stroke, feasibility.turn_scales(arrays))
            matrix = np.concatenate((matrix, shared), axis=-1)
        self._matrix = np.ascontiguousarray(matrix[0] if self.size == 1 else matrix)
        self._rectangle = any(shape is stroke.Shape.RECTANGLE for shape in arrays.shapes)
        self._apply_command(self.requested)

    def set_gait(self, row: int, gait: Gait) -> None:
        """Replace one robot's gait (validated; on error nothing changes)."""
        gaits = list(self.gaits.gaits)
        gaits[row] = gait
        self.set_gaits(gaits)

    def _apply_command(self, command: np.ndarray) -> None:
        """A new command (N, 3): its scale into the step limits, and the frame's terms."""
        if self.size == 1:
            self._apply_one(tuple(command[0].tolist()), command)
            return
        terms = np.matmul(command[:, None], self._matrix)[:, 0]
        if not self._turning:
            self._scale = self._table.scale(terms[:, :8])
        else:
            self._scale = self._table.scale(terms[:, 32:])
            if self._reach is not None:
                self._scale = np.minimum(self._scale, self._reach.scale(terms[:, :8]))
        self._requested = command
        self._moving = np.any(command != 0.0, axis=1)
        self._use_terms(terms[:, :32] * self._scale[:, None])

    def _apply_one(self, values: tuple[float, float, float], array=None) -> None:
        """`_apply_command` for one robot's checked (vx, vy, wz): a joystick's frame, in plain
        floats where NumPy on a few numbers costs more (`ScaleTable.scale_one`)."""
        terms = np.dot(values, self._matrix)  # (32,), or (40,) with the shared strokes
        if not self._turning:
            factor = self._table.scale_one(terms[:8].tolist())
        else:
            factor = self._table.scale_one(terms[32:].tolist())
            if self._reach is not None:
                factor = min(factor, self._reach.scale_one(terms[:8].tolist()))
            terms = terms[:32]
        self._factor, self._scale = factor, None  # the (1,) arrays are made when asked for
        self._requested_values, self._requested = values, array
        self._moving = np.array([values != (0.0, 0.0, 0.0)])
        self._use_terms(terms * factor if factor != 1.0 else terms)

    def _use_terms(self, terms: np.ndarray) -> None:
        """The frame's terms from a command's scaled product with the gait's matrix."""
        # Rows: stroke vectors x, y (legs fl fr rl rr); the landing's offset from the stroke
        # centre in each leg frame's x, y, z; the step in x, y, z.
        rows = terms.reshape(self.size, 8, 4)
        self._landing = self._centre + rows[:, 2:5]
        self._chord = rows[:, 5:]
        if self._rectangle:
            self._step_length = np.hypot(rows[:, 0], rows[:, 1])
        else:
            self._step_length = None

    # -- the motion frame ----------------------------------------------------------------------

    def step(self, commands: np.ndarray | Sequence[Command] | None = None) -> np.ndarray:
        """Advance one motion frame and return the joint targets (N, 12) rad.

        `commands` (N, 3) (vx, vy, wz) or a sequence of `Command`; None keeps the last ones.
        A command beyond the step limits is scaled down (see `scale`, `clipped`).
        """
        if commands is not None:
            self.set_commands(commands)
        phase = self._phase
        phase += self._phase_step
        np.remainder(phase, _ONE, out=phase)
        self._come_to_rest()
        targets = self._servo_limits(self._frame_targets())
        self.targets = targets
        self.frame_index += 1
        self.time += self.frame
        return targets

    def _servo_limits(self, raw: np.ndarray) -> np.ndarray:
        """The targets (N, 12) within the servo limits: each joint at most max_speed × frame
        from its last target, inside its range, on its own (a leg's other joints keep to their
        raw targets: `bench/bench_rate_limit.py` measures what that does to a paw's path)."""
        previous = self.targets
        low = np.maximum(previous - self._speed_step, self._lower)
        high = np.minimum(previous + self._speed_step, self._upper)
        # fmax/fmin ignore a NaN: a non-finite angle (which validated gaits and commands never
        # give: tests fuzz this) becomes a bound of its window, never a servo's target.
        return np.fmin(np.fmax(raw, low), high)

    def _come_to_rest(self) -> None:
        """The lift share for this frame: 1 at once for a robot with a command, fading to 0 over
        half a period for one without."""
        lift = self._lift
        if self._moving.all():
            if not lift.all():
                lift[:] = 1.0
            return
        lift[self._moving] = 1.0
        still = ~self._moving
        if lift[still].any():
            fade = 2.0 * self._phase_step[still, :1]
            lift[still] = np.maximum(lift[still] - fade, 0.0)

    def _frame_targets(self) -> np.ndarray:
        """Joint angles (N, 12) for the present leg phases, before the servo limits."""
        phase = self._phase
        if self._lead is not None:
            phase = np.remainder(phase + self._lead, _ONE)
        along, height = self.gaits.progress(phase, self._step_length)
        if self._lift.min() < 1.0:
            height = height * self._lift
        self._along, self._height = along, height
        # The paw target in each leg's frame, all three coordinates at once (see `apply_gaits`).
        paw = stroke.on_stroke(
            along[:, None], height[:, None], self._landing, self._chord, self._up
        )
        theta1, theta2, theta3, _ = kinematics.solve_components(
            self._legs, paw[:, 0], paw[:, 1], paw[:, 2], self._knee, check=False
        )
        angles = self._angles  # reused: the servo limits below make the targets a new array
        angles[..., 0] = theta1
        angles[..., 1] = theta2
        angles[..., 2] = theta3
        return self._angles_flat

    def set_commands(self, commands: np.ndarray | Sequence[Command]) -> None:
        """Use these commands (N, 3) (vx, vy, wz) or `Command`s from the next frame on.

        Validated against `COMMAND_BOUNDS` (on error nothing changes): `CommandError` names the
        row and the field.
        """
        if len(commands) and isinstance(commands[0], Command):
            array = np.array([command.as_array() for command in commands])
        else:
            array = np.array(commands, dtype=float)  # a copy: the caller may reuse its array
        if array.shape != (self.size, 3):
            raise CommandError(f"commands must have shape ({self.size}, 3), got {array.shape}")
        # COMMAND_BOUNDS's check for the whole batch at once; the first row it fails is then
        # checked field by field by `check_field` itself, for its message.
        bad = ~(np.abs(array) <= _COMMAND_BOUND)  # NaN fails too
        if bad.any():
            row = int(np.argwhere(bad)[0, 0])
            try:
                for field, value in zip(COMMAND_BOUNDS, array[row].tolist(), strict=True):
                    check_field(field, value)
            except CommandError as error:
                raise CommandError(f"command {row}: {error}", error.field) from None
        if not np.array_equal(array, self.requested):
            self._apply_command(array)

    # -- state -----------------------------------------------------------------------------------

    @property
    def clock(self) -> np.ndarray:
        """(N,) the gait clock's phase in [0, 1): the front-left leg's phase (its offset is 0)."""
        return self._phase[:, 0].copy()

    @property
    def leg_phases(self) -> np.ndarray:
        """(N, 4) each leg's phase in [0, 1); 0 is touchdown."""
        return self._phase.copy()

    @property
    def stance(self) -> np.ndarray:
        """(N, 4) True where a paw is on the floor this frame (every paw, at rest)."""
        return (self._phase < self.gaits.leg_power_ratio) | (self._lift == 0.0)

    @property
    def resting(self) -> np.ndarray:
        """(N,) how far each robot's legs are at rest: 0 stepping, 1 standing with the paws
        down (a zero command; see the module's docstring)."""
        return 1.0 - self._lift[:, 0]

    @property
    def reachable(self) -> np.ndarray:
        """(N, 4) whether this frame's paw targets lie inside each leg's workspace."""
        leg_frame = self.gaits.posture.leg_frame(self.paws)
        return kinematics.solve(self.legs, leg_frame)[1]

    @property
    def requested(self) -> np.ndarray:
        """(N, 3) the commands asked for (vx, vy, wz), before scaling."""
        if self._requested is None:
            self._requested = np.array((self._requested_values,))
        return self._requested

    @property
    def scale(self) -> np.ndarray:
        """(N,) how much each requested command was scaled into the step limits (1: not)."""
        if self._scale is None:
            self._scale = np.array((self._factor,))
        return self._scale

    @property
    def command(self) -> np.ndarray:
        """(N, 3) the commands applied: the requested ones scaled into the step limits."""
        return self.requested * self.scale[:, None]

    @property
    def clipped(self) -> np.ndarray:
        """(N,) True where the requested command was scaled down."""
        return self.scale < 1.0

    @property
    def paws(self) -> np.ndarray:
        """(N, 4, 3) this frame's paw targets in the level frame, m (before the servo limits)."""
        gaits = self.gaits
        vectors = stroke_vectors(self.command, gaits.centres, gaits.stance_time)
        landing, leaving = gaits.stroke_ends(vectors)
        along, height = self._along[..., None], self._height[..., None]
        return stroke.on_stroke(along, height, landing, leaving - landing, stroke.UP)


class Engine:
    """The motion engine for one robot: `Engine(spec, gait)`, then `step(command)` each frame.

    `step` returns the 12 joint targets (rad) in the order of `joint_names` (the robot file's).
    """

    def __init__(
        self,
        robot: Robot,
        gait: Gait,
        frame: float | None = None,
        limits: StepLimits | None = None,
    ) -> None:
        self._batch = BatchEngine(robot, [gait], frame, limits)
        self.robot = robot
        self.joint_names = self._batch.joint_names
        self.frame = self._batch.frame
        self._command_seen: Command | None = None
        self._values = (0.0, 0.0, 0.0)

    @property
    def gait(self) -> Gait:
        return self._batch.gaits.gaits[0]

    @gait.setter
    def gait(self, gait: Gait) -> None:
        self.set_gait(gait)

    def set_gait(self, gait: Gait) -> None:
        """Use this gait from the next frame on (validated; on error the old gait stays)."""
        self._batch.set_gaits([gait])

    def prepare_gait(self, gait: Gait, provisional: StepLimits | None = None) -> PreparedGaits:
        """The costly, side-effect-free half of `set_gait`; see `BatchEngine.prepare_gaits`."""
        return self._batch.prepare_gaits([gait], provisional)

    def update_step_limits(self, limits: StepLimits) -> None:
        self._batch.update_step_limits(limits)

    def apply_gait(self, prepared: PreparedGaits) -> None:
        self._batch.apply_gaits(prepared)

    def step(self, command: Command | Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """Advance one motion frame; return the 12 joint targets (rad)."""
        if command is not None and command is not self._command_seen:
            if isinstance(command, Command):  # checked when it was made, and immutable
                values = (command.vx, command.vy, command.wz)
                self._command_seen = command
            else:
                values = tuple(float(value) for value in np.ravel(command))
                if len(values) != 3:
                    raise CommandError(f"a command has 3 values (vx, vy, wz), got {len(values)}")
                try:  # the message `BatchEngine.set_commands` gives for its row 0
                    for field, value in zip(COMMAND_BOUNDS, values, strict=True):
                        check_field(field, value)
                except CommandError as error:
                    raise CommandError(f"command 0: {error}", error.field) from None
            if values != self._values:
                self._values = values
                self._batch._apply_one(values)
        return self._batch.step()[0]

    @property
    def body_height(self) -> float:
        """The body centre's height above the floor at this gait's posture, m."""
        return float(self._batch.gaits.posture.height[0])

    @property
    def body_pitch(self) -> float:
        """The body's pitch at this gait's posture, rad (REP-103: positive nose down)."""
        return float(self._batch.gaits.posture.pitch[0])

    @property
    def targets(self) -> np.ndarray:
        """The last frame's 12 joint targets, rad."""
        return self._batch.targets[0]

    @property
    def paws(self) -> np.ndarray:
        """The last frame's paw targets (4, 3) in the level frame, m."""
        return self._batch.paws[0]

    @property
    def stance(self) -> np.ndarray:
        return self._batch.stance[0]

    @property
    def resting(self) -> float:
        """How far the legs are at rest: 0 stepping, 1 standing (a zero command)."""
        return float(self._batch.resting[0])

    @property
    def command(self) -> np.ndarray:
        """The command applied (after scaling into the step limits): vx, vy, wz."""
        return self._batch.command[0]

    @property
    def scale(self) -> float:
        """How much the last requested command was scaled down (1.0: not at all)."""
        return float(self._batch.scale[0])

    @property
    def clipped(self) -> bool:
        return bool(self._batch.clipped[0])

    @property
    def step_limits(self):
        return self._batch.step_limits

    @property
    def frame_index(self) -> int:
        return self._batch.frame_index

    @property
    def time(self) -> float:
        return self._batch.time

    @property
    def clock(self) -> float:
        return float(self._batch.clock[0])

    def frames_left_in_stride(self) -> int:
        """Motion frames until the stride under way ends: the gait clock completes its period
        (the front-left paw's touchdown, phase 0) on the last of them. 0 when the legs are at
        rest (a zero command, paws down: no stride under way). A fixed motion takes over from
        walking there (`quadgait.conductor`)."""
        if self.resting >= 1.0:
            return 0
        step = self.frame / self.gait.period
        return max(1, math.ceil((1.0 - self.clock) / step - 1e-9))
