"""Shared fixtures: the sample lake's parameters, a CLI runner that runs as a user would."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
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


@pytest.fixture(scope="session")
def lake() -> Params:
    params = load_params(TEMPLATE).params
    assert params is not None
    return params


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``python -m zenomission ARGS`` in a subprocess, as a user would, bounded in time."""
    env = dict(os.environ)
    env.pop("ZENOMISSION_DEBUG", None)
    env["COLUMNS"] = "120"
    return subprocess.run(
        [sys.executable, "-m", "zenomission", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=120,
        check=False,
    )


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
