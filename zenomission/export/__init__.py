"""Plan exporters, one module per format, behind a small registry.

``FORMATS`` maps a format name to its :class:`Exporter`; the CLI's ``--format`` choices
and the extension lookup both come from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from zenomission.errors import InputError
from zenomission.mission import Mission


@dataclass(frozen=True)
class Exporter:
    """A format: its name, file extensions (first is the default) and writer."""

    name: str
    extensions: tuple[str, ...]
    render: Callable[[Mission], str]
    description: str


def _registry() -> dict[str, Exporter]:
    from zenomission.export import geojson, qgc_plan, waypointlist, wpl

    return {
        e.name: e
        for e in (
            Exporter(
                "yaml",
                (".yaml", ".yml"),
                waypointlist.render,
                "WaypointList YAML (rostopic pub -f)",
            ),
            Exporter("waypoints", (".waypoints", ".txt"), wpl.render, "QGC WPL 110 mission"),
            Exporter(
                "plan", (".plan",), qgc_plan.render, "QGroundControl .plan (mission, fence, rally)"
            ),
            Exporter(
                "geojson",
                (".geojson", ".json"),
                geojson.render,
                "GeoJSON FeatureCollection (RFC 7946)",
            ),
        )
    }


FORMATS: dict[str, Exporter] = _registry()


def format_for(path: str | Path, name: str | None = None) -> Exporter:
    """The exporter named ``name``, or the one whose extension ``path`` has."""
    if name:
        return FORMATS[name]
    suffix = Path(path).suffix.lower()
    for exporter in FORMATS.values():
        if suffix in exporter.extensions:
            return exporter
    choices = ", ".join(e for x in FORMATS.values() for e in x.extensions[:1])
    raise InputError(
        f"{path}: cannot tell the format from the extension {suffix or '(none)'!r} (use one of {choices}, or --format)"
    )
