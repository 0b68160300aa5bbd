"""The environments' simulation: actuation (torque or PD at the simulation rate), a compliant
contact plane, semi-implicit Euler or RK4 substeps, and the impulse that stops a Coulomb joint
whose velocity would reverse within a step.

The readable twins of the actuation and contact laws are
:func:`armgym.dynamics.simulator.actuation_torque` and :func:`~armgym.dynamics.simulator.contact_wrench`
(tested equal to these kernels).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import uint64 as u64

from armgym.dynamics.kernels.common import (
    JIT,
    PARALLEL_PIPELINE,
    STATUS_EXPLODED,
    STATUS_NONFINITE,
    STATUS_NOT_PD,
    STATUS_OK,
    STATUS_OUT_OF_RANGE,
    cross,
    input_status,
    workspace,
)
from armgym.dynamics.kernels.forward import (
    cholesky_solve,
    forward_dynamics_at_frames,
    inverse_columns,
    ldl_factor,
)
from armgym.dynamics.kernels.kinematics import body_inertias, frames, tool_point
from armgym.dynamics.kernels.lanes import (
    BLOCK,
    F_COS,
    F_Q,
    F_QB,
    F_QD,
    F_SIN,
    F_U,
    F_X,
    LANES,
    flag_rows,
    forward_dynamics_loaded,
    lane_at_rest,
    lane_factors,
    lane_frames,
    lane_solved,
    lane_stick_slip,
    load_block,
)
from armgym.dynamics.kernels.newton_euler import crba
from armgym.dynamics.kernels.trig import sincos
from armgym.dynamics.layout import (
    CONTROL_POSITION,
    CONTROL_TORQUE,
    CTRL_KD,
    CTRL_KP,
    CTRL_Q_HIGH,
    CTRL_Q_LOW,
    CTRL_QD_BOUND,
    CTRL_TAU_MAX,
    G_SIZE,
    G_TOOL,
    J_FS,
    J_SIZE,
    J_THETA,
    PLANE_ACTIVE,
    PLANE_DAMPING,
    PLANE_FRICTION,
    PLANE_NORMAL,
    PLANE_POINT,
    PLANE_STIFFNESS,
)

#: rows of ``Workspace.steps`` (14, max(n, 6)), the integrator's scratch vectors
QDD = 0  # acceleration of the current stage
QS, QDS = 1, 2  # RK4 stage position and velocity
DQ, DQD = 3, 4  # RK4: derivatives of q and qd at the last stage
QD_BEFORE = 5  # velocity before the substep (reversal test)
Q0, QD0 = 6, 7  # RK4: the state at the start of the substep
DQ_ACC, DQD_ACC = 8, 9  # RK4: weighted sums of the stage derivatives
TAU = 10  # joint torques of the actuation
WRENCH = 11  # (first 6 entries) wrench on the tool: contact plus external
Q_SAVED, QD_SAVED = 12, 13  # the state before the step, restored if the step fails


@njit(inline="always", **JIT)
def actuate(n, q, qd, u, mode, ctrl, tau):
    """Joint torques from the command u: the torque itself, or a PD law at the simulation rate
    towards a position (mode 1) or velocity (mode 2) target, saturated at the torque limit
    (``ctrl`` rows CTRL_KP, CTRL_KD, CTRL_TAU_MAX; :func:`actuation`)."""
    for j in range(n):
        tau[j] = actuation(j, q[j], qd[j], u[j], mode, ctrl)


@njit(inline="always", **JIT)
def actuation(j, q, qd, u, mode, ctrl):
    """Joint j's torque of :func:`actuate` from its position, velocity and command."""
    if mode == CONTROL_TORQUE:
        return u
    if mode == CONTROL_POSITION:
        t = ctrl[CTRL_KP, j] * (u - q) - ctrl[CTRL_KD, j] * qd
    else:
        t = ctrl[CTRL_KD, j] * (u - qd)
    return min(max(t, -ctrl[CTRL_TAU_MAX, j]), ctrl[CTRL_TAU_MAX, j])


