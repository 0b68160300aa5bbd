"""Compile every kernel ahead of use, several at once, into the shared numba cache.

On a fresh machine, or after an upgrade, armgym's kernels compile on first use: about two and a
half minutes on one core in all, paid by the first process that needs each kernel (and by every
trial of a sweep that starts before the cache is filled). :func:`warm_up` compiles them in
``processes`` processes at once; every later process loads them from the cache
(:mod:`armgym.dynamics._numba_cache`). ``make test`` runs it first; by hand::

    python -m armgym.dynamics.warmup            # one process per core
    python -m armgym.dynamics.warmup --processes 1
    python -m armgym.dynamics.warmup --prune    # first remove the caches of other versions

Each task calls the public functions the way the library does, so the signatures compiled are
the ones later calls look up; the kernels do not depend on the robot, so one robot serves all.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

import numpy as np

from armgym.dynamics import _numba_cache
from armgym.dynamics.kernels import PARALLEL_MIN_BATCH


def _states(n: int, N: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(0)
    return tuple(rng.uniform(-1.0, 1.0, (N, n)) for _ in range(3))


def _dynamics(function: str, N: int) -> None:
    from armgym import dynamics as D

    m = D.load_robot("two_link_planar")
    q, qd, x = _states(m.n, N)
    if function == "inertia_matrix":
        D.inertia_matrix(m, q)
        return
    f = getattr(D, function)
    f(m, q, qd, x)
    f(m, q, qd, x, h=np.ones((N, 6)))
    if N == 1:  # one state as vectors: the one-state kernels
        f(m, q[0], qd[0], x[0])


def _simulation_statewise() -> None:
    """The simulation's statewise drivers (a wrench, a contact plane, RK4, a model per state, and
    every state the lanes leave) at both sizes: the threaded one calls the serial one."""
    from armgym import dynamics as D
    from armgym.dynamics.kernels import SIMULATE_STATEWISE
    from armgym.dynamics.simulator import Simulator

    m = D.load_robot("two_link_planar")
    for N in _SIZES.values():
        _, _, u = _states(m.n, N)
        sim = Simulator(m, N, sim_dt=1e-3)
        SIMULATE_STATEWISE.pick(N)(0, N, m.n, *sim._step_args(u, np.zeros((N, 6))), sim.status)


def _simulation_blocks() -> None:
    """The simulation's blocks in SIMD lanes (``drivers.simulate_blocks``), which call no
    statewise driver: they compile beside :func:`_simulation_statewise`."""
    from armgym import dynamics as D
    from armgym.dynamics.kernels.drivers import simulate_blocks
    from armgym.dynamics.simulator import Simulator

    m = D.load_robot("two_link_planar")
    N = PARALLEL_MIN_BATCH
    _, _, u = _states(m.n, N)
    sim = Simulator(m, N, sim_dt=1e-3)
    # no observation: the empty arrays the simulation driver passes (kernels.SIMULATE)
    none = (np.empty(0, np.bool_), np.empty(0), np.empty((0, 4, 4)), np.empty((0, 0)))
    simulate_blocks(0, N, m.n, *sim._step_args(u, None), sim.status, np.ones(N, dtype=np.bool_), *none)


def _observation() -> None:
    """What an env observes, its compiled step bookkeeping and the tracking tasks' paths, at both
    sizes."""
    from armgym import dynamics as D
    from armgym.dynamics.simulator import Simulator, path_references

    m = D.load_robot("two_link_planar")
    for N in _SIZES.values():
        _, _, u = _states(m.n, N)
        sim = Simulator(m, N, sim_dt=1e-3)
        sim.tool_poses()
        # the paths' arrays as armgym.envs.trajectories.Paths holds them
        z3, z = np.zeros((N, 3)), np.zeros(N)
        pos, vel, _ = path_references(
            np.zeros(N, dtype=np.int64), z3, z3, z3, z, np.ones(N), z, np.zeros((N, 4))
        )
        _env_step(*sim.observe(np.ones(m.n)), u, pos, vel)


def _simulation() -> None:
    """The simulation's drivers (``kernels.SIMULATE``: the lanes' blocks, then the statewise
    serial driver for the states they leave), the env step's ``STEP_OBSERVE`` and the public
    step, at both sizes; after the tasks that compile what they call."""
    from armgym import dynamics as D
    from armgym.dynamics.simulator import Simulator

    m = D.load_robot("two_link_planar")
    for N in _SIZES.values():
        q, qd, u = _states(m.n, N)
        sim = Simulator(m, N, sim_dt=1e-3)
        sim.step(u)
        sim.step_observe(u, None, np.ones(m.n))
        D.step(m, q, qd, u, 1e-3)


def _env_step(
    tools: np.ndarray, features: np.ndarray, action: np.ndarray, pos: np.ndarray, vel: np.ndarray
) -> None:
    """The envs' compiled step bookkeeping and the Reach, Track and Contact outcomes (the last two
    from the paths' points ``pos``, ``vel``), with the array types the envs pass."""
    from armgym.dynamics.kernels import tasks

    N = action.shape[0]
    tasks.saturation(action, np.empty(N, dtype=np.int64))
    tasks.tick(np.zeros(N, dtype=np.int64), 200, np.empty(N, dtype=np.bool_))
    obs = np.empty((N, features.shape[1] + 6))
    out = (obs, np.empty(N), np.empty(N), np.empty(N, dtype=np.bool_), np.empty((tasks.REACH_TERMS, N)))
    tasks.reach_position(tools, features, np.zeros((N, 3)), action, np.ones(6), 0.05, False, *out)
    F = features.shape[1]
    obs = np.empty((N, F + 6 + 3 * pos.shape[1]))
    track = (obs, np.empty(N), np.empty(N), np.empty(N, dtype=np.bool_))
    tasks.track_outcome(
        tools, features, pos, vel, action, np.ones(5), 0.05, False, *track, np.empty((tasks.TRACK_TERMS, N))
    )
    contact = (
        np.empty((N, F + 11 + 3 * pos.shape[1])),
        np.empty(N),
        np.empty(N),
        np.empty(N),
        np.empty(N, dtype=np.bool_),
    )
    planes = (np.zeros((N, 6)), np.ones((N, 3)), np.zeros((N, 3)))  # wrench, normal, point
    args = (tools, features, pos, *planes, action, np.ones(8), False)
    tasks.contact_outcome(*args, *contact, np.empty((tasks.CONTACT_TERMS, N)))


