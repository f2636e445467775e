"""ROS 1: ``zenomission ros`` against ``zenomission sitl --ros``, a report-style node flying
the stub, rostopic and rosbag on the run. roscore is started here on a free loopback port
and stopped here. Without Debian's ROS packages these tests are skipped (outside CI);
with ZENOMISSION_REQUIRE_ROS=1 (set by .ci/run) a missing ROS fails them instead."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import AbstractContextManager
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, background, free_port, phases_of, run_cli, simulated_log, stop
from zenomission.geo import distance_m
from zenomission.ros.env import RosUnavailable, check_master, ros_available

LAKE = "templates/laghetti_campo.yaml"
ROUND = "templates/scenarios/round.yaml"

_missing = ros_available()
if _missing and not os.environ.get("ZENOMISSION_REQUIRE_ROS"):
    pytestmark = pytest.mark.skip(reason=f"ROS 1 not available: {_missing}")


def _ros_env(tmp: Path, uri: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        ROS_MASTER_URI=uri,
        ROS_IP="127.0.0.1",
        ROS_HOME=str(tmp / "ros-home"),
        ROS_LOG_DIR=str(tmp / "ros-log"),
        COLUMNS="120",
    )
    env.pop("ZENOMISSION_DEBUG", None)
    return env


@pytest.fixture()
def master(tmp_path: Path) -> Iterator[tuple[str, dict[str, str]]]:
    """roscore on a free loopback port: (URI, environment for the processes that use it)."""
    assert _missing is None, _missing
    port = free_port("tcp")
    uri = f"http://127.0.0.1:{port}"
    env = _ros_env(tmp_path, uri)
    core = subprocess.Popen(
        ["roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                check_master(uri, timeout_s=1.0)
                break
            except RosUnavailable:
                if time.monotonic() > deadline or core.poll() is not None:
                    raise
                time.sleep(0.2)
        yield uri, env
    finally:
        stop(core)


def ros_stub(
    env: dict[str, str], speedup: str = "10"
) -> AbstractContextManager[subprocess.Popen[str]]:
    """``zenomission sitl --ros`` on the round scenario, stopped on the way out."""
    return background("sitl", "--ros", LAKE, "--scenario", ROUND, "--speedup", speedup, env=env)


def test_ros_node_flies_the_stub_as_simulate_does_and_records_a_bag(
    master: tuple[str, dict[str, str]], tmp_path: Path
) -> None:
    _, env = master
    log, bag = tmp_path / "ros.jsonl", tmp_path / "ros.bag"
    echo_out = tmp_path / "echo.txt"
    with ros_stub(env), open(echo_out, "w") as echo_file:
        echo = subprocess.Popen(
            ["rostopic", "echo", "-n", "1", "/zeno/mm/upload_mission"],
            env={**env, "PYTHONPATH": _marta_path()},
            stdout=echo_file,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        try:
            node = run_cli(
                "ros",
                LAKE,
                "--tracker",
                "backup",
                "--log",
                str(log),
                "--bag",
                str(bag),
                "--connect-timeout",
                "30",
                env=env,
                timeout_s=240,
            )
            echo.wait(timeout=20)
        finally:
            stop(echo)
    assert node.returncode == 0, node.stderr
    assert "ros: phase done" in node.stdout
    sim_log = simulated_log(tmp_path, ROUND, "backup")
    ros_recs = [json.loads(line) for line in log.read_text().splitlines()]
    sim_recs = [json.loads(line) for line in sim_log.read_text().splitlines()]
    assert [p for p in phases_of(ros_recs) if p != "done"] == [
        p for p in phases_of(sim_recs) if p != "done"
    ]
    # No mapping team here: the node keeps its own maps (its own messages are not theirs).
    assert not any("mapping team" in r.get("event", "") for r in ros_recs)
    end_ros = (ros_recs[-1]["lat"], ros_recs[-1]["lon"])
    end_sim = (sim_recs[-1]["lat"], sim_recs[-1]["lon"])
    assert distance_m(end_ros, end_sim) < 2.0

    # rostopic shows zenomission's first mission: the clessidra-rombo's waypoints.
    echoed = echo_out.read_text()
    assert "waypoint_list:" in echoed and 'control_mode: "depth"' in echoed, echoed
    assert echoed.count("latitude:") >= 8

    # The bag reopens with Debian's rosbag and holds every topic, with the right counts.
    counts = bag_counts(bag, env)
    uploads = sum(
        1 for r in ros_recs for e in r.get("event", "").split("; ") if e.startswith("upload ")
    )
    assert counts["/zeno/mm/upload_mission"] == uploads >= 3
    assert counts["/percentuale_inquinante"] == len(ros_recs)
    assert counts["/nav_status"] >= len(ros_recs)
    for topic in (
        "/zeno/mm/mission_status",
        "/zeno/mm/start_mission",
        "/zeno/mm/pause_mission",
        "/zeno/mm/delete_mission",
        "/posWay",
        "/virtual_map",
        "/flag_map",
        "/reliable_map",
    ):
        assert counts.get(topic, 0) >= 1, topic


def test_a_report_style_node_uploads_and_the_stub_flies_it(
    master: tuple[str, dict[str, str]], lake_points: list[tuple[float, float]]
) -> None:
    _, env = master
    with ros_stub(env, speedup="50"):
        proc = subprocess.run(
            [
                sys.executable,
                str(ROOT / "tests" / "ros" / "report_node.py"),
                *(f"{lat!r},{lon!r}" for lat, lon in lake_points),
            ],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=150,
            check=False,
        )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    states = [s for i, s in enumerate(out["states"]) if i == 0 or s != out["states"][i - 1]]
    assert states[-4:] == ["IDLE", "READY", "RUNNING", "COMPLETED"], states
    assert distance_m((out["lat"], out["lon"]), lake_points[-1]) < 1.5


@pytest.fixture()
def lake_points() -> list[tuple[float, float]]:
    """Three waypoints inside the lake, a few tens of metres from the stub's start."""
    return [(43.70612, 10.47540), (43.70630, 10.47520), (43.70615, 10.47560)]


