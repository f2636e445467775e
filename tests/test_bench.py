"""bench: one whole mission per family on the lake (robust tracker), and determinism."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import pytest
from shapely.geometry import Polygon

from conftest import run_cli
from zenomission.bench.families import FAMILIES, WATER_FAMILIES, write_suite
from zenomission.bench.runner import run_mission, told
from zenomission.params import load_params
from zenomission.planning.robust import RobustTracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import summary


@pytest.fixture(scope="module")
def lake_suite(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[Path, Path]]:
    pairs = write_suite(tmp_path_factory.mktemp("suite"), FAMILIES, seeds=1)
    return [(p, s) for p, s in pairs if p.name.startswith("lake")]


@pytest.mark.parametrize("family", FAMILIES)
def test_a_whole_mission_per_family(lake_suite: list[tuple[Path, Path]], family: str) -> None:
    (params, scen), *_ = [(p, s) for p, s in lake_suite if s.stem.startswith(family + "_")]
    row = run_mission(str(params), str(scen), "robust")
    assert row["completed"], row
    assert row["return_reached"] and row["time_outside_area_s"] == 0
    if family != "none":
        assert row["coverage"] >= 0.95 and row["mean_distance_m"] <= 2.0


def test_suite_generation_is_deterministic(tmp_path: Path) -> None:
    a = write_suite(tmp_path / "a", ("round", "two"), seeds=2)
    b = write_suite(tmp_path / "b", ("round", "two"), seeds=2)
    assert [s.read_text() for _, s in a] == [s.read_text() for _, s in b]
    assert len({p.name for p, _ in a}) == 3  # three work areas


def test_bench_is_deterministic_whatever_the_workers(tmp_path: Path) -> None:
    outs = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        proc = run_cli(
            "bench",
            "--families",
            "round",
            "--seeds",
            "1",
            "--trackers",
            "robust,seed",
            "--workers",
            workers,
            "--no-examples",
            "-o",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        outs.append((out / "missions.csv").read_text())
        report = (out / "report.md").read_text()
        assert "| round | robust |" in report and "completion >= 95 %" in report
    assert outs[0] == outs[1]
    assert outs[0].count("\n") == 1 + 3 * 2  # header + areas x trackers


def test_bench_draws_its_examples_while_the_missions_run(tmp_path: Path) -> None:
    outs = {}
    for flag in ("--examples", "--no-examples"):
        out = tmp_path / flag
        args = ["--families", "round,none", "--seeds", "1", "--trackers", "robust", flag]
        proc = run_cli("bench", *args, "-o", str(out))
        assert proc.returncode == 0, proc.stderr
        outs[flag] = out
    png = (outs["--examples"] / "examples.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    assert not (outs["--no-examples"] / "examples.png").exists()
    for name in ("missions.csv", "report.md"):  # drawing beside them changes no mission
        assert (outs["--examples"] / name).read_text() == (outs["--no-examples"] / name).read_text()


def test_a_bench_that_fails_stops_drawing_its_examples(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The examples are drawn in a process of their own while the missions run; when the
    missions fail, that process is stopped, not waited for."""
    import multiprocessing

    from click.testing import CliRunner

    import zenomission.bench.execute
    from zenomission.cli import cli
    from zenomission.errors import ZenoError

    def fail(*args: object, **kwargs: object) -> None:
        assert multiprocessing.active_children()  # the drawing has begun
        raise ZenoError("the missions failed")

    monkeypatch.setattr(zenomission.bench.execute, "run_local", fail)
    args = ["bench", "--families", "round", "--seeds", "1", "-o", str(tmp_path / "out")]
    result = CliRunner().invoke(cli, args)
    assert isinstance(result.exception, ZenoError), result.output
    assert multiprocessing.active_children() == []
    assert not (tmp_path / "out" / "examples.png").exists()