def _derivatives() -> None:
    """Both drivers of the derivatives in one process: they call the same separately compiled
    per-state functions, which two processes would each compile."""
    from armgym import dynamics as D
    from armgym.dynamics.derivatives import forward_dynamics_derivatives, inverse_dynamics_derivatives

    m = D.load_robot("two_link_planar")
    for N in _SIZES.values():
        q, qd, x = _states(m.n, N)
        for f in (inverse_dynamics_derivatives, forward_dynamics_derivatives):
            f(m, q, qd, x)
            f(m, q, qd, x, h=np.ones((N, 6)))
            if N == 1:  # one state as vectors: the one-state kernels
                f(m, q[0], qd[0], x[0])


_SIZES = {"parallel": PARALLEL_MIN_BATCH, "serial": 1}  # the batch size that picks each driver
_FUNCTIONS = ("inverse_dynamics", "inertia_matrix")


def _both_drivers(task: Callable[..., None], *args: object) -> None:
    """``task(*args, N)`` at the batch size of the threaded driver, then of the serial one, in
    one process: each threaded driver calls its serial one per chunk, which a second process
    would compile again."""
    for N in _SIZES.values():
        task(*args, N)


#: name -> (function, arguments), in the order the workers take them up as they come free (the
#: statewise simulation, the longest, first; it compiles the RK4 steps too)
TASKS: dict[str, tuple[Callable[..., None], tuple]] = {
    "simulate_statewise": (_simulation_statewise, ()),
    "simulate_blocks": (_simulation_blocks, ()),
    "observe": (_observation, ()),
    "simulate": (_simulation, ()),
    "forward_dynamics": (_both_drivers, (_dynamics, "forward_dynamics")),
    "derivatives": (_derivatives, ()),
    **{f: (_both_drivers, (_dynamics, f)) for f in _FUNCTIONS},
}
#: the tasks that call what others compile, and those others: a task starts only after them (else
#: it would compile the same kernels again), and before the tasks after it in ``TASKS`` that are
#: ready (numba links and optimises again what a kernel calls, so ``simulate`` takes about a
#: minute even with its callees cached: started as soon as it can, it ends beside the others)
NEEDS: dict[str, tuple[str, ...]] = {"simulate": ("simulate_statewise", "simulate_blocks", "observe")}


