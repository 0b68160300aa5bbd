"""Time-parameterised end-effector paths for the tracking tasks, batched over envs.

Each env holds one path: a circle, a figure-eight (lemniscate of Gerono) or a straight line with
a quintic timing law s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (zero velocity and acceleration at
both ends). Every path starts at the tool's start position, lies in a plane spanned by two unit
vectors u, v, and is evaluated with its velocity at any times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.simulator import path_references
from armgym.envs.checks import positive

Array = NDArray[np.float64]
KINDS = ("circle", "figure_eight", "line")


@dataclass
class Paths:
    """Parameters of N paths (arrays with leading dim N)."""

    kind: NDArray[np.int64]  # index into KINDS
    start: Array  # (N, 3) position at t = 0 [m]
    u: Array  # (N, 3)
    v: Array  # (N, 3)
    size: Array  # (N,) radius / half width / length [m]
    period: Array  # (N,) [s] (line: duration of the move)
    phase: Array  # (N,) [rad] (circle only)

    @classmethod
    def empty(cls, N: int) -> Paths:
        z3 = np.zeros((N, 3))
        return cls(
            np.zeros(N, dtype=np.int64),
            z3.copy(),
            z3 + [1, 0, 0],
            z3 + [0, 1, 0],
            np.zeros(N),
            np.ones(N),
            np.zeros(N),
        )

    def set(
        self,
        i: int,
        kind: str,
        start: Array,
        u: Array,
        v: Array,
        size: float,
        period: float,
        phase: float = 0.0,
    ) -> None:
        """Path i: a kind of :data:`KINDS`, its start (3,) [m], plane u, v (3,), size [m], period
        [s] (both positive) and phase [rad]."""
        if kind not in KINDS:
            raise ValueError(f"path kind must be one of {KINDS}, got {kind!r}")
        size, period = positive("path size", size), positive("path period", period)
        self.set_rows([i], np.array([KINDS.index(kind)]), start, u, v, size, period, phase)

    def set_rows(
        self,
        idx: list[int],
        kind: NDArray[np.int64],
        start: Array,
        u: Array,
        v: Array,
        size: Array,
        period: Array,
        phase: Array,
    ) -> None:
        """The paths ``idx`` at once: kind indices into :data:`KINDS`, starts, u and v (len(idx),
        3) or (3,) for all, size, period and phase (len(idx),), as :meth:`set` takes them
        (checked there; here, every size and period positive)."""
        if not (np.all(np.asarray(size) > 0) and np.all(np.asarray(period) > 0)):
            raise ValueError("path sizes and periods must be positive")
        self.kind[idx] = kind
        self.start[idx], self.u[idx], self.v[idx] = start, u, v
        self.size[idx], self.period[idx], self.phase[idx] = size, period, phase

    def evaluate(self, t: Array) -> tuple[Array, Array]:
        """Positions and velocities (N, K, 3) at times t (N, K) [s]."""
        pos, vel, _ = self.evaluate_with_acceleration(t)
        return pos, vel

    def evaluate_with_acceleration(self, t: Array) -> tuple[Array, Array, Array]:
        """Positions [m], velocities [m/s] and accelerations [m/s^2], each (N, K, 3), at times
        t (N, K) [s]. The line's acceleration is that of the quintic timing law inside the move
        and zero outside it (the timing law's own jerk is finite at both ends). Compiled
        (:func:`armgym.dynamics.simulator.path_references`, threaded for a large batch); the
        same, to round-off, as :meth:`evaluate_numpy`."""
        t = np.ascontiguousarray(t, dtype=np.float64)
        if t.ndim != 2 or t.shape[0] != len(self.kind):
            raise ValueError(f"t must have shape ({len(self.kind)}, K), got {t.shape}")
        arrays = (self.kind, self.start, self.u, self.v, self.size, self.period, self.phase)
        return path_references(*(np.ascontiguousarray(a) for a in arrays), t)

    def evaluate_numpy(self, t: Array) -> tuple[Array, Array, Array]:
        """:meth:`evaluate_with_acceleration` in numpy, every kind of path evaluated for every env
        and then chosen: the readable twin of the compiled kernel, which the tests compare it with."""
        w = 2 * np.pi / self.period[:, None]
        th = w * t
        r = self.size[:, None]
        ph = self.phase[:, None]
        # circle through the start point: c = start - r (cos ph u + sin ph v)
        c, s_ = np.cos(th + ph), np.sin(th + ph)
        circ = (
            r * (c - np.cos(ph)),
            r * (s_ - np.sin(ph)),
            -r * w * s_,
            r * w * c,
            -r * w**2 * c,
            -r * w**2 * s_,
        )
        # figure-eight: (r sin th, r sin th cos th), b = r/2 sin 2 th
        s1, c1, s2, c2 = np.sin(th), np.cos(th), np.sin(2 * th), np.cos(2 * th)
        eight = (r * s1, r * s1 * c1, r * w * c1, r * w * c2, -r * w**2 * s1, -2 * r * w**2 * s2)
        # line along u with a quintic timing law over one period, then at rest
        T = self.period[:, None]
        tau = np.clip(t / T, 0.0, 1.0)
        inside = (t > 0) & (t < T)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = np.where(inside, 30 * tau**2 * (1 - tau) ** 2, 0.0) / T
        dds = np.where(inside, 60 * tau * (1 - tau) * (1 - 2 * tau), 0.0) / T**2
        zero = 0.0 * s
        line = (r * s, zero, r * ds, zero, r * dds, zero)
        k = self.kind[:, None]
        a, b, da, db, dda, ddb = (
            np.select([k == 0, k == 1], [ci, ei], li) for ci, ei, li in zip(circ, eight, line, strict=True)
        )
        u, v = self.u[:, None, :], self.v[:, None, :]
        pos = self.start[:, None, :] + a[..., None] * u + b[..., None] * v
        vel = da[..., None] * u + db[..., None] * v
        acc = dda[..., None] * u + ddb[..., None] * v
        return pos, vel, acc


def evaluate_with_preview(
    paths: Paths, step: NDArray[np.int64], dt: float, preview_steps: Array
) -> tuple[Array, Array]:
    """Reference now and at ``preview_steps`` steps ahead: positions, velocities (N, 1 + K, 3)."""
    times = dt * (step[:, None] + np.concatenate([[0.0], preview_steps])[None])
    return paths.evaluate(times)


def reference_now(paths: Paths, step: NDArray[np.int64], dt: float) -> tuple[Array, Array, Array]:
    """Position, velocity and acceleration (N, 3) of each path at time ``dt * step`` [s]."""
    pos, vel, acc = paths.evaluate_with_acceleration(dt * step[:, None].astype(np.float64))
    return pos[:, 0], vel[:, 0], acc[:, 0]


def random_plane(rng: np.random.Generator, planar: bool) -> tuple[Array, Array]:
    """Two orthonormal vectors: the x-y plane for planar robots, a random plane otherwise (from
    ``rng.normal(size=(3, 2))``, :func:`plane_of`)."""
    return plane_of(None if planar else rng.normal(size=(3, 2)))


def plane_of(G: Array | None) -> tuple[Array, Array]:
    """The orthonormal u, v (..., 3) of the Q of the QR of G (..., 3, 2): of a Gaussian G, a
    random plane; None gives the x-y plane, (3,) each. Batched, one QR per matrix (bit for bit
    the one-matrix call's)."""
    if G is None:
        return np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    q, _ = np.linalg.qr(G)
    return q[..., :, 0], q[..., :, 1]
