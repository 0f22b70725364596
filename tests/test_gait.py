"""Gait parameters, presets, files and leg timing (paper §5, Fig. 3)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, robots

ERS210 = robots.load("ers210")


def test_every_preset_loads_and_suits_the_ers210():
    for name in gait.PRESET_NAMES:
        preset = gait.preset(name)
        gait.check(preset, ERS210)


def test_whether_a_robot_can_walk_a_gait_is_computed_with_the_reason():
    from quadgait.feasibility import walkable

    assert walkable(ERS210, gait.preset("trot")).ok
    bound = walkable(ERS210, gait.preset("bound"))
    assert not bound.ok and "rl_knee" in bound.why_not and "2.836 rad/s" in bound.why_not
    go1_trot = walkable(ERS210, gait.resolve("go1-trot"))
    assert not go1_trot.ok and "front_height (FH) = 0.3 m" in go1_trot.why_not
    assert walkable(robots.load("go1"), gait.resolve("go1-trot")).ok


def test_a_gait_file_that_still_declares_feasibility_loads_without_it():
    data = {**gait.preset("trot").model_dump(mode="json"), "expected_feasible": {"ers210": True}}
    assert gait.parse(data) == gait.preset("trot")


@pytest.mark.parametrize(
    ("name", "alpha", "phi"), [("trot", 0.5, 0.0), ("pace", 0.5, 0.5), ("bound", 0.0, 0.5)]
)
def test_presets_realise_the_papers_figure_3_from_alpha_and_phi(name, alpha, phi):
    preset = gait.preset(name)
    assert (preset.left_right_phase, preset.diagonal_phase) == (alpha, phi)


def test_trot_moves_diagonal_pairs_together():
    fl, fr, rl, rr = gait.preset("trot").leg_phase_offsets
    assert fl == rr and fr == rl and abs(fr - fl) == 0.5


def test_pace_moves_each_side_together():
    fl, fr, rl, rr = gait.preset("pace").leg_phase_offsets
    assert fl == rl and fr == rr and abs(fr - fl) == 0.5


def test_walk_steps_fl_rr_fr_rl_a_quarter_period_apart():
    offsets = dict(
        zip(("fl", "fr", "rl", "rr"), gait.preset("walk").leg_phase_offsets, strict=True)
    )
    order = sorted(offsets, key=offsets.get)
    assert order == ["fl", "rr", "fr", "rl"]
    assert np.allclose(np.diff(sorted(offsets.values())), 0.25)


def test_phase_offsets_follow_the_papers_definitions():
    offsets = gait.phase_offsets(0.3, 0.8)
    fl, fr, rl, rr = offsets
    assert np.isclose((fr - fl) % 1, 0.3)  # α: left to right
    assert np.isclose((rr - rl) % 1, 0.3)
    assert np.isclose((rr - fl) % 1, 0.8)  # φ: front-left to rear-right


def test_timing_diagram_marks_each_leg_in_the_air_for_one_minus_beta():
    walk = gait.preset("walk")
    _, in_air = gait.timing_diagram(walk, samples=400)
    assert in_air.shape == (4, 400)
    np.testing.assert_allclose(in_air.mean(axis=1), 1 - walk.power_ratio, atol=1 / 400)
    # A walk keeps three paws on the floor: never more than one in the air.
    assert in_air.sum(axis=0).max() == 1


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("power_ratio", 1.5, "power_ratio: 1.5 is outside 0 to 1"),
        ("left_right_phase", -0.1, "left_right_phase: -0.1 is outside 0 to 1"),
        ("period", 0.0, "period: 0 s is outside 0.001 to 60 s"),
        ("front_lift", float("nan"), "front_lift: nan m is outside"),
        ("stroke", "zigzag", "unknown stroke shape 'zigzag'; allowed: rectangle"),
        ("front_foot", [0.0, 9.0], "front_foot: each coordinate must be within"),
        ("back_height", "tall", "back_height: Input should be a valid number"),
    ],
)
def test_out_of_range_values_name_the_field_value_and_range(field, value, expected):
    data = gait.preset("trot").model_dump()
    data[field] = value
    with pytest.raises(gait.GaitError) as caught:
        gait.parse(data)
    assert expected in str(caught.value)


def test_robot_ranges_are_the_papers_for_the_ers210():
    tall = gait.preset("trot").replace(front_height=0.16)
    with pytest.raises(gait.GaitError) as caught:
        gait.check(tall, ERS210)
    assert "front_height (FH) = 0.16 m is outside the ers210 range 0.05 to 0.15 m" in str(
        caught.value
    )
    high_lift = gait.preset("trot").replace(BackZ=0.036)
    with pytest.raises(gait.GaitError, match="back_lift"):
        gait.parse(high_lift.model_dump(), ERS210)


def test_the_papers_symbols_are_accepted_as_names():
    changed = gait.preset("trot").replace(beta=0.6, alpha=0.25, phi=0.5, FH=0.09, FrontZ=0.02)
    assert changed.power_ratio == 0.6
    assert changed.left_right_phase == 0.25
    assert changed.diagonal_phase == 0.5
    assert changed.front_height == 0.09
    assert changed.front_lift == 0.02


def test_unknown_fields_and_non_mappings_are_rejected():
    with pytest.raises(gait.GaitError, match="speed"):
        gait.parse({**gait.preset("trot").model_dump(), "speed": 3})
    with pytest.raises(gait.GaitError, match="mapping"):
        gait.parse([1, 2, 3])  # type: ignore[arg-type]


def test_gait_files_round_trip(tmp_path):
    original = gait.preset("walk").replace(name="mine", power_ratio=0.8)
    path = tmp_path / "mine.yaml"
    gait.save(original, path)
    assert gait.load(path) == original


def test_saving_replaces_the_file_whole_and_leaves_no_temporary_files(tmp_path):
    path = tmp_path / "g.yaml"
    gait.save(gait.preset("trot"), path)
    gait.save(gait.preset("pace"), path)
    assert gait.load(path).name == "pace"
    assert [p.name for p in tmp_path.iterdir()] == ["g.yaml"]


def test_a_failed_save_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "g.yaml"
    gait.save(gait.preset("trot"), path)

    def broken_replace(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("os.replace", broken_replace)
    with pytest.raises(OSError):
        gait.save(gait.preset("pace"), path)
    monkeypatch.undo()
    assert gait.load(path).name == "trot"
    assert [p.name for p in tmp_path.iterdir()] == ["g.yaml"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("power_ratio: [unclosed", "not valid YAML"),
        ("- just\n- a list\n", "a gait is a mapping of parameters, got list"),
        ("name: x\n", "front_height: Field required"),
    ],
)
def test_broken_gait_files_name_the_file_and_the_problem(tmp_path, text, expected):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(gait.GaitError) as caught:
        gait.load(path)
    assert str(path) in str(caught.value)
    assert expected in str(caught.value)


def test_unknown_preset_lists_the_shipped_gaits():
    with pytest.raises(gait.GaitError, match=r"shipped gaits are .*trot"):
        gait.resolve("moonwalk")


@pytest.mark.parametrize("name", robots.available())
def test_each_robot_starts_on_a_shipped_gait_it_can_walk(name):
    from quadgait.feasibility import walkable

    robot = robots.load(name)
    assert walkable(robot, gait.resolve(robot.default_gait, robot)).ok


def test_the_gait_files_of_a_folder_leave_out_the_calibrations_beside_them(tmp_path):
    gait.save(gait.preset("trot"), tmp_path / "mine.yaml")
    (tmp_path / "mine.calibration.yaml").write_text("model: affine\n")
    assert [path.name for path in gait.gait_files(tmp_path)] == ["mine.yaml"]
    assert "trot" in [path.stem for path in gait.gait_files()]