@njit(inline="always", **JIT)
def contact_wrench(P, n, q, qd, contact, ws, h):
    """Wrench h (6,) the tool exerts on a compliant plane (what enters as -J^T h).

    ``contact``: the plane record (PLANE_* columns). Penetration delta = (point - p_e) . n;
    normal force f_n = max(0, k delta + d (-v_e . n)) while delta > 0; tangential friction
    mu f_n against the sliding velocity (smoothed below 1 mm/s)."""
    frames(P, n, q, ws)
    contact_wrench_at_frames(n, qd, contact, ws, h)


@njit(inline="always", **JIT)
def contact_wrench_at_frames(n, qd, contact, ws, h):
    """:func:`contact_wrench` with ``ws`` already holding :func:`frames` at q (its tool point
    and joint motion subspaces are what it reads)."""
    for c in range(6):
        h[c] = 0.0
    pe, S = ws.pe, ws.S
    n0, n1, n2 = contact[PLANE_NORMAL], contact[PLANE_NORMAL + 1], contact[PLANE_NORMAL + 2]
    x0, x1, x2 = contact[PLANE_POINT], contact[PLANE_POINT + 1], contact[PLANE_POINT + 2]
    delta = (x0 - pe[0]) * n0 + (x1 - pe[1]) * n1 + (x2 - pe[2]) * n2
    if delta <= 0.0:
        return
    v0 = v1 = v2 = 0.0
    for j in range(n):
        c0, c1, c2 = cross(S[j, 0], S[j, 1], S[j, 2], pe[0], pe[1], pe[2])
        v0 += (S[j, 3] + c0) * qd[j]
        v1 += (S[j, 4] + c1) * qd[j]
        v2 += (S[j, 5] + c2) * qd[j]
    vn = v0 * n0 + v1 * n1 + v2 * n2
    fn = contact[PLANE_STIFFNESS] * delta - contact[PLANE_DAMPING] * vn
    if fn <= 0.0:
        return
    t0, t1, t2 = v0 - vn * n0, v1 - vn * n1, v2 - vn * n2
    speed = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + 1e-6)
    mu = contact[PLANE_FRICTION]
    # force of the surface on the tool, then h = -that
    h[0] = -(fn * n0 - mu * fn * t0 / speed)
    h[1] = -(fn * n1 - mu * fn * t1 / speed)
    h[2] = -(fn * n2 - mu * fn * t2 / speed)


@njit(inline="always", **JIT)
def acceleration(P, n, q, qd, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd):
    """qdd at (q, qd) under the command u, the external wrench and the contact plane. The link
    frames at q are computed once, for the contact wrench and the forward dynamics."""
    tau, h = k[TAU], k[WRENCH, :6]
    actuate(n, q, qd, u, mode, ctrl, tau)
    frames(P, n, q, ws)
    use_h = has_h
    if contact[PLANE_ACTIVE] > 0.5:
        contact_wrench_at_frames(n, qd, contact, ws, h)
        if has_h:
            for c in range(6):
                h[c] += h_ext[c]
        use_h = True
    elif has_h:
        for c in range(6):
            h[c] = h_ext[c]
    return forward_dynamics_at_frames(P, n, q, qd, tau, h, use_h, ws, qdd)


@njit(inline="always", **JIT)
def step_state(P, n, q, qd, u, h_ext, has_h, dt, substeps, method, mode, ctrl, contact, ws):
    """Advance one state by ``substeps`` steps of ``dt``; returns a status code.

    method 0: semi-implicit Euler (qd += dt qdd; q += dt qd); method 1: classic RK4. The command
    is held over the step; torques, PD feedback and contact forces are evaluated at every stage.
    A joint with Coulomb friction whose velocity would reverse within a step is stopped at 0
    instead; the stick-slip test of the next step decides whether it stays. A velocity beyond its
    bound after a substep before the last ends the step as STATUS_EXPLODED
    (:func:`beyond_bound`); the end state's bounds are :func:`bounds_status`'s.

    The Euler steps (the envs' default) are inlined into the drivers' loops; RK4 is a separate
    compiled call per state. Measured: a call per state costs about 0.3 us on 2 threads (numba
    counts references to each of the workspace's arrays going in and out), which was most of a
    two-link Euler substep; inlining RK4 as well would more than double the simulation's compile
    time.
    """
    if method == 0:
        return euler_steps(P, n, q, qd, u, h_ext, has_h, dt, substeps, mode, ctrl, contact, ws)
    return rk4_steps(P, n, q, qd, u, h_ext, has_h, dt, substeps, mode, ctrl, contact, ws)


