"""The odometry's calibration (paper §8): the model, its file, its choice, `quadgait calibrate`."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from quadgait import calibration, gait, robots
from quadgait.calibrate import fitting, trials
from quadgait.calibration import Calibration, CalibrationError
from quadgait.cli import main
from quadgait.feasibility import largest_command, step_limits
from quadgait.files import DataFileError
from quadgait.gait_arrays import GaitArrays
from quadgait.odometry import dead_reckoning
from quadgait.posture import quaternion

ERS210 = robots.load("ers210")
SCALES = (0.18, 0.12, 1.45)  # about the ers210-trot's largest command on each axis
KNOWN = np.array([[0.55, 0.02, 0.01, 0.003], [-0.03, 0.9, 0.02, -0.004], [0.3, -0.2, 0.72, 0.05]])


def commands(count: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (count, 3)) * SCALES


def walked(velocity: np.ndarray, seconds: float = 4.0, kind: str = "composite") -> trials.Trial:
    """A trial whose body makes exactly `velocity` (a constant twist), 8 ms frames."""
    frame, pose, poses = 0.008, (0.0, 0.0, 0.0), []
    for _ in range(round(seconds / frame) + 1):
        poses.append(pose)
        pose = dead_reckoning(pose, velocity, frame)
    poses = np.array(poses)
    torso = np.zeros((len(poses), 7))
    torso[:, :2] = poses[:, :2]
    torso[:, 3:] = quaternion(poses[:, 2], np.zeros(len(poses)))
    return trials.Trial(kind, np.zeros(3), np.zeros(3), torso, frame, 0.2, False)


def synthetic(commands: np.ndarray, body, noise: float = 0.0, seed: int = 1) -> list:
    """Trials at these commands whose bodies make `body(command)`, give or take `noise` of
    each axis's scale."""
    rng = np.random.default_rng(seed)
    found = []
    for command in commands:
        velocity = body(command) + noise * rng.normal(size=3) * np.array(SCALES) * 0.5
        trial = walked(velocity)
        trial.applied = trial.commanded = command
        found.append(trial)
    return found


def affine_body(command: np.ndarray) -> np.ndarray:
    return KNOWN @ np.append(command, 1.0)


def bending_body(command: np.ndarray) -> np.ndarray:
    """The affine body, but a sideways step turns it sharply (as the trot's does)."""
    vx, vy, _ = command
    return affine_body(command) + np.array([0.0, 0.0, 0.4 * math.tanh(vy / 0.03) * vx / 0.18])


# The model and its file


def test_the_fit_recovers_a_known_affine_map():
    chosen = commands(30)
    fitted = calibration.fit(chosen, [affine_body(c) for c in chosen], robot="ers210")
    assert fitted.model == "affine" and fitted.trials == 30 and fitted.robot == "ers210"
    # to the little ridge that keeps unexcited terms at the identity
    np.testing.assert_allclose(fitted.matrix, KNOWN, atol=1e-5)
    np.testing.assert_allclose(fitted.velocity(chosen[0]), affine_body(chosen[0]), atol=1e-5)


def test_the_kernel_model_follows_a_bend_the_affine_map_cannot():
    chosen, probe = commands(200), commands(50, seed=9)
    truth = np.array([bending_body(c) for c in probe])
    velocities = [bending_body(c) for c in chosen]
    affine = calibration.fit(chosen, velocities)
    kernel = calibration.fit(chosen, velocities, "kernel", length_scale=0.3, scales=SCALES)
    miss = {name: np.abs(c.velocity(probe) - truth)[:, 2].mean() for name, c in
            (("affine", affine), ("kernel", kernel))}  # fmt: skip
    assert miss["kernel"] < 0.25 * miss["affine"]
    assert kernel.velocity(probe[0]).shape == (3,) and kernel.velocity(probe).shape == (50, 3)


def test_a_kernel_calibration_is_saved_and_loaded_unchanged(tmp_path):
    chosen = commands(20)
    fitted = calibration.fit(chosen, [bending_body(c) for c in chosen], "kernel", gait="trot")
    path = calibration.beside(tmp_path / "trot.yaml")
    calibration.save(fitted, path)
    assert path.name == "trot.calibration.yaml"
    loaded = calibration.load(path)
    assert loaded == fitted
    np.testing.assert_array_equal(loaded.velocity(chosen), fitted.velocity(chosen))


def test_an_affine_file_holds_no_kernel(tmp_path):
    calibration.save(Calibration.identity("ers210", "trot"), tmp_path / "c.yaml")
    assert "kernel" not in (tmp_path / "c.yaml").read_text()


