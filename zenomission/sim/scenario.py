"""Scenario files: the patches, the launch point, the seed, drift, sensor overrides, faults.

Format (``templates/scenarios/*.yaml``)::

    name: lake/round            # optional label
    start: [43.70600, 10.47500] # launch position, lat/lon (default: the recovery point)
    seed: 7                     # seeds every random draw of the run
    patches:                    # concentration = min(100, sum of blobs), percent
      - center: [43.70615, 10.47549]
        peak: 100               # percent at the centre
        sigma: [8.0, 5.0]       # metres along the major and the minor axis
        heading_deg: 30         # major axis, degrees clockwise from north
    drift: [0.0, 0.0]           # optional: metres/second north, east
    sensor: {std_perc: 0.0026, frequency: 10}   # optional overrides
    faults:                     # optional
      nav_silence: [[300, 5]]   # [start s, duration s]: no navigation messages
    link: {rtt_s: 0.2, loss: 0.0, protocol: ros}   # optional: the mission manager's link (defaults shown)
    current: [0.10, -0.05]      # optional: m/s north, east; the water sets the vehicle
    nav: {bias_m: [2.0, -1.0], noise_std_m: 0.5, walk_m_per_sqrt_s: 0.02}
                                # optional: what the vehicle reports, against where it is
    sensor: {lag_s: 1.5, dropout: 0.01}   # optional: first-order lag (s), readings lost
    patches:
      - polygon: [[lat, lon], ...]   # a simple polygon, any shape, not closed
        peak: 100                    # percent deep inside
        falloff_m: 3.0               # c = peak / (1 + exp(d / falloff_m)), d signed distance
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from zenomission.errors import InputError
from zenomission.planning.launch import at_launch
from zenomission.schema import (
    Collector,
    LatLon,
    Problem,
    Reader,
    as_number,
    describe,
    read_latlon,
    read_mapping,
)
from zenomission.sim.link import PROTOCOLS, LinkModel

SENSOR_KEYS = ("std_perc", "frequency", "lag_s", "dropout")
#: A current faster than this (m/s) is refused: no vehicle this tool plans for holds it.
MAX_CURRENT_MPS = 1.5
KNOWN = ("name", "start", "seed", "patches", "drift", "sensor", "faults", "link", "current", "nav")


@dataclass(frozen=True)
class Blob:
    """One Gaussian blob: centre (lat, lon deg), peak (percent), sigmas (m), heading (deg from north)."""

    center_ll_deg: LatLon
    peak_pct: float
    sigma_m: tuple[float, float]
    heading_deg: float = 0.0


@dataclass(frozen=True)
class PolygonPatch:
    """A patch of any shape: ``peak / (1 + exp(d / falloff_m))`` percent, with d the signed
    distance (m) to the polygon, negative inside. Vertices (lat, lon deg), not closed."""

    vertices_ll_deg: tuple[LatLon, ...]
    peak_pct: float
    falloff_m: float


@dataclass(frozen=True)
class NavError:
    """What the vehicle reports against where it is: a constant offset (m north, east),
    white noise on each fix (standard deviation, m) and a random walk (m per sqrt s)."""

    bias_ne_m: tuple[float, float] = (0.0, 0.0)
    noise_std_m: float = 0.0
    walk_m_per_sqrt_s: float = 0.0

    @property
    def active(self) -> bool:
        """True if the reported position can differ from the true one."""
        return self.bias_ne_m != (0.0, 0.0) or self.noise_std_m > 0 or self.walk_m_per_sqrt_s > 0


@dataclass(frozen=True)
class Scenario:
    """A simulated world. ``start_ll_deg`` None means the parameter file's recovery point."""

    source: str
    name: str
    seed: int
    patches: tuple[Blob, ...]
    start_ll_deg: LatLon | None = None
    drift_ne_mps: tuple[float, float] = (0.0, 0.0)
    std_perc: float | None = None
    frequency_hz: float | None = None
    nav_silence: tuple[tuple[float, float], ...] = field(default=())
    link: LinkModel = field(default_factory=LinkModel)
    polygons: tuple[PolygonPatch, ...] = ()
    #: The water's current (m/s north, east): it sets the vehicle, not the patches.
    current_ne_mps: tuple[float, float] = (0.0, 0.0)
    nav: NavError = field(default_factory=NavError)
    #: The sensor's first-order response time constant (s), and the fraction of readings lost.
    lag_s: float = 0.0
    dropout: float = 0.0