@njit(inline="always", **JIT)
def euler_steps(P, n, q, qd, u, h_ext, has_h, dt, substeps, mode, ctrl, contact, ws):
    """``substeps`` semi-implicit Euler steps of one state (:func:`step_state`)."""
    k = ws.steps
    qdd = k[QDD]
    for s in range(substeps):
        for j in range(n):
            k[QD_BEFORE, j] = qd[j]  # velocity before the step
        st = acceleration(P, n, q, qd, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd)
        if st != STATUS_OK:
            return st
        for j in range(n):
            qd[j] += dt * qdd[j]
        stops = reversed_joints(P, n, qd, k[QD_BEFORE], ws.idx2)
        # have_B as a computed bool: numba compiled stop_reversals apart for Literal[bool] True and False
        if stops > 0 and not stop_reversals(P, n, q, qd, stops, ws, n > 0):
            return STATUS_NOT_PD
        for j in range(n):
            q[j] += dt * qd[j]
        for j in range(n):
            if not (np.isfinite(q[j]) and np.isfinite(qd[j])):
                return STATUS_NONFINITE
        if s < substeps - 1 and beyond_bound(n, qd, ctrl):
            return STATUS_EXPLODED
    return STATUS_OK


@njit(inline="always", **JIT)
def beyond_bound(n, qd, ctrl):
    """Whether a velocity is beyond its bound (``ctrl`` row CTRL_QD_BOUND) after a substep: the
    step has exploded even if the velocity comes back under the bound by its end (a torque far
    beyond the limits once moved a revolute joint 11,000 rad in 6 ms and left it at rest, its
    velocity reversed by the centrifugal terms and stopped by the Coulomb impulse)."""
    for j in range(n):
        if abs(qd[j]) > ctrl[CTRL_QD_BOUND, j]:
            return True
    return False


@njit(**PARALLEL_PIPELINE)
def rk4_steps(P, n, q, qd, u, h_ext, has_h, dt, substeps, mode, ctrl, contact, ws):
    """``substeps`` classic RK4 steps of one state (:func:`step_state`)."""
    k = ws.steps
    qdd = k[QDD]
    for s in range(substeps):
        for j in range(n):
            k[QD_BEFORE, j] = qd[j]  # velocity before the step
        q0, qd0 = k[Q0], k[QD0]
        for j in range(n):
            q0[j], qd0[j] = q[j], qd[j]
        dq_acc, dqd_acc = k[DQ_ACC], k[DQD_ACC]
        for j in range(n):
            dq_acc[j] = 0.0
            dqd_acc[j] = 0.0
        qs, qds = k[QS], k[QDS]
        for stage in range(4):
            c = 0.0 if stage == 0 else (0.5 if stage < 3 else 1.0)
            if stage == 0:
                for j in range(n):
                    qs[j], qds[j] = q0[j], qd0[j]
            else:
                for j in range(n):
                    qs[j] = q0[j] + c * dt * k[DQ, j]
                    qds[j] = qd0[j] + c * dt * k[DQD, j]
            st = acceleration(P, n, qs, qds, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd)
            if st != STATUS_OK:
                return st
            w = 1.0 if stage in (0, 3) else 2.0
            for j in range(n):
                k[DQ, j] = qds[j]  # derivative of q at this stage
                k[DQD, j] = qdd[j]  # derivative of qd at this stage
                dq_acc[j] += w * qds[j]
                dqd_acc[j] += w * qdd[j]
        for j in range(n):
            q[j] = q0[j] + dt / 6.0 * dq_acc[j]
            qd[j] = qd0[j] + dt / 6.0 * dqd_acc[j]
        stops = reversed_joints(P, n, qd, k[QD_BEFORE], ws.idx2)
        if stops > 0 and not stop_reversals(P, n, q, qd, stops, ws, n < 0):  # have_B False, computed
            return STATUS_NOT_PD
        for j in range(n):
            if not (np.isfinite(q[j]) and np.isfinite(qd[j])):
                return STATUS_NONFINITE
        if s < substeps - 1 and beyond_bound(n, qd, ctrl):
            return STATUS_EXPLODED
    return STATUS_OK


