"""``armgym speed urdf``: what a URDF import costs. Each library robot is exported with
:func:`armgym.dynamics.to_urdf` and loaded back (convention ``general``: a rigid origin transform per
joint instead of DH's a and alpha); both models' batched forward dynamics are timed in interleaved
rounds in one process, each round in alternating blocks (the fastest block of each counts), and the
ratio (imported / DH time per state) is reported per round.
"""

from __future__ import annotations

import functools
import tempfile
from pathlib import Path

import numpy as np

from armgym.benchmarks.rounds import format_spread, in_turns, spread, verdict
from armgym.benchmarks.tables import markdown_table
from armgym.dynamics import RobotModel, forward_dynamics, load_robot, to_urdf

#: the issue's target: an imported model's forward dynamics at 4096 costs at most this times the
#: DH kernel's, per state, in every round
TARGET = 1.3


def imported(model: RobotModel) -> RobotModel:
    """``model`` exported to URDF and loaded back (rotor spin inertia, which URDF cannot hold,
    left out of both: compare against ``model.without_rotor_inertia()``)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{model.name}.urdf"
        path.write_text(to_urdf(model))
        return load_robot(path).replace(gravity=model.gravity)


def _paired(fn_a, fn_b, seconds: float, blocks: int = 10) -> tuple[float, float]:
    """Seconds per call of ``fn_a`` and ``fn_b``, timed in alternating blocks (a b a b ...) of about
    ``seconds / (2 blocks)`` each (:func:`~armgym.benchmarks.rounds.in_turns`); the fastest block
    of each, which a busy spell of the machine cannot make look faster."""
    a, b = in_turns([fn_a, fn_b], seconds / (2 * blocks), blocks)
    return a, b


def run(
    robots: list[str], batch: int = 4096, rounds: int = 5, seconds: float = 0.3
) -> list[dict[str, object]]:
    """One row per robot: ns per state of the DH and the imported model's forward dynamics (median
    over ``rounds`` interleaved rounds) and the ratio of each round."""
    from tqdm import tqdm

    rows = []
    for name in tqdm(robots, desc="speed urdf", unit="robot"):
        # URDF keeps neither rotor spin inertia nor (as to_urdf writes it) friction: the DH model
        # without them is the same dynamics, and Coulomb friction's stick-slip test costs time
        dh = load_robot(name).without_rotor_inertia().without_friction()
        gen = imported(dh)
        rng = np.random.default_rng(0)
        q = rng.uniform(-1, 1, (batch, dh.n))
        qd, tau = rng.normal(size=(batch, dh.n)), rng.normal(size=(batch, dh.n))
        t_dh, t_gen = [], []
        calls = [functools.partial(forward_dynamics, model, q, qd, tau) for model in (dh, gen)]
        for _ in range(rounds):
            a, b = _paired(*calls, seconds)
            t_dh.append(a / batch)
            t_gen.append(b / batch)
        rows.append(
            {
                "robot": name,
                "DH ns/state": 1e9 * spread(t_dh)[0],
                "imported ns/state": 1e9 * spread(t_gen)[0],
                "ratios": (np.array(t_gen) / np.array(t_dh)).tolist(),
            }
        )
    return rows


def format_table(rows: list[dict[str, object]]) -> str:
    header = ["robot", "DH ns/state", "imported ns/state", "imported / DH (median [min, max])"]
    cells = [
        [r["robot"], f"{r['DH ns/state']:.0f}", f"{r['imported ns/state']:.0f}", format_spread(r["ratios"])]
        for r in rows
    ]
    return markdown_table(header, cells, left=1)


def target_report(rows: list[dict[str, object]]) -> str:
    return "\n".join(
        f"target imported forward dynamics <= {TARGET}x DH in every round: {r['robot']} "
        f"{format_spread(r['ratios'])} {verdict(r['ratios'], TARGET, at_most=True)}"
        for r in rows
    )
