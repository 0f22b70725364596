"""The floors a robot walks on (quadgait.sim.floor): where MuJoCo puts them, and their shape."""

import math

import mujoco
import mujoco.batch
import numpy as np
import pytest

from quadgait.sim.floor import Floor, FloorError, add_floor, floor_height, heights

PAW = 0.014  # the ERS-210's paw radius, m
HEIGHT = 0.003
SEED = 5  # one seed for the full-size floors, so that the tests share their computation
UNEVEN = ("bumps", "ridges", "mixed")


def model_with(floor: Floor, points=(), friction: float = 0.9) -> mujoco.MjModel:
    """The floor and a free paw-sized ball held 3 mm above it at each point, its free joint
    damped so that it comes to rest (the floor has no rolling friction: a ball would roll on)."""
    spec = mujoco.MjSpec()
    add_floor(spec, floor, friction, None)
    for index, (x, y) in enumerate(points):
        z = resting_height(floor, x, y) + 0.003
        ball = spec.worldbody.add_body(name=f"ball{index}", pos=[x, y, z])
        ball.add_freejoint()
        # The balls touch the floor, never each other.
        geom = ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[PAW, 0, 0], mass=0.1)
        geom.contype, geom.conaffinity = 0, 1
    model = spec.compile()
    model.dof_damping[:] = 0.5
    return model


def resting_height(floor: Floor, x: float, y: float) -> float:
    """Where a ball's centre rests over (x, y): the highest of surface + √(r² − d²) under it."""
    offsets = np.arange(-PAW, PAW + 1e-9, 0.0002)
    dx, dy = np.meshgrid(offsets, offsets)
    under = dx**2 + dy**2 <= PAW**2
    dx, dy = dx[under], dy[under]
    drop = np.sqrt(np.maximum(PAW**2 - dx**2 - dy**2, 0.0))
    return float(np.max(floor_height(floor, x + dx, y + dy) + drop))


@pytest.mark.parametrize("kind", UNEVEN)
def test_a_paw_comes_to_rest_on_the_floor_where_floor_height_says(kind):
    floor = Floor(kind, HEIGHT, seed=SEED)
    # The origin's flat spot, and points across the patch out to near its edges.
    points = [(0.0, 0.0), *np.random.default_rng(1).uniform(-3.3, 3.3, (11, 2))]
    model = model_with(floor, points)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 250)  # 0.5 s
    for index in range(len(points)):
        ball = data.body(f"ball{index}")
        x, y, z = ball.xpos
        assert np.linalg.norm(ball.cvel[3:]) < 0.02, (kind, index)  # at rest, or nearly
        # MuJoCo's soft contact lets a 0.1 kg ball sink 0.3 mm.
        assert z == pytest.approx(resting_height(floor, x, y), abs=0.0005), (kind, index)
    assert data.body("ball0").xpos[2] == pytest.approx(PAW, abs=0.001)  # flat at the origin


def test_a_paw_on_a_step_stands_the_height_higher():
    floor = Floor("ridges", HEIGHT, seed=SEED)
    x, y = _level_square(floor, HEIGHT, half=0.02)
    model = model_with(floor, [(x, y)])
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 200)
    assert data.body("ball0").xpos[2] == pytest.approx(HEIGHT + PAW, abs=0.001)


def _level_square(floor: Floor, level: float, half: float) -> tuple[float, float]:
    """A grid point 0.5–2 m out from the origin with the field at `level` all within ±`half`."""
    start, end = np.rint((np.array([0.5, 2.0]) + floor.size / 2) / floor.spacing).astype(int)
    on = np.abs(heights(floor)[start:end, start:end] - level) < 1e-7
    cells = math.ceil(half / floor.spacing)
    total = np.pad(on.cumsum(0).cumsum(1), ((1, 0), (1, 0)))  # integral image
    side = 2 * cells + 1
    count = (
        total[side:, side:] - total[:-side, side:] - total[side:, :-side] + total[:-side, :-side]
    )
    rows, cols = np.nonzero(count == side * side)
    axis = np.arange(floor.points) * floor.spacing - floor.size / 2
    return float(axis[start + cols[0] + cells]), float(axis[start + rows[0] + cells])