@njit(**PARALLEL_PIPELINE)
def stop_reversals(P, n, q, qd, k, ws, have_B):
    """Stop the k Coulomb joints whose velocity reversed during the step, listed in ``ws.idx2``
    by :func:`reversed_joints` (:func:`stop_impulse`). Out of line: the steps call it only when
    a joint reversed.

    ``have_B``: the workspace holds what :func:`~armgym.dynamics.kernels.forward.forward_dynamics`
    left at this q, as a semi-implicit Euler step has it: the factors of B(q) in ``ws.L``; else
    B(q) is computed here."""
    if not have_B:
        frames(P, n, q, ws)
        body_inertias(P, n, ws)
        crba(P, n, ws, ws.B, False)
    return stop_impulse(n, qd, k, ws.idx2, ws.B, ws.L, have_B, ws.X, ws.A, ws.e, ws.x)


@njit(inline="always", **JIT)
def reversed_joints(P, n, qd, qd_before, idx2):
    """The Coulomb joints whose velocity reversed in the step into ``idx2``; returns their number."""
    k = n - n  # 0, typed int64 (as in forward.forward_dynamics: one signature of stop_reversals)
    for j in range(n):
        if P[G_SIZE + J_SIZE * j + J_FS] > 0.0 and qd[j] * qd_before[j] < 0.0:
            idx2[k] = j
            k += 1
    return k


@njit(inline="always", **JIT)
def stop_impulse(n, qd, k, idx2, B, L, factored, X, A, e, y):
    """The joint-space impulse that zeroes exactly the velocities of the k joints ``idx2``:
    qd+ = qd - B^-1 E (E^T B^-1 E)^-1 E^T qd. It removes 1/2 qd_S^T (E^T B^-1 E)^-1 qd_S >= 0 of
    kinetic energy and no other joint is jerked more than the inertial coupling requires.
    ``factored``: ``L`` holds the factors of B(q) (``ldl_factor``), else ``B`` its lower triangle
    and B is factorised here, once for the k columns of B^-1 E. False if it is not positive
    definite. ``X``, ``A`` (n, n), ``e``, ``y`` (n,): scratch."""
    if not factored and not ldl_factor(B, n, L):
        return False
    inverse_columns(L, n, idx2, k, e, y, X)
    for r in range(k):
        for c in range(k):
            A[r, c] = X[idx2[r], c]
        e[r] = qd[idx2[r]]
    if not cholesky_solve(A, k, e, L, y):
        return False
    for j in range(n):
        for c in range(k):
            qd[j] -= X[j, c] * y[c]
    for r in range(k):
        qd[idx2[r]] = 0.0
    return True


@njit(inline="always", **JIT)
def simulate_state(i, ws, n, P2, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status):
    """Advance state i of the batch (``drivers.SIMULATE``); 1 if it failed (its status is not
    STATUS_OK), else 0."""
    saved = ws.steps  # rows Q_SAVED, QD_SAVED: indexed, not viewed (numba's parfor compilation of
    # this inlined code mishandled row views here: a failed step restored the wrong values)
    P = P2[i] if P2.shape[0] > 1 else P2[0]
    contact = C2[i] if C2.shape[0] > 1 else C2[0]
    h = H[i] if has_h else H[0]
    q, qd = Q[i], QD[i]
    st = input_status(q, qd, U[i], h, has_h)
    if st != STATUS_OK:
        status[i] = st
        return 1
    for j in range(n):
        saved[Q_SAVED, j], saved[QD_SAVED, j] = q[j], qd[j]
    st = step_state(P, n, q, qd, U[i], h, has_h, dt, substeps, method, mode, ctrl, contact, ws)
    if st == STATUS_OK:
        st = bounds_status(n, q, qd, ctrl)
    if st != STATUS_OK:  # the state before the step is kept: nothing non-finite leaves the kernel
        for j in range(n):
            q[j], qd[j] = saved[Q_SAVED, j], saved[QD_SAVED, j]
    if Hout.shape[0] == Q.shape[0]:  # the contact wrench at the end state
        for c in range(6):
            Hout[i, c] = 0.0
        if contact[PLANE_ACTIVE] > 0.5 and st == STATUS_OK:
            contact_wrench(P, n, q, qd, contact, ws, Hout[i])
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(inline="always", **JIT)
def bounds_status(n, q, qd, ctrl):
    """STATUS_OK, or STATUS_EXPLODED for a velocity beyond its bound (``ctrl`` row
    CTRL_QD_BOUND), or STATUS_OUT_OF_RANGE for a position outside CTRL_Q_LOW .. CTRL_Q_HIGH (the
    last joint out decides)."""
    st = STATUS_OK
    for j in range(n):
        if abs(qd[j]) > ctrl[CTRL_QD_BOUND, j]:
            st = STATUS_EXPLODED
        elif q[j] < ctrl[CTRL_Q_LOW, j] or q[j] > ctrl[CTRL_Q_HIGH, j]:
            st = STATUS_OUT_OF_RANGE
    return st


