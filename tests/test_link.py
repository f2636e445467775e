"""MAVLink: fly and upload against sitl over UDP loopback, MAVProxy as a real ground station,
and 20 % loss of the stub's incoming mission messages. Every process started here is
stopped here, bounded in time, on 127.0.0.1 only."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import LAKE, ROOT, free_port, phases_of, run_cli, simulated_log, sitl
from zenomission.export.readers import read_plan
from zenomission.geo import distance_m

ROUND = "templates/scenarios/round.yaml"


def fly_backup(port: int, log: Path, timeout_s: float) -> subprocess.CompletedProcess[str]:
    """``zenomission fly`` with the backup tracker against the sitl on ``port``."""
    return run_cli(
        "fly",
        LAKE,
        "--connect",
        f"udpout:127.0.0.1:{port}",
        "--tracker",
        "backup",
        "--log",
        str(log),
        "--connect-timeout",
        "20",
        timeout_s=timeout_s,
    )


def _path(log: Path) -> tuple[np.ndarray, list[str]]:
    """The (lat, lon) of every record, and the phases the log goes through."""
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    return np.array([(r["lat"], r["lon"]) for r in recs]), phases_of(recs)


def test_fly_against_sitl_completes_the_same_mission_as_simulate(tmp_path: Path) -> None:
    port = free_port()
    fly_log = tmp_path / "fly.jsonl"
    with sitl(port, speedup="20"):
        proc = fly_backup(port, fly_log, timeout_s=240)
    assert proc.returncode == 0, proc.stderr
    sim_log = simulated_log(tmp_path, ROUND, "backup")
    fly_path, fly_phases = _path(fly_log)
    sim_path, sim_phases = _path(sim_log)
    # The last record may or may not come after the final "done": compare what comes before.
    assert [p for p in fly_phases if p != "done"] == [p for p in sim_phases if p != "done"]
    assert "fly: phase done" in proc.stdout
    # The path flown stays within a few metres of the simulated one. (The backup tracker's
    # rectangle comes from the map at the moment of detection, which the link's timing can
    # shift by one inspection, half a second: the rectangle then moves by a few metres.)
    gaps = [min(distance_m(tuple(p), tuple(q)) for q in sim_path[::5]) for p in fly_path[::25]]
    assert np.median(gaps) < 2.0
    # Both end at the recovery point.
    assert distance_m(tuple(fly_path[-1]), tuple(sim_path[-1])) < 2.0


def test_upload_with_20_percent_loss_then_read_back(tmp_path: Path) -> None:
    port = free_port()
    server_log = tmp_path / "sitl.log"
    with sitl(port, "--drop-mission", "0.2", speedup="5", output=server_log):
        proc = run_cli(
            "upload",
            "plans/laghetti_campo_from_V2.plan",
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--start",
        )
        assert proc.returncode == 0, proc.stderr
        for kind, n in (("MISSION", 11), ("FENCE", 4), ("RALLY", 1)):
            assert f"{kind}: {n} items uploaded and confirmed" in proc.stdout
        assert "mission started" in proc.stdout
    assert "MISSION uploaded: 11 items" in server_log.read_text()


def test_upload_refused_item_is_exit_1(tmp_path: Path) -> None:
    bad = tmp_path / "above.waypoints"
    text = (ROOT / "plans" / "laghetti_campo_from_V2.waypoints").read_text().splitlines()
    fields = text[3].split("\t")
    fields[10] = "2.000000"  # a positive altitude in frame 3: above the surface, underwater
    text[3] = "\t".join(fields)
    bad.write_text("\n".join(text) + "\n")
    mission, _ = read_plan(bad)
    port = free_port()
    with sitl(port, speedup="5"):
        # Send the positive altitude through the protocol directly: the stub must refuse it.
        from zenomission.link.gcs import GroundLink, LinkError
        from zenomission.link.mav import mission_items

        ground = GroundLink(f"udpout:127.0.0.1:{port}")
        ground.wait_heartbeat(20)
        items = mission_items(mission)
        items[3] = items[3]._replace(z=2.0)
        with pytest.raises(LinkError, match="INVALID_PARAM7"):
            ground.upload_items(items)


def test_fly_with_20_percent_loss_still_completes(tmp_path: Path) -> None:
    port = free_port()
    log = tmp_path / "fly.jsonl"
    with sitl(port, "--drop-mission", "0.2", speedup="20"):
        proc = fly_backup(port, log, timeout_s=300)
    assert proc.returncode == 0, proc.stderr
    _, phases = _path(log)
    assert "fly: phase done" in proc.stdout and "circumnavigate" in phases


@pytest.mark.skipif(
    shutil.which("mavproxy.py") is None and not os.environ.get("CI"),
    reason="MAVProxy is not installed (.ci/run installs it)",
)
def test_mavproxy_drives_sitl(tmp_path: Path) -> None:
    """MAVProxy loads a plan's .waypoints, uploads it, saves it back, starts, pauses, resumes."""
    assert shutil.which("mavproxy.py"), "MAVProxy must be installed in CI"
    made = tmp_path / "plan.waypoints"
    assert run_cli("plan", LAKE, "--start", "43.70600,10.47500", "-o", str(made)).returncode == 0
    saved = tmp_path / "saved.waypoints"
    port = free_port()
    with sitl(port, speedup="50"):
        mav = subprocess.Popen(
            [
                "mavproxy.py",
                f"--master=udpout:127.0.0.1:{port}",
                f"--state-basedir={tmp_path}",
                "--default-modules=log,wp,cmdlong,mode,misc,link",
                "--target-system=1",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            cwd=tmp_path,
        )
        assert mav.stdin is not None and mav.stdout is not None
        os.set_blocking(mav.stdout.fileno(), False)
        seen = ""

        def until(
            text: str | tuple[str, ...], timeout: float = 30.0, again: str | None = None
        ) -> None:
            """Wait for MAVProxy to say ``text`` (or one of them); ``again`` is a command to
            repeat every 5 s meanwhile (MAVProxy's prompt sometimes swallows a line typed
            while it prints, and prints some answers only in some orders of arrival)."""
            nonlocal seen
            start = len(seen)
            texts = (text,) if isinstance(text, str) else text
            deadline = time.monotonic() + timeout
            repeat = time.monotonic() + 5.0
            while not any(t in seen[start:] for t in texts):
                assert time.monotonic() < deadline, (
                    f"MAVProxy never said {text!r}; it said:\n{seen[-2000:]}"
                )
                chunk = mav.stdout.read() if mav.stdout else b""
                seen += (chunk or b"").decode(errors="replace")
                if again and time.monotonic() > repeat:
                    say(again)
                    repeat = time.monotonic() + 5.0
                time.sleep(0.05)

        def say(cmd: str) -> None:
            assert mav.stdin is not None
            mav.stdin.write((cmd + "\n").encode())
            mav.stdin.flush()

        try:
            until("Detected vehicle")
            say(f"wp load {made}")
            # Accepted: MAVProxy says so, or shows the READY state (ALT_HOLD, see CUSTOM_MODES).
            until(("Got MISSION_ACK: TYPE_MISSION: ACCEPTED", "Mode ALT_HOLD"))
            say(f"wp save {saved}")
            until("Saved 11 waypoints", again=f"wp save {saved}")
            # Each command shows as its acknowledgement or as the state it leads to
            # (RUNNING = AUTO, PAUSED = POSHOLD): MAVProxy prints acknowledgements only in
            # some orders of arrival.
            say("long MISSION_START 0 0")
            until(("MISSION_START: ACCEPTED", "Mode AUTO"), again="long MISSION_START 0 0")
            say("pause")
            until(("DO_PAUSE_CONTINUE: ACCEPTED", "Mode POSHOLD"), again="pause")
            say("resume")
            until(("DO_PAUSE_CONTINUE: ACCEPTED", "Mode AUTO"), again="resume")
            # The mission finishes: the last item becomes current, then COMPLETED (shown as
            # GUIDED, see CUSTOM_MODES).
            until("waypoint 10", timeout=60)
            until("Mode GUIDED", timeout=60)
        finally:
            mav.stdin.close()
            try:
                mav.wait(timeout=15)
            except subprocess.TimeoutExpired:
                mav.kill()
                mav.wait(timeout=10)
    a = [ln.split("\t") for ln in made.read_text().splitlines()[1:]]
    b = [ln.split("\t") for ln in saved.read_text().splitlines()[1:]]
    assert len(a) == len(b) == 11
    for x, y in zip(a, b, strict=True):
        assert x[3] == y[3]  # command
        assert abs(float(x[8]) - float(y[8])) < 2e-6 and abs(float(x[9]) - float(y[9])) < 2e-6