@pytest.mark.parametrize("along", ["x", "y"])
def test_ridges_cross_the_path_height_high_10_mm_wide_about_every_100_mm(along):
    floor = Floor("ridges", HEIGHT, seed=SEED)
    field = heights(floor) if along == "x" else heights(floor).T  # rows: lines along x or y
    # Ten paths the length of the patch, 0.6 m apart (none crossing the flat spot).
    rows = np.rint((np.arange(-2.7, 2.8, 0.6) + floor.size / 2) / floor.spacing).astype(int)
    crossed = [_ridges_on(field[row].astype(float), floor.spacing) for row in rows]
    widths = np.concatenate([w for w, _ in crossed])
    tops = np.concatenate([t for _, t in crossed])
    across = widths < 0.015  # the ridges of the family across these paths
    # 100 mm apart, up to 115 mm along a path 30° from square; fewer seen where a path runs
    # over a ridge of the other family or a step's edge.
    per_metre = [np.sum(w < 0.015) / floor.size for w, _ in crossed]
    assert 6.5 < np.median(per_metre) < 10.5
    # 4 or 5 grid points across (10 or 12.5 mm at half height): 10 mm on average, up to
    # 11.5 mm along a path 30° from square.
    points = widths[across] / floor.spacing
    assert np.mean(np.isclose(points, 4) | np.isclose(points, 5)) > 0.95
    assert 0.0098 < np.mean(widths[across][points < 5.5]) < 0.0118
    # `height` above the floor beneath it (a step's top, or the floor).
    assert np.mean(np.abs(tops[across] - HEIGHT) < 1e-6) > 0.98