@njit(inline="always", **JIT)
def block_in_lanes(i0, Q, QD, U):
    """Whether the states i0 .. i0 + LANES - 1 start a step as :func:`simulate_block` needs: every
    input finite."""
    for i in range(i0, i0 + LANES):
        if input_status(Q[i], QD[i], U[i], U[i], False) != STATUS_OK:
            return False
    return True


@njit(inline="always", **JIT)
def simulate_block(i0, V, redo, ws, n, P, Q, QD, U, dt, substeps, mode, ctrl, Hout, status):
    """The semi-implicit Euler substeps of the states i0 .. i0 + LANES - 1 of a batch with one
    model, no wrench and no contact plane (``drivers.SIMULATE``'s common case), in SIMD lanes;
    the block starts as :func:`block_in_lanes` says.

    Each lane takes :func:`euler_steps`' operations in the same order, so the result is the
    per-state step's bit for bit. The block's q, qd and command stay in the lanes' rows of ``V``
    over the substeps, and these run over all lanes at once: the actuation, the forward dynamics
    (:func:`~armgym.dynamics.kernels.lanes.forward_dynamics_loaded`), the velocity and position
    updates, the test for reversed Coulomb joints and the tests for a failure. One lane at a time
    take only the stick-slip where a Coulomb joint is at rest
    (:func:`~armgym.dynamics.kernels.lanes.lane_stick_slip`) and the impulse that stops a joint
    whose velocity reversed (:func:`stop_impulse`, on the lane's factors of B, as the per-state
    step reuses its own). All of it is inlined: a call out of line that takes the workspace costs
    about 0.3 us (numba's reference counts of its arrays), more than the lanes save on a state.

    A lane where any of these would fail is marked (its flag row) and the rest of its arithmetic
    ignored; the lanes that did not fail are written back to Q and QD, and those that did come
    back untouched with ``redo[l]`` True, for the caller to step again by :func:`simulate_state`,
    which gives their status. ``V``: the lanes' scratch; ``redo`` (LANES,) bool; ``ws``: a
    workspace for the scalar parts."""
    W = LANES
    fail, rev = flag_rows(n)
    load_block(n, Q, QD, U, F_U, i0, V)
    for l in range(W):
        V[u64(fail + l)] = 0.0
    steps = ws.steps
    qdd, qd, qd_before = steps[QDD], steps[QDS], steps[QD_BEFORE]
    for s in range(substeps):
        for j in range(n):
            q_, qd_, u_, qb_, x_ = _rows(j)
            for l in range(W):
                V[u64(qb_ + l)] = V[u64(qd_ + l)]
                V[u64(x_ + l)] = actuation(j, V[u64(q_ + l)], V[u64(qd_ + l)], V[u64(u_ + l)], mode, ctrl)
        forward_dynamics_loaded(P, n, V)
        for l in range(W):
            if V[u64(fail + l)] != 0.0:
                continue
            if not lane_solved(n, V, l):
                V[u64(fail + l)] = 1.0
            elif lane_at_rest(P, n, V, l):
                if lane_stick_slip(P, n, V, l, ws, qdd):
                    for j in range(n):
                        V[u64(_rows(j)[4] + l)] = qdd[j]
                else:
                    V[u64(fail + l)] = 1.0
        for l in range(W):
            V[u64(rev + l)] = 0.0
        for j in range(n):
            _, qd_, _, qb_, x_ = _rows(j)
            coulomb = P[G_SIZE + J_SIZE * j + J_FS] > 0.0
            for l in range(W):
                v = V[u64(qd_ + l)] + dt * V[u64(x_ + l)]
                V[u64(qd_ + l)] = v
                V[u64(rev + l)] = 1.0 if (v * V[u64(qb_ + l)] < 0.0) & coulomb else V[u64(rev + l)]
        for l in range(W):
            if V[u64(rev + l)] == 0.0 or V[u64(fail + l)] != 0.0:
                continue
            for j in range(n):
                _, qd_, _, qb_, _ = _rows(j)
                qd[j], qd_before[j] = V[u64(qd_ + l)], V[u64(qb_ + l)]
            k = reversed_joints(P, n, qd, qd_before, ws.idx2)
            lane_factors(n, V, l, ws.L)
            if stop_impulse(n, qd, k, ws.idx2, ws.B, ws.L, True, ws.X, ws.A, ws.e, ws.x):
                for j in range(n):
                    V[u64(_rows(j)[1] + l)] = qd[j]
            else:
                V[u64(fail + l)] = 1.0
        last = s == substeps - 1
        for j in range(n):
            q_, qd_, _, _, _ = _rows(j)
            bound = np.inf if last else ctrl[CTRL_QD_BOUND, j]
            for l in range(W):
                v = V[u64(q_ + l)] + dt * V[u64(qd_ + l)]
                V[u64(q_ + l)] = v
                w = V[u64(qd_ + l)]
                ok = np.isfinite(v) & np.isfinite(w) & (abs(w) <= bound)
                V[u64(fail + l)] = V[u64(fail + l)] if ok else 1.0
    for j in range(n):  # the bounds at the end (bounds_status)
        q_, qd_, _, _, _ = _rows(j)
        bound, low, high = ctrl[CTRL_QD_BOUND, j], ctrl[CTRL_Q_LOW, j], ctrl[CTRL_Q_HIGH, j]
        for l in range(W):
            v, w = V[u64(q_ + l)], V[u64(qd_ + l)]
            out = (abs(w) > bound) | (v < low) | (v > high)
            V[u64(fail + l)] = 1.0 if out else V[u64(fail + l)]
    for l in range(W):
        i = i0 + l
        redo[l] = V[u64(fail + l)] != 0.0
        if not redo[l]:
            for j in range(n):
                q_, qd_, _, _, _ = _rows(j)
                Q[i, j], QD[i, j] = V[u64(q_ + l)], V[u64(qd_ + l)]
            if Hout.shape[0] == Q.shape[0]:  # no contact plane: no contact wrench
                for c in range(6):
                    Hout[i, c] = 0.0
            status[i] = STATUS_OK


