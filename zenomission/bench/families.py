"""Scenario families generated in code, on three work areas, written to disk for reuse.

Areas: the sample lake; a larger rotated basin in the southern and western hemispheres
(about 130 m x 85 m off Montevideo); a long thin reach at high latitude (about 260 m x
32 m near Tromsø). Families: round blobs of several sizes, elongated 3:1 and rotated,
concave (two overlapping blobs), touching the border, near a vertex, two patches, no
patch, drifting, high sensor noise (2 % and 5 % of full scale). The real-water families
(``WATER_FAMILIES``) add what the lake trial met: a current, a navigation error, a slow
sensor, and patches of any shape (a star-shaped polygon with bays and a filament).
``all`` is both. Every draw comes from a generator seeded by (family, area, seed index).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from zenomission.area import WorkArea
from zenomission.bundled import template_path
from zenomission.fileio import write_atomic
from zenomission.geo import ned2geodetic

FAMILIES = (
    "round",
    "elongated",
    "concave",
    "border",
    "vertex",
    "two",
    "none",
    "drift",
    "noise2",
    "noise5",
)
#: Real water: a current (0.05-0.15 m/s), a navigation error (bias up to 2 m, noise, walk),
#: a sensor with a 1-2 s lag and 1 % of readings lost, a concave filamentary polygon.
WATER_FAMILIES = ("current", "nav", "lag", "polygon")
ALL_FAMILIES = (*FAMILIES, *WATER_FAMILIES)


@dataclass(frozen=True)
class AreaSpec:
    """A work area: name, centre (lat, lon deg), length and width (m), heading of the length (deg)."""

    name: str
    centre_ll_deg: tuple[float, float]
    length_m: float
    width_m: float
    heading_deg: float
    skew: float = 0.15  # the quadrilateral is not a rectangle: corners moved by this fraction


AREAS = (
    AreaSpec("lake", (0.0, 0.0), 0.0, 0.0, 0.0),  # the bundled template, read from disk
    AreaSpec("basin", (-34.9350, -56.1600), 130.0, 85.0, 37.0),
    AreaSpec("reach", (69.6500, 18.9500), 260.0, 32.0, 72.0, skew=0.05),
)


def area_vertices(spec: AreaSpec) -> list[tuple[float, float]]:
    """Four (lat, lon) vertices of a generated area (a skewed rotated rectangle)."""
    half_l, half_w = spec.length_m / 2, spec.width_m / 2
    local = [
        (half_l, half_w * (1 - spec.skew)),
        (-half_l * (1 - spec.skew), half_w),
        (-half_l, -half_w),
        (half_l * (1 - spec.skew), -half_w * (1 + spec.skew / 2)),
    ]
    h = math.radians(spec.heading_deg)
    n = [x * math.cos(h) - y * math.sin(h) for x, y in local]
    e = [x * math.sin(h) + y * math.cos(h) for x, y in local]
    lat, lon, _ = ned2geodetic(np.array(n), np.array(e), 0.0, *spec.centre_ll_deg)
    return [(round(float(a), 9), round(float(b), 9)) for a, b in zip(lat, lon, strict=True)]


def params_text(spec: AreaSpec) -> str:
    """The parameter file of an area: the lake's template, or the template with new vertices."""
    template = template_path("laghetti_campo.yaml").read_text()
    if spec.name == "lake":
        return template
    area = WorkArea.from_vertices(area_vertices(spec))
    lines = [ln for ln in template.splitlines() if not ln.startswith("WP")]
    lines += [f"WP{i}: [{lat!r}, {lon!r}]" for i, (lat, lon) in enumerate(area.vertices_ll_deg)]
    return "\n".join(lines) + "\n"


