"""Where the bench's missions run: local processes, or a Dask cluster.

Both take the same jobs and return the same rows, in job order, so a report does not
depend on where it was computed. A job is ``(params_path, scenario_path, tracker,
exploration, autopilot)`` (exploration None: the tracker's own; autopilot ``zeno`` or
``ardupilot``, see :func:`zenomission.sim.run.simulate`).
On a cluster the files' contents travel with the job, so the workers need zenomission
(the same version) but not the suite's folder.
"""

from __future__ import annotations

import asyncio
import os
import socket
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from zenomission.bench.runner import run_mission
from zenomission.errors import InputError, ZenoError

Job = tuple[str, str, str, str | None, str]
Row = dict[str, Any]
#: Called with (job index, row) as each mission's result arrives.
OnResult = Callable[[int, Row], None]

#: A local pool broken by a process that died is started again this many times.
LOCAL_RESTARTS = 2
#: How long a scheduler has to answer, and a cluster to show its first worker (s).
CONNECT_TIMEOUT_S = 5.0
WORKERS_TIMEOUT_S = 60.0


def run_local(jobs: Sequence[Job], workers: int, on_result: OnResult | None = None) -> list[Row]:
    """Run the jobs on ``workers`` local processes; rows in job order.

    A process that dies (killed by the system: out of memory) breaks the pool: the
    missions not done are run again in a new one, up to LOCAL_RESTARTS times, the last
    time one at a time, so that a mission that kills every process it runs in is named.
    """
    rows: list[Row | None] = [None] * len(jobs)
    left = list(range(len(jobs)))
    for attempt in range(LOCAL_RESTARTS + 1):
        processes = workers if attempt < LOCAL_RESTARTS else 1
        try:
            with ProcessPoolExecutor(max_workers=processes) as pool:
                futures = {pool.submit(run_mission, *jobs[k]): k for k in left}
                for fut in as_completed(futures):
                    k = futures[fut]
                    row = rows[k] = fut.result()
                    if on_result is not None:
                        on_result(k, row)
            return [row for row in rows if row is not None]
        except BrokenProcessPool:
            left = [k for k in left if rows[k] is None]
    k = left[0]
    raise ZenoError(
        f"{jobs[k][1]} ({jobs[k][2]}): the process running this mission died "
        f"{LOCAL_RESTARTS + 1} times (killed by the system: out of memory?); "
        f"{len(jobs) - len(left)} of {len(jobs)} missions were done"
    )


def _texts(job: Job) -> tuple[str, str, str, str, str, str | None, str]:
    """The job as (params file name, its text, scenario path under the suite, its text,
    tracker, exploration, autopilot): what a worker with no access to our files needs."""
    params, scen = Path(job[0]), Path(job[1])
    return (
        params.name,
        params.read_text(encoding="utf-8"),
        f"{scen.parent.name}/{scen.name}",
        scen.read_text(encoding="utf-8"),
        job[2],
        job[3],
        job[4],
    )


def run_mission_texts(
    params_name: str,
    params_text: str,
    scen_rel: str,
    scen_text: str,
    tracker: str,
    exploration: str | None,
    autopilot: str = "zeno",
) -> Row:
    """:func:`run_mission` on files given by content, laid out as in a suite folder in a
    temporary directory of the worker (the row names only the file names)."""
    with tempfile.TemporaryDirectory(prefix="zenomission-bench-") as tmp:
        params = Path(tmp) / params_name
        scen = Path(tmp) / scen_rel
        scen.parent.mkdir(parents=True, exist_ok=True)
        params.write_text(params_text, encoding="utf-8")
        scen.write_text(scen_text, encoding="utf-8")
        return run_mission(str(params), str(scen), tracker, exploration, autopilot)


def _worker_version() -> str:
    from zenomission import __version__

    return __version__


def _worker_coretype() -> str | None:
    return os.environ.get("OPENBLAS_CORETYPE")