@pytest.mark.parametrize("family", WATER_FAMILIES)
def test_the_real_water_families_are_what_they_say_and_fly(tmp_path: Path, family: str) -> None:
    pairs = write_suite(tmp_path, (family,), seeds=1)
    params, path = next((p, s) for p, s in pairs if p.name.startswith("lake"))
    scen, _ = require_scenario(path)
    if family == "current":
        assert 0.05 <= math.hypot(*scen.current_ne_mps) <= 0.15
    elif family == "nav":
        assert 0.5 <= math.hypot(*scen.nav.bias_ne_m) <= 2.0 and scen.nav.noise_std_m > 0
    elif family == "lag":
        assert 1.0 <= scen.lag_s <= 2.0 and scen.dropout == 0.01
    else:
        (poly,) = scen.polygons
        shape = Polygon([(lon, lat) for lat, lon in poly.vertices_ll_deg])
        assert shape.is_valid and shape.area < 0.9 * shape.convex_hull.area  # bays
    lake = load_params(params).params
    assert lake is not None
    # 10 minutes (the time budget brings the vehicle home in them), told as the bench
    # tells the planner, scored on the true path.
    doc = summary(simulate(told(lake, scen, 600), scen, RobustTracker(), max_time_s=600))
    assert doc["finished"] and doc["duration_s"] <= 600.0
    # Home where it believes the recovery point is: a navigation bias away from it.
    assert doc["score"]["final_distance_to_recovery_m"] <= 3.0 + math.hypot(*scen.nav.bias_ne_m)
    assert doc["score"]["max_outside_m"] <= 0.5
    if doc["circumnavigation"]["completed"]:
        # A navigation bias is invisible to the planner, and harmless: the vehicle steers by
        # the position it reports, so the field the planner maps moves with its track.
        assert doc["score"]["max_intrusion_m"] <= 1.0
        assert doc["patches"] and doc["score"]["patches"][0]["iou"] >= 0.5


def _dies_on(
    params: str, scenario: str, tracker: str, exploration: str | None, autopilot: str
) -> dict[str, str]:
    """A mission whose process is killed: always for a scenario named 'kills', the first
    time for one named 'flaky' (a marker file next to it says it was tried)."""
    path = Path(scenario)
    if path.name == "kills":
        os._exit(9)
    if path.name == "flaky":
        marker = path.with_suffix(".tried")
        if not marker.exists():
            marker.write_text("1")
            os._exit(9)
    return {"scenario": path.name}


def test_a_process_killed_mid_run_has_its_missions_run_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The system kills a process (out of memory): the missions not done run again; a
    mission that kills every process it runs in is named, with what was done."""
    from zenomission.bench import execute
    from zenomission.errors import ZenoError

    monkeypatch.setattr(execute, "run_mission", _dies_on)
    jobs = [
        ("p", str(tmp_path / name), "robust", None, "zeno") for name in ("a", "flaky", "b", "c")
    ]
    rows = execute.run_local(jobs, 2)
    assert [r["scenario"] for r in rows] == ["a", "flaky", "b", "c"]
    jobs.insert(2, ("p", str(tmp_path / "kills"), "robust", None, "zeno"))
    with pytest.raises(ZenoError, match=r"kills \(robust\): the process running this mission died"):
        execute.run_local(jobs, 2)


def test_bench_flies_its_missions_on_ardupilot_when_asked(tmp_path: Path) -> None:
    """``--autopilot ardupilot``: the same suite on the simulator's ArduPilot (GUIDED round
    the patch, no stops), said in the report; the missions differ from Zeno's."""
    rows = {}
    for autopilot in ("zeno", "ardupilot"):
        out = tmp_path / autopilot
        proc = run_cli(
            "bench",
            "--families",
            "round",
            "--seeds",
            "1",
            "--trackers",
            "robust",
            "--autopilot",
            autopilot,
            "--no-examples",
            "-o",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        report = (out / "report.md").read_text()
        assert ("Every mission flown on `--autopilot ardupilot`." in report) == (
            autopilot == "ardupilot"
        )
        with (out / "missions.csv").open() as f:
            rows[autopilot] = list(csv.DictReader(f))
    assert all(r["completed"] == "True" for r in rows["ardupilot"])
    assert [r["mission_time_s"] for r in rows["zeno"]] != [
        r["mission_time_s"] for r in rows["ardupilot"]
    ]