@njit(inline="always", **JIT)
def _rows(j):
    """Where joint j's rows of q, qd, the command, the velocity before the substep and x start
    in the lanes' scratch."""
    bj = (j + 1) * BLOCK
    return bj + F_Q * LANES, bj + F_QD * LANES, bj + F_U * LANES, bj + F_QB * LANES, bj + F_X * LANES


@njit(inline="always", **JIT)
def tool_pose(P, n, q, ws, out):
    """The tool pose (4, 4) in the base frame at q, into ``out``."""
    frames(P, n, q, ws)
    pose_from_frames(P, n, ws, out)


@njit(inline="always", **JIT)
def pose_from_frames(P, n, ws, out):
    """:func:`tool_pose` from ``ws`` holding the last link's frame (``ws.R[n - 1]``) and the tool
    point (``ws.pe``)."""
    R = ws.R
    for r in range(3):
        for c in range(3):
            out[r, c] = (
                R[n - 1, r, 0] * P[G_TOOL + c]
                + R[n - 1, r, 1] * P[G_TOOL + 4 + c]
                + R[n - 1, r, 2] * P[G_TOOL + 8 + c]
            )
        out[r, 3] = ws.pe[r]
    out[3, 0] = out[3, 1] = out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(**PARALLEL_PIPELINE)
