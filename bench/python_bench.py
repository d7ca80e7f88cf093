"""Cost of the Python layer and of Dask, measured on this machine.

1. A Python ``trackride.simulate`` call (samples kept as numpy columns, the summary as
   a dict) against the same run made entirely in Rust (road, simulation, run, no samples
   kept): the overhead per call.
2. Sweep throughput in cases per second: the local parallel sweep (rayon, every core)
   against ``trackride.dask.sweep`` on a LocalCluster of 1 and 2 workers, at several
   chunk sizes, and the per-chunk overhead that the chunk size must amortise.

    python bench/python_bench.py            # prints a Markdown report (bench/python.md)

Needs the trackride package (pip install ./crates/trackride-py) and dask[distributed].
"""

import os
import statistics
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


def simulate_overhead(out):
    out.append("## Python `simulate` against the Rust run\n")
    out.append("| run | Rust run (median) | Python `simulate` (median) | overhead |")
    out.append("|---|---|---|---|")
    for label, vehicle, road, duration in [
        ("BMP-1, random road, 20 km/h, 30 s", tr.Vehicle.bmp1(), tr.Road("random"), 30.0),
        ("BMP-1 seed, sine road, 20 km/h, 30 s", tr.Vehicle.bmp1_seed(), tr.Road("sine"), 30.0),
        ("BMP-1, random road, 20 km/h, 3 s", tr.Vehicle.bmp1(), tr.Road("random"), 3.0),
    ]:
        tr.simulate(vehicle, road, duration=duration)  # warm up
        n = 15
        rust = statistics.median(tr._trackride._time_run(vehicle, road, 20 / 3.6, duration, 0.01, n))
        _, py = best(lambda: tr.simulate(vehicle, road, duration=duration), n)
        out.append(
            f"| {label} | {rust * 1e3:.1f} ms | {py * 1e3:.1f} ms | {(py / rust - 1) * 100:+.1f} % ({(py - rust) * 1e3:.2f} ms) |"
        )
    out.append("")


STUDY = dict(
    speeds=list(np.linspace(5.0, 40.0, 8) / 3.6),
    roads=["iso8608:class=C,seed=1", "iso8608:class=D,seed=1"],
    vary={"shock_absorber.ratio": [0.6, 0.8, 1.0, 1.2, 1.4], "hull.mass": [5000.0, 5250.0, 5500.0, 5750.0, 6000.0]},
    duration=3.0,
)


def sweep_throughput(out):
    from dask.distributed import Client, LocalCluster

    vehicle = tr.Vehicle.bmp1()
    n = len(tr._plan(vehicle, STUDY["speeds"], STUDY["roads"], STUDY["vary"], STUDY["duration"], 0.01, 1e-6, 1e-8))
    tr.sweep(vehicle, **{**STUDY, "speeds": STUDY["speeds"][:1]})  # warm up
    local, _ = best(lambda: tr.sweep(vehicle, **STUDY), 2)
    local1, _ = best(lambda: tr.sweep(vehicle, **STUDY, threads=1), 1)
    out.append(f"## Sweep throughput ({n} cases of {STUDY['duration']:g} s, BMP-1 on ISO 8608 C and D roads)\n")
    out.append("| runner | chunk | wall time | cases/s | against the local sweep |")
    out.append("|---|---|---|---|---|")
    out.append(f"| local `trackride.sweep`, 1 thread | – | {local1:.2f} s | {n / local1:.0f} | {local / local1:.2f} |")
    out.append(f"| local `trackride.sweep`, {os.cpu_count()} threads | – | {local:.2f} s | {n / local:.0f} | 1.00 |")
    per_chunk = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as cluster, Client(
                cluster
            ) as client:
                trackride.dask.sweep(client, vehicle, **{**STUDY, "speeds": STUDY["speeds"][:1]}, chunk=10, out=f"{tmp}/warm.csv")
                times = {}
                for chunk in (1, 4, 16, 64, 256):
                    t = time.perf_counter()
                    trackride.dask.sweep(client, vehicle, **STUDY, chunk=chunk, out=f"{tmp}/r{workers}_{chunk}.csv")
                    times[chunk] = time.perf_counter() - t
                    out.append(
                        f"| Dask LocalCluster, {workers} worker{'s' if workers > 1 else ''} | {chunk} | {times[chunk]:.2f} s | "
                        f"{n / times[chunk]:.0f} | {local / times[chunk]:.2f} |"
                    )
                # Tasks differ only in count between chunk 1 and 64: the difference per
                # extra task is the per-chunk overhead (scheduling, transfer, writing).
                per_chunk[workers] = (times[1] - times[64]) / (n - -(-n // 64))
    out.append("")
    for workers, c in per_chunk.items():
        case = local1 / n
        out.append(
            f"- per-chunk overhead with {workers} worker(s): {c * 1e3:.1f} ms per task "
            f"(one case costs {case * 1e3:.1f} ms on one core): a chunk of "
            f"{max(1, int(np.ceil(c / case * 20)))} cases or more keeps it under 5 %."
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
    simulate_overhead(out)
    sweep_throughput(out)
    text = "\n".join(out)
    print(text)


if __name__ == "__main__":
    main()