def _number_in(
    rd: Reader,
    key: str,
    value: Any,
    what: str,
    expected: str,
    lo: float | None = None,
    positive: bool = False,
) -> float | None:
    num = as_number(value)
    if num is None or not math.isfinite(num):
        rd.out.error(rd.line(key), key, f"{what} is {describe(value)}", expected)
        return None
    if (positive and num <= 0) or (lo is not None and num < lo):
        rd.out.error(rd.line(key), key, f"{what} is {num:g}", expected)
        return None
    return num


def _peak(rd: Reader, key: str, where: str, item: dict[str, Any]) -> float | None:
    """A patch's ``peak`` (percent in (0, 100], default 100); None (and an error) if bad."""
    peak = _number_in(
        rd, key, item.get("peak", 100), f"{where} peak", "a percentage in (0, 100]", positive=True
    )
    if peak is not None and peak > 100:
        rd.out.error(rd.line(key), key, f"{where} peak is {peak:g}", "a percentage in (0, 100]")
        return None
    return peak


def _polygon(rd: Reader, index: int, item: dict[str, Any]) -> PolygonPatch | None:
    """``{polygon: [[lat, lon], ...], peak, falloff_m}``; None (and an error) if bad."""
    key = "patches"
    where = f"patch {index + 1}"
    expected = "a simple polygon: [[lat, lon], ...], at least 3 vertices, not closed"
    for k in sorted(map(str, set(item) - {"polygon", "peak", "falloff_m"})):
        rd.out.warn(
            rd.line(key), key, f"{where}: unknown key {k!r}, ignored", "polygon, peak, falloff_m"
        )
    raw = item["polygon"]
    if not isinstance(raw, list) or len(raw) < 3:
        rd.out.error(rd.line(key), key, f"{where} polygon is {describe(raw)}", expected)
        return None
    vertices: list[LatLon] = []
    for i, v in enumerate(raw):
        label = f"patches[{index + 1}].polygon[{i + 1}]"
        sub = Reader({label: v}, {label: rd.line(key)}, rd.out)
        ll = read_latlon(sub, label)
        if ll is None:
            return None
        vertices.append(ll)
    lat0 = sum(v[0] for v in vertices) / len(vertices)
    k_lon = math.cos(math.radians(lat0))
    ring = Polygon([(v[1] * k_lon, v[0]) for v in vertices])
    if not ring.is_valid or ring.area <= 0:
        why = "crosses itself" if not ring.is_valid else "has no area"
        rd.out.error(rd.line(key), key, f"{where} polygon {why}", expected)
        return None
    peak = _peak(rd, key, where, item)
    falloff = _number_in(
        rd, key, item.get("falloff_m", 3.0), f"{where} falloff_m", "metres, > 0", positive=True
    )
    if peak is None or falloff is None:
        return None
    return PolygonPatch(tuple(vertices), peak, falloff)


