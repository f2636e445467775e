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

import numpy as np
import shapely

from zenomission.area import WorkArea
from zenomission.geo import FloatArray

#: Accumulated weight at which a cell's reliability reaches 63 percent.
RELIABILITY_WEIGHT = 5.0
#: Reading positions are rounded to this step (m) inside their cell for the weights.
STENCIL_STEP_M = 0.05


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
        self.flag = np.where(self.inside, 0, -1).astype(np.int8)
        self.weight = np.zeros((self.rows, self.cols))
        self.wsum = np.zeros((self.rows, self.cols))
        self.visited = np.zeros((self.rows, self.cols), dtype=bool)
        self.readings = 0
        self._queue: list[tuple[int, FloatArray, float]] = []
        self._offsets: dict[tuple[int, ...], np.ndarray] = {}

    def update(self, a_m: float, b_m: float, c_pct: float) -> None:
        """Add one reading ``c_pct`` (percent) taken at Local (a, b) metres.

        Readings whose stencil lies wholly inside the grid are queued and applied in one
        vectorised step when a map is next read (:meth:`flush`); the result is the same.
        """
        self.readings += 1
        i, j = math.floor(a_m / self.cell_a), math.floor(b_m / self.cell_b)
        fa = round((a_m - i * self.cell_a) / STENCIL_STEP_M)
        fb = round((b_m - j * self.cell_b) / STENCIL_STEP_M)
        oi, oj, w = _stencil(fa, fb, self.cell_a, self.cell_b, self.radius_m)
        i0, j0 = i + oi, j + oj
        i1, j1 = i0 + w.shape[0], j0 + w.shape[1]
        if i0 >= 0 and j0 >= 0 and i1 <= self.rows and j1 <= self.cols:
            self._queue.append((i0 * self.cols + j0, w, c_pct))
        else:
            ci0, cj0 = max(0, i0), max(0, j0)
            ci1, cj1 = min(self.rows, i1), min(self.cols, j1)
            if ci0 < ci1 and cj0 < cj1:
                ws = w[ci0 - i0 : ci1 - i0, cj0 - j0 : cj1 - j0]
                self.weight[ci0:ci1, cj0:cj1] += ws
                self.wsum[ci0:ci1, cj0:cj1] += ws * c_pct
        if 0 <= i < self.rows and 0 <= j < self.cols:
            self.visited[i, j] = True
            if self.flag[i, j] == 0:
                self.flag[i, j] = 100

    def flush(self) -> None:
        """Apply the queued readings (cost proportional to their number, not to the grid)."""
        if not self._queue:
            return
        shape = self._queue[0][1].shape
        offsets = self._offsets.get(shape)
        if offsets is None:
            offsets = (
                np.arange(shape[0])[:, None] * self.cols + np.arange(shape[1])[None, :]
            ).ravel()
            self._offsets[shape] = offsets
        idx = (np.array([q[0] for q in self._queue])[:, None] + offsets).ravel()
        w = np.concatenate([st.ravel() for _, st, _ in self._queue])
        c = np.repeat([q[2] for q in self._queue], offsets.size)
        np.add.at(self.weight.reshape(-1), idx, w)
        np.add.at(self.wsum.reshape(-1), idx, w * c)
        self._queue.clear()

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
        self._queue.clear()
        measured = virtual >= 0
        if reliable is None:
            weight = np.where(measured, 1.0, 0.0)
        else:
            rel = np.clip(reliable, 0.0, 99.9) / 100.0
            weight = np.where(measured, -RELIABILITY_WEIGHT * np.log1p(-rel), 0.0)
        self.weight = weight
        self.wsum = np.where(measured, virtual, 0.0) * weight
        # Visited: flag 100; without a flag map, reliability 100 (the vehicle's own cells).
        if flag is not None:
            self.visited = flag >= 100
        elif reliable is not None:
            self.visited = measured & (reliable >= 100)
        else:
            self.visited = np.zeros_like(self.visited)
        self.flag = np.where(self.inside, np.where(self.visited, 100, 0), -1).astype(np.int8)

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
        return self._virtual(self.weight, self.wsum)

    @property
    def covered(self) -> np.ndarray:
        """True per cell that some reading's stencil reached (weight > 0)."""
        self.flush()
        return self.weight > 0

    @property
    def reliable(self) -> FloatArray:
        """Reliability 0..100 per cell."""
        self.flush()
        return self._reliable(self.weight, self.visited)

    def product_window(self, i0: int, i1: int, j0: int, j1: int) -> FloatArray:
        """virtual x reliable / 10000 (0..1) on rows i0..i1-1, columns j0..j1-1 only."""
        self.flush()
        w = self.weight[i0:i1, j0:j1]
        v = np.clip(self._virtual(w, self.wsum[i0:i1, j0:j1]), 0.0, None)
        return v * self._reliable(w, self.visited[i0:i1, j0:j1]) / 10000.0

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
