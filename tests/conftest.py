"""Fixtures every test module may use: the studio's browser tests' robot, Chromium and page;
and which tests must run on one pytest-xdist worker.

`make test` runs the suite on two workers (pyproject's `-n 2 --dist loadgroup`). Each worker
has its own module and session fixtures, so the tests that share a simulated robot with its
studio (`running`, `gated`) or Chromium (`browser`) are one group, run by one worker: one
Chromium, one robot and studio per module, as when run without xdist. Every other test may run
beside any other: each makes its own robot, files (tmp_path) and ports (port 0), talks only to
loopback, and waits for what it needs without timing it (a loaded machine is slow, not wrong).
"""

import pytest

from studio_browser import browser, page, running  # noqa: F401 - fixtures, by name

SHARED = {"browser", "running", "gated"}
"""Fixtures of one Chromium or one robot and studio that several tests share."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        if SHARED & set(item.fixturenames):
            item.add_marker(pytest.mark.xdist_group("browser"))
