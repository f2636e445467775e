"""Operator experience: pictures, show, init from other tools' polygons, convert, estimates."""

from __future__ import annotations

import itertools
import json
import struct
from pathlib import Path

import pytest

from conftest import DATA, ROOT, run_cli
from zenomission.estimate import estimate_duration_s
from zenomission.export import FORMATS
from zenomission.export.readers import read_plan
from zenomission.geo import distance_m

LAKE = "templates/laghetti_campo.yaml"
START = "43.70600,10.47500"
FOREIGN = DATA / "foreign"


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 30_000
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize(
    "args",
    [
        ["validate", LAKE],
        ["validate", "tests/data/bad/order_crossed.yaml"],
        ["plan", LAKE, "--start", START, "-o", "{tmp}/p.waypoints"],
        ["plan", LAKE, "--start", START, "--pattern", "transects", "-o", "{tmp}/t.geojson"],
        [
            "backup",
            LAKE,
            "--patch",
            "43.70615,10.47549,8",
            "--margin",
            "3",
            "--start",
            START,
            "-o",
            "{tmp}/b.plan",
        ],
    ],
)
def test_plot_option_draws_a_picture(tmp_path: Path, args: list[str]) -> None:
    png = tmp_path / "pic.png"
    proc = run_cli(*[a.format(tmp=tmp_path) for a in args], "--plot", str(png))
    assert proc.returncode in (0, 1) and "Traceback" not in proc.stderr
    assert png_size(png) == (1200, 1000)


def test_show_draws_ours_and_foreign_files(tmp_path: Path) -> None:
    for src in [
        *sorted((ROOT / "plans").glob("*_V2.*")),
        FOREIGN / "qgis_line.geojson",
        FOREIGN / "mission_planner.waypoints",
    ]:
        png = tmp_path / f"{src.name}.png"
        proc = run_cli("show", str(src), "-o", str(png))
        assert proc.returncode == 0, proc.stderr
        assert (
            "waypoints" in proc.stdout
            and "depth range" in proc.stdout
            and "path length" in proc.stdout
        )
        assert png_size(png) == (1200, 1000)


@pytest.mark.parametrize("bad", ["survey.plan", "short_line.waypoints", "bad_header.waypoints"])
def test_malformed_or_unsupported_files_are_refused_cleanly(tmp_path: Path, bad: str) -> None:
    proc = run_cli("show", str(FOREIGN / bad))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr and bad in proc.stderr
    proc = run_cli("convert", str(FOREIGN / bad), str(tmp_path / "out.yaml"))
    assert proc.returncode == 1 and not (tmp_path / "out.yaml").exists()


def test_survey_item_is_refused_with_the_reason() -> None:
    proc = run_cli("show", str(FOREIGN / "survey.plan"))
    assert "survey" in proc.stderr and "expand it" in proc.stderr


def test_mission_planner_file_reads_depth_and_warns_about_other_commands() -> None:
    mission, warnings = read_plan(FOREIGN / "mission_planner.waypoints")
    assert len(mission.waypoints) == 1 and mission.waypoints[0].depth_m == 2.0
    assert any("MAV_CMD 22" in w for w in warnings)


@pytest.mark.parametrize(("a", "b"), list(itertools.permutations(sorted(FORMATS), 2)))
def test_round_trips_keep_waypoints_speed_and_depth(tmp_path: Path, a: str, b: str) -> None:
    """zenomission -> X -> zenomission for every ordered pair of formats."""
    src = ROOT / "plans" / f"laghetti_campo_from_V1{FORMATS[a].extensions[0]}"
    original, _ = read_plan(src)
    mid = tmp_path / f"mid{FORMATS[b].extensions[0]}"
    back = tmp_path / f"back{FORMATS[a].extensions[0]}"
    assert run_cli("convert", str(src), str(mid)).returncode == 0
    proc = run_cli("convert", str(mid), str(back))
    assert proc.returncode == 0, proc.stderr
    again, _ = read_plan(back)
    assert len(again.waypoints) == len(original.waypoints)
    for w0, w1 in zip(original.waypoints, again.waypoints, strict=True):
        assert distance_m(w0.ll, w1.ll) < 0.01
        assert w1.speed_mps == w0.speed_mps and abs(w1.depth_m - w0.depth_m) < 1e-6


def test_convert_warns_what_cannot_be_carried(tmp_path: Path) -> None:
    proc = run_cli("convert", "plans/laghetti_campo_from_V0.plan", str(tmp_path / "x.waypoints"))
    assert proc.returncode == 0 and "no geofence" in proc.stderr
    proc = run_cli("convert", "plans/laghetti_campo_from_V0.plan", str(tmp_path / "x.waypoints"))
    assert proc.returncode == 1 and "--force" in proc.stderr


