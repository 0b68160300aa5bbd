"""``armgym speed dynamics``: states per second of the dynamics, side by side with Pinocchio and
pybullet on the same robot (exported with :func:`armgym.dynamics.to_urdf`), in the same run.

Peers are timed the way a Python user calls them: Pinocchio's ``aba``, ``rnea``, ``crba`` one state
per call in a Python loop, and ``abaInParallel`` on a (n, N) batch with all cores; pybullet's
``calculateInverseDynamics`` and ``calculateMassMatrix`` one state per call (lists, as numpy 2
arrays crash it). armgym is timed on the full model (rotor terms and friction included); the
peers get the same robot without rotor spin inertia, which they cannot express.

Every measurement is repeated in ``rounds`` interleaved rounds (:mod:`armgym.benchmarks.rounds`):
each round times armgym and the peers on every robot and batch, the implementations of one
operation and batch in turns (so that a change of the machine's speed hits them alike); a ratio is
taken within each round and reported as the median with its spread, and a target is met only when
every round meets it.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armgym.benchmarks.rounds import format_spread, in_turns, spread, verdict
from armgym.benchmarks.tables import markdown_table
from armgym.dynamics import (
    RobotModel,
    coriolis_matrix,
    forward_dynamics,
    inertia_matrix,
    inverse_dynamics,
    load_robot,
    step,
    to_urdf,
)


@dataclass(frozen=True)
class Timing:
    robot: str
    operation: str
    batch: int
    implementation: str
    states_per_s: float
    round: int = 0

    @property
    def us_per_call(self) -> float:
        return 1e6 * self.batch / self.states_per_s


#: the timed repeats of each implementation after its sizing run, taken in turns with the others
REPEATS = 2


def rates_in_turns(jobs: Sequence[tuple[Callable[[], object], int]], seconds: float) -> list[float]:
    """States per second of each ``(fn, batch)`` of ``jobs`` (``fn`` handles ``batch`` states):
    :func:`~armgym.benchmarks.rounds.in_turns` with blocks of about ``seconds / 3``, the sizing
    block and :data:`REPEATS` more of each."""
    per_call = in_turns([fn for fn, _ in jobs], seconds / 3, REPEATS)
    return [batch / t for (_, batch), t in zip(jobs, per_call, strict=True)]


def _states(model: RobotModel, N: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.position_limits[:, 0], -np.pi)
    hi = np.minimum(model.position_limits[:, 1], np.pi)
    q = rng.uniform(lo, hi, (N, model.n))
    qd = rng.normal(size=(N, model.n))
    qdd = rng.normal(size=(N, model.n))
    tau = inverse_dynamics(model, q, qd, qdd)
    return q, qd, qdd, tau


#: what :func:`run` times: a row to fill with its rate, and the call that handles its batch
Job = tuple[Timing, Callable[[], object]]


def armgym_jobs(model: RobotModel, batches: list[int]) -> list[Job]:
    out = []
    for N in batches:
        q, qd, qdd, tau = _states(model, N)
        if N == 1:
            q, qd, qdd, tau = q[0], qd[0], qdd[0], tau[0]
        ops = {
            "forward_dynamics": lambda q=q, qd=qd, tau=tau: forward_dynamics(model, q, qd, tau),
            "inverse_dynamics": lambda q=q, qd=qd, qdd=qdd: inverse_dynamics(model, q, qd, qdd),
            "inertia_matrix": lambda q=q: inertia_matrix(model, q),
            "coriolis_matrix": lambda q=q, qd=qd: coriolis_matrix(model, q, qd),
            "integrator step (rk4)": lambda q=q, qd=qd, tau=tau: step(model, q, qd, tau, 1e-3, method="rk4"),
            "integrator step (euler)": lambda q=q, qd=qd, tau=tau: step(model, q, qd, tau, 1e-3),
        }
        out += [(Timing(model.name, name, N, "armgym", 0.0), fn) for name, fn in ops.items()]
    return out


def pinocchio_jobs(model: RobotModel, urdf: str, batches: list[int]) -> list[Job]:
    try:
        import pinocchio as pin
    except ImportError:
        return []
    pm = pin.buildModelFromXML(urdf)
    pm.gravity.linear = np.asarray(model.gravity, float)
    data = pm.createData()
    out = []
    for N in batches:
        q, qd, qdd, tau = _states(model, N)
        Qc, Vc, Ac, Tc = (np.ascontiguousarray(x) for x in (q, qd, qdd, tau))

        def loop(fn, *arrays, N=N):
            def run():
                for i in range(N):
                    fn(pm, data, *(a[i] for a in arrays))

            return run

        for op, name, fn, arrays in (
            ("forward_dynamics", "pinocchio aba (loop)", pin.aba, (Qc, Vc, Tc)),
            ("inverse_dynamics", "pinocchio rnea (loop)", pin.rnea, (Qc, Vc, Ac)),
            ("inertia_matrix", "pinocchio crba (loop)", pin.crba, (Qc,)),
        ):
            out.append((Timing(model.name, op, N, name, 0.0), loop(fn, *arrays)))
        if N > 1:
            threads = os.cpu_count() or 1
            pool = pin.ModelPool(pm, threads)
            QT, VT, TT = (np.asfortranarray(x.T) for x in (q, qd, tau))
            res = np.zeros((pm.nv, N), order="F")
            out.append(
                (
                    Timing(
                        model.name, "forward_dynamics", N, f"pinocchio abaInParallel ({threads} thr)", 0.0
                    ),
                    lambda a=(threads, pool, QT, VT, TT, res): pin.abaInParallel(*a),
                )
            )
    return out


@contextlib.contextmanager
def pybullet_jobs(model: RobotModel, urdf: str, batches: list[int]) -> Iterator[list[Job]]:
    """The pybullet jobs, valid while the context is open (it holds the pybullet connection)."""
    try:
        import pybullet as p
    except ImportError:
        yield []
        return
    cid = p.connect(p.DIRECT)
    fd, path = tempfile.mkstemp(suffix=".urdf")
    with os.fdopen(fd, "w") as fh:
        fh.write(urdf)
    try:
        body = p.loadURDF(path, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        p.setGravity(*model.gravity.tolist(), physicsClientId=cid)
        out = []
        for N in batches:
            q, qd, qdd, _ = _states(model, N)
            ql, qdl, qddl = q.tolist(), qd.tolist(), qdd.tolist()

            def inv(ql=ql, qdl=qdl, qddl=qddl):
                for i in range(len(ql)):
                    p.calculateInverseDynamics(body, ql[i], qdl[i], qddl[i], physicsClientId=cid)

            def mass(ql=ql):
                for i in range(len(ql)):
                    p.calculateMassMatrix(body, ql[i], physicsClientId=cid)

            out.append((Timing(model.name, "inverse_dynamics", N, "pybullet (loop)", 0.0), inv))
            out.append((Timing(model.name, "inertia_matrix", N, "pybullet (loop)", 0.0), mass))
        yield out
    finally:
        p.disconnect(cid)
        os.unlink(path)


def compare(timings: list[Timing]) -> list[dict[str, object]]:
    """One row per (robot, operation, batch): armgym's median rate, the best peer (the one with
    the highest median), its median rate, and the per-round ratios armgym / that peer."""
    rows = []
    keys = sorted({(t.robot, t.operation, t.batch) for t in timings}, key=lambda k: (k[0], k[1], k[2]))
    for key in keys:
        group = [t for t in timings if (t.robot, t.operation, t.batch) == key]
        ours = {t.round: t.states_per_s for t in group if t.implementation == "armgym"}
        if not ours:
            continue
        peers: dict[str, dict[int, float]] = {}
        for t in group:
            if t.implementation != "armgym":
                peers.setdefault(t.implementation, {})[t.round] = t.states_per_s
        med = spread(list(ours.values()))[0]
        row: dict[str, object] = {
            "robot": key[0],
            "operation": key[1],
            "batch": key[2],
            "armgym states/s": med,
            "armgym us/call": 1e6 * key[2] / med,
        }
        if peers:
            ranked = sorted(peers, key=lambda impl: -spread(list(peers[impl].values()))[0])
            best = peers[ranked[0]]
            row["best peer"] = ranked[0]
            row["peer states/s"] = spread(list(best.values()))[0]
            row["ratios"] = [ours[r] / best[r] for r in sorted(ours) if r in best]
            row["peer ratios"] = {
                impl: [ours[r] / rates[r] for r in sorted(ours) if r in rates]
                for impl, rates in peers.items()
            }
            row["others"] = "; ".join(
                f"{impl} {spread(list(peers[impl].values()))[0]:,.0f}/s" for impl in ranked[1:]
            )
        rows.append(row)
    return rows


def format_rows(rows: list[dict[str, object]]) -> str:
    header = ["robot", "operation", "batch", "armgym states/s", "armgym µs/call", "best peer"]
    header += ["peer states/s", "ratio (median [min, max])"]
    cells = []
    for r in rows:
        ps = f"{r['peer states/s']:,.0f}" if "peer states/s" in r else "-"
        ratio = format_spread(r["ratios"]) if r.get("ratios") else "-"
        cells.append(
            [r["robot"], r["operation"], r["batch"], f"{r['armgym states/s']:,.0f}"]
            + [f"{r['armgym us/call']:.2f}", r.get("best peer", "-"), ps, ratio]
        )
    return markdown_table(header, cells, left=2)


def run(
    robots: list[str], batches: list[int], seconds: float, rounds: int = 5
) -> tuple[list[Timing], list[dict[str, object]]]:
    """Time every robot, batch and implementation in each of ``rounds`` interleaved rounds; the
    implementations of one operation and batch in turns (:func:`rates_in_turns`)."""
    from tqdm import tqdm

    models = {name: load_robot(name) for name in robots}
    urdfs = {name: to_urdf(m.without_rotor_inertia()) for name, m in models.items()}
    timings: list[Timing] = []
    for r in tqdm(range(rounds), desc="speed", unit="round"):
        for name, model in models.items():
            peer_model = model.without_rotor_inertia()
            with pybullet_jobs(peer_model, urdfs[name], batches) as bullet:
                jobs = armgym_jobs(model, batches) + pinocchio_jobs(peer_model, urdfs[name], batches) + bullet
                groups: dict[tuple[str, int], list[Job]] = {}
                for job in jobs:
                    groups.setdefault((job[0].operation, job[0].batch), []).append(job)
                for group in groups.values():
                    rates = rates_in_turns([(fn, t.batch) for t, fn in group], seconds)
                    timings += [
                        dataclasses.replace(t, states_per_s=rate, round=r)
                        for (t, _), rate in zip(group, rates, strict=True)
                    ]
    return timings, compare(timings)


#: The speed issue's targets, as (operation, batch, minimum ratio armgym / peer in every round,
#: the peer: None for the best one): batched forward dynamics >= 2.5x Pinocchio's best; one call
#: of forward or inverse dynamics at most 2x one Pinocchio call.
TARGETS = (
    ("forward_dynamics", 4096, 2.5, None),
    ("forward_dynamics", 1, 0.5, "pinocchio aba (loop)"),
    ("inverse_dynamics", 1, 0.5, "pinocchio rnea (loop)"),
)


def target_report(rows: list[dict[str, object]]) -> str:
    """One line per robot and target: the ratio's median and spread, and whether every round meets it."""
    lines = []
    for op, batch, need, peer in TARGETS:
        for r in rows:
            if r["operation"] != op or r["batch"] != batch or not r.get("ratios"):
                continue
            name = peer or r["best peer"]
            ratios = r["peer ratios"].get(name) if peer else r["ratios"]
            if ratios:
                lines.append(
                    f"target {op} at batch {batch} >= {need:.2f}x {name} in every round: "
                    f"{r['robot']} {format_spread(ratios)} {verdict(ratios, need)}"
                )
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    timings, rows = run(args.robots, args.batches, args.seconds, args.rounds)
    table = format_rows(rows)
    print(table)
    print(target_report(rows))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "timings.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["round", "robot", "operation", "batch", "implementation", "states_per_s"])
        for t in timings:
            w.writerow([t.round, t.robot, t.operation, t.batch, t.implementation, f"{t.states_per_s:.1f}"])
    (out / "speed.md").write_text(table + "\n\n" + target_report(rows) + "\n")
    print(f"\nwritten: {out / 'speed.md'}, {out / 'timings.csv'}")
    return 0