def _ridges_on(line: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Each ridge a line of heights crosses: its width at half height and its height, both
    over the floor beneath it (a step, or none: the line's lowest within 20 mm either side)."""
    reach = int(0.02 / spacing)
    padded = np.pad(line, reach, mode="edge")
    above = line - np.lib.stride_tricks.sliding_window_view(padded, 2 * reach + 1).min(axis=1)
    edges = np.diff(np.concatenate([[0], above > HEIGHT / 2, [0]]).astype(int))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    whole = (starts > 0) & (ends < line.size)  # not cut by the line's ends
    starts, ends = starts[whole], ends[whole]

    def half_height(i: int) -> float:  # where the line crosses half height before point i
        return (i - 1 + (HEIGHT / 2 - above[i - 1]) / (above[i] - above[i - 1])) * spacing

    pairs = list(zip(starts, ends, strict=True))
    widths = [half_height(end) - half_height(start) for start, end in pairs]
    return np.array(widths), np.array([np.max(above[start:end]) for start, end in pairs])


def test_steps_are_raised_by_the_height():
    field = heights(Floor("ridges", HEIGHT, seed=SEED))
    levels = np.round(field / HEIGHT, 3)
    assert np.mean(levels == 1.0) > 0.05  # a step's top (or a ridge's)
    assert np.mean(levels == 2.0) > 0.001  # a ridge on a step
    assert field.min() == 0.0 and field.max() == pytest.approx(2 * HEIGHT)


def test_bumps_are_smooth_and_within_the_height_either_way():
    floor = Floor("bumps", HEIGHT, seed=SEED)
    field = heights(floor)
    assert field.max() <= HEIGHT and field.min() >= -HEIGHT
    assert field.max() > 0.95 * HEIGHT and field.min() < -0.95 * HEIGHT
    # Smooth: a raised cosine a high and d wide is nowhere steeper than π·a/d (0.47 for 3 mm
    # over 20 mm), 1.2 mm a cell.
    steepest = max(np.abs(np.diff(field, axis=0)).max(), np.abs(np.diff(field, axis=1)).max())
    assert steepest < math.pi * HEIGHT / 0.020 * floor.spacing * 1.01


def test_mixed_is_the_ridges_and_steps_over_the_bumps_at_half_height():
    bumps, ridges, mixed = (heights(Floor(kind, HEIGHT, seed=SEED)) for kind in UNEVEN)
    assert np.allclose(mixed, bumps / 2 + ridges, atol=1e-8)  # float32 rounding


@pytest.mark.parametrize("kind", UNEVEN)
def test_the_floor_is_flat_at_the_origin_and_uneven_beyond(kind):
    floor = Floor(kind, HEIGHT, seed=SEED)
    angle = np.linspace(0, 2 * np.pi, 400)
    for radius in (0.0, 0.05, 0.1, 0.15):
        assert np.all(floor_height(floor, radius * np.cos(angle), radius * np.sin(angle)) == 0)
    ring = floor_height(floor, 0.3 * np.cos(angle), 0.3 * np.sin(angle))
    assert np.ptp(ring) > HEIGHT / 2


def test_the_patch_holds_8_s_at_0_4_m_s_in_any_direction():
    assert Floor("ridges").reach >= 0.4 * 8 + 0.15  # with the body's half-length
    assert Floor("flat").reach == math.inf
    beyond = floor_height(Floor("ridges", HEIGHT, seed=SEED), 3.5, 0.0)
    assert np.isnan(beyond)  # there is no floor past the edge


def test_a_new_field_for_each_seed_and_the_same_for_the_same_seed():
    floor = Floor("mixed", HEIGHT, seed=7, size=1.0)
    afresh = heights.__wrapped__  # computed again, not the kept copy
    assert np.array_equal(afresh(Floor("mixed", HEIGHT, seed=7, size=1.0)), heights(floor))
    assert not np.allclose(heights(Floor("mixed", HEIGHT, seed=8, size=1.0)), heights(floor))


def test_a_flat_floor_is_the_plane_every_run_had():
    """What `quadgait.sim.model._add_floor` added before uneven floors (main 92802c5)."""
    spec = mujoco.MjSpec()
    add_floor(spec, Floor("flat", seed=9), friction=0.8, softness=0.03)
    model = spec.compile()
    assert (model.ngeom, model.nhfield) == (1, 0)
    geom = model.geom("floor")
    assert geom.type == mujoco.mjtGeom.mjGEOM_PLANE
    np.testing.assert_array_equal(geom.size, [0, 0, 0.05])
    np.testing.assert_array_equal(geom.pos, [0, 0, 0])
    np.testing.assert_allclose(geom.friction, [0.8, 0.005, 0.0001])
    np.testing.assert_allclose(geom.solref, [0.03, 1.0])
    np.testing.assert_allclose(geom.rgba, [0.8, 0.8, 0.75, 1])
    assert (geom.priority, geom.condim) == (1, 3)
    plain = mujoco.MjSpec()
    add_floor(plain, Floor("flat"), friction=0.8, softness=None)
    np.testing.assert_allclose(plain.compile().geom("floor").solref, [0.02, 1.0])  # default


@pytest.mark.parametrize("kind", UNEVEN)
def test_an_uneven_floor_contacts_like_the_flat_one(kind):
    spec = mujoco.MjSpec()
    add_floor(spec, Floor(kind, HEIGHT, size=1.0), friction=0.8, softness=0.03)
    model = spec.compile()
    geom = model.geom("floor")
    assert (model.ngeom, geom.type) == (1, mujoco.mjtGeom.mjGEOM_HFIELD)
    np.testing.assert_allclose(geom.friction, [0.8, 0.005, 0.0001])
    np.testing.assert_allclose(geom.solref, [0.03, 1.0])
    assert (geom.priority, geom.condim) == (1, 3)


@pytest.mark.parametrize("kind", UNEVEN)
def test_copies_of_the_patch_meet_at_height_zero_and_repeat_it(kind):
    floor = Floor(kind, HEIGHT, seed=SEED, size=1.0, tiles=3)
    field = heights(floor)
    assert np.all(field[0] == 0) and np.all(field[-1] == 0)  # the borders, where copies meet
    assert np.all(field[:, 0] == 0) and np.all(field[:, -1] == 0)
    assert np.abs(field).max() > HEIGHT / 2  # and the floor is uneven inside
    x, y = np.random.default_rng(2).uniform(-0.5, 0.5, (2, 200))
    centre = floor_height(floor, x, y)
    for dx, dy in ((1.0, 0.0), (0.0, -1.0), (-1.0, 1.0)):
        assert floor_height(floor, x + dx, y + dy) == pytest.approx(centre, abs=1e-7)
    assert floor.reach == 1.5
    assert np.isnan(floor_height(floor, 1.6, 0.0)) and np.isnan(floor_height(floor, 0.0, -1.6))


def test_a_paw_rests_on_a_copy_where_floor_height_says():
    floor = Floor("ridges", HEIGHT, seed=SEED, size=1.0, tiles=3)
    points = [(x + 1.0, y - 1.0) for x, y in np.random.default_rng(3).uniform(-0.4, 0.4, (6, 2))]
    model = model_with(floor, points)
    assert model.ngeom == 9 + len(points)  # a geom a copy, one field
    assert model.nhfield == 1
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 250)
    for index in range(len(points)):
        x, y, z = data.body(f"ball{index}").xpos
        assert z == pytest.approx(resting_height(floor, x, y), abs=0.0005), index


def test_a_floor_covers_the_distance_asked_with_a_margin_in_odd_copies():
    floor = Floor("ridges", HEIGHT, size=6.0)
    assert floor.covering(2.0).tiles == 1  # 2.5 m within the patch's 3
    assert floor.covering(2.6).tiles == 3
    assert floor.covering(21.6 * 1.25).tiles == 11  # a Go1 at 2.7 m/s for 8 s
    assert floor.covering(1e6).tiles == 25  # capped
    assert floor.covering(8.0).reach >= 8.5
    assert Floor().covering(100.0) == Floor()  # the flat plane needs no copies


def test_a_robot_walking_past_one_patch_walks_on_over_its_copies():
    # The ERS-210 on a 1 m patch of ridges: 0.2 m/s for 5 s takes it past the patch's 0.5 m
    # (issue 19: a Go1 fell at the edge of one 6 m patch, x = 3.04 m, at 0.95 m/s).
    from quadgait import gait, robots
    from quadgait.sim.model import Variation
    from quadgait.sim.run import walk_batch

    robot = robots.load("ers210")
    floor = Floor("ridges", 0.002, seed=SEED, size=1.0)
    walk = robot.default_gait
    results, _ = walk_batch(
        robot, [gait.resolve(walk, robot)], [(0.2, 0.0, 0.0)], seconds=5.0,
        variations=[Variation(floor=floor)], threads=1,
    )  # fmt: skip
    assert not results[0].fell
    assert results[0].distance > 0.6  # past the patch's edge, on a copy


def test_robots_on_flat_and_uneven_floors_step_in_one_batch():
    models = [model_with(Floor(kind, HEIGHT, size=1.0), [(0.3, 0.3)]) for kind in ("flat", *UNEVEN)]
    batch = mujoco.batch.Batch(models[0], len(models), nthread=1)
    batch.set_models(models)  # raises unless every model gives MjData one layout
    batch.step(list(range(len(models))), nstep=10)


def test_robots_on_floors_of_different_copies_step_in_one_batch():
    from quadgait import robots
    from quadgait.sim.body import SimulatedBodies
    from quadgait.sim.model import Variation

    floors = [None, Floor("ridges", HEIGHT, size=1.0), Floor("bumps", HEIGHT, size=1.0, tiles=5)]
    bodies = SimulatedBodies(robots.load("ers210"), [Variation(floor=f) for f in floors])
    assert {model.ngeom for model in bodies.models} == {bodies.models[0].ngeom}
    assert [int(sum(m.geom_contype[g] > 0 for g in range(m.ngeom) if m.geom(g).name.startswith(
        "floor"))) for m in bodies.models] == [1, 1, 25]  # fmt: skip
    bodies.batch.step(list(range(len(floors))), nstep=10)  # one batch: set_models took them


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"kind": "carpet"}, "kind"),
        ({"height": -0.001}, "height"),
        ({"height": 0.05}, "height"),
        ({"height": float("nan")}, "height"),
        ({"height": "3"}, "height"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"size": 0.1}, "size"),
        ({"size": 50.0}, "size"),
        ({"cell": 0.0}, "cell"),
        ({"cell": 0.0011, "size": 12.0}, "cell"),  # too many grid points
        ({"cell": 0.006}, "cell"),  # a 10 mm ridge a single point on some rows
        ({"flat_radius": -0.1}, "flat_radius"),
        ({"tiles": 2}, "tiles"),
        ({"tiles": 0}, "tiles"),
        ({"tiles": 27}, "tiles"),
        ({"tiles": 3.0}, "tiles"),
    ],
)
def test_a_bad_setting_is_refused_by_name(settings, field):
    with pytest.raises(FloorError, match=field) as refused:
        Floor(**{"kind": "ridges", **settings})
    assert refused.value.field == field
    assert isinstance(refused.value, ValueError)


