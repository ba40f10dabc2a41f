"""numba for the 3-D model's kernel, in one place.

- :func:`compiled`: compile a function of floats and tuples (no fast-math: IEEE
  operations in source order, so the compiled kernel gives the numbers interpreted
  Python gives, up to the last bit of a libm call).
- :func:`compiled_parallel` and :data:`parallel_range`: the same for a loop whose
  iterations are independent (the sails of a batch), spread over the cores.
- :func:`jitable`: leave a function as it is for Python callers (floats or numpy
  arrays) and let compiled code call it (numba's ``register_jitable``).

Without numba (it is pinned in requirements/python.lock) both return the function, and
the kernel runs as Python, slowly.
"""

from __future__ import annotations

import math

try:
    import numba
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover
    numba = None


def compiled(function=None, *, fast: bool = False):
    """``function`` compiled by numba, cached on disk beside its module; ``fast``
    lets LLVM contract and reorder floating-point operations (results move by
    round-off; never for the panel mapping, whose ceil() must see exact numbers)."""
    if function is None:
        return lambda f: compiled(f, fast=fast)
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=True, fastmath=fast)(function)


def compiled_parallel(function):
    """``function`` compiled by numba with its :data:`parallel_range` loops parallel."""
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=True, parallel=True)(function)


parallel_range = range if numba is None else numba.prange
"""``range`` that :func:`compiled_parallel` spreads over threads."""


def jitable(function):
    """``function``, callable from :func:`compiled` code as well."""
    if numba is None:  # pragma: no cover
        return function
    return register_jitable(function)


# The series' coefficients as products (a division costs some ten multiplications).
_S3, _S5, _S7, _S9, _S11 = (1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0)
_C2, _C4, _C6, _C8, _C10 = (0.5, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0)
SERIES_ANGLE_RAD = 0.1
"""Below this angle :func:`sin_cos` takes the Taylor series to x^11 and x^10 (truncation
below 1e-20 relative, under an ulp): the kernel's angles (the spin over a kick, N's turn
over a drift, a quantised sector's offset from its command) are ~0.05 rad, and the
series is several times cheaper than a libm call."""


@jitable
def sin_cos(x):
    """``(sin x, cos x)`` of a float: by the series below :data:`SERIES_ANGLE_RAD`, else
    libm."""
    if abs(x) < SERIES_ANGLE_RAD:
        x2 = x * x
        return (x * (1.0 - x2 * _S3 * (1.0 - x2 * _S5 * (1.0 - x2 * _S7 * (
                    1.0 - x2 * _S9 * (1.0 - x2 * _S11))))),
                1.0 - x2 * _C2 * (1.0 - x2 * _C4 * (1.0 - x2 * _C6 * (
                    1.0 - x2 * _C8 * (1.0 - x2 * _C10)))))
    return math.sin(x), math.cos(x)
