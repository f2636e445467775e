"""How soon a lawnmower meets a patch, against how much longer its line order makes the trip.

    python benchmarks/bench_detection_orders.py [--seeds N]

Geometry only, no simulation: on the bench suite (all families, N seeds), for each
scenario it draws the exploration's lines (2 r apart, in the direction and order whose
trip from the launch to the recovery point is shortest among those within r of 97 % of
the area, as the online planner does) flown in two kinds of order, for k = 2 .. 6:

- ``interleaved``: every k-th line first, then the next k-th on the way back, and so on
  (k passes over the area);
- ``coarse-first``: every k-th line first, then all the others on the way back (two
  passes, whatever k).

Along each trip it finds the first point where the true field reads
sogliaAvvicinamento (40 %), and prints the median distance flown to it (m), and the
worst and median trip length against the plain one. Then what the planner flies:
coarse-first with COARSE_K where that trip is within INTERLEAVE_WITHIN of the plain
one, plain elsewhere; and the same for other budgets.

The median detection time in the bench follows the distance here: 937 s for 405 m with
every other line first within 6 % (the planner before), 598 s for 302 m with what it
flies now. Looking beside the line where the readings rose short of the level (the
planner's LOOK_FRACTION, not modelled here) brings the bench's median to 477 s; it was
489 s with clessidra-rombo.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import math
import statistics
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from shapely.geometry import Polygon

from zenomission.area import WorkArea
from zenomission.bench.families import ALL_FAMILIES, write_suite
from zenomission.geo import FastFrame
from zenomission.params import load_params
from zenomission.patterns import transects
from zenomission.planning.planner import COARSE_K, INTERLEAVE_WITHIN
from zenomission.sim.field import Field
from zenomission.sim.scenario import require_scenario

KS = (2, 3, 4, 5, 6)
ORDERS: dict[str, Callable[[list[int], int, int], list[int]]] = {
    "interleaved": lambda lines, k, first: transects.interleaved(lines, k, first % 2 == 1),
    "coarse-first": transects.coarse_first,
}
Sweeps = tuple[tuple[transects._Sweep, ...], ...]
#: Per (order, k), and ("plain", 1): (trip length m, distance to detection m or None).
Mission = dict[tuple[str, int], tuple[float, float | None]]
BUDGETS = (0.0, 0.03, 0.06, 0.10, 0.15)


def sweeps(
    region: Polygon, spacing_m: float, sides: tuple[float, ...], order: str, k: int
) -> Sweeps:
    """Every direction's trips in ``order`` with ``k``, as the planner's search holds them
    (transects' own private helpers: the same search, another line order)."""
    headings = sorted({math.radians(d) for d in range(180)} | {h % math.pi for h in sides})
    arrange = ORDERS.get(order, lambda lines, _k, _first: lines)
    out: list[tuple[transects._Sweep, ...]] = []
    for lines in transects.sweep_lines_many(region, headings, spacing_m):
        if not lines:
            continue
        orders: list[list[int]] = []
        flips: list[bool] = []
        for base in (list(range(len(lines))), list(range(len(lines)))[::-1]):
            for first in range(k):
                for flip in (False, True):
                    orders.append(arrange(base, k, first))
                    flips.append(flip)
        out.append(tuple(transects._Sweep.flying(np.asarray(lines), orders, flips)))
    return tuple(out)


def detection_m(
    pts: list[np.ndarray], start: np.ndarray, field: Field, area: WorkArea
) -> float | None:
    """Distance (m) along start -> pts to the first point (every 0.5 m) reading >= 40 %."""
    path = np.vstack([start, np.asarray(pts)])
    flown = 0.0
    for a, b in itertools.pairwise(path):
        length = float(np.hypot(*(b - a)))
        s = np.linspace(0.0, 1.0, max(2, int(length / 0.5)))
        q = a + (b - a) * s[:, None]
        n, e = area.frame.local2ned(q[:, 0], q[:, 1])
        hit = np.flatnonzero(field.value(np.asarray(n), np.asarray(e), 0.0) >= 40.0)
        if len(hit):
            return flown + length * float(s[hit[0]])
        flown += length
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=7, help="scenarios per family and area")
    args = parser.parse_args()
    kinds = [("plain", 1)] + [(order, k) for order in ORDERS for k in KS]
    per_mission: list[Mission] = []
    cache: dict[tuple[bytes, str, int], Sweeps] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for params_path, scen_path in write_suite(Path(tmp), ALL_FAMILIES, seeds=args.seeds):
            params = load_params(params_path).params
            assert params is not None
            scen, _ = require_scenario(scen_path)
            if not scen.patches and not scen.polygons:
                continue
            area = params.area
            field = Field.from_scenario(scen, FastFrame(area.frame))
            # The robust tracker's exploration inset (1 m, at least the clearance).
            region = area.inner(max(1.0, params.clearance_m))
            start = np.asarray(area.to_local(scen.start_ll_deg or params.recovery_ll_deg))
            end = np.asarray(area.to_local(params.recovery_ll_deg))
            sides = tuple(transects.side_headings_rad(params))
            mission: Mission = {}
            for order, k in kinds:
                key = (region.wkb, order, k)
                if key not in cache:
                    cache[key] = sweeps(region, 2 * params.radius_m, sides, order, k)
                best = transects._shortest(
                    region, start, end, cache[key], (area, params.radius_m, 0.97)
                )
                assert best is not None
                length, pts = best
                mission[order, k] = (length, detection_m(pts, start, field, area))
            per_mission.append(mission)
    print(f"{len(per_mission)} scenarios with patches, {args.seeds} seeds")
    print(
        f"{'order':>12} {'k':>2} {'median to detection (m)':>24} {'trip / plain: worst':>20} {'median':>7}"
    )
    for order, k in kinds:
        ratios = [m[order, k][0] / m["plain", 1][0] for m in per_mission]
        median = _median_found(per_mission, lambda _m, kind=(order, k): kind)
        print(
            f"{order:>12} {k:>2} {median:>24.1f} {max(ratios):>20.3f} {statistics.median(ratios):>7.3f}"
        )
    print(
        f"{'budget':>7} {'median to detection (m)':>24}  (coarse-first, k = {COARSE_K}, within it)"
    )
    for budget in BUDGETS:
        median = _median_found(per_mission, functools.partial(_within, budget))
        print(f"{budget:>7.2f} {median:>24.1f}")
    median = _median_found(per_mission, functools.partial(_within, INTERLEAVE_WITHIN))
    print(f"the planner's own order (within {INTERLEAVE_WITHIN:.0%}): {median:.1f} m")


def _within(budget: float, mission: Mission) -> tuple[str, int]:
    """Coarse-first with COARSE_K if its trip is at most ``budget`` (a fraction) longer
    than the plain one, else plain."""
    kind = ("coarse-first", COARSE_K)
    return kind if mission[kind][0] <= (1 + budget) * mission["plain", 1][0] else ("plain", 1)


def _median_found(
    per_mission: list[Mission], choose: Callable[[Mission], tuple[str, int]]
) -> float:
    """Median distance to detection (m) over the missions, each flying the order
    ``choose`` picks from its (trip length, distance) per order; missions that found
    nothing left out."""
    ds = [d for m in per_mission if (d := m[choose(m)][1]) is not None]
    return statistics.median(ds)


if __name__ == "__main__":
    main()
