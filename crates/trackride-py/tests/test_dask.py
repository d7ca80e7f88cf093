"""Sweeps on a Dask cluster equal the local sweep, and resume after being killed."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

distributed = pytest.importorskip("distributed")

import trackride as tr  # noqa: E402
import trackride.dask  # noqa: E402
from trackride.dask import read_results  # noqa: E402

KW = dict(
    speeds=[6 / 3.6, 12 / 3.6, 18 / 3.6, 24 / 3.6],
    roads=["iso8608:class=D,seed=5", "sine:amplitude=0.04,wavelength=5"],
    vary={"shock_absorber.ratio": [0.8, 1.0, 1.2], "hull.mass": [5000.0, 5500.0]},
    duration=3.0,
)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


@pytest.fixture(scope="module")
def local():
    return tr.sweep(tr.Vehicle.bmp1(), **KW)


def test_a_two_worker_sweep_equals_the_local_sweep(client, local, tmp_path):
    out = tmp_path / "study" / "results.csv"
    d = trackride.dask.sweep(client, tr.Vehicle.bmp1(), **KW, chunk=5, out=out)
    assert len(d) == 48
    assert d.text_rows == local.text_rows
    for name in local.columns:
        a, b = local[name], d[name]
        assert a.dtype == b.dtype and (a == b).all() or (a != a).all() == (b != b).all(), name
    header, rows, unfinished = read_results(out)
    assert header == local.header and unfinished == 0
    assert sorted(rows) == sorted(local.text_rows)
    # A new sweep into the same file keeps the earlier rows aside.
    trackride.dask.sweep(client, tr.Vehicle.bmp1(), **{**KW, "speeds": [6 / 3.6]}, chunk=50, out=out)
    assert sorted(read_results(tmp_path / "study" / "results.1.csv")[1]) == sorted(local.text_rows)
    assert len(read_results(out)[1]) == 12


def test_a_dask_sweep_runs_the_solver_asked_for_and_resumes_only_with_it(client, tmp_path):
    kw = dict(speeds=[10 / 3.6, 20 / 3.6], roads=["sine:amplitude=0.02,wavelength=6"], duration=1.0)
    out = tmp_path / "results.csv"
    local = tr.sweep(tr.Vehicle.bmp1(), **kw, solver="dop853")
    d = trackride.dask.sweep(client, tr.Vehicle.bmp1(), **kw, solver="dop853", chunk=1, out=out)
    assert d.text_rows == local.text_rows
    assert d.text_rows != tr.sweep(tr.Vehicle.bmp1(), **kw).text_rows
    inputs = out.with_name("results.inputs.json")
    assert json.loads(inputs.read_text())["solver"] == "dop853"
    with pytest.raises(ValueError, match="another solver"):
        trackride.dask.sweep(client, tr.Vehicle.bmp1(), **kw, solver="dopri5", out=out, resume=True)
    # A record from before the method was recorded ran Dormand–Prince 5(4): it resumes
    # under the default, auto, which runs it at rtol 1e-6 on a grid road (on the sine,
    # whose spline ground is smooth, auto runs Tsit5 there).
    rough = dict(kw, roads=["random"])
    earlier = tmp_path / "earlier.csv"
    trackride.dask.sweep(client, tr.Vehicle.bmp1(), **rough, solver="dopri5", out=earlier)
    record = earlier.with_name("earlier.inputs.json")
    old = json.loads(record.read_text())
    del old["solver"]
    record.write_text(json.dumps(old))
    again = trackride.dask.sweep(client, tr.Vehicle.bmp1(), **rough, out=earlier, resume=True)
    assert again.text_rows == tr.sweep(tr.Vehicle.bmp1(), **rough).text_rows


SCRIPT = textwrap.dedent(
    """
    import sys, time
    import distributed
    import trackride as tr, trackride.dask as td
    KW = {kw!r}
    run_chunk = td._run_chunk
    def slow_chunk(*args):
        # Test scaffolding: slow enough that the parent kills the sweep mid-way.
        time.sleep(0.1)
        return run_chunk(*args)
    td._run_chunk = slow_chunk
    if __name__ == "__main__":
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
            with distributed.Client(c) as client:
                print("started", flush=True)
                td.sweep(client, tr.Vehicle.bmp1(), **KW, chunk=2, out=sys.argv[1])
    """
)


def test_a_killed_sweep_resumes_without_repeating_or_losing_a_case(client, local, tmp_path):
    out = tmp_path / "results.csv"
    script = tmp_path / "run.py"
    script.write_text(SCRIPT.format(kw=KW))
    p = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    rows = []
    while time.time() < deadline:
        if out.exists():
            rows = read_results(out)[1]
            if len(rows) >= 8:
                break
        if p.poll() is not None:
            pytest.fail(f"the sweep ended before it was killed: {p.stderr.read().decode()}")
        time.sleep(0.01)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    before = read_results(out)[1]
    assert 8 <= len(before) < 48, len(before)
    # A kill can cut a row in half: the resume drops an unfinished last line.
    with open(out, "a") as f:
        f.write('"v=6km/h|road=sine:amplitude=0.04,wavelength=5|shock_absorber.ratio=0.8|hull.mass=5000.0",6,"sine')
    assert read_results(out)[2] > 0

    with pytest.raises(ValueError, match="duration_s"):
        trackride.dask.sweep(client, tr.Vehicle.bmp1(), **{**KW, "duration": 2.0}, chunk=4, out=out, resume=True)
    d = trackride.dask.sweep(client, tr.Vehicle.bmp1(), **KW, chunk=4, out=out, resume=True)
    header, after, unfinished = read_results(out)
    ids = [r[0] for r in after]
    assert unfinished == 0
    assert len(ids) == len(set(ids)) == 48, "a case was repeated or lost"
    # The rows done before the kill were kept, not run again.
    assert after[: len(before)] == before
    assert sorted(after) == sorted(local.text_rows)
    assert d.text_rows == local.text_rows


def test_a_scheduler_address_works_as_a_local_cluster(local, tmp_path):
    # A real scheduler and worker started as on a cluster's nodes, reached by address.
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    dask_cli = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(dask_cli + ["--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
    ]
    try:
        procs.append(
            subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "2",
                              "--nthreads", "1", "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        )
        with distributed.Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            d = trackride.dask.sweep(client, tr.Vehicle.bmp1(), **KW, chunk=6, out=tmp_path / "results.csv")
        assert d.text_rows == local.text_rows
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
