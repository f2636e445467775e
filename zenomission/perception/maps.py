"""The mapping team's three maps over the circumscribed grid, updated reading by reading.

Maps are numpy arrays of shape (rows, columns), row i along Local a, column j along b,
cell (i, j) centred at ``((i + 0.5) * cell_a, (j + 0.5) * cell_b)`` Local metres:

* ``virtual``: percent 0..100, -1 where nothing was ever measured;
* ``flag``: 100 visited (the vehicle's own cell at some reading), 0 not yet, -1 outside
  the work area (cell centre outside the polygon);
* ``reliable``: 0..100, the confidence in ``virtual``.

The update rule for a reading ``c`` (percent) taken at Local (a, b): every cell whose
centre is within ``r`` metres, at distance d, receives weight ``w = 1 - d / r``, and
keeps ``W += w``, ``S += w c``; ``virtual = S / W`` (the weighted mean of what it
received). Reliability grows with the accumulated weight,
``reliable = 100 (1 - exp(-W / RELIABILITY_WEIGHT))``, and is 100 in every cell that
has been the vehicle's own cell. Distances are taken from the reading's position
rounded to ``STENCIL_STEP_M`` (5 cm, a weight error under 1.2 % with r = 3 m), so that
the weight stencils can be reused. Only the cells
within ``r`` are touched: the cost per reading does not depend on the size of the area.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Final

import numpy as np
import shapely

from zenomission.area import WorkArea
from zenomission.geo import FloatArray

#: Accumulated weight at which a cell's reliability reaches 63 percent.
RELIABILITY_WEIGHT: Final = 5.0
#: Reading positions are rounded to this step (m) inside their cell for the weights.
STENCIL_STEP_M: Final = 0.05
#: Blocks of fewer readings than this are taken in one by one (see :meth:`Maps.flush`).
SMALL_BLOCK: Final = 48


@lru_cache(maxsize=20000)
def _stencil(
    frac_a: int, frac_b: int, cell_a: float, cell_b: float, radius_m: float
) -> tuple[int, int, FloatArray]:
    """Weights around a reading at (frac_a, frac_b) x STENCIL_STEP_M inside its cell:
    (first row offset, first column offset, weights), offsets relative to its cell."""
    fa, fb = frac_a * STENCIL_STEP_M, frac_b * STENCIL_STEP_M
    ka, kb = math.ceil(radius_m / cell_a) + 1, math.ceil(radius_m / cell_b) + 1
    da = (np.arange(-ka, ka + 1) + 0.5) * cell_a - fa
    db = (np.arange(-kb, kb + 1) + 0.5) * cell_b - fb
    w = 1.0 - np.sqrt(np.add.outer(da * da, db * db)) / radius_m
    np.maximum(w, 0.0, out=w)
    w.setflags(write=False)
    return -ka, -kb, w


class Maps:
    """virtual, flag and reliable maps of a work area (see the module docstring for the rule)."""

    def __init__(self, area: WorkArea, radius_m: float) -> None:
        self.area = area
        self.radius_m = float(radius_m)
        self.rows, self.cols = area.grid_shape
        self.cell_a, self.cell_b = area.cell_m
        centre_a = (np.arange(self.rows) + 0.5) * self.cell_a
        centre_b = (np.arange(self.cols) + 0.5) * self.cell_b
        aa, bb = np.meshgrid(centre_a, centre_b, indexing="ij")
        self.inside = shapely.contains_xy(area.polygon, aa, bb)
        self._flag = np.where(self.inside, 0, -1).astype(np.int8)
        self._weight = np.zeros((self.rows, self.cols))
        self._wsum = np.zeros((self.rows, self.cols))
        self._visited = np.zeros((self.rows, self.cols), dtype=bool)
        self.readings = 0
        #: The highest reading taken in (percent; -1 before any): no cell's ``virtual``,
        #: a weighted mean of readings, is above it.
        self.max_reading_pct = -1.0
        #: Readings not yet taken in, in time order, flat: a (m), b (m), c (percent) of
        #: the first, then of the second... (no tuple per reading, one array per block).
        self._pending: list[float] = []
        #: How many of them (readings) have marked their cell visited already.
        self._marked = 0
        ka = math.ceil(self.radius_m / self.cell_a) + 1
        kb = math.ceil(self.radius_m / self.cell_b) + 1
        #: Every stencil's shape (rows, columns): the same for any reading.
        self._shape = (2 * ka + 1, 2 * kb + 1)
        #: Every stencil's first cell, relative to the reading's cell (rows, columns).
        self._first_offset = (-ka, -kb)
        #: Flattened stencils by their fractional position's key (see _take_in_vectorised).
        self._stencil_rows: dict[int, FloatArray] = {}
        #: A stencil's flat cell indices relative to its first cell.
        self._offsets = (
            np.arange(self._shape[0])[:, None] * self.cols + np.arange(self._shape[1])[None, :]
        ).ravel()

    def update(self, a_m: float, b_m: float, c_pct: float) -> None:
        """Add one reading ``c_pct`` (percent) taken at Local (a, b) metres.

        Readings are taken in all at once, vectorised over the block of readings since
        the last time a map was read (:meth:`flush`): the same maps, to the bit, as when
        each reading's stencil was worked out as it came (each cell's sums are added in
        the same order).
        """
        self.readings += 1
        if c_pct > self.max_reading_pct:
            self.max_reading_pct = c_pct
        pending = self._pending
        pending.append(a_m)
        pending.append(b_m)
        pending.append(c_pct)

    @property
    def weight(self) -> FloatArray:
        """Accumulated stencil weight per cell (W of the module docstring)."""
        self.flush()
        return self._weight

    @property
    def wsum(self) -> FloatArray:
        """Accumulated weight x reading per cell (S, percent)."""
        self.flush()
        return self._wsum

    @property
    def visited(self) -> np.ndarray:
        """True per cell that has been the vehicle's own cell at some reading."""
        self._mark()
        return self._visited

    @property
    def flag(self) -> np.ndarray:
        """100 visited, 0 not yet, -1 outside the work area (int8 per cell)."""
        self._mark()
        return self._flag

    def _cells(self, block: FloatArray) -> tuple[np.ndarray, np.ndarray]:
        """Each reading's cell (row i, column j; any integers) for rows of (a, b, c)."""
        return np.floor(block[:, 0] / self.cell_a), np.floor(block[:, 1] / self.cell_b)

    def _mark(self) -> None:
        """Mark the cells of the pending readings visited (and flag them 100 where 0)."""
        count = len(self._pending) // 3
        if self._marked == count:
            return
        new = self._pending[3 * self._marked :]
        self._marked = count
        if len(new) < 3 * SMALL_BLOCK:
            self._mark_flat(new)
        else:
            self._mark_block(np.array(new, dtype=float).reshape(-1, 3))

    def _mark_flat(self, new: list[float]) -> None:
        """:meth:`_mark` for a few readings (flat a, b, c as in ``_pending``), in floats."""
        flag = self._flag
        for k in range(0, len(new), 3):
            i0, j0 = math.floor(new[k] / self.cell_a), math.floor(new[k + 1] / self.cell_b)
            if 0 <= i0 < self.rows and 0 <= j0 < self.cols:
                self._visited[i0, j0] = True
                if flag[i0, j0] == 0:
                    flag[i0, j0] = 100

    def _mark_block(self, block: FloatArray) -> None:
        """:meth:`_mark` for rows of (a m, b m, c percent), in arrays."""
        flag = self._flag
        i, j = self._cells(block)
        ok = (i >= 0) & (i < self.rows) & (j >= 0) & (j < self.cols)
        i, j = i[ok].astype(np.intp), j[ok].astype(np.intp)
        self._visited[i, j] = True
        cells = flag[i, j]
        flag[i[cells == 0], j[cells == 0]] = 100

    def flush(self) -> None:
        """Take the pending readings in (cost proportional to their number, not to the grid).

        Readings whose stencil crosses the grid's edge are added first, then the others in
        one ``np.add.at``: the order in which each cell received them before the update was
        vectorised (the edge ones at once, the others at the next read). A block of fewer
        than SMALL_BLOCK readings is worked out one by one (numpy's cost per call is more
        than theirs), with the same arithmetic and order."""
        if not self._pending:
            return
        pending, marked = self._pending, self._marked
        self._pending, self._marked = [], 0
        if len(pending) < 3 * SMALL_BLOCK:
            self._mark_flat(pending[3 * marked :])
            self._take_in_one_by_one(pending)
            return
        block = np.array(pending, dtype=float).reshape(-1, 3)
        if marked < len(block):
            self._mark_block(block[marked:])
        self._take_in_vectorised(block)

    def _take_in_one_by_one(self, pending: list[float]) -> None:
        """:meth:`flush` for a small block (flat a, b, c as in ``_pending``): each reading's
        cell and stencil in floats."""
        starts: list[int] = []
        weights: list[FloatArray] = []
        values: list[float] = []
        h, w_cols = self._shape
        for k in range(0, len(pending), 3):
            a_m, b_m, c_pct = pending[k], pending[k + 1], pending[k + 2]
            i, j = math.floor(a_m / self.cell_a), math.floor(b_m / self.cell_b)
            fa = round((a_m - i * self.cell_a) / STENCIL_STEP_M)
            fb = round((b_m - j * self.cell_b) / STENCIL_STEP_M)
            oi, oj, st = _stencil(fa, fb, self.cell_a, self.cell_b, self.radius_m)
            i0, j0 = i + oi, j + oj
            if i0 >= 0 and j0 >= 0 and i0 + h <= self.rows and j0 + w_cols <= self.cols:
                starts.append(i0 * self.cols + j0)
                weights.append(st.reshape(-1))
                values.append(c_pct)
            else:
                self._add_clipped(i0, j0, st, c_pct)
        if starts:
            self._add_inner(np.array(starts), np.concatenate(weights), np.array(values))

    def _take_in_vectorised(self, block: FloatArray) -> None:
        """:meth:`flush` for a large block, rows of (a m, b m, c percent): cells and stencils
        in arrays."""
        i, j = self._cells(block)
        # round() as Python's: half to even, as np.rint.
        fa = np.rint((block[:, 0] - i * self.cell_a) / STENCIL_STEP_M).astype(np.int64)
        fb = np.rint((block[:, 1] - j * self.cell_b) / STENCIL_STEP_M).astype(np.int64)
        keys, first, inverse = np.unique(
            fa * (1 << 20) + fb, return_index=True, return_inverse=True
        )
        # One flattened stencil a row, each made once per map (a dict of Python ints: the
        # stencil cache's arguments cost more to hash than the stencil to copy).
        known = self._stencil_rows
        rows: list[FloatArray] = []
        for key, frac_a, frac_b in zip(
            keys.tolist(), fa[first].tolist(), fb[first].tolist(), strict=True
        ):
            row = known.get(key)
            if row is None:
                row = _stencil(frac_a, frac_b, self.cell_a, self.cell_b, self.radius_m)[2]
                row = row.reshape(-1)
                known[key] = row
            rows.append(row)
        oi, oj = self._first_offset
        h, w_cols = self._shape
        i0 = i.astype(np.int64) + oi
        j0 = j.astype(np.int64) + oj
        inner = (i0 >= 0) & (j0 >= 0) & (i0 + h <= self.rows) & (j0 + w_cols <= self.cols)
        stack = np.concatenate(rows).reshape(len(rows), -1)
        edge = ~inner
        if edge.any():
            self._add_clipped_block(i0[edge], j0[edge], stack[inverse[edge]], block[edge, 2])
        if inner.any():
            self._add_inner(
                i0[inner] * self.cols + j0[inner], stack[inverse[inner]].ravel(), block[inner, 2]
            )

    def _add_clipped(self, i0: int, j0: int, st: FloatArray, c_pct: float) -> None:
        """Add one stencil ``st`` whose first cell is (i0, j0), clipped to the grid."""
        h, w_cols = st.shape
        ci0, cj0 = max(0, i0), max(0, j0)
        ci1, cj1 = min(self.rows, i0 + h), min(self.cols, j0 + w_cols)
        if ci0 < ci1 and cj0 < cj1:
            ws = st[ci0 - i0 : ci1 - i0, cj0 - j0 : cj1 - j0]
            self._weight[ci0:ci1, cj0:cj1] += ws
            self._wsum[ci0:ci1, cj0:cj1] += ws * c_pct

    def _add_clipped_block(
        self, i0: np.ndarray, j0: np.ndarray, weights: FloatArray, values: FloatArray
    ) -> None:
        """:meth:`_add_clipped` for several stencils at once: their first cells (rows,
        columns), their weights (one flattened stencil a row), one reading (percent) each.
        Added in one ``np.add.at`` in reading order: each cell gets the same sums, in the
        same order, as one stencil after the other."""
        h, w_cols = self._shape
        rows = i0[:, None, None] + np.arange(h)[None, :, None]
        cols = j0[:, None, None] + np.arange(w_cols)[None, None, :]
        ok = (rows >= 0) & (rows < self.rows) & (cols >= 0) & (cols < self.cols)
        idx = (rows * self.cols + cols)[ok]
        w = weights.reshape(ok.shape)[ok]
        c = np.broadcast_to(values[:, None, None], ok.shape)[ok]
        np.add.at(self._weight.reshape(-1), idx, w)
        np.add.at(self._wsum.reshape(-1), idx, w * c)

    def _add_inner(self, starts: np.ndarray, weights: FloatArray, values: FloatArray) -> None:
        """Add whole stencils: their first cells' flat indices, their weights one after the
        other (flattened), one reading (percent) each."""
        idx = (starts[:, None] + self._offsets).ravel()
        c = np.repeat(values, self._offsets.size)
        np.add.at(self._weight.reshape(-1), idx, weights)
        np.add.at(self._wsum.reshape(-1), idx, weights * c)

    def load_grids(
        self,
        virtual: FloatArray,
        reliable: FloatArray | None = None,
        flag: FloatArray | None = None,
    ) -> None:
        """Replace the maps by the mapping team's (arrays of the grid's shape, OccupancyGrid
        values: virtual percent or -1, reliable 0..100, flag 100 / 0 / -1).

        The accumulated weight is recovered from the reliability by inverting its rule (so
        that readings added afterwards weigh in as they would have), 1 where it is not given.
        """
        self._pending.clear()
        self._marked = 0
        measured = virtual >= 0
        self.max_reading_pct = float(np.max(virtual, initial=-1.0))
        if reliable is None:
            weight = np.where(measured, 1.0, 0.0)
        else:
            rel = np.clip(reliable, 0.0, 99.9) / 100.0
            weight = np.where(measured, -RELIABILITY_WEIGHT * np.log1p(-rel), 0.0)
        self._weight = weight
        self._wsum = np.where(measured, virtual, 0.0) * weight
        # Visited: flag 100; without a flag map, reliability 100 (the vehicle's own cells).
        if flag is not None:
            self._visited = flag >= 100
        elif reliable is not None:
            self._visited = measured & (reliable >= 100)
        else:
            self._visited = np.zeros_like(self._visited)
        self._flag = np.where(self.inside, np.where(self._visited, 100, 0), -1).astype(np.int8)

    def _virtual(self, w: FloatArray, s: FloatArray) -> FloatArray:
        out = np.full(w.shape, -1.0)
        np.divide(s, w, out=out, where=w > 0)
        return np.minimum(out, 100.0, out=out)  # S / W can round a hair above 100

    def _reliable(self, w: FloatArray, visited: np.ndarray) -> FloatArray:
        rel = 100.0 * (1.0 - np.exp(w * (-1.0 / RELIABILITY_WEIGHT)))
        rel[visited] = 100.0
        return rel

    @property
    def virtual(self) -> FloatArray:
        """Percent 0..100 per cell, -1 never measured."""
        self.flush()
        return self._virtual(self._weight, self._wsum)

    @property
    def covered(self) -> np.ndarray:
        """True per cell that some reading's stencil reached (weight > 0)."""
        self.flush()
        return self._weight > 0

    @property
    def reliable(self) -> FloatArray:
        """Reliability 0..100 per cell."""
        self.flush()
        return self._reliable(self._weight, self._visited)

    def product_window(self, i0: int, i1: int, j0: int, j1: int) -> FloatArray:
        """virtual x reliable / 10000 (0..1) on rows i0..i1-1, columns j0..j1-1 only."""
        self.flush()
        w = self._weight[i0:i1, j0:j1]
        v = np.clip(self._virtual(w, self._wsum[i0:i1, j0:j1]), 0.0, None)
        return v * self._reliable(w, self._visited[i0:i1, j0:j1]) / 10000.0

    def product(self) -> FloatArray:
        """virtual x reliable / 10000 (0..1) over the whole grid."""
        return self.product_window(0, self.rows, 0, self.cols)

    def occupancy_grid(self, which: str) -> list[int]:
        """One map in nav_msgs/OccupancyGrid layout: row-major int8 values as a list."""
        if which == "virtual":
            v = self.virtual
            data = np.where(v < 0, -1, np.rint(v))
        elif which == "flag":
            data = self.flag
        elif which == "reliable":
            data = np.rint(self.reliable)
        else:
            raise ValueError(f"unknown map {which!r} (virtual, flag or reliable)")
        return [int(x) for x in np.asarray(data, dtype=np.int8).ravel(order="C")]
