"""Secrets stay off the command line: every command that takes the robot's token also takes it
from $QUADGAIT_TOKEN and from a `--token-file` only its owner may read (`--token` still works,
and warns that the process list shows it); the studio's page secret comes from `--secret-file`
or $QUADGAIT_STUDIO_SECRET. `quadgait.cli.options` reads them all, in one place.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from quadgait.cli import main, options
from quadgait.link import RobotClient, RobotError
from quadgait.studio import launch

TOKEN = "robot-token-0123456789"
SECRET = "studio-secret-0123456789"
COMMANDS_WITH_A_TOKEN = ["robot", "studio"]
"""Every sub-command that takes the robot's token (tune and calibrate drive no robot)."""


def secret_file(tmp_path: Path, text: str, mode: int = 0o600, name: str = "secret") -> Path:
    path = tmp_path / name
    path.write_text(text + "\n")
    path.chmod(mode)
    return path


def token_of(*argv: str) -> str | None:
    parser = argparse.ArgumentParser()
    options.token_options(parser, "the robot's token")
    return options.token(parser.parse_args(argv))


@pytest.fixture
def no_secrets_around(monkeypatch):
    monkeypatch.delenv(options.TOKEN_VARIABLE, raising=False)
    monkeypatch.delenv(options.SECRET_VARIABLE, raising=False)
    return monkeypatch


# -- where a token comes from ---------------------------------------------------------------------


@pytest.mark.parametrize("command", COMMANDS_WITH_A_TOKEN)
def test_help_says_where_the_token_may_come_from(command, capsys) -> None:
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for named in ("--token-file", "$QUADGAIT_TOKEN", "--token", "chmod 600", "process list"):
        assert named in text, named


@pytest.mark.parametrize("command", ["studio", "replay"])
def test_help_says_where_the_pages_secret_may_come_from(command, capsys) -> None:
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--secret-file" in text and "$QUADGAIT_STUDIO_SECRET" in text


def test_the_token_comes_from_quadgait_token(no_secrets_around) -> None:
    assert token_of() is None
    no_secrets_around.setenv("QUADGAIT_TOKEN", TOKEN)
    assert token_of() == TOKEN


def test_a_token_file_only_its_owner_can_read_gives_its_one_line(no_secrets_around, tmp_path):
    no_secrets_around.setenv("QUADGAIT_TOKEN", "from-the-environment")
    assert token_of("--token-file", str(secret_file(tmp_path, f"  {TOKEN} "))) == TOKEN


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o620, 0o606])
def test_a_token_file_others_may_read_or_change_is_refused(tmp_path, mode) -> None:
    path = secret_file(tmp_path, TOKEN, mode)
    with pytest.raises(ValueError, match=f"others on this machine.*chmod 600 {path}") as refused:
        token_of("--token-file", str(path))
    assert TOKEN not in str(refused.value)


@pytest.mark.parametrize(
    ("text", "expected"), [("", "is empty"), ("one\ntwo", "more than one line")]
)
def test_a_token_file_must_hold_one_line(tmp_path, text, expected) -> None:
    with pytest.raises(ValueError, match=expected):
        token_of("--token-file", str(secret_file(tmp_path, text)))


def test_a_missing_token_file_says_so(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"--token-file .*missing: No such file"):
        token_of("--token-file", str(tmp_path / "missing"))


def test_a_token_on_the_command_line_works_and_warns_that_others_see_it(capsys) -> None:
    assert token_of("--token", TOKEN) == TOKEN
    warning = capsys.readouterr().err
    assert warning.startswith("quadgait: warning: ")
    assert "every user of this machine" in warning and "--token-file" in warning
    assert TOKEN not in warning


def test_a_token_given_twice_is_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match="--token-file or --token, not both"):
        token_of("--token", TOKEN, "--token-file", str(secret_file(tmp_path, TOKEN)))


# -- the commands ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("command", "option"),
    [("robot", "--token-file"), ("studio", "--token-file"), ("studio", "--secret-file")],
)
def test_a_command_refuses_a_secret_file_others_can_read_before_it_starts(
    capsys, tmp_path, command, option
) -> None:
    path = secret_file(tmp_path, TOKEN, 0o644)
    assert main([command, option, str(path), "--port", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("quadgait: error: ") and "chmod 600" in captured.err
    assert "Traceback" not in captured.err and "starting" not in captured.out


def test_the_studio_takes_the_robots_token_and_its_pages_secret_from_files_or_the_environment(
    no_secrets_around, tmp_path
) -> None:
    asked = []
    no_secrets_around.setattr(launch, "run", lambda *given: asked.append(given))
    no_secrets_around.setenv("QUADGAIT_TOKEN", TOKEN)
    no_secrets_around.setenv("QUADGAIT_STUDIO_SECRET", SECRET)
    assert main(["studio", "--host", "0.0.0.0"]) == 0
    token_file = secret_file(tmp_path, "token-from-its-file", name="token")
    page_file = secret_file(tmp_path, "secret-from-its-file", name="page")
    assert main(["studio", "--token-file", str(token_file), "--secret-file", str(page_file)]) == 0
    (*_, token, _, secret, _), (*_, token_read, _, secret_read, _) = asked
    assert (token, secret) == (TOKEN, SECRET)
    assert (token_read, secret_read) == ("token-from-its-file", "secret-from-its-file")


def test_the_robot_asks_its_clients_for_the_token_in_quadgait_token(tmp_path) -> None:
    environment = {**os.environ, "QUADGAIT_TOKEN": TOKEN}
    command = [sys.executable, "-m", "quadgait", "robot", "--port", "0"]
    command += ["--gaits-dir", str(tmp_path), "--recordings-dir", str(tmp_path)]
    robot = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=environment
    )
    try:
        lines = []
        for line in robot.stdout:
            lines.append(line)
            found = launch.LISTENING.search(line)
            if found:
                break
        assert found, "".join(lines)
        port = int(found.group(2))
        refused = (RobotError, ConnectionError)  # the reply, or the close that follows it
        with pytest.raises(refused):
            RobotClient(port=port)
        with pytest.raises(refused):
            RobotClient(port=port, token="not-" + TOKEN)
        with RobotClient(port=port, token=TOKEN) as client:
            assert client.get_state()["frame"] >= 0
    finally:
        robot.terminate()
        robot.wait(timeout=20)
