"""Search for a fast, robust semi-dynamic trot for the simulated ERS-210.

Run:  .venv/bin/python bench/search_trot.py --budget 600 [--minutes 40] [--seed 0]

Every candidate is a trot (α = 0.5, φ = 0). For each one, `largest_command` gives the largest
command the step limits allow in each of four directions (forward, backward, sideways to the
right, turn clockwise: the CLI's `--max`), and one `walk_batch` call runs all 4 directions × the
4 `ROBUST_CONDITIONS` (physics step 2 and 1 ms × floor friction 0.8 and 1.0). Each direction
scores the worst measured speed in the commanded direction over the conditions, divided by the
paper's figure (224 mm/s forward and backward, 200 mm/s sideways, 2.2 rad/s turning); a fall or
a roll or pitch beyond 15° scores 0. A candidate's score is the least of its four direction
scores (plus 0.05 × their mean, to break ties).

Search:
1. screen: random gaits, scored first by their step-limit potential (the least ratio of the
   `--max` command to the target: a cheap upper bound of sorts, as measured speeds are rarely
   above the commanded ones); the best few are simulated.
2. refine: CMA-ES (written here, numpy only) in normalised parameter space, one run per stroke
   shape among the best screened ones, candidates whose potential cannot beat the best measured
   score skip the simulation.

Only the public API is used: nothing in the robot file or the simulator is changed. The log of
every simulated candidate goes to bench/search_trot.log.jsonl (or --log).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from quadgait import gait as G
from quadgait import walk as W
from quadgait.gait import GaitError
from quadgait.robots import load
from quadgait.sim.model import Variation
from quadgait.sim.run import ROBUST_CONDITIONS, walk_batch, worst

TARGETS = {"forward": 0.224, "backward": 0.224, "sideways": 0.200, "turn": 2.2}
AXIS = {"forward": 0, "backward": 0, "sideways": 1, "turn": 2}
TILT = math.radians(15.0)
SHAPES = ("rectangle", "hermite", "half_ellipse", "bezier")

# Normalised parameter vector u in [0, 1]^10 -> gait fields.
NAMES = ("ffx", "ffy", "bfx", "bfy", "height", "tilt", "beta", "period", "flift", "blift")
LOW = np.array([-0.06, -0.02, -0.06, -0.02, 0.06, -0.025, 0.25, math.log(0.12), 0.0, 0.0])
HIGH = np.array([0.06, 0.05, 0.06, 0.05, 0.15, 0.025, 0.80, math.log(1.2), 0.035, 0.035])


def to_gait(base: G.Gait, u: np.ndarray, shape: str) -> G.Gait:
    p = LOW + np.clip(u, 0, 1) * (HIGH - LOW)
    fh = float(np.clip(p[4] + p[5] / 2, 0.05, 0.15))
    bh = float(np.clip(p[4] - p[5] / 2, 0.05, 0.15))
    return base.replace(
        name="ers210-trot",
        front_foot=(round(float(p[0]), 4), round(float(p[1]), 4)),
        back_foot=(round(float(p[2]), 4), round(float(p[3]), 4)),
        front_height=round(fh, 4),
        back_height=round(bh, 4),
        power_ratio=round(float(p[6]), 3),
        period=round(float(math.exp(p[7])), 3),
        stroke=shape,
        front_lift=round(float(p[8]), 4),
        back_lift=round(float(p[9]), 4),
        left_right_phase=0.5,
        diagonal_phase=0.0,
    )


def from_gait(gait: G.Gait) -> np.ndarray:
    p = np.array(
        [
            *gait.front_foot,
            *gait.back_foot,
            (gait.front_height + gait.back_height) / 2,
            gait.front_height - gait.back_height,
            gait.power_ratio,
            math.log(gait.period),
            gait.front_lift,
            gait.back_lift,
        ]
    )
    return np.clip((p - LOW) / (HIGH - LOW), 0, 1)


class Evaluator:
    def __init__(self, robot, seconds: float, settle: float, log: Path) -> None:
        self.robot = robot
        self.seconds = seconds
        self.settle = settle
        self.log = log.open("a")
        self.simulated = 0
        self.best_score = -1.0
        self.best: dict | None = None
        self.started = time.time()

    def commands(self, gaits: list[G.Gait]) -> tuple[np.ndarray, np.ndarray]:
        """(N, 4 directions, 3) `--max` commands and (N,) step-limit potential (0: stuck)."""
        arrays = W.GaitArrays.of(self.robot, gaits)
        limits = W.step_limits(self.robot, arrays)
        stuck = (limits.length.max(-1) == 0).any(-1)
        commands = np.stack(
            [W.largest_command(arrays, limits, d) for d in TARGETS], axis=1
        )  # (N, 4, 3)
        potential = np.full(len(gaits), np.inf)
        for k, (d, target) in enumerate(TARGETS.items()):
            potential = np.minimum(potential, np.abs(commands[:, k, AXIS[d]]) / target)
        potential[stuck] = 0.0
        potential[~np.isfinite(potential)] = 0.0
        return commands, potential

    def simulate(self, gaits: list[G.Gait], commands: np.ndarray, tag: str) -> list[dict]:
        """Run 4 directions × 4 conditions per gait in one batch; a record per gait."""
        run_gaits, run_commands, variations = [], [], []
        for gait, cmd in zip(gaits, commands, strict=True):
            for k in range(len(TARGETS)):
                for timestep, friction in ROBUST_CONDITIONS:
                    run_gaits.append(gait)
                    run_commands.append(cmd[k])
                    variations.append(Variation(timestep=timestep, floor_friction=friction))
        try:
            results, _ = walk_batch(
                self.robot,
                run_gaits,
                run_commands,
                self.seconds,
                self.settle,
                variations,
                threads=1,
            )
        except GaitError:
            if len(gaits) == 1:
                return [self._record(gaits[0], commands[0], None, tag)]
            return [
                r
                for g, c in zip(gaits, commands, strict=True)
                for r in self.simulate([g], c[None], tag)
            ]
        per = len(TARGETS) * len(ROBUST_CONDITIONS)
        return [
            self._record(gait, commands[i], results[i * per : (i + 1) * per], tag)
            for i, gait in enumerate(gaits)
        ]

    def _record(self, gait, commands, results, tag) -> dict:
        self.simulated += 1
        record = {"tag": tag, "gait": gait.model_dump(mode="json"), "score": 0.0, "dirs": {}}
        if results is None:
            record["error"] = "GaitError"
            record["score"] = -1.0
        else:
            n = len(ROBUST_CONDITIONS)
            ratios = []
            for k, (d, target) in enumerate(TARGETS.items()):
                w = worst(results[k * n : (k + 1) * n], commands[k])
                axis = AXIS[d]
                sign = np.sign(commands[k][axis])
                measured = [w.vx, w.vy, w.wz][axis] * sign
                ok = (not w.fell) and w.roll_max <= TILT and w.pitch_max <= TILT
                ratio = measured / target if ok else 0.0
                ratios.append(max(ratio, 0.0))
                record["dirs"][d] = {
                    "commanded": float(abs(commands[k][axis])),
                    "measured": float(measured),
                    "ratio": float(ratio),
                    "fell": w.fell,
                    "roll_max": round(w.roll_max, 4),
                    "pitch_max": round(w.pitch_max, 4),
                    "slip": round(w.slip, 4),
                    "joint_speed_over_limit": round(w.joint_speed_over_limit, 3),
                    "torque_p99_max": round(max(w.torque_p99), 3),
                    "torque_saturated_joints": int(
                        np.sum(np.array(w.torque_p99) >= 0.98 * np.array(w.torque_limit))
                    ),
                }
            record["min_ratio"] = float(min(ratios))
            record["score"] = float(min(ratios) + 0.05 * np.mean(ratios))
        record["elapsed_s"] = round(time.time() - self.started, 1)
        self.log.write(json.dumps(record) + "\n")
        self.log.flush()
        if record["score"] > self.best_score:
            self.best_score = record["score"]
            self.best = record
            self.report(record, "NEW BEST")
        return record

    def report(self, record: dict, label: str) -> None:
        g = record["gait"]
        dirs = " ".join(
            f"{d[:4]} {v['measured']:.3f}/{v['commanded']:.3f}{'F' if v['ratio'] == 0 else ''}"
            for d, v in record["dirs"].items()
        )
        print(
            f"[{record['elapsed_s']:7.1f}s #{self.simulated}] {label} score {record['score']:.3f} "
            f"(min {record.get('min_ratio', 0):.3f}) {dirs} | ff {g['front_foot']} bf "
            f"{g['back_foot']} FH {g['front_height']} BH {g['back_height']} β "
            f"{g['power_ratio']} T {g['period']} {g['stroke']} lift {g['front_lift']}/"
            f"{g['back_lift']}",
            flush=True,
        )


def cma_es(ev: Evaluator, base, shape, x0, sigma, budget, deadline, rng, batch=6) -> None:
    """A plain (μ/μ_w, λ)-CMA-ES on the normalised vector; maximises the score."""
    n = len(x0)
    lam = 4 + int(3 * math.log(n))  # 10 for n = 10
    mu = lam // 2
    weights = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    weights /= weights.sum()
    mueff = 1 / np.sum(weights**2)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    cs = (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chin = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    mean = np.array(x0, dtype=float)
    C = np.eye(n)
    pc = np.zeros(n)
    ps = np.zeros(n)
    used = 0
    generation = 0
    while used < budget and time.time() < deadline:
        generation += 1
        eigval, B = np.linalg.eigh(C)
        D = np.sqrt(np.maximum(eigval, 1e-20))
        z = rng.standard_normal((lam, n))
        y = z @ np.diag(D) @ B.T
        x = mean + sigma * y
        u = np.clip(x, 0, 1)
        gaits = [to_gait(base, ui, shape) for ui in u]
        commands, potential = ev.commands(gaits)
        fitness = 0.5 * potential - 1.0 * (potential == 0)  # unsimulated: below any real score
        todo = [i for i in range(lam) if potential[i] > 0 and potential[i] >= 0.9 * ev.best_score]
        for start in range(0, len(todo), batch):
            chunk = todo[start : start + batch]
            records = ev.simulate([gaits[i] for i in chunk], commands[chunk], f"cma-{shape}")
            for i, r in zip(chunk, records, strict=True):
                fitness[i] = r["score"]
        used += len(todo)
        # Penalise leaving the box, so the mean stays inside.
        fitness = fitness - 0.1 * np.sum((x - u) ** 2, axis=1)
        order = np.argsort(-fitness)
        old = mean
        mean = np.sum(weights[:, None] * x[order[:mu]], axis=0)
        step = (mean - old) / sigma
        invsqrt = B @ np.diag(1 / D) @ B.T
        ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * invsqrt @ step
        hsig = np.linalg.norm(ps) / math.sqrt(1 - (1 - cs) ** (2 * generation)) / chin < 1.4 + 2 / (
            n + 1
        )
        pc = (1 - cc) * pc + hsig * math.sqrt(cc * (2 - cc) * mueff) * step
        artmp = (x[order[:mu]] - old) / sigma
        C = (
            (1 - c1 - cmu) * C
            + c1 * (np.outer(pc, pc) + (1 - hsig) * cc * (2 - cc) * C)
            + cmu * artmp.T @ np.diag(weights) @ artmp
        )
        sigma *= math.exp((cs / damps) * (np.linalg.norm(ps) / chin - 1))
        sigma = float(np.clip(sigma, 0.005, 0.5))
        print(
            f"  cma {shape} gen {generation}: simulated {len(todo)}/{lam}, best of gen "
            f"{fitness[order[0]]:.3f}, σ {sigma:.3f}, overall best {ev.best_score:.3f}",
            flush=True,
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=400, help="simulated candidates at most")
    parser.add_argument("--minutes", type=float, default=40.0, help="wall-time limit")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--screen", type=int, default=3000, help="random gaits to screen")
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--settle", type=float, default=1.0)
    parser.add_argument("--log", type=Path, default=Path(__file__).with_suffix(".log.jsonl"))
    parser.add_argument("--start", type=Path, help="a gait file to start the CMA runs from")
    parser.add_argument("--sigma", type=float, default=0.15, help="CMA's first step size")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    robot = load("ers210")
    base = G.preset("trot")
    ev = Evaluator(robot, args.seconds, args.settle, args.log)
    deadline = ev.started + 60 * args.minutes
    budget = args.budget

    # Phase 1: screen random gaits by their step-limit potential; simulate the best.
    pool: list[tuple[float, np.ndarray, str, G.Gait, np.ndarray]] = []
    seeds = [G.preset("trot")] + ([G.load(args.start)] if args.start else [])
    for seed_gait in seeds:
        u = from_gait(seed_gait)
        gait = to_gait(base, u, str(seed_gait.stroke))
        cmd, pot = ev.commands([gait])
        pool.append((float(pot[0]), u, str(seed_gait.stroke), gait, cmd[0]))
    chunk = 250
    screened = 0
    while screened < args.screen and time.time() < deadline - 0.7 * 60 * args.minutes:
        u = rng.uniform(0, 1, (chunk, len(NAMES)))
        u[:, 8:10] **= 2  # favour low lifts: high lifts rarely fit the joint speed limits
        shapes = rng.choice(SHAPES, chunk)
        gaits = [to_gait(base, ui, str(s)) for ui, s in zip(u, shapes, strict=True)]
        cmd, pot = ev.commands(gaits)
        for i in np.flatnonzero(pot > 0):
            pool.append((float(pot[i]), u[i], str(shapes[i]), gaits[i], cmd[i]))
        screened += chunk
        pool.sort(key=lambda item: -item[0])
        pool = pool[:200]
        print(
            f"screened {screened}: {int(np.sum(pot > 0))}/{chunk} can step; best potentials "
            f"{[round(p[0], 3) for p in pool[:5]]}",
            flush=True,
        )
    top = pool[: max(1, min(30, budget // 5))]
    if args.start:  # continuing: only the start gait's shape is refined
        top = [pool[-1]]
    print(f"simulating the {len(top)} best screened gaits", flush=True)
    starts: dict[str, tuple[float, np.ndarray]] = {}
    for start in range(0, len(top), 6):
        part = top[start : start + 6]
        records = ev.simulate([p[3] for p in part], np.stack([p[4] for p in part]), "screen")
        for p, r in zip(part, records, strict=True):
            if p[2] not in starts or r["score"] > starts[p[2]][0]:
                starts[p[2]] = (r["score"], p[1])
    budget -= len(top)

    # Phase 2: CMA-ES from the best measured gait of each stroke shape (best shapes first).
    if args.start:
        g = G.load(args.start)
        starts[str(g.stroke)] = (1e9, from_gait(g))
    order = sorted(starts.items(), key=lambda kv: -kv[1][0])
    print("CMA starts:", [(k, round(v[0], 3)) for k, v in order], flush=True)
    # The best shape gets 60% of what is left, the runner-up the rest.
    shares = [0.6, 0.4] if len(order) > 1 else [1.0]
    total = budget
    for (shape, (_, u0)), share in zip(order, shares, strict=False):
        remaining = max(0.0, deadline - time.time())
        run_deadline = deadline if share == shares[-1] else time.time() + remaining * share
        cma_es(ev, base, shape, u0, args.sigma, int(total * share), run_deadline, rng)
    best = ev.best
    print("\nBEST", json.dumps(best, indent=1) if best else None)
    print(f"search took {time.time() - ev.started:.0f} s, {ev.simulated} candidates simulated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
