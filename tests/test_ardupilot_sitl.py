"""``fly`` against the real autopilots: ArduSub (vectored frame, 1 m deep) and ArduRover
(motorboat frame) SITL, built from ArduPilot's sources, in ``../shared/sitl`` (or
``$ZENOMISSION_SITL_DIR``). Without them these tests are skipped with the reason, unless
``ZENOMISSION_REQUIRE_SITL`` is set (``.ci/run`` sets it where the folder exists): then a
missing SITL is a failure. Each SITL runs in a folder of its own, on loopback ports of
its own, and is stopped here."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from conftest import ROOT, SMALL_ROUND, free_port, run_cli
from zenomission.record import read_log

SITL = Path(os.environ.get("ZENOMISSION_SITL_DIR", ROOT.parent / "shared" / "sitl"))
_missing = (
    None
    if (SITL / "ardusub").exists() and (SITL / "ardurover").exists()
    else (f"ArduPilot SITL binaries not found in {SITL}")
)
if _missing and not os.environ.get("ZENOMISSION_REQUIRE_SITL"):
    pytestmark = pytest.mark.skip(reason=_missing)

#: frame -> (binary, SITL model, parameter files, the mission's parameters and scenario,
#: and SITL's home: the scenario's launch point). The boat turns wide at 0.5 m/s (and SITL
#: blows wind on it): it flies a larger area, its legs 5 m off the border.
FRAMES = {
    "sub": (
        "ardusub",
        "vectored",
        ("sub.parm", "operator.parm"),
        "tests/data/small/small_sub.yaml",
        SMALL_ROUND,
        "43.70600,10.47529,0,0",
    ),
    "boat": (
        "ardurover",
        "motorboat",
        ("rover.parm", "motorboat.parm", "operator.parm"),
        "tests/data/boat/boat.yaml",
        "tests/data/boat/round.yaml",
        "43.70592,10.47510,0,0",
    ),
}


@contextlib.contextmanager
def ardupilot(frame: str, port: int, speedup: int = 20) -> Iterator[subprocess.Popen[bytes]]:
    """ArduPilot SITL of ``frame`` sending to udpin:127.0.0.1:port, stopped on the way out."""
    assert _missing is None, _missing
    binary, model, parms, _, _, home = FRAMES[frame]
    with tempfile.TemporaryDirectory() as run:
        proc = subprocess.Popen(
            [
                str(SITL / binary),
                "--model",
                model,
                "--speedup",
                str(speedup),
                "-w",
                f"-I{port % 50}",
                "--defaults",
                ",".join(str(SITL / "params" / p) for p in parms),
                "--home",
                home,
                "--serial0",
                f"udpclient:127.0.0.1:{port}",
            ],
            cwd=run,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            yield proc
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)


@pytest.mark.parametrize("frame", ["sub", "boat"])
def test_a_whole_mission_on_ardupilot_sitl(tmp_path: Path, frame: str) -> None:
    port = free_port()
    params, scenario = FRAMES[frame][3:5]
    log, summ = tmp_path / "fly.jsonl", tmp_path / "fly.json"
    with ardupilot(frame, port):
        proc = run_cli(
            "fly",
            params,
            "--connect",
            f"udpin:127.0.0.1:{port}",
            "--scenario",
            scenario,
            "--log",
            str(log),
            "--summary",
            str(summ),
            "--disarm-at-end",
            "--max-time",
            "3000",
            timeout_s=400,
        )
    assert proc.returncode == 0, proc.stderr
    name = "ArduSub" if frame == "sub" else "ArduRover"
    assert f"{name} armed" in proc.stderr
    recs = read_log(log)
    events = " ".join(r.get("event", "") for r in recs)
    # Armed, AUTO for exploration, GUIDED round the patch, home, held and disarmed.
    order = [events.index(k) for k in ("mode AUTO", "mode GUIDED", "phase circumnavigate -> ")]
    assert order == sorted(order)
    assert ("mode POSHOLD" if frame == "sub" else "mode HOLD") in events and "disarmed" in events
    doc = json.loads(summ.read_text())
    score = doc["score"]
    assert doc["circumnavigation"]["completed"]
    assert score["contour_coverage"] >= 0.9
    assert score["max_intrusion_m"] <= 1.5
    assert score["final_distance_to_recovery_m"] <= 3.0
    assert score["time_outside_area_s"] == 0.0
    if frame == "sub":
        depths = [r["depth"] for r in recs if r["phase"] == "circumnavigate"]
        assert 0.7 <= sorted(depths)[len(depths) // 2] <= 1.3  # flown 1 m deep