def _end_with_parent(parent: int) -> None:
    """A worker's initializer: on Linux, the kernel sends the worker SIGTERM when the process that
    started it ends, so a warm-up killed by a script (``timeout``, ``kill``) leaves no worker
    compiling on (a terminal's Ctrl-C reaches the whole process group anyway). Where the call is
    missing (not Linux) the workers end after their task, as before."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    PR_SET_PDEATHSIG = 1
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        return  # the kernel refused: the old behaviour, the task runs to its end
    if os.getppid() != parent:  # the parent ended before the call took effect
        os._exit(1)


def _run(name: str) -> tuple[str, float]:
    start = time.perf_counter()
    function, args = TASKS[name]
    function(*args)
    return name, time.perf_counter() - start


def _in_pool(processes: int) -> dict[str, float]:
    """Every task in ``processes`` worker processes: whenever one is free it takes the first task
    of ``TASKS`` whose ``NEEDS`` are done. Returns name -> seconds."""
    # spawn: a fresh interpreter per worker, so nothing compiled here is shared by fork
    context = multiprocessing.get_context("spawn")
    pending, seconds = list(TASKS), {}
    with ProcessPoolExecutor(
        processes, mp_context=context, initializer=_end_with_parent, initargs=(os.getpid(),)
    ) as pool:
        running: dict[Future, str] = {}
        while pending or running:
            for name in [t for t in pending if seconds.keys() >= set(NEEDS.get(t, ()))]:
                if len(running) == processes:
                    break
                running[pool.submit(_run, name)] = name
                pending.remove(name)
            if not running:
                raise RuntimeError(f"warm-up tasks {pending} need tasks that are not in TASKS")
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                del running[future]
                name, took = future.result()
                seconds[name] = took
    return seconds


def warm_up(processes: int | None = None, verbose: bool = False) -> float:
    """Compile (or load from the cache) every kernel in ``processes`` processes (default: one per
    core); returns the wall time [s]. Nothing is compiled twice by a later process."""
    if processes is None:
        processes = os.cpu_count() or 1
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes must be >= 1, got {processes}")
    start = time.perf_counter()
    if processes == 1:  # in the order of TASKS, which lists each task after what it needs
        seconds = dict(_run(name) for name in TASKS)
    else:
        seconds = _in_pool(processes)
    if verbose:
        for name in TASKS:
            print(f"  {name:28s} {seconds[name]:6.1f} s")
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m armgym.dynamics.warmup", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--processes", type=int, default=None, help="worker processes (default: one a core)")
    parser.add_argument(
        "--prune",
        action="store_true",
        help="first remove this node's kernel caches of other armgym or numba versions (none may be in use)",
    )
    args = parser.parse_args(argv)
    if args.prune:
        removed, freed = _numba_cache.prune()
        print(f"removed {removed} stale kernel cache folders ({freed / 1e6:.0f} MB)")
    seconds = warm_up(args.processes, verbose=True)
    print(f"armgym kernels compiled or loaded in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
