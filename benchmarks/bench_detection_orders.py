"""How soon a lawnmower meets a patch, against how much longer its line order makes the trip.

    python benchmarks/bench_detection_orders.py [--seeds N]

Geometry only, no simulation: on the bench suite (all families, N seeds), for each
scenario it draws the exploration's lines (2 r apart, in the direction and order whose
trip from the launch to the recovery point is shortest among those within r of 97 % of
the area, as the online planner does) flown in the order of a k-interleave: every k-th
line first, then the lines between on the way back, k = 1 (plain), 2, 3, 4. Along each
trip it finds the first point where the true field reads sogliaAvvicinamento (40 %),
and prints the median distance flown to it (m) and the worst trip length against the
plain one. Then, for a budget B of extra trip, the median when each mission flies the
coarsest interleave within B of its plain trip.

It measures what the issue's detection target asks of the line order: the planner
flies k = 2 where that costs at most 6 %; the median detection (937 s in the bench,
489 s with clessidra-rombo) follows the distance here.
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
from zenomission.planning.planner import INTERLEAVE_WITHIN
from zenomission.sim.field import Field
from zenomission.sim.scenario import require_scenario

KS = (1, 2, 3, 4)
Sweeps = tuple[tuple[transects._Sweep, ...], ...]
#: Per k: (trip length m, distance to detection m or None).
Mission = dict[int, tuple[float, float | None]]
BUDGETS = (0.0, 0.06, 0.10, 0.15)


def sweeps(region: Polygon, spacing_m: float, sides: tuple[float, ...], k: int) -> Sweeps:
    """Every direction's k-interleaved trips, as the planner's search holds them
    (transects' own private helpers: the same search, another line order)."""
    headings = sorted({math.radians(d) for d in range(180)} | {h % math.pi for h in sides})
    out: list[tuple[transects._Sweep, ...]] = []
    for lines in transects.sweep_lines_many(region, headings, spacing_m):
        if not lines:
            continue
        variants: list[transects._Sweep] = []
        for base in (lines, lines[::-1]):
            for backwards in (False, True) if k > 1 else (False,):
                for flip in (False, True):
                    order = transects.interleaved(list(base), k, backwards)
                    variants.append(transects._Sweep(transects.boustrophedon(order, flip)))
        out.append(tuple(variants))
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
    found: dict[int, list[float]] = {k: [] for k in KS}
    worst: dict[int, float] = dict.fromkeys(KS, 0.0)
    per_mission: list[Mission] = []
    cache: dict[tuple[bytes, int], Sweeps] = {}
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
            for k in KS:
                key = (region.wkb, k)
                if key not in cache:
                    cache[key] = sweeps(region, 2 * params.radius_m, sides, k)
                best = transects._shortest(
                    region, start, end, cache[key], (area, params.radius_m, 0.97)
                )
                assert best is not None
                length, pts = best
                d = detection_m(pts, start, field, area)
                mission[k] = (length, d)
                if d is not None:
                    found[k].append(d)
                worst[k] = max(worst[k], length / mission[1][0])
            per_mission.append(mission)
    print(f"{len(per_mission)} scenarios with patches, {args.seeds} seeds")
    print(f"{'k':>2} {'median to detection (m)':>24} {'worst trip / plain':>19}")
    for k in KS:
        print(f"{k:>2} {statistics.median(found[k]):>24.1f} {worst[k]:>19.3f}")
    print(f"{'budget':>7} {'median to detection (m)':>24}  (coarsest interleave within it)")
    for budget in BUDGETS:
        median = _median_found(per_mission, functools.partial(_coarsest_within, budget))
        print(f"{budget:>7.2f} {median:>24.1f}")
    # What the planner flies: k = 2 where that costs at most INTERLEAVE_WITHIN.
    median = _median_found(
        per_mission, lambda m: 2 if m[2][0] <= (1 + INTERLEAVE_WITHIN) * m[1][0] else 1
    )
    print(f"the planner's own order (k = 2 within {INTERLEAVE_WITHIN:.0%}): {median:.1f} m")


def _coarsest_within(budget: float, mission: Mission) -> int:
    """The largest k whose trip is at most ``budget`` (a fraction) longer than the plain one."""
    return max(k for k in KS if mission[k][0] <= (1 + budget) * mission[1][0])


def _median_found(per_mission: list[Mission], choose: Callable[[Mission], int]) -> float:
    """Median distance to detection (m) over the missions, each flying the interleave
    ``choose`` picks from its (trip length, distance) per k; missions that found nothing
    left out."""
    ds = [d for m in per_mission if (d := m[choose(m)][1]) is not None]
    return statistics.median(ds)


if __name__ == "__main__":
    main()
