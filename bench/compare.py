#!/usr/bin/env python3
"""Side-by-side speed and accuracy: trackride (Rust) against an independent
scipy implementation of the same model (bench/peer/trackride_peer.py).

Run through bench/compare.sh, which makes the virtual environment and builds
trackride first. Writes bench/results.md and prints the same tables.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
PEER = BENCH / "peer" / "trackride_peer.py"
# The peer implements the seed's model: point contact, no tyre damping, no track.
VEHICLE = ROOT / "vehicles" / "bmp1-seed.toml"

TOLERANCES = [(1e-6, 1e-8), (1e-9, 1e-11)]
REFERENCE = (1e-12, 1e-14)
SPEED_KMH = 20.0
DURATION_S = 30.0
AGREE = 1e-4  # agreement criterion, fraction of the range


def run(cmd, **kw):
    """Run a command; return (wall seconds, stdout). Fail loudly with its stderr."""
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"command failed ({p.returncode}): {' '.join(map(str, cmd))}\n{p.stderr}")
    return wall, p.stdout


def read_series(path):
    d = np.genfromtxt(path, delimiter=",", names=True)
    return {k: np.asarray(d[k]) for k in ("t", "z_hull", "pitch")}


def rel_maxdiff(a, b, ref):
    """max |a - b| over all samples divided by the range (max - min) of ref."""
    return float(np.max(np.abs(a - b)) / np.ptp(ref))


class Bench:
    def __init__(self, trackride: str, tmp: Path, tr_runs: int, peer_runs: int, peer_slow_s: float):
        self.tr = trackride
        self.tmp = tmp
        self.tr_runs = tr_runs
        self.peer_runs = peer_runs
        self.peer_slow_s = peer_slow_s
        self.python = sys.executable
        self.count = 0

    def trackride(self, road, rtol, atol, runs):
        """Best whole-process and best simulation-alone wall times of `runs` `trackride
        simulate` processes, its series, its summary. Simulation alone is the summary's
        `wall_time_s.integration`: the integration without formatting and writing output."""
        best = best_sim = float("inf")
        for _ in range(runs):
            self.count += 1
            out = self.tmp / f"tr{self.count}"
            shutil.rmtree(out, ignore_errors=True)
            cmd = [self.tr, "simulate", "--vehicle", str(VEHICLE), "--road", road,
                   "--speed", f"{SPEED_KMH:g}km/h", "--duration", f"{DURATION_S:g}s",
                   "--rtol", repr(rtol), "--atol", repr(atol), "--no-plots", "--json",
                   "--out", str(out)]
            wall, stdout = run(cmd)
            best = min(best, wall)
            summary = json.loads(stdout)
            best_sim = min(best_sim, summary["wall_time_s"]["integration"])
        return best, best_sim, read_series(out / "timeseries.csv"), summary

    def peer(self, road, rtol, atol):
        """Best solve and whole-script wall times (best of peer_runs, or 1 if slow)."""
        best_solve = best_script = float("inf")
        self.count += 1
        out = self.tmp / f"peer{self.count}.csv"
        runs = 0
        while True:
            cmd = [self.python, str(PEER), "--vehicle", str(VEHICLE), "--road", road,
                   "--speed-kmh", f"{SPEED_KMH:g}", "--duration", f"{DURATION_S:g}",
                   "--rtol", repr(rtol), "--atol", repr(atol), "--out", str(out), "--json"]
            wall, stdout = run(cmd)
            info = json.loads(stdout)
            best_solve = min(best_solve, info["solve_wall_s"])
            best_script = min(best_script, wall)
            runs += 1
            if runs >= self.peer_runs or info["solve_wall_s"] > self.peer_slow_s:
                break
        return best_solve, best_script, runs, read_series(out), info


def fmt(x, spec=".1e"):
    return format(x, spec)


def machine_info():
    info = {}
    info["date"] = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    info["nproc"] = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info["cpu"] = cpu
    info["kernel"] = platform.platform()
    info["python"] = platform.python_version()
    info["numpy"] = np.__version__
    info["scipy"] = scipy.__version__
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True)
    info["rustc"] = rustc.stdout.strip() or "unknown"
    git = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip()
    info["trackride"] = (git or "unknown") + (" (work tree with uncommitted changes)" if dirty else "")
    blas = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE") if k in os.environ}
    info["openblas_env"] = ", ".join(f"{k}={v}" for k, v in blas.items()) or "not set"
    return info


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trackride", default=str(ROOT / "target" / "release" / "trackride"),
                    help="trackride binary (built by compare.sh)")
    ap.add_argument("--trackride-runs", type=int, default=5)
    ap.add_argument("--peer-runs", type=int, default=3)
    ap.add_argument("--peer-slow", type=float, default=10.0,
                    help="a peer solve longer than this many seconds is run only once")
    ap.add_argument("--no-rough", action="store_true",
                    help="skip the supplementary unsmoothed class B road")
    ap.add_argument("--out", default=str(BENCH / "results.md"))
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="trackride-bench-"))
    load_start = os.getloadavg()
    started = time.perf_counter()
    bench = Bench(args.trackride, tmp, args.trackride_runs, args.peer_runs, args.peer_slow)

    # the random road, written once, the same files for both tools
    road_b = tmp / "road_b.csv"
    run([args.trackride, "road", "--road", "iso8608:class=B,seed=1", "--length", "200",
         "--dx", "0.05", "--out", str(road_b)])
    # The smooth random road: the class B road through a 0.5 m moving average (11
    # samples), so that no tyre lifts off. On the raw road, point contact makes the
    # undamped middle wheels hop and the trajectory becomes sensitive to round-off (see
    # the README), so there no two integrations agree past a few seconds.
    d = np.genfromtxt(road_b, delimiter=",", names=True)
    k = 11
    z = np.convolve(np.pad(d["z"], k // 2, mode="edge"), np.ones(k) / k, mode="valid")
    road_s = tmp / "road_b_smooth.csv"
    np.savetxt(road_s, np.column_stack((d["x"], z)), delimiter=",", header="x,z",
               comments="", fmt="%.10g")
    scenarios = [
        ("sine, A = 20 mm, λ = 6 m", "sine:amplitude=0.02,wavelength=6",
         "`sine:amplitude=0.02,wavelength=6`"),
        ("smooth random road: ISO 8608 class B (seed 1), 0.5 m moving average", f"file:{road_s}",
         "`file:road_b_smooth.csv`: `trackride road --road iso8608:class=B,seed=1 --length 200 "
         "--dx 0.05` through an 11-sample (0.5 m) moving average, so that no tyre lifts off"),
    ]
    if not args.no_rough:
        scenarios.append(("supplementary: the raw class B road (tyres lift off)", f"file:{road_b}",
                          "`file:road_b.csv`, the class B road unsmoothed"))

    sections = []
    for title, road, road_md in scenarios:
        print(f"\n## {title}", flush=True)
        ref_wall, _, ref, ref_sum = bench.trackride(road, *REFERENCE, runs=1)
        print(f"reference: trackride rtol {REFERENCE[0]:g} atol {REFERENCE[1]:g}: "
              f"{ref_wall:.2f} s, {ref_sum['solver_stats']['rhs_evaluations']} RHS evaluations",
              flush=True)
        rows = []
        for rtol, atol in TOLERANCES:
            tr_wall, tr_sim, tr, tr_sum = bench.trackride(road, rtol, atol, runs=args.trackride_runs)
            print(f"  rtol {rtol:g}: trackride {tr_sim * 1e3:.1f} ms simulation, {tr_wall * 1e3:.0f} ms "
                  "process; running the peer ...", flush=True)
            p_solve, p_script, p_runs, pe, p_info = bench.peer(road, rtol, atol)
            if not (np.array_equal(tr["t"].shape, pe["t"].shape) and np.allclose(tr["t"], pe["t"])):
                sys.exit(f"{title}: the two time grids differ")
            dz = np.abs(pe["z_hull"] - tr["z_hull"]) / np.ptp(tr["z_hull"])
            beyond = np.nonzero(dz > AGREE)[0]
            row = {
                "rtol": rtol, "atol": atol,
                "tr_ms": tr_wall * 1e3, "tr_sim_ms": tr_sim * 1e3, "tr_nfev": tr_sum["solver_stats"]["rhs_evaluations"],
                "p_solve": p_solve, "p_script": p_script, "p_runs": p_runs, "p_nfev": p_info["nfev"],
                "dz": rel_maxdiff(pe["z_hull"], tr["z_hull"], tr["z_hull"]),
                "dp": rel_maxdiff(pe["pitch"], tr["pitch"], tr["pitch"]),
                "split_t": float(tr["t"][beyond[0]]) if beyond.size else None,
                "tr_ez": rel_maxdiff(tr["z_hull"], ref["z_hull"], ref["z_hull"]),
                "tr_ep": rel_maxdiff(tr["pitch"], ref["pitch"], ref["pitch"]),
                "p_ez": rel_maxdiff(pe["z_hull"], ref["z_hull"], ref["z_hull"]),
                "p_ep": rel_maxdiff(pe["pitch"], ref["pitch"], ref["pitch"]),
                "tr_rms_z": float(np.sqrt(np.mean(tr["z_hull"] ** 2))),
                "p_rms_z": float(np.sqrt(np.mean(pe["z_hull"] ** 2))),
                "tr_rms_p": float(np.sqrt(np.mean(tr["pitch"] ** 2))),
                "p_rms_p": float(np.sqrt(np.mean(pe["pitch"] ** 2))),
            }
            rows.append(row)
        sec = render_section(title, road_md, ref_sum, rows)
        print(sec, flush=True)
        sections.append(sec)

    total = time.perf_counter() - started
    load_end = os.getloadavg()
    info = machine_info()
    doc = render_doc(sections, info, load_start, load_end, total, args)
    Path(args.out).write_text(doc)
    print(f"\nwrote {args.out} ({total:.0f} s in all)")
    if args.keep:
        print(f"kept {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)


def render_section(title, road_md, ref_sum, rows):
    st = ref_sum["static"]
    lines = [f"### {title}", "",
             f"Road {road_md}; the seed's BMP-1 (`vehicles/bmp1-seed.toml`), {SPEED_KMH:g} km/h, "
             f"{DURATION_S:g} s, output every 0.01 s. Mean tyre lift-off fraction "
             f"(trackride, reference run): {ref_sum.get('mean_lift_off_fraction', 0):.3f}.", "",
             "| rtol / atol | trackride simulation · process | peer solve · script | "
             "**peer solve / trackride simulation** | peer script / trackride process | "
             "RHS evals trackride · peer | "
             "Δz_hull / range | Δpitch / range | trackride err z · pitch | peer err z · pitch |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        runs = f" (best of {r['p_runs']})" if r["p_runs"] > 1 else " (1 run)"
        lines.append(
            f"| {r['rtol']:g} / {r['atol']:g} | {r['tr_sim_ms']:.1f} ms · {r['tr_ms']:.0f} ms | "
            f"{r['p_solve']:.2f} s{runs} · {r['p_script']:.2f} s | "
            f"**{r['p_solve'] * 1e3 / r['tr_sim_ms']:.0f}×** | "
            f"{r['p_script'] * 1e3 / r['tr_ms']:.0f}× | {r['tr_nfev']} · {r['p_nfev']} | "
            f"{fmt(r['dz'])} | {fmt(r['dp'])} | {fmt(r['tr_ez'])} · {fmt(r['tr_ep'])} | "
            f"{fmt(r['p_ez'])} · {fmt(r['p_ep'])} |")
    lines.append("")
    notes = []
    for r in rows:
        if r["split_t"] is not None:
            notes.append(f"at rtol {r['rtol']:g} the two series first differ by more than "
                         f"{AGREE:g} of the range at t = {r['split_t']:.2f} s")
    if notes:
        lines.append("Where they part: " + "; ".join(notes) + ".")
        lines.append("RMS of z_hull (trackride · peer): " + "; ".join(
            f"rtol {r['rtol']:g}: {r['tr_rms_z'] * 1e3:.2f} · {r['p_rms_z'] * 1e3:.2f} mm" for r in rows)
            + ". RMS of pitch: " + "; ".join(
            f"rtol {r['rtol']:g}: {r['tr_rms_p'] * 1e3:.3f} · {r['p_rms_p'] * 1e3:.3f} mrad" for r in rows)
            + ".")
        lines.append("")
    return "\n".join(lines)


def render_doc(sections, info, load_start, load_end, total, args):
    la = lambda l: " ".join(f"{x:.2f}" for x in l)
    head = f"""# trackride against an independent scipy implementation

