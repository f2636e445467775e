"""Reading plan files (ours and other tools'): one parser per format, strict and safe.

Every parser takes the text and the file name and returns a :class:`Mission` plus the
warnings about what the format could not carry; a malformed or hostile file raises
:class:`InputError` naming the file (and the line where known), never anything else.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from zenomission.area import LatLon
from zenomission.errors import InputError
from zenomission.fileio import read_text
from zenomission.mission import Mission, Waypoint

Parsed = tuple[Mission, list[str]]
NAV_WAYPOINT = 16
CHANGE_SPEED = 178
HOME_FRAME_GLOBAL = 0


def _ll(file: str, where: str, lat: Any, lon: Any) -> LatLon:
    try:
        la, lo = float(lat), float(lon)
    except (TypeError, ValueError):
        raise InputError(f"{file}: {where}: latitude/longitude are not numbers") from None
    if not (math.isfinite(la) and math.isfinite(lo) and -90 <= la <= 90 and -180 <= lo <= 180):
        raise InputError(f"{file}: {where}: ({la}, {lo}) is not a valid lat, lon")
    return la, lo


def _mission(
    pattern: str,
    wps: list[Waypoint],
    home: LatLon | None,
    recovery: LatLon | None,
    fence: tuple[LatLon, ...],
    file: str,
) -> Mission:
    if not wps:
        raise InputError(f"{file}: holds no waypoint")
    return Mission(pattern, tuple(wps), home or wps[0].ll, recovery or wps[-1].ll, fence)


def parse_wpl(text: str, file: str) -> Parsed:
    """QGC WPL 110: item 0 home, NAV_WAYPOINT items, DO_CHANGE_SPEED for the speed."""
    lines = text.replace("\r\n", "\n").split("\n")
    if not lines or lines[0].strip() != "QGC WPL 110":
        raise InputError(f"{file}:1: not a QGC WPL 110 file (first line must be 'QGC WPL 110')")
    warnings: list[str] = []
    home: LatLon | None = None
    speed = 0.5
    wps: list[Waypoint] = []
    skipped: dict[int, int] = {}
    for n, raw in enumerate(lines[1:], start=2):
        if not raw.strip():
            continue
        fields = raw.strip().split("\t") if "\t" in raw else raw.split()
        if len(fields) != 12:
            raise InputError(f"{file}:{n}: {len(fields)} fields (QGC WPL 110 has 12 per line)")
        try:
            index, _cur, frame, cmd = (int(float(x)) for x in fields[:4])
            _p1, p2, _p3, _p4, lat, lon, alt = (float(x) for x in fields[4:11])
        except ValueError:
            raise InputError(f"{file}:{n}: a field is not a number") from None
        if index == 0 and not wps and home is None:
            home = _ll(file, f"line {n}", lat, lon)
            continue
        if cmd == CHANGE_SPEED:
            if p2 > 0:
                speed = p2
            continue
        if cmd != NAV_WAYPOINT:
            skipped[cmd] = skipped.get(cmd, 0) + 1
            continue
        la, lo = _ll(file, f"line {n}", lat, lon)
        depth = -alt if frame in (3, 6) and alt < 0 else 0.0
        if frame not in (3, 6) and alt != 0:
            warnings.append(
                f"{file}:{n}: frame {frame} altitude {alt:g} m read as the surface (depth 0)"
            )
        wps.append(Waypoint(la, lo, depth, speed, "depth", 0.0, f"W{len(wps) + 1:02d}"))
    for cmd, count in sorted(skipped.items()):
        warnings.append(
            f"{file}: {count} item(s) with MAV_CMD {cmd} not carried over (only waypoints and speed are)"
        )
    warnings.append(f"{file}: a .waypoints file carries no geofence and no rally point")
    return _mission("waypoints", wps, home, None, (), file), warnings


def parse_plan(text: str, file: str) -> Parsed:
    """QGroundControl .plan: SimpleItems (waypoints, speed), the fence polygon, the rally point."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(f"{file}: not a QGroundControl plan (fileType must be 'Plan')")
    mission = doc.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise InputError(f"{file}: mission.items is missing")
    warnings: list[str] = []
    speed = float(mission.get("cruiseSpeed") or 0.5)
    home_raw = mission.get("plannedHomePosition")
    home = (
        _ll(file, "plannedHomePosition", home_raw[0], home_raw[1])
        if isinstance(home_raw, list) and len(home_raw) >= 2
        else None
    )
    wps: list[Waypoint] = []
    for k, item in enumerate(mission["items"]):
        if not isinstance(item, dict):
            raise InputError(f"{file}: mission item {k} is not an object")
        if item.get("type") != "SimpleItem":
            raise InputError(
                f"{file}: mission item {k} is a {item.get('complexItemType') or item.get('type')} "
                "(a survey or other complex item): expand it to waypoints in QGroundControl first"
            )
        params = item.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise InputError(f"{file}: mission item {k}: params must be a list of 7")
        cmd = item.get("command")
        if cmd == CHANGE_SPEED and isinstance(params[1], int | float) and params[1] > 0:
            speed = float(params[1])
        elif cmd == NAV_WAYPOINT:
            la, lo = _ll(file, f"mission item {k}", params[4], params[5])
            alt = params[6] if isinstance(params[6], int | float) else 0.0
            wps.append(
                Waypoint(
                    la, lo, -alt if alt < 0 else 0.0, speed, "depth", 0.0, f"W{len(wps) + 1:02d}"
                )
            )
        else:
            warnings.append(f"{file}: mission item {k} (MAV_CMD {cmd}) not carried over")
    fence: tuple[LatLon, ...] = ()
    polygons = (doc.get("geoFence") or {}).get("polygons") or []
    if polygons:
        poly = polygons[0].get("polygon") if isinstance(polygons[0], dict) else None
        if isinstance(poly, list):
            fence = tuple(
                _ll(file, "geoFence polygon", p[0], p[1])
                for p in poly
                if isinstance(p, list) and len(p) >= 2
            )
        if len(polygons) > 1:
            warnings.append(f"{file}: {len(polygons) - 1} more fence polygon(s) not carried over")
    rally = (doc.get("rallyPoints") or {}).get("points") or []
    recovery = (
        _ll(file, "rallyPoints", rally[0][0], rally[0][1])
        if rally and isinstance(rally[0], list)
        else None
    )
    return _mission("plan", wps, home, recovery, fence, file), warnings


