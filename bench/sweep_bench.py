#!/usr/bin/env python3
"""Times a 200-case sweep on 1 and 2 threads, the ride-limit over ISO 8608 classes
B-E, and counts the default `trackride simulate`'s instructions (callgrind), for two
builds of trackride ("before" and "after"), and writes bench/sweep.md.

    python3 bench/sweep_bench.py --before OLD/trackride --after target/release/trackride

Runs of the two builds are interleaved (before 1 thread, before 2 threads, after 1
thread, after 2 threads, then again), so that a change in the machine's load falls on
both. Reported: the median and the range (min-max) of the wall times, the CPU time
(user + system) of the same runs, and the load average before and after. The sweep's
results.csv of each build and thread count are compared row by row (sorted by
case_id): the figures must be the same bits.
"""

import argparse
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SWEEP = [
    "sweep",
    "--speeds", "8,12,16,20,24,28,32,36,40,44km/h",
    "--road", "iso8608:class=C",
    "--road", "iso8608:class=D",
    "--set", "shock_absorber.ratio=0.6,0.7,0.8,0.9,1.0,1.1,1.2,1.3,1.4,1.5",
    "--duration", "5s",
]
SWEEP_CASES = 10 * 2 * 10
RIDE_LIMIT = [
    "ride-limit",
    "--road", "iso8608:class=B",
    "--road", "iso8608:class=C",
    "--road", "iso8608:class=D",
    "--road", "iso8608:class=E",
]


