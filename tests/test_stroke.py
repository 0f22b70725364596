"""Specifications of a stroke: where the paw is at each phase (paper §4, Fig. 2)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadgait import stroke
from quadgait.stroke import Shape, in_stance, paw_position, progress, sample

SHAPES = list(Shape)

coordinate = st.floats(-0.2, 0.2)
ground = st.floats(-0.2, 0.0)
lifts = st.floats(0.005, 0.05)
power_ratios = st.floats(0.1, 0.9)


@st.composite
def strokes(draw, lift=lifts, power_ratio=power_ratios, min_step=0.01):
    """(landing, leaving, lift, β): landing and leaving on level ground."""
    z = draw(ground)
    landing = np.array([draw(coordinate), draw(coordinate), z])
    leaving = np.array([draw(coordinate), draw(coordinate), z])
    if np.linalg.norm(leaving - landing) < min_step:
        leaving = landing + np.array([-min_step, 0.0, 0.0])
    return landing, leaving, draw(lift), draw(power_ratio)


def swing_phase(s, power_ratio):
    """The phase at swing fraction s."""
    return power_ratio + np.asarray(s) * (1 - power_ratio)


def velocity(shape, phase, landing, leaving, lift, power_ratio, h=1e-6):
    """d(paw)/d(phase) by central difference."""
    ahead = paw_position(shape, phase + h, landing, leaving, lift, power_ratio)
    behind = paw_position(shape, phase - h, landing, leaving, lift, power_ratio)
    return (ahead - behind) / (2 * h)


# --- stance -----------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=100, deadline=None)
@given(strokes())
def test_stance_paw_moves_in_a_straight_line_at_constant_speed(shape, ends):
    landing, leaving, lift, beta = ends
    phases = np.linspace(0, beta, 50, endpoint=False)
    paws = paw_position(shape, phases, landing, leaving, lift, beta)
    expected = landing + (phases / beta)[:, None] * (leaving - landing)
    np.testing.assert_allclose(paws, expected, rtol=0, atol=1e-12)
    steps = np.diff(paws, axis=0)
    np.testing.assert_allclose(steps, np.broadcast_to(steps[0], steps.shape), rtol=0, atol=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=100, deadline=None)
@given(strokes())
def test_paw_is_on_the_floor_exactly_for_the_power_ratio(shape, ends):
    landing, leaving, lift, beta = ends
    n = 400
    phases, paws = sample(shape, landing, leaving, lift, beta, n=n)
    on_floor = paws[:, 2] == landing[2]
    # Stance samples, plus at most the lift-off sample itself.
    assert abs(on_floor.mean() - beta) <= 1.5 / n
    assert np.all(on_floor[in_stance(phases, beta)])
    assert not np.any(in_stance(phases, beta)[~on_floor])


def test_in_stance_is_true_for_phases_below_the_power_ratio_modulo_one():
    phases = np.array([0.0, 0.2, 0.299, 0.3, 0.9, 1.0, 1.1, -0.8, -0.6])
    expected = [True, True, True, False, False, True, True, True, False]
    assert in_stance(phases, 0.3).tolist() == expected
    assert not np.any(in_stance(phases, 0.0))
    assert np.all(in_stance(phases, 1.0))


# --- the closed path --------------------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=100, deadline=None)
@given(strokes())
def test_stroke_is_a_closed_path(shape, ends):
    landing, leaving, lift, beta = ends

    def at(phase):
        return paw_position(shape, phase, landing, leaving, lift, beta)

    eps = 1e-10
    np.testing.assert_allclose(at(0.0), landing, rtol=0, atol=1e-15)
    np.testing.assert_allclose(at(1 - eps), landing, rtol=0, atol=1e-8)  # touchdown
    np.testing.assert_allclose(at(beta - eps), leaving, rtol=0, atol=1e-8)  # lift-off
    np.testing.assert_allclose(at(beta + eps), leaving, rtol=0, atol=1e-8)
    # No jumps anywhere: consecutive samples are no further apart than a bounded speed allows.
    n = 4000
    paws = at(np.arange(n + 1) / n)  # the last sample wraps to phase 0
    jumps = np.linalg.norm(np.diff(paws, axis=0), axis=-1)
    speed_scale = (np.linalg.norm(leaving - landing) + lift) / min(beta, 1 - beta)
    assert jumps.max() <= 10 * speed_scale / n


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=50, deadline=None)
@given(strokes(), st.integers(-3, 3), st.floats(0, 1, exclude_max=True))
def test_phase_is_taken_modulo_one(shape, ends, turns, phase):
    landing, leaving, lift, beta = ends
    here = paw_position(shape, phase, landing, leaving, lift, beta)
    there = paw_position(shape, phase + turns, landing, leaving, lift, beta)
    np.testing.assert_allclose(there, here, rtol=0, atol=1e-9)


# --- the swing --------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=100, deadline=None)
@given(strokes())
def test_swing_reaches_exactly_the_lift_height_and_never_goes_below_the_ground(shape, ends):
    landing, leaving, lift, beta = ends
    s = np.linspace(0, 1, 2001)
    heights = paw_position(shape, swing_phase(s, beta), landing, leaving, lift, beta)[:, 2]
    heights -= landing[2]
    assert heights.min() >= -1e-15
    assert heights.max() <= lift * (1 + 1e-12)
    # s = 1/2 is the apex of every shape (the middle of the across segment for the rectangle).
    apex = paw_position(shape, swing_phase(0.5, beta), landing, leaving, lift, beta)
    assert apex[2] - landing[2] == pytest.approx(lift, rel=1e-9)


@pytest.mark.parametrize("shape", SHAPES)
def test_lift_height_is_measured_from_the_line_between_leaving_and_landing(shape):
    landing, leaving = np.array([0.05, 0.0, -0.08]), np.array([-0.05, 0.0, -0.1])  # uphill
    beta, lift = 0.5, 0.02
    phases, paws = sample(shape, landing, leaving, lift, beta, n=1000)
    stance = in_stance(phases, beta)
    expected = landing + (phases[stance] / beta)[:, None] * (leaving - landing)
    np.testing.assert_allclose(paws[stance], expected, atol=1e-15)
    apex = paw_position(shape, swing_phase(0.5, beta), landing, leaving, lift, beta)
    np.testing.assert_allclose(apex, (landing + leaving) / 2 + [0.0, 0.0, lift], atol=1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_a_zero_lift_swing_stays_on_the_ground(shape):
    landing, leaving = np.array([0.05, 0.01, -0.1]), np.array([-0.03, 0.0, -0.1])
    _, paws = sample(shape, landing, leaving, 0.0, 0.6)
    assert np.all(paws[:, 2] == -0.1)
    assert np.all(np.isfinite(paws))


@settings(max_examples=100, deadline=None)
@given(strokes(), st.floats(0, 1))
def test_rectangle_goes_up_across_and_down_at_constant_speed(ends, s):
    landing, leaving, lift, beta = ends
    # Independent reference: the point at arc length s · (2 lift + D) along the polyline.
    up = np.array([0.0, 0.0, lift])
    corners = [leaving, leaving + up, landing + up, landing]
    lengths = [lift, np.linalg.norm(leaving - landing), lift]
    travelled = s * sum(lengths)
    expected = landing
    for start, end, length in zip(corners, corners[1:], lengths, strict=False):
        if travelled <= length:
            expected = start + (end - start) * (travelled / length if length else 0.0)
            break
        travelled -= length
    paw = paw_position("rectangle", swing_phase(s, beta), landing, leaving, lift, beta)
    np.testing.assert_allclose(paw, expected, rtol=0, atol=1e-12)
    # Constant speed: |d(paw)/d(phase)| is the path length over the swing time, off the corners.
    corner_s = np.array([0, lift, lift + lengths[1], sum(lengths)]) / sum(lengths)
    if np.min(np.abs(s - corner_s)) > 1e-4:
        speed = np.linalg.norm(velocity("rectangle", swing_phase(s, beta), *ends, h=1e-7))
        assert speed == pytest.approx(sum(lengths) / (1 - beta), rel=1e-5)


@pytest.mark.parametrize("shape", SHAPES)
def test_stepping_in_place_goes_straight_up_and_down(shape):
    landing = np.array([0.06, 0.07, -0.12])
    s = np.linspace(0, 1, 101)
    paws = paw_position(shape, swing_phase(s, 0.5), landing, landing, 0.02, 0.5)
    np.testing.assert_allclose(paws[:, :2], np.broadcast_to(landing[:2], (101, 2)), atol=0)
    heights = paws[:, 2] - landing[2]
    assert heights.max() == pytest.approx(0.02)
    if shape == Shape.TRAPEZOID:  # holds its lift between the rise and the fall
        assert np.all(np.diff(heights[:50]) >= 0) and np.all(np.diff(heights[51:]) <= 0)
    else:
        assert np.all(np.diff(heights[:50]) > 0)
        assert np.all(np.diff(heights[51:]) < 0)
    if shape == Shape.RECTANGLE:  # up then down at constant speed
        np.testing.assert_allclose(heights, 0.02 * np.minimum(2 * s, 2 - 2 * s), atol=1e-15)


def hermite_reference(s, landing, leaving, lift):
    """Two cubic Hermite segments with Catmull-Rom tangents, evaluated directly."""
    apex = (landing + leaving) / 2 + np.array([0.0, 0.0, lift])
    points = [leaving, apex, landing]
    tangents = [apex - leaving, (landing - leaving) / 2, landing - apex]
    segment = 0 if s < 0.5 else 1
    t = 2 * s - segment
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return (
        h00 * points[segment]
        + h10 * tangents[segment]
        + h01 * points[segment + 1]
        + h11 * tangents[segment + 1]
    )


@settings(max_examples=100, deadline=None)
@given(strokes(), st.floats(0, 1))
def test_hermite_is_the_catmull_rom_spline_through_leaving_apex_and_landing(ends, s):
    landing, leaving, lift, beta = ends
    paw = paw_position("hermite", swing_phase(s, beta), landing, leaving, lift, beta)
    np.testing.assert_allclose(paw, hermite_reference(s, landing, leaving, lift), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(strokes())
def test_hermite_is_smooth_at_the_apex(ends):
    landing, leaving, lift, beta = ends
    apex = swing_phase(0.5, beta)
    h = 1e-6
    at = paw_position("hermite", apex, landing, leaving, lift, beta)
    left = (at - paw_position("hermite", apex - h, landing, leaving, lift, beta)) / h
    right = (paw_position("hermite", apex + h, landing, leaving, lift, beta) - at) / h
    # One-sided differences are off by up to h/2 times the curvature, which is at most
    # 16 lift / (1 − β)² per phase² (the height; along the chord the curve is linear).
    tolerance = h * 16 * lift / (1 - beta) ** 2 + 1e-8 * np.linalg.norm(leaving - landing)
    np.testing.assert_allclose(left, right, rtol=0, atol=tolerance)
    # Horizontal tangent at the apex: the apex is the highest point.
    assert abs(left[2]) <= tolerance
    np.testing.assert_allclose(left[:2], ((landing - leaving) / (1 - beta))[:2], atol=tolerance)


@settings(max_examples=100, deadline=None)
@given(strokes(), st.floats(0, 1))
def test_half_ellipse_follows_its_locus(ends, s):
    landing, leaving, lift, beta = ends
    paw = paw_position("half_ellipse", swing_phase(s, beta), landing, leaving, lift, beta)
    along = (1 - math.cos(math.pi * s)) / 2
    height = lift * math.sin(math.pi * s)
    expected = leaving + along * (landing - leaving) + np.array([0.0, 0.0, height])
    np.testing.assert_allclose(paw, expected, rtol=0, atol=1e-12)


def de_casteljau(points, s):
    points = list(points)
    while len(points) > 1:
        points = [(1 - s) * a + s * b for a, b in itertools.pairwise(points)]
    return points[0]


@settings(max_examples=100, deadline=None)
@given(strokes(), st.floats(0, 1))
def test_bezier_uses_the_documented_control_points(ends, s):
    landing, leaving, lift, beta = ends
    r = (1 - beta) / beta
    fractions = [(0, 0), (-r / 4, 0), (1 / 2, 8 / 3), (1 + r / 4, 0), (1, 0)]
    controls = [
        leaving + a * (landing - leaving) + np.array([0.0, 0.0, b * lift]) for a, b in fractions
    ]
    paw = paw_position("bezier", swing_phase(s, beta), landing, leaving, lift, beta)
    np.testing.assert_allclose(paw, de_casteljau(controls, s), rtol=0, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(strokes(power_ratio=st.floats(stroke.BEZIER_MIN_POWER_RATIO, 0.95)))
def test_bezier_touchdown_matches_stance_velocity(ends):
    landing, leaving, lift, beta = ends
    stance_velocity = (leaving - landing) / beta
    # The central difference is off by about h times the swing's curvature.
    tolerance = 1e-5 * np.linalg.norm(stance_velocity) + 1e-6 * lift / (1 - beta) ** 2
    for event in (beta, 0.0):  # lift-off, touchdown
        moving = velocity("bezier", event, landing, leaving, lift, beta, h=1e-8)
        np.testing.assert_allclose(moving, stance_velocity, rtol=0, atol=tolerance)


def test_other_shapes_do_not_touch_down_at_stance_velocity():
    landing, leaving = np.array([0.05, 0.0, -0.1]), np.array([-0.05, 0.0, -0.1])
    for shape in (Shape.RECTANGLE, Shape.HERMITE, Shape.HALF_ELLIPSE):
        moving = velocity(shape, 0.0, landing, leaving, 0.02, 0.5)
        assert not np.allclose(moving, (leaving - landing) / 0.5, atol=1e-3)


def test_bezier_below_its_minimum_power_ratio_stays_near_the_stroke():
    landing, leaving = np.array([0.05, 0.0, -0.1]), np.array([-0.05, 0.0, -0.1])
    for beta in (0.0, 1e-9, 0.01, stroke.BEZIER_MIN_POWER_RATIO):
        _, paws = sample("bezier", landing, leaving, 0.02, beta, n=2000)
        assert np.all(np.isfinite(paws))
        # At the floor the overshoot is 0.76 of the step on each side.
        assert np.all(np.abs(paws[:, 0]) <= 0.05 + 0.77 * 0.1)


# --- arrays, edge cases, errors ---------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("rows", [7, 40])  # 40 × 4 phases take the large-array path
def test_batched_equals_elementwise(shape, rows):
    rng = np.random.default_rng(7)
    phase = rng.uniform(-2, 2, (rows, 4))
    phase[2] = [-1.0, 0.0, 1.0, 3.0]
    landing = rng.uniform(-0.2, 0.2, (rows, 4, 3))
    leaving = rng.uniform(-0.2, 0.2, (rows, 4, 3))
    leaving[..., 2] = landing[..., 2]
    lift = rng.uniform(0, 0.04, (rows, 4))
    beta = rng.uniform(0, 1, (rows, 4))
    beta[0] = [0.0, 1.0, 0.5, 0.5]
    leaving[1, 0] = landing[1, 0]
    batch = paw_position(shape, phase, landing, leaving, lift, beta)
    assert batch.shape == (rows, 4, 3)
    stance = in_stance(phase, beta)
    for index in np.ndindex(rows, 4):
        one = paw_position(
            shape, phase[index], landing[index], leaving[index], lift[index], beta[index]
        )
        np.testing.assert_allclose(batch[index], one, rtol=0, atol=1e-15)
        assert stance[index] == in_stance(phase[index], beta[index])


@pytest.mark.parametrize("shape", SHAPES)
def test_arguments_broadcast(shape):
    phase = np.linspace(0, 1, 5)[:, None] + np.zeros(4)  # (5, 4)
    landing = np.array([[0.06, 0.05, -0.1]] * 4)  # (4, 3)
    leaving = landing - [0.04, 0.0, 0.0]
    full = paw_position(
        shape,
        phase,
        np.broadcast_to(landing, (5, 4, 3)),
        np.broadcast_to(leaving, (5, 4, 3)),
        np.full((5, 4), 0.02),
        np.full((5, 4), 0.6),
    )
    np.testing.assert_array_equal(paw_position(shape, phase, landing, leaving, 0.02, 0.6), full)
    # lift_height with leading dimensions that nothing else has.
    lift = np.array([0.0, 0.01, 0.02])[:, None, None]  # (3, 1, 1)
    grown = paw_position(shape, phase, landing, leaving, lift, 0.6)
    assert grown.shape == (3, 5, 4, 3)
    np.testing.assert_array_equal(grown[2], full)


@pytest.mark.parametrize("shape", SHAPES)
def test_edge_cases_never_nan(shape):
    phases = np.array([-1e-20, -0.3, 0.0, 1e-300, 0.25, 0.5, 0.999999, 1.0, 7.5])
    landing = np.array([0.04, 0.02, -0.1])
    for leaving in (landing + np.array([-0.05, 0.01, 0.0]), landing):
        for lift in (0.0, 0.02):
            for beta in (0.0, 1e-300, 0.5, 1 - 1e-16, 1.0):
                paws = paw_position(shape, phases, landing, leaving, lift, beta)
                assert np.all(np.isfinite(paws)), (leaving, lift, beta)
                assert np.all(paws[:, 2] >= landing[2])
                assert np.all(paws[:, 2] <= landing[2] + lift + 1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_power_ratio_one_keeps_the_paw_on_the_floor(shape):
    landing, leaving = np.array([0.05, 0.0, -0.1]), np.array([-0.05, 0.0, -0.1])
    phases, paws = sample(shape, landing, leaving, 0.02, 1.0)
    np.testing.assert_allclose(paws, landing + phases[:, None] * (leaving - landing), atol=1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_power_ratio_zero_keeps_the_paw_in_the_air(shape):
    landing, leaving = np.array([0.05, 0.0, -0.1]), np.array([-0.05, 0.0, -0.1])
    _, paws = sample(shape, landing, leaving, 0.02, 0.0)
    np.testing.assert_array_equal(paws[0], landing)  # touchdown and lift-off at phase 0
    assert np.all(paws[1:, 2] > -0.1)


def test_shape_is_a_member_or_its_string_value():
    landing, leaving = np.array([0.05, 0.0, -0.1]), np.array([-0.05, 0.0, -0.1])
    for shape in SHAPES:
        by_member = paw_position(shape, 0.8, landing, leaving, 0.02, 0.5)
        by_value = paw_position(shape.value, 0.8, landing, leaving, 0.02, 0.5)
        np.testing.assert_array_equal(by_member, by_value)
        assert Shape(shape.value) is shape


@pytest.mark.parametrize("shape", ["ellipse", "Rectangle", "", None, 3, ["hermite"]])
def test_unknown_shape_is_a_value_error_naming_the_allowed_shapes(shape):
    with pytest.raises(ValueError, match="allowed shapes") as error:
        paw_position(shape, 0.5, np.zeros(3), np.ones(3), 0.02, 0.5)
    for allowed in SHAPES:
        assert repr(allowed.value) in str(error.value)


@pytest.mark.parametrize("shape", SHAPES)
@settings(max_examples=50, deadline=None)
@given(strokes(), st.floats(-1, 2))
def test_progress_is_where_the_paw_is_along_the_chord_and_above_it(shape, ends, phase):
    landing, leaving, lift, beta = ends
    length = np.linalg.norm(leaving - landing) if shape == Shape.RECTANGLE else None
    along, height = progress(shape, phase, length, lift, beta)
    paw = landing + along * (leaving - landing) + np.array([0.0, 0.0, height])
    np.testing.assert_allclose(
        paw, paw_position(shape, phase, landing, leaving, lift, beta), rtol=0, atol=1e-15
    )


def test_progress_rejects_an_unknown_shape_and_a_rectangle_without_step_length():
    with pytest.raises(ValueError, match="allowed shapes"):
        progress("oval", 0.5, 0.05, 0.02, 0.5)
    with pytest.raises(ValueError, match="step_length"):
        progress("rectangle", 0.5, None, 0.02, 0.5)
    along, height = progress("hermite", 0.75, None, 0.02, 0.5)
    assert (along, height) == (pytest.approx(0.5), pytest.approx(0.02))


def test_sample_covers_one_stroke_evenly():
    landing, leaving = [0.05, 0.0, -0.1], [-0.05, 0.0, -0.1]
    phases, paws = sample("hermite", landing, leaving, 0.02, 0.5, n=64)
    assert phases.shape == (64,) and paws.shape == (64, 3)
    np.testing.assert_allclose(np.diff(phases), 1 / 64)
    assert phases[0] == 0 and phases[-1] < 1
    np.testing.assert_array_equal(
        paws, paw_position("hermite", phases, landing, leaving, 0.02, 0.5)
    )


@pytest.mark.parametrize(("rise", "fall"), [(0.1, 0.3), (0.25, 0.25), (0.05, 0.5), (0.7, 0.6)])
def test_trapezoid_rises_in_its_rise_and_comes_down_in_its_fall(rise, fall):
    landing, leaving = np.array([0.03, 0.07, -0.12]), np.array([-0.03, 0.07, -0.12])
    lift, beta = 0.02, 0.4
    s = np.linspace(0, 1, 401)
    paws = paw_position(
        "trapezoid", swing_phase(s, beta), landing, leaving, lift, beta, (rise, fall, 0.0)
    )
    heights = paws[:, 2] - landing[2]
    expected = lift * np.minimum(np.minimum(s / rise, 1.0), (1 - s) / fall)
    np.testing.assert_allclose(heights, expected, atol=1e-15)
    if rise + fall <= 1:  # full lift from the end of the rise to the start of the fall
        held = (s >= rise) & (s <= 1 - fall)
        np.testing.assert_allclose(heights[held], lift, atol=1e-15)
    # Up first, then across at constant speed, then down: across from the end of the rise to
    # the start of the fall (where those overlap, at the point that splits the swing rise:fall).
    split = rise / (rise + fall)
    start, end = min(rise, split), max(1 - fall, split)
    along = np.clip((end - s) / max(end - start, 1e-300), 0, 1)
    np.testing.assert_allclose(
        paws[:, 0], landing[0] + along * (leaving[0] - landing[0]), atol=1e-15
    )


def test_trapezoid_lead_lifts_the_paw_before_lift_off_while_it_still_moves_with_the_ground():
    landing, leaving = np.array([0.03, 0.07, -0.12]), np.array([-0.03, 0.07, -0.12])
    lift, beta, lead = 0.02, 0.6, 0.25
    # The last `lead` of a swing's duration before lift-off: phases β − lead (1 − β) ... β.
    phases = np.linspace(beta - lead * (1 - beta), beta, 50, endpoint=False)
    paws = paw_position("trapezoid", phases, landing, leaving, lift, beta, (0.4, 0.2, lead))
    still = paw_position("trapezoid", phases, landing, leaving, lift, beta, (0.4, 0.2, 0.0))
    assert np.all(paws[1:, 2] > landing[2]) and np.all(np.diff(paws[:, 2]) > 0)
    np.testing.assert_allclose(paws[:, :2], still[:, :2], atol=1e-15)  # same stance line
    np.testing.assert_allclose(still[:, 2], landing[2], atol=1e-15)  # without lead: on the floor
