"""``armgym speed derivatives``: the analytic derivatives of inverse and forward dynamics against
Pinocchio's (``computeRNEADerivatives``, ``computeABADerivatives``), one state per call from Python
(Pinocchio has no batched or parallel derivatives; its loop is its best) and at batch 4096
(armgym's compiled batch on every core against that loop), for each robot exported to URDF without
rotors and friction (which Pinocchio cannot hold), in interleaved rounds
(:mod:`armgym.benchmarks.rounds`): each round times both on every case in alternating blocks, the
fastest block of each counting, and the ratio (armgym states/s over Pinocchio's) is taken per round.
"""

from __future__ import annotations

import functools

import numpy as np

from armgym.benchmarks.rounds import format_spread, spread
from armgym.benchmarks.speed_urdf import _paired
from armgym.benchmarks.tables import markdown_table
from armgym.dynamics import load_robot, to_urdf
from armgym.dynamics.derivatives import forward_dynamics_derivatives, inverse_dynamics_derivatives

OPERATIONS = {
    "inverse_dynamics_derivatives": (inverse_dynamics_derivatives, "computeRNEADerivatives"),
    "forward_dynamics_derivatives": (forward_dynamics_derivatives, "computeABADerivatives"),
}


def _pinocchio_loop(pm, data, fn, Q, V, X):
    def run():
        for i in range(len(Q)):
            fn(pm, data, Q[i], V[i], X[i])

    return run


def run(
    robots: list[str], batches: tuple[int, ...] = (1, 4096), rounds: int = 5, seconds: float = 0.3
) -> list[dict[str, object]]:
    """One row per (robot, operation, batch): armgym's and Pinocchio's states per second (median
    over the rounds) and the per-round ratios. Pinocchio's loop at a batch of 4096 is timed on 256
    states (its cost per state does not depend on the batch)."""
    import pinocchio as pin
    from tqdm import tqdm

    rows = []
    for name in tqdm(robots, desc="speed derivatives", unit="robot"):
        model = load_robot(name).without_rotor_inertia().without_friction()
        pm = pin.buildModelFromXML(to_urdf(model))
        pm.gravity.linear = np.asarray(model.gravity, float)
        data = pm.createData()
        for op, (ours, theirs) in OPERATIONS.items():
            for N in batches:
                rng = np.random.default_rng(0)
                Q = rng.uniform(-1, 1, (N, model.n))
                V, X = rng.normal(size=(N, model.n)), rng.normal(size=(N, model.n))
                args = (Q[0], V[0], X[0]) if N == 1 else (Q, V, X)
                a = functools.partial(ours, model, *args)
                M = min(N, 256)
                b = _pinocchio_loop(pm, data, getattr(pin, theirs), Q[:M], V[:M], X[:M])
                ra, rb = [], []
                for _ in range(rounds):
                    ta, tb = _paired(a, b, seconds)
                    ra.append(N / ta)
                    rb.append(M / tb)
                rows.append(
                    {
                        "robot": name,
                        "operation": op,
                        "batch": N,
                        "armgym": spread(ra)[0],
                        "peer": f"pinocchio {theirs} (loop)",
                        "peer_rate": spread(rb)[0],
                        "ratios": (np.array(ra) / np.array(rb)).tolist(),
                    }
                )
    return rows


def format_table(rows: list[dict[str, object]]) -> str:
    header = ["robot", "operation", "batch", "armgym states/s", "peer", "peer states/s", "ratio"]
    cells = [
        [
            r["robot"],
            r["operation"],
            r["batch"],
            f"{r['armgym']:,.0f}",
            r["peer"],
            f"{r['peer_rate']:,.0f}",
            format_spread(r["ratios"]),
        ]
        for r in rows
    ]
    return markdown_table(header, cells, left=2)


def target_report(rows: list[dict[str, object]]) -> str:
    """The issue sets no target for the derivatives: the ratios, said plainly."""
    return "\n".join(
        f"{r['robot']} {r['operation']} at batch {r['batch']}: {format_spread(r['ratios'])} {r['peer']}"
        for r in rows
    )
