"""``--tracker backup``: at detection, estimate the patch from the map and fly the offline
backup rectangle round it (the baseline a team falls back to), then come home safely.

The estimate is deliberately crude, as a team would make it in the field: a circle at
the value-weighted centre of the cells that read at least sogliaAvvicinamento, with the
radius of their extent and at least ``min_radius_factor`` x r (a patch is seen only in
part when it is first detected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from mypy_extensions import mypyc_attr
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from zenomission.errors import PlanningError
from zenomission.patterns.backup import backup
from zenomission.planning.planner import Finished, Fly, Lost, Planner, Step


# A tracker is what a user extends: subclasses written in plain Python (see setup.py).
@mypyc_attr(allow_interpreted_subclasses=True)
@dataclass
class BackupTracker:
    """Fly the backup rectangle round the patch estimated at detection."""

    name: str = "backup"
    return_mode: str = "safe"
    resume_after: bool = False
    sweep_unvisited: bool = False
    exploration: str = "clessidra-rombo"
    exploration_inset_m: float = 1.0
    look_beside: bool = False
    margin_m: float = 2.0
    min_radius_factor: float = 3.0
    estimate: BaseGeometry | None = None

    def estimate_patch(self, planner: Planner) -> Polygon:
        """A circle (Local m) round the map's cells at or above sogliaAvvicinamento."""
        virtual = planner.maps.virtual
        level = 100.0 * planner.params.soglia_avvicinamento
        cells = np.argwhere(virtual >= level)
        ca, cb = planner.maps.cell_a, planner.maps.cell_b
        if len(cells) == 0:
            centre = np.array(planner.pos_local)
            extent = 0.0
        else:
            pts = (cells + 0.5) * np.array([ca, cb])
            w = virtual[cells[:, 0], cells[:, 1]]
            centre = (pts * w[:, None]).sum(axis=0) / w.sum()
            extent = float(np.hypot(*(pts - centre).T).max())
        radius = max(extent, self.min_radius_factor * planner.params.radius_m)
        return Point(centre).buffer(radius, quad_segs=32)

    def detect(self, planner: Planner) -> Fly | None:
        """At sogliaAvvicinamento (1 s mean of the readings), build and fly the rectangle."""
        recent = [r[1] for r in planner.recent_since(planner.t_s - 1.0)]
        if not recent or sum(recent) / len(recent) < 100.0 * planner.params.soglia_avvicinamento:
            return None
        patch = self.estimate_patch(planner)
        self.estimate = patch
        start = planner.area.to_geodetic(planner.pos_local)
        try:
            mission = backup(planner.params, start, patch, self.margin_m)
        except PlanningError as exc:
            planner.event(f"backup rectangle cannot be flown: {exc}")
            return None
        for w in mission.warnings:
            planner.event(w)
        loop = [
            planner.area.to_local(w.ll) for w in mission.waypoints if w.name.startswith(("A", "B"))
        ]
        planner.outcome.circumnavigation_start_t_s = planner.t_s
        return Fly(
            tuple((float(p[0]), float(p[1])) for p in loop),
            "circumnavigate",
            f"backup rectangle, patch radius {math.sqrt(patch.area / math.pi):.1f} m",
        )

    def patch_estimate(self, planner: Planner) -> BaseGeometry:
        """The circle estimated at detection."""
        return self.estimate if self.estimate is not None else Polygon()

    def update(self, planner: Planner) -> Step | None:
        """The rectangle is flown as uploaded."""
        return None

    def next(self, planner: Planner) -> Step:
        """The rectangle is done."""
        if self.estimate is None:
            return Lost("no patch estimate")
        return Finished(True, "backup rectangle flown")
