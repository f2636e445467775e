"""bench on a Dask cluster: the same report as local processes, a worker killed mid-run,
a scheduler that is not there. The cluster is a LocalCluster of 2 workers on loopback."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from conftest import DATA, run_cli
from zenomission.bench.execute import run_dask
from zenomission.bench.families import read_suite
from zenomission.bench.report import csv_text

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small area's three scenarios as a bench suite (about a second a mission)."""
    folder = tmp_path_factory.mktemp("suite")
    shutil.copy(DATA / "small" / "small.yaml", folder / "small.params.yaml")
    (folder / "small").mkdir()
    for name in ("round", "border", "biased"):
        shutil.copy(DATA / "small" / f"{name}.yaml", folder / "small" / f"{name}.yaml")
    return folder


@pytest.fixture(scope="module")
def local(suite: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report of local processes, ``--workers 2``."""
    out = tmp_path_factory.mktemp("local") / "report"
    proc = run_cli("bench", str(suite), "--trackers", "robust", "--no-examples", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as c:
        yield c


def test_the_same_report_as_local_processes(
    suite: Path, local: Path, cluster: Any, tmp_path: Path
) -> None:
    out = tmp_path / "dask"
    proc = run_cli(
        "bench",
        str(suite),
        "--trackers",
        "robust",
        "--scheduler",
        cluster.scheduler_address,
        "--no-examples",
        "-o",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("missions.csv", "report.md", "missions.json"):
        assert (out / name).read_bytes() == (local / name).read_bytes(), name
    assert (local / "missions.csv").read_text().count("\n") == 4  # header + 3 missions


def test_a_killed_workers_mission_is_run_again(suite: Path, local: Path, cluster: Any) -> None:
    jobs = [(str(p), str(s), "robust", None, "zeno") for p, s in read_suite(suite)]
    killed: list[tuple[str, list[str]]] = []
    with distributed.Client(cluster, set_as_default=False) as watcher:

        def kill_a_busy_worker(k: int, row: dict[str, object]) -> None:
            if killed:
                return
            busy = {w: list(keys) for w, keys in watcher.processing().items() if keys}
            worker, keys = next(iter(busy.items()))
            pid = watcher.run(os.getpid, workers=[worker])[worker]
            os.kill(pid, signal.SIGKILL)
            killed.append((worker, keys))

        rows = run_dask(jobs, cluster.scheduler_address, kill_a_busy_worker)
    assert killed and killed[0][1], "no worker was running a mission when one finished"
    assert csv_text(rows) == (local / "missions.csv").read_text()


def test_workers_with_other_blas_kernels_are_named(suite: Path, local: Path, cluster: Any) -> None:
    """The LocalCluster's workers inherit this process's OPENBLAS_CORETYPE: nothing to
    say. Set otherwise on the workers (as on machines started without it), the bench says
    which, and still runs."""
    jobs = [(str(p), str(s), "robust", None, "zeno") for p, s in read_suite(suite)][:1]
    notes: list[str] = []
    run_dask(jobs, cluster.scheduler_address, on_note=notes.append)
    assert notes == []
    ours = os.environ.get("OPENBLAS_CORETYPE")
    with distributed.Client(cluster, set_as_default=False) as client:
        # Both workers, the one a test before killed back too (its nanny starts it again):
        # else the setting below reaches one only.
        client.wait_for_workers(2, timeout=60)
        # Lambdas: cloudpickle sends them by value, and they reach the worker's os.environ.
        client.run(lambda: os.environ.update(OPENBLAS_CORETYPE="Zen"))
        try:
            rows = run_dask(jobs, cluster.scheduler_address, on_note=notes.append)
        finally:
            client.run(lambda: os.environ.pop("OPENBLAS_CORETYPE", None))
            if ours is not None:
                client.run(lambda: os.environ.update(OPENBLAS_CORETYPE=ours))
    (note,) = notes
    assert "Zen on 2 worker(s)" in note and cluster.scheduler_address in note
    assert csv_text(rows) == "".join(
        (local / "missions.csv").read_text().splitlines(keepends=True)[:2]
    )


def test_a_scheduler_that_is_not_there_is_exit_1_at_once(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    start = time.monotonic()
    proc = run_cli(
        "bench", "--families", "round", "--scheduler", address, "-o", str(tmp_path / "r")
    )
    assert proc.returncode == 1 and address in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert time.monotonic() - start < 10.0
    assert not (tmp_path / "r").exists()  # nothing written before the scheduler answered
