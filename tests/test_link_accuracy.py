"""The vehicle's own claim on its position: what ``fly`` reads from GPS_RAW_INT (h_acc) and
the warning it gives when the parameters keep less than that from the border; the ArduPilot
stub claims its scenario's navigation error. Processes stopped here, on 127.0.0.1 only."""

from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace

from conftest import free_port, sitl
from zenomission.link.ardupilot import ArduPilot, accuracy_warning, flavour_of
from zenomission.link.gcs import GroundLink
from zenomission.params import Params


def gps(h_acc_mm: int) -> SimpleNamespace:
    """A GPS_RAW_INT as pymavlink hands it over (the fields read)."""
    return SimpleNamespace(get_type=lambda: "GPS_RAW_INT", fix_type=3, h_acc=h_acc_mm)


def test_the_claimed_accuracy_is_read_and_zero_means_unknown() -> None:
    ap = ArduPilot(ground=None, flavour=None, say=print)  # type: ignore[arg-type]
    ap.on_message(gps(0))
    assert ap.h_acc_m is None and ap.gps_fix == 3
    ap.on_message(gps(2500))
    assert ap.h_acc_m == 2.5


def test_a_claim_beyond_the_clearance_is_a_warning_naming_the_key(lake: Params) -> None:
    # The lake keeps 1 m (border_clearance 1, nav_uncertainty_m 0).
    assert accuracy_warning(lake, "ArduSub", None) is None
    assert accuracy_warning(lake, "ArduSub", 0.8) is None
    text = accuracy_warning(lake, "ArduSub", 2.5)
    assert text is not None and text.startswith(f"{lake.source}: nav_uncertainty_m: ArduSub")
    assert "2.5 m" in text and "nav_uncertainty_m: 1.5 or more" in text
    told = dataclasses.replace(lake, nav_uncertainty_m=1.5)
    assert accuracy_warning(told, "ArduSub", 2.5) is None


def test_the_ardupilot_stub_claims_its_scenarios_navigation_error() -> None:
    port = free_port()
    with sitl(
        port,
        "--autopilot",
        "ardupilot",
        speedup="20",
        scenario="templates/scenarios/lake_trial.yaml",
    ):
        ground = GroundLink(f"udpout:127.0.0.1:{port}")
        ground.wait_heartbeat(20)
        assert flavour_of(ground.heartbeat) is not None
        deadline = time.monotonic() + 20
        h_acc = 0
        while not h_acc and time.monotonic() < deadline:
            msg = ground.recv(0.2)
            if msg is not None and msg.get_type() == "GPS_RAW_INT":
                h_acc = msg.h_acc
    # lake_trial: a 2 m bias (1.6, -1.2), no noise or walk.
    assert 1900 <= h_acc <= 2100, h_acc
