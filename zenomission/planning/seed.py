"""The report's circumnavigation (Algorithm 2), kept faithful, with its known bugs fixed.

Per step, from the vehicle's position O0:

1. product = virtual x reliable / 10000 over the ``size`` x ``size`` window around the
   vehicle's cell, shrunk symmetrically near the grid border (*new_size*);
2. *elementiDaEstrarre*: the half of the window ahead of the vehicle, along the grid
   axis nearest its heading, so waypoints are not placed behind it;
3. *sogliaMaxDistance*: cells with soglia <= v < soglia + 0.05, else the cells holding
   the largest v with sogliaAvvicinamento <= v < soglia; the farthest from the vehicle is O2;
4. O1: apex of the isosceles triangle O0-O1-O2 with apex angle theta in 120..150 deg
   (5 deg steps), l = d / (2 sin(theta/2)), beta = pi/2 - theta/2, elbow up
   (alpha + beta) or down (alpha - beta); keep the O1 whose cell value is highest but not
   above O2's, the larger theta on ties, elbow up on a full tie;
5. reverse waypoints: at the work-area border (flag window holds -1) go back [O1, O0];
   inside the patch (every value >= soglia + 0.05) go back [O0, O1];
6. done when the vehicle's summed heading change (yaw at each O2 arrival) is within
   350..370 deg and the vehicle is within 3 m of where circumnavigation began.

Fixes of what the report says went wrong, each marked FIX below: the window at the grid
border (the report's four hand-written cases had inconsistent bounds; here one symmetric
rule), negative Local coordinates (impossible by construction, see area.py), repeated
uploads (the sequencer sends one upload per decision), O2 in the vehicle's own cell
(the report's l could be 0; here O2 must be >= 1 m away, the vehicle's own limit).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Final

import numpy as np
from mypy_extensions import mypyc_attr
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from zenomission.planning.planner import Finished, Fly, Lost, Planner, Step

BAND: Final = 0.05
THETAS_DEG: Final = tuple(range(120, 155, 5))
MIN_WAYPOINT_M: Final = 1.0
CLOSE_LOOP_M: Final = 3.0


@dataclass(frozen=True)
class Window:
    """The part of the product map the seed looks at.

    ``values`` are the product (0..1) on the extracted cells, ``origin`` the vehicle's
    cell inside them, ``border`` True if the flag window holds -1 or the window had to
    shrink at the grid border.
    """

    values: np.ndarray
    origin: tuple[int, int]
    top_left: tuple[int, int]
    border: bool


def window(planner: Planner) -> Window:
    """Build *elementiDaEstrarre* around the vehicle (steps 1-2 of the module docstring)."""
    maps = planner.maps
    a, b = planner.pos_local
    i, j = math.floor(a / maps.cell_a), math.floor(b / maps.cell_b)
    half = planner.params.window_cells // 2
    # FIX: one symmetric rule at the grid border instead of the report's four cases.
    dim = max(0, min(half, i, j, maps.rows - 1 - i, maps.cols - 1 - j))
    i0, i1, j0, j1 = i - dim, i + dim + 1, j - dim, j + dim + 1
    if i1 <= i0 or j1 <= j0 or i < 0 or j < 0 or i >= maps.rows or j >= maps.cols:
        return Window(np.zeros((0, 0)), (0, 0), (i, j), True)
    flags = maps.flag[i0:i1, j0:j1]
    border = dim < half or bool(np.any(flags == -1))
    values = maps.product_window(i0, i1, j0, j1)
    yaw = planner.yaw_local_rad
    ca, sa = math.cos(yaw), math.sin(yaw)
    if abs(ca) >= abs(sa):
        rows = slice(dim, None) if ca > 0 else slice(0, dim + 1)
        cols = slice(None)
        origin = (0 if ca > 0 else dim, dim)
        top = (i0 + (dim if ca > 0 else 0), j0)
    else:
        rows = slice(None)
        cols = slice(dim, None) if sa > 0 else slice(0, dim + 1)
        origin = (dim, 0 if sa > 0 else dim)
        top = (i0, j0 + (dim if sa > 0 else 0))
    return Window(values[rows, cols], origin, top, border)


def o2_candidate(
    win: Window, soglia: float, approach: float, cell_m: tuple[float, float]
) -> tuple[tuple[int, int], float, bool] | None:
    """*sogliaMaxDistance*: (cell offset from the vehicle, value, on the soglia band) or None."""
    v = win.values
    if v.size == 0:
        return None
    band = (v >= soglia) & (v < soglia + BAND)
    on_band = bool(band.any())
    if not on_band:
        below = (v >= approach) & (v < soglia)
        if not below.any():
            return None
        band = v == v[below].max()
    cells = np.argwhere(band)
    off = cells - np.array(win.origin)
    dist = np.hypot(off[:, 0] * cell_m[0], off[:, 1] * cell_m[1])
    # FIX: the report could pick the vehicle's own cell (l = 0); keep O2 >= 1 m away.
    far = dist >= MIN_WAYPOINT_M
    if not far.any():
        return None
    k = int(np.argmax(np.where(far, dist, -1.0)))
    cell = (int(cells[k, 0]), int(cells[k, 1]))
    return (int(off[k, 0]), int(off[k, 1])), float(v[cell]), on_band


def o1_point(
    o0: tuple[float, float],
    o2: tuple[float, float],
    win: Window,
    o2_value: float,
    cell_m: tuple[float, float],
) -> tuple[tuple[float, float], float, str]:
    """O1 on the isosceles construction: (point, theta deg, "up" or "down") (step 4)."""
    dx, dy = o2[0] - o0[0], o2[1] - o0[1]
    d = math.hypot(dx, dy)
    alpha = math.atan2(dy, dx)
    best: dict[str, tuple[float, float, tuple[float, float]]] = {}
    for elbow, sign in (("up", 1.0), ("down", -1.0)):
        for theta_deg in THETAS_DEG:
            theta = math.radians(theta_deg)
            beta = 0.5 * math.pi - 0.5 * theta
            length = d / (2 * math.sin(0.5 * theta))
            p = (
                o0[0] + length * math.cos(alpha + sign * beta),
                o0[1] + length * math.sin(alpha + sign * beta),
            )
            ci = math.floor((p[0] - o0[0]) / cell_m[0] + 0.5) + win.origin[0]
            cj = math.floor((p[1] - o0[1]) / cell_m[1] + 0.5) + win.origin[1]
            inside = 0 <= ci < win.values.shape[0] and 0 <= cj < win.values.shape[1]
            value = float(win.values[ci, cj]) if inside else -1.0
            if value > o2_value:
                value = -1.0
            # ">=" keeps the larger theta among equal values (the report's last index).
            if elbow not in best or value >= best[elbow][0]:
                best[elbow] = (value, float(theta_deg), p)
    up, down = best["up"], best["down"]
    if up[0] > down[0] or (up[0] == down[0] and up[1] >= down[1]):
        return up[2], up[1], "up"
    return down[2], down[1], "down"


def could_reach(max_reading_pct: float, approach: float) -> bool:
    """Whether a cell of the product map (0..1) can be at ``approach``
    (sogliaAvvicinamento, 0..1), given the highest reading so far (percent): virtual (a
    weighted mean of readings) is at most that reading and reliable at most 100, so the
    product is at most the reading / 100 (widened by a part in a million for the
    rounding of the mean and of the product)."""
    return max_reading_pct * (1.0 + 1e-6) / 100.0 >= approach


def heading_change_rad(yaws_rad: list[float]) -> float:
    """Signed sum of the changes between consecutive headings (rad), each wrapped to [-pi, pi)."""
    total = 0.0
    for h0, h1 in itertools.pairwise(yaws_rad):
        total += (h1 - h0 + math.pi) % (2 * math.pi) - math.pi
    return total


# A tracker is what a user extends: subclasses written in plain Python (see setup.py).
@mypyc_attr(allow_interpreted_subclasses=True)
@dataclass
class SeedTracker:
    """The report's Algorithm 2 as a tracker strategy."""

    name: str = "seed"
    return_mode: str = "perimeter"
    resume_after: bool = False
    sweep_unvisited: bool = False
    exploration: str = "clessidra-rombo"
    exploration_inset_m: float = 0.0
    look_beside: bool = False
    start: tuple[float, float] | None = None
    yaws_rad: list[float] = field(default_factory=list)
    #: heading_change_rad(yaws_rad), kept as the yaws come (the same sum, in the same order).
    turned_rad: float = 0.0
    last: tuple[tuple[float, float], tuple[float, float]] | None = None  # (O0, O1) of the last step
    steps: int = 0
    max_steps: int = 2000

    def _leg(self, planner: Planner) -> Fly | None:
        params = planner.params
        if self.last is None and not could_reach(
            planner.maps.max_reading_pct, params.soglia_avvicinamento
        ):
            return None  # no window can hold a candidate O2: what window() would find
        win = window(planner)
        if win.border and self.last is not None:
            o0, o1 = self.last
            return Fly((o1, o0), "reverse", "work-area border: reverse waypoints [O1, O0]")
        if (
            win.values.size
            and self.last is not None
            and bool(np.all(win.values >= params.soglia + BAND))
        ):
            o0, o1 = self.last
            return Fly((o0, o1), "reverse", "inside the patch: reverse waypoints [O0, O1]")
        cand = o2_candidate(win, params.soglia, params.soglia_avvicinamento, params.cell_m)
        if cand is None:
            return None
        (di, dj), value, on_band = cand
        o0 = planner.pos_local
        o2 = (o0[0] + di * params.cell_m[0], o0[1] + dj * params.cell_m[1])
        o1, _, _ = o1_point(o0, o2, win, value, params.cell_m)
        self.last = (o0, o1)
        phase = "circumnavigate" if on_band or self.start is not None else "approach"
        if phase == "circumnavigate" and self.start is None:
            self.start = o0
            self.yaws_rad = [planner.yaw_local_rad]
            self.turned_rad = 0.0
        return Fly((o1, o2), phase)

    def detect(self, planner: Planner) -> Fly | None:
        """First leg as soon as the window ahead holds a candidate O2."""
        return self._leg(planner)

    def patch_estimate(self, planner: Planner) -> BaseGeometry:
        """The report had no estimate of the patch: nothing beyond the map."""
        return Polygon()

    def update(self, planner: Planner) -> Step | None:
        """The report's planner acts only when O2 is reached."""
        return None

    def next(self, planner: Planner) -> Step:
        """O2 reached (it is the new O0): termination check, then the next leg."""
        self.steps += 1
        if self.start is not None:
            # The report summed the vehicle's yaw changes between waypoint arrivals.
            self.yaws_rad.append(planner.yaw_local_rad)
            self.turned_rad += heading_change_rad(self.yaws_rad[-2:])
            turned = abs(self.turned_rad)
            near = math.dist(planner.pos_local, self.start) < CLOSE_LOOP_M
            if 350 <= math.degrees(turned) <= 370 and near:
                return Finished(True)
        if self.steps > self.max_steps:
            return Finished(False, f"gave up after {self.max_steps} steps")
        leg = self._leg(planner)
        if leg is None:
            return Lost("no cell of the window ahead reaches sogliaAvvicinamento")
        return leg
