"""``armgym speed growth``: how the cost of forward dynamics grows, per state, with the number of
joints n (2, 3, 6, 7 from the library and a 12-joint chain made here) at a batch of 4096, and with
the batch size (1 ... 65 536) on the PUMA 560, Pinocchio beside armgym at every point (``aba`` in a
Python loop, ``abaInParallel`` on all cores). Interleaved rounds; the medians are plotted
(log-log, ``growth.png``) and every round is written to ``growth.csv``.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from armgym.benchmarks.rounds import spread
from armgym.benchmarks.speed import _states, rates_in_turns
from armgym.dynamics import Link, RobotModel, forward_dynamics, load_robot, to_urdf

#: the library robots of the n sweep, and the batch sizes of the batch sweep
BY_N = ("two_link_planar", "anthropomorphic", "puma560", "panda")
BATCHES = (1, 4, 16, 64, 256, 1024, 4096, 16384, 65536)


def chain(n: int = 12) -> RobotModel:
    """A revolute chain made for the benchmark: alternating alpha = +-pi/2, a = d = 0.1 m, 1 kg
    links as uniform rods along x (com at -a/2), no rotors or friction."""
    m, L, r = 1.0, 0.1, 0.02
    inertia = np.diag([m * r * r / 2, m * (3 * r * r + L * L) / 12, m * (3 * r * r + L * L) / 12])
    links = tuple(
        Link(
            joint="revolute",
            a=L,
            alpha=(np.pi / 2) * (-1) ** i,
            d=L,
            theta=0.0,
            mass=m,
            com=np.array([-L / 2, 0.0, 0.0]),
            inertia=inertia,
            velocity_limit=3.0,
            torque_limit=100.0,
        )
        for i in range(n)
    )
    return RobotModel(name=f"chain{n}", links=links, source="armgym.benchmarks.speed_growth.chain")


def _pinocchio(model: RobotModel):
    import pinocchio as pin

    pm = pin.buildModelFromXML(to_urdf(model.without_rotor_inertia()))
    pm.gravity.linear = np.asarray(model.gravity, float)
    return pin, pm


def time_point(model: RobotModel, N: int, seconds: float) -> dict[str, float]:
    """States per second of forward dynamics at batch ``N``: armgym, Pinocchio's loop, and (N > 1)
    Pinocchio's ``abaInParallel``, timed in turns (:func:`~armgym.benchmarks.speed.rates_in_turns`)."""
    q, qd, _, tau = _states(model, N)
    args = (q[0], qd[0], tau[0]) if N == 1 else (q, qd, tau)
    jobs = {"armgym": lambda: forward_dynamics(model, *args)}
    try:
        pin, pm = _pinocchio(model)
    except ImportError:
        pin = None
    if pin is not None:
        data = pm.createData()
        peer = model.without_rotor_inertia()
        q, qd, _, tau = _states(peer, N)
        Qc, Vc, Tc = (np.ascontiguousarray(x) for x in (q, qd, tau))

        def loop():
            for i in range(N):
                pin.aba(pm, data, Qc[i], Vc[i], Tc[i])

        jobs["pinocchio aba (loop)"] = loop
        if N > 1:
            threads = os.cpu_count() or 1
            pool = pin.ModelPool(pm, threads)
            QT, VT, TT = (np.asfortranarray(x.T) for x in (q, qd, tau))
            res = np.zeros((pm.nv, N), order="F")
            jobs["pinocchio abaInParallel"] = lambda: pin.abaInParallel(threads, pool, QT, VT, TT, res)
    rates = rates_in_turns([(fn, N) for fn in jobs.values()], seconds)
    return dict(zip(jobs, rates, strict=True))


def run(seconds: float = 0.2, rounds: int = 3, batches: tuple[int, ...] = BATCHES) -> list[dict[str, object]]:
    """One row per (sweep, model, n, batch, implementation, round) with the states per second."""
    from tqdm import tqdm

    models = [load_robot(name) for name in BY_N] + [chain(12)]
    puma = load_robot("puma560")
    rows: list[dict[str, object]] = []
    for r in tqdm(range(rounds), desc="speed growth", unit="round"):
        for m in models:
            for impl, rate in time_point(m, 4096, seconds).items():
                rows.append(
                    {
                        "sweep": "n",
                        "robot": m.name,
                        "n": m.n,
                        "batch": 4096,
                        "impl": impl,
                        "round": r,
                        "rate": rate,
                    }
                )
        for N in batches:
            for impl, rate in time_point(puma, N, seconds).items():
                rows.append(
                    {
                        "sweep": "batch",
                        "robot": "puma560",
                        "n": 6,
                        "batch": N,
                        "impl": impl,
                        "round": r,
                        "rate": rate,
                    }
                )
    return rows


def medians(rows: list[dict[str, object]], sweep: str) -> dict[str, tuple[list[int], list[float]]]:
    """impl -> (x, median ns per state) of one sweep, x = n or the batch size."""
    key = "n" if sweep == "n" else "batch"
    out: dict[str, tuple[list[int], list[float]]] = {}
    for impl in dict.fromkeys(r["impl"] for r in rows if r["sweep"] == sweep):
        xs = sorted({r[key] for r in rows if r["sweep"] == sweep and r["impl"] == impl})
        ys = [
            1e9
            / spread([r["rate"] for r in rows if r["sweep"] == sweep and r["impl"] == impl and r[key] == x])[
                0
            ]
            for x in xs
        ]
        out[str(impl)] = (xs, ys)
    return out


def format_table(rows: list[dict[str, object]]) -> str:
    from armgym.benchmarks.tables import markdown_table

    lines = []
    for sweep, label in (("n", "joints n (batch 4096)"), ("batch", "batch size (PUMA 560)")):
        med = medians(rows, sweep)
        xs = sorted({x for v in med.values() for x in v[0]})
        cells = [
            [x] + [f"{dict(zip(*med[i], strict=True)).get(x, float('nan')):,.0f}" for i in med] for x in xs
        ]
        lines.append(markdown_table([label, *[f"{i} ns/state" for i in med]], cells, left=1))
    return "\n\n".join(lines)


def plot(rows: list[dict[str, object]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, sweep, xlabel in (
        (axes[0], "n", "joints n (batch 4096)"),
        (axes[1], "batch", "batch size (PUMA 560)"),
    ):
        for impl, (xs, ys) in medians(rows, sweep).items():
            ax.plot(xs, ys, marker="o", label=impl)
        ax.set_xscale("log", base=2 if sweep == "n" else 10)
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("forward dynamics, ns per state")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle("How forward dynamics cost grows (median of interleaved rounds)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(out: Path, seconds: float, rounds: int) -> str:
    rows = run(seconds=seconds, rounds=rounds)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "growth.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, out / "growth.png")
    return format_table(rows) + f"\n\nwritten: {out / 'growth.png'}, {out / 'growth.csv'}"