def _rng(family: str, area: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([zlib.crc32(f"{family}/{area}".encode()), seed])


def _blob(
    area: WorkArea, point_local: np.ndarray, peak: float, sigma: tuple[float, float], heading: float
) -> dict[str, Any]:
    lat, lon = area.to_geodetic(point_local)
    return {
        "center": [round(lat, 9), round(lon, 9)],
        "peak": peak,
        "sigma": [round(sigma[0], 2), round(sigma[1], 2)],
        "heading_deg": round(heading, 1),
    }


def _polygon(area: WorkArea, rng: np.random.Generator, small: float) -> dict[str, Any]:
    """A star-shaped polygon patch with bays (radii 45-100 % of R) and one filament (a
    spike 1.8 R long), inside the area, as a scenario's patch mapping."""
    radius = float(rng.uniform(7.0, 11.0)) * small
    centre = _inside_point(area, rng, 2.0 * radius + 4)
    k = int(rng.integers(7, 11))
    # Evenly spread, jittered: neighbours stay apart enough for the filament's sides.
    angles = (np.arange(k) + rng.uniform(-0.3, 0.3, k)) * 2 * math.pi / k + rng.uniform(0, 6.3)
    radii = rng.uniform(0.45, 1.0, k) * radius
    spike = int(rng.integers(0, k))
    radii[spike] = 1.8 * radius
    pts = []
    for i, (a, r) in enumerate(zip(angles, radii, strict=True)):
        if i == spike:  # a narrow filament: its two sides close to the spike's direction
            for da, rr in ((-0.12, 0.5 * radius), (0.0, r), (0.12, 0.5 * radius)):
                pts.append(centre + rr * np.array([math.cos(a + da), math.sin(a + da)]))
        else:
            pts.append(centre + r * np.array([math.cos(a), math.sin(a)]))
    polygon = []
    for p in pts:
        lat, lon = area.to_geodetic(p)
        polygon.append([round(lat, 9), round(lon, 9)])
    return {
        "polygon": polygon,
        "peak": 100,
        "falloff_m": round(float(rng.uniform(1.0, 2.5)), 2),
    }


def _inside_point(area: WorkArea, rng: np.random.Generator, clearance: float) -> np.ndarray:
    lo, hi = area.vertices_local_m.min(axis=0), area.vertices_local_m.max(axis=0)
    for _ in range(2000):
        p = rng.uniform(lo, hi)
        if area.distance_to_border_m(*p) >= clearance:
            return p
    inner = area.inner(min(clearance, 0.45 * min(area.extent_m)))
    c = inner.representative_point()
    return np.array([c.x, c.y])


def scenario(family: str, spec_name: str, area: WorkArea, seed: int) -> dict[str, Any]:
    """One scenario of a family on an area, as the YAML mapping."""
    rng = _rng(family, spec_name, seed)
    level_radius = math.sqrt(2 * math.log(100 / 60))  # contour radius at 60 % in sigmas
    doc: dict[str, Any] = {
        "name": f"{spec_name}/{family}/{seed}",
        "seed": int(rng.integers(0, 2**31)),
        "patches": [],
    }
    v = area.vertices_local_m
    start_vertex = int(rng.integers(0, 4))
    doc["start"] = list(
        area.to_geodetic(v[start_vertex] + 0.02 * (v[start_vertex] - v.mean(axis=0)))
    )
    width = min(area.extent_m)
    small = min(1.0, width / 40.0)  # blobs scale down on the thin reach
    if family in ("round", "noise2", "noise5", "drift", "current", "nav", "lag"):
        sigma = float(rng.choice([4.0, 6.0, 9.0])) * small
        p = _inside_point(area, rng, sigma * level_radius * 1.5 + 4)
        doc["patches"] = [_blob(area, p, 100, (sigma, sigma), 0.0)]
        if family == "noise2":
            doc["sensor"] = {"std_perc": 0.02}
        if family == "noise5":
            doc["sensor"] = {"std_perc": 0.05}
        if family == "drift":
            ang = rng.uniform(0, 2 * math.pi)
            speed = rng.uniform(0.005, 0.015)
            doc["drift"] = [round(speed * math.cos(ang), 4), round(speed * math.sin(ang), 4)]
        if family == "current":
            ang = rng.uniform(0, 2 * math.pi)
            speed = rng.uniform(0.05, 0.15)
            doc["current"] = [round(speed * math.cos(ang), 3), round(speed * math.sin(ang), 3)]
        if family == "nav":
            ang = rng.uniform(0, 2 * math.pi)
            bias = rng.uniform(0.5, 2.0)
            doc["nav"] = {
                "bias_m": [round(bias * math.cos(ang), 2), round(bias * math.sin(ang), 2)],
                "noise_std_m": round(float(rng.uniform(0.1, 0.5)), 2),
                "walk_m_per_sqrt_s": round(float(rng.uniform(0.0, 0.02)), 3),
            }
        if family == "lag":
            doc["sensor"] = {"lag_s": round(float(rng.uniform(1.0, 2.0)), 2), "dropout": 0.01}
    elif family == "polygon":
        doc["patches"] = [_polygon(area, rng, small)]
    elif family == "elongated":
        minor = float(rng.uniform(3.0, 4.5)) * small
        p = _inside_point(area, rng, 3 * minor * level_radius * 1.3 + 4)
        doc["patches"] = [_blob(area, p, 100, (3 * minor, minor), float(rng.uniform(0, 180)))]
    elif family == "concave":
        sigma = float(rng.uniform(4.0, 6.0)) * small
        p = _inside_point(area, rng, 2.6 * sigma * level_radius + 4)
        ang = rng.uniform(0, 2 * math.pi)
        q = p + 1.6 * sigma * np.array([math.cos(ang), math.sin(ang)])
        doc["patches"] = [
            _blob(area, p, 100, (sigma, sigma), 0.0),
            _blob(area, q, 90, (sigma, sigma), 0.0),
        ]
    elif family == "border":
        sigma = float(rng.uniform(4.0, 7.0)) * small
        k = int(rng.integers(0, 4))
        a, b = v[k], v[(k + 1) % 4]
        mid = a + rng.uniform(0.3, 0.7) * (b - a)
        inward = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        if area.distance_to_border_m(*(mid + inward)) < 0:
            inward = -inward
        doc["patches"] = [
            _blob(area, mid + inward * 0.5 * sigma * level_radius, 100, (sigma, sigma), 0.0)
        ]
    elif family == "vertex":
        sigma = float(rng.uniform(3.5, 5.0)) * small
        k = int(rng.integers(0, 4))
        towards = v.mean(axis=0) - v[k]
        p = v[k] + towards / np.linalg.norm(towards) * (sigma * level_radius * 1.2 + 3)
        doc["patches"] = [_blob(area, p, 100, (sigma, sigma), 0.0)]
    elif family == "two":
        sigma = float(rng.uniform(3.5, 5.0)) * small
        clear = sigma * level_radius * 1.5 + 3
        p = _inside_point(area, rng, clear)
        for _ in range(200):
            q = _inside_point(area, rng, clear)
            if np.linalg.norm(q - p) > 5 * sigma * level_radius:
                break
        doc["patches"] = [
            _blob(area, p, 100, (sigma, sigma), 0.0),
            _blob(area, q, 100, (sigma, sigma), 0.0),
        ]
    elif family != "none":
        raise ValueError(f"unknown family {family!r} (one of {', '.join(FAMILIES)})")
    return doc


def write_suite(
    folder: Path, families: tuple[str, ...] = FAMILIES, seeds: int = 7, force: bool = False
) -> list[tuple[Path, Path]]:
    """Write the parameter files and scenarios; return the (params, scenario) pairs in the
    order :func:`read_suite` gives them."""
    folder.mkdir(parents=True, exist_ok=True)
    pairs = []
    for spec in AREAS:
        params_path = folder / f"{spec.name}.params.yaml"
        text = params_text(spec)
        if not params_path.exists() or params_path.read_text() != text:
            write_atomic(params_path, text, force=True)
        from zenomission.params import load_params

        params = load_params(params_path).params
        if params is None:
            raise ValueError(f"{params_path}: generated parameters are not usable")
        for family in families:
            for seed in range(seeds):
                path = folder / spec.name / f"{family}_{seed}.yaml"
                path.parent.mkdir(exist_ok=True)
                text = yaml.safe_dump(
                    scenario(family, spec.name, params.area, seed), sort_keys=False
                )
                if not path.exists() or path.read_text() != text:
                    write_atomic(path, text, force=True)
                pairs.append((params_path, path))
    return sorted(pairs, key=_suite_order)


def read_suite(folder: Path) -> list[tuple[Path, Path]]:
    """The (params, scenario) pairs of a suite folder written by :func:`write_suite`, in
    the order it wrote them (so a bench of the folder lists its missions as the bench that
    generated it did)."""
    pairs = []
    for params_path in folder.glob("*.params.yaml"):
        area = params_path.name.removesuffix(".params.yaml")
        for scen in (folder / area).glob("*.yaml"):
            pairs.append((params_path, scen))
    return sorted(pairs, key=_suite_order)


def _suite_order(pair: tuple[Path, Path]) -> tuple[int, str, int, str, int, str]:
    """Areas in :data:`AREAS` order, then families in :data:`ALL_FAMILIES` order, then
    seeds by number; names not of ours after those, alphabetically."""
    params_path, scen = pair
    area = params_path.name.removesuffix(".params.yaml")
    areas = [spec.name for spec in AREAS]
    family, _, seed = scen.stem.rpartition("_")
    return (
        areas.index(area) if area in areas else len(areas),
        area,
        ALL_FAMILIES.index(family) if family in ALL_FAMILIES else len(ALL_FAMILIES),
        scen.stem if family not in ALL_FAMILIES else family,
        int(seed) if seed.isdigit() else -1,
        scen.name,
    )
