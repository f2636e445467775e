"""Mapping update cost per reading: the 60 m sample lake against a 1 km x 1 km area.

    python benchmarks/bench_mapping.py

Prints microseconds per reading on each area (1 m cells, r = 3 m) and their ratio; the
update touches only the cells within r, so the ratio should be close to 1.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from zenomission.area import WorkArea
from zenomission.geo import ned2geodetic
from zenomission.params import load_params
from zenomission.perception.maps import Maps

ROOT = Path(__file__).resolve().parent.parent


def per_reading_us(area: WorkArea, n: int = 40000, seed: int = 1) -> float:
    """Mean time (us) of Maps.update over ``n`` readings along a random walk inside the area."""
    maps = Maps(area, 3.0)
    rng = np.random.default_rng(seed)
    lo = area.vertices_local_m.min(axis=0) + 5
    hi = area.vertices_local_m.max(axis=0) - 5
    centre = (lo + hi) / 2
    steps = rng.normal(0, 0.05, size=(n, 2)).cumsum(axis=0) + centre
    steps = np.clip(steps, lo, hi)
    values = rng.uniform(0, 100, n)
    t0 = time.perf_counter()
    for (a, b), c in zip(steps, values, strict=True):
        maps.update(float(a), float(b), float(c))
    maps.flush()
    return (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    """Print both figures and their ratio."""
    lake = load_params(ROOT / "templates" / "laghetti_campo.yaml").params
    assert lake is not None
    lat, lon, _ = ned2geodetic(
        np.array([0, 0, 1000, 1000]), np.array([0, 1000, 1000, 0]), 0.0, 43.7, 10.47
    )
    big = WorkArea.from_vertices(list(zip(lat.tolist(), lon.tolist(), strict=True)))
    per_reading_us(lake.area, 2000)  # warm-up
    small_us = per_reading_us(lake.area)
    big_us = per_reading_us(big)
    print(
        f"sample lake  {lake.area.grid_shape[0]} x {lake.area.grid_shape[1]} cells: {small_us:6.2f} us per reading"
    )
    print(
        f"1 km x 1 km  {big.grid_shape[0]} x {big.grid_shape[1]} cells: {big_us:6.2f} us per reading"
    )
    print(f"ratio (1 km / lake): {big_us / small_us:.2f}")


if __name__ == "__main__":
    main()
