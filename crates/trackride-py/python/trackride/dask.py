"""Sweeps on a Dask cluster (``dask.distributed``): the cases of a sweep split into
chunks, each chunk run by the parallel Rust sweep on a worker, the rows written to a
results file as the chunks finish.

>>> from dask.distributed import Client, LocalCluster
>>> import trackride, trackride.dask
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))   # or Client("tcp://host:8786")
>>> table = trackride.dask.sweep(client, trackride.Vehicle.bmp1(), speeds=[5.0, 10.0],
...                              roads=["iso8608:class=C", "iso8608:class=D"],
...                              vary={"shock_absorber.ratio": [0.8, 1.0]}, duration=10.0,
...                              chunk=4, out="study/results.csv")

The results file is the CLI's ``results.csv`` (the same header and row text). With
``resume=True`` a sweep that was interrupted (the client killed, the machine rebooted)
carries on: the rows whose status is ``ok`` are kept, an unfinished last line is
dropped, and only the missing and failed cases run. Each case gives the same bits as
the local ``trackride.sweep`` (the same seeds, the same road profiles), whichever
worker runs it and whatever the chunk size.

Nothing runs on the cluster but the workers' tasks: start a scheduler and workers
with ``dask scheduler`` and ``dask worker tcp://host:8786`` (or dask-jobqueue on
Slurm); the workers need ``trackride`` installed.
"""

from __future__ import annotations

import csv
import io
import json
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Set, Tuple, Union

from . import RoadLike, SweepPlan, Vehicle, _plan
from ._table import SweepTable, csv_text

__all__ = ["sweep", "read_results"]


def _host(address: str) -> str:
    """The host of a worker address: "tcp://10.0.0.5:40123" and "inproc://10.0.0.5/7/1"
    give "10.0.0.5"."""
    rest = address.split("://", 1)[-1].split("/", 1)[0]
    return rest.rsplit(":", 1)[0] if ":" in rest else rest


