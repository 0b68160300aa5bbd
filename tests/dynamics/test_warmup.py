"""warm_up compiles (or loads) every batch driver, the serial and the threaded one; a killed
warm-up leaves no worker behind."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from armgym.dynamics import kernels, warmup
from armgym.dynamics.kernels import tasks

DRIVERS = (
    "FORWARD_DYNAMICS",
    "INVERSE_DYNAMICS",
    "INERTIA_MATRIX",
    "SIMULATE",
    "SIMULATE_STATEWISE",
    "FORWARD_DYNAMICS_DERIVATIVES",
    "INVERSE_DYNAMICS_DERIVATIVES",
    "OBSERVE",
    "STEP_OBSERVE",
)


def test_warm_up_in_process_leaves_every_driver_compiled():
    assert warmup.warm_up(processes=1) > 0
    for name in DRIVERS:
        drivers = getattr(kernels, name)
        assert drivers.serial.signatures and drivers.parallel.signatures, name
        assert len(drivers.serial.signatures) == 1, (name, drivers.serial.signatures)  # one array type
    assert kernels.tool_poses.signatures
    # the envs' step and outcomes, and the tracking tasks' paths on one thread and on numba's
    for kernel in (
        tasks.saturation,
        tasks.tick,
        tasks.reach_position,
        tasks.path_references,
        tasks.path_references_parallel,
        tasks.track_outcome,
        tasks.contact_outcome,
    ):
        assert len(kernel.signatures) == 1, kernel.signatures


def test_each_task_comes_after_the_tasks_it_needs():
    """The one-process warm-up runs TASKS in order, and the pool starts a task only once what it
    needs is done: every need is a task listed before the task that needs it."""
    order = list(warmup.TASKS)
    for task, needs in warmup.NEEDS.items():
        assert task in order and needs
        for need in needs:
            assert order.index(need) < order.index(task), (task, need)


def test_warm_up_in_worker_processes_and_its_arguments(capsys):
    assert warmup.main(["--processes", "2"]) == 0
    out = capsys.readouterr().out
    *tasks_done, total = out.splitlines()
    assert [line.split()[0] for line in tasks_done] == list(warmup.TASKS)  # each one timed
    assert total.startswith("armgym kernels compiled or loaded in")
    with pytest.raises(ValueError, match="processes"):
        warmup.warm_up(processes=-1)


def _spawned_children(pid: int) -> list[int]:
    """The multiprocessing workers (spawned interpreters) whose parent is ``pid``, from /proc."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:  # it ended meanwhile
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry.name))
    return found


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_a_killed_warm_up_leaves_no_worker_compiling(tmp_path):
    # an empty cache folder of its own: the workers have minutes of compiling ahead of them
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    cmd = [sys.executable, "-m", "armgym.dynamics.warmup", "--processes", "2"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            workers = _spawned_children(proc.pid)
        assert len(workers) == 2, f"the warm-up started {len(workers)} workers"
        time.sleep(3.0)  # into their compiling
        assert all(_running(w) for w in workers)
        proc.kill()  # as `timeout -s KILL` or a scheduler would: no chance to clean up
        proc.wait()
        deadline = time.monotonic() + 20
        while any(_running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(_running(w) for w in workers), "a worker compiles on after its warm-up was killed"
    finally:
        for w in workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