def test_a_coarser_grid_is_allowed_where_it_still_draws_the_floor():
    assert Floor("bumps", cell=0.005).points == 1361  # a 20 mm bump 4 points across
    assert Floor("ridges", size=6.0, cell=0.004).points == 1501  # a ridge 2 or 3 points
    assert Floor("flat", cell=0.02).kind == "flat"
    assert Floor("ridges", seed=np.int64(3), height=np.float32(0.002)).seed == 3


def test_add_floor_refuses_a_friction_or_softness_that_is_not_positive():
    with pytest.raises(ValueError, match="friction"):
        add_floor(mujoco.MjSpec(), Floor(), friction=0.0)
    with pytest.raises(ValueError, match="softness"):
        add_floor(mujoco.MjSpec(), Floor(), friction=0.9, softness=-0.01)


@pytest.mark.parametrize("name", ["ers210", "go1", "pupper"])
def test_each_robot_stands_up_on_the_flat_spot_of_every_robust_floor(name):
    # The Go1's paws stand 0.23 m out: on the ERS-210's 0.15 m spot they stood on ridges and
    # bumps, and at a zero command it crept 13-14 mm in 60 s (issue 19).
    from quadgait import gait, motion, robots
    from quadgait.sim.conditions import ROBUST_CONDITIONS, flat_spot
    from quadgait.sim.model import Variation

    robot = robots.load(name)
    paws = motion.paw_in_body_frame(robot, motion.standing_pose(robot, gait.resolve(
        robot.default_gait, robot)))  # fmt: skip
    around = np.linspace(0, 2 * np.pi, 16)  # each paw's rim
    x = paws[:, 0, None] + robot.paw_radius * np.cos(around)
    y = paws[:, 1, None] + robot.paw_radius * np.sin(around)
    uneven = [c for c in ROBUST_CONDITIONS if c.floor != "flat"]
    floor = uneven[0].variation(robot, Variation(), seed=0).floor
    assert floor.flat_radius == flat_spot(robot) >= np.hypot(x, y).max()
    assert np.all(floor_height(floor, x, y) == 0)