def _blob(rd: Reader, index: int, item: Any) -> Blob | None:
    key = "patches"
    where = f"patch {index + 1}"
    if not isinstance(item, dict):
        rd.out.error(
            rd.line(key),
            key,
            f"{where} is {describe(item)}",
            "a mapping with center, peak, sigma, heading_deg (or polygon, peak, falloff_m)",
        )
        return None
    unknown = set(item) - {"center", "peak", "sigma", "heading_deg"}
    for k in sorted(map(str, unknown)):
        rd.out.warn(
            rd.line(key),
            key,
            f"{where}: unknown key {k!r}, ignored",
            "center, peak, sigma, heading_deg",
        )
    label = f"patches[{index + 1}].center"
    if "center" not in item:
        rd.out.error(rd.line(key), label, "missing", "center: [lat, lon]")
        return None
    sub = Reader({label: item.get("center")}, {label: rd.line(key)}, rd.out)
    center = read_latlon(sub, label)
    if center is None:
        return None
    peak = _peak(rd, key, where, item)
    sigma = item.get("sigma")
    if isinstance(sigma, int | float) and not isinstance(sigma, bool):
        sigma = [sigma, sigma]
    if not isinstance(sigma, list) or len(sigma) != 2:
        rd.out.error(
            rd.line(key),
            key,
            f"{where} sigma is {describe(sigma)}",
            "[major, minor] in metres, both > 0",
        )
        return None
    s1 = _number_in(
        rd, key, sigma[0], f"{where} sigma", "[major, minor] in metres, both > 0", positive=True
    )
    s2 = _number_in(
        rd, key, sigma[1], f"{where} sigma", "[major, minor] in metres, both > 0", positive=True
    )
    heading = _number_in(
        rd,
        key,
        item.get("heading_deg", 0.0),
        f"{where} heading_deg",
        "degrees clockwise from north",
    )
    if peak is None or s1 is None or s2 is None or heading is None:
        return None
    return Blob(center, peak, (s1, s2), heading)