def test_no_master_is_a_clear_error_not_a_hang(tmp_path: Path) -> None:
    assert _missing is None, _missing
    uri = f"http://127.0.0.1:{free_port('tcp')}"
    started = time.monotonic()
    proc = run_cli(
        "ros",
        LAKE,
        "--log",
        str(tmp_path / "x.jsonl"),
        "--master",
        uri,
        env=_ros_env(tmp_path, uri),
        timeout_s=60,
    )
    assert proc.returncode == 1
    assert f"no ROS master answers at {uri}" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert time.monotonic() - started < 30
    assert not (tmp_path / "x.jsonl").exists()


def bag_counts(bag: Path, env: dict[str, str]) -> dict[str, int]:
    """Messages per topic of a bag, as Debian's ``rosbag info`` reads it."""
    info = subprocess.run(
        ["rosbag", "info", "--yaml", str(bag)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return {t["topic"]: t["messages"] for t in yaml.safe_load(info.stdout)["topics"]}


def _marta_path() -> str:
    from zenomission.ros.messages import python_path

    return python_path()


def test_with_a_scenario_the_node_is_its_own_sensing_team(
    master: tuple[str, dict[str, str]], tmp_path: Path
) -> None:
    """--scenario: readings sampled from the field at the navigation messages (the stub's
    own readings are not listened to), published for the others, and the patch found."""
    _, env = master
    log, bag = tmp_path / "ros.jsonl", tmp_path / "ros.bag"
    with ros_stub(env, speedup="20"):
        node = run_cli(
            "ros",
            LAKE,
            "--scenario",
            ROUND,
            # Its diagonal crosses the patch within the 450 s (the lawnmower: after 640 s).
            "--explore",
            "clessidra-rombo",
            "--log",
            str(log),
            "--bag",
            str(bag),
            "--max-time",
            "450",
            env=env,
            timeout_s=120,
        )
    # Cut short on purpose: the time limit (a budget: the vehicle heads home in time to be
    # back by then, the patch found on the way out) is exit 1.
    assert node.returncode == 1 and "--max-time 450 s" in node.stderr, node.stderr
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    events = " ".join(r.get("event", "") for r in recs)
    assert "exploration: clessidra-rombo" in events and "patch detected" in events
    assert max(r["c"] for r in recs) >= 40.0
    counts = bag_counts(bag, env)
    assert counts["/percentuale_inquinante"] == len(recs)


def test_the_mapping_teams_maps_replace_the_nodes_own(
    master: tuple[str, dict[str, str]], tmp_path: Path
) -> None:
    _, env = master
    log = tmp_path / "ros.jsonl"
    mapper = subprocess.Popen(
        [sys.executable, str(ROOT / "tests" / "ros" / "map_node.py"), LAKE],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        with ros_stub(env, speedup="20"):
            node = run_cli(
                "ros", LAKE, "--log", str(log), "--max-time", "60", env=env, timeout_s=120
            )
    finally:
        stop(mapper)
    assert node.returncode == 1 and "--max-time 60 s" in node.stderr, node.stderr
    events = [r["event"] for r in map(json.loads, log.read_text().splitlines()) if "event" in r]
    assert any("maps: using the mapping team's" in e for e in events), events
