"""The report's exploration pattern "clessidra-rombo" (hourglass, then rhombus; Algorithm 1)."""

from __future__ import annotations

import numpy as np

from zenomission.area import LatLon
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns.common import build_mission

#: Listing 2.7: the sequence for each nearest vertex. Vk are vertices, Mij midpoints.
SEQUENCES: dict[int, tuple[str, ...]] = {
    0: ("V0", "V2", "V3", "V1", "M01", "M12", "M23", "M30", "V0"),
    1: ("V1", "V3", "V2", "V0", "M01", "M12", "M23", "M30", "V0"),
    2: ("V2", "V0", "V1", "V3", "M23", "M30", "M01", "M12", "V0"),
    3: ("V3", "V1", "V0", "V2", "M23", "M30", "M01", "M12", "V0"),
}


def nearest_vertex(params: Params, start_ll_deg: LatLon) -> int:
    """Index (canonical) of the vertex nearest the launch point (lat, lon deg), in Local metres."""
    area = params.area
    p = area.to_local(start_ll_deg)
    d = np.hypot(*(area.vertices_local_m - p).T)
    return int(np.argmin(d))


def inset_vertices(params: Params, inset_m: float) -> np.ndarray:
    """(4, 2) Local vertices (m) of the area shrunk by ``inset_m``, in canonical order."""
    area = params.area
    if inset_m <= 0:
        return area.vertices_local_m
    inner = area.inner(inset_m)
    corners = (
        np.asarray(inner.exterior.coords[:-1]) if not inner.is_empty else area.vertices_local_m
    )
    return np.array(
        [corners[int(np.argmin(np.hypot(*(corners - v).T)))] for v in area.vertices_local_m]
    )


def clessidra_rombo(params: Params, start_ll_deg: LatLon, inset_m: float = 0.0) -> Mission:
    """The seed's exploration: 9 waypoints from the vertex nearest ``start_ll_deg`` to WP0.

    Midpoints are taken in Local metres (as the report did), vertices are the file's
    own coordinates (exactly on the border, as the report flew them). With ``inset_m``
    (m) the same sequence is built on the area shrunk by that much, so that the vehicle
    never rides the border (the online planner uses ``border_clearance``).
    """
    area = params.area
    k = nearest_vertex(params, start_ll_deg)
    verts = inset_vertices(params, inset_m)
    points = []
    for name in SEQUENCES[k]:
        if name.startswith("V"):
            points.append(verts[int(name[1])])
        else:
            i, j = int(name[1]), int(name[2])
            points.append(0.5 * (verts[i] + verts[j]))
    exact = {f"V{i}": v for i, v in enumerate(area.vertices_ll_deg)} if inset_m <= 0 else {}
    return build_mission(
        "clessidra-rombo", params, start_ll_deg, points, SEQUENCES[k], exact_ll_deg=exact
    )
