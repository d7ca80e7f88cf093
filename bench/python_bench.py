"""Cost of the Python layer and of Dask, measured on this machine.

1. A Python ``trackride.simulate`` call (samples kept as numpy columns, the summary as
   a dict) against the same run made entirely in Rust (road, simulation, run, no samples
   kept): the overhead per call, in CPU time of the calling thread (best and median of
   several runs, so that other processes on the machine count as little as they can)
   and, with ``--callgrind``, in instructions counted by valgrind (repeatable whatever
   else the machine runs).
2. Sweep throughput in cases per second: the local parallel sweep (rayon, every core)
   against ``trackride.dask.sweep`` on a LocalCluster of 1 and 2 workers, at several
   chunk sizes, and the per-chunk overhead that the chunk size must amortise.

    python bench/python_bench.py               # prints a Markdown report (bench/python.md)
    python bench/python_bench.py --callgrind   # adds the instruction counts (a few minutes)

Needs the trackride package (pip install ./crates/trackride-py) and dask[distributed].
"""

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import trackride as tr
import trackride.dask


def best(f, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


RUNS = [
    ("BMP-1, random road, 20 km/h, 30 s", "bmp1", "random", 30.0),
    ("BMP-1 seed, sine road, 20 km/h, 30 s", "bmp1-seed", "sine", 30.0),
    ("BMP-1, random road, 20 km/h, 3 s", "bmp1", "random", 3.0),
]


def _vehicle(name):
    return tr.Vehicle.bmp1() if name == "bmp1" else tr.Vehicle.bmp1_seed()


def simulate_overhead(out):
    out.append("## Python `simulate` against the Rust run (CPU time of the calling thread)\n")
    out.append("| run | Rust run: best / median | Python `simulate`: best / median | overhead: best / median |")
    out.append("|---|---|---|---|")
    for label, vname, road_spec, duration in RUNS:
        vehicle, road = _vehicle(vname), tr.Road(road_spec)
        tr.simulate(vehicle, road, duration=duration)  # warm up
        rust, py = [], []
        for _ in range(20):
            # Interleaved, so that a burst of load elsewhere hits both alike.
            t = time.thread_time()
            tr._trackride._time_run(vehicle, road, 20 / 3.6, duration, 0.01, 1)
            rust.append(time.thread_time() - t)
            t = time.thread_time()
            tr.simulate(vehicle, road, duration=duration)
            py.append(time.thread_time() - t)
        rb, rm, pb, pm = min(rust), statistics.median(rust), min(py), statistics.median(py)
        out.append(
            f"| {label} | {rb * 1e3:.1f} / {rm * 1e3:.1f} ms | {pb * 1e3:.1f} / {pm * 1e3:.1f} ms | "
            f"{(pb / rb - 1) * 100:+.1f} % / {(pm / rm - 1) * 100:+.1f} % |"
        )
    out.append("")


CALLGRIND_RUN = """
import sys, trackride as tr
v, r = tr.Vehicle.bmp1(), tr.Road("random")
n = int(sys.argv[2])
if sys.argv[1] == "rust":
    tr._trackride._time_run(v, r, 20 / 3.6, 30.0, 0.01, n)
else:
    for _ in range(n):
        tr.simulate(v, r)
"""


def callgrind_overhead(out):
    """Instructions per 30 s run: the difference between 4 runs and 1 in one process,
    divided by 3, so that the interpreter's start and the imports cancel."""
    counts = {}
    with tempfile.TemporaryDirectory() as tmp:
        script = os.path.join(tmp, "run.py")
        with open(script, "w") as f:
            f.write(CALLGRIND_RUN)
        for mode in ("rust", "py"):
            for n in (1, 4):
                cg = os.path.join(tmp, f"cg.{mode}.{n}")
                subprocess.run(
                    ["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}", sys.executable, script, mode, str(n)],
                    check=True,
                    capture_output=True,
                )
                with open(cg) as f:
                    total = re.search(r"^(?:summary|totals): (\d+)", f.read(), re.M)
                counts[mode, n] = int(total.group(1))
    rust = (counts["rust", 4] - counts["rust", 1]) / 3
    py = (counts["py", 4] - counts["py", 1]) / 3
    out.append("## Python `simulate` against the Rust run (instructions, valgrind --tool=callgrind)\n")
    out.append("| run | Rust run | Python `simulate` | overhead |")
    out.append("|---|---|---|---|")
    out.append(f"| {RUNS[0][0]} | {rust / 1e6:.1f} M | {py / 1e6:.1f} M | {(py / rust - 1) * 100:+.2f} % |")
    out.append("")


def chunk_overhead(client, plan, tasks=200):
    """Seconds per task of a round trip that runs no case: submit, schedule, run the
    empty chunk on a worker, send its result back, as `trackride.dask.sweep` does."""
    from distributed import as_completed

    [shared] = client.scatter([plan], broadcast=True, hash=False)
    t = time.perf_counter()
    futures = [client.submit(trackride.dask._run_chunk, shared, [], 1, {}, pure=False) for _ in range(tasks)]
    for f in as_completed(futures):
        f.result()
    return (time.perf_counter() - t) / tasks


STUDY = dict(
    speeds=list(np.linspace(5.0, 40.0, 8) / 3.6),
    roads=["iso8608:class=C,seed=1", "iso8608:class=D,seed=1"],
    vary={"shock_absorber.ratio": [0.6, 0.8, 1.0, 1.2, 1.4], "hull.mass": [5000.0, 5250.0, 5500.0, 5750.0, 6000.0]},
    duration=3.0,
)


def sweep_throughput(out):
    from dask.distributed import Client, LocalCluster

    vehicle = tr.Vehicle.bmp1()
    plan = tr._plan(vehicle, STUDY["speeds"], STUDY["roads"], STUDY["vary"], STUDY["duration"], 0.01, 1e-6, 1e-8)
    n = len(plan)
    tr.sweep(vehicle, **{**STUDY, "speeds": STUDY["speeds"][:1]})  # warm up
    cpu = os.cpu_count()
    local, _ = best(lambda: tr.sweep(vehicle, **STUDY), 3)
    local1, _ = best(lambda: tr.sweep(vehicle, **STUDY, threads=1), 2)
    out.append(f"## Sweep throughput ({n} cases of {STUDY['duration']:g} s, BMP-1 on ISO 8608 C and D roads)\n")
    out.append("Wall times, best of three (the local sweeps) or one run (Dask).\n")
    out.append("| runner | chunk | wall time | cases/s | against the local sweep |")
    out.append("|---|---|---|---|---|")
    out.append(f"| local `trackride.sweep`, 1 thread | – | {local1:.2f} s | {n / local1:.0f} | {local / local1:.2f} |")
    out.append(f"| local `trackride.sweep`, {cpu} threads | – | {local:.2f} s | {n / local:.0f} | 1.00 |")
    per_task = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as cluster, Client(
                cluster
            ) as client:
                trackride.dask.sweep(
                    client, vehicle, **{**STUDY, "speeds": STUDY["speeds"][:1]}, chunk=10, out=f"{tmp}/warm.csv"
                )
                for chunk in (1, 4, 16, 64, 200):
                    t = time.perf_counter()
                    trackride.dask.sweep(client, vehicle, **STUDY, chunk=chunk, out=f"{tmp}/r{workers}_{chunk}.csv")
                    wall = time.perf_counter() - t
                    out.append(
                        f"| Dask LocalCluster, {workers} worker{'s' if workers > 1 else ''} | {chunk} | {wall:.2f} s | "
                        f"{n / wall:.0f} | {local / wall:.2f} |"
                    )
                per_task[workers] = chunk_overhead(client, plan)
    out.append("")
    case = local1 / n
    for workers, c in per_task.items():
        amortised = int(np.ceil(c / (0.05 * case)))
        out.append(
            f"- per-chunk overhead on {workers} worker(s), measured with empty chunks: {c * 1e3:.2f} ms per task, "
            f"against {case * 1e3:.1f} ms of one case on one core: chunks of {amortised} cases or more keep it "
            f"under 5 % of the chunk's work."
        )
    out.append("")


def main():
    out = [
        "# trackride from Python: overhead and throughput",
        "",
        f"Measured by `python bench/python_bench.py` on {os.cpu_count()} cores, Python "
        f"{sys.version.split()[0]}; medians or best of several runs.",
        "",
    ]
    load = open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"
    out.append(f"Load average of the machine at the start: {load} (other processes share its cores).\n")
    simulate_overhead(out)
    if "--callgrind" in sys.argv:
        callgrind_overhead(out)
    sweep_throughput(out)
    text = "\n".join(out)
    print(text)


if __name__ == "__main__":
    main()