def load_scenario(path: str | Path) -> tuple[Scenario | None, tuple[Problem, ...]]:
    """Load and check a scenario file; never raises for bad content.

    Returns the scenario (None if unusable) and every problem found, each naming the
    file, line and key as parameter files do.
    """
    file = str(path)
    out = Collector(file)
    got = read_mapping(path, out)
    if got is None:
        return None, tuple(out.problems)
    raw, lines, refused = got
    rd = Reader(raw, lines, out)
    for key in raw:
        if key not in KNOWN:
            guess = difflib.get_close_matches(key, KNOWN, n=1, cutoff=0.6)
            out.warn(
                rd.line(key),
                key,
                "unknown key, ignored",
                f"did you mean '{guess[0]}'?" if guess else ", ".join(KNOWN),
            )
    name = raw.get("name", Path(file).stem)
    if not isinstance(name, str | int | float) or isinstance(name, bool):
        out.error(rd.line("name"), "name", f"is {describe(name)}", "a short label")
        name = None
    seed_raw = raw.get("seed", 0)
    seed: int | None = None
    if isinstance(seed_raw, int) and not isinstance(seed_raw, bool) and seed_raw >= 0:
        seed = seed_raw
    else:
        out.error(rd.line("seed"), "seed", f"is {describe(seed_raw)}", "a whole number >= 0")
    start = read_latlon(rd, "start") if "start" in raw else None
    patches: list[Blob] = []
    polygons: list[PolygonPatch] = []
    if "patches" not in raw and "patches" not in refused:
        out.error(0, "patches", "missing", "a list of patches ([] for none)")
    elif "patches" in raw:
        items = raw["patches"]
        if items is None:
            items = []
        if not isinstance(items, list):
            out.error(
                rd.line("patches"),
                "patches",
                f"is {describe(items)}",
                "a list of patches ([] for none)",
            )
        else:
            for i, item in enumerate(items):
                if isinstance(item, dict) and "polygon" in item:
                    poly = _polygon(rd, i, item)
                    if poly is not None:
                        polygons.append(poly)
                    continue
                blob = _blob(rd, i, item)
                if blob is not None:
                    patches.append(blob)
    drift = (
        rd.numbers("drift", 2, "[north, east] in metres/second", default=())
        if "drift" in raw
        else (0.0, 0.0)
    )
    std = freq = None
    lag: float | None = 0.0
    dropout: float | None = 0.0
    sensor = raw.get("sensor")
    if sensor is not None:
        if not isinstance(sensor, dict):
            out.error(
                rd.line("sensor"),
                "sensor",
                f"is {describe(sensor)}",
                "{std_perc: ..., frequency: ...}",
            )
        else:
            for k in sorted(set(map(str, sensor)) - set(SENSOR_KEYS)):
                out.warn(
                    rd.line("sensor"),
                    "sensor",
                    f"unknown key {k!r}, ignored",
                    ", ".join(SENSOR_KEYS),
                )
            if "lag_s" in sensor:
                lag = _number_in(
                    rd, "sensor", sensor["lag_s"], "lag_s", ">= 0 s, a time constant", lo=0.0
                )
            if "dropout" in sensor:
                dropout = _number_in(
                    rd,
                    "sensor",
                    sensor["dropout"],
                    "dropout",
                    "a fraction, 0 <= dropout < 1",
                    lo=0.0,
                )
                if dropout is not None and dropout >= 1:
                    out.error(
                        rd.line("sensor"),
                        "sensor",
                        f"dropout is {dropout:g}",
                        "a fraction, 0 <= dropout < 1",
                    )
                    dropout = None
            if "std_perc" in sensor:
                std = _number_in(
                    rd,
                    "sensor",
                    sensor["std_perc"],
                    "std_perc",
                    ">= 0, a fraction of full scale",
                    lo=0.0,
                )
            if "frequency" in sensor:
                freq = _number_in(
                    rd, "sensor", sensor["frequency"], "frequency", "> 0 Hz", positive=True
                )
    silence: list[tuple[float, float]] = []
    faults = raw.get("faults")
    if faults is not None:
        if not isinstance(faults, dict):
            out.error(
                rd.line("faults"),
                "faults",
                f"is {describe(faults)}",
                "{nav_silence: [[start_s, duration_s], ...]}",
            )
        else:
            for k in sorted(set(map(str, faults)) - {"nav_silence"}):
                out.warn(
                    rd.line("faults"), "faults", f"unknown fault {k!r}, ignored", "nav_silence"
                )
            spans = faults.get("nav_silence") or []
            if not isinstance(spans, list):
                out.error(
                    rd.line("faults"),
                    "faults",
                    "nav_silence is not a list",
                    "[[start_s, duration_s], ...]",
                )
            else:
                for span in spans:
                    ok = isinstance(span, list) and len(span) == 2
                    vals = (
                        [
                            _number_in(
                                rd,
                                "faults",
                                v,
                                "nav_silence",
                                "[start_s >= 0, duration_s > 0]",
                                lo=0.0,
                            )
                            for v in span
                        ]
                        if ok
                        else [None]
                    )
                    if not ok:
                        out.error(
                            rd.line("faults"),
                            "faults",
                            f"nav_silence span is {describe(span)}",
                            "[start_s, duration_s]",
                        )
                    elif None not in vals:
                        silence.append((float(vals[0]), float(vals[1])))  # type: ignore[arg-type]
    link = _link(rd, raw.get("link")) if "link" in raw else LinkModel()
    current = (
        rd.numbers("current", 2, "[north, east] in metres/second", default=())
        if "current" in raw
        else (0.0, 0.0)
    )
    if current and math.hypot(*current) > MAX_CURRENT_MPS:
        out.error(
            rd.line("current"),
            "current",
            f"is {math.hypot(*current):.2f} m/s",
            f"at most {MAX_CURRENT_MPS:g} m/s (faster water than the vehicles this tool plans for)",
        )
    nav = _nav(rd, raw.get("nav")) if "nav" in raw else NavError()
    errors = [p for p in out.problems if p.severity == "error"]
    if (
        errors
        or name is None
        or seed is None
        or drift is None
        or link is None
        or not current
        or nav is None
        or lag is None
        or dropout is None
    ):
        return None, tuple(out.problems)
    scen = Scenario(
        source=file,
        name=str(name),
        seed=seed,
        patches=tuple(patches),
        start_ll_deg=start,
        drift_ne_mps=(float(drift[0]), float(drift[1])) if drift else (0.0, 0.0),
        std_perc=std,
        frequency_hz=freq,
        nav_silence=tuple(silence),
        link=link,
        polygons=tuple(polygons),
        current_ne_mps=(float(current[0]), float(current[1])),
        nav=nav,
        lag_s=float(lag),
        dropout=float(dropout),
    )
    return scen, tuple(out.problems)


