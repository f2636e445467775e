"""Parameter files: schema, loading with line numbers, validation -> typed :class:`Params`.

The format is the report's Listing 1.1 (Italian keys) plus optional keys. Loading never
raises on bad content: :func:`load_params` returns every problem found, each with the
file, line, key, what is wrong and what is expected, and the typed parameters when the
file is usable. YAML is read with PyYAML's safe loader only; tags such as
``!!python/object`` are reported, never constructed.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from zenomission.area import LatLon, WorkArea, _ned_at, canonical_order, turn_sines
from zenomission.schema import (
    Collector,
    Problem,
    Reader,
    describe,
    read_latlon,
    read_mapping,
)

#: Problem codes that ``plan`` and ``backup`` downgrade to warnings (they fix the order).
ORDER_CODE = "vertex-order"

#: The vehicle refuses a waypoint farther than this from the previous one (m).
MAX_LEG_M = 1000.0
#: Two vertices closer than this (m) are a typing error.
MIN_VERTEX_SEPARATION_M = 1.0
#: A vertex whose turn has |sin| below this is treated as collinear with its neighbours.
MIN_TURN_SINE = 1e-3

VERTEX_KEYS = ("WP0", "WP1", "WP2", "WP3")
REQUIRED_KEYS = (
    "Olocal",
    "dimensioni_celle",
    "r",
    "size",
    "frequency",
    "std_perc",
    "soglia",
    "sogliaAvvicinamento",
    *VERTEX_KEYS,
)
OPTIONAL_DEFAULTS: dict[str, Any] = {
    "speed": 0.5,
    "depth": 0.0,
    "control_mode": "depth",
    "altitude": 0.0,
    "recovery": None,  # default: WP0 (canonical)
    "launch": None,  # default: the recovery point
    "border_clearance": 1.0,
    "nav_uncertainty_m": 0.0,
    "max_current": 0.0,
    "turn_rate_deg_s": 20.0,
    "accel_mps2": 0.25,
    "max_mission_s": None,  # default: no budget but the run's --max-time
    "sensor_lag_s": 0.0,
    "tracking_speed": None,  # default: the cruise speed, capped to turn within 1.4 m
    "waypoint_stop": False,
    "correct_launch_offset": True,
}
CONTROL_MODES = ("depth", "altitude")
#: A launch point (``launch``) may lie on the shore, but no further (m) outside the area.
LAUNCH_MAX_OUT_M = 100.0
#: Going round a patch, the vehicle turns within this radius (m) unless told otherwise:
#: Zeno's, 0.5 m/s at 20 deg/s.
TRACKING_TURN_RADIUS_M = 0.5 / math.radians(20.0)
KNOWN_KEYS = (*REQUIRED_KEYS, *OPTIONAL_DEFAULTS)


@dataclass(frozen=True)
class Params:
    """Typed, validated mission parameters. Vertices are in canonical order.

    Units: metres, seconds, degrees; thresholds are fractions 0..1 of
    pollutant x reliability. ``vertices_as_typed`` keeps the file's own order.
    """

    source: str
    olocal_ned_m: tuple[float, float, float]
    cell_m: tuple[float, float]
    radius_m: float
    window_cells: int
    frequency_hz: float
    std_perc: float
    soglia: float
    soglia_avvicinamento: float
    vertices_ll_deg: tuple[LatLon, LatLon, LatLon, LatLon]
    vertices_as_typed: tuple[LatLon, LatLon, LatLon, LatLon]
    speed_mps: float = 0.5
    depth_m: float = 0.0
    control_mode: str = "depth"
    altitude_m: float = 0.0
    recovery_ll_deg: LatLon = (0.0, 0.0)
    #: Where the vehicle is put in the water (lat, lon deg), surveyed; default the recovery
    #: point. ``simulate`` launches it there unless the scenario says otherwise.
    launch_ll_deg: LatLon = (0.0, 0.0)
    border_clearance_m: float = 1.0
    #: How wrong (m) the vehicle's position may be: kept from the border on top of the clearance.
    nav_uncertainty_m: float = 0.0
    #: The strongest water current expected (m/s): allowed for until it is measured.
    max_current_mps: float = 0.0
    #: The vehicle's envelope: its turn rate (deg/s) and acceleration (m/s^2).
    turn_rate_deg_s: float = 20.0
    accel_mps2: float = 0.25
    #: The mission's time budget (s): the planner heads home in time to be there by then.
    max_mission_s: float | None = None
    #: The sensor's response time constant (s): a reading describes where the vehicle was
    #: about this long ago (the instrument's datasheet, or a step test on the bench).
    sensor_lag_s: float = 0.0
    #: The speed (m/s) set for going round a patch; None: see :attr:`contour_speed_mps`.
    tracking_speed_mps: float | None = None
    #: The vehicle comes to rest at every waypoint of a mission (ArduSub in AUTO); steered
    #: stretches (GUIDED) it flies through.
    waypoint_stop: bool = False
    #: A vehicle launched at the recovery point (within ``nav_uncertainty_m``) has its
    #: navigation's offset there measured and taken off (see planning/launch.py).
    correct_launch_offset: bool = True
    area: WorkArea = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "area", WorkArea.from_vertices(self.vertices_ll_deg, self.cell_m))

    @property
    def clearance_m(self) -> float:
        """What the planner keeps from the border (m): the clearance plus the navigation
        uncertainty (a vehicle that may be 2 m off keeps 2 m more)."""
        return self.border_clearance_m + self.nav_uncertainty_m

    @property
    def turn_radius_m(self) -> float:
        """The vehicle's turning radius at cruise speed (m): speed / turn rate."""
        return self.speed_mps / math.radians(self.turn_rate_deg_s)

    @property
    def contour_speed_mps(self) -> float:
        """The speed the vehicle goes round a patch at (m/s): ``tracking_speed`` when set,
        else the cruise speed capped at the speed that turns within
        :data:`TRACKING_TURN_RADIUS_M` (the contour tracker's gains and standoff were tuned
        on Zeno, 0.5 m/s at 20 deg/s; a vehicle turning wider goes into the patch)."""
        if self.tracking_speed_mps is not None:
            return self.tracking_speed_mps
        cap = TRACKING_TURN_RADIUS_M * math.radians(self.turn_rate_deg_s)
        # Zeno's own envelope gives Zeno's speed back, whatever the rounding.
        return self.speed_mps if cap >= self.speed_mps - 1e-9 else cap


