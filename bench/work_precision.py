#!/usr/bin/env python3
"""Work against precision of trackride's adaptive methods (dopri5, tsit5, dop853, vern6) on

- the seed model (`bmp1-seed`) on the 30 mm sine road (wavelength 6 m), 20 km/h, 30 s;
- the complete model (`bmp1`) on its default random road, 20 km/h, 30 s;

at rtol 1e-3 … 1e-10 (atol = rtol/100). The error of a run is the largest deviation of
z_hull and pitch over all 3001 samples from a converged reference (DOP853 at rtol
1e-13, atol 1e-15), divided by the reference's range. Work is the number of
right-hand-side evaluations and the integration time (`wall_time_s.integration` of
summary.json, best of --runs). Writes bench/work_precision.md (the table behind the
rule of `Method::Auto`) and bench/work_precision.svg (error against time).

Run from the repository root after `cargo build --release -p trackride-cli`:

    python3 bench/work_precision.py            # about a minute on 2 cores

Needs numpy; matplotlib for the plot (skipped without it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
METHODS = ["dopri5", "tsit5", "dop853", "vern6"]
RTOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
REFERENCE = (1e-13, 1e-15)
MODELS = [
    ("seed, sine 30 mm", ["--vehicle", "bmp1-seed", "--road", "sine:amplitude=0.03,wavelength=6"]),
    ("complete, random", ["--vehicle", "bmp1", "--road", "random"]),
]


def simulate(tr, args, method, rtol, atol, out):
    cmd = [tr, "simulate", *args, "--speed", "20km/h", "--duration", "30s", "--solver", method,
           "--rtol", repr(rtol), "--atol", repr(atol), "--no-plots", "--json", "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    summary = json.loads(p.stdout)
    d = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    return summary, {k: np.asarray(d[k]) for k in ("z_hull", "pitch")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trackride", default=str(ROOT / "target" / "release" / "trackride"))
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, margs in MODELS:
            _, ref = simulate(args.trackride, margs, "dop853", *REFERENCE, tmp / "ref")
            for method in METHODS:
                for rtol in RTOLS:
                    best = float("inf")
                    for r in range(args.runs):
                        s, series = simulate(args.trackride, margs, method, rtol, rtol * 1e-2, tmp / f"r{r}")
                        best = min(best, s["wall_time_s"]["integration"])
                    err = max(float(np.max(np.abs(series[k] - ref[k])) / np.ptp(ref[k])) for k in ref)
                    st = s["solver_stats"] if "solver_stats" in s else s["solver"]
                    rows.append(dict(model=name, method=method, rtol=rtol, err=err, time=best,
                                     rhs=st["rhs_evaluations"], steps=st["accepted_steps"],
                                     rejected=st["rejected_steps"]))
                    print(f"{name:18} {method:7} rtol {rtol:.0e}: err {err:.2e}, rhs {st['rhs_evaluations']:8}, "
                          f"{best * 1e3:8.2f} ms", flush=True)
    lines = ["# Work against precision of trackride's adaptive methods", "",
             "Written by `bench/work_precision.py`: 30 s at 20 km/h, atol = rtol/100; error = the",
             "largest |z_hull, pitch − reference| over the 3001 samples divided by the reference's",
             f"range, the reference being DOP853 at rtol {REFERENCE[0]:g}; time = the integration",
             f"(`wall_time_s.integration`), best of {args.runs}. Machine: {os.cpu_count()} cores, "
             f"load average {os.getloadavg()[0]:.2f} at the end.", ""]
    for name, _ in MODELS:
        lines += [f"## {name}", "",
                  "| rtol | method | error / range | rhs evaluations | accepted | rejected | time [ms] | ns per rhs |",
                  "|---:|---|---:|---:|---:|---:|---:|---:|"]
        for rtol in RTOLS:
            sel = [r for r in rows if r["model"] == name and r["rtol"] == rtol]
            fewest = min(sel, key=lambda r: r["rhs"])["method"]
            for r in sel:
                mark = " **(fewest)**" if r["method"] == fewest else ""
                lines.append(f"| {rtol:.0e} | {r['method']}{mark} | {r['err']:.2e} | {r['rhs']} | {r['steps']} | "
                             f"{r['rejected']} | {r['time'] * 1e3:.2f} | {r['time'] / r['rhs'] * 1e9:.0f} |")
        lines.append("")
    (BENCH / "work_precision.md").write_text("\n".join(lines) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot")
        return
    fig, axes = plt.subplots(1, len(MODELS), figsize=(11, 4.2))
    for ax, (name, _) in zip(axes, MODELS):
        for method in METHODS:
            sel = [r for r in rows if r["model"] == name and r["method"] == method]
            ax.loglog([r["time"] * 1e3 for r in sel], [r["err"] for r in sel], "o-", label=method)
        ax.set_title(name)
        ax.set_xlabel("integration time [ms]")
        ax.set_ylabel("error / range")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(BENCH / "work_precision.svg")


if __name__ == "__main__":
    main()
