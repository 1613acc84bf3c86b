"""The two element types a law runs on: numpy arrays over a robot axis, or floats for one robot.

Every law in control/ is written once, over values that are either numpy arrays with a leading
axis of N robots or plain Python floats (one robot). Python's operators mean the same on both;
everything else goes through the namespace `xp = namespace(x)`: `xp.where`, `xp.clip`, `xp.sin`.
A branch is a mask (`xp.where(mask, a, b)`), never a Python `if` on a robot's value.

Why floats for one robot: numpy's cost per call on a 1-element array (0.5 us for a multiply,
3 us for np.clip, 4 us for a stacked 3x3 product, measured in docs/PERFORMANCE.md) is 15 to 50
times a float operation's, so a batch of one held in arrays would run the service's twin below
its 8x real time. The same functions on floats give the same bits: numpy's float64 sin, cos, tan,
exp, log, sqrt, arctan2 and arcsin are the C library's, which `math` calls too
(tests/test_arrays.py), so a robot in a batch of 64 and the same robot alone agree exactly.
The rules that keep it so: write x * x, not x ** 2 (numpy squares, Python calls pow); no hypot;
sums over a fixed number of terms written out, not np.sum (pairwise from 8 terms on); tanh, hypot
and power only through this module (numpy's own differ from the C library's).
"""

from __future__ import annotations

import math

import numpy as np


class Floats:
    """The numpy functions the laws use, on Python floats and bools (one robot)."""

    pi = math.pi
    sin, cos, tan, exp, log, sqrt, expm1 = math.sin, math.cos, math.tan, math.exp, math.log, math.sqrt, math.expm1  # builtins: no binding
    arctan2, arcsin, arctan, isfinite, copysign = math.atan2, math.asin, math.atan, math.isfinite, math.copysign
    abs = abs
    minimum, maximum = min, max

    @staticmethod
    def where(condition, a, b):
        return a if condition else b

    @staticmethod
    def clip(x, lo, hi):
        return min(max(x, lo), hi)

    @staticmethod
    def sign(x):
        return (x > 0.0) - (x < 0.0) + 0.0

    @staticmethod
    def any(mask) -> bool:
        return bool(mask)

    @staticmethod
    def logical_not(mask) -> bool:
        return not mask

    @staticmethod
    def all(mask) -> bool:
        return bool(mask)

    @staticmethod
    def full(n: int, value):
        return value

    @staticmethod
    def ceil(x):
        return float(math.ceil(x))

    @staticmethod
    def take(table, index):
        return table[index]

    @staticmethod
    def tanh(x):
        return _tanh(FLOATS, x)

    @staticmethod
    def interp(x, xs, ys):
        """np.interp for one float, in numpy's own arithmetic (slope (x - x_j) + y_j on [x_j, x_j+1))."""
        if x < xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        j = 0
        while x >= xs[j + 1]:
            j += 1
        if x == xs[j]:
            return ys[j]
        return (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j]) * (x - xs[j]) + ys[j]


class Arrays:
    """numpy over a leading robot axis, with the same signatures as Floats."""

    pi = math.pi
    sin, cos, tan, exp, log, sqrt, expm1 = np.sin, np.cos, np.tan, np.exp, np.log, np.sqrt, np.expm1  # ufuncs: no binding
    arctan2, arcsin, arctan, isfinite, copysign = np.arctan2, np.arcsin, np.arctan, np.isfinite, np.copysign
    abs, minimum, maximum, sign, ceil, logical_not = np.abs, np.minimum, np.maximum, np.sign, np.ceil, np.logical_not
    where, any, all, interp = staticmethod(np.where), staticmethod(np.any), staticmethod(np.all), staticmethod(np.interp)

    @staticmethod
    def take(table, index):
        return np.asarray(table)[index]

    @staticmethod
    def tanh(x):
        return _tanh(ARRAYS, x)

    @staticmethod
    def clip(x, lo, hi):
        # np.minimum(np.maximum()) is np.clip's arithmetic at a sixth of its call cost.
        return np.minimum(np.maximum(x, lo), hi)

    @staticmethod
    def full(n: int, value):
        return np.full(n, value, dtype=float if isinstance(value, float) else None)


FLOATS, ARRAYS = Floats(), Arrays()


def _tanh(xp, x):
    """tanh from expm1, in both types: numpy's own tanh is not the C library's (it differs in the last
    bit for 13 % of arguments), expm1 is. Exact to a few ulp; +-1 past |x| = 20."""
    e = xp.expm1(2.0 * xp.clip(x, -20.0, 20.0))
    return e / (e + 2.0)


_NDARRAY = np.ndarray


def namespace(*values) -> Floats | Arrays:
    """The namespace of batch values: Arrays if any is a numpy array, Floats for floats and bools."""
    for x in values:
        if type(x) is _NDARRAY:
            return ARRAYS
    return FLOATS


def columns(a) -> list:
    """The components of a vector per robot: floats for one robot's (k,) array, (N,) columns of a batch's (N, k)."""
    a = np.asarray(a)
    return a.tolist() if a.ndim == 1 else list(a.T)


def batch_namespace(n: int | None) -> Floats | Arrays:
    """The element type of a batch: floats for a lone robot (n None), arrays for n robots (n >= 1)."""
    return FLOATS if n is None else ARRAYS