@dataclass(frozen=True)
class LoadResult:
    """What :func:`load_params` found: the parameters (None if unusable) and the problems."""

    params: Params | None
    problems: tuple[Problem, ...]

    def errors(self, allow_order: bool = False) -> list[Problem]:
        """Error-severity problems; with ``allow_order`` the vertex-order one is left out."""
        return [
            p
            for p in self.problems
            if p.severity == "error" and not (allow_order and p.code == ORDER_CODE)
        ]

    def warnings(self, allow_order: bool = False) -> list[Problem]:
        """Warnings, plus the vertex-order problem as a warning with ``allow_order``."""
        out = [p for p in self.problems if p.severity == "warning"]
        if allow_order:
            out += [p for p in self.problems if p.code == ORDER_CODE]
        return out


def load_params(path: str | Path) -> LoadResult:
    """Load and validate a parameter file; never raises for bad content.

    Returns a :class:`LoadResult` whose ``params`` is None when any error (other than the
    vertex order, which is reported as code ``vertex-order``) was found.
    """
    file = str(path)
    out = Collector(file)
    got = read_mapping(path, out)
    if got is None:
        return LoadResult(None, tuple(out.problems))
    raw, lines, refused = got
    params = _validate(raw, lines, out, refused, file)
    has_error = any(p.severity == "error" and p.code != ORDER_CODE for p in out.problems)
    return LoadResult(None if has_error else params, tuple(out.problems))