def timed(cmd, env, cwd):
    """Wall time [s] and CPU time (user + system) [s] of one run; fails loudly."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def sorted_rows(path):
    lines = Path(path).read_text().splitlines()
    return lines[0], sorted(lines[1:])


def stats(values):
    return statistics.median(values), min(values), max(values)


def fmt(values):
    m, lo, hi = stats(values)
    return f"{m:.2f} ({lo:.2f}-{hi:.2f})"


# The default run's parts, each a function's inclusive instructions in callgrind's
# listing (the line of the function itself, which names the binary in brackets; the
# largest of the names given, which differ between builds): the step loop holds the
# samples (the dense output's interpolation and the sample closure; in older builds one
# closure per step holding both), and the sample closure holds the CSV rows its observer
# writes.
PARTS = {
    "step_loop": ["solver::stepper::Stepper::advance_to ["],
    "interpolate": ["solver::dense::Step::interpolate ["],
    "sample_closure": ["simulation::Simulation::integrate::{{closure}} ["],
    "step_closure": ["Integrator::integrate_on_grids::{{closure}} ["],
    "csv": ["TimeSeriesCsv::write_rows [", "commands::simulate::write_rows ["],
    "set_up": ["simulation::Simulation::new ["],
    "plots": ["commands::simulate::write_plots ["],
    "report": ["commands::simulate::write_report ["],
    "effective_ground": ["contact::effective_ground ["],
}


def callgrind(binary, work):
    """The default simulate's instructions: the total, effective_ground's, and the breakdown into integration (the step loop without its samples), set-up,
    sampling and statistics, CSV, plots and report, and the rest."""
    out = work / f"callgrind.{abs(hash(binary))}"
    run_dir = work / f"cg-run-{abs(hash(binary))}"
    cmd = [
        "valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
        binary, "simulate", "--out", str(run_dir),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"callgrind failed:\n{done.stderr[-2000:]}")
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", "--auto=no", str(out)],
        # Outside the checkout: there it finds the sources and its counts come out
        # differently.
        capture_output=True, text=True, check=True, cwd=work,
    ).stdout
    total, found = None, {k: 0 for k in PARTS}
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        number = parts[0].replace(",", "")
        if not number.isdigit():
            continue
        if "PROGRAM TOTALS" in line:
            total = int(number)
        for key, names in PARTS.items():
            if any(name in line for name in names):
                found[key] = max(found[key], int(number))
    samples = found["step_closure"] or found["interpolate"] + found["sample_closure"]
    if total is None or not found["step_loop"] or not samples:
        sys.exit(f"callgrind of {binary}: a part of the breakdown is missing: {found}")
    split = {
        "integration": found["step_loop"] - samples,
        "set-up": found["set_up"],
        "sampling and statistics": samples - found["csv"],
        "CSV": found["csv"],
        "plots and report": found["plots"] + found["report"],
    }
    split["the rest"] = total - sum(split.values())
    return {"total": total, "effective_ground": found["effective_ground"], "split": split}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="trackride binary before the change")
    ap.add_argument("--after", required=True, help="trackride binary after the change")
    ap.add_argument("--reps", type=int, default=3, help="interleaved repetitions")
    ap.add_argument("--out", default=str(Path(__file__).with_name("sweep.md")))
    ap.add_argument("--no-callgrind", action="store_true")
    args = ap.parse_args()
    builds = {"before": os.path.abspath(args.before), "after": os.path.abspath(args.after)}
    work = Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    load_start = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())

    sweep = {(b, t): {"wall": [], "cpu": []} for b in builds for t in (1, 2)}
    rows = {}
    for rep in range(args.reps):
        for b, binary in builds.items():
            for threads in (1, 2):
                out = work / f"sweep-{b}-{threads}-{rep}"
                env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
                wall, cpu = timed([binary, *SWEEP, "--out", str(out)], env, work)
                sweep[(b, threads)]["wall"].append(wall)
                sweep[(b, threads)]["cpu"].append(cpu)
                rows[(b, threads)] = sorted_rows(out / "results.csv")
                shutil.rmtree(out)
                print(f"sweep {b} {threads} thread(s): {wall:.2f} s wall, {cpu:.2f} s CPU", flush=True)
    reference = rows[("before", 1)]
    same = {k: v == reference for k, v in rows.items()}
    if len(reference[1]) != SWEEP_CASES:
        sys.exit(f"expected {SWEEP_CASES} rows, got {len(reference[1])}")

    ride = {b: {"wall": [], "cpu": []} for b in builds}
    for rep in range(args.reps):
        for b, binary in builds.items():
            out = work / f"rl-{b}-{rep}"
            wall, cpu = timed([binary, *RIDE_LIMIT, "--out", str(out), "--json"], dict(os.environ), work)
            ride[b]["wall"].append(wall)
            ride[b]["cpu"].append(cpu)
            shutil.rmtree(out)
            print(f"ride-limit {b}: {wall:.2f} s wall, {cpu:.2f} s CPU", flush=True)

    grind = {}
    if not args.no_callgrind:
        for b, binary in builds.items():
            grind[b] = callgrind(binary, work)
            print(f"callgrind {b}: {grind[b]}", flush=True)
    load_end = os.getloadavg()
    shutil.rmtree(work, ignore_errors=True)

    md = []
    md.append("# Sweeps at full width and the shared road set-up\n")
    md.append(
        f"Generated by `python3 bench/sweep_bench.py --before … --after … --reps {args.reps}` "
        f"on {started}: {platform.machine()}, {os.cpu_count()} cores, "
        f"load average {load_start[0]:.1f} at the start and {load_end[0]:.1f} at the end "
        "(the machine is shared with other builds: wall times are inflated by the load, "
        "CPU times much less so). Runs of both builds are interleaved; each cell is the "
        "median (min-max) over the repetitions.\n"
    )
    md.append(f"## A {SWEEP_CASES}-case sweep\n")
    md.append("`trackride " + " ".join(SWEEP) + "`, threads by `RAYON_NUM_THREADS`.\n")
    md.append("| build | threads | wall [s] | CPU [s] | results.csv as before, 1 thread |")
    md.append("|---|---|---|---|---|")
    for (b, t), v in sweep.items():
        md.append(f"| {b} | {t} | {fmt(v['wall'])} | {fmt(v['cpu'])} | {'identical' if same[(b, t)] else 'DIFFERENT'} |")
    md.append("")
    md.append(
        "| build | parallel efficiency T1/(2·T2), medians of wall time | CPU time on 1 thread / on 2 "
        "(the efficiency on idle cores, serial parts aside) | CPU time per case, 1 thread [ms] |"
    )
    md.append("|---|---|---|---|")
    for b in builds:
        t1 = statistics.median(sweep[(b, 1)]["wall"])
        t2 = statistics.median(sweep[(b, 2)]["wall"])
        c1 = statistics.median(sweep[(b, 1)]["cpu"])
        c2 = statistics.median(sweep[(b, 2)]["cpu"])
        per_case = 1e3 * c1 / SWEEP_CASES
        md.append(f"| {b} | {100 * t1 / (2 * t2):.0f} % | {100 * c1 / c2:.0f} % | {per_case:.1f} |")
    md.append("")
    md.append("## Ride-limited speed over ISO 8608 classes B-E\n")
    md.append("`trackride " + " ".join(RIDE_LIMIT) + "` (3 realisations per road, all cores).\n")
    md.append("| build | wall [s] | CPU [s] |")
    md.append("|---|---|---|")
    for b, v in ride.items():
        md.append(f"| {b} | {fmt(v['wall'])} | {fmt(v['cpu'])} |")
    md.append("")
    if grind:
        md.append("## Instructions of the default `trackride simulate` (callgrind)\n")
        md.append(
            "Integration = the step loop (`Stepper::advance_to`) without its samples (the "
            "dense output's interpolation and the sample closure); sampling and statistics = "
            "those samples without the CSV rows their observer writes; set-up = "
            "`Simulation::prepare` (the effective ground, the equilibrium); the rest = start, "
            "vehicle, `summary.json` and the printed summary. In M instructions, and as a "
            "multiple of the integration.\n"
        )
        names = list(next(iter(grind.values()))["split"])
        md.append("| part | " + " | ".join(grind) + " |")
        md.append("|---|" + "---|" * len(grind))
        for name in names:
            cells = [f"{g['split'][name] / 1e6:.1f} M ({g['split'][name] / g['split']['integration']:.2f}×)" for g in grind.values()]
            md.append(f"| {name} | " + " | ".join(cells) + " |")
        cells = [f"**{g['total'] / 1e6:.1f} M ({g['total'] / g['split']['integration']:.2f}×)**" for g in grind.values()]
        md.append("| **whole process** | " + " | ".join(cells) + " |")
        cells = [f"{g['effective_ground'] / 1e6:.1f} M" for g in grind.values()]
        md.append("| of which `effective_ground` (in the set-up) | " + " | ".join(cells) + " |")
        md.append("")
    Path(args.out).write_text("\n".join(md))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