def parse_waypointlist(text: str, file: str) -> Parsed:
    """The vehicle's WaypointList YAML (safe loader)."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise InputError(
            f"{file}:{mark.line + 1 if mark else 0}: not valid YAML ({getattr(exc, 'problem', exc)})"
        ) from None
    items = doc.get("waypoint_list") if isinstance(doc, dict) else None
    if not isinstance(items, list):
        raise InputError(f"{file}: waypoint_list: missing (a WaypointList YAML)")
    wps = []
    for k, it in enumerate(items):
        pos = it.get("position") if isinstance(it, dict) else None
        if not isinstance(pos, dict):
            raise InputError(f"{file}: waypoint_list[{k}].position: missing")
        la, lo = _ll(file, f"waypoint_list[{k}]", pos.get("latitude"), pos.get("longitude"))
        try:
            depth = float(pos.get("depth", 0.0))
            speed = float(it.get("speed", 0.5))
            altitude = float(it.get("altitude", 0.0))
        except (TypeError, ValueError):
            raise InputError(
                f"{file}: waypoint_list[{k}]: depth, speed and altitude must be numbers"
            ) from None
        wps.append(
            Waypoint(
                la,
                lo,
                depth,
                speed,
                str(it.get("control_mode", "depth")),
                altitude,
                f"W{k + 1:02d}",
            )
        )
    return _mission("yaml", wps, None, None, (), file), [
        f"{file}: a WaypointList carries no home, geofence or recovery point"
    ]


def parse_geojson(text: str, file: str) -> Parsed:
    """GeoJSON ([lon, lat]): our FeatureCollection, or any with a LineString or Points."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    feats = (
        doc.get("features")
        if isinstance(doc, dict) and doc.get("type") == "FeatureCollection"
        else [doc]
    )
    if not isinstance(feats, list):
        raise InputError(f"{file}: features is not a list")
    points: list[tuple[int, Waypoint]] = []
    line: list[LatLon] = []
    fence: tuple[LatLon, ...] = ()
    home = recovery = None
    for k, f in enumerate(feats):
        if not isinstance(f, dict):
            continue
        geom = f.get("geometry") if f.get("type") == "Feature" else f
        props = f.get("properties") or {} if f.get("type") == "Feature" else {}
        if not isinstance(geom, dict) or not isinstance(props, dict):
            continue
        kind = geom.get("type")
        coords: Any = geom.get("coordinates")
        role = props.get("role")
        try:
            if kind == "Point":
                ll = _ll(file, f"feature {k}", coords[1], coords[0])
                if role == "launch":
                    home = ll
                elif role == "recovery":
                    recovery = ll
                else:
                    idx = int(props.get("index", len(points)))
                    w = Waypoint(
                        ll[0],
                        ll[1],
                        float(props.get("depth", 0.0)),
                        float(props.get("speed", 0.5)),
                        "depth",
                        0.0,
                        str(props.get("name", f"W{idx + 1:02d}")),
                    )
                    points.append((idx, w))
            elif kind == "LineString" and not line:
                line = [_ll(file, f"feature {k}", c[1], c[0]) for c in coords]
            elif kind == "Polygon" and not fence:
                ring = [_ll(file, f"feature {k}", c[1], c[0]) for c in coords[0]]
                fence = tuple(ring[:-1] if len(ring) > 1 and ring[0] == ring[-1] else ring)
        except (TypeError, IndexError, ValueError):
            raise InputError(
                f"{file}: feature {k}: coordinates are not [lon, lat] numbers"
            ) from None
    wps = [w for _, w in sorted(points, key=lambda p: p[0])]
    if not wps and line:
        wps = [
            Waypoint(la, lo, 0.0, 0.5, "depth", 0.0, f"W{i + 1:02d}")
            for i, (la, lo) in enumerate(line)
        ]
    return _mission("geojson", wps, home, recovery, fence, file), []


