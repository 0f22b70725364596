"""How did UT Austin Villa learn their AIBO walk? Kohl & Stone's policy gradient (ICRA 2004).

Re-implemented from the paper's description, for a same-budget comparison with CMA-ES and
random search. A policy is a point π in the search space (here the unit cube). Each iteration
draws `population` (15) policies near π, each coordinate moved by +ε, 0 or −ε at random; once
all are scored, for every coordinate the mean score of the policies moved up (A+), not moved
(A0) and moved down (A−) gives an adjustment: 0 if A0 beats both, else A+ − A−. π moves by η
along the normalised adjustment vector. Kohl & Stone used 15 policies per iteration on three
robots, about 1000 field traversals in 3 hours, from < 150 to 291 mm/s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import optuna


class PolicyGradient:
    """Kohl & Stone's gradient estimate from random ±ε perturbations (unit-cube coordinates)."""

    def __init__(
        self,
        dimensions: int,
        epsilon: float = 0.05,
        step: float = 0.08,
        population: int = 15,
        seed: int = 0,
    ) -> None:
        self.policy = np.full(dimensions, 0.5)
        self.epsilon = epsilon
        self.step = step
        self.population = population
        self.rng = np.random.default_rng(seed)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []  # (signs, point) not yet asked
        self._asked: list[np.ndarray] = []  # signs of asked, not yet scored policies
        self._scored: list[tuple[np.ndarray, float]] = []

    def start_at(self, point: np.ndarray) -> None:
        self.policy = np.clip(np.asarray(point, dtype=float), 0.0, 1.0)

    def resume(self, space, trials: Sequence[optuna.trial.FrozenTrial], start: np.ndarray) -> None:
        """Continue from the best finished trial of a study (or the start gait if none)."""
        scored = [t for t in trials if t.value is not None and "gait" in t.user_attrs]
        if not scored:
            self.start_at(start)
            return
        best = max(scored, key=lambda t: t.value)
        self.start_at(
            np.array([p.unit(best.params[p.name]) for p in space.parameters], dtype=float)
        )

    def ask(self, count: int) -> list[np.ndarray]:
        """The next `count` policies to score (a new iteration's population when one is due)."""
        points = []
        for _ in range(count):
            if not self._pending:
                self._draw()
            signs, point = self._pending.pop(0)
            self._asked.append(signs)
            points.append(point)
        return points

    def _draw(self) -> None:
        for _ in range(self.population):
            signs = self.rng.integers(-1, 2, size=self.policy.shape)
            point = np.clip(self.policy + self.epsilon * signs, 0.0, 1.0)
            self._pending.append((signs, point))

    def tell(self, points: Sequence[np.ndarray | None], values: Sequence[float]) -> None:
        """Scores of the policies last asked, in order; π moves once a population is scored."""
        for _, value in zip(points, values, strict=True):
            self._scored.append((self._asked.pop(0), float(value)))
        while len(self._scored) >= self.population:
            batch, self._scored = (
                self._scored[: self.population],
                self._scored[self.population :],
            )
            self._update(batch)

    def _update(self, batch: Sequence[tuple[np.ndarray, float]]) -> None:
        signs = np.array([s for s, _ in batch])  # (population, dimensions)
        scores = np.array([v for _, v in batch])
        adjustment = np.zeros(self.policy.shape)
        for n in range(len(self.policy)):
            groups = [scores[signs[:, n] == sign] for sign in (1, 0, -1)]
            plus, zero, minus = (g.mean() if len(g) else np.nan for g in groups)
            if np.isnan(plus) or np.isnan(minus):
                continue
            if not np.isnan(zero) and zero > plus and zero > minus:
                continue
            adjustment[n] = plus - minus
        norm = np.linalg.norm(adjustment)
        if norm > 0:
            self.policy = np.clip(self.policy + self.step * adjustment / norm, 0.0, 1.0)
