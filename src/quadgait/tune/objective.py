"""How good is a gait? A trial's score, measured on simulated robots under many conditions.

A trial walks one gait at the largest command its step limits allow (`quadgait walk --max`) in
each direction the objective names, on every robot of a `Conditions` set at once (one
`mujoco.batch` run): the robust conditions (`quadgait.sim.conditions`: time steps, floor
frictions, uneven floors with edges, servo gains and latency) for the nominal robot and for
robots varied as real ones are (servo strength ±15%, centre of mass moved up to 10 mm, up to
10% extra mass). Per direction it keeps the worst of
all those runs:

* speed: the body's measured speed along the direction (a fall, or a roll or pitch past the
  space's tilt limit, counts as no progress at all); for a translation, only what it makes
  good along the commanded direction while it also turns uncommanded (`made_good`: a body
  turning θ rad in each metre it walks keeps sin θ / θ of its speed over that metre);
* swing contact: the share of swing time a paw touched the floor (every physics step), and
  swing load, the share in which a swing paw carried more than a fifth of the weight;
* joints past their no-load speed, torques past the stall torque: shares of physics steps.

The score is each direction's worst speed as a share of a reference figure (for the ERS-210
the paper's: 224 mm/s forward and backward, 200 mm/s sideways, 2.2 rad/s turning; for other
robots 1 m/s and 1 rad/s, so that there the score is the speed itself), less penalties for
any joint past what its motor can do, for a body that made less than `TRACKING` of its
command, and for swing contact above the space's limit (the shipped spaces set none: the robust
set's uneven floors judge a dragging paw, `quadgait.sim.conditions`); `omni` takes the least
over the four directions. A gait that overdrove a joint scores below one that did not, however
fast its body went.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from quadgait import feasibility, stopping
from quadgait.gait import Gait, GaitError, check
from quadgait.gait_arrays import GaitArrays
from quadgait.measure import WalkResult
from quadgait.robots import Robot
from quadgait.sim.conditions import ROBUST_CONDITIONS, Condition, floor_seed
from quadgait.sim.model import Variation
from quadgait.sim.run import walk_batch

PAPER_FIGURES = {"forward": 0.224, "backward": 0.224, "sideways": 0.200, "turn": 2.2}
"""The paper's hand-designed trot on the real ERS-210: m/s, m/s, m/s (to the right), rad/s."""
UNIT_FIGURES = dict.fromkeys(PAPER_FIGURES, 1.0)
"""For other robots a score is the speed itself, in m/s (rad/s turning)."""


def reference(robot: Robot) -> dict[str, float]:
    """What a score divides each direction's speed by: the paper's figures for the ERS-210."""
    return PAPER_FIGURES if robot.name == "ers210" else UNIT_FIGURES


OBJECTIVES: dict[str, tuple[str, ...]] = {
    "forward": ("forward",),
    "backward": ("backward",),
    "sideways": ("sideways",),
    "turn": ("turn",),
    "omni": ("forward", "backward", "sideways", "turn"),
}
"""Objective -> the directions a trial walks (sideways: to the right; turn: clockwise)."""
_ALONG = {"forward": (0, 1.0), "backward": (0, -1.0), "sideways": (1, -1.0), "turn": (2, -1.0)}
PENALTY = 5.0
"""Score lost per unit share of swing contact above the limit, or of steps past a motor limit."""
LEAST = -50.0
"""The lowest score a gait the robot takes can get (a score below it is raised to it: nothing
between a gait that walks backward under every penalty and one a little worse matters)."""
INFEASIBLE = -100.0
"""The score of a gait the robot refuses (out of range, cannot step in place): below every gait
it takes (`LEAST`), so that a search moves away from the refused ones. (It was -1, above the
feasible gaits that fall, whose penalties reach -4 and lower: a search from the paper's `trot`,
whose first trials fell, drifted into refused gaits, 180 of its 250 trials.)"""


@dataclass(frozen=True)
class Conditions:
    """The simulated robots every trial walks on: one `Variation` each."""

    variations: tuple[Variation, ...]
    seconds: float = 4.0
    settle: float = 1.0

    @classmethod
    def robust(
        cls,
        robot: Robot,
        robots: int,
        seed: int,
        seconds: float = 4.0,
        settle: float = 1.0,
        physics: Sequence[Condition] = ROBUST_CONDITIONS,
        base: Variation | None = None,
    ) -> Conditions:
        """Each condition in `physics` for the nominal robot and for `robots − 1` varied ones
        drawn from `seed` (`Variation.sample`); the uneven floors drawn from `seed` too, one
        per condition and robot (`floor_seed`), the same for every trial of a search."""
        base = base or Variation()
        rng = np.random.default_rng(seed)
        drawn = [Variation()] + [Variation.sample(rng, robot.total_mass) for _ in range(robots - 1)]
        variations = tuple(
            condition.variation(
                robot,
                dataclasses.replace(
                    base,
                    strength=tuple((one.strengths() * base.strengths()).tolist()),
                    com_offset=one.com_offset,
                    extra_mass=base.extra_mass + one.extra_mass,
                ),
                floor_seed(seed, robot_number, len(physics), number),
            )
            for robot_number, one in enumerate(drawn)
            for number, condition in enumerate(physics)
        )
        return cls(variations, seconds, settle)


