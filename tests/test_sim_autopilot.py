"""The simulator's ArduPilot (``simulate --autopilot ardupilot``): the timing of its
commands, GUIDED steering without stopping, and a whole mission against ``fly`` on the
``sitl`` ArduPilot stub. Every process started here is stopped here, on 127.0.0.1."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, SMALL, SMALL_ROUND, free_port, phases_of, run_cli, sitl
from zenomission.geo import FastFrame
from zenomission.mission import Waypoint
from zenomission.params import Params, load_params
from zenomission.planning.robust import RobustTracker
from zenomission.record import read_log
from zenomission.sim.autopilot import GUIDED_TIMEOUT_S, SimAutopilot
from zenomission.sim.link import LinkModel
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import summary
from zenomission.sim.vehicle import Vehicle

SMALL_SUB = "tests/data/small/small_sub.yaml"


class Rig:
    """A vehicle at the origin of the small area and the simulator's ArduPilot commanding
    it over ``model``, stepped at 10 Hz."""

    def __init__(self, model: LinkModel) -> None:
        params = load_params(ROOT / SMALL).params
        assert params is not None
        self.fast = FastFrame(params.area.frame)
        self.vehicle = Vehicle(self.fast.ll2ned, 0.0, 0.0)
        self.t_s = 0.0
        self.said: list[str] = []
        self.ap = SimAutopilot(
            self.vehicle,
            self.fast,
            model,
            np.random.default_rng(1),
            now=lambda: self.t_s,
            here=lambda: (self.vehicle.n, self.vehicle.e),
            log=self.said.append,
        )

    def waypoints(self, ne_m: list[tuple[float, float]]) -> list[Waypoint]:
        return [Waypoint(*self.fast.ned2ll(n, e), 0.0, 0.5) for n, e in ne_m]

    def run(self, until_s: float) -> None:
        while self.t_s < until_s - 1e-9:
            self.vehicle.advance(0.1)
            self.t_s = round(self.t_s + 0.1, 9)
            self.ap.deliver(self.t_s)
            self.ap.step(self.t_s)


def test_a_mission_goes_up_a_round_trip_per_item_then_three_commands() -> None:
    """10 waypoints are 13 items (home, speed, waypoints, loiter): at a 1 s round trip the
    last reaches the vehicle 13.5 s after MISSION_COUNT; DO_SET_MISSION_CURRENT is
    answered a round trip later, and the vehicle (in AUTO at once) flies from when it
    arrives; AUTO and DO_CHANGE_SPEED take the ground station two more round trips."""
    rig = Rig(LinkModel(1.0, 0.0, "mavlink"))
    rig.ap.replace(rig.waypoints([(5.0 * k, 0.0) for k in range(1, 11)]))
    rig.ap.step(0.0)
    assert rig.ap.busy
    rig.run(13.9)
    assert rig.vehicle.speed == 0.0 and not rig.vehicle.mission
    rig.run(14.1)
    assert len(rig.vehicle.mission) == 10 and rig.ap.busy
    rig.run(16.4)
    assert rig.ap.busy
    rig.run(16.6)
    assert not rig.ap.busy
    assert rig.ap.stats.replacements == [(0.0, pytest.approx(16.5))]
    assert rig.vehicle.speed > 0.0 and rig.ap.state() == "AUTO"
    assert "mode AUTO" in rig.said


def test_a_stretch_is_steered_without_stopping_and_targets_that_stop_stop_the_vehicle() -> None:
    """In GUIDED the vehicle follows the targets sent twice a second; while the ground
    station uploads a mission it sends none, and GUIDED_TIMEOUT_S after the last one the
    vehicle stops, as ArduSub does."""
    rig = Rig(LinkModel(1.0, 0.0, "mavlink"))
    rig.ap.replace(rig.waypoints([(0.0, 2.0 * k) for k in range(1, 30)]), steer=True)
    rig.run(20.0)
    assert rig.ap.state() == "GUIDED" and rig.vehicle.guided is not None
    assert rig.vehicle.speed == pytest.approx(0.5, abs=0.03)
    # 1 s to set GUIDED, half a round trip, then sideways (a vectored sub need not turn)
    # at about 0.5 m/s.
    assert 8.5 < rig.vehicle.e < 10.0 and abs(rig.vehicle.n) < 0.1
    rig.ap.replace(rig.waypoints([(5.0 * k, 0.0) for k in range(1, 21)]))
    # The last target left at 20 s and arrived half a round trip later: still followed.
    rig.run(21.0)
    assert rig.vehicle.speed > 0.3
    rig.run(20.0 + 0.5 + GUIDED_TIMEOUT_S + 2.5)
    assert rig.vehicle.speed < 0.05  # dropped: standing until the mission is in
    rig.run(43.9)  # 23 items: in at 20 + 23.5 s, flown from half a round trip later
    assert rig.vehicle.speed < 0.05
    rig.run(55.0)  # a quarter turn back north, then on its way
    assert rig.vehicle.speed > 0.3 and rig.ap.state() == "AUTO"


def test_a_mission_replaced_on_its_way_never_reaches_the_vehicle() -> None:
    """A stretch asked for while a mission is still going up replaces it: the mission's
    start, still on its way, is dropped when it arrives."""
    rig = Rig(LinkModel(0.7, 0.0, "mavlink"))  # the mission arrives between two targets
    rig.ap.replace(rig.waypoints([(5.0 * k, 0.0) for k in range(1, 11)]))
    rig.run(5.0)
    rig.ap.replace(rig.waypoints([(0.0, 2.0 * k) for k in range(1, 40)]), steer=True)
    for until in np.arange(7.0, 30.0, 0.1):  # the mission would have arrived at 9.9 s
        rig.run(float(until))
        # A GUIDED target, never the mission.
        assert rig.vehicle.guided is not None and not rig.vehicle.mission, until
    assert rig.ap.state() == "GUIDED"
    assert rig.vehicle.e > 5.0 and abs(rig.vehicle.n) < 0.5


def _run(params: Params, scenario: str, **kw: object) -> tuple[dict, list[str]]:
    scen, _ = require_scenario(ROOT / scenario)
    link = kw.pop("link", None)
    if isinstance(link, LinkModel):
        scen = dataclasses.replace(scen, link=link)
    result = simulate(params, scen, RobustTracker(), autopilot="ardupilot", **kw)  # type: ignore[arg-type]
    return summary(result), result.log_lines()


def test_simulated_ardupilot_goes_round_without_stopping_and_the_same_run_twice_is_the_same() -> (
    None
):
    params = load_params(ROOT / SMALL_SUB).params
    assert params is not None
    doc, lines = _run(params, SMALL_ROUND)
    assert doc["circumnavigation"]["completed"]
    assert doc["score"]["max_intrusion_m"] <= 1.0
    assert doc["commands"]["standstill_fraction"] < 0.01
    events = " ".join(json.loads(line).get("event", "") for line in lines)
    assert "mode GUIDED" in events and "pause" not in events and "delete" not in events
    # A lossy, slow link draws from the run's generator: the same run twice, byte for byte.
    lossy = LinkModel(1.0, 0.1, "mavlink")
    once = _run(params, SMALL_ROUND, link=lossy)
    again = _run(params, SMALL_ROUND, link=lossy)
    assert once[1] == again[1] and once[0] == again[0]
    assert once[0]["circumnavigation"]["completed"]


def test_simulate_predicts_what_fly_flies_on_the_ardupilot_stub(tmp_path: Path) -> None:
    """The same mission two ways: ``simulate --autopilot ardupilot``, and ``fly`` against
    ``sitl --autopilot ardupilot`` over MAVLink. The same phases, and the same mission
    to a few percent (ArduSub's AUTO legs end at rest: small_sub.yaml)."""
    sim = run_cli(
        "simulate",
        SMALL_SUB,
        "--scenario",
        SMALL_ROUND,
        "--autopilot",
        "ardupilot",
        "--log",
        str(tmp_path / "sim.jsonl"),
        "--summary",
        str(tmp_path / "sim.json"),
    )
    assert sim.returncode == 0, sim.stderr
    port = free_port()
    with sitl(
        port, "--autopilot", "ardupilot", "--frame", "sub", params=SMALL_SUB, scenario=SMALL_ROUND
    ):
        fly = run_cli(
            "fly",
            SMALL_SUB,
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--log",
            str(tmp_path / "fly.jsonl"),
            "--summary",
            str(tmp_path / "fly.json"),
            "--connect-timeout",
            "20",
            timeout_s=240,
        )
    assert fly.returncode == 0, fly.stderr
    a = json.loads((tmp_path / "sim.json").read_text())
    b = json.loads((tmp_path / "fly.json").read_text())
    strip = lambda p: [x for x in p if x != "done"]  # noqa: E731
    assert strip(phases_of(read_log(tmp_path / "sim.jsonl"))) == strip(
        phases_of(read_log(tmp_path / "fly.jsonl"))
    )
    assert b["duration_s"] == pytest.approx(a["duration_s"], rel=0.05)
    assert b["path_length_m"] == pytest.approx(a["path_length_m"], rel=0.05)
    ca = a["phase_durations_s"]["circumnavigate"]
    cb = b["phase_durations_s"]["circumnavigate"]
    assert cb == pytest.approx(ca, rel=0.3)
    end_a = read_log(tmp_path / "sim.jsonl")[-1]
    end_b = read_log(tmp_path / "fly.jsonl")[-1]
    fast = FastFrame(load_params(ROOT / SMALL_SUB).params.area.frame)  # type: ignore[union-attr]
    na, ea = fast.ll2ned(end_a["lat"], end_a["lon"])
    nb, eb = fast.ll2ned(end_b["lat"], end_b["lon"])
    assert math.hypot(na - nb, ea - eb) < 1.0