def _validate(
    raw: dict[str, Any], lines: dict[str, int], out: Collector, refused: set[str], file: str
) -> Params | None:
    rd = Reader(raw, lines, out)

    for key in raw:
        if key in KNOWN_KEYS:
            continue
        m = re.fullmatch(r"[Ww][Pp](\d+)", key)
        if m and int(m.group(1)) >= 4:
            out.error(
                rd.line(key),
                key,
                "is an extra vertex",
                "exactly four vertices WP0..WP3: the clessidra-rombo is defined on a quadrilateral",
            )
            continue
        guess = difflib.get_close_matches(key, KNOWN_KEYS, n=1, cutoff=0.6)
        hint = f"did you mean '{guess[0]}'?" if guess else "known keys are listed in the README"
        out.warn(rd.line(key), key, "unknown key, ignored", hint)

    def present(key: str) -> bool:
        return key not in refused

    olocal = rd.numbers("Olocal", 3, "[north, east, down] in metres") if present("Olocal") else None
    if olocal is not None and any(v != 0 for v in olocal):
        out.warn(
            rd.line("Olocal"),
            "Olocal",
            "is not used: zenomission puts the Local origin at the corner of the circumscribed rectangle",
            "so that every point of the area has non-negative Local coordinates",
        )
    cells = (
        rd.numbers("dimensioni_celle", 2, "[rows, columns] cell size in metres, e.g. [1, 1]")
        if present("dimensioni_celle")
        else None
    )
    if cells is not None and min(cells) <= 0:
        out.error(
            rd.line("dimensioni_celle"), "dimensioni_celle", f"is {list(cells)}", "both sizes > 0 m"
        )
        cells = None
    radius = rd.number("r", "interpolation radius in metres, > 0") if present("r") else None
    if radius is not None and radius <= 0:
        out.error(rd.line("r"), "r", f"is {radius:g}", "> 0 m")
        radius = None
    size = (
        rd.number("size", "an odd whole number of cells >= 3, e.g. 7") if present("size") else None
    )
    if size is not None and (size != int(size) or size < 3 or int(size) % 2 == 0):
        out.error(
            rd.line("size"), "size", f"is {size:g}", "an odd whole number of cells >= 3, e.g. 7"
        )
        size = None
    freq = rd.number("frequency", "sensor rate in Hz, > 0") if present("frequency") else None
    if freq is not None and freq <= 0:
        out.error(rd.line("frequency"), "frequency", f"is {freq:g}", "> 0 Hz")
        freq = None
    std = (
        rd.number("std_perc", "sensor noise as a fraction of full scale, >= 0")
        if present("std_perc")
        else None
    )
    if std is not None and std < 0:
        out.error(rd.line("std_perc"), "std_perc", f"is {std:g}", ">= 0")
        std = None
    soglia = (
        rd.number("soglia", "circumnavigation level, 0 < sogliaAvvicinamento < soglia <= 1")
        if present("soglia")
        else None
    )
    s_avv = (
        rd.number("sogliaAvvicinamento", "approach level, 0 < sogliaAvvicinamento < soglia")
        if present("sogliaAvvicinamento")
        else None
    )
    if soglia is not None and not 0 < soglia <= 1:
        out.error(
            rd.line("soglia"),
            "soglia",
            f"is {soglia:g}",
            "0 < soglia <= 1, a fraction, not a percentage",
        )
        soglia = None
    if s_avv is not None and not 0 < s_avv < 1:
        out.error(
            rd.line("sogliaAvvicinamento"),
            "sogliaAvvicinamento",
            f"is {s_avv:g}",
            "0 < sogliaAvvicinamento < soglia",
        )
        s_avv = None
    if soglia is not None and s_avv is not None and not s_avv < soglia:
        out.error(
            rd.line("sogliaAvvicinamento"),
            "sogliaAvvicinamento",
            f"is {s_avv:g}, not below soglia {soglia:g}",
            "0 < sogliaAvvicinamento < soglia <= 1",
        )
        s_avv = None

    # Optional keys.
    speed = rd.number("speed", "vehicle speed in m/s, > 0", OPTIONAL_DEFAULTS["speed"])
    if speed is not None and speed <= 0:
        out.error(rd.line("speed"), "speed", f"is {speed:g}", "> 0 m/s")
        speed = None
    elif speed is not None and speed > 3:
        out.warn(
            rd.line("speed"),
            "speed",
            f"is {speed:g} m/s, fast for a small vehicle",
            "Zeno cruises at 0.5 m/s",
        )
    depth = rd.number("depth", "depth in metres, >= 0 (positive down)", OPTIONAL_DEFAULTS["depth"])
    if depth is not None and depth < 0:
        out.error(rd.line("depth"), "depth", f"is {depth:g}", ">= 0 m: depth is positive down")
        depth = None
    altitude = rd.number(
        "altitude", "altitude above the bottom in metres, >= 0", OPTIONAL_DEFAULTS["altitude"]
    )
    if altitude is not None and altitude < 0:
        out.error(rd.line("altitude"), "altitude", f"is {altitude:g}", ">= 0 m")
        altitude = None
    mode = raw.get("control_mode", OPTIONAL_DEFAULTS["control_mode"])
    if mode not in CONTROL_MODES:
        out.error(
            rd.line("control_mode"),
            "control_mode",
            f"is {describe(mode)}",
            "one of: " + ", ".join(CONTROL_MODES),
        )
        mode = None
    clearance = rd.number(
        "border_clearance",
        "metres kept from the border, >= 0",
        OPTIONAL_DEFAULTS["border_clearance"],
    )
    if clearance is not None and clearance < 0:
        out.error(rd.line("border_clearance"), "border_clearance", f"is {clearance:g}", ">= 0 m")
        clearance = None

    nav_unc = _optional(
        rd, "nav_uncertainty_m", "metres the position may be wrong, >= 0", lo=0.0, hi=50.0
    )
    current = _optional(
        rd, "max_current", "the strongest water current expected in m/s, >= 0", lo=0.0, hi=5.0
    )
    turn_rate = _optional(
        rd,
        "turn_rate_deg_s",
        "the vehicle's turn rate in deg/s, > 0",
        lo=0.0,
        hi=360.0,
        open_lo=True,
    )
    accel = _optional(
        rd, "accel_mps2", "the vehicle's acceleration in m/s^2, > 0", lo=0.0, hi=10.0, open_lo=True
    )
    lag = _optional(
        rd, "sensor_lag_s", "the sensor's response time constant in seconds, >= 0", lo=0.0, hi=10.0
    )
    tracking = _optional(
        rd,
        "tracking_speed",
        "the speed going round a patch in m/s, > 0",
        lo=0.0,
        hi=10.0,
        open_lo=True,
    )
    if tracking is not None and speed is not None and tracking > speed:
        out.error(
            rd.line("tracking_speed"),
            "tracking_speed",
            f"is {tracking:g} m/s, faster than speed {speed:g} m/s",
            "0 < tracking_speed <= speed",
        )
        tracking = None
    budget = _optional(
        rd, "max_mission_s", "the mission's time budget in seconds, > 60", lo=60.0, hi=1e6
    )
    stop = raw.get("waypoint_stop", OPTIONAL_DEFAULTS["waypoint_stop"])
    if not isinstance(stop, bool):
        out.error(
            rd.line("waypoint_stop"), "waypoint_stop", f"is {describe(stop)}", "true or false"
        )
        stop = None
    launch_fix = raw.get("correct_launch_offset", OPTIONAL_DEFAULTS["correct_launch_offset"])
    if not isinstance(launch_fix, bool):
        out.error(
            rd.line("correct_launch_offset"),
            "correct_launch_offset",
            f"is {describe(launch_fix)}",
            "true or false",
        )
        launch_fix = None

    vertices = _read_vertices(rd, out, refused)
    recovery: LatLon | None = None
    if "recovery" in raw and "recovery" not in refused:
        rec = read_latlon(rd, "recovery")
        recovery = rec
    elif "recovery" in refused:
        recovery = None

    if vertices is None:
        return None
    area = WorkArea.from_vertices(vertices, (cells[0], cells[1]) if cells else (1.0, 1.0))
    _check_area(rd, out, vertices, area, cells, clearance)
    if recovery is not None:
        a, b = area.to_local(recovery)
        inside = area.distance_to_border_m(float(a), float(b))
        if inside < -0.01:
            out.error(
                rd.line("recovery"),
                "recovery",
                f"is {-inside:.1f} m outside the work area",
                "a point inside the area or on its border",
            )
            recovery = None
    elif "recovery" not in raw:
        recovery = area.vertices_ll_deg[0]
    launch: LatLon | None = None
    if "launch" in raw and "launch" not in refused:
        launch = read_latlon(rd, "launch")
        if launch is not None:
            a, b = area.to_local(launch)
            away = -area.distance_to_border_m(float(a), float(b))
            if away > LAUNCH_MAX_OUT_M:
                out.error(
                    rd.line("launch"),
                    "launch",
                    f"is {away:.0f} m outside the work area",
                    f"a point inside it or within {LAUNCH_MAX_OUT_M:g} m of its border",
                )
                launch = None
    elif "launch" in refused:
        launch = None
    else:
        launch = recovery

    values = (
        olocal,
        cells,
        radius,
        size,
        freq,
        std,
        soglia,
        s_avv,
        speed,
        depth,
        altitude,
        mode,
        clearance,
        recovery,
        launch,
        nav_unc,
        current,
        turn_rate,
        accel,
        lag,
    )
    if "max_mission_s" in raw and budget is None:
        return None
    if "tracking_speed" in raw and tracking is None:
        return None
    if stop is None or launch_fix is None:
        return None
    if any(v is None for v in values) or any(
        p.severity == "error" and p.code != ORDER_CODE for p in out.problems
    ):
        return None
    assert olocal is not None and cells is not None and radius is not None and size is not None
    assert freq is not None and std is not None and soglia is not None and s_avv is not None
    assert speed is not None and depth is not None and altitude is not None and mode is not None
    assert clearance is not None and recovery is not None and launch is not None
    return Params(
        source=file,
        olocal_ned_m=(olocal[0], olocal[1], olocal[2]),
        cell_m=(cells[0], cells[1]),
        radius_m=radius,
        window_cells=int(size),
        frequency_hz=freq,
        std_perc=std,
        soglia=soglia,
        soglia_avvicinamento=s_avv,
        vertices_ll_deg=area.vertices_ll_deg,  # type: ignore[arg-type]
        vertices_as_typed=vertices,
        speed_mps=speed,
        depth_m=depth,
        control_mode=str(mode),
        altitude_m=altitude,
        recovery_ll_deg=recovery,
        launch_ll_deg=launch,
        border_clearance_m=clearance,
        nav_uncertainty_m=float(nav_unc),  # type: ignore[arg-type]
        max_current_mps=float(current),  # type: ignore[arg-type]
        turn_rate_deg_s=float(turn_rate),  # type: ignore[arg-type]
        accel_mps2=float(accel),  # type: ignore[arg-type]
        max_mission_s=budget,
        sensor_lag_s=float(lag),  # type: ignore[arg-type]
        tracking_speed_mps=tracking,
        waypoint_stop=stop,
        correct_launch_offset=launch_fix,
    )