def test_a_turn_in_place_stands_on_the_uneven_floor_and_a_walk_away_keeps_the_flat_spot():
    # Turning in place never left the flat spot: the ERS-210's turning was judged on flat
    # ground (2.34 rad/s; 1.84-2.07 on the floors themselves, issue 19).
    from quadgait import gait, motion, robots
    from quadgait.sim.conditions import flat_spot
    from quadgait.sim.model import Variation
    from quadgait.sim.run import _laid

    robot = robots.load("ers210")
    standing = Variation(floor=Floor("mixed", 0.004, seed=SEED, flat_radius=flat_spot(robot)))
    paws = motion.paw_in_body_frame(robot, motion.standing_pose(robot, gait.resolve(
        robot.default_gait, robot)))  # fmt: skip

    def laid(command) -> Floor:
        return _laid(standing, np.array(command, dtype=float), 8.0).floor

    turning = laid((0.0, 0.0, 2.2))
    assert turning.flat_radius == 0.0
    assert np.any(floor_height(turning, paws[:, 0], paws[:, 1]) != 0)  # its paws meet the floor
    assert laid((0.01, 0.0, 2.0)).flat_radius == 0.0  # a creep's 0.1 m stays within the spot
    assert laid((0.2, 0.0, 0.0)).flat_radius == flat_spot(robot)  # it walks away from it
    assert laid((0.0, 0.0, 0.0)).flat_radius == flat_spot(robot)  # it stands where it stood up


def test_robots_alike_share_one_model_and_walk_as_robots_built_apart():
    # A search's batch walks every trial on the same robots and floors: one compiled model each
    # (an uneven floor's height field is 23 MB; a batch of 576 runs held 12.7 GB).
    from quadgait import gait, robots
    from quadgait.engine import Engine
    from quadgait.sim.body import SimulatedBodies
    from quadgait.sim.model import Variation

    robot = robots.load("ers210")
    ridged = Variation(floor=Floor("ridges", HEIGHT, size=1.0), gains=(0.7, 1.3))
    other = Variation(floor=Floor("ridges", HEIGHT, size=1.0, seed=1))
    shared = SimulatedBodies(robot, [ridged, ridged, other, ridged])
    assert shared.models[0] is shared.models[1] is shared.models[3]
    assert shared.models[2] is not shared.models[0]
    apart = [SimulatedBodies(robot, [variation]) for variation in (ridged, ridged, other, ridged)]
    rng = np.random.default_rng(0)
    standing = Engine(robot, gait.resolve("ers210-trot", robot)).targets
    start = np.tile(standing, (4, 1))
    shared.stand(start)
    for one, row in zip(apart, start, strict=True):
        one.stand(row[None])
    for _ in range(25):  # the targets differ per robot: robots sharing a model move apart
        targets = start + rng.normal(0.0, 0.05, start.shape)
        shared.write(targets)
        shared.step()
        for one, row in zip(apart, targets, strict=True):
            one.write(row[None])
            one.step()
    alone = np.array([one.torso[0] for one in apart])
    np.testing.assert_array_equal(shared.torso, alone)
    assert not np.allclose(shared.torso[0], shared.torso[1])
