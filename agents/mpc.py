"""Model-predictive control by iLQR on the analytic step derivatives: the baseline that plans
through the dynamics instead of inverting them.

At every env step :class:`ILQR` optimises the torques of the next ``horizon`` env steps from the
measured state, for the cost

    sum_{t=1..H} w_p |p(q_t) - r_t|^2 + w_v |qd_t / qd_max|^2 + sum_{t=0..H-1} w_u |tau_t / tau_max|^2

(r_t the goal, or on Track the reference at t steps ahead, read from the task's plan), and applies
the first. The prediction is the env's own integrator over one env step (``frame_skip`` substeps
of ``sim_dt``, :func:`armgym.dynamics.derivatives.step_derivatives`) on the controller's model, the
env's or a wrong one (``model_error``, as for every baseline). iLQR (Li and Todorov 2004; Tassa,
Erez and Todorov 2012): the Gauss-Newton quadratic model of the cost (J_P^T J_P for the position
term), a backward Riccati pass with Levenberg-Marquardt regularisation, and a forward pass with a
line search over step sizes, per env. Torques are clamped to the limits in the rollouts, and a
clamped torque gets no feedback gain (the simplified box iLQR). The plan is warm-started from the
last one, shifted by a step.

Compute: :attr:`ILQR.solve_times` holds the wall time [s] of every control step, for the whole
batch of envs at once (the iLQR runs batched); ``armgym baselines`` reports its median.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from armgym.agents.control import Baseline
from armgym.dynamics import DynamicsError, forward_kinematics, geometric_jacobian, gravity_torque
from armgym.dynamics.derivatives import step_derivatives
from armgym.dynamics.integrators import step
from armgym.envs import checks

Array = np.ndarray

#: line-search step sizes of the forward pass
ALPHAS = (1.0, 0.5, 0.25, 0.1)


class ILQR(Baseline):
    """iLQR model-predictive control (module docstring).

    Args:
        horizon: env steps planned ahead (default 15: 0.3 s at the default dt).
        iterations: iLQR iterations per control step (warm-started, 2 suffice).
        position_weight: w_p [1/m^2]; velocity_weight: w_v; torque_weight: w_u.
        regularisation: mu added to the control Hessian (relative to its scale).
    """

    def __init__(
        self,
        env: Any,
        model_error: float = 0.0,
        horizon: int = 15,
        iterations: int = 2,
        position_weight: float = 1e3,
        velocity_weight: float = 10.0,
        torque_weight: float = 1e-2,
        regularisation: float = 1e-6,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, model_error, **kwargs)
        self.horizon = checks.integer("horizon", horizon, 1, 1000)
        self.iterations = checks.integer("iterations", iterations, 1, 100)
        self.w_p = checks.positive("position_weight", position_weight, high=1e9)
        self.w_v = checks.number("velocity_weight", velocity_weight, 0.0, 1e9)
        self.w_u = checks.positive("torque_weight", torque_weight, high=1e9)
        self.mu = checks.number("regularisation", regularisation, 0.0, 1e3)
        ph = self.task.physics
        self.sim_dt, self.substeps, self.method = ph.sim_dt, ph.frame_skip, ph.integrator
        self.tau_max = self.env_model.torque_limits
        self.qd_max = np.asarray(ph.qd_max, dtype=np.float64)
        #: wall time [s] of each control step so far, for the whole batch of envs
        self.solve_times: list[float] = []

    # -- the plan's targets ---------------------------------------------------------------------

    def targets(self, s: dict[str, Array]) -> Array:
        """r_t (N, H, 3) for t = 1..H: the goal on Reach and Contact, the path ahead on Track."""
        N, H = len(s["p"]), self.horizon
        paths = getattr(self.task, "paths", None)
        if paths is None:
            return np.broadcast_to(s["target"][:, None, :], (N, H, 3))
        if N != self.task.num_envs:
            raise ValueError(
                f"{type(self).__name__} reads the path ahead from the task, one row per env: pass the"
                f" observations of all {self.task.num_envs} envs (got {N})"
            )
        from armgym.envs.trajectories import evaluate_with_preview

        pos, _ = evaluate_with_preview(paths, self.task.t, self.dt, np.arange(1.0, H + 1))
        return pos[:, 1:]

    # -- iLQR -----------------------------------------------------------------------------------

    def rollout(self, q0: Array, qd0: Array, U: Array, derivatives: bool) -> tuple[Array, ...]:
        """States Q, QD (N, H + 1, n) under U (N, H, n) [N m], and (with ``derivatives``) the
        step Jacobians A (N, H, 2n, 2n), B (N, H, 2n, n); a state whose step fails stays put
        (with derivatives: the whole batch's step of that stage is then taken without them, A = I
        and B = 0, so that a wrong model that loses positive definiteness does not stop the
        controller).

        The derivative rollout's states are those of :func:`~armgym.dynamics.derivatives.step_derivatives`,
        which leaves out the impulse that stops a Coulomb joint reversing within a step; the line
        search simulates with :func:`~armgym.dynamics.step`, which applies it. The two differ only
        at such reversals."""
        N, H, n = U.shape
        Q, QD = np.empty((N, H + 1, n)), np.empty((N, H + 1, n))
        Q[:, 0], QD[:, 0] = q0, qd0
        A = np.empty((N, H, 2 * n, 2 * n)) if derivatives else None
        B = np.empty((N, H, 2 * n, n)) if derivatives else None
        for t in range(H):
            if derivatives:
                args = (self.sim_dt, self.substeps, self.method)
                try:
                    d = step_derivatives(self.model, Q[:, t], QD[:, t], U[:, t], *args)
                    Q[:, t + 1], QD[:, t + 1], A[:, t], B[:, t] = d.q, d.qd, d.dx, d.dtau
                    continue
                except DynamicsError:
                    A[:, t], B[:, t] = np.eye(2 * n), 0.0
            r = step(self.model, Q[:, t], QD[:, t], U[:, t], self.sim_dt, self.substeps, self.method)
            Q[:, t + 1] = np.where(r.ok[:, None], r.q, Q[:, t])
            QD[:, t + 1] = np.where(r.ok[:, None], r.qd, QD[:, t])
        return Q, QD, A, B

    def position_errors(self, Q: Array, R: Array) -> Array:
        """p(q_t) - r_t (N, H, len(rows)) on the task rows, t = 1..H, for states Q (N, H + 1, n)."""
        N, H1, n = Q.shape
        p = forward_kinematics(self.model, Q[:, 1:].reshape(-1, n))[:, :3, 3].reshape(N, H1 - 1, 3)
        return (p - R)[..., self.rows]

    def cost(self, Q: Array, QD: Array, U: Array, R: Array, e: Array | None = None) -> Array:
        """Total cost (N,) of a rollout (module docstring); ``e``: its :meth:`position_errors`,
        when already computed."""
        e = self.position_errors(Q, R) if e is None else e
        v = QD[:, 1:] / self.qd_max
        u = U / self.tau_max
        return self.w_p * (e**2).sum((1, 2)) + self.w_v * (v**2).sum((1, 2)) + self.w_u * (u**2).sum((1, 2))

    def solve(self, q0: Array, qd0: Array, U: Array, R: Array) -> Array:
        """The improved plan U (N, H, n) after :attr:`iterations` iLQR iterations from ``U``."""
        N, H, n = U.shape
        rows = self.rows
        lim = self.tau_max
        for _ in range(self.iterations):
            Q, QD, A, B = self.rollout(q0, qd0, U, derivatives=True)
            e = self.position_errors(Q, R)
            J0 = self.cost(Q, QD, U, R, e)
            flat = Q[:, 1:].reshape(-1, n)
            Jp = geometric_jacobian(self.model, flat)[:, :3][:, rows].reshape(N, H, len(rows), n)
            # Gauss-Newton state cost at x_t, t = 1..H: gradient and Hessian (N, H, 2n), (N, H, 2n, 2n)
            lx = np.zeros((N, H, 2 * n))
            lxx = np.zeros((N, H, 2 * n, 2 * n))
            lx[..., :n] = 2 * self.w_p * np.einsum("thij,thi->thj", Jp, e)
            lxx[..., :n, :n] = 2 * self.w_p * np.einsum("thij,thik->thjk", Jp, Jp)
            wv = 2 * self.w_v / self.qd_max**2
            lx[..., n:] = wv * QD[:, 1:]
            lxx[..., n:, n:] += np.eye(n) * wv
            wu = 2 * self.w_u / lim**2
            lu = wu * U
            saturated = np.abs(U) >= lim * (1 - 1e-9)
            Vx, Vxx = lx[:, H - 1].copy(), lxx[:, H - 1].copy()
            k = np.zeros((N, H, n))
            K = np.zeros((N, H, n, 2 * n))
            for t in range(H - 1, -1, -1):
                At, Bt = A[:, t], B[:, t]
                Qx = np.einsum("bji,bj->bi", At, Vx)
                Qu = lu[:, t] + np.einsum("bji,bj->bi", Bt, Vx)
                VB = Vxx @ Bt
                Quu = np.swapaxes(Bt, 1, 2) @ VB + np.eye(n) * wu
                Qux = np.swapaxes(VB, 1, 2) @ At
                Qxx = np.swapaxes(At, 1, 2) @ Vxx @ At
                scale = np.abs(np.diagonal(Quu, axis1=1, axis2=2)).max(axis=1)
                Quu_r = Quu + (self.mu * scale)[:, None, None] * np.eye(n)
                rhs = np.concatenate([Qu[..., None], Qux], axis=2)
                sol = -np.linalg.solve(Quu_r, rhs)
                kt, Kt = sol[..., 0], sol[..., 1:]
                Kt = np.where(saturated[:, t, :, None], 0.0, Kt)
                k[:, t], K[:, t] = kt, Kt
                Vx = Qx + np.einsum("bji,bj->bi", Kt, Qu) + np.einsum("bji,bj->bi", Qux, kt)
                Vx += np.einsum("bji,bjk,bk->bi", Kt, Quu, kt)
                Vxx = Qxx + np.swapaxes(Kt, 1, 2) @ Quu @ Kt + np.swapaxes(Kt, 1, 2) @ Qux
                Vxx += np.swapaxes(Qux, 1, 2) @ Kt
                Vxx = 0.5 * (Vxx + np.swapaxes(Vxx, 1, 2))
                if t > 0:
                    Vx += lx[:, t - 1]
                    Vxx += lxx[:, t - 1]
            best, best_cost = U, J0
            X = np.concatenate([Q, QD], axis=2)
            for alpha in ALPHAS:
                Un = np.empty_like(U)
                q, qd = q0.copy(), qd0.copy()
                Qn, QDn = np.empty_like(Q), np.empty_like(QD)
                Qn[:, 0], QDn[:, 0] = q, qd
                for t in range(H):
                    dx = np.concatenate([q, qd], axis=1) - X[:, t]
                    u = U[:, t] + alpha * k[:, t] + np.einsum("bij,bj->bi", K[:, t], dx)
                    Un[:, t] = u = np.clip(u, -lim, lim)
                    r = step(self.model, q, qd, u, self.sim_dt, self.substeps, self.method)
                    q, qd = np.where(r.ok[:, None], r.q, q), np.where(r.ok[:, None], r.qd, qd)
                    Qn[:, t + 1], QDn[:, t + 1] = q, qd
                c = self.cost(Qn, QDn, Un, R)
                better = c < best_cost
                best = np.where(better[:, None, None], Un, best)
                best_cost = np.where(better, c, best_cost)
            U = best
        return U

    def torques(self, s, state, episode_start):
        start = time.perf_counter()
        q, qd, N = s["q"], s["qd"], len(s["q"])
        H, n = self.horizon, self.model.n
        if state is None:
            state = np.zeros((N, H, n))
        U = np.array(state, dtype=np.float64)
        # a fresh episode starts from gravity compensation held over the horizon
        g = np.clip(gravity_torque(self.model, q), -self.tau_max, self.tau_max)
        U[episode_start] = g[episode_start, None, :]
        U = self.solve(q, qd, U, self.targets(s))
        plan = np.concatenate([U[:, 1:], U[:, -1:]], axis=1)  # shifted: the warm start of the next step
        self.solve_times.append(time.perf_counter() - start)
        return U[:, 0], plan
