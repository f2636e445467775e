"""``zenomission init``: a new parameter file from a work-area polygon drawn elsewhere."""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import click
import defusedxml.ElementTree as SafeET
import numpy as np
from defusedxml import DefusedXmlException

from zenomission.area import LatLon, WorkArea, _ned_at, canonical_order, turn_sines
from zenomission.bundled import template_path
from zenomission.cli.console import console
from zenomission.cli.options import force_option
from zenomission.errors import InputError
from zenomission.export.readers import geojson_polygon
from zenomission.fileio import read_text, write_atomic
from zenomission.params import format_vertices, load_params


def polygon_from_geojson(text: str, file: str) -> list[LatLon]:
    """The one Polygon of a GeoJSON geometry, Feature or FeatureCollection, as (lat, lon)."""
    return geojson_polygon(text, file, "work area")


def polygon_from_kml(text: str, file: str) -> list[LatLon]:
    """The outer boundary of the one Placemark Polygon of a KML file (external entities refused)."""
    try:
        root = SafeET.fromstring(text.encode("utf-8"))
    except (SafeET.ParseError, DefusedXmlException, ValueError) as exc:
        raise InputError(f"{file}: not a usable KML file ({exc})") from None
    rings = [el for el in root.iter() if el.tag.endswith("outerBoundaryIs")]
    if len(rings) != 1:
        raise InputError(
            f"{file}: holds {len(rings)} polygon(s); expected exactly one Placemark Polygon"
        )
    coords = [el for el in rings[0].iter() if el.tag.endswith("coordinates")]
    if not coords or not (coords[0].text or "").strip():
        raise InputError(f"{file}: the polygon has no coordinates")
    out = []
    for tup in re.split(r"\s+", (coords[0].text or "").strip()):
        parts = tup.split(",")
        try:
            out.append((float(parts[1]), float(parts[0])))
        except (IndexError, ValueError):
            raise InputError(f"{file}: coordinate {tup!r} is not lon,lat[,alt]") from None
    return out


def polygon_from_plan(text: str, file: str) -> list[LatLon]:
    """The inclusion geofence polygon of a QGroundControl .plan."""
    try:
        doc = json.loads(text)
        polys = doc["geoFence"]["polygons"]
        poly = next(p for p in polys if p.get("inclusion", True))
        return [(float(p[0]), float(p[1])) for p in poly["polygon"]]
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    except (KeyError, TypeError, StopIteration, ValueError, IndexError, AttributeError):
        raise InputError(f"{file}: no inclusion geofence polygon (geoFence.polygons)") from None


READERS = {
    ".geojson": polygon_from_geojson,
    ".json": polygon_from_geojson,
    ".kml": polygon_from_kml,
    ".plan": polygon_from_plan,
}


def check_quadrilateral(points: list[LatLon], file: str) -> tuple[LatLon, ...]:
    """The four vertices, or InputError with how many there are and a suggestion."""
    pts = list(points)
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    for lat, lon in pts:
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(f"{file}: ({lat}, {lon}) is not a valid lat, lon")
    if len(pts) < 3:
        raise InputError(f"{file}: the polygon has {len(pts)} vertices; a work area needs four")
    order = canonical_order(tuple(pts))
    ne = _ned_at(tuple(pts[i] for i in order), pts[order[0]])
    convex = bool(np.all(turn_sines(ne) > 1e-3))
    if len(pts) == 4 and convex:
        return tuple(pts)
    if not convex:
        raise InputError(
            f"{file}: the polygon has {len(pts)} vertices and is not convex; the clessidra-rombo needs a convex quadrilateral"
        )
    if len(pts) < 4:
        raise InputError(
            f"{file}: the polygon has {len(pts)} vertices; the clessidra-rombo needs four"
        )
    best, best_area = None, -1.0
    canon = [pts[i] for i in order]
    for combo in itertools.combinations(range(len(canon)), 4):
        quad = tuple(canon[k] for k in combo)
        area = WorkArea.from_vertices(quad).area_m2
        if area > best_area:
            best, best_area = quad, area
    assert best is not None
    suggestion = format_vertices(WorkArea.from_vertices(best).vertices_ll_deg).replace("\n", "; ")
    raise InputError(
        f"{file}: the polygon has {len(pts)} vertices (convex); the clessidra-rombo needs exactly four. "
        f"The largest four-vertex simplification ({best_area:.0f} m2) would be: {suggestion} "
        "(not applied: edit the polygon, or paste these into a parameter file)"
    )


@click.command("init")
@click.option(
    "--from",
    "source",
    type=click.Path(dir_okay=False),
    required=True,
    help="Work-area polygon: .geojson, .kml or .plan (its geofence).",
)
@click.option(
    "-o",
    "--output",
    "output",
    type=click.Path(dir_okay=False),
    required=True,
    help="The new parameter file.",
)
@force_option
def command(source: str, output: str, force: bool) -> None:
    """Write a new parameter file (every key, with the template's comments) for a work area
    drawn in QGIS, Google Earth or QGroundControl; vertices in canonical order.

    \b
    Example:
      zenomission init --from my_lake.geojson -o my_lake.yaml
    """
    suffix = Path(source).suffix.lower()
    if suffix not in READERS:
        raise InputError(
            f"{source}: cannot read a polygon from {suffix or 'a file without extension'} (use .geojson, .kml or .plan)"
        )
    vertices = check_quadrilateral(READERS[suffix](read_text(source), source), source)
    area = WorkArea.from_vertices(vertices)
    lines = []
    for line in template_path("params_template.yaml").read_text().splitlines():
        if re.match(r"WP[0-3]\s*:", line):
            if line.startswith("WP0"):
                lines += format_vertices(area.vertices_ll_deg).splitlines()
            continue
        if line.startswith("recovery:"):
            lat, lon = area.vertices_ll_deg[0]
            line = f"recovery: [{lat!r}, {lon!r}]   # where the vehicle comes home; default WP0"
        lines.append(line)
    text = "\n".join(lines) + "\n"
    write_atomic(output, text, force=force)
    result = load_params(output)
    if result.errors():
        raise InputError(
            f"{output}: written, but not valid: " + "; ".join(p.format() for p in result.errors())
        )
    console.print(
        f"wrote {output} (vertices in canonical order); check it with: zenomission validate {output}"
    )
