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
        if kind not in KINDS:
            raise ValueError(f"path kind must be one of {KINDS}, got {kind!r}")
        if not (size > 0 and period > 0):
            raise ValueError(f"path size and period must be > 0, got {size}, {period}")
        self.kind[i] = KINDS.index(kind)
        self.start[i], self.u[i], self.v[i] = start, u, v
        self.size[i], self.period[i], self.phase[i] = size, period, phase

    def evaluate(self, t: Array) -> tuple[Array, Array]:
        """Positions and velocities (N, K, 3) at times t (N, K) [s]."""
        w = 2 * np.pi / self.period[:, None]
        th = w * t
        r = self.size[:, None]
        ph = self.phase[:, None]
        # circle through the start point: c = start - r (cos ph u + sin ph v)
        ca, sa = np.cos(th + ph) - np.cos(ph), np.sin(th + ph) - np.sin(ph)
        circ_a, circ_b = r * ca, r * sa
        circ_da, circ_db = -r * w * np.sin(th + ph), r * w * np.cos(th + ph)
        # figure-eight: (r sin th, r sin th cos th)
        eight_a, eight_b = r * np.sin(th), r * np.sin(th) * np.cos(th)
        eight_da, eight_db = r * w * np.cos(th), r * w * np.cos(2 * th)
        # line along u with a quintic timing law over one period, then at rest
        tau = np.clip(t / self.period[:, None], 0.0, 1.0)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = (
            np.where((t > 0) & (t < self.period[:, None]), 30 * tau**2 * (1 - tau) ** 2, 0.0)
            / self.period[:, None]
        )
        line_a, line_b = r * s, 0.0 * s
        line_da, line_db = r * ds, 0.0 * ds
        k = self.kind[:, None]
        a = np.select([k == 0, k == 1], [circ_a, eight_a], line_a)
        b = np.select([k == 0, k == 1], [circ_b, eight_b], line_b)
        da = np.select([k == 0, k == 1], [circ_da, eight_da], line_da)
        db = np.select([k == 0, k == 1], [circ_db, eight_db], line_db)
        u, v = self.u[:, None, :], self.v[:, None, :]
        pos = self.start[:, None, :] + a[..., None] * u + b[..., None] * v
        vel = da[..., None] * u + db[..., None] * v
        return pos, vel


def evaluate_with_preview(
    paths: Paths, step: NDArray[np.int64], dt: float, preview_steps: Array
) -> tuple[Array, Array]:
    """Reference now and at ``preview_steps`` steps ahead: positions, velocities (N, 1 + K, 3)."""
    times = dt * (step[:, None] + np.concatenate([[0.0], preview_steps])[None])
    return paths.evaluate(times)


def random_plane(rng: np.random.Generator, planar: bool) -> tuple[Array, Array]:
    """Two orthonormal vectors: the x-y plane for planar robots, a random plane otherwise."""
    if planar:
        return np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    q, _ = np.linalg.qr(rng.normal(size=(3, 2)))
    return q[:, 0], q[:, 1]
