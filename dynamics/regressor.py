"""Linearity of the dynamics in the dynamic parameters (Siciliano et al. 2009, sec. 7.2.1):
tau = Y(q, qd, qdd) pi, and least-squares identification of pi from measured motion and torques.

The columns of Y are the joint torques of the robot with one parameter set to 1 and all others to
0 (the model is linear in pi, friction included), computed on the compiled Newton-Euler path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import kernels
from armgym.dynamics._validate import DynamicsError, as_float_array
from armgym.dynamics.equations_of_motion import _batch, raise_for_status
from armgym.dynamics.parameters import PARAMETERS_PER_JOINT, pack
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


def regressor(model: RobotModel, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
    """Regressor Y (..., n, 13 n) with tau = Y pi, pi = :func:`dynamic_parameters` (friction included)."""
    n = model.n
    batch, (Q, QD, QDD, H) = _batch(model, (q, "q", n), (qd, "qd", n), (qdd, "qdd", n), (None, "h", 6))
    p = PARAMETERS_PER_JOINT * n
    Y = np.empty((len(Q), n, p))
    out = np.empty_like(Q)
    status = np.empty(len(Q), dtype=np.int64)
    kernel = kernels.INVERSE_DYNAMICS.pick(len(Q))
    for k in range(p):
        e = np.zeros(p)
        e[k] = 1.0
        if kernel(0, len(Q), n, pack(model, params=e), Q, QD, QDD, H, False, True, 1.0, out, status):
            raise_for_status(status, batch, ("q", "qd", "qdd"))
        Y[:, :, k] = out
    return Y.reshape(batch + (n, p))


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify_parameters`.

    pi: minimum-norm least-squares estimate (13 n,); basis: (13 n, r) orthonormal basis of the
    identifiable subspace (only basis^T pi is determined by data); rank r; residual_rms [N m].
    """

    pi: Array
    basis: Array
    rank: int
    residual_rms: float

    def project(self, pi: ArrayLike) -> Array:
        """The identifiable part basis basis^T pi of a parameter vector."""
        return self.basis @ (self.basis.T @ np.asarray(pi, float))


def identify_parameters(
    model: RobotModel, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, tau: ArrayLike, rcond: float = 1e-8
) -> Identification:
    """Least-squares fit of pi to samples (q, qd, qdd, tau), each (N, n), by SVD of the stacked Y.

    Parameters whose columns are zero or linearly dependent are not identifiable; the estimate
    is exact on their identifiable combinations (basis) and zero on the rest.
    """
    n = model.n
    Y = regressor(model, q, qd, qdd).reshape(-1, PARAMETERS_PER_JOINT * n)
    t = as_float_array(tau, "tau", (n,)).reshape(-1)
    if t.shape[0] != Y.shape[0]:
        raise ValueError(f"tau must have the shape of q, got {np.shape(tau)}")
    with np.errstate(over="raise", invalid="raise"):
        try:
            U, s, Vt = np.linalg.svd(Y, full_matrices=False)
            r = int(np.sum(s > rcond * s[0]))
            pi = Vt[:r].T @ ((U[:, :r].T @ t) / s[:r])
            resid = t - Y @ pi
            rms = float(np.sqrt(np.mean(resid**2)))
        except (FloatingPointError, np.linalg.LinAlgError) as err:
            raise DynamicsError(
                f"identification failed (samples too large to fit in float64): {err}"
            ) from err
    return Identification(pi=pi, basis=Vt[:r].T, rank=r, residual_rms=rms)
