"""Fixtures every test module may use: the studio's browser tests' robot, Chromium and page;
and which tests must run on one pytest-xdist worker.

`make test` runs the suite on several workers (pyproject's `-n … --dist loadgroup`). Each worker
has its own module fixtures, so the tests of a module that share its simulated robot with its
studio (`running`, `gated`) or its Chromium (`browser`) are one group, run by one worker: one
Chromium, one robot and studio per module, as without xdist, while two such modules may run
side by side. Every other test may run beside any other: each makes its own robot, files
(tmp_path) and ports (port 0), talks only to loopback, and waits for what it needs without
timing it (a loaded machine is slow, not wrong).
"""

import pytest

from studio_browser import browser, page, running  # noqa: F401 - fixtures, by name

SHARED = {"browser", "running", "gated"}
"""A module's fixtures of one Chromium, or one robot and studio, that its tests share."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        if SHARED & set(item.fixturenames):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    # The groups first (the longest to run, a minute or more each), the single tests after:
    # xdist hands them out in this order, and short tests left for the end keep both workers
    # busy to the last. (A stable sort: each module's tests keep their order.)
    items.sort(key=lambda item: not SHARED & set(item.fixturenames))
