"""``fly`` over real links, against the MAVLink stub: at 50x, over a slow lossy radio, with a
vehicle that booted long ago, one that refuses everything, one that goes silent, a pilot
who takes over, SIGTERM, and the ArduPilot personality. Whole missions fly the small
area (34 m x 26 m) so that each takes seconds. Every process is stopped here, on
127.0.0.1 only."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import (
    ROOT,
    SMALL,
    SMALL_ROUND,
    _user_env,
    free_port,
    run_cli,
    sitl,
    wait_until,
)
from zenomission.geo import FastFrame
from zenomission.params import load_params
from zenomission.record import read_log


def fly(
    port: int,
    tmp: Path,
    *extra: str,
    timeout_s: float = 240,
    params: str = SMALL,
    scenario: str = SMALL_ROUND,
) -> subprocess.CompletedProcess[str]:
    """``zenomission fly`` on the small area (or ``params``) against the stub on ``port``."""
    return run_cli(
        "fly",
        params,
        "--connect",
        f"udpout:127.0.0.1:{port}",
        "--log",
        str(tmp / "fly.jsonl"),
        "--summary",
        str(tmp / "fly.json"),
        "--scenario",
        scenario,
        "--connect-timeout",
        "20",
        *extra,
        timeout_s=timeout_s,
    )


def fly_in_background(port: int, tmp: Path, *extra: str) -> subprocess.Popen[str]:
    """``fly`` as a process of its own (the caller signals it)."""
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "zenomission",
            "fly",
            SMALL,
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--log",
            str(tmp / "fly.jsonl"),
            "--scenario",
            SMALL_ROUND,
            *extra,
        ],
        cwd=ROOT,
        env=_user_env(None),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def simulated(tmp: Path, *extra: str) -> dict:
    """The summary of ``simulate`` on the small area's round patch."""
    summ = tmp / "sim.json"
    proc = run_cli(
        "simulate",
        SMALL,
        "--scenario",
        SMALL_ROUND,
        "--log",
        str(tmp / "sim.jsonl"),
        "--summary",
        str(summ),
        *extra,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(summ.read_text())


def summary_of(tmp: Path) -> dict:
    return json.loads((tmp / "fly.json").read_text())


def records_in(part: Path) -> int:
    return len(part.read_text().splitlines()) if part.exists() else 0


def test_fly_at_20x_flies_the_mission_simulate_predicts(tmp_path: Path) -> None:
    port = free_port()
    with sitl(port, speedup="20", params=SMALL, scenario=SMALL_ROUND):
        proc = fly(port, tmp_path, "--patches", str(tmp_path / "fly.geojson"))
    assert proc.returncode == 0, proc.stderr
    got, want = summary_of(tmp_path), simulated(tmp_path)
    # The deliverable: the patch, estimated from what the vehicle reported over MAVLink.
    patches = json.loads((tmp_path / "fly.geojson").read_text())["features"]
    assert [f["properties"]["role"] for f in patches] == ["work_area", "patch"]
    assert got["score"]["patches"][0]["iou"] >= 0.7
    assert got["circumnavigation"]["completed"] and got["score"]["max_intrusion_m"] <= 1.0
    assert got["score"]["final_distance_to_recovery_m"] <= 2.0
    assert got["duration_s"] <= 1.15 * want["duration_s"]
    # The stretches are long: no stop-and-go round the patch.
    assert got["commands"]["tracking_s_per_upload"] >= 4.0
    assert not (tmp_path / "fly.jsonl.part").exists()


def test_fly_over_a_slow_lossy_radio_link(tmp_path: Path) -> None:
    """0.5 s each way and 10 % of the messages lost in each direction.

    At 10x, not 20x: each wall millisecond the two processes wait on the machine is
    simulated time the vehicle flies on an old mission. At 20x on a loaded 2-core machine
    that alone took the intrusion from 0.5 m to 1.65 m; at 10x it stays at about 0.5 m."""
    port = free_port()
    with sitl(
        port, "--latency", "0.5", "--loss", "0.1", speedup="10", params=SMALL, scenario=SMALL_ROUND
    ):
        proc = fly(port, tmp_path, timeout_s=400)
    assert proc.returncode == 0, proc.stderr
    got = summary_of(tmp_path)
    assert got["circumnavigation"]["completed"]
    # Each replacement costs some 15-25 s here (a round trip per mission item): on this small
    # patch (3.5 m across at soglia) the vehicle goes a little deeper than on a fast link.
    assert got["score"]["max_intrusion_m"] <= 1.5
    assert got["score"]["final_distance_to_recovery_m"] <= 2.0
    log = (tmp_path / "fly.jsonl").read_text()
    assert "uplink:" in log and "bytes in minute 1" in log


def test_a_simulators_truth_is_logged_and_sensed_where_the_gps_is_wrong(tmp_path: Path) -> None:
    """The stub's GPS is 1.5 m north and 1 m west of where the vehicle is; it says where the
    vehicle really is in SIMSTATE, as ArduPilot's SITL does. The log keeps the truth as lat,
    lon and what the planner saw as nav_lat, nav_lon; the virtual sensor reads the truth."""
    port = free_port()
    biased = "tests/data/small/biased.yaml"
    with sitl(port, speedup="20", params=SMALL, scenario=biased):
        proc = run_cli(
            "fly",
            SMALL,
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--log",
            str(tmp_path / "fly.jsonl"),
            "--scenario",
            biased,
            "--max-time",
            "60",
            timeout_s=120,
        )
    assert "--max-time 60 s" in proc.stderr, proc.stderr
    recs = [r for r in read_log(tmp_path / "fly.jsonl") if "nav_lat" in r]
    assert len(recs) > 100
    fast = FastFrame(load_params(ROOT / SMALL).params.area.frame)  # type: ignore[union-attr]
    for r in recs[-50:]:
        n, e = fast.ll2ned(r["lat"], r["lon"])
        nn, ne = fast.ll2ned(r["nav_lat"], r["nav_lon"])
        assert abs(nn - n - 1.5) < 0.05 and abs(ne - e + 1.0) < 0.05


def test_fly_measures_the_gps_offset_at_the_launch_and_flies_where_the_vehicle_is(
    tmp_path: Path,
) -> None:
    """The same 1.8 m GPS offset, the operator telling the launch point and a 2.5 m
    uncertainty: over MAVLink the planner measures the offset in the first 5 s, so the
    vehicle comes home to the recovery point and the patch is mapped where it is."""
    params = tmp_path / "small.yaml"
    params.write_text(
        (ROOT / SMALL).read_text() + "nav_uncertainty_m: 2.5\nlaunch: [43.70600, 10.47529]\n"
    )
    port = free_port()
    biased = "tests/data/small/biased.yaml"
    with sitl(port, speedup="20", params=str(params), scenario=biased):
        proc = fly(port, tmp_path, params=str(params), scenario=biased)
    assert proc.returncode == 0, proc.stderr
    events = [r["event"] for r in read_log(tmp_path / "fly.jsonl") if "event" in r]
    assert any(e.startswith("navigation offset at launch 1.8") for e in events), events[:8]
    got = summary_of(tmp_path)
    assert got["circumnavigation"]["completed"], got["circumnavigation"]
    assert got["score"]["final_distance_to_recovery_m"] <= 2.0, got["score"]
    assert got["score"]["max_outside_m"] <= 0.5, got["score"]
    assert got["score"]["patches"][0]["iou"] >= 0.7, got["score"]["patches"]


def test_mission_time_is_not_the_boot_clock_and_the_time_limit_sends_it_home(
    tmp_path: Path,
) -> None:
    port = free_port()
    with sitl(port, "--boot-s", "10800", speedup="20", params=SMALL, scenario=SMALL_ROUND):
        proc = fly(port, tmp_path, "--max-time", "60")
    # A vehicle that booted 3 h ago starts its mission at t = 0, and the limit ends it:
    # the planner heads home in time to be back by then (or is stopped at it).
    assert proc.returncode == 1, proc.stderr
    assert "--max-time 60 s" in proc.stderr
    recs = read_log(tmp_path / "fly.jsonl")
    assert recs[0]["t"] < 1.0 and 10.0 <= recs[-1]["t"] <= 70.0
    events = [r["event"] for r in recs if "event" in r]
    limit = next(k for k, e in enumerate(events) if "time budget" in e or "time limit" in e)
    assert any("upload" in e for e in events[limit:]), "the return was not sent"
    stopped = summary_of(tmp_path)["stopped"]
    assert stopped.startswith(
        ("--max-time 60 s reached", "cut short by the time budget (--max-time 60 s)")
    )


def test_a_vehicle_that_refuses_everything_is_given_up_within_a_minute(tmp_path: Path) -> None:
    port = free_port()
    start = time.monotonic()
    with sitl(port, "--refuse-all", speedup="5", params=SMALL, scenario=SMALL_ROUND):
        proc = fly(port, tmp_path, timeout_s=90)
    assert time.monotonic() - start < 60.0
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert "followed no command" in last and "vehicle locked by its operator" in last


def test_a_silent_vehicle_is_waited_for_until_the_time_limit(tmp_path: Path) -> None:
    port = free_port()
    part = tmp_path / "fly.jsonl.part"
    with sitl(port, speedup="5", params=SMALL, scenario=SMALL_ROUND) as stub:
        proc = fly_in_background(port, tmp_path, "--max-time", "40")
        try:
            wait_until(lambda: records_in(part) > 50, 30, "fly never started")
            os.kill(stub.pid, signal.SIGSTOP)  # the vehicle goes out of range
            try:
                _, err = proc.communicate(timeout=60)
            finally:
                os.kill(stub.pid, signal.SIGCONT)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    assert proc.returncode == 1, err
    assert "link lost" in err and "--max-time 40 s reached (the vehicle is silent)" in err
    log = (tmp_path / "fly.jsonl").read_text()
    assert "link lost: no message for 3 s; holding the plan" in log


def test_sigterm_holds_the_vehicle_and_keeps_the_log(tmp_path: Path) -> None:
    port = free_port()
    part = tmp_path / "fly.jsonl.part"
    with sitl(port, "--autopilot", "ardupilot", speedup="10", params=SMALL, scenario=SMALL_ROUND):
        proc = fly_in_background(port, tmp_path)
        try:
            wait_until(lambda: records_in(part) > 100, 60, "fly never started its mission")
            proc.send_signal(signal.SIGTERM)
            _, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    assert proc.returncode == 143, err
    recs = read_log(tmp_path / "fly.jsonl")
    assert len(recs) > 100 and not part.exists()
    assert "interrupted (SIGTERM): holding the vehicle" in recs[-1]["event"]
    assert "mode POSHOLD" in recs[-1]["event"]


def test_a_pilot_taking_over_stops_fly_at_once(tmp_path: Path) -> None:
    port = free_port()
    with sitl(
        port,
        "--autopilot",
        "ardupilot",
        "--pilot-at",
        "120",
        speedup="20",
        params=SMALL,
        scenario=SMALL_ROUND,
    ):
        proc = fly(port, tmp_path)
    assert proc.returncode == 1
    assert "the pilot took over: the vehicle is in MANUAL" in proc.stderr
    recs = read_log(tmp_path / "fly.jsonl")
    taken = next(k for k, r in enumerate(recs) if "pilot took over" in r.get("event", ""))
    # Nothing commanded after it: fly never fights the pilot.
    after = " ".join(r.get("event", "") for r in recs[taken + 1 :])
    assert "mode " not in after and "upload" not in after
    # The stub's clock runs from when fly first called; mission time from after arming.
    assert 100.0 <= recs[taken]["t"] <= 130.0


@pytest.mark.parametrize("frame", ["sub", "boat"])
def test_a_whole_mission_on_the_ardupilot_stub(tmp_path: Path, frame: str) -> None:
    port = free_port()
    with sitl(
        port,
        "--autopilot",
        "ardupilot",
        "--frame",
        frame,
        speedup="20",
        params=SMALL,
        scenario=SMALL_ROUND,
    ):
        proc = fly(port, tmp_path, "--disarm-at-end")
    assert proc.returncode == 0, proc.stderr
    name = "ArduSub" if frame == "sub" else "ArduRover"
    assert f"{name}: waiting for" in proc.stderr and f"{name} armed" in proc.stderr
    recs = read_log(tmp_path / "fly.jsonl")
    states = {r["state"] for r in recs}
    assert {"AUTO", "GUIDED"} <= states
    events = " ".join(r.get("event", "") for r in recs)
    assert "mode GUIDED" in events and "disarmed" in events
    got = summary_of(tmp_path)
    # The figures the issue sets for ArduPilot (its GUIDED steering turns wider than Zeno).
    assert got["circumnavigation"]["completed"] and got["score"]["max_intrusion_m"] <= 1.5
    assert got["score"]["final_distance_to_recovery_m"] <= 2.0
