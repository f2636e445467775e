"""Parameter files: the seed's listing loads verbatim; every bad file is a clear exit 1."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from conftest import DATA, ROOT, TEMPLATE, run_cli
from zenomission.params import ORDER_CODE, Params, load_params

#: bad file -> the key its message must name
BAD_FILES = {
    "missing_wp3.yaml": "WP3",
    "extra_wp4.yaml": "WP4",
    "r_zero.yaml": "r",
    "r_nan.yaml": "r",
    "size_even.yaml": "size",
    "soglia_percent.yaml": "soglia",
    "approach_above_soglia.yaml": "sogliaAvvicinamento",
    "frequency_negative.yaml": "frequency",
    "frequency_text.yaml": "frequency",
    "std_negative.yaml": "std_perc",
    "cells_zero.yaml": "dimensioni_celle",
    "latitude_range.yaml": "WP1",
    "order_crossed.yaml": "WP0..WP3",
    "order_clockwise.yaml": "WP0..WP3",
    "order_wp0_not_east.yaml": "WP0..WP3",
    "duplicate_vertex.yaml": "WP3",
    "too_far.yaml": "WP2",
    "not_convex.yaml": "WP0..WP3",
    "python_tag.yaml": "r",
    "duplicate_key.yaml": "r",
    "syntax_error.yaml": "(file)",
    "empty.yaml": "(file)",
    "binary.yaml": "(file)",
    "a_list.yaml": "(file)",
    "vertex_one_number.yaml": "WP0",
    "speed_zero.yaml": "speed",
    "control_mode_bad.yaml": "control_mode",
    "recovery_outside.yaml": "recovery",
    "clearance_too_large.yaml": "border_clearance",
    "turn_rate_zero.yaml": "turn_rate_deg_s",
    "nav_uncertainty_negative.yaml": "nav_uncertainty_m",
    "max_current_negative.yaml": "max_current",
    "max_mission_short.yaml": "max_mission_s",
    "accel_text.yaml": "accel_mps2",
    "tracking_faster.yaml": "tracking_speed",
    "waypoint_stop_text.yaml": "waypoint_stop",
}


def test_every_bad_file_is_listed() -> None:
    on_disk = {p.name for p in (DATA / "bad").glob("*.yaml")}
    assert on_disk == set(BAD_FILES)
    assert len(BAD_FILES) >= 15


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_file_exit_1_names_the_key_no_traceback(name: str) -> None:
    path = f"tests/data/bad/{name}"
    proc = run_cli("validate", path)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    key = BAD_FILES[name]
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith(path)]
    assert any(f": {key}: " in ln for ln in lines), proc.stderr


def test_line_numbers_point_at_the_key() -> None:
    result = load_params(DATA / "bad" / "size_even.yaml")
    (problem,) = result.errors()
    assert problem.line == 9 and problem.key == "size"
    assert problem.format().startswith(f"{DATA / 'bad' / 'size_even.yaml'}:9: size: ")


def test_python_tag_is_never_constructed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    bad = tmp_path / "evil.yaml"
    text = TEMPLATE.read_text().replace(
        "r : 3", f'r : !!python/object/apply:os.system ["touch {marker}"]'
    )
    bad.write_text(text)
    result = load_params(bad)
    assert result.params is None
    assert not marker.exists()
    assert any("!!python/object/apply:os.system" in p.message for p in result.errors())


def test_the_seed_listing_loads_verbatim(lake) -> None:  # type: ignore[no-untyped-def]
    result = load_params(TEMPLATE)
    assert result.problems == ()
    assert lake.window_cells == 7 and lake.radius_m == 3 and lake.soglia == 0.6
    assert lake.soglia_avvicinamento == 0.4 and lake.frequency_hz == 10 and lake.std_perc == 0.0026
    assert lake.cell_m == (1.0, 1.0)
    assert lake.vertices_ll_deg[0] == (43.706144064520120, 10.476042510093047)
    # Optional keys take their documented defaults.
    assert (lake.speed_mps, lake.depth_m, lake.control_mode, lake.altitude_m) == (
        0.5,
        0.0,
        "depth",
        0.0,
    )
    assert lake.recovery_ll_deg == lake.vertices_ll_deg[0] and lake.border_clearance_m == 1.0
    assert " : " in TEMPLATE.read_text()  # the spaces before colons are kept


def test_commented_template_is_valid() -> None:
    result = load_params(ROOT / "templates" / "params_template.yaml")
    assert result.problems == () and result.params is not None


def test_unknown_key_is_a_warning_with_a_suggestion(tmp_path: Path) -> None:
    path = tmp_path / "typo.yaml"
    path.write_text(TEMPLATE.read_text() + "sped: 0.7\n")
    result = load_params(path)
    assert result.params is not None
    (warning,) = result.warnings()
    assert warning.key == "sped" and "did you mean 'speed'" in warning.expected
    proc = run_cli("validate", str(path))
    assert proc.returncode == 0
    assert f"{path}:24: sped: warning: unknown key" in proc.stderr


def test_exponent_without_dot_is_a_number(tmp_path: Path) -> None:
    path = tmp_path / "exp.yaml"
    path.write_text(TEMPLATE.read_text().replace("std_perc: 0.0026", "std_perc: 26e-4"))
    params = load_params(path).params
    assert params is not None and params.std_perc == pytest.approx(0.0026)


def test_wrong_order_is_an_error_with_a_paste_ready_fix() -> None:
    result = load_params(DATA / "bad" / "order_crossed.yaml")
    (problem,) = result.errors()
    assert problem.code == ORDER_CODE
    assert "crosses itself" in problem.message
    fixed = TEMPLATE.read_text().split("WP0:")[0] + problem.fix + "\n"
    assert result.params is not None  # usable by plan, in canonical order
    assert result.params.vertices_ll_deg == load_params(TEMPLATE).params.vertices_ll_deg  # type: ignore[union-attr]
    assert "WP0: [43.70614406452012, 10.476042510093047]" in fixed


def test_validate_json() -> None:
    proc = run_cli("validate", "templates/laghetti_campo.yaml", "--json")
    assert proc.returncode == 0
    doc = json.loads(proc.stdout)
    assert doc["ok"] is True and doc["problems"] == []
    assert doc["figures"]["grid_rows"] == 67 and doc["figures"]["grid_columns"] == 95
    lo, hi = doc["figures"]["exploration_length_m"]
    assert 450 < lo <= hi < 600
    bad = run_cli("validate", "tests/data/bad/order_clockwise.yaml", "--json")
    assert bad.returncode == 1
    doc = json.loads(bad.stdout)
    assert doc["ok"] is False and doc["problems"][0]["code"] == ORDER_CODE
    assert doc["problems"][0]["fix"].startswith("WP0: [43.70614406452012")


def test_missing_file_and_folder() -> None:
    proc = run_cli("validate", "no/such/file.yaml")
    assert proc.returncode == 1 and "no such file" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_cli("validate", "templates")
    assert proc.returncode in (1, 2) and "Traceback" not in proc.stderr


def test_validate_warns_when_the_scenario_navigation_is_worse_than_the_clearance_allows(
    tmp_path: Path,
) -> None:
    scen = tmp_path / "gps.yaml"
    scen.write_text(
        "seed: 1\npatches: []\nnav: {bias_m: [2.0, -1.0], noise_std_m: 0.5}\nsensor: {lag_s: 1.5}\n"
        "current: [0.03, -0.04]\n"
    )
    proc = run_cli("validate", "templates/laghetti_campo.yaml", "--scenario", str(scen))
    assert proc.returncode == 0, proc.stderr
    assert "nav_uncertainty_m: warning: 0 m is less than the navigation error" in proc.stderr
    assert "nav_uncertainty_m: 3.3 or more" in proc.stderr  # 2.24 + 2 x 0.5
    assert "sensor_lag_s: warning: is 0 s but the sensor" in proc.stderr
    assert "max_current: warning: 0 m/s is less than the current" in proc.stderr
    assert "max_current: 0.05 or more" in proc.stderr
    params = tmp_path / "p.yaml"
    params.write_text(
        (ROOT / "templates/laghetti_campo.yaml").read_text()
        + "nav_uncertainty_m: 3.5\nsensor_lag_s: 1.5\nmax_current: 0.05\n"
    )
    ok = run_cli("validate", str(params), "--scenario", str(scen))
    assert ok.returncode == 0 and "nav_uncertainty_m" not in ok.stderr, ok.stderr
    assert "max_current" not in ok.stderr, ok.stderr
    broken = tmp_path / "broken.yaml"
    broken.write_text("seed: -1\npatches: []\n")
    bad = run_cli("validate", str(params), "--scenario", str(broken))
    assert bad.returncode == 1 and f"{broken}:1: seed:" in bad.stderr, bad.stderr


def test_the_envelope_and_the_navigation_uncertainty_are_typed_params() -> None:
    params = load_params(ROOT / "templates/laghetti_campo.yaml").params
    assert params is not None
    assert (params.nav_uncertainty_m, params.turn_rate_deg_s, params.accel_mps2) == (
        0.0,
        20.0,
        0.25,
    )
    assert params.max_mission_s is None and params.clearance_m == params.border_clearance_m
    assert abs(params.turn_radius_m - 0.5 / math.radians(20.0)) < 1e-12


def test_a_fast_vehicle_goes_round_patches_at_the_speed_it_turns_within_zenos_radius(
    lake: Params,
) -> None:
    # Zeno: 0.5 m/s at 20 deg/s, round patches at its cruise speed.
    assert lake.contour_speed_mps == lake.speed_mps == 0.5
    boat = dataclasses.replace(lake, speed_mps=1.5)
    assert boat.contour_speed_mps == pytest.approx(0.5)
    agile = dataclasses.replace(boat, turn_rate_deg_s=60.0)
    assert agile.contour_speed_mps == pytest.approx(1.5)
    told = dataclasses.replace(boat, tracking_speed_mps=0.8)
    assert told.contour_speed_mps == 0.8