@dataclass
class DirectionScore:
    """What the worst of a direction's runs measured (speed in m/s, or rad/s for turning)."""

    direction: str
    command: float
    speed: float
    share_of_reference: float
    upright: bool
    standing_share: float
    mean_share: float
    swing_contact: float
    swing_load: float
    over_no_load_speed: float
    over_stall_torque: float
    roll_max: float
    pitch_max: float
    joint_speed_p99: list[float]
    torque_p99: list[float]
    turn_per_metre: float = 0.0
    """rad turned uncommanded per metre walked, the worst run (translations; 0 for turning)."""
    drift: float = 0.0
    """m/s walked across the direction uncommanded, the worst run (`drift`; 0 for turning)."""


@dataclass
class Score:
    """A trial's result: `value` (what the search maximises) and each direction's figures."""

    value: float
    directions: list[DirectionScore]
    feasible: bool = True
    reason: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def speed_along(result: WalkResult, direction: str) -> float:
    """The measured body speed along a named direction (sideways: right; turn: clockwise)."""
    axis, sign = _ALONG[direction]
    return sign * (result.vx, result.vy, result.wz)[axis]


def progress(result: WalkResult, direction: str, value: float, stood: bool | None = None) -> float:
    """What a run counts for along `direction`: `value` (its speed, or what it made good) if it
    stood (`stood`; by default, if it did not fall); a run that fell made no progress, whatever
    its body did: at most 0, less where it went the wrong way."""
    if stood is None:
        stood = not result.fell
    return value if stood else min(0.0, speed_along(result, direction))


def turn_per_metre(result: WalkResult, direction: str) -> float:
    """rad the body turned uncommanded in each metre it walked along a translation `direction`
    (0 for turning, and for a run that made no progress)."""
    speed = speed_along(result, direction)
    if direction == "turn" or speed <= 0:
        return 0.0
    return abs(result.wz - result.applied[2]) / speed


def made_good(result: WalkResult, direction: str) -> float:
    """The speed a run makes good along `direction`: its measured speed, less what an
    uncommanded turn takes, less the speed it drifted across. A body that walks a metre turning
    θ rad on the way (a sideways step that yaws the body) ends sin θ / θ of a metre along where
    it was sent (none past θ = π); one that also walks across its direction (`drift`) strays
    from where it was sent as fast as it drifts, which costs as much as speed lost. For
    turning, and where it neither turns nor drifts, this is `speed_along`. (Sideways, the
    shipped ers210-trot turned up to 1.6 rad a metre under the robust set: 0.62 of its speed; a
    Go1 trot tuned with the turn charged alone walked 0.5 m/s sideways and 0.23 m/s backward.)"""
    speed = speed_along(result, direction)
    angle = turn_per_metre(result, direction)
    if angle != 0.0:
        speed *= math.sin(angle) / angle if angle < math.pi else 0.0
    return speed - drift(result, direction)


def drift(result: WalkResult, direction: str) -> float:
    """m/s the body walked across a translation `direction` uncommanded (forward or backward:
    sideways; sideways: fore and aft); 0 for turning."""
    if direction == "turn":
        return 0.0
    across = 1 - _ALONG[direction][0]  # the other translation axis
    return abs((result.vx, result.vy)[across] - result.applied[across])


