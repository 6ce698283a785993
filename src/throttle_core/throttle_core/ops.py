"""Two numerical backends behind one set of primitives: Python floats and numpy arrays.

Every algorithm of the core (plant, surfaces, stepper, adaptation, filters) is
written once against the primitives of a backend ``xp`` and runs on either:

* :data:`SCALAR` works on plain Python floats.  The node graph processes one
  sample of one engine at a time, where numpy's per-call overhead (about 1 us a
  call on a one-element array) would dominate: the scalar backend makes a
  sample several times cheaper.
* :func:`vector` works on numpy arrays of shape ``(n,)``, one entry per
  Monte-Carlo draw, so a batch of draws is one run.

Only the primitives differ between the two (a bisection on a list against
``np.searchsorted``); the tests check that both backends give the same numbers.
Comparisons in shared code use the primitives (``xp.where``, ``xp.logical_not``)
rather than ``if`` or ``~``, which mean different things for floats and arrays.
"""

from __future__ import annotations

import bisect
import math

import numpy as np


class Scalar:
    """Primitives on Python floats (one engine, one sample at a time)."""

    name = "scalar"
    n = None

    @staticmethod
    def full(value):
        """``value`` as this backend's number."""
        return float(value)

    @staticmethod
    def asarray(value):
        """A number of this backend (a float)."""
        return float(value)

    isfinite = staticmethod(math.isfinite)
    exp = staticmethod(math.exp)
    cos = staticmethod(math.cos)
    sqrt = staticmethod(math.sqrt)
    floor = staticmethod(math.floor)
    abs = staticmethod(abs)

    @staticmethod
    def all_finite(*values) -> bool:
        """True when every value is finite."""
        for v in values:
            if not math.isfinite(v):
                return False
        return True

    @staticmethod
    def clip(x, lo, hi):
        """``x`` limited to ``[lo, hi]``; NaN stays NaN (as ``np.clip``)."""
        if x < lo:
            return lo
        if x > hi:
            return hi
        return x

    @staticmethod
    def minimum(a, b):
        """Smaller of ``a`` and ``b``; NaN if either is NaN (as ``np.minimum``)."""
        if a != a or b != b:
            return math.nan
        return a if a < b else b

    @staticmethod
    def maximum(a, b):
        """Larger of ``a`` and ``b``; NaN if either is NaN (as ``np.maximum``)."""
        if a != a or b != b:
            return math.nan
        return a if a > b else b

    @staticmethod
    def where(condition, a, b):
        """``a`` where ``condition`` holds, else ``b``."""
        return a if condition else b

    @staticmethod
    def logical_not(condition):
        """Boolean negation."""
        return not condition

    @staticmethod
    def any(condition) -> bool:
        """True if the condition holds (for any draw)."""
        return bool(condition)

    @staticmethod
    def to_float(value) -> float:
        """The value as a float (the first draw's, for arrays)."""
        return float(value)

    @staticmethod
    def quantize(x, hi: int):
        """``x`` rounded half to even and limited to ``[0, hi]``; NaN gives 0."""
        if x != x:
            return 0
        if x <= 0.0:
            return 0
        if x >= hi:
            return hi
        return int(round(x))

    # ------------------------------------------------------------ tables
    @staticmethod
    def cell(grid: list, x):
        """Index of the grid cell holding ``x`` (clamped to the grid) and the fraction in it."""
        if x <= grid[0]:
            return 0, 0.0
        last = len(grid) - 2
        if x >= grid[-1]:
            return last, 1.0
        i = bisect.bisect_right(grid, x) - 1
        if i > last:
            i = last
        lo = grid[i]
        return i, (x - lo) / (grid[i + 1] - lo)

    @classmethod
    def interp(cls, x, table):
        """Linear interpolation in a :class:`Table1D`, held at its edge values."""
        xs, ys = table.xs_list, table.ys_list
        if x != x:
            return math.nan
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        i, frac = cls.cell(xs, x)
        return ys[i] + frac * (ys[i + 1] - ys[i])

    @classmethod
    def bilinear(cls, table, x, y):
        """Bilinear interpolation in a :class:`Table2D`, held at its edges."""
        if x != x or y != y:
            return math.nan
        i, fx = cls.cell(table.x_list, x)
        j, fy = cls.cell(table.y_list, y)
        c0, c1, c2, c3 = table.cells_list[i][j]
        return c0 + fy * c1 + fx * (c2 + fy * c3)

    @classmethod
    def invert_rows(cls, table, x, target):
        """The ``y`` at which the table, interpolated at ``x``, equals ``target`` (clamped)."""
        if x != x or target != target:
            return math.nan
        i, fx = cls.cell(table.x_list, x)
        lo_row, hi_row = table.values_list[i], table.values_list[i + 1]
        g = 1.0 - fx
        ys = table.y_list
        prev = g * lo_row[0] + fx * hi_row[0]
        if target <= prev:
            return ys[0]
        for j in range(1, len(ys)):
            value = g * lo_row[j] + fx * hi_row[j]
            if target <= value:
                return ys[j - 1] + (target - prev) / (value - prev) * (ys[j] - ys[j - 1])
            prev = value
        return ys[-1]

    # ----------------------------------------------------------- delay line
    @staticmethod
    def ring(length: int, value):
        """A ring buffer of ``length`` numbers, all ``value``."""
        return [float(value)] * length

    @staticmethod
    def ring_get(ring, index):
        """``ring[index % len(ring)]`` (index may be negative)."""
        return ring[index % len(ring)]

    @staticmethod
    def ring_set(ring, index, value):
        """``ring[index % len(ring)] = value``."""
        ring[index % len(ring)] = value

    @staticmethod
    def ring_fill(ring, value):
        """Set every slot of the ring to ``value``."""
        ring[:] = [float(value)] * len(ring)


