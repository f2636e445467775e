"""Figures shown by ``validate`` and ``plan``: plain dicts, the CLI formats them."""

from __future__ import annotations

import math
from typing import Any

from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns.common import mission_local_path


def area_figures(params: Params) -> dict[str, Any]:
    """Work-area figures: area (m2), perimeter (m), sides (m), grid (rows, columns), cell (m)."""
    area = params.area
    rows, cols = area.grid_shape
    return {
        "area_m2": round(area.area_m2, 1),
        "perimeter_m": round(area.perimeter_m, 1),
        "sides_m": {
            f"WP{i}-WP{(i + 1) % 4}": round(d, 2) for i, d in enumerate(area.side_lengths_m)
        },
        "grid_rows": rows,
        "grid_columns": cols,
        "cell_m": list(params.cell_m),
        "rectangle_m": [round(area.extent_m[0], 2), round(area.extent_m[1], 2)],
        "rectangle_heading_deg": round(math.degrees(area.frame.alpha_rad), 3),
    }


def mission_figures(mission: Mission, params: Params) -> dict[str, Any]:
    """Mission figures: waypoints, length (m), duration (s) at the waypoints' speed, longest
    leg (m) and coverage (fraction of the area within ``r`` of the path)."""
    legs = mission.leg_lengths_m()
    return {
        "pattern": mission.pattern,
        "waypoints": len(mission.waypoints),
        "length_m": round(mission.length_m(), 1),
        "duration_s": round(mission.duration_s(), 1),
        "speed_mps": mission.speed_mps,
        "longest_leg_m": round(max(legs), 1) if legs else 0.0,
        "coverage": round(
            params.area.path_coverage(mission_local_path(mission, params), params.radius_m), 4
        ),
    }