KML = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark><name>lake</name><Polygon><outerBoundaryIs>
<LinearRing><coordinates>10.474939590251552,43.70610819447078,0 10.475719979341854,43.705697317829156,0
10.476042510093047,43.70614406452012,0 10.475253099163552,43.706683743126035,0 10.474939590251552,43.70610819447078,0
</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></Document></kml>
"""
EVIL_KML = """<?xml version="1.0"?>
<!DOCTYPE kml [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<kml><Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>&xxe;</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></kml>
"""


def _geojson(coords: list[list[float]]) -> str:
    return json.dumps(
        {
            "type": "Feature",
            "properties": {},
            "geometry": {"type": "Polygon", "coordinates": [coords]},
        }
    )


LAKE_LONLAT = [
    [10.474939590251552, 43.70610819447078],
    [10.475253099163552, 43.706683743126035],
    [10.476042510093047, 43.70614406452012],
    [10.475719979341854, 43.705697317829156],
]


@pytest.mark.parametrize("kind", ["geojson", "kml", "plan"])
def test_init_from_other_tools(tmp_path: Path, kind: str) -> None:
    src = tmp_path / f"area.{kind}"
    if kind == "geojson":
        src.write_text(_geojson([*LAKE_LONLAT, LAKE_LONLAT[0]]))
    elif kind == "kml":
        src.write_text(KML)
    else:
        src = ROOT / "plans" / "laghetti_campo_from_V3.plan"
    out = tmp_path / "new.yaml"
    proc = run_cli("init", "--from", str(src), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert "# --- grid and mapping" in text and "border_clearance:" in text  # every key, commented
    assert run_cli("validate", str(out)).returncode == 0  # canonical order, whatever the source's
    assert "WP0: [43.70614406452012, 10.476042510093047]" in text


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (_geojson([*LAKE_LONLAT, [10.4753, 43.7058], LAKE_LONLAT[0]]), "5 vertices (convex)"),
        (
            _geojson(
                [LAKE_LONLAT[0], LAKE_LONLAT[2], LAKE_LONLAT[1], [10.4755, 43.7062], LAKE_LONLAT[0]]
            ),
            "not convex",
        ),
        (_geojson([*LAKE_LONLAT[:3], LAKE_LONLAT[0]]), "3 vertices"),
        ("{not json", "not valid JSON"),
    ],
)
def test_init_refuses_what_is_not_a_convex_quadrilateral(
    tmp_path: Path, content: str, expected: str
) -> None:
    src = tmp_path / "area.geojson"
    src.write_text(content)
    out = tmp_path / "new.yaml"
    proc = run_cli("init", "--from", str(src), "-o", str(out))
    assert proc.returncode == 1 and expected in proc.stderr and not out.exists()
    assert "Traceback" not in proc.stderr
    if "convex)" in expected:
        assert "largest four-vertex simplification" in proc.stderr and "not applied" in proc.stderr


def test_init_never_resolves_external_entities(tmp_path: Path) -> None:
    src = tmp_path / "evil.kml"
    src.write_text(EVIL_KML)
    proc = run_cli("init", "--from", str(src), "-o", str(tmp_path / "x.yaml"))
    assert (
        proc.returncode == 1
        and "root:" not in proc.stderr + proc.stdout
        and "Traceback" not in proc.stderr
    )


@pytest.mark.parametrize(
    "args",
    [
        ["plan", LAKE, "--start", START, "-o", "{tmp}/m.waypoints"],
        ["plan", LAKE, "--start", START, "--pattern", "transects", "-o", "{tmp}/m.waypoints"],
        [
            "plan",
            LAKE,
            "--start",
            START,
            "--pattern",
            "transects",
            "--spacing",
            "12",
            "-o",
            "{tmp}/m.waypoints",
        ],
        [
            "backup",
            LAKE,
            "--patch",
            "43.70615,10.47549,8",
            "--margin",
            "3",
            "--start",
            START,
            "-o",
            "{tmp}/m.waypoints",
        ],
    ],
)
def test_time_estimate_within_5_percent_of_the_simulated_mission(
    tmp_path: Path, args: list[str]
) -> None:
    assert run_cli(*[a.format(tmp=tmp_path) for a in args]).returncode == 0
    plan = tmp_path / "m.waypoints"
    mission, _ = read_plan(plan)
    estimate = estimate_duration_s(mission)
    summary = tmp_path / "s.json"
    proc = run_cli(
        "simulate",
        LAKE,
        "--scenario",
        "templates/scenarios/none.yaml",
        "--mission",
        str(plan),
        "--log",
        str(tmp_path / "l.jsonl"),
        "--summary",
        str(summary),
    )
    assert proc.returncode == 0, proc.stderr
    simulated = json.loads(summary.read_text())["duration_s"]
    assert abs(estimate - simulated) <= 0.05 * simulated
    assert estimate > mission.duration_s()  # turns and acceleration cost time
