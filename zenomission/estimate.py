"""Honest mission-time estimates: fly the plan with the stub's own vehicle model.

Ground stations divide the path length by the speed; a small vehicle that turns on the
spot at 20 deg/s and accelerates at 0.25 m/s2 takes noticeably longer at every corner.
"""

from __future__ import annotations

import math

from zenomission.geo import FastFrame, LocalFrame
from zenomission.mission import Mission
from zenomission.sim.vehicle import State, Vehicle, VehicleModel

STEP_S = 0.1


def estimate_duration_s(
    mission: Mission, model: VehicleModel | None = None, max_s: float = 24 * 3600.0
) -> float:
    """Seconds (s) the stub's vehicle model takes from the launch point, at rest and facing
    the first waypoint, to the last waypoint of ``mission``."""
    frame = FastFrame(LocalFrame(mission.home_ll_deg, 0.0, (0.0, 0.0)))
    vehicle = Vehicle(frame.ll2ned, 0.0, 0.0, model=model or VehicleModel())
    n1, e1 = frame.ll2ned(*mission.waypoints[0].ll)
    vehicle.yaw = math.atan2(e1, n1) if (n1 or e1) else 0.0
    vehicle.upload(mission.waypoints)
    vehicle.start()
    t = 0.0
    while vehicle.state is State.RUNNING and t < max_s:
        vehicle.advance(STEP_S)
        t += STEP_S
    return t


def model_text(model: VehicleModel | None = None) -> str:
    """The vehicle model's parameters, for summaries."""
    m = model or VehicleModel()
    return f"turns <= {m.max_turn_rate_dps:g} deg/s, acceleration <= {m.max_accel_mps2:g} m/s2, waypoint reached within {m.accept_radius_m:g} m"
