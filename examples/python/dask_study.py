"""A 10 000-case design study of the BMP-1's suspension on a Dask cluster.

10 speeds × 4 roads (ISO 8608 classes C and D, two realisations each) × 5 damper
installation ratios × 5 torsion-bar diameters × 10 hull masses = 10 000 cases, each a
short run (3 s by default, so the whole study takes a few minutes on a laptop). The
cases go to the workers in chunks; every finished chunk's rows are appended to
``dask-study/results.csv`` at once, so an interrupted study carries on with
``--resume`` where it stopped.

    python examples/python/dask_study.py                      # a LocalCluster here
    python examples/python/dask_study.py --scheduler tcp://head:8786   # a real cluster
    python examples/python/dask_study.py --resume             # carry on after a stop

Moving from the laptop to a cluster is the one line that makes the ``Client``.
"""

import argparse
import time

import numpy as np

import trackride
import trackride.dask


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    p.add_argument("--duration", type=float, default=3.0, help="simulated time per case [s] (default 3)")
    p.add_argument("--chunk", type=int, default=100, help="cases per task (default 100)")
    p.add_argument("--out", default="dask-study/results.csv")
    p.add_argument("--resume", action="store_true", help="keep the finished rows of --out and run the rest")
    a = p.parse_args()

    from dask.distributed import Client, LocalCluster

    if a.scheduler:
        client = Client(a.scheduler)
    else:
        client = Client(LocalCluster(n_workers=a.workers, threads_per_worker=1, dashboard_address=None))
    print(client)

    speeds = list(np.linspace(5.0, 50.0, 10) / 3.6)  # 5..50 km/h, in m/s
    roads = [f"iso8608:class={c},seed={s}" for c in "CD" for s in (1, 2)]
    vary = {
        "shock_absorber.ratio": [0.6, 0.8, 1.0, 1.2, 1.4],
        "torsion_bar.diameter": [0.036, 0.037, 0.038, 0.039, 0.040],  # m
        "hull.mass": list(np.linspace(5000.0, 6000.0, 10)),  # kg
    }
    started = time.perf_counter()
    table = trackride.dask.sweep(
        client,
        trackride.Vehicle.bmp1(),
        speeds=speeds,
        roads=roads,
        vary=vary,
        duration=a.duration,
        chunk=a.chunk,
        out=a.out,
        resume=a.resume,
    )
    elapsed = time.perf_counter() - started
    ok = table["status"] == "ok"
    print(f"{len(table)} cases ({ok.sum()} ok) in {elapsed:.1f} s: {len(table) / elapsed:.0f} cases/s; rows in {a.out}")

    # The damper ratio that minimises the mean absorbed power, per road class and speed.
    cls = np.array([r.split("class=")[1][0] for r in table["road"]])
    print("best shock_absorber.ratio by mean absorbed power [W] at the seat:")
    print("  speed   " + "".join(f"class {c:<12}" for c in "CD"))
    for v in sorted(set(table["speed_kmh"])):
        cells = []
        for c in "CD":
            sel = ok & (table["speed_kmh"] == v) & (cls == c)
            ratios = sorted(set(table["shock_absorber.ratio"][sel]))
            means = [table["absorbed_power"][sel & (table["shock_absorber.ratio"] == r)].mean() for r in ratios]
            k = int(np.argmin(means))
            cells.append(f"{ratios[k]:.1f} ({means[k]:7.3f} W)  ")
        print(f"  {v:5.0f} km/h " + "".join(cells))
    client.close()


if __name__ == "__main__":
    main()
