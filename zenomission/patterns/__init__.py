"""Mission patterns: exploration (``clessidra-rombo``, ``transects``) and the offline backup.

Exploration patterns register in :data:`EXPLORATION` under their CLI name; each takes the
parameters, the launch point and its own options and returns a :class:`Mission`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from zenomission.area import LatLon
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns import clessidra, transects

PatternFn = Callable[..., Mission]

#: CLI name -> pattern function ``f(params, start_ll_deg, **options) -> Mission``.
EXPLORATION: dict[str, PatternFn] = {
    "clessidra-rombo": clessidra.clessidra_rombo,
    "transects": transects.transects,
}


def plan_exploration(name: str, params: Params, start_ll_deg: LatLon, **options: Any) -> Mission:
    """Build the exploration pattern ``name`` from the launch point (lat, lon deg)."""
    return EXPLORATION[name](params, start_ll_deg, **options)