def _nav(rd: Reader, value: Any) -> NavError | None:
    """``nav: {bias_m, noise_std_m, walk_m_per_sqrt_s}``; None (and an error) if bad."""
    key = "nav"
    expected = "{bias_m: [north, east], noise_std_m: ..., walk_m_per_sqrt_s: ...}"
    if not isinstance(value, dict):
        rd.out.error(rd.line(key), key, f"is {describe(value)}", expected)
        return None
    names = ("bias_m", "noise_std_m", "walk_m_per_sqrt_s")
    for k in sorted(set(map(str, value)) - set(names)):
        rd.out.warn(rd.line(key), key, f"unknown key {k!r}, ignored", ", ".join(names))
    bias = value.get("bias_m", [0.0, 0.0])
    nums = [as_number(b) for b in bias] if isinstance(bias, list) and len(bias) == 2 else None
    if nums is None or any(b is None or not math.isfinite(b) for b in nums):
        rd.out.error(rd.line(key), key, f"bias_m is {describe(bias)}", "[north, east] in metres")
        return None
    noise = _number_in(
        rd, key, value.get("noise_std_m", 0.0), "noise_std_m", "metres, >= 0", lo=0.0
    )
    walk = _number_in(
        rd, key, value.get("walk_m_per_sqrt_s", 0.0), "walk_m_per_sqrt_s", "m/sqrt(s), >= 0", lo=0.0
    )
    if noise is None or walk is None:
        return None
    return NavError((float(nums[0]), float(nums[1])), noise, walk)  # type: ignore[arg-type]


def _link(rd: Reader, value: Any) -> LinkModel | None:
    """``link: {rtt_s, loss, protocol}``: the mission manager's link; None (and an error)
    if bad."""
    key = "link"
    if not isinstance(value, dict):
        rd.out.error(
            rd.line(key), key, f"is {describe(value)}", "{rtt_s: 0.2, loss: 0.0, protocol: ros}"
        )
        return None
    for k in sorted(set(map(str, value)) - {"rtt_s", "loss", "protocol"}):
        rd.out.warn(rd.line(key), key, f"unknown key {k!r}, ignored", "rtt_s, loss, protocol")
    protocol = value.get("protocol", "ros")
    if protocol not in PROTOCOLS:
        rd.out.error(rd.line(key), key, f"protocol is {describe(protocol)}", " or ".join(PROTOCOLS))
        return None
    rtt = _number_in(
        rd, key, value.get("rtt_s", 0.2), "rtt_s", "a round trip in seconds, 0..60", lo=0.0
    )
    loss = _number_in(
        rd, key, value.get("loss", 0.0), "loss", "a probability, 0 <= loss < 1", lo=0.0
    )
    if rtt is not None and rtt > 60:
        rd.out.error(rd.line(key), key, f"rtt_s is {rtt:g}", "a round trip in seconds, 0..60")
        rtt = None
    if loss is not None and loss >= 1:
        rd.out.error(rd.line(key), key, f"loss is {loss:g}", "a probability, 0 <= loss < 1")
        loss = None
    if rtt is None or loss is None:
        return None
    return LinkModel(rtt, loss, protocol)


def nav_error_claim_m(scenario: Scenario, horizon_s: float) -> float:
    """How wrong (m) the scenario's navigation may be over ``horizon_s`` (s): the bias, plus
    two standard deviations of the noise and of the random walk at that horizon."""
    nav = scenario.nav
    return (
        math.hypot(*nav.bias_ne_m)
        + 2.0 * nav.noise_std_m
        + 2.0 * nav.walk_m_per_sqrt_s * math.sqrt(max(horizon_s, 0.0))
    )