def check_reachable(address: str) -> None:
    """Fail within 2 x :data:`CONNECT_TIMEOUT_S` with the address unless a Dask scheduler
    answers there (Dask's own client retries a refused connection until its timeout, and
    fails on a peer that is not a scheduler with an unrelated error)."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise InputError("--scheduler needs Dask: pip install 'zenomission[dask]'") from exc
    url = urlsplit(address if "://" in address else f"tcp://{address}")
    if url.scheme not in ("tcp", "tls") or not url.hostname or url.port is None:
        raise InputError(f"--scheduler {address}: expected tcp://HOST:PORT")
    try:
        socket.create_connection((url.hostname, url.port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise InputError(
            f"--scheduler {address}: no Dask scheduler reachable there ({exc.strerror or exc})"
        ) from exc
    try:
        kind = asyncio.run(_identity(url.geturl())).get("type")
    except Exception as exc:  # whatever a peer that is not a scheduler makes the client do
        raise InputError(
            f"--scheduler {address}: what answers there is not a Dask scheduler ({type(exc).__name__})"
        ) from exc
    if kind != "Scheduler":
        raise InputError(f"--scheduler {address}: that is a Dask {kind}, not a scheduler")


async def _identity(address: str) -> dict[str, Any]:
    """What the Dask server at ``address`` says it is (its ``identity`` handler)."""
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        answer = await asyncio.wait_for(comm.read(), CONNECT_TIMEOUT_S)
    finally:
        comm.abort()
    return answer if isinstance(answer, dict) else {}


def run_dask(
    jobs: Sequence[Job],
    address: str,
    on_result: OnResult | None = None,
    on_note: Callable[[str], None] | None = None,
) -> list[Row]:
    """Run the jobs on the Dask cluster whose scheduler is at ``address``; rows in job order.

    A worker that dies mid-mission has that mission re-run elsewhere by the scheduler (up
    to its ``allowed-failures``); a mission that fails with an error fails the bench.
    Workers whose numpy may use other BLAS kernels than this process's (see
    ``zenomission._pin_blas_kernel``) are told to ``on_note``: on machines of other kinds
    their missions may differ from a local run's.
    """
    check_reachable(address)
    from distributed import Client, KilledWorker
    from distributed import as_completed as dask_completed

    from zenomission import __version__

    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {address}: the scheduler did not answer ({exc})") from exc
    try:
        try:
            client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
        except TimeoutError as exc:
            raise InputError(
                f"--scheduler {address}: no worker joined within {WORKERS_TIMEOUT_S:.0f} s"
            ) from exc
        try:
            theirs = client.submit(_worker_version, pure=False).result()
        except Exception as exc:  # the cluster's own report of why it cannot run our tasks
            raise InputError(
                f"--scheduler {address}: the cluster cannot run zenomission's missions "
                f"({str(exc).splitlines()[0]}); install zenomission {__version__} where the "
                "scheduler and the workers run"
            ) from exc
        if theirs != __version__:
            raise InputError(
                f"--scheduler {address}: the workers run zenomission {theirs}, this is {__version__}"
            )
        ours = os.environ.get("OPENBLAS_CORETYPE")
        odd = {w: k for w, k in client.run(_worker_coretype).items() if k != ours}
        if odd and on_note is not None:
            kinds = ", ".join(sorted({k or "not set" for k in odd.values()}))
            on_note(
                f"--scheduler {address}: OPENBLAS_CORETYPE is {ours or 'not set'} here and "
                f"{kinds} on {len(odd)} worker(s) ({', '.join(sorted(odd))}): on machines of "
                "another kind their missions may differ from a local run's"
                + (f" (start them with OPENBLAS_CORETYPE={ours} dask worker ...)" if ours else "")
            )
        futures = [client.submit(run_mission_texts, *_texts(job), pure=False) for job in jobs]
        index = {fut.key: k for k, fut in enumerate(futures)}
        rows: list[Row] = [{}] * len(jobs)
        for fut in dask_completed(futures, loop=client.loop):
            k = index[fut.key]
            try:
                rows[k] = fut.result()
            except KilledWorker as exc:
                raise ZenoError(
                    f"{jobs[k][1]} ({jobs[k][2]}): every worker that ran this mission died"
                ) from exc
            if on_result is not None:
                on_result(k, rows[k])
        return rows
    finally:
        client.close()
