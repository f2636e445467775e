"""Steering an autopilot along a stretch in GUIDED: where its next target is.

Shared by the ground station (:mod:`zenomission.link.ardupilot`, which sends the targets)
and the simulator's ArduPilot (:mod:`zenomission.sim.autopilot`, which sends them to its
own vehicle), so that ``simulate --autopilot ardupilot`` steers as ``fly`` does.
"""

from __future__ import annotations

from typing import Final

import numpy as np

#: A steering target goes this many seconds of travel ahead of the vehicle (Rover: a
#: velocity towards it). ArduSub is given the point of the stretch LEAD_S ahead of the
#: nearest with the stretch's velocity there: any lead is a position error its position
#: controller closes on top of that velocity (1 s took a BlueROV2 round the patch at a
#: median 0.83 m/s for 0.5 commanded in ArduSub SITL; 0.3 s at 0.64; none at 0.55).
CARROT_S: Final = 5.0
LEAD_S: Final = 0.0
#: Steering targets are sent at this period (s of the vehicle's time).
TARGET_PERIOD_S: Final = 0.5
#: A waypoint counts as reached within this distance (m), as the stub's.
ACCEPT_M: Final = 1.0


def point_ahead(
    stretch: np.ndarray, pos: np.ndarray, ahead_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The point ``ahead_m`` metres along the polyline ``stretch`` (k, 2; NED m) past the
    point of it nearest ``pos`` (on along its last leg past its end), and the unit
    direction there."""
    a, b = stretch[:-1], stretch[1:]
    d = b - a
    seg = np.hypot(d[:, 0], d[:, 1])
    # A leg of no length (a stretch that starts where the vehicle is, at its first point)
    # has no direction: its target would hold a position controller where it stands.
    keep = seg > 1e-9
    if not keep.all():
        if not keep.any():
            return stretch[-1].astype(float), np.zeros(2)
        a, d, seg = a[keep], d[keep], seg[keep]
    rel = pos - a
    u = np.clip((rel * d).sum(axis=1) / np.maximum(seg * seg, 1e-12), 0.0, 1.0)
    # Past the end, the nearest point is on the last leg's line beyond it: a target held
    # at the end would pull a position controller back to it for good.
    u[-1] = max(0.0, float((rel[-1] * d[-1]).sum()) / max(float(seg[-1] ** 2), 1e-12))
    off = np.hypot(*(rel - u[:, None] * d).T)
    k = int(np.argmin(off))
    # Nearest at a corner (the end of a leg, the vehicle overshot it): on along the next
    # leg. Held at the corner with the leg's own direction, a position controller comes to
    # rest beyond it, pulled back as much as it is sent on, for good.
    while k + 1 < len(seg) and u[k] >= 1.0:
        k += 1
    left = ahead_m + u[k] * seg[k]
    for j in range(k, len(seg)):
        unit = d[j] / max(seg[j], 1e-12)
        if left <= seg[j]:
            return a[j] + unit * left, unit
        left -= seg[j]
    # Past the end: on along the last leg, so that the vehicle keeps its speed until the
    # next stretch arrives (the tracker replaces a stretch before its end).
    unit = d[-1] / max(seg[-1], 1e-12)
    return stretch[-1] + unit * left, unit


def stretch_done(stretch: np.ndarray, pos: np.ndarray) -> bool:
    """True when the vehicle at ``pos`` (NED m) has flown the stretch (k, 2; NED m): within
    ACCEPT_M of its end, or past it along its last leg (beside the end by more than that,
    it would otherwise go on along that line until the next stretch)."""
    end = stretch[-1]
    if float(np.hypot(*(end - pos))) <= ACCEPT_M:
        return True
    legs = np.diff(stretch, axis=0)
    legs = legs[np.hypot(legs[:, 0], legs[:, 1]) > 1e-9]
    return bool(len(legs)) and float(((pos - end) * legs[-1]).sum()) >= 0.0
