"""The navigation offset seen at launch, and the planner's positions corrected by it.

A vehicle put in the water at the launch point (``launch`` in the parameter file, surveyed;
default the recovery point) reports, standing there, where its navigation believes it is.
The difference from the launch point is the navigation's offset (a GPS bias; the lake
trial's was 2 m). With ``nav_uncertainty_m`` > 0 the planner measures it over LAUNCH_FIXES
fixes before it sends anything, and from then on takes it off every position it is
told (:meth:`LaunchOffset.correct`) and adds it back to every waypoint it sends
(:class:`Shifted`): it plans where the vehicle is, and the vehicle, which flies by its own
navigation, flies there. A return to the launch fix makes this correction for the way
home (ArduPilot's RTL goes to where the vehicle was armed); here it holds for the whole
mission. A constant offset cancels; what the navigation drifts after the launch does not.

An offset larger than ``nav_uncertainty_m`` is not a launch at the launch point: nothing
is measured (logged). ``correct_launch_offset: false`` turns the measurement off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Final

import numpy as np

from zenomission.geo import FastFrame
from zenomission.mission import Waypoint
from zenomission.planning.command import Commander, Wrapped

#: Fixes, the vehicle standing at the launch, the offset is measured over (5 s at 10 Hz;
#: counted, not timed: Zeno's stub holds its clock at 0 until the first command).
LAUNCH_FIXES: Final = 50
#: An offset up to this multiple of ``nav_uncertainty_m``, plus this (m), is a launch at
#: the launch point (an uncertainty told as the bias itself, rounded, must pass).
WITHIN_SLACK: Final = 1.1
WITHIN_SLACK_M: Final = 0.1


def at_launch(away_m: float, nav_uncertainty_m: float) -> bool:
    """Whether fixes ``away_m`` (m) from the launch point are a vehicle at it whose
    navigation is wrong by up to ``nav_uncertainty_m`` (m; WITHIN_SLACK, WITHIN_SLACK_M)."""
    return away_m <= WITHIN_SLACK * nav_uncertainty_m + WITHIN_SLACK_M


class LaunchOffset:
    """The offset (NED m) of the fixes a vehicle let go at the launch reports, from the
    launch point (NED m): over LAUNCH_FIXES fixes, a straight line fitted to the fixes (the water
    may carry an idle vehicle), taken where it was let go. Zero until measured, and for good
    when it comes out further than ``within_m`` (m; 0: nothing is measured) allows."""

    def __init__(self, launch_ned_m: tuple[float, float], within_m: float) -> None:
        self.launch_ned_m = launch_ned_m
        self.within_m = within_m
        #: The offset (north, east m) taken off every position once measured.
        self.ne_m = (0.0, 0.0)
        #: True while fixes are being collected; False once measured or not measured.
        self.measuring = within_m > 0
        self._fixes: list[tuple[float, float, float]] = []

    @property
    def m(self) -> float:
        """The offset's size (m)."""
        return math.hypot(*self.ne_m)

    def add_fix(self, t_s: float, n_m: float, e_m: float) -> str | None:
        """Take a fix (time s, NED m as reported) while measuring; return the event to log
        when the measurement ends (or is not made), else None."""
        if not self.measuring:
            return None
        self._fixes.append((t_s, n_m, e_m))
        if len(self._fixes) < LAUNCH_FIXES:
            return None
        self.measuring = False
        fixes = np.asarray(self._fixes)
        dt = fixes[:, 0] - fixes[0, 0]
        rn, re = self.launch_ned_m
        if np.ptp(dt) > 0:
            n0 = float(np.polyfit(dt, fixes[:, 1], 1)[1])
            e0 = float(np.polyfit(dt, fixes[:, 2], 1)[1])
        else:
            n0, e0 = float(fixes[:, 1].mean()), float(fixes[:, 2].mean())
        away = math.hypot(n0 - rn, e0 - re)
        if not at_launch(away, self.within_m):
            return (
                f"launched {away:.1f} m from the launch point (more than nav_uncertainty_m "
                f"{self.within_m:g} m): no navigation offset measured"
            )
        self.ne_m = (n0 - rn, e0 - re)
        return (
            f"navigation offset at launch {self.m:.2f} m (north {self.ne_m[0]:+.2f}, east "
            f"{self.ne_m[1]:+.2f}) over {len(fixes)} fixes at the launch point: positions "
            "corrected by it"
        )

    def correct(self, n_m: float, e_m: float) -> tuple[float, float]:
        """A reported position (NED m) with the offset taken off: where the vehicle is."""
        return n_m - self.ne_m[0], e_m - self.ne_m[1]


class Shifted(Wrapped):
    """A :class:`~zenomission.planning.command.Commander` that adds the launch offset to
    every waypoint before the commander it wraps sends it: the vehicle flies by its own
    navigation, so a waypoint where it believes to be at X lands it at X less the offset."""

    def __init__(self, inner: Commander, offset: LaunchOffset, fast: FastFrame) -> None:
        super().__init__(inner)
        self.offset = offset
        self.fast = fast

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Shift ``waypoints`` into the vehicle's navigation and pass them on."""
        dn, de = self.offset.ne_m
        if dn or de:
            out = []
            for w in waypoints:
                n, e = self.fast.ll2ned(*w.ll)
                lat, lon = self.fast.ned2ll(n + dn, e + de)
                out.append(replace(w, lat_deg=lat, lon_deg=lon))
            waypoints = out
        self.inner.replace(waypoints, steer)
