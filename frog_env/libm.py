"""asin, acos, atan2 and pow of the C library, elementwise: one result on every x86 CPU.

numpy chooses its inner loops by the CPU it runs on. On a CPU with AVX-512 (numpy's
``X86_V4`` dispatch) its float64 ``arcsin``, ``arccos``, ``arctan2`` and ``power`` run
vectorised loops whose last bit differs from the C library's in a few percent of inputs;
without AVX-512 they call the C library. The controller and the golden trajectories
(``tests/test_golden.py``) were made on a CPU without it, so on an AVX-512 machine every
scripted trajectory left the recorded one within a step. These functions call the C library
(Python's ``math``) for each element, so a trajectory does not depend on the CPU's vector
units (``sin``, ``cos`` and ``tanh`` give one result on both dispatch levels, and plain
arithmetic is IEEE-exact everywhere). ``docs/design.md`` section 8 has the measurements.

Each takes a float or an array and returns the same kind, with numpy's answer outside the
domain (NaN, no exception); an array result is a new float64 array of the input's shape.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _asin(v: float) -> float:
    return math.asin(v) if -1.0 <= v <= 1.0 else math.nan


def _acos(v: float) -> float:
    return math.acos(v) if -1.0 <= v <= 1.0 else math.nan


def _pow(a: float, b: float) -> float:
    try:
        return math.pow(a, b)
    except ValueError:  # a negative base to a non-integer power
        return math.nan
    except OverflowError:
        return math.copysign(math.inf, a) if b % 2.0 == 1.0 else math.inf


def _unary(
    fast: Callable[[float], float], safe: Callable[[float], float], x: ArrayLike
) -> FloatArray | np.float64:
    """``fast`` (a ``math`` function) on each element; ``safe`` for all of them if ``fast``
    raised (an element outside its domain)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        return np.float64(safe(float(a)))
    values = a.tolist() if a.ndim == 1 else a.ravel().tolist()
    try:
        out = np.array(list(map(fast, values)))
    except (ValueError, OverflowError):
        out = np.array(list(map(safe, values)))
    if a.ndim != 1:
        out.shape = a.shape
    return out


def _binary(fn: Callable[[float, float], float], x: ArrayLike, y: ArrayLike) -> FloatArray:
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if a.shape != b.shape:
        a, b = np.broadcast_arrays(a, b)
    if a.ndim == 0:
        return np.float64(fn(float(a), float(b)))
    out = np.array(list(map(fn, a.ravel().tolist(), b.ravel().tolist())), dtype=np.float64)
    out.shape = a.shape
    return out


Real = float | FloatArray | np.float64
"""A float in, a float out; an array (or numpy scalar) in, the same kind out."""


def asin(x: float | ArrayLike) -> Real:
    """arcsin (rad), as ``np.arcsin`` without AVX-512: NaN outside [-1, 1]."""
    return _asin(x) if type(x) is float else _unary(math.asin, _asin, x)


def acos(x: float | ArrayLike) -> Real:
    """arccos (rad), as ``np.arccos`` without AVX-512: NaN outside [-1, 1]."""
    return _acos(x) if type(x) is float else _unary(math.acos, _acos, x)


def atan2(y: float | ArrayLike, x: float | ArrayLike) -> Real:
    """The angle (rad) of the point (x, y), as ``np.arctan2`` without AVX-512; broadcasts."""
    if type(y) is float and type(x) is float:
        return math.atan2(y, x)
    return _binary(math.atan2, y, x)


def power(x: float | ArrayLike, p: float | ArrayLike) -> Real:
    """``x ** p``, as ``np.power`` of float64 without AVX-512 (NaN for a negative base to a
    non-integer power, inf on overflow); broadcasts."""
    if type(x) is float and type(p) is float:
        return _pow(x, p)
    if type(p) is float or type(p) is int:
        if p == 1.0:  # the C library's pow(x, 1) is x
            return np.array(x, dtype=np.float64)
        q = float(p)
        return _unary(lambda v: math.pow(v, q), lambda v: _pow(v, q), x)
    return _binary(_pow, x, p)
