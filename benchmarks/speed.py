"""``armgym speed dynamics``: states per second of the dynamics, side by side with Pinocchio and
pybullet on the same robot (exported with :func:`armgym.dynamics.to_urdf`), in the same run.

Peers are timed the way a Python user calls them: Pinocchio's ``aba``, ``rnea``, ``crba`` one state
per call in a Python loop, and ``abaInParallel`` on a (n, N) batch with all cores; pybullet's
``calculateInverseDynamics`` and ``calculateMassMatrix`` one state per call (lists, as numpy 2
arrays crash it). armgym is timed on the full model (rotor terms and friction included); the
peers get the same robot without rotor spin inertia, which they cannot express.
"""

from __future__ import annotations

import argparse
import csv
import os
import tempfile
import timeit
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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

    @property
    def us_per_call(self) -> float:
        return 1e6 * self.batch / self.states_per_s


def _rate(fn: Callable[[], object], batch: int, seconds: float) -> float:
    """States per second of ``fn`` (which handles ``batch`` states): :mod:`timeit` (garbage
    collection off while timing, for every implementation alike), rounds of about
    ``seconds / 3`` each, the best of 3."""
    fn()  # warm up (compilation, caches)
    timer = timeit.Timer(fn)
    calls, elapsed = 1, 0.0
    while True:  # find a round length of about seconds / 3 (timeit's autorange, with our target)
        elapsed = timer.timeit(calls)
        if elapsed > seconds / 3 or calls > 1e6:
            break
        calls *= 2
    best = min([elapsed, *timer.repeat(repeat=2, number=calls)])
    return calls * batch / best


def _states(model: RobotModel, N: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.position_limits[:, 0], -np.pi)
    hi = np.minimum(model.position_limits[:, 1], np.pi)
    q = rng.uniform(lo, hi, (N, model.n))
    qd = rng.normal(size=(N, model.n))
    qdd = rng.normal(size=(N, model.n))
    tau = inverse_dynamics(model, q, qd, qdd)
    return q, qd, qdd, tau


def time_armgym(model: RobotModel, batches: list[int], seconds: float) -> list[Timing]:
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
        for name, fn in ops.items():
            out.append(Timing(model.name, name, N, "armgym", _rate(fn, N, seconds)))
    return out


def time_pinocchio(model: RobotModel, urdf: str, batches: list[int], seconds: float) -> list[Timing]:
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

        out.append(
            Timing(
                model.name,
                "forward_dynamics",
                N,
                "pinocchio aba (loop)",
                _rate(loop(pin.aba, Qc, Vc, Tc), N, seconds),
            )
        )
        out.append(
            Timing(
                model.name,
                "inverse_dynamics",
                N,
                "pinocchio rnea (loop)",
                _rate(loop(pin.rnea, Qc, Vc, Ac), N, seconds),
            )
        )
        out.append(
            Timing(
                model.name,
                "inertia_matrix",
                N,
                "pinocchio crba (loop)",
                _rate(loop(pin.crba, Qc), N, seconds),
            )
        )
        if N > 1:
            threads = os.cpu_count() or 1
            pool = pin.ModelPool(pm, threads)
            QT, VT, TT = (np.asfortranarray(x.T) for x in (q, qd, tau))
            res = np.zeros((pm.nv, N), order="F")
            out.append(
                Timing(
                    model.name,
                    "forward_dynamics",
                    N,
                    f"pinocchio abaInParallel ({threads} thr)",
                    _rate(lambda a=(threads, pool, QT, VT, TT, res): pin.abaInParallel(*a), N, seconds),
                )
            )
    return out


def time_pybullet(model: RobotModel, urdf: str, batches: list[int], seconds: float) -> list[Timing]:
    try:
        import pybullet as p
    except ImportError:
        return []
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

            out.append(Timing(model.name, "inverse_dynamics", N, "pybullet (loop)", _rate(inv, N, seconds)))
            out.append(Timing(model.name, "inertia_matrix", N, "pybullet (loop)", _rate(mass, N, seconds)))
        return out
    finally:
        p.disconnect(cid)
        os.unlink(path)


