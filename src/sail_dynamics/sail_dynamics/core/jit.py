"""numba for the 3-D model's kernel, in one place.

- :func:`compiled`: compile a function of floats and tuples (no fast-math: IEEE
  operations in source order, so the compiled kernel gives the numbers interpreted
  Python gives, up to the last bit of a libm call).
- :func:`compiled_parallel` and ``parallel_range``: the same for a loop whose
  iterations are independent (the sails of a batch), spread over the cores.
- :func:`jitable`: leave a function as it is for Python callers (floats or numpy
  arrays) and let compiled code call it (numba's ``register_jitable``).
- ``compiled(inline=True)``: a function that compiled callers take into their own body
  (numba's IR inlining), so that a loop calling it is one loop body LLVM can vectorize.

The 3-D model's kernel is compiled without fast-math throughout: its arithmetic is then
IEEE operations in source order wherever and however it is compiled (one sail in
scalar code, or eight sails in one AVX-512 register), so a sail of a batch and the same
sail stepped alone come out bit for bit the same, and both are what interpreted Python
gives of the same source, up to the last bit of a libm call.

numba is imported with the first kernel, not with this module (:func:`_loaded`).
Without numba (it is pinned in requirements/python.lock) both return the function, and
the kernel runs as Python, slowly.
"""

from __future__ import annotations

import math

_numba = None        # the numba module once a kernel needed it; False: not installed
_PENDING = []        # jitable functions defined before numba was loaded


def _loaded():
    """numba, imported the first time a kernel is compiled (or ``None`` without it).
    Only the kernels need it: a process that imports the switching law or the optics
    (the markers node, the paper model's plant, the command line checking a scenario)
    does not pay its import, ~0.27 s of CPU each time (`python -X importtime`)."""
    global _numba
    if _numba is None:
        try:
            import numba
        except ImportError:  # pragma: no cover
            _numba = False
            return None
        _numba = numba
        _register_element(numba)
        for function in _PENDING:
            numba.extending.register_jitable(function)
        _PENDING.clear()
    return _numba or None


def __getattr__(name):
    # parallel_range is looked up when a kernel module imports it, so numba is loaded
    # then (not when this module is).
    if name == "parallel_range":
        numba = _loaded()
        return range if numba is None else numba.prange
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def compiled(function=None, *, fast: bool = False, inline: bool = False):
    """``function`` compiled by numba, cached on disk beside its module; ``fast``
    lets LLVM contract and reorder floating-point operations (results move by
    round-off, and differ between a vectorized and a scalar loop; never for the panel
    mapping, whose ceil() must see exact numbers); ``inline``: compiled callers take
    its body into theirs. Float division by zero gives inf or nan, as in numpy,
    instead of raising (a raising division is a branch out of a loop, which LLVM
    cannot vectorize)."""
    if function is None:
        return lambda f: compiled(f, fast=fast, inline=inline)
    numba = _loaded()
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=True, fastmath=fast, error_model="numpy",
                      inline="always" if inline else "never")(function)


def compiled_parallel(function):
    """``function`` compiled by numba with its :data:`parallel_range` loops parallel."""
    numba = _loaded()
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")(function)


def jitable(function):
    """``function``, callable from :func:`compiled` code as well (registered with numba
    when numba is loaded: at once if it is, else with the first kernel)."""
    if _numba:
        _numba.extending.register_jitable(function)
    elif _numba is None:
        _PENDING.append(function)
    return function


def element(table, k, i):
    """``table[k, i]`` of a 2-D ``table``, or ``table[k]`` of a 1-D one (one column for
    all i). Compiled code chooses when it is compiled, by the table's dimensions."""
    return table[k] if table.ndim == 1 else table[k, i]


def _register_element(numba):
    @numba.extending.overload(element)
    def _element(table, k, i):
        if table.ndim == 1:
            return lambda table, k, i: table[k]
        return lambda table, k, i: table[k, i]


# The series' coefficients as products (a division costs some ten multiplications).
_S3, _S5, _S7, _S9, _S11 = (1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0)
_C2, _C4, _C6, _C8, _C10 = (0.5, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0)
SERIES_ANGLE_RAD = 0.1
"""Below this angle :func:`sin_cos` takes the Taylor series to x^11 and x^10 (truncation
below 1e-20 relative, under an ulp): the kernel's angles (the spin over a kick, N's turn
over a drift, a quantised sector's offset from its command) are ~0.05 rad, and the
series is several times cheaper than a libm call."""


@jitable
def series_sin_cos(x):
    """``(sin x, cos x)`` of a float by the series of :func:`sin_cos`, whatever ``x``
    (exact to an ulp only below :data:`SERIES_ANGLE_RAD`)."""
    x2 = x * x
    return (x * (1.0 - x2 * _S3 * (1.0 - x2 * _S5 * (1.0 - x2 * _S7 * (
                1.0 - x2 * _S9 * (1.0 - x2 * _S11))))),
            1.0 - x2 * _C2 * (1.0 - x2 * _C4 * (1.0 - x2 * _C6 * (
                1.0 - x2 * _C8 * (1.0 - x2 * _C10)))))


@jitable
def sin_cos(x):
    """``(sin x, cos x)`` of a float: by the series below :data:`SERIES_ANGLE_RAD`, else
    libm."""
    if abs(x) < SERIES_ANGLE_RAD:
        return series_sin_cos(x)
    return math.sin(x), math.cos(x)


@jitable
def sin_cos_or_series(x, exact):
    """:func:`sin_cos` if ``exact``, else :func:`series_sin_cos` (no libm call, so a
    loop of it vectorizes; the caller checks :func:`in_series_range` and redoes what it
    computed outside it with ``exact``). ``exact`` is a constant of the caller."""
    if exact:
        return sin_cos(x)
    return series_sin_cos(x)


@jitable
def in_series_range(x):
    """Whether :func:`sin_cos` takes ``x`` by its series (then
    :func:`series_sin_cos` gives the same numbers)."""
    return abs(x) < SERIES_ANGLE_RAD