def _optional(
    rd: Reader,
    key: str,
    expected: str,
    lo: float,
    hi: float,
    open_lo: bool = False,
) -> float | None:
    """An optional number in [lo, hi] (``(lo, hi]`` with ``open_lo``): its default if absent,
    None (and an error naming the key and line) if bad."""
    value = (
        rd.number(key, expected, OPTIONAL_DEFAULTS[key])
        if key in rd.raw
        else OPTIONAL_DEFAULTS[key]
    )
    if value is None:
        return None
    if value < lo or (open_lo and value <= lo) or value > hi:
        rd.out.error(rd.line(key), key, f"is {value:g}", f"{expected}, at most {hi:g}")
        return None
    return float(value)


def _read_vertices(
    rd: Reader, out: Collector, refused: set[str]
) -> tuple[LatLon, LatLon, LatLon, LatLon] | None:
    found: list[LatLon | None] = []
    for key in VERTEX_KEYS:
        if key in refused:
            found.append(None)
            continue
        if not rd.has(key):
            out.error(0, key, "missing", "four vertices WP0..WP3 as [lat, lon]")
            found.append(None)
            continue
        found.append(read_latlon(rd, key))
    if any(v is None for v in found):
        return None
    return tuple(found)  # type: ignore[return-value]


def format_vertices(vertices_ll_deg: tuple[LatLon, ...]) -> str:
    """Vertices as parameter-file lines ``WPi: [lat, lon]`` ready to paste."""
    return "\n".join(f"WP{i}: [{lat!r}, {lon!r}]" for i, (lat, lon) in enumerate(vertices_ll_deg))


