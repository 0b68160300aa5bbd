"""The kernels' cos and sin (`kernels.trig.sincos`, vectorisable across lanes): within 2 ulp of
the exact values and 2.3e-16 absolute (a 120-bit mpmath reference), exact at 0, the C library's
beyond `REDUCED` and for inf and NaN."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from armgym.dynamics.kernels.trig import REDUCED, sincos

mpmath = pytest.importorskip("mpmath")


@njit(cache=False)
def _sincos_all(x):
    out = np.empty((2, x.shape[0]))
    for i in range(x.shape[0]):
        out[0, i], out[1, i] = sincos(x[i])
    return out


def _angles() -> np.ndarray:
    rng = np.random.default_rng(3)
    half_pis = np.arange(-64, 65) * (np.pi / 2)  # the doubles nearest k pi/2 and their neighbours
    near = np.concatenate([half_pis, np.nextafter(half_pis, np.inf), np.nextafter(half_pis, -np.inf)])
    wide = [rng.uniform(-4, 4, 3000), rng.uniform(-1e3, 1e3, 1000), rng.uniform(-REDUCED, REDUCED, 500)]
    tiny = [0.0, -0.0, 5e-324, 1e-300, 1e-8, -1e-8, REDUCED, -REDUCED, np.nextafter(REDUCED, 0)]
    return np.concatenate([*wide, near, tiny])


def test_cos_and_sin_are_within_two_ulp_of_the_exact_values():
    x = _angles()
    got = _sincos_all(x)
    mpmath.mp.prec = 120
    for row, exact in ((0, mpmath.cos), (1, mpmath.sin)):
        exact_values = [exact(mpmath.mpf(float(v))) for v in x]
        ref = np.array([float(e) for e in exact_values])
        pairs = zip(got[row], exact_values, strict=True)
        err = np.array([float(abs(mpmath.mpf(float(g)) - e)) for g, e in pairs])
        assert err.max() <= 2.3e-16, x[err.argmax()]
        ulp = np.spacing(np.abs(ref))
        assert np.all(err <= 2.0 * ulp), x[np.argmax(err / ulp)]
        # against the C library (correctly rounded here but for half an ulp): mostly the same double
        assert np.mean(got[row] == (np.cos(x) if row == 0 else np.sin(x))) > 0.75
    zero = _sincos_all(np.array([0.0]))
    assert zero[0, 0] == 1.0 and zero[1, 0] == 0.0


def test_beyond_the_reduced_range_and_for_inf_and_nan_it_is_the_c_librarys():
    x = np.array([np.nextafter(REDUCED, np.inf), -2 * REDUCED, 1e9, 3e15, 1e300, np.inf, -np.inf, np.nan])
    got = _sincos_all(x)
    with np.errstate(invalid="ignore"):  # cos and sin of inf
        np.testing.assert_array_equal(got[0], np.cos(x))
        np.testing.assert_array_equal(got[1], np.sin(x))
    assert np.isnan(got[:, -3:]).all()  # nothing non-finite turns into a number
