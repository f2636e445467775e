"""Shared fixtures: the sample lake's parameters, a CLI runner that runs as a user would."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import settings

from zenomission.params import Params, load_params

# Property tests draw the same examples on every run: CI results do not depend on luck.
settings.register_profile("zenomission", derandomize=True, deadline=None)
settings.load_profile("zenomission")

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = ROOT / "templates" / "laghetti_campo.yaml"
DATA = Path(__file__).resolve().parent / "data"
LAKE = "templates/laghetti_campo.yaml"
ROUND = "templates/scenarios/round.yaml"
#: A 34 m x 26 m work area and its scenarios, for whole missions over links in seconds.
SMALL = "tests/data/small/small.yaml"
SMALL_ROUND = "tests/data/small/round.yaml"
SMALL_BORDER = "tests/data/small/border.yaml"


@pytest.fixture(scope="session")
def lake() -> Params:
    params = load_params(TEMPLATE).params
    assert params is not None
    return params


def _user_env(env: dict[str, str] | None) -> dict[str, str]:
    out = dict(os.environ if env is None else env)
    out.pop("ZENOMISSION_DEBUG", None)
    out["COLUMNS"] = "120"
    return out


def run_cli(
    *args: str, cwd: Path | None = None, env: dict[str, str] | None = None, timeout_s: float = 120
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m zenomission ARGS`` in a subprocess, as a user would, bounded in time."""
    return subprocess.run(
        [sys.executable, "-m", "zenomission", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=_user_env(env),
        timeout=timeout_s,
        check=False,
    )


def simulated_log(tmp_path: Path, scenario: str, tracker: str) -> Path:
    """The log of ``zenomission simulate`` on the sample lake (the reference a rehearsal
    over a link is compared with)."""
    log = tmp_path / "sim.jsonl"
    proc = run_cli(
        "simulate", str(TEMPLATE), "--scenario", scenario, "--tracker", tracker, "--log", str(log)
    )
    assert proc.returncode == 0, proc.stderr
    return log


@contextlib.contextmanager
def background(
    *args: str, env: dict[str, str] | None = None, output: Path | None = None
) -> Iterator[subprocess.Popen[str]]:
    """``python -m zenomission ARGS`` running while the block runs, its output to ``output``
    (or discarded: an unread pipe would block a chatty process); stopped on the way out."""
    with open(output or os.devnull, "w") as sink:
        proc = subprocess.Popen(
            [sys.executable, "-m", "zenomission", *args],
            cwd=ROOT,
            env=_user_env(env),
            stdout=sink,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        try:
            yield proc
        finally:
            stop(proc)


def sitl(
    port: int,
    *extra: str,
    speedup: str = "20",
    output: Path | None = None,
    params: str = LAKE,
    scenario: str = ROUND,
) -> contextlib.AbstractContextManager[subprocess.Popen[str]]:
    """``zenomission sitl`` on 127.0.0.1:port, stopped on the way out."""
    return background(
        "sitl",
        params,
        "--scenario",
        scenario,
        "--listen",
        f"udpin:127.0.0.1:{port}",
        "--speedup",
        speedup,
        *extra,
        output=output,
    )


def wait_until(predicate: Any, timeout_s: float, what: str) -> None:
    """Poll ``predicate()`` every 50 ms until it is true; fail saying ``what`` after
    ``timeout_s`` seconds."""
    import time

    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"{what}: not within {timeout_s:g} s"
        time.sleep(0.05)


def stop(proc: subprocess.Popen[Any]) -> None:
    """Stop a process a test started with ``start_new_session=True``, and its children
    (roscore's rosmaster and rosout): SIGINT to the group, SIGKILL after 10 s."""
    if proc.poll() is not None:
        return
    group = os.getpgid(proc.pid)
    os.killpg(group, signal.SIGINT)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(group, signal.SIGKILL)
        proc.wait(timeout=10)


def free_port(kind: str = "udp") -> int:
    """A free port on 127.0.0.1 ("udp" or "tcp")."""
    family = socket.SOCK_DGRAM if kind == "udp" else socket.SOCK_STREAM
    with socket.socket(socket.AF_INET, family) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def phases_of(records: list[dict[str, Any]]) -> list[str]:
    """The phases a log's records go through, each once per stretch."""
    out: list[str] = []
    for r in records:
        if not out or out[-1] != r["phase"]:
            out.append(r["phase"])
    return out


def bench_summary(
    folder: Path, family: str, area: str, stem: str, tracker: Any, speed_mps: float | None = None
) -> dict[str, Any]:
    """The summary of one bench mission (``family`` generated into ``folder``, 7 seeds or as
    many as ``stem`` needs; the ``area`` parameter file, scenario ``stem``), flown by
    ``tracker`` as the bench flies it: the planner told the scenario's lag and navigation
    error, the bench's time limit; at ``speed_mps`` (m/s) if given, as the speed runs set
    ``speed`` in the file."""
    from zenomission.bench.families import write_suite
    from zenomission.bench.runner import BASE_TIME_S, TIME_PER_M2_S, told
    from zenomission.sim.run import simulate
    from zenomission.sim.scenario import require_scenario
    from zenomission.sim.score import summary

    pairs = write_suite(folder, (family,), seeds=max(7, int(stem.rsplit("_", 1)[1]) + 1))
    params_path, scen_path = next(
        (p, s) for p, s in pairs if p.name.startswith(area) and s.stem == stem
    )
    if speed_mps is not None:
        params_path.write_text(params_path.read_text() + f"\nspeed: {speed_mps}\n")
    params = load_params(params_path).params
    assert params is not None
    scen, _ = require_scenario(scen_path)
    limit = BASE_TIME_S + TIME_PER_M2_S * params.area.area_m2
    return summary(simulate(told(params, scen, limit), scen, tracker, max_time_s=limit))