def _check_area(
    rd: Reader,
    out: Collector,
    typed: tuple[LatLon, ...],
    area: WorkArea,
    cells: tuple[float, ...] | None,
    clearance: float | None,
) -> None:
    line = rd.line("WP0")
    keys = "WP0..WP3"
    ne = _ned_at(typed, typed[0])
    # Separation and the 1 km limit, on every pair.
    for i in range(4):
        for j in range(i + 1, 4):
            d = float(np.hypot(*(ne[i] - ne[j])))
            if d < MIN_VERTEX_SEPARATION_M:
                out.error(
                    rd.line(f"WP{j}"),
                    f"WP{j}",
                    f"is {d:.2f} m from WP{i}",
                    f"vertices at least {MIN_VERTEX_SEPARATION_M:g} m apart",
                )
            elif d > MAX_LEG_M:
                out.error(
                    rd.line(f"WP{j}"),
                    f"WP{j}",
                    f"is {d:.0f} m from WP{i}",
                    f"every vertex within {MAX_LEG_M:g} m of every other: the vehicle refuses longer legs",
                )
    if any(p.severity == "error" and p.key.startswith("WP") for p in out.problems):
        return
    order = canonical_order(typed)
    canon_ne = ne[list(order)]
    sines = turn_sines(canon_ne)
    if np.any(sines < MIN_TURN_SINE):
        k = int(np.argmin(sines))
        which = f"WP{order[k]}"
        if abs(sines[k]) < MIN_TURN_SINE:
            why = f"{which} is in line with its neighbours"
        else:
            why = f"{which} lies inside the triangle of the other three"
        out.error(
            rd.line(which),
            keys,
            f"do not form a convex quadrilateral: {why}",
            "four corners of a convex area",
        )
        return
    area_m2 = area.area_m2
    if area_m2 <= 0:
        out.error(line, keys, "enclose no area", "a quadrilateral of positive area")
        return
    if tuple(order) != (0, 1, 2, 3):
        typed_sines = turn_sines(ne)
        if np.all(typed_sines < 0):
            how = "they are clockwise"
        elif np.all(typed_sines > 0):
            how = "they are counter-clockwise but WP0 is not the easternmost vertex"
        else:
            how = "in the typed order the boundary crosses itself (the 2023 lake trial's mistake)"
        out.error(
            line,
            keys,
            f"are not in canonical order: {how}",
            "counter-clockwise seen from above, WP0 the easternmost; corrected list below",
            code=ORDER_CODE,
            fix=format_vertices(area.vertices_ll_deg),
        )
    if clearance is not None and clearance > 0 and area.inner(clearance).is_empty:
        out.error(
            rd.line("border_clearance"),
            "border_clearance",
            f"{clearance:g} m leaves nothing of the area",
            "a clearance smaller than half the area's width",
        )
    if cells is not None:
        rows, cols = area.grid_shape
        if rows * cols > 25_000_000:
            out.error(
                rd.line("dimensioni_celle"),
                "dimensioni_celle",
                f"gives a {rows} x {cols} grid",
                "cells large enough for at most 25 million",
            )
