"""A safety guard between the planner and any commander: no waypoint outside the work area.

Whatever asked for a list (a tracker, the faithful ``seed`` one included, the return,
a replayed mission), every waypoint goes through :class:`Guard` on its way to the
vehicle. One outside the work area (by more than ``TOLERANCE_M``) is moved to the
nearest point ``INSIDE_M`` inside the border, and the guard logs it once per list:
``guard: waypoint outside the area, clamped (...)``. Depth, speed and mode are kept.
The guard sits in the command path, not in a tracker, so that no tracker can bypass it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from shapely.geometry import Point

from zenomission.area import WorkArea
from zenomission.mission import Waypoint
from zenomission.planning.command import Commander, CommandStats
from zenomission.route import into

#: A waypoint this far (m) outside the border or less counts as on it (rounding).
TOLERANCE_M = 0.01
#: A clamped waypoint goes this far (m) inside the border, not onto it.
INSIDE_M = 0.1


def clamp_into_area(
    waypoints: Sequence[Waypoint], area: WorkArea
) -> tuple[tuple[Waypoint, ...], list[tuple[int, float]]]:
    """``waypoints`` with every one outside ``area`` moved ``INSIDE_M`` (m) inside its
    border, and the (index, metres outside) of those moved."""
    inside = area.inner(INSIDE_M)
    out: list[Waypoint] = []
    moved: list[tuple[int, float]] = []
    for i, wp in enumerate(waypoints):
        p = area.to_local(wp.ll)
        outside_m = float(area.polygon.distance(Point(p)))
        if outside_m <= TOLERANCE_M:
            out.append(wp)
            continue
        lat, lon = area.to_geodetic(into(inside, p))
        out.append(replace(wp, lat_deg=lat, lon_deg=lon))
        moved.append((i, outside_m))
    return tuple(out), moved


class Guard:
    """A :class:`~zenomission.planning.command.Commander` that clamps every list into the
    work area before the commander it wraps sends it; everything else is the wrapped one's."""

    def __init__(self, inner: Commander, area: WorkArea, log: Callable[[str], None]) -> None:
        self.inner = inner
        self.area = area
        self.log = log
        #: Waypoints clamped so far.
        self.clamped = 0

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Clamp ``waypoints`` into the area, log any clamped, and pass them on."""
        safe, moved = clamp_into_area(waypoints, self.area)
        if moved:
            self.clamped += len(moved)
            worst = max(m for _, m in moved)
            self.log(
                f"guard: waypoint outside the area, clamped ({len(moved)} of {len(safe)}, "
                f"up to {worst:.2f} m outside)"
            )
        self.inner.replace(safe, steer)

    # --- the rest of the Commander interface is the wrapped commander's -------------------
    @property
    def stats(self) -> CommandStats:
        """The wrapped commander's command statistics."""
        return self.inner.stats

    @property
    def failure(self) -> str | None:
        """Why the wrapped commander gave up (None while it works)."""
        return self.inner.failure

    @property
    def busy(self) -> bool:
        """True while a new list is on its way to the vehicle."""
        return self.inner.busy

    @property
    def completed(self) -> bool:
        """True when the vehicle has flown the current list to its end."""
        return self.inner.completed

    def state_name(self) -> str:
        """The vehicle's state for the log."""
        return self.inner.state_name()

    def step(self, t_s: float) -> None:
        """Send what is due at vehicle time ``t_s`` (s)."""
        self.inner.step(t_s)

    def replace_cost_s(self) -> float:
        """Vehicle seconds (s) a replacement is expected to take, measured."""
        return self.inner.replace_cost_s()

    def lead_m(self, speed_mps: float) -> float:
        """How far ahead (m) a steered stretch must reach."""
        return self.inner.lead_m(speed_mps)

    def notice_s(self) -> float:
        """Vehicle seconds (s) ahead of a stretch's end to ask for its replacement."""
        return self.inner.notice_s()

    def __getattr__(self, name: str) -> Any:
        # What only one kind of commander has (the sequencer's ``stalled``, ...).
        return getattr(self.inner, name)
