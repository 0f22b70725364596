"""What the studio shows, without a browser: the floor under the robot, the figures' axes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from quadgait.studio.scene import Floor


class _Scene:
    """Stands in for viser's scene: keeps the grid's settings and position."""

    def add_grid(self, name: str, **settings) -> SimpleNamespace:
        self.grid = SimpleNamespace(name=name, **settings)
        return self.grid


def _floor() -> tuple[Floor, SimpleNamespace]:
    scene = _Scene()
    return Floor(SimpleNamespace(scene=scene)), scene.grid


@pytest.mark.parametrize("heading", [0.0, 0.7, 2.5])
def test_the_floor_stays_under_a_robot_walking_far_away(heading) -> None:
    floor, grid = _floor()
    direction = np.array([np.cos(heading), np.sin(heading)])
    moves = 0
    for step in range(2001):  # 10 m in 5 mm steps: 100 s at 0.1 m/s
        body = step * 0.005 * direction
        before = grid.position
        floor.follow(np.array([*body, 0.1]))
        moves += grid.position != before
        centre = np.array(grid.position[:2])
        # The body is never farther from the grid's centre than half a section each way...
        assert np.all(np.abs(body - centre) <= Floor.SECTION / 2 + 1e-9)
        # ...so the floor reaches out at least 1.8 m all round it.
        assert np.all(np.abs(body - centre) + 1.8 <= Floor.SIZE / 2)
        # Moved by whole sections: every line lies where a line lay.
        np.testing.assert_allclose(np.round(centre / Floor.SECTION) * Floor.SECTION, centre)
        assert grid.position[2] == 0.0
    assert moves <= 2 * 10.0 / Floor.SECTION + 2  # once a section crossed, not every frame


def test_a_floor_under_a_standing_robot_does_not_move() -> None:
    floor, grid = _floor()
    first = grid.position
    for wobble in np.linspace(-0.1, 0.1, 50):
        floor.follow(np.array([wobble, -wobble, 0.1]))
    assert grid.position == first == (0.0, 0.0, 0.0)
    assert (grid.width, grid.height, grid.cell_size) == (Floor.SIZE, Floor.SIZE, Floor.CELL)
    sections = Floor.SECTION / Floor.CELL  # a section is whole cells
    assert abs(sections - round(sections)) < 1e-9
