"""The `quadgait` command line: every subcommand works and bad input gives one clear error."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadgait import gait, kinematics, record, robots
from quadgait.cli import main


def run(capsys, *arguments: str) -> tuple[int, str, str]:
    status = main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_fk_prints_the_paw_as_json(capsys):
    status, out, _ = run(capsys, "fk", "--leg", "rr", "0.1", "0.2", "1.0", "--json")
    assert status == 0
    data = json.loads(out)
    leg = robots.load("ers210").legs["rr"]
    np.testing.assert_allclose(data["paw"], kinematics.forward(leg, [0.1, 0.2, 1.0]), atol=1e-8)
    assert data["within_limits"] is True


def test_fk_accepts_degrees(capsys):
    _, out, _ = run(capsys, "fk", "--degrees", "10", "20", "60", "--json")
    assert json.loads(out)["angles"] == pytest.approx(np.radians([10, 20, 60]).tolist())


def test_ik_gives_both_knee_branches_that_reach_the_point(capsys):
    status, out, _ = run(capsys, "ik", "--leg", "fl", "0.02", "0.013", "-0.09", "--json")
    assert status == 0
    solutions = json.loads(out)["solutions"]
    assert [s["knee"] for s in solutions] == [1, -1]
    leg = robots.load("ers210").legs["fl"]
    for solution in solutions:
        np.testing.assert_allclose(
            kinematics.forward(leg, solution["angles"]), [0.02, 0.013, -0.09], atol=1e-8
        )


def test_ik_on_the_go1(capsys):
    status, out, _ = run(capsys, "ik", "--robot", "go1", "--knee", "-1", "0", "0.08", "-0.3")
    assert status == 0 and "knee: -1" not in out  # printed as a list of solutions
    assert "'knee': -1" in out


def test_unreachable_point_is_one_clear_error(capsys):
    status, out, err = run(capsys, "ik", "0.3", "0", "0")
    assert status == 2
    assert out == ""
    assert err.startswith("quadgait: error: leg fl: paw (0.3000, 0.0000, 0.0000) m is out of reach")


@pytest.mark.parametrize(
    ("arguments", "said"),
    [
        (("walk", "--seconds", "-1"), "--seconds must be more than 0 s, got -1"),
        (("walk", "--seconds", "nan"), "--seconds must be more than 0 s, got nan"),
        (("walk", "--settle", "7"), "--settle must lie in 0 to --seconds (5 s), got 7"),
        (("preview", "--seconds", "0", "--video", "x.mp4"), "--seconds must be more than 0 s"),
    ],
)
def test_a_run_of_no_time_is_refused_naming_the_option(capsys, arguments, said):
    status, out, err = run(capsys, *arguments)
    assert status == 2 and out == ""
    assert err.startswith(f"quadgait: error: {said}"), err


def test_gait_show_reports_step_limits_and_largest_commands(capsys):
    status, out, _ = run(capsys, "gait", "show", "trot", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["gait"]["power_ratio"] == 0.4
    assert set(data["max_step_forward_m"]) == {"fl", "fr", "rl", "rr"}
    assert data["largest_command"]["forward_m_s"] > 0.05


def test_gait_show_reports_how_the_rate_limit_changes_the_path_at_top_speed(capsys, tmp_path):
    _, out, _ = run(capsys, "gait", "show", "trot", "--json")
    trot = json.loads(out)["commanded_at_largest_forward"]
    top = json.loads(out)["largest_command"]["forward_m_s"]
    assert trot["command"][0] == pytest.approx(top, abs=1e-5)
    assert max(trot["stance_departure_mm"].values()) < 0.01  # the trot's path is within limits
    assert trot["lift_height_mm"] == pytest.approx(trot["designed_lift_height_mm"], abs=0.01)
    path = tmp_path / "reach.yaml"
    reach = gait.preset("ers210-trot").replace(step_limit="reach", stroke="trapezoid")
    path.write_text(reach.to_yaml())
    _, out, _ = run(capsys, "gait", "show", str(path), "--json")
    assert min(json.loads(out)["commanded_at_largest_forward"]["stance_departure_mm"].values()) > 1
    _, out, _ = run(capsys, "gait", "show", str(path))
    assert "stance path departs from the designed one by at most (mm)" in out
    assert "lift height (mm)" in out


def test_gait_show_rejects_a_gait_outside_the_robots_ranges(capsys, tmp_path):
    path = tmp_path / "tall.yaml"
    trot = (gait.PRESETS_DIR / "trot.yaml").read_text()
    path.write_text(trot.replace("front_height: 0.110", "front_height: 0.200"))
    status, _, err = run(capsys, "gait", "show", str(path))
    assert status == 2
    assert "front_height (FH) = 0.2 m is outside the ers210 range 0.05 to 0.15 m" in err


def test_gait_show_prints_its_figures_rounded_and_json_gives_them_all(capsys):
    _, out, _ = run(capsys, "gait", "show", "ers210-trot")
    line = next(text for text in out.splitlines() if "largest_command" in text)
    numbers = re.findall(r"\d+\.\d+", line)
    assert numbers and all(len(number.split(".")[1]) <= 3 for number in numbers), line
    _, out, _ = run(capsys, "gait", "show", "ers210-trot", "--json")
    forward = json.loads(out)["largest_command"]["forward_m_s"]
    assert f"'forward_m_s': {round(forward, 3)}" in line and round(forward, 3) != forward


def quadgait(*arguments: str, cwd=None) -> subprocess.CompletedProcess:
    """The command as a person runs it, in its own process (a timeout: it must not serve)."""
    return subprocess.run(
        [sys.executable, "-m", "quadgait", *arguments],
        capture_output=True, text=True, timeout=60, cwd=cwd,
    )  # fmt: skip


def _naming_robot(path: Path, robot: str) -> Path:
    """A recording of a few standing frames that names `robot`."""
    settings = {"robot": robot, "frame": 0.008}
    recorder = record.Recorder(path, robots.load("ers210").joint_names, settings)
    for row in range(3):
        recorder.frame(0.008 * row, np.zeros(12), np.zeros(12), torso=np.r_[0, 0, 0.1, 1, 0, 0, 0])
    assert recorder.close().error is None
    return path


@pytest.mark.parametrize(
    "arguments, said",
    [
        (["studio", "--model", "ers999"], "unknown robot 'ers999'"),
        (["studio", "--gait", "typo.yaml"], "typo.yaml: no such file"),
        (["studio", "--gait", "go1-trot"], "gait 'go1-trot' does not suit ers210"),
        (["robot", "--robot", "ers999"], "unknown robot 'ers999'"),
        (["robot", "--gait", "typo.yaml"], "typo.yaml: no such file"),
        (["replay", "ERS999"], "unknown robot 'ers999'"),
        (["replay", "--physics", "ERS999"], "unknown robot 'ers999'"),
    ],
)
def test_a_bad_robot_or_gait_is_one_message_and_status_2(arguments, said, tmp_path):
    """As `walk` does: no traceback, no robot started, nothing served."""
    if "ERS999" in arguments:
        recording = str(_naming_robot(tmp_path / "ers999.mcap", "ers999"))
        arguments = [recording if word == "ERS999" else word for word in arguments]
    done = quadgait(*arguments, "--port", "0", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"quadgait: error: {said}"), done.stderr
    assert "Traceback" not in done.stderr and "did not start" not in done.stderr
    assert "listening" not in done.stdout and "starting" not in done.stdout


def test_gait_list_names_every_preset(capsys):
    _, out, _ = run(capsys, "gait", "list")
    for name in ("walk", "trot", "pace", "bound", "gallop"):
        assert name in out


@pytest.mark.parametrize("figure", ["timing", "stroke", "steps"])
def test_plot_writes_a_png(capsys, tmp_path, figure):
    output = tmp_path / f"{figure}.png"
    status, _, _ = run(capsys, "plot", figure, "--gait", "walk", "--vx", "0.05", "-o", str(output))
    assert status == 0
    assert output.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_runs_the_engine_and_writes_the_figures(capsys, tmp_path):
    status, out, _ = run(capsys, "demo", "--seconds", "0.5", "--out", str(tmp_path))
    assert status == 0
    assert "ran 62 motion frames of 8 ms" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "trot-steps.png",
        "trot-stroke.png",
        "trot-timing.png",
    ]


def test_no_subcommand_prints_help(capsys):
    status, out, _ = run(capsys)
    assert status == 0 and "COMMAND" in out