class Vector:
    """Primitives on numpy arrays of shape ``(n,)``, one entry per draw."""

    name = "vector"

    def __init__(self, n: int):
        self.n = int(n)
        self._cols = np.arange(self.n)

    def full(self, value):
        """``value`` broadcast to ``(n,)`` (a copy)."""
        return np.broadcast_to(np.asarray(value, dtype=float), (self.n,)).copy()

    def asarray(self, value):
        """``value`` as a float array of shape ``(n,)``."""
        return np.broadcast_to(np.asarray(value, dtype=float), (self.n,))

    isfinite = staticmethod(np.isfinite)
    exp = staticmethod(np.exp)
    cos = staticmethod(np.cos)
    sqrt = staticmethod(np.sqrt)
    abs = staticmethod(np.abs)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    where = staticmethod(np.where)
    logical_not = staticmethod(np.logical_not)

    @staticmethod
    def floor(x):
        """Whole part, as integers."""
        return np.floor(x).astype(int)

    @staticmethod
    def all_finite(*values):
        """Per draw: every value finite."""
        ok = np.isfinite(values[0])
        for v in values[1:]:
            ok = ok & np.isfinite(v)
        return ok

    @staticmethod
    def clip(x, lo, hi):
        """``x`` limited to ``[lo, hi]`` (minimum/maximum: several times faster than np.clip)."""
        return np.minimum(np.maximum(x, lo), hi)

    @staticmethod
    def any(condition) -> bool:
        """True if the condition holds for any draw."""
        return bool(np.any(condition))

    @staticmethod
    def to_float(value) -> float:
        """The first draw's value as a float."""
        return float(np.asarray(value).reshape(-1)[0])

    @staticmethod
    def quantize(x, hi: int):
        """``x`` rounded half to even and limited to ``[0, hi]``; NaN gives 0."""
        return np.clip(np.rint(np.nan_to_num(x, nan=0.0)), 0, hi).astype(int)

    # ------------------------------------------------------------ tables
    @staticmethod
    def cell(grid: np.ndarray, x):
        """Cell index and fraction of every ``x`` (clamped to the grid)."""
        x = np.minimum(np.maximum(x, grid[0]), grid[-1])
        i = np.minimum(np.searchsorted(grid, x, side="right") - 1, grid.size - 2)
        lo = grid[i]
        return i, (x - lo) / (grid[i + 1] - lo)

    @staticmethod
    def interp(x, table):
        """Linear interpolation in a :class:`Table1D`, held at its edge values."""
        return np.interp(x, table.xs, table.ys)

    @classmethod
    def bilinear(cls, table, x, y):
        """Bilinear interpolation in a :class:`Table2D`, held at its edges."""
        i, fx = cls.cell(table.x, np.asarray(x, dtype=float))
        j, fy = cls.cell(table.y, np.asarray(y, dtype=float))
        c = table.cells[i, j]
        return c[..., 0] + fy * c[..., 1] + fx * (c[..., 2] + fy * c[..., 3])

    @classmethod
    def invert_rows(cls, table, x, target):
        """The ``y`` at which the table, interpolated at ``x``, equals ``target`` (clamped)."""
        x, target = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(target, dtype=float))
        i, fx = cls.cell(table.x, x)
        rows = (1 - fx)[..., None] * table.values[i] + fx[..., None] * table.values[i + 1]
        ys = table.y
        j = np.clip(np.sum(rows < target[..., None], axis=-1) - 1, 0, ys.size - 2)
        lo = np.take_along_axis(rows, j[..., None], axis=-1)[..., 0]
        hi = np.take_along_axis(rows, (j + 1)[..., None], axis=-1)[..., 0]
        frac = np.clip((target - lo) / (hi - lo), 0.0, 1.0)
        out = ys[j] + frac * (ys[j + 1] - ys[j])
        return np.where(np.isfinite(x) & np.isfinite(target), out, np.nan)

    # ----------------------------------------------------------- delay line
    def ring(self, length: int, value):
        """A ring buffer: ``length`` rows of ``(n,)``."""
        return np.broadcast_to(np.asarray(value, dtype=float), (length, self.n)).copy()

    def ring_get(self, ring, index):
        """Row ``index % length`` of each draw's column (index per draw)."""
        return ring[np.asarray(index) % ring.shape[0], self._cols]

    @staticmethod
    def ring_set(ring, index, value):
        """Set row ``index % length``."""
        ring[index % ring.shape[0]] = value

    @staticmethod
    def ring_fill(ring, value):
        """Set every row of the ring to ``value``."""
        ring[:] = value


