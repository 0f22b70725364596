"""Fixtures every test module may use: the studio's browser tests' robot, Chromium and page."""

from studio_browser import browser, page, running  # noqa: F401 - fixtures, by name