def compare(timings: list[Timing]) -> list[dict[str, object]]:
    """One row per (robot, operation, batch): armgym's rate, the best peer, and the ratio."""
    rows = []
    keys = sorted({(t.robot, t.operation, t.batch) for t in timings}, key=lambda k: (k[0], k[1], k[2]))
    for key in keys:
        group = [t for t in timings if (t.robot, t.operation, t.batch) == key]
        ours = [t for t in group if t.implementation == "armgym"]
        peers = sorted((t for t in group if t.implementation != "armgym"), key=lambda t: -t.states_per_s)
        if not ours:
            continue
        row: dict[str, object] = {
            "robot": key[0],
            "operation": key[1],
            "batch": key[2],
            "armgym states/s": ours[0].states_per_s,
            "armgym us/call": ours[0].us_per_call,
        }
        if peers:
            row["best peer"] = peers[0].implementation
            row["peer states/s"] = peers[0].states_per_s
            row["ratio"] = ours[0].states_per_s / peers[0].states_per_s
            row["others"] = "; ".join(f"{t.implementation} {t.states_per_s:,.0f}/s" for t in peers[1:])
        rows.append(row)
    return rows


def format_rows(rows: list[dict[str, object]]) -> str:
    header = ["robot", "operation", "batch", "armgym states/s", "armgym µs/call", "best peer"]
    header += ["peer states/s", "ratio"]
    cells = []
    for r in rows:
        ps = f"{r['peer states/s']:,.0f}" if "peer states/s" in r else "-"
        ratio = f"{r['ratio']:.2f}x" if "ratio" in r else "-"
        cells.append(
            [r["robot"], r["operation"], r["batch"], f"{r['armgym states/s']:,.0f}"]
            + [f"{r['armgym us/call']:.2f}", r.get("best peer", "-"), ps, ratio]
        )
    return markdown_table(header, cells, left=2)


def run(
    robots: list[str], batches: list[int], seconds: float
) -> tuple[list[Timing], list[dict[str, object]]]:
    from tqdm import tqdm

    timings: list[Timing] = []
    for name in tqdm(robots, desc="speed", unit="robot"):
        model = load_robot(name)
        urdf = to_urdf(model.without_rotor_inertia())
        timings += time_armgym(model, batches, seconds)
        timings += time_pinocchio(model.without_rotor_inertia(), urdf, batches, seconds)
        timings += time_pybullet(model.without_rotor_inertia(), urdf, batches, seconds)
    return timings, compare(timings)


#: The issue's targets, as (operation, batch, minimum ratio armgym / best peer).
TARGETS = (("forward_dynamics", 4096, 2.0), ("forward_dynamics", 1, 1 / 3))


def target_report(rows: list[dict[str, object]]) -> str:
    """One line per robot and target: the measured ratio and whether it meets the target."""
    lines = []
    for op, batch, need in TARGETS:
        for r in rows:
            if r["operation"] == op and r["batch"] == batch and "ratio" in r:
                ok = r["ratio"] >= need
                lines.append(
                    f"target {op} at batch {batch} >= {need:.2f}x {r['best peer']}: "
                    f"{r['robot']} {r['ratio']:.2f}x {'met' if ok else 'NOT met'}"
                )
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    timings, rows = run(args.robots, args.batches, args.seconds)
    table = format_rows(rows)
    print(table)
    print(target_report(rows))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "timings.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["robot", "operation", "batch", "implementation", "states_per_s"])
        for t in timings:
            w.writerow([t.robot, t.operation, t.batch, t.implementation, f"{t.states_per_s:.1f}"])
    (out / "speed.md").write_text(table + "\n\n" + target_report(rows) + "\n")
    print(f"\nwritten: {out / 'speed.md'}, {out / 'timings.csv'}")
    return 0