def geojson_polygon(text: str, file: str, what: str = "polygon") -> list[LatLon]:
    """The exterior ring (lat, lon deg) of the one Polygon of a GeoJSON geometry, Feature or
    FeatureCollection (GeoJSON coordinates are [lon, lat]); InputError otherwise."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    found: list[Any] = []

    def walk(obj: object) -> None:
        if isinstance(obj, dict):
            if obj.get("type") == "Polygon":
                found.append(obj.get("coordinates"))
            elif obj.get("type") == "Feature":
                walk(obj.get("geometry"))
            elif obj.get("type") == "FeatureCollection":
                for f in obj.get("features") or []:
                    walk(f)

    walk(doc)
    if len(found) != 1:
        raise InputError(f"{file}: holds {len(found)} Polygon(s); expected exactly one {what}")
    try:
        ring = [(float(p[1]), float(p[0])) for p in found[0][0]]
    except (TypeError, ValueError, IndexError):
        raise InputError(
            f"{file}: the polygon's coordinates are not [[lon, lat], ...] numbers"
        ) from None
    for lat, lon in ring:
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(
                f"{file}: ({lat}, {lon}) is not a valid lat, lon (GeoJSON is [lon, lat])"
            )
    return ring


@dataclass(frozen=True)
class PatchFeature:
    """A patch of a patches file (``--patches``): its exterior ring (lat, lon deg; the
    largest part of a MultiPolygon) and its properties."""

    ring_ll_deg: list[LatLon]
    properties: dict[str, Any]


def _outer_ring(geometry: Any, file: str, k: int) -> list[LatLon]:
    kind = geometry.get("type") if isinstance(geometry, dict) else None
    coords: Any = geometry.get("coordinates") if isinstance(geometry, dict) else None
    try:
        if kind == "Polygon":
            rings = [coords[0]]
        elif kind == "MultiPolygon":
            rings = [poly[0] for poly in coords]
        else:
            raise InputError(f"{file}: patch feature {k} is a {kind}, not a Polygon")
        ring = max(
            ([(float(p[1]), float(p[0])) for p in r] for r in rings),
            key=lambda r: abs(_shoelace(r)),
        )
    except (TypeError, ValueError, IndexError, KeyError):
        raise InputError(
            f"{file}: patch feature {k}: coordinates are not [[lon, lat], ...] numbers"
        ) from None
    for lat, lon in ring:
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(
                f"{file}: patch feature {k}: ({lat}, {lon}) is not a valid lat, lon "
                "(GeoJSON is [lon, lat])"
            )
    return ring


def _shoelace(ring: list[LatLon]) -> float:
    return 0.5 * sum(
        a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:] + ring[:1], strict=True)
    )


def read_patches(text: str, file: str) -> list[PatchFeature]:
    """The ``role: patch`` features of a patches file, in order (empty if it has none)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    features = doc.get("features") if isinstance(doc, dict) else None
    out = []
    for k, f in enumerate(features if isinstance(features, list) else []):
        props = f.get("properties") if isinstance(f, dict) else None
        if isinstance(props, dict) and props.get("role") == "patch":
            out.append(PatchFeature(_outer_ring(f.get("geometry"), file, k), dict(props)))
    return out


PARSERS: dict[str, Callable[[str, str], Parsed]] = {
    "waypoints": parse_wpl,
    "plan": parse_plan,
    "yaml": parse_waypointlist,
    "geojson": parse_geojson,
}


def read_plan(path: str | Path, fmt: str | None = None) -> Parsed:
    """Read any plan file zenomission reads; the format from ``fmt`` or the extension."""
    from zenomission.export import format_for

    exporter = format_for(path, fmt)
    return PARSERS[exporter.name](read_text(path), str(path))