def evaluate(
    robot: Robot,
    gaits: Sequence[Gait | None],
    objective: str,
    conditions: Conditions,
    swing_contact_limit: float = 1.0,
    tilt_limit: float = math.radians(15.0),
    threads: int = 0,
    reasons: Sequence[str] = (),
    should_stop: Callable[[], bool] = stopping.requested,
) -> list[Score]:
    """Score each gait (None: refused, with its reason in `reasons`) in one batch of runs.

    `should_stop` is asked every motion frame; yes drops the batch (`stopping.Stopped`)."""
    directions = OBJECTIVES[objective]
    scores: list[Score | None] = [None] * len(gaits)
    runs: list[tuple[int, str, np.ndarray]] = []
    for index, gait in enumerate(gaits):
        reason = reasons[index] if index < len(reasons) else "refused"
        if gait is not None:
            try:
                check(gait, robot)
                arrays = GaitArrays.of(robot, [gait])
                if not feasibility.can_step_in_place(robot, arrays).all():
                    reason, gait = "a leg cannot step in place (`quadgait gait show`)", None
            except GaitError as error:
                reason, gait = str(error).splitlines()[-1].strip(), None
        if gait is None:
            scores[index] = Score(INFEASIBLE, [], feasible=False, reason=reason)
            continue
        limits = feasibility.step_limits(robot, arrays)
        for direction in directions:
            runs.append(
                (index, direction, feasibility.largest_command(arrays, limits, direction)[0])
            )
    batch_gaits, batch_commands, batch_variations = [], [], []
    for index, _, command in runs:
        for variation in conditions.variations:
            batch_gaits.append(gaits[index])  # feasible: only those have runs
            batch_commands.append(command)
            batch_variations.append(variation)
    results: list[WalkResult] = []
    if batch_gaits:
        results, _ = walk_batch(
            robot,
            batch_gaits,
            batch_commands,
            conditions.seconds,
            conditions.settle,
            batch_variations,
            threads=threads,
            should_stop=should_stop,
        )
    per_gait: dict[int, list[DirectionScore]] = {}
    count = len(conditions.variations)
    for number, (index, direction, command) in enumerate(runs):
        chunk = results[number * count : (number + 1) * count]
        per_gait.setdefault(index, []).append(
            _direction_score(direction, command, chunk, tilt_limit, reference(robot)[direction])
        )
    for index, found in per_gait.items():
        scores[index] = Score(_value(found, swing_contact_limit), found)
    return [score for score in scores if score is not None]


def _direction_score(
    direction: str,
    command: np.ndarray,
    results: Sequence[WalkResult],
    tilt_limit: float,
    figure: float,
) -> DirectionScore:
    axis, sign = _ALONG[direction]
    standing = [not r.fell and max(r.roll_max, r.pitch_max) <= tilt_limit for r in results]
    # A run that fell or tilted too far made no progress.
    held = [
        progress(r, direction, made_good(r, direction), stood=up)
        for r, up in zip(results, standing, strict=True)
    ]
    speed = float(min(held))
    upright = all(standing)
    return DirectionScore(
        direction=direction,
        command=float(sign * command[axis]),
        speed=round(speed, 5),
        share_of_reference=round(speed / figure, 4),
        upright=upright,
        standing_share=round(float(np.mean(standing)), 4),
        mean_share=round(float(np.mean(held)) / figure, 4),
        swing_contact=max(r.swing_contact for r in results),
        swing_load=max(r.swing_load for r in results),
        over_no_load_speed=max(r.over_no_load_speed for r in results),
        over_stall_torque=max(r.over_stall_torque for r in results),
        roll_max=max(r.roll_max for r in results),
        pitch_max=max(r.pitch_max for r in results),
        turn_per_metre=round(max(turn_per_metre(r, direction) for r in results), 4),
        drift=round(max(drift(r, direction) for r in results), 4),
        joint_speed_p99=np.max([r.joint_speed_p99 for r in results], axis=0).round(4).tolist(),
        torque_p99=np.max([r.torque_p99 for r in results], axis=0).round(4).tolist(),
    )


TRACKING = 0.8
"""The least share of its command a gait's body should make (a command means what it says):
below it, the shortfall costs `PENALTY` per unit share, as a motor limit does. (At one for one,
a search commanded twice what its gait walked: 249 mm/s for 428 commanded cost 0.22, less than
the speed it gained by the larger step.)"""
GUIDE = 0.25
"""Weight of the mean over the runs beside the worst in the score, and of the share of runs
left standing: a gait that falls under one condition still scores below one that holds under
all, but the search can tell it from one that falls under every condition."""


def _value(directions: Sequence[DirectionScore], swing_contact_limit: float) -> float:
    values = []
    for one in directions:
        tracking = one.speed / one.command if one.command > 0 else 1.0
        penalty = PENALTY * (
            max(0.0, one.swing_contact - swing_contact_limit)
            + one.over_no_load_speed
            + one.over_stall_torque
            + max(0.0, TRACKING - tracking)
        )
        guide = GUIDE * (one.mean_share - one.share_of_reference) - GUIDE * (1 - one.standing_share)
        values.append(one.share_of_reference + guide - penalty)
    return round(max(LEAST, float(min(values))), 5)


def honest(score: Score, swing_contact_limit: float) -> bool:
    """Whether every direction walked upright, swing paws within the limit, no joint past its
    motor's no-load speed or stall torque."""
    return score.feasible and all(
        one.upright
        and one.swing_contact <= swing_contact_limit
        and one.over_no_load_speed == 0
        and one.over_stall_torque == 0
        for one in score.directions
    )
