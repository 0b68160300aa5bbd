"""The batch drivers: the threaded driver made by `kernels.drivers.threaded` runs exactly the
serial one on chunks of the range (bit for bit, failures counted once, nothing outside lo..hi-1
touched)."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import kernels, library_robots, load_robot
from armgym.dynamics import layout as L
from armgym.dynamics.parameters import pack
from tests.conftest import random_state

N = 131  # above the parallel threshold, not a multiple of the 64 chunks


def _cases(m, rng):
    n = m.n
    q, qd, qdd = random_state(m, rng, (N,))
    q[17, 0] = np.nan  # one bad input: counted once, reported by argument
    qd[40] = 0.0  # at rest: the stick-slip path where a joint has Coulomb friction
    H = rng.normal(size=(N, 6))
    P = pack(m)
    ctrl = np.zeros((L.CTRL_ROWS, n))
    ctrl[L.CTRL_TAU_MAX], ctrl[L.CTRL_QD_BOUND] = m.torque_limits, np.inf
    ctrl[L.CTRL_Q_LOW], ctrl[L.CTRL_Q_HIGH] = -np.inf, np.inf
    plane = np.zeros((1, L.PLANE_SIZE))  # a plane through the base, normal z: some tools press on it
    plane[0, L.PLANE_ACTIVE], plane[0, L.PLANE_NORMAL + 2] = 1.0, 1.0
    plane[0, L.PLANE_STIFFNESS], plane[0, L.PLANE_DAMPING], plane[0, L.PLANE_FRICTION] = 1e4, 50.0, 0.3
    sim = (1e-3, 2, 1, L.CONTROL_TORQUE, ctrl, plane, np.zeros((N, 6)))
    return {
        "FORWARD_DYNAMICS": (P, q, qd, qdd, H, True, np.zeros((N, n))),
        "INVERSE_DYNAMICS": (P, q, qd, qdd, H, True, True, 1.0, np.zeros((N, n))),
        "INERTIA_MATRIX": (P, q, np.zeros((N, n, n))),
        "SIMULATE": (P[None], q, qd, qdd, H, True, *sim),
    }


@pytest.mark.parametrize("name", library_robots())
def test_threaded_drivers_equal_the_serial_ones_bit_for_bit(name):
    m = load_robot(name)
    rng = np.random.default_rng(7)
    least = kernels.PARALLEL_MIN_BATCH
    assert kernels.threaded(least) and not kernels.threaded(least - 1)
    for kernel, args in _cases(m, rng).items():
        drivers = getattr(kernels, kernel)
        assert drivers.pick(N) is drivers.parallel
        assert drivers.pick(least - 1) is drivers.serial
        results = []
        for driver in (drivers.serial, drivers.parallel):
            # fresh outputs and states; read-only inputs (the packed model) stay read-only, as in use
            copies = [a.copy() if isinstance(a, np.ndarray) and a.flags.writeable else a for a in args]
            status = np.full(N, -1, dtype=np.int64)
            bad = driver(0, N, m.n, *copies, status)
            results.append((bad, status, [a for a in copies if isinstance(a, np.ndarray)]))
        (bad_s, status_s, arrays_s), (bad_p, status_p, arrays_p) = results
        assert bad_s == bad_p == np.count_nonzero(status_s) >= 1, kernel
        assert status_s[17] == kernels.STATUS_BAD_INPUT, kernel  # q is argument 0
        np.testing.assert_array_equal(status_s, status_p)
        for a, b in zip(arrays_s, arrays_p, strict=True):
            np.testing.assert_array_equal(a, b, err_msg=kernel)


def test_a_driver_touches_only_its_range():
    m = load_robot("puma560")
    args = _cases(m, np.random.default_rng(3))["FORWARD_DYNAMICS"]
    for driver in (kernels.FORWARD_DYNAMICS.serial, kernels.FORWARD_DYNAMICS.parallel):
        out = np.full((N, m.n), 7.0)
        status = np.full(N, -1, dtype=np.int64)
        assert driver(20, 110, m.n, *args[:-1], out, status) == 0  # row 17 (bad) is outside
        assert np.all(out[:20] == 7.0) and np.all(out[110:] == 7.0) and np.all(status[:20] == -1)
        assert np.all(status[20:110] == kernels.STATUS_OK) and np.all(np.isfinite(out[20:110]))


def test_the_threaded_drivers_queue_hands_out_every_chunk_once():
    """``take_chunk``, as the threaded drivers use it: slots on numba's threads take chunks until
    none is left; every chunk goes to exactly one slot, and each slot's last take is the one past
    the end (one thread taking the chunk of another would compute it twice, which the bit-for-bit
    tests could miss in a run where the threads happen not to meet). Numba does not see the
    intrinsic's write: a driver's own ``taken`` read after its loop reads as its value before
    (checked: ``taken[0]`` gave 0, ``taken.sum()`` the count), so the queue is read here from the
    caller's array, and the drivers read it only through ``take_chunk``."""
    from numba import njit, prange

    from armgym.dynamics.kernels.drivers import take_chunk

    @njit(parallel=True)
    def take_all(nchunk, taken, count, slot_of):
        for s in prange(nchunk):
            c = take_chunk(taken)
            while c < nchunk:
                count[c] += 1
                slot_of[c] = s
                for _ in range(1000 * (c % 3)):  # chunks of unequal cost
                    count[c] += 0
                c = take_chunk(taken)

    for nchunk in (1, 2, 64):
        for _ in range(20):
            taken, count, slot_of = np.zeros(1, np.int64), np.zeros(nchunk, np.int64), np.full(nchunk, -1)
            take_all(nchunk, taken, count, slot_of)
            assert taken[0] == 2 * nchunk
            np.testing.assert_array_equal(count, 1)
            assert np.all((slot_of >= 0) & (slot_of < nchunk))