def tool_poses(P2, n, Q, out):
    """Tool poses (N, 4, 4) in the base frame for a (N, n) batch (P2 as in ``SIMULATE``)."""
    ws = workspace(n)
    for i in range(Q.shape[0]):
        tool_pose(P2[i] if P2.shape[0] > 1 else P2[0], n, Q[i], ws, out[i])


@njit(inline="always", **JIT)
def observe_state(i, ws, n, P2, Q, QD, revolute, qd_scale, tools, features):
    """What an env observes of robot i (``drivers.OBSERVE``): its tool pose (4, 4) and joint
    features (2 n_R + n_P + n,) (:func:`joint_features`); P2 as in ``SIMULATE``. Returns 0."""
    P = P2[i] if P2.shape[0] > 1 else P2[0]
    tool_pose(P, n, Q[i], ws, tools[i])
    joint_features(P, n, Q[i], QD[i], revolute, qd_scale, ws.trig, features[i])
    return 0


@njit(inline="always", **JIT)
def joint_features(P, n, q, qd, revolute, qd_scale, trig, f):
    """The joint features ``f`` (2 n_R + n_P + n,) of one robot: cos q and sin q of the revolute
    joints, q of the prismatic ones, qd * qd_scale (``revolute`` (n,) bool, ``qd_scale`` (n,)).
    A joint whose DH angle offset is 0 has its cos and sin from the frames (``trig`` (n, 2), as
    :func:`~armgym.dynamics.kernels.kinematics.frames` leaves it): computed once, they were half
    of a two-link observation's cost."""
    n_rev = f.shape[0] - 2 * n  # the layout's 2 n_R + n_P + n is n_R + 2 n
    k = 0
    for j in range(n):
        if revolute[j]:
            if P[G_SIZE + J_SIZE * j + J_THETA] == 0.0:  # the DH angle is q: its cos and sin are known
                f[k], f[n_rev + k] = trig[j, 0], trig[j, 1]
            else:
                f[k], f[n_rev + k] = sincos(q[j])
            k += 1
    k = 2 * n_rev
    for j in range(n):
        if not revolute[j]:
            f[k] = q[j]
            k += 1
    for j in range(n):
        f[k + j] = qd[j] * qd_scale[j]


@njit(inline="always", **JIT)
def observe_block(i0, V, ws, n, P, Q, QD, revolute, qd_scale, tools, features, redo):
    """:func:`observe_state` for the states i0 .. i0 + LANES - 1 of a block that
    :func:`simulate_block` just stepped, but those with ``redo`` set: their link frames in SIMD
    lanes (``lanes.lane_frames``, bit for bit those of ``frames``), then each lane's tool pose and
    joint features from its last link frame and its cos and sin, copied into ``ws`` (the tool
    point by :func:`~armgym.dynamics.kernels.kinematics.tool_point`, as ``frames`` gives it)."""
    W = LANES
    for j in range(n):
        bj = (j + 1) * BLOCK
        for l in range(W):
            V[u64(bj + F_Q * W + l)] = Q[i0 + l, j]
    lane_frames(P, n, V)
    last = n * BLOCK  # the last link's frame: block n
    R, trig = ws.R, ws.trig
    for l in range(W):
        if redo[l]:
            continue
        i = i0 + l
        for k in range(9):
            R[n - 1, k // 3, k % 3] = V[u64(last + k * W + l)]
        o0, o1, o2 = V[u64(last + 9 * W + l)], V[u64(last + 10 * W + l)], V[u64(last + 11 * W + l)]
        # fmt: off
        tool_point(
            P, R[n - 1, 0, 0], R[n - 1, 0, 1], R[n - 1, 0, 2], R[n - 1, 1, 0], R[n - 1, 1, 1],
            R[n - 1, 1, 2], R[n - 1, 2, 0], R[n - 1, 2, 1], R[n - 1, 2, 2], o0, o1, o2, ws.pe,
        )
        # fmt: on
        pose_from_frames(P, n, ws, tools[i])
        for j in range(n):
            bj = (j + 1) * BLOCK
            trig[j, 0], trig[j, 1] = V[u64(bj + F_COS * W + l)], V[u64(bj + F_SIN * W + l)]
        joint_features(P, n, Q[i], QD[i], revolute, qd_scale, trig, features[i])
