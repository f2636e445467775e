"""MAVLink enum values used outside ``link/``, taken from pymavlink (not retyped by hand)."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as _mav

MAV_CMD_NAV_WAYPOINT: int = _mav.MAV_CMD_NAV_WAYPOINT
MAV_CMD_DO_CHANGE_SPEED: int = _mav.MAV_CMD_DO_CHANGE_SPEED
MAV_FRAME_GLOBAL: int = _mav.MAV_FRAME_GLOBAL
MAV_FRAME_MISSION: int = _mav.MAV_FRAME_MISSION
MAV_FRAME_GLOBAL_RELATIVE_ALT: int = _mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
MAV_TYPE_SUBMARINE: int = _mav.MAV_TYPE_SUBMARINE
MAV_AUTOPILOT_ARDUPILOTMEGA: int = _mav.MAV_AUTOPILOT_ARDUPILOTMEGA
