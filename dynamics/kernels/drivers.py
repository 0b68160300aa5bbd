"""The batch drivers: one kernel per operation over a batch of states, on one thread or on all.

Each operation is written once, as a per-state function ``<op>_state(i, ws, n, ...) -> 0 or 1``:
it checks state i's inputs (status ``STATUS_BAD_INPUT`` + the argument's index for a non-finite
one), computes into the output arrays with the scratch ``ws``, writes ``status[i]`` and returns
1 if the state failed. :func:`batched` makes its two drivers, ``(lo, hi, n, ...)`` over the
states lo..hi-1, which return the number that failed (the caller scans nothing in the common
case). Where an optional wrench is off (``has_h`` False), ``H`` is a (1, 6) dummy. Forward
dynamics has drivers of its own (:data:`FORWARD_DYNAMICS`): blocks of states in SIMD lanes
(:mod:`~armgym.dynamics.kernels.lanes`), the rest by the per-state function.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from armgym.dynamics.kernels.common import (
    JIT,
    PARALLEL_PIPELINE,
    STATUS_BAD_INPUT,
    STATUS_NONFINITE,
    STATUS_OK,
    all_finite,
    input_status,
    workspace,
)
from armgym.dynamics.kernels.derivatives import (
    forward_dynamics_derivatives_state,
    inverse_dynamics_derivatives_state,
)
from armgym.dynamics.kernels.forward import forward_dynamics
from armgym.dynamics.kernels.kinematics import body_inertias, frames
from armgym.dynamics.kernels.lanes import (
    F_AW,
    LANES,
    forward_dynamics_lanes,
    lane_result,
    lane_solved,
    lane_stands,
    lane_stick_slip,
    scratch_size,
)
from armgym.dynamics.kernels.newton_euler import crba, inverse_dynamics
from armgym.dynamics.kernels.simulation import (
    block_in_lanes,
    observe_block,
    observe_state,
    simulate_block,
    simulate_state,
)
from armgym.dynamics.layout import PLANE_ACTIVE

#: batches at least this large run on threads (64 chunks at most); smaller ones on one
PARALLEL_MIN_BATCH = 64


def threaded(N: int) -> bool:
    """Whether a batch of ``N`` states runs on threads (at least :data:`PARALLEL_MIN_BATCH`)."""
    return N >= PARALLEL_MIN_BATCH


class Drivers(NamedTuple):
    """The serial and parallel drivers of one operation, both ``(lo, hi, n, *args) -> failures``
    over the states lo..hi-1 (``0, N`` for a whole batch)."""

    serial: Callable
    parallel: Callable

    def pick(self, N: int) -> Callable:
        """The parallel driver for a :func:`threaded` batch, else the serial one."""
        return self.parallel if threaded(N) else self.serial


@intrinsic
def take_chunk(typingctx, taken):
    """The next chunk of a threaded driver's queue: ``taken[0]``, incremented atomically (an int64
    array (1,) of the chunks handed out so far). The threaded drivers run ``prange`` over one
    slot per chunk; numba gives each thread a run of slots, and a slot takes chunks until none is
    left, so a thread whose CPU runs faster takes more of them and the others' slots find the
    queue empty. Each chunk is still computed whole by one thread, so results do not change.
    Numba does not see this write: read ``taken`` only through this function (a ``taken[0]``
    after the loop reads as the value before it; tested on the caller's array instead).
    Numba's own schedule hands each thread half of the chunks: on this 2-core VM one core at times
    ran 1.8x slower than the other for seconds, and the batch then waited on the slow half (PUMA
    560 env step at 4096 states, 900 pairs over 30 s: static against this queue, median 1.00x,
    90th percentile 1.37x, slowest 9.8 against 7.1 ms)."""
    if not (isinstance(taken, types.Array) and taken.dtype == types.int64 and taken.ndim == 1):
        return None

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        return builder.atomic_rmw("add", data, context.get_constant(types.int64, 1), "seq_cst")

    return types.int64(taken), codegen


# The two loops, written once and specialised per operation by `batched`, with the per-state
# function's own parameters spelled out: numba inlines a function only when it is called with
# explicit arguments (not *args). The per-state code is inlined into the serial loop only; the
# threaded loop calls the serial driver per chunk, so each operation's per-state code compiles
# once (a cold warm-up of every kernel: 297 to 317 s before, 251 s after, on 2 cores). Measured
# against the per-state code inlined into the prange loop, 4096 states on 2 threads, the same
# process, 7 interleaved rounds: inverse dynamics, B(q),
# forward dynamics with a wrench and the statewise simulation within 1 % (two-link, PUMA 560);
# the observation 1.3x to 1.8x faster; the derivatives of forward dynamics 5 % slower on the PUMA.
# (Before the serial drivers had numba's parallel pipeline, a serial driver per chunk made
# forward dynamics 1.9x slower.) Compiled against this file's name, so numba caches them here.
_LOOPS = """
def {name}_serial(lo, hi, n, {args}):
    ws = workspace(n)
    bad = 0
    for i in range(lo, hi):
        bad += state(i, ws, n, {args})
    return bad


def {name}_parallel(lo, hi, n, {args}):
    nchunk = min(hi - lo, 64)
    size = (hi - lo + nchunk - 1) // nchunk
    taken, bad = np.zeros(1, np.int64), np.zeros(nchunk, np.int64)
    for s in prange(nchunk):  # slots that take chunks off the queue (take_chunk)
        c = take_chunk(taken)
        while c < nchunk:
            bad[s] += serial(lo + c * size, min(hi, lo + (c + 1) * size), n, {args})
            c = take_chunk(taken)
    return bad.sum()
"""


def batched(state) -> Drivers:
    """The serial and parallel drivers of the per-state function ``state(i, ws, n, ...)``
    (module docstring), each thread allocating one :data:`~common.Workspace`; both compiled with
    :data:`~common.PARALLEL_PIPELINE` and cached by numba as ``<op>_serial`` and ``<op>_parallel``."""
    params = list(inspect.signature(state.py_func).parameters)
    if params[:3] != ["i", "ws", "n"]:
        raise TypeError(f"a per-state function takes (i, ws, n, ...), got {params}")
    name = state.py_func.__name__.removesuffix("_state")
    namespace = {
        "__name__": __name__,
        "np": np,
        "prange": prange,
        "state": state,
        "take_chunk": take_chunk,
        "workspace": workspace,
    }
    source = _LOOPS.format(name=name, args=", ".join(params[3:]))
    exec(compile(source, __file__, "exec"), namespace)
    loops = namespace[f"{name}_serial"], namespace[f"{name}_parallel"]
    wheres = ("one thread", "numba's threads (up to 64 chunks, take_chunk's queue)")
    for f, where in zip(loops, wheres, strict=True):
        f.__doc__ = f"``{state.py_func.__name__}`` for the states lo..hi-1, on {where}."
    serial, parallel = (njit(**PARALLEL_PIPELINE)(f) for f in loops)
    namespace["serial"] = serial  # what the threaded loop calls per chunk
    return Drivers(serial, parallel)


@njit(inline="always", **JIT)
def forward_dynamics_state(i, ws, n, P, Q, QD, TAU, H, has_h, out, status):
    h = H[i] if has_h else H[0]
    q, qd, tau = Q[i], QD[i], TAU[i]
    st = input_status(q, qd, tau, h, has_h)
    if st == STATUS_OK:
        st = forward_dynamics(P, n, q, qd, tau, h, has_h, ws, out[i])
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(inline="always", **JIT)
def inverse_dynamics_state(i, ws, n, P, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status):
    h = H[i] if has_h else H[0]
    st = input_status(Q[i], QD[i], QDD[i], h, has_h)
    if st == STATUS_OK:
        inverse_dynamics(P, n, Q[i], QD[i], QDD[i], h, has_h, with_friction, gravity_scale, ws, out[i])
        if not all_finite(out[i]):
            st = STATUS_NONFINITE
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(inline="always", **JIT)
def inertia_matrix_state(i, ws, n, P, Q, out, status):
    if not all_finite(Q[i]):
        status[i] = STATUS_BAD_INPUT
        return 1
    frames(P, n, Q[i], ws)
    body_inertias(P, n, ws)
    crba(P, n, ws, out[i])
    status[i] = STATUS_OK
    return 0


#: ``(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status)``: out[i] = qdd of state i
#: (``forward.forward_dynamics``), one state after another; what :data:`FORWARD_DYNAMICS` runs
#: for a wrench, for the states it leaves, and what the one-state kernel calls
FORWARD_DYNAMICS_STATEWISE = batched(forward_dynamics_state)
_FD_SERIAL, _FD_PARALLEL = FORWARD_DYNAMICS_STATEWISE


@njit(inline="always", **JIT)
def block_chunks(lo, hi):
    """(blocks of :data:`~lanes.LANES` states per chunk, chunks) for the threaded lanes drivers:
    up to 64 chunks of whole blocks over the states lo..hi-1 (the threads take them off a queue,
    :func:`take_chunk`)."""
    blocks = (hi - lo) // LANES
    per = max(1, (blocks + 63) // 64)
    return per, max(1, (blocks + per - 1) // per)


@njit(inline="always", **JIT)
def block_chunk(lo, hi, per, nchunk, c):
    """The states a..b-1 of chunk c of :func:`block_chunks` (the last chunk ends at hi)."""
    a = lo + c * per * LANES
    return a, hi if c == nchunk - 1 else a + per * LANES


@njit(**JIT)
def lanes_left(i0, n, P, Q, QD, TAU, H, has_h, V, out, status):
    """The states i0 .. i0 + LANES - 1 of a block whose lanes (``forward_dynamics_lanes``, just
    run into ``V``) did not all stand: a lane that stands gives its result; one with a Coulomb
    joint at rest takes the per-state kernel's stick-slip on the lane's factors of B and its
    solve (``lanes.lane_stick_slip``, what
    the simulation's lanes do), bit for bit the per-state kernel's result; a state with a
    non-finite input, or whose stick-slip fails, the per-state kernel, which gives its status.
    Returns the number that failed; ``has_h`` is False (passed on as a value: for a literal
    False numba would compile the statewise driver again). Out of line, called only for such a
    block: inlined into :func:`forward_dynamics_serial`, the stick-slip left LLVM's lanes loops
    scalar (PUMA 560 at 4096 states on 2 threads, 210 -> 340 ns per state). Before it, each such
    state was computed again by the per-state kernel in a call of its own, with a workspace of
    its own (PUMA 560 at 4096 states at rest: 4.8x the time of moving states, the Panda 6.1x)."""
    ws = workspace(n)
    bad = 0
    for l in range(LANES):
        i = i0 + l
        if input_status(Q[i], QD[i], TAU[i], H[0], False) != STATUS_OK:
            bad += _FD_SERIAL(i, i + 1, n, P, Q, QD, TAU, H, has_h, out, status)
        elif lane_stands(P, n, V, l):
            lane_result(n, V, l, out[i])
            status[i] = STATUS_OK
        elif lane_solved(n, V, l) and lane_stick_slip(P, n, V, l, ws, out[i]):
            status[i] = STATUS_OK
        else:
            bad += _FD_SERIAL(i, i + 1, n, P, Q, QD, TAU, H, has_h, out, status)
    return bad


@njit(**JIT)
def forward_dynamics_serial(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status):
    """``forward_dynamics_state`` for the states lo..hi-1 on one thread: blocks of
    :data:`~lanes.LANES` states from lo in SIMD lanes (:mod:`~armgym.dynamics.kernels.lanes`),
    a block where a lane does not stand (a joint at rest, a bad input, a failure) by
    :func:`lanes_left`, and the last hi - lo mod LANES states one by one. With a wrench, every
    state one by one. Compiled on its own and called per chunk by
    :func:`forward_dynamics_parallel` (an early prototype, PUMA 560 at 4096 states: 257 ns per
    state, against 449 with the lanes inlined into the ``prange`` loop); it calls the statewise
    driver rather than inlining it."""
    if has_h or hi - lo < LANES:  # no block: the scratch below would be made for nothing
        return _FD_SERIAL(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status)
    V = np.empty(scratch_size(n))  # zeroing it all took 5 %: only block 0's AW rows are read unwritten
    V[F_AW * LANES : (F_AW + 3) * LANES] = 0.0
    bad = 0
    i0 = lo
    while i0 + LANES <= hi:
        forward_dynamics_lanes(P, n, Q, QD, TAU, i0, V)
        stand = True
        for l in range(LANES):
            i = i0 + l
            if not (lane_stands(P, n, V, l) and input_status(Q[i], QD[i], TAU[i], H[0], False) == STATUS_OK):
                stand = False
                break
        if stand:
            for l in range(LANES):
                lane_result(n, V, l, out[i0 + l])
                status[i0 + l] = STATUS_OK
        else:
            bad += lanes_left(i0, n, P, Q, QD, TAU, H, has_h, V, out, status)
        i0 += LANES
    return bad + _FD_SERIAL(i0, hi, n, P, Q, QD, TAU, H, has_h, out, status)


@njit(**PARALLEL_PIPELINE)
def forward_dynamics_parallel(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status):
    """:func:`forward_dynamics_serial` on numba's threads, over up to 64 chunks of whole blocks
    (the last chunk ends at hi), so every state takes the same path as on one thread. With a
    wrench, the statewise threaded driver."""
    if has_h:
        return _FD_PARALLEL(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status)
    per, nchunk = block_chunks(lo, hi)
    taken, bad = np.zeros(1, np.int64), np.zeros(nchunk, np.int64)
    for s in prange(nchunk):  # slots that take chunks off the queue (take_chunk)
        c = take_chunk(taken)
        while c < nchunk:
            a, b = block_chunk(lo, hi, per, nchunk, c)
            bad[s] += forward_dynamics_serial(a, b, n, P, Q, QD, TAU, H, has_h, out, status)
            c = take_chunk(taken)
    return bad.sum()


#: ``(lo, hi, n, P, Q, QD, TAU, H, has_h, out, status)``: out[i] = qdd of state i
#: (``forward.forward_dynamics``), without a wrench in SIMD lanes (:func:`forward_dynamics_serial`)
FORWARD_DYNAMICS = Drivers(forward_dynamics_serial, forward_dynamics_parallel)
#: ``(lo, hi, n, P, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status)``: out[i] =
#: tau of state i by recursive Newton-Euler (``newton_euler.inverse_dynamics``)
INVERSE_DYNAMICS = batched(inverse_dynamics_state)
#: ``(lo, hi, n, P, Q, out, status)``: out[i] = B(q_i) (n, n) by composite rigid bodies
INERTIA_MATRIX = batched(inertia_matrix_state)
#: ``SIMULATE``'s arguments: ``simulate_state`` one state after another, what :data:`SIMULATE`
#: runs for the batches and states its lanes do not take
SIMULATE_STATEWISE = batched(simulate_state)
_SIM_STATEWISE_SERIAL = SIMULATE_STATEWISE.serial


@njit(inline="always", **JIT)
def _lanes_apply(lo, hi, P2, has_h, method, C2):
    """Whether the simulation of the states lo..hi-1 takes the lanes (:func:`simulate_lanes_serial`):
    one model, no wrench, semi-implicit Euler and no contact plane active for any of them."""
    if has_h or method != 0 or P2.shape[0] != 1:
        return False
    rows = (lo, hi) if C2.shape[0] > 1 else (0, 1)
    for r in range(rows[0], rows[1]):
        if C2[r, PLANE_ACTIVE] > 0.5:
            return False
    return True


@njit(**JIT)
def simulate_blocks(
    lo,
    hi,
    n,
    P2,
    Q,
    QD,
    U,
    H,
    has_h,
    dt,
    substeps,
    method,
    mode,
    ctrl,
    C2,
    Hout,
    status,
    todo,
    revolute,
    qd_scale,
    tools,
    features,
):
    """The blocks of :data:`~lanes.LANES` states from lo (up to hi) that the simulation's lanes
    take: where every state shares one model and there is no wrench, no contact plane and the
    integrator is semi-implicit Euler (the envs' Reach and Track), each block that
    ``simulation.block_in_lanes`` admits is stepped by ``simulation.simulate_block`` (bit for bit
    what ``simulate_state`` gives), and, where ``tools`` has a row per state, observed in lanes
    (``simulation.observe_block``, bit for bit what ``observe_state`` gives; ``revolute``,
    ``qd_scale``, ``tools``, ``features`` as in ``OBSERVE``, else empty). ``todo`` (hi - lo,)
    bool, True on entry: False for each state stepped (and observed) here. Compiled apart from
    the statewise drivers, which it does not call (so the two compile at once in the warm-up).
    Fewer than LANES states make no block: it returns before making its scratch (about 2 us of a
    single env's step)."""
    if hi - lo < LANES or not _lanes_apply(lo, hi, P2, has_h, method, C2):
        return
    P = P2[0]
    V = np.empty(scratch_size(n))
    V[F_AW * LANES : (F_AW + 3) * LANES] = 0.0  # as in forward_dynamics_serial
    redo = np.empty(LANES, np.bool_)
    ws = workspace(n)
    observe = tools.shape[0] == Q.shape[0]
    for i0 in range(lo, hi - LANES + 1, LANES):
        if block_in_lanes(i0, Q, QD, U):
            simulate_block(i0, V, redo, ws, n, P, Q, QD, U, dt, substeps, mode, ctrl, Hout, status)
            if observe:
                observe_block(i0, V, ws, n, P, Q, QD, revolute, qd_scale, tools, features, redo)
            todo[i0 - lo : i0 - lo + LANES] = redo


@njit(inline="always", **JIT)
def run_end(todo, a):
    """The end b of the run of states still to do that starts at a: todo[a:b] all True."""
    b = a
    while b < todo.shape[0] and todo[b]:
        b += 1
    return b


@njit(**JIT)
def simulate_lanes_serial(
    lo, hi, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status
):
    """``simulate_state`` for the states lo..hi-1 on one thread: the blocks the lanes take
    (:func:`simulate_blocks`), then every state they leave (a block they do not take, a state a
    block hands back, the last hi - lo mod LANES states, every state of a batch they do not take)
    by the statewise serial driver, runs of them in one call (each call allocates a workspace,
    about 1.3 us): :func:`step_observe_serial` observing nothing."""
    # no observation: empty arrays of the types an env step passes (one compilation of each)
    none = (np.empty(0, np.bool_), np.empty(0), np.empty((0, 4, 4)), np.empty((0, 0)))
    return step_observe_serial(
        lo, hi, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, *none, status
    )


@njit(**PARALLEL_PIPELINE)
def simulate_lanes_parallel(
    lo, hi, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status
):
    """:func:`simulate_lanes_serial` on numba's threads over up to 64 chunks of whole blocks (the
    last chunk ends at hi), so every state takes the same path as on one thread. Right for any
    batch; :func:`simulate_drivers` picks the statewise threaded driver for a batch the lanes do
    not take."""
    per, nchunk = block_chunks(lo, hi)
    taken, bad = np.zeros(1, np.int64), np.zeros(nchunk, np.int64)
    for s in prange(nchunk):  # slots that take chunks off the queue (take_chunk)
        c = take_chunk(taken)
        while c < nchunk:
            a, b = block_chunk(lo, hi, per, nchunk, c)
            bad[s] += simulate_lanes_serial(
                a, b, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status
            )
            c = take_chunk(taken)
    return bad.sum()


def simulate_drivers(has_h: bool, method: int, per_state_models: bool, contact: bool) -> Drivers:
    """The simulation drivers that step a batch fastest (both give the same results, bit for
    bit): :data:`SIMULATE` where its lanes can take the batch (no wrench, semi-implicit Euler,
    one model, no contact plane), else :data:`SIMULATE_STATEWISE`."""
    return SIMULATE_STATEWISE if has_h or method != 0 or per_state_models or contact else SIMULATE


#: ``(lo, hi, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, contact, Hout,
#: status)``: integrate the states in place (Q, QD) under commands U (N, n) for substeps * dt
#: seconds. P2: (1, L) one packed model for all, or (N, L) one per state (domain randomisation).
#: H: external wrenches (N, 6), or a (1, 6) dummy when has_h is False. method 0: semi-implicit
#: Euler, 1: RK4. mode: CONTROL_* (``simulation.actuate``); ctrl (CTRL_ROWS, n): the
#: actuation-and-bounds record (CTRL_* rows). contact (1, PLANE_SIZE) or (N, PLANE_SIZE): plane
#: records (PLANE_* columns). Hout (N, 6) receives the contact wrench at the end (a (0, 6) array
#: skips it). A failed state keeps its value from before the step. Blocks of 16 states in SIMD
#: lanes where the batch allows (:func:`simulate_lanes_serial`), bit for bit what state by state gives.
SIMULATE = Drivers(simulate_lanes_serial, simulate_lanes_parallel)
#: ``(lo, hi, n, P2, Q, QD, revolute, qd_scale, tools, features)``: the tool poses (N, 4, 4) and
#: joint features of what an env observes (``simulation.observe_state``)
OBSERVE = batched(observe_state)
#: ``(lo, hi, n, P, Q, QD, QDD, H, has_h, DQ, DQD, status)``: DQ[i], DQD[i] (n, n) = d tau / d q,
#: d tau / d qd of inverse dynamics at state i, friction included (``derivatives``)
INVERSE_DYNAMICS_DERIVATIVES = batched(inverse_dynamics_derivatives_state)
#: ``(lo, hi, n, P, Q, QD, TAU, H, has_h, QDD, DQ, DQD, DTAU, status)``: QDD[i] and its
#: derivatives d qdd / d q, d qd, d tau (n, n) at state i (``derivatives``)
FORWARD_DYNAMICS_DERIVATIVES = batched(forward_dynamics_derivatives_state)


_ID_SERIAL = INVERSE_DYNAMICS.serial
_IDD_SERIAL, _FDD_SERIAL = INVERSE_DYNAMICS_DERIVATIVES.serial, FORWARD_DYNAMICS_DERIVATIVES.serial
_OBS_SERIAL = OBSERVE.serial

# The one-state kernels below call the serial drivers with the state range, the flags and the
# gravity scale as computed values, not as constants: numba types a constant argument as a literal
# and compiled each serial driver a second time for those literal types (measured: the
# warm-up's in-process drivers then had two signatures each, and a cold start paid both).


@njit(**JIT)
def forward_dynamics_one(n, P, q, qd, tau, H, out):
    """One state as vectors (n,), no wrench (H: the (1, 6) dummy): the serial driver on their
    (1, n) views, made in compiled code (from Python the views and the status array cost about
    1 us of a 4 us call); returns the state's status."""
    status = np.empty(1, np.int64)
    lo = n - n
    Q, QD, TAU = q.reshape(1, n), qd.reshape(1, n), tau.reshape(1, n)
    _FD_SERIAL(lo, lo + 1, n, P, Q, QD, TAU, H, n < 0, out.reshape(1, n), status)
    return status[0]


@njit(**JIT)
def inverse_dynamics_one(n, P, q, qd, qdd, H, out):
    """As :func:`forward_dynamics_one`, for inverse dynamics with friction and full gravity."""
    status = np.empty(1, np.int64)
    lo = n - n
    Q, QD, QDD = q.reshape(1, n), qd.reshape(1, n), qdd.reshape(1, n)
    _ID_SERIAL(lo, lo + 1, n, P, Q, QD, QDD, H, n < 0, n > 0, float(lo + 1), out.reshape(1, n), status)
    return status[0]


@njit(**JIT)
def inverse_dynamics_derivatives_one(n, P, q, qd, qdd, H, dq, dqd):
    """As :func:`forward_dynamics_one`, for the derivatives of inverse dynamics (dq, dqd (n, n))."""
    status = np.empty(1, np.int64)
    lo = n - n
    Q, QD, QDD = q.reshape(1, n), qd.reshape(1, n), qdd.reshape(1, n)
    _IDD_SERIAL(lo, lo + 1, n, P, Q, QD, QDD, H, n < 0, dq.reshape(1, n, n), dqd.reshape(1, n, n), status)
    return status[0]


@njit(**JIT)
def forward_dynamics_derivatives_one(n, P, q, qd, tau, H, qdd, dq, dqd, dtau):
    """As :func:`forward_dynamics_one`, for qdd and its derivatives (dq, dqd, dtau (n, n))."""
    status = np.empty(1, np.int64)
    lo = n - n
    Q, QD, TAU = q.reshape(1, n), qd.reshape(1, n), tau.reshape(1, n)
    shape = (1, n, n)
    D, DD, DT = dq.reshape(shape), dqd.reshape(shape), dtau.reshape(shape)
    _FDD_SERIAL(lo, lo + 1, n, P, Q, QD, TAU, H, n < 0, qdd.reshape(1, n), D, DD, DT, status)
    return status[0]


@njit(**JIT)
def step_observe_serial(
    lo,
    hi,
    n,
    P2,
    Q,
    QD,
    U,
    H,
    has_h,
    dt,
    substeps,
    method,
    mode,
    ctrl,
    C2,
    Hout,
    revolute,
    qd_scale,
    tools,
    features,
    status,
):
    """An env step over the states lo..hi-1 on one thread: ``SIMULATE``, then ``OBSERVE`` at the
    states it leaves (tool poses and joint features, as ``OBSERVE``). The blocks the simulation's
    lanes take are observed in the lanes right after their step (:func:`simulate_blocks`); every
    state they leave is stepped by the statewise serial driver and observed by the observation's,
    runs of them in one call each (``tools`` empty: no observation). Returns the number of failed
    steps."""
    todo = np.ones(hi - lo, np.bool_)  # the states still to step (and observe) state by state
    observe = tools.shape[0] == Q.shape[0]
    simulate_blocks(
        lo,
        hi,
        n,
        P2,
        Q,
        QD,
        U,
        H,
        has_h,
        dt,
        substeps,
        method,
        mode,
        ctrl,
        C2,
        Hout,
        status,
        todo,
        revolute,
        qd_scale,
        tools,
        features,
    )
    bad = 0
    a = 0
    while a < hi - lo:  # each run of states left in one call
        b = run_end(todo, a)
        if b > a:
            bad += _SIM_STATEWISE_SERIAL(
                lo + a, lo + b, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status
            )
            if observe:
                _OBS_SERIAL(lo + a, lo + b, n, P2, Q, QD, revolute, qd_scale, tools, features)
        a = b + 1
    return bad


@njit(**PARALLEL_PIPELINE)
def step_observe_parallel(
    lo,
    hi,
    n,
    P2,
    Q,
    QD,
    U,
    H,
    has_h,
    dt,
    substeps,
    method,
    mode,
    ctrl,
    C2,
    Hout,
    revolute,
    qd_scale,
    tools,
    features,
    status,
):
    """:func:`step_observe_serial` on numba's threads over up to 64 chunks of whole blocks (the
    last chunk ends at hi), so every state takes the same path as on one thread."""
    per, nchunk = block_chunks(lo, hi)
    taken, bad = np.zeros(1, np.int64), np.zeros(nchunk, np.int64)
    for s in prange(nchunk):  # slots that take chunks off the queue (take_chunk)
        c = take_chunk(taken)
        while c < nchunk:
            a, b = block_chunk(lo, hi, per, nchunk, c)
            bad[s] += step_observe_serial(
                a,
                b,
                n,
                P2,
                Q,
                QD,
                U,
                H,
                has_h,
                dt,
                substeps,
                method,
                mode,
                ctrl,
                C2,
                Hout,
                revolute,
                qd_scale,
                tools,
                features,
                status,
            )
            c = take_chunk(taken)
    return bad.sum()


#: ``(lo, hi, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, revolute,
#: qd_scale, tools, features, status)``: an env step, ``SIMULATE`` then ``OBSERVE`` at the states
#: it leaves, in one call (:func:`step_observe_serial`); bit for bit what the two give
STEP_OBSERVE = Drivers(step_observe_serial, step_observe_parallel)