#: A scenario's launch this close (m) to the parameter file's ``launch`` agrees with it.
LAUNCH_AGREE_M = 0.5


def _launch_distance_m(start_ll_deg: tuple[float, float], params: Any) -> float:
    """Metres from ``start_ll_deg`` (lat, lon deg) to the parameter file's launch point."""
    a0, b0 = params.area.to_local(start_ll_deg)
    a1, b1 = params.area.to_local(params.launch_ll_deg)
    return math.hypot(float(a0) - float(a1), float(b0) - float(b1))


def world_warnings(scenario: Scenario, params: Any, horizon_s: float) -> list[Problem]:
    """Warnings on the parameter file (a :class:`~zenomission.params.Params`) where the
    scenario's world is worse than the planner is told: a navigation error (over
    ``horizon_s`` s) larger than ``nav_uncertainty_m`` (the vehicle may leave the area), a
    current stronger than ``max_current``, a sensor lag other than ``sensor_lag_s``
    (readings placed where the vehicle was not), a launch elsewhere than ``launch`` (an
    offset measured there would be the distance, not the navigation's)."""
    out: list[Problem] = []
    if scenario.start_ll_deg is not None and params.nav_uncertainty_m > 0:
        away = _launch_distance_m(scenario.start_ll_deg, params)
        if params.correct_launch_offset and away > LAUNCH_AGREE_M:
            lat, lon = scenario.start_ll_deg
            out.append(
                Problem(
                    params.source,
                    0,
                    "launch",
                    f"{scenario.source} launches the vehicle {away:.1f} m from the launch "
                    "point: the navigation offset measured there would be wrong by that much"
                    if at_launch(away, params.nav_uncertainty_m)
                    else f"{scenario.source} launches the vehicle {away:.1f} m from the "
                    "launch point: no navigation offset will be measured",
                    f"launch: [{lat:.9f}, {lon:.9f}]",
                    severity="warning",
                )
            )
    claim = nav_error_claim_m(scenario, horizon_s)
    if claim > params.nav_uncertainty_m + 1e-9:
        out.append(
            Problem(
                params.source,
                0,
                "nav_uncertainty_m",
                f"{params.nav_uncertainty_m:g} m is less than the navigation error of "
                f"{scenario.source} (about {claim:.1f} m over {horizon_s / 60:.0f} min): the "
                "vehicle may be that far outside the border clearance",
                f"nav_uncertainty_m: {math.ceil(claim * 10) / 10:g} or more",
                severity="warning",
            )
        )
    water = math.hypot(*scenario.current_ne_mps)
    if water > params.max_current_mps + 1e-9:
        out.append(
            Problem(
                params.source,
                0,
                "max_current",
                f"{params.max_current_mps:g} m/s is less than the current of {scenario.source} "
                f"({water:.2f} m/s): until it is measured, the vehicle may be set out of the "
                "area on a leg along the border",
                f"max_current: {math.ceil(water * 100) / 100:g} or more",
                severity="warning",
            )
        )
    if abs(scenario.lag_s - params.sensor_lag_s) > 0.25:
        out.append(
            Problem(
                params.source,
                0,
                "sensor_lag_s",
                f"is {params.sensor_lag_s:g} s but the sensor of {scenario.source} lags "
                f"{scenario.lag_s:g} s: readings are placed where the vehicle was not",
                f"sensor_lag_s: {scenario.lag_s:g}",
                severity="warning",
            )
        )
    return out


def require_scenario(path: str | Path) -> tuple[Scenario, tuple[Problem, ...]]:
    """Load a scenario or raise :class:`InputError` carrying every problem line."""
    scen, problems = load_scenario(path)
    if scen is None:
        lines = "\n".join(p.format() for p in problems if p.severity == "error")
        raise InputError(lines or f"{path}: not a usable scenario")
    return scen, problems