Generated by `bash bench/compare.sh` on {info['date']} ({total:.0f} s in all).

- **trackride**: the release binary, `trackride simulate ... --no-plots --json`, best of
  {args.trackride_runs} runs; built-in Dormand–Prince 5(4). *Simulation* is the
  integration alone as the run reports it in `summary.json` (`wall_time_s.integration`:
  stepping, output interpolation and the summary statistics, without formatting and
  writing the CSV), *process* the whole process (vehicle file, equilibrium, integration,
  45-column `timeseries.csv`, `summary.json`).
- **peer**: `bench/peer/trackride_peer.py`, the DESIGN.md model in numpy with
  `scipy.integrate.solve_ivp(method="RK45")` (Dormand–Prince 5(4)), `t_eval` every
  0.01 s. *Solve* is `solve_ivp` alone (timed inside the script), *script* the whole
  Python process (imports, TOML, equilibrium by `fsolve`, solve, CSV); best of
  {args.peer_runs}, or 1 run when the solve takes more than {args.peer_slow:g} s.
- **Δ / range**: the largest |peer − trackride| over all 3001 samples at the same
  tolerance, divided by max − min of the trackride series.
- **err**: each tool's largest deviation from the reference, trackride at rtol
  {REFERENCE[0]:g} / atol {REFERENCE[1]:g}, divided by the reference's range.

"""
    tail = f"""
## Machine

| | |
|---|---|
| CPU | {info['cpu']} |
| nproc | {info['nproc']} |
| load average (1, 5, 15 min) | at start {la(load_start)}; at end {la(load_end)} |
| OS | {info['kernel']} |
| Python · numpy · scipy | {info['python']} · {info['numpy']} · {info['scipy']} |
| OPENBLAS_CORETYPE / L2_SIZE | {info['openblas_env']} |
| rustc | {info['rustc']} |
| trackride commit | {info['trackride']} |

Both tools run single-threaded. The machine is shared: a load average above the
core count means other work competed for the cores, which makes the wall times
longer and noisier than on an idle machine (best-of-N takes the least disturbed
run); the accuracy columns do not depend on it.
"""
    return head + "## Results\n\n" + "\n".join(sections) + tail


if __name__ == "__main__":
    main()