#: The backend of the node graph: one engine, Python floats.
SCALAR = Scalar()


def vector(n: int) -> Vector:
    """The backend of a batch of ``n`` draws."""
    return Vector(n)


def backend(n: int | None):
    """:data:`SCALAR` for ``n`` None, else the vector backend of ``n`` draws."""
    return SCALAR if n is None else Vector(n)


class Table1D:
    """A 1-D look-up table ``y(x)``, ``x`` strictly increasing, in both backends' forms.

    Built from lists (:meth:`from_lists`, cheap: what a preview arriving every
    sample needs) it makes its numpy form only when the vector backend asks.
    """

    def __init__(self, xs, ys):
        self._xs = np.asarray(xs, dtype=float)
        self._ys = np.asarray(ys, dtype=float)
        self.xs_list = self._xs.tolist()
        self.ys_list = self._ys.tolist()

    @classmethod
    def from_lists(cls, xs: list, ys: list) -> "Table1D":
        """A table on Python lists (no copy, no numpy)."""
        table = cls.__new__(cls)
        table._xs = table._ys = None
        table.xs_list, table.ys_list = xs, ys
        return table

    @property
    def xs(self) -> np.ndarray:
        """Abscissae as an array."""
        if self._xs is None:
            self._xs = np.asarray(self.xs_list, dtype=float)
        return self._xs

    @property
    def ys(self) -> np.ndarray:
        """Values as an array."""
        if self._ys is None:
            self._ys = np.asarray(self.ys_list, dtype=float)
        return self._ys


class Table2D:
    """A 2-D table ``v(x, y)`` on a grid, with the bilinear interpolant's per-cell coefficients.

    ``c0 + c1*fy + c2*fx + c3*fx*fy`` on each cell: one look-up per evaluation.
    """

    def __init__(self, x, y, values):
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        t = np.asarray(values, dtype=float)
        self.values = t
        self.cells = np.stack(
            [
                t[:-1, :-1],
                t[:-1, 1:] - t[:-1, :-1],
                t[1:, :-1] - t[:-1, :-1],
                t[1:, 1:] - t[1:, :-1] - t[:-1, 1:] + t[:-1, :-1],
            ],
            axis=-1,
        )
        self.x_list = self.x.tolist()
        self.y_list = self.y.tolist()
        self.values_list = t.tolist()
        self.cells_list = [[tuple(c) for c in row] for row in self.cells.tolist()]
