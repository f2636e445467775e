"""Exporters: golden files, format rules, and pymavlink reading what we write.

Regenerate the golden files after an intended change with
``ZENOMISSION_UPDATE_GOLDEN=1 python -m pytest tests/test_export.py``.
"""

from __future__ import annotations

import itertools
import json
import os
from pathlib import Path

import pytest
import yaml
from pymavlink import mavwp

from zenomission.errors import InputError
from zenomission.export import FORMATS, format_for
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns import plan_exploration
from zenomission.patterns.backup import backup, patch_from_circle

GOLDEN = Path(__file__).resolve().parent / "golden"
START = (43.70600, 10.47500)


def missions(lake: Params) -> dict[str, Mission]:
    patch = patch_from_circle(lake, (43.70615, 10.47549), 8.0)
    return {
        "transects": plan_exploration("transects", lake, START, spacing_m=7),
        "backup": backup(lake, START, patch, 3.0),
        "clessidra": plan_exploration("clessidra-rombo", lake, START),
    }


@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize("which", ["transects", "backup", "clessidra"])
def test_golden(lake: Params, fmt: str, which: str) -> None:
    exporter = FORMATS[fmt]
    text = exporter.render(missions(lake)[which])
    path = GOLDEN / f"{which}{exporter.extensions[0]}"
    if os.environ.get("ZENOMISSION_UPDATE_GOLDEN"):
        path.write_text(text)
    assert text == path.read_text(), f"{path} differs (see the module docstring to regenerate)"


def test_wpl_form_and_pymavlink_loads_it(lake: Params, tmp_path: Path) -> None:
    for name, mission in missions(lake).items():
        text = FORMATS["waypoints"].render(mission)
        assert text.startswith("QGC WPL 110\n") and "\r" not in text and "#" not in text
        lines = text.splitlines()[1:]
        for ln in lines:
            fields = ln.split("\t")
            assert len(fields) == 12 and not ln.endswith("\t") and " " not in ln
            assert len(fields[8].split(".")[1]) >= 8 and len(fields[9].split(".")[1]) >= 8
            if fields[3] == "16" and fields[2] == "3":
                assert float(fields[10]) <= 0.0  # never positive altitude underwater
        path = tmp_path / f"{name}.waypoints"
        path.write_text(text)
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(path)) == len(mission.waypoints) + 2
        home = loader.wp(0)
        assert (home.frame, home.command) == (0, 16)
        assert (home.x, home.y) == pytest.approx(mission.home_ll_deg, abs=1e-9)
        assert loader.wp(1).command == 178 and loader.wp(1).param2 == mission.speed_mps
        for i, w in enumerate(mission.waypoints, start=2):
            item = loader.wp(i)
            assert (item.command, item.frame) == (16, 3)
            assert item.x == pytest.approx(w.lat_deg, abs=1e-9) and item.y == pytest.approx(
                w.lon_deg, abs=1e-9
            )
            assert item.z == pytest.approx(-w.depth_m)


def test_pymavlink_loads_every_reference_plan() -> None:
    ref = Path(__file__).resolve().parent.parent / "plans"
    files = sorted(ref.glob("*.waypoints")) + sorted(GOLDEN.glob("*.waypoints"))
    assert len(files) >= 6
    for path in files:
        loader = mavwp.MAVWPLoader()
        count = loader.load(str(path))
        rows = path.read_text().splitlines()[1:]
        assert count == len(rows)
        for i, row in enumerate(rows):
            fields = row.split("\t")
            item = loader.wp(i)
            assert item.x == pytest.approx(float(fields[8]), abs=1e-9)
            assert item.y == pytest.approx(float(fields[9]), abs=1e-9)


def test_depth_is_negative_altitude(lake: Params) -> None:
    from dataclasses import replace

    deep = replace(missions(lake)["clessidra"])
    deep = Mission(
        deep.pattern,
        tuple(replace(w, depth_m=2.5) for w in deep.waypoints),
        deep.home_ll_deg,
        deep.recovery_ll_deg,
        deep.fence_ll_deg,
    )
    wpl = FORMATS["waypoints"].render(deep).splitlines()
    assert wpl[3].split("\t")[10] == "-2.500000"
    plan = json.loads(FORMATS["plan"].render(deep))
    assert plan["mission"]["items"][1]["params"][6] == -2.5


def test_plan_structure(lake: Params) -> None:
    mission = missions(lake)["backup"]
    doc = json.loads(FORMATS["plan"].render(mission))
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and "groundStation" in doc
    m = doc["mission"]
    assert m["version"] == 2 and m["vehicleType"] == 12 and m["firmwareType"] == 3
    assert m["cruiseSpeed"] == 0.5 and m["plannedHomePosition"] == [*mission.home_ll_deg, 0]
    for item in m["items"]:
        assert item["type"] == "SimpleItem" and len(item["params"]) == 7
        assert isinstance(item["autoContinue"], bool)
        assert ("AltitudeMode" in item) == ("Altitude" in item) == ("AMSLAltAboveTerrain" in item)
    fence = doc["geoFence"]
    assert fence["version"] == 2 and fence["polygons"][0]["inclusion"] is True
    assert fence["polygons"][0]["version"] == 1
    assert fence["polygons"][0]["polygon"] == [list(v) for v in lake.vertices_ll_deg]
    assert doc["rallyPoints"] == {"version": 2, "points": [[*lake.recovery_ll_deg, 0]]}


def test_geojson_is_lon_lat_closed_ccw(lake: Params) -> None:
    mission = missions(lake)["clessidra"]
    doc = json.loads(FORMATS["geojson"].render(mission))
    assert doc["type"] == "FeatureCollection"
    by_role: dict[str, list[dict]] = {}
    for f in doc["features"]:
        by_role.setdefault(f["properties"]["role"], []).append(f)
    ring = by_role["work_area"][0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == 5
    assert ring[0] == [lake.vertices_ll_deg[0][1], lake.vertices_ll_deg[0][0]]  # [lon, lat]
    area2 = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in itertools.pairwise(ring))
    assert area2 > 0  # counter-clockwise in (lon, lat)
    points = by_role["waypoint"]
    assert [p["properties"]["name"] for p in points] == [w.name for w in mission.waypoints]
    assert points[0]["properties"] == {
        "role": "waypoint",
        "index": 0,
        "name": "V2",
        "speed": 0.5,
        "depth": 0.0,
    }
    assert len(by_role["path"][0]["geometry"]["coordinates"]) == 9
    assert by_role["recovery"][0]["geometry"]["coordinates"] == [
        lake.recovery_ll_deg[1],
        lake.recovery_ll_deg[0],
    ]


def test_waypointlist_yaml_layout(lake: Params) -> None:
    mission = missions(lake)["clessidra"]
    doc = yaml.safe_load(FORMATS["yaml"].render(mission))
    first = doc["waypoint_list"][0]
    assert set(first) == {"position", "speed", "control_mode", "altitude"}
    assert set(first["position"]) == {"latitude", "longitude", "depth"}
    assert first["position"]["latitude"] == mission.waypoints[0].lat_deg
    assert len(doc["waypoint_list"]) == 9


def test_format_from_extension() -> None:
    assert format_for("a.waypoints").name == "waypoints"
    assert format_for("a.PLAN").name == "plan"
    assert format_for("a.geojson").name == "geojson"
    assert format_for("a.yml").name == "yaml"
    assert format_for("a.out", "plan").name == "plan"
    with pytest.raises(InputError, match="cannot tell the format"):
        format_for("a.out")