def kernel_fields(**changes) -> dict:
    fields = {
        "length_scale": 0.3,
        "ridge": 0.01,
        "scales": [0.2, 0.1, 1.5],
        "centres": [[0.1, 0.0, 0.2], [0.0, 0.05, -0.5]],
        "weights": [[0.0, 0.0, 0.01], [0.001, 0.0, -0.02]],
    }
    return {"model": "kernel", "coefficients": np.eye(3, 4).tolist(), "kernel": fields | changes}


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"model": "kernel", "coefficients": np.eye(3, 4).tolist()}, "kernel"),
        ({**kernel_fields(), "model": "affine"}, "kernel"),
        (kernel_fields(centres=[[0.1, 0.0, float("nan")], [0.0, 0.0, 0.0]]), "kernel.centres.0.2"),
        (kernel_fields(weights=[[0.0, 0.0, 0.01]]), "kernel"),
        (kernel_fields(weights=[[0, 0, 0], [0, 1e9, 0]]), "kernel.weights.1.1"),
        (kernel_fields(scales=[0.2, 0.0, 1.5]), "kernel.scales.1"),
        (kernel_fields(length_scale=-0.3), "kernel.length_scale"),
        (kernel_fields(centres=[[0.1, 0.0], [0.0, 0.0]]), "kernel.centres.0.2"),
        ({"model": "kernel", "coefficients": np.eye(3, 10).tolist()}, "coefficients"),
        ({"model": "spline", "coefficients": np.eye(3, 4).tolist()}, "model"),
    ],
)
def test_a_broken_calibration_is_refused_naming_the_field(fields, field):
    with pytest.raises(CalibrationError) as refused:
        calibration.parse(fields)
    assert refused.value.field == field


def test_a_broken_calibration_file_is_refused_naming_the_file_and_the_field(tmp_path):
    path = tmp_path / "trot.calibration.yaml"
    path.write_text(
        "model: kernel\ncoefficients: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\n"
        "kernel: {length_scale: 0.3, ridge: 0.01, scales: [0.2, 0.1, 1.5],\n"
        "         centres: [[0.1, 0, 0.2]], weights: [[0, .nan, 0]]}\n"
    )
    with pytest.raises(DataFileError, match=r"(?s)trot\.calibration\.yaml.*kernel\.weights\.0\.1"):
        calibration.load(path)


def test_every_shipped_calibration_loads_and_belongs_to_its_gait():
    shipped = sorted(gait.PRESETS_DIR.glob(f"*{calibration.SUFFIX}"))
    assert {path.name for path in shipped} >= {
        "ers210-trot.calibration.yaml",
        "ers210-fast.calibration.yaml",
    }
    for path in shipped:
        loaded = calibration.load(path)
        assert loaded.gait == path.name.removesuffix(calibration.SUFFIX)
        assert (gait.PRESETS_DIR / f"{loaded.gait}.yaml").exists()
        assert robots.load(loaded.robot).name == loaded.robot
        assert not loaded.is_identity


# The choice


def test_cross_validation_keeps_the_affine_map_for_an_affine_body():
    found = synthetic(commands(40), affine_body, noise=0.01)
    choice = fitting.choose(found, SCALES)
    assert choice.label == "affine"
    np.testing.assert_allclose(choice.calibration.matrix, KNOWN, atol=0.02)


def test_cross_validation_chooses_the_kernel_model_where_the_body_bends():
    found = synthetic(commands(60), bending_body, noise=0.002)
    choice = fitting.choose(found, SCALES, variation=5)
    assert choice.calibration.model == "kernel" and choice.label.startswith("kernel")
    assert choice.calibration.variation == 5 and choice.calibration.trials == 60
    scores = {label: fitting.score(errors) for label, errors in choice.cross_validated.items()}
    assert scores[choice.label] < (1 - fitting.TOLERANCE) * scores["affine"]


def test_a_trial_whose_body_makes_what_odometry_says_has_next_to_no_error():
    trial = walked(np.array([0.08, -0.02, 0.6]))
    trial.applied = trial.commanded = np.array([0.01, 0.0, 0.0])
    exact = Calibration(coefficients=((0, 0, 0, 0.08), (0, 0, 0, -0.02), (0, 0, 0, 0.6)))
    position, heading = trial.error(exact)
    # A period's mean of an arc lies inside it, and the two ends' lie apart: 0.05% of the way.
    assert position < 1e-3 * trial.distance and heading < 1e-9
    as_commanded = trial.error(Calibration.identity())  # 10 mm/s straight ahead
    assert as_commanded[0] > 0.5 * trial.distance and as_commanded[1] > 2.0


def test_a_zero_command_is_standing_still_whatever_the_model_learned():
    """At a zero command the engine rests the legs (quadgait.engine): no drift is counted,
    though the fit's constant term (a trot's steps in place) says the body moves."""
    drifting = Calibration(coefficients=((1, 0, 0, 0.08), (0, 1, 0, -0.02), (0, 0, 1, 0.6)))
    np.testing.assert_array_equal(drifting.velocity(np.zeros(3)), np.zeros(3))
    both = drifting.velocity(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]))
    np.testing.assert_allclose(both, [[0.0, 0.0, 0.0], [0.18, -0.02, 0.6]])


