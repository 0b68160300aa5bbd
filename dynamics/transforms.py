"""Homogeneous transformations (Siciliano et al. 2009, sec. 2.7), batched.

T = [[R, p], [0, 1]] maps coordinates in the moving frame to the reference frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array, broadcast_batch, finite_products
from armgym.dynamics.rotations import rpy_to_matrix

Array = NDArray[np.float64]


def homogeneous(R: ArrayLike, p: ArrayLike) -> Array:
    """Build T (..., 4, 4) from R (..., 3, 3) and p (..., 3) [m] (batch dims broadcast)."""
    R = as_float_array(R, "R", (3, 3))
    p = as_float_array(p, "p", (3,))
    batch = broadcast_batch(R, p, trailing=(2, 1))
    T = np.zeros(batch + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


@finite_products
def inverse_transform(T: ArrayLike) -> Array:
    """Inverse of a homogeneous transform, [[R^T, -R^T p], [0, 1]] (eq. 2.45); not a general inverse."""
    T = as_float_array(T, "T", (4, 4))
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


@finite_products
def compose_transforms(*transforms: ArrayLike) -> Array:
    """T1 T2 ... Tk for transforms (..., 4, 4), each relative to the frame the previous produced."""
    if not transforms:
        raise ValueError("compose_transforms needs at least one transform")
    out = as_float_array(transforms[0], "transforms[0]", (4, 4))
    for i, T in enumerate(transforms[1:], start=1):
        out = out @ as_float_array(T, f"transforms[{i}]", (4, 4))
    return out


def transform_from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike) -> Array:
    """T (..., 4, 4) from a translation xyz (..., 3) [m] and roll-pitch-yaw (..., 3) [rad]
    (the URDF ``origin`` convention)."""
    xyz = as_float_array(xyz, "xyz", (3,))
    return homogeneous(rpy_to_matrix(rpy), xyz)


@finite_products
def transform_point(T: ArrayLike, p: ArrayLike) -> Array:
    """Apply T (..., 4, 4) to points p (..., 3): R p + t."""
    T = as_float_array(T, "T", (4, 4))
    p = as_float_array(p, "p", (3,))
    return np.einsum("...ij,...j->...i", T[..., :3, :3], p) + T[..., :3, 3]
