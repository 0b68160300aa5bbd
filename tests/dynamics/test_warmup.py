"""warm_up compiles (or loads) every batch driver, the serial and the threaded one."""

from __future__ import annotations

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
)


def test_warm_up_in_process_leaves_every_driver_compiled():
    assert warmup.warm_up(processes=1) > 0
    for name in DRIVERS:
        drivers = getattr(kernels, name)
        assert drivers.serial.signatures and drivers.parallel.signatures, name
        assert len(drivers.serial.signatures) == 1, (name, drivers.serial.signatures)  # one array type
    assert kernels.tool_poses.signatures
    assert len(kernels.step_observe.signatures) == 1, kernels.step_observe.signatures
    for kernel in (tasks.saturation, tasks.tick, tasks.reach_position):  # the envs' step
        assert len(kernel.signatures) == 1, kernel.signatures


def test_warm_up_in_worker_processes_and_its_arguments(capsys):
    assert warmup.main(["--processes", "2"]) == 0
    out = capsys.readouterr().out
    *tasks_done, total = out.splitlines()
    assert [line.split()[0] for line in tasks_done] == [*warmup.TASKS, *warmup.AFTER]  # each one timed
    assert total.startswith("armgym kernels compiled or loaded in")
    with pytest.raises(ValueError, match="processes"):
        warmup.warm_up(processes=-1)
