"""Automatic gait tuning in simulation (`quadgait tune`).

* `quadgait.tune.space` — which gaits a search tries (YAML search spaces, shipped per robot).
* `quadgait.tune.objective` — how good a gait is, measured on many simulated robots.
* `quadgait.tune.study` — the Optuna study: storage, workers, resuming, the best so far.
* `quadgait.tune.policy_gradient` — Kohl & Stone's method, for comparison.
* `quadgait.tune.report` — the verification of the best gait, and the report beside it.
"""