# The trials and the command


def test_trials_walked_in_worker_processes_are_the_trials_walked_here():
    trot = gait.resolve("ers210-trot", ERS210)
    kinds = ["composite"] * 4
    planned = trials.commands(ERS210, trot, kinds, np.random.default_rng(0))
    body = trials.variation(ERS210, 5)
    here = trials.run(ERS210, trot, kinds, planned, body, 1.5, batch=2, jobs=1)
    there = trials.run(ERS210, trot, kinds, planned, body, 1.5, batch=2, jobs=2)
    for a, b in zip(here, there, strict=True):
        np.testing.assert_array_equal(a.torso, b.torso)
        np.testing.assert_array_equal(a.applied, b.applied)


def test_composite_commands_combine_all_three_components_within_the_step_limits():
    trot = gait.resolve("ers210-trot", ERS210)
    chosen = trials.commands(ERS210, trot, ["composite"] * 50, np.random.default_rng(0))
    # Within the step limits: no longer than the largest command along its own direction (a
    # component may pass the largest along its axis alone: side_scale's ellipse lets a turn
    # with a sideways step take a longer stride than a turn alone).
    arrays = GaitArrays.of(ERS210, [trot])
    limits = step_limits(ERS210, arrays)
    for command in chosen:
        top = largest_command(arrays, limits, tuple(command / np.linalg.norm(command)))[0]
        assert np.linalg.norm(command) <= np.linalg.norm(top) * (1 + 1e-9)
    assert np.all(np.abs(chosen) > 0)
    assert np.all(chosen.min(axis=0) < 0) and np.all(chosen.max(axis=0) > 0)


TINY = ["--trials", "6", "--seconds", "1.5", "--held-out", "1", "--held-out-seconds", "1.5"]


def test_calibrate_writes_the_calibration_beside_the_gait_and_one_line_of_json(tmp_path, capsys):
    gait_file = tmp_path / "my-trot.yaml"
    shutil.copy(gait.PRESETS_DIR / "ers210-trot.yaml", gait_file)
    status = main(["calibrate", "--gait", str(gait_file), "--variation", "5", "--jobs", "1",
                   "--json", "--quiet", *TINY])  # fmt: skip
    assert status == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    summary = json.loads(out)
    assert summary["trials"] == 6
    for name in ("uncalibrated", "calibrated"):
        assert set(summary[name]) >= {"position_error_pct", "heading_error_deg_per_m"}
    assert set(summary["held_out"]) == {"straight", "sideways", "turning", "composite"}
    written = calibration.load(tmp_path / "my-trot.calibration.yaml")
    assert summary["output"] == str(tmp_path / "my-trot.calibration.yaml")
    assert (written.robot, written.gait, written.variation) == ("ers210", "ers210-trot", 5)
    assert written.floor_friction == trials.variation(ERS210, 5).floor_friction
    assert written.trials == 6


def test_calibrate_writes_to_output_with_a_figure_and_says_what_it_found(tmp_path, capsys):
    output, figure = tmp_path / "calib.yaml", tmp_path / "calib.png"
    # --jobs 1: walked here (worker processes' trials are the same: the test above).
    status = main(["calibrate", "--gait", "ers210-trot", "--floor-friction", "0.8", "-o",
                   str(output), "--plot", str(figure), "--jobs", "1", "--quiet",
                   *TINY])  # fmt: skip
    assert status == 0
    said = capsys.readouterr().out
    assert "model:" in said and "composite" in said and f"wrote {output}" in said
    assert calibration.load(output).floor_friction == 0.8
    assert figure.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("options", "said"),
    [
        (["--trials", "3"], "--trials must be at least 5"),
        (["--held-out", "0"], "--held-out must be at least 1"),
        (["--jobs", "0"], "--jobs must be at least 1"),
        # 1 s of settling and two of the shipped trot's periods (to 0.01 s)
        (
            ["--seconds", "1.2"],
            f"--seconds must be at least {1 + 2 * gait.resolve('ers210-trot').period:.2f} s",
        ),
        (["--held-out-seconds", "nan"], "--held-out-seconds must be at least"),
        (["--floor-friction", "-1"], "--floor-friction must be positive"),
        (["--variation", "-2"], "--variation must be a seed of 0 or more"),
        (["--gait", "no-such-gait"], "no-such-gait"),
    ],
)
def test_bad_options_are_refused_with_a_clear_message(options, said, capsys, tmp_path):
    status = main(["calibrate", "--gait", "ers210-trot", "-o", str(tmp_path / "c.yaml"),
                   "--quiet", *options])  # fmt: skip
    assert status == 2
    assert said in capsys.readouterr().err
    assert not (tmp_path / "c.yaml").exists()
