"""Each command run as a user would: a subprocess, its exit status, its output files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import DATA, ROOT, free_port, run_cli

LAKE = "templates/laghetti_campo.yaml"
START = "43.70600,10.47500"


def test_version_and_help() -> None:
    proc = run_cli("--version")
    assert proc.returncode == 0 and "zenomission" in proc.stdout and "0." in proc.stdout
    for cmd in ("validate", "plan", "backup"):
        proc = run_cli(cmd, "--help")
        assert proc.returncode == 0
        assert "Example" in proc.stdout and "zenomission " + cmd in proc.stdout


def test_console_script_is_installed() -> None:
    import shutil
    import subprocess

    exe = shutil.which("zenomission")
    assert exe, "pip install . should put the zenomission command on PATH"
    proc = subprocess.run(
        [exe, "--version"], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 0


def test_validate_prints_the_summary() -> None:
    proc = run_cli("validate", LAKE)
    assert proc.returncode == 0, proc.stderr
    for word in ("area", "perimeter", "WP0-WP1", "67 rows x 95 columns", "clessidra-rombo", "min"):
        assert word in proc.stdout


def test_validate_says_how_the_vehicle_flies() -> None:
    """The envelope the stubs fly and the planner plans with, stops at waypoints included."""
    zeno = run_cli("validate", LAKE)
    sub = run_cli("validate", "tests/data/small/small_sub.yaml")
    assert zeno.returncode == 0 and sub.returncode == 0, sub.stderr
    assert "reached within 1 m" in zeno.stdout and "stops at every" not in zeno.stdout
    assert "stops at every" in sub.stdout and "0.2 m/s2" in sub.stdout


def test_usage_error_is_exit_2() -> None:
    assert run_cli("validate").returncode == 2
    assert run_cli("plan", LAKE, "--start", "north", "-o", "x.waypoints").returncode == 2
    assert run_cli("plan", LAKE, "--start", "95,10", "-o", "x.waypoints").returncode == 2
    proc = run_cli("plan", LAKE, "--start", START, "--spacing", "5", "-o", "x.waypoints")
    assert proc.returncode == 2 and "--spacing" in proc.stderr


@pytest.mark.parametrize("ext", [".yaml", ".waypoints", ".plan", ".geojson"])
def test_plan_writes_each_format(tmp_path: Path, ext: str) -> None:
    out = tmp_path / f"explore{ext}"
    proc = run_cli("plan", LAKE, "--start", START, "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert out.exists() and out.stat().st_size > 100
    assert "waypoints" in proc.stdout and "coverage" in proc.stdout and "559.3 m" in proc.stdout


def test_plan_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    out = tmp_path / "explore.waypoints"
    out.write_text("precious\n")
    proc = run_cli("plan", LAKE, "--start", START, "-o", str(out))
    assert proc.returncode == 1 and "--force" in proc.stderr and "Traceback" not in proc.stderr
    assert out.read_text() == "precious\n"
    proc = run_cli("plan", LAKE, "--start", START, "-o", str(out), "--force")
    assert proc.returncode == 0 and out.read_text().startswith("QGC WPL 110")


def test_plan_explicit_format_and_unknown_extension(tmp_path: Path) -> None:
    out = tmp_path / "mission.out"
    proc = run_cli("plan", LAKE, "--start", START, "-o", str(out))
    assert proc.returncode == 1 and "--format" in proc.stderr and not out.exists()
    proc = run_cli("plan", LAKE, "--start", START, "-o", str(out), "--format", "plan")
    assert proc.returncode == 0 and json.loads(out.read_text())["fileType"] == "Plan"


def test_plan_with_wrong_order_warns_and_plans_canonically(tmp_path: Path) -> None:
    out = tmp_path / "a.waypoints"
    ref = tmp_path / "b.waypoints"
    proc = run_cli(
        "plan", str(DATA / "bad" / "order_crossed.yaml"), "--start", START, "-o", str(out)
    )
    assert proc.returncode == 0, proc.stderr
    assert "canonical order" in proc.stderr and "warning" in proc.stderr
    assert run_cli("plan", LAKE, "--start", START, "-o", str(ref)).returncode == 0
    assert out.read_text() == ref.read_text()


def test_plan_with_a_bad_file_is_exit_1(tmp_path: Path) -> None:
    out = tmp_path / "a.waypoints"
    proc = run_cli("plan", str(DATA / "bad" / "r_zero.yaml"), "--start", START, "-o", str(out))
    assert proc.returncode == 1 and ": r: " in proc.stderr and not out.exists()


def test_plan_refuses_a_far_launch_point(tmp_path: Path) -> None:
    proc = run_cli("plan", LAKE, "--start", "10.47500,43.70600", "-o", str(tmp_path / "x.yaml"))
    assert proc.returncode == 1 and "1000 m" in proc.stderr and "Traceback" not in proc.stderr


def test_plan_transects(tmp_path: Path) -> None:
    out = tmp_path / "t.geojson"
    proc = run_cli(
        "plan", LAKE, "--start", START, "--pattern", "transects", "--spacing", "6", "-o", str(out)
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    names = [
        f["properties"]["name"] for f in doc["features"] if f["properties"]["role"] == "waypoint"
    ]
    assert names[0] == "T01" and names[-1] == "R"


def test_backup_circle_and_geojson(tmp_path: Path) -> None:
    out = tmp_path / "b.waypoints"
    proc = run_cli(
        "backup",
        LAKE,
        "--patch",
        "43.70615,10.47549,8",
        "--margin",
        "3",
        "--start",
        START,
        "-o",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "B1 B2 B3 B4 B1" in proc.stdout
    out2 = tmp_path / "b.plan"
    proc = run_cli(
        "backup",
        LAKE,
        "--patch-geojson",
        "templates/patch.geojson",
        "--margin",
        "3",
        "--start",
        START,
        "-o",
        str(out2),
    )
    assert proc.returncode == 0, proc.stderr


def test_backup_at_the_border_warns(tmp_path: Path) -> None:
    out = tmp_path / "b.yaml"
    proc = run_cli(
        "backup",
        LAKE,
        "--patch",
        "43.70640,10.47575,12",
        "--margin",
        "3",
        "--start",
        START,
        "-o",
        str(out),
    )
    assert proc.returncode == 0 and "does not fit" in proc.stderr


def test_backup_nothing_flyable_is_exit_1(tmp_path: Path) -> None:
    out = tmp_path / "b.yaml"
    proc = run_cli(
        "backup",
        LAKE,
        "--patch",
        "43.70615,10.47549,90",
        "--margin",
        "3",
        "--start",
        START,
        "-o",
        str(out),
    )
    assert proc.returncode == 1 and "Traceback" not in proc.stderr and not out.exists()
    assert "error:" in proc.stderr


def test_backup_needs_exactly_one_patch(tmp_path: Path) -> None:
    proc = run_cli(
        "backup", LAKE, "--margin", "3", "--start", START, "-o", str(tmp_path / "b.yaml")
    )
    assert proc.returncode == 2


@pytest.mark.parametrize(
    "content",
    [
        "not json",
        '{"type": "Point", "coordinates": [10.4755, 43.7061]}',
        '{"type": "Polygon", "coordinates": [["x"]]}',
    ],
)
def test_backup_bad_geojson_is_exit_1(tmp_path: Path, content: str) -> None:
    bad = tmp_path / "patch.geojson"
    bad.write_text(content)
    proc = run_cli(
        "backup",
        LAKE,
        "--patch-geojson",
        str(bad),
        "--margin",
        "3",
        "--start",
        START,
        "-o",
        str(tmp_path / "b.yaml"),
    )
    assert proc.returncode == 1 and str(bad) in proc.stderr and "Traceback" not in proc.stderr


def test_no_colour_when_not_a_terminal() -> None:
    proc = run_cli("validate", str(DATA / "bad" / "r_zero.yaml"))
    assert "\x1b[" not in proc.stderr and "\x1b[" not in proc.stdout


def test_readme_first_command_runs(tmp_path: Path) -> None:
    """The README's first command, minus the install, from a copy of the templates."""
    readme = (ROOT / "README.md").read_text()
    first = next(ln for ln in readme.splitlines() if ln.startswith("pip install . &&"))
    steps = first.split(" && ")[1:]
    for step in steps:
        args = step.split()
        assert args[0] == "zenomission"
        proc = run_cli(
            *[a.replace("explore.waypoints", str(tmp_path / "explore.waypoints")) for a in args[1:]]
        )
        assert proc.returncode == 0, proc.stderr


def test_sitl_ros_says_which_mavlink_options_it_ignores() -> None:
    """With --ros, --listen and --sysid mean nothing: said, not silently dropped (then exit 1:
    no master answers on this free port, or no ROS here)."""
    proc = run_cli(
        "sitl",
        "--ros",
        LAKE,
        "--scenario",
        "templates/scenarios/round.yaml",
        "--listen",
        "udpin:127.0.0.1:14999",
        "--sysid",
        "3",
        "--master",
        f"http://127.0.0.1:{free_port('tcp')}",
    )
    assert proc.returncode == 1
    assert "warning: --listen, --sysid: MAVLink options, ignored with --ros" in proc.stderr
    assert "Traceback" not in proc.stderr