def _run_chunk(
    plan: SweepPlan,
    cases: List[int],
    threads: Optional[int],
    host_threads: Mapping[str, int],
) -> List[Tuple[int, List[str]]]:
    """Runs one chunk on a worker: the cases' results.csv rows, with their indices."""
    if threads is None:
        # Every task of a host shares its cores: a worker with n threads runs n chunks
        # at once, and several workers may share a host.
        try:
            from distributed import get_worker

            worker = get_worker()
            busy = host_threads.get(_host(worker.address), worker.state.nthreads)
        except (ImportError, ValueError):
            busy = 1
        threads = max(1, (os.cpu_count() or 1) // max(1, busy))
    return list(zip(cases, plan.run(cases, threads)))


#: What a record written before a key was recorded ran with: every sweep before the
#: integrator could be chosen ran Dormand–Prince 5(4).
_RECORDED_BEFORE = {"solver": "dopri5"}


def _inputs_path(out: str) -> str:
    return os.path.splitext(out)[0] + ".inputs.json"


def read_results(path: "str | os.PathLike[str]") -> Tuple[List[str], List[List[str]], int]:
    """Reads a results file: its header, its complete rows, and the number of bytes of an
    unfinished last line (a row cut off by an interruption), which is not returned."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.rfind(b"\n") + 1
    unfinished = len(data) - end
    rows = list(csv.reader(io.StringIO(data[:end].decode("utf-8"), newline="")))
    if not rows:
        return [], [], unfinished
    return rows[0], rows[1:], unfinished


def _replace(path: str, text: str) -> None:
    """Replaces `path` whole (write aside, then rename): an interruption keeps the old file."""
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _move_aside(out: str) -> Optional[str]:
    """Moves an earlier sweep's non-empty results (and inputs) to `<stem>.<n><ext>`."""
    if not (os.path.exists(out) and os.path.getsize(out) > 0):
        return None
    stem, ext = os.path.splitext(out)
    n = 1
    while os.path.exists(f"{stem}.{n}{ext}") or os.path.exists(f"{stem}.{n}.inputs.json"):
        n += 1
    kept = f"{stem}.{n}{ext}"
    os.replace(out, kept)
    if os.path.exists(_inputs_path(out)):
        os.replace(_inputs_path(out), f"{stem}.{n}.inputs.json")
    return kept


def _open_results(out: str, header: List[str], inputs: Dict[str, Any], ids: List[str], resume: bool) -> Set[str]:
    """Prepares `out` for appending; returns the ids already done (with resume)."""
    inputs_text = json.dumps(inputs, indent=1, sort_keys=True) + "\n"
    if resume and os.path.exists(out):
        old_header, rows, unfinished = read_results(out)
        if old_header and old_header != header:
            raise ValueError(
                f"{out}: header differs from this sweep's columns (file: {','.join(old_header)}; "
                f"this sweep: {','.join(header)}): use the same vary keys, or resume=False to start over"
            )
        if os.path.exists(_inputs_path(out)):
            with open(_inputs_path(out)) as f:
                old = json.load(f)
            for k, v in inputs.items():
                if old.get(k, _RECORDED_BEFORE.get(k)) != v:
                    raise ValueError(
                        f"{out}: written with another {k} than this sweep's: resume with the same "
                        "vehicle and settings, or resume=False to start over"
                    )
        known = set(ids)
        done: Set[str] = set()
        kept = []
        for r in rows:
            # Failed cases run again, and each case appears once.
            if len(r) == len(header) and r[-1] == "ok" and r[0] in known and r[0] not in done:
                done.add(r[0])
                kept.append(r)
        if len(kept) != len(rows) or unfinished or not old_header:
            _replace(out, csv_text(header, kept))
        _replace(_inputs_path(out), inputs_text)
        return done
    _move_aside(out)
    directory = os.path.dirname(os.path.abspath(out))
    os.makedirs(directory, exist_ok=True)
    _replace(_inputs_path(out), inputs_text)
    _replace(out, csv_text(header, []))
    return set()


def sweep(
    client: Any,
    vehicle: Optional[Vehicle] = None,
    speeds: Sequence[float] = (10 / 3.6, 20 / 3.6, 30 / 3.6),
    roads: Union[RoadLike, Sequence[RoadLike]] = ("random",),
    vary: Optional[Mapping[str, Sequence[Any]]] = None,
    duration: float = 30.0,
    *,
    dt_out: float = 0.01,
    solver: str = "auto",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    dt: float = 0.0005,
    chunk: int = 64,
    out: "str | os.PathLike[str]" = "trackride-sweep/results.csv",
    resume: bool = False,
    threads: Optional[int] = None,
) -> SweepTable:
    """Runs ``trackride.sweep(vehicle, speeds, roads, vary, duration, ...)`` on a Dask
    cluster, `chunk` cases per task, writing each row to `out` as its chunk finishes.

    Args:
        client: a ``dask.distributed.Client`` (``Client(LocalCluster())`` or
            ``Client("tcp://host:8786")``); None uses the current client.
        vehicle, speeds [m/s], roads, vary, duration [s], dt_out [s], solver, rtol,
            atol, dt [s]: as ``trackride.sweep``.
        chunk: cases per task. Larger chunks amortise the per-task overhead (a few
            milliseconds of scheduling and transfer); smaller ones balance the load and
            lose less to an interruption.
        out: the results file (the CLI's ``results.csv`` format); its settings are kept
            beside it in ``<stem>.inputs.json``.
        resume: keep the ``ok`` rows of an earlier run of this same sweep in `out` and run
            only the missing cases (refused if the vehicle, settings or columns differ).
            Without it an earlier file is kept as ``<stem>.<n>.csv`` and the sweep starts
            over.
        threads: Rust threads per task (default: the host's cores shared among the
            worker threads on that host).

    Returns:
        The whole sweep's ``SweepTable`` in case order, read back from `out`: equal, bit
        for bit, to the local ``trackride.sweep`` of the same arguments.
    """
    if client is None:
        from distributed import get_client

        client = get_client()
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk = {chunk!r}: a whole number of cases >= 1")
    out = os.fspath(out)
    plan = _plan(vehicle, speeds, roads, vary, duration, dt_out, solver, rtol, atol, dt)
    ids, header = plan.ids, plan.header
    # What a resumed sweep must share with the one that wrote the file (the case ids
    # carry the speeds, roads and swept values): the method, as the CLI's
    # sweep_inputs.json names it (auto by the rough roads' rule, so that it and the
    # method it resolves to there give the same rows).
    ran = plan.solver
    inputs = {
        "vehicle_toml": (vehicle or Vehicle.bmp1()).to_toml(),
        "duration_s": float(duration),
        "dt_out_s": float(dt_out),
        "rtol": float(rtol),
        "atol": float(atol),
        "solver": plan._resume_solver,
    }
    if "dt" in ran:  # a fixed step decides the rows as the tolerances do an adaptive pair's
        inputs["dt_s"] = ran["dt"]
    done = _open_results(out, header, inputs, ids, resume)
    todo = [i for i, case_id in enumerate(ids) if case_id not in done]

    if todo:
        workers = client.scheduler_info().get("workers", {})
        host_threads: Dict[str, int] = {}
        for address, info in workers.items():
            host = _host(address)
            host_threads[host] = host_threads.get(host, 0) + int(info.get("nthreads", 1))
        # The plan travels once to each worker (pickled as its arguments, planned again
        # there: variants and road profiles built once per worker, not once per task).
        # hash=False: a fresh key per sweep, so that the release of an earlier sweep's
        # equal plan cannot drop this one's.
        [shared] = client.scatter([plan], broadcast=True, hash=False)
        futures = [
            client.submit(_run_chunk, shared, todo[k : k + chunk], threads, host_threads, pure=False)
            for k in range(0, len(todo), chunk)
        ]
        from distributed import as_completed

        with open(out, "a", newline="") as f:
            writer = csv.writer(f, lineterminator="\n")
            try:
                for future in as_completed(futures):
                    # A chunk that raised (a lost worker, a cancelled task) stops the
                    # sweep; the rows written so far stay for resume=True.
                    rows = future.result()
                    writer.writerows(r for _, r in rows)
                    # Each chunk reaches the file before the next is taken: a killed
                    # client loses at most the chunks still running.
                    f.flush()
            finally:
                for fut in futures:
                    fut.cancel()

    _, rows, _ = read_results(out)
    index = {case_id: i for i, case_id in enumerate(ids)}
    ordered = sorted((r for r in rows if r and r[0] in index), key=lambda r: index[r[0]])
    speeds = plan.speeds
    return SweepTable(header, ordered, [speeds[index[r[0]]] for r in ordered])

