#!/usr/bin/env python3
"""What the default `trackride simulate` costs besides its integration, for two builds
("before" and "after"), and writes bench/output_cost.md.

    python3 bench/output_cost.py --before OLD/trackride --after target/release/trackride

Three measures (and a floor):

* **Cost** (callgrind, on one core by `taskset -c 0`, so that every part runs in
  sequence): the instructions of the integration (the step loop without its samples),
  the set-up, the sampling and statistics, the CSV, the plots and report, and the rest.
* **Critical path** (callgrind with a profile per thread, on both cores): the
  instructions of the main thread, plus those of the longest effective-ground worker it
  waits for in the set-up, plus whatever the sampling thread (its samples, and the
  effective ground it solves beside them) and the plot thread take beyond the main
  thread's own share of those phases. On two cores this is what the wall time follows.
* **Wall time** of the whole process and of its run (`summary.json`'s
  `wall_time_s.integration`, the pipelined run), the median and the fifth-best of
  `--reps` interleaved runs, with and without plots; and of the integration alone, the
  library's example `integration_alone` beside each build's binary (built with
  `cargo build --release -p trackride --example integration_alone`), run between them.
  From the same runs, the part of the process that does not overlap its run, the
  binary's start and exit alone (`trackride --version`), and the least ratio to the
  integration alone that a run no longer than that integration would leave.

Counts are deterministic; wall times move with the machine's load.
"""

import argparse
import glob
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# Each part a function's inclusive instructions in callgrind's listing (the line of the
# function itself, which names the binary in brackets; the largest of the names given,
# which differ between builds).
PARTS = {
    "step_loop": ["solver::stepper::Stepper::advance_to ["],
    "interpolate": ["solver::dense::Step::interpolate ["],
    # The samples taken in the step loop: before, one closure; after, `Sampling::take`
    # (in sequence) or the closure that hands states to the sampling thread.
    "sample": ["simulation::Simulation::integrate::{{closure}} [", "simulation::Sampling<M,F>::take ["],
    "hand_over": ["simulation::Pipelined as trackride::simulation::Schedule<F>>::run::{{closure}} ["],
    "csv": ["TimeSeriesCsv::write_rows ["],
    "set_up": ["simulation::Simulation::new ["],
    "ground_worker": ["contact::GroundPoints::solve ["],
    "plots": ["commands::simulate::write_plots ["],
    "deflection_plot": ["commands::simulate::write_deflection_plot ["],
    "main_plots": ["commands::simulate::write_hull_seat_and_road_plots ["],
    "report": ["commands::simulate::write_report ["],
    # The effective ground, all of it; the part solved on demand after the set-up (on one
    # core, by the run before its integration) is `HermiteTable::fill` beyond the set-up's
    # head start (`fill_through`).
    "effective_ground": ["contact::GroundPoints::solve ["],
    "table_fill": ["road::hermite::HermiteTable::fill ["],
    "head_start": ["road::hermite::HermiteTable::fill_through ["],
}


def annotate(path, cwd):
    """(total, {part: instructions}) of one callgrind profile."""
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", "--auto=no", str(path)],
        # Outside the checkout: there it finds the sources and its counts come out
        # differently.
        capture_output=True, text=True, check=True, cwd=cwd,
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
    return total, found


def grind(binary, work, tag, threads):
    """Runs the default simulate under callgrind: on one core, one profile; on all, a
    profile per thread. Returns the profiles' paths."""
    out = work / f"callgrind.{tag}.{threads}"
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"]
    if threads == 1:
        cmd = ["taskset", "-c", "0", *cmd]
    else:
        cmd.append("--separate-threads=yes")
    cmd += [binary, "simulate", "--out", str(work / f"run-{tag}-{threads}")]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"callgrind failed:\n{done.stderr[-2000:]}")
    return [str(out)] if threads == 1 else sorted(glob.glob(f"{out}-*"))


def cost(binary, work, tag):
    """The breakdown of all the work, in sequence on one core."""
    (profile,) = grind(binary, work, tag, 1)
    total, f = annotate(profile, work)
    samples = f["interpolate"] + f["sample"]
    if total is None or not f["step_loop"] or not f["sample"]:
        sys.exit(f"callgrind of {binary}: a part of the breakdown is missing: {f}")
    split = {
        "integration": f["step_loop"] - samples,
        "set-up": f["set_up"],
        "effective ground after the set-up": f["table_fill"] - f["head_start"],
        "sampling and statistics": samples - f["csv"],
        "CSV": f["csv"],
        "plots and report": f["plots"] + f["deflection_plot"] + f["report"],
    }
    split["the rest"] = total - sum(split.values())
    return {"total": total, "effective_ground": f["effective_ground"], "split": split}


def critical_path(binary, work, tag):
    """Instructions on the longest path through the threads of one run on all cores.
    Valgrind numbers threads by slot, and a slot freed by a finished thread is reused
    (a ground worker's by the sampling thread, say), so each thread's work is read from
    its functions, not from its profile's total."""
    threads = [annotate(p, work) for p in grind(binary, work, tag, 2)]
    main = max(threads, key=lambda t: t[1]["step_loop"])
    others = [f for _, f in threads if f is not main[1]]
    # The set-up's ground workers run at once, each in its own slot; the main thread
    # waits. A slot that also sampled is the sampling thread's (or reused by it): the
    # ground it solved beside the samples is its own work.
    ground = max([f["ground_worker"] for f in others if not f["sample"]], default=0)
    sampler = sum(f["sample"] + f["ground_worker"] for f in others if f["sample"] and not f["step_loop"])
    plots = sum(f["deflection_plot"] for f in others)
    # The main thread's own integration (with its interpolation and hand-over) and its
    # own plots run while those threads do.
    beyond_sampling = max(0, sampler - main[1]["step_loop"])
    beyond_plots = max(0, plots - main[1]["main_plots"])
    return {
        "critical": main[0] + ground + beyond_sampling + beyond_plots,
        "threads": len(threads),
        "main": main[0],
        "ground_worker": ground,
        "sampler": sampler,
        "plot_thread": plots,
    }


def alone_binary(binary):
    """The build's `integration_alone` example beside its trackride binary, if built
    (`cargo build --release -p trackride --example integration_alone`)."""
    path = Path(binary).parent / "examples" / "integration_alone"
    return str(path) if path.exists() else None


def wall(builds, reps, work):
    """Per build and plots (with, without): the process's wall times and its run's [s];
    per build, its integration alone [s] (empty without the example) and the binary's
    start and exit alone (`trackride --version`) [s], each taken between the processes so
    that the machine's drifts reach all alike."""
    import json
    times = {(b, plots): ([], []) for b in builds for plots in (True, False)}
    alone = {b: [] for b in builds}
    start_exit = {b: [] for b in builds}
    for _ in range(reps):
        for (b, plots), (process, run) in times.items():
            out = work / f"wall-{b}-{plots}"
            started = time.perf_counter()
            subprocess.run([builds[b], "simulate", "--out", str(out)] + ([] if plots else ["--no-plots"]),
                           check=True, stdout=subprocess.DEVNULL)
            process.append(time.perf_counter() - started)
            run.append(json.loads((out / "summary.json").read_text())["wall_time_s"]["integration"])
            example = alone_binary(builds[b])
            if example and plots:
                seconds = subprocess.run([example], check=True, capture_output=True, text=True).stdout
                alone[b].append(float(seconds))
            if plots:
                started = time.perf_counter()
                subprocess.run([builds[b], "--version"], check=True, stdout=subprocess.DEVNULL)
                start_exit[b].append(time.perf_counter() - started)
    return times, alone, start_exit


def fifth_best(v):
    return sorted(v)[min(4, len(v) - 1)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="trackride binary before the change")
    ap.add_argument("--after", required=True, help="trackride binary after the change")
    ap.add_argument("--reps", type=int, default=15, help="interleaved runs for the wall time")
    ap.add_argument("--out", default=str(Path(__file__).with_name("output_cost.md")))
    args = ap.parse_args()
    builds = {"before": os.path.abspath(args.before), "after": os.path.abspath(args.after)}
    work = Path(tempfile.mkdtemp(prefix="output-cost-"))
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load_start = os.getloadavg()
    costs = {b: cost(p, work, b) for b, p in builds.items()}
    paths = {b: critical_path(p, work, b) for b, p in builds.items()}
    times, alone, start_exit = wall(builds, args.reps, work)
    load_end = os.getloadavg()
    for b in builds:
        print(b, costs[b], paths[b], flush=True)

    md = ["# What the default run costs besides its integration\n"]
    md.append(
        f"Generated by `python3 bench/output_cost.py --before … --after … --reps {args.reps}` on "
        f"{started}: {platform.machine()}, {os.cpu_count()} cores, load average "
        f"{load_start[0]:.1f} at the start and {load_end[0]:.1f} at the end. The default "
        "`trackride simulate` (the complete BMP-1, 30 s on the seed's random road, its CSV, "
        "summary, plots and report).\n"
    )
    md.append("## Cost: every instruction, in sequence (callgrind on one core)\n")
    md.append(
        "Integration = the step loop (`Stepper::advance_to`) without its samples (the dense "
        "output's interpolation and the taking of each sample); sampling and statistics = "
        "those samples without the CSV rows their observer writes; set-up = "
        "`Simulation::new` (the effective ground, before: all of it; after: its first metres; "
        "and the equilibrium); the effective ground after the set-up = what the run solves "
        "before its integration on one core (beside it on two); plots and report = the "
        "four SVGs and `report.html`; the rest = start, vehicle, `summary.json` and the "
        "printed summary. In M instructions, and as a multiple of the integration.\n"
    )
    names = list(costs["after"]["split"])
    md.append("| part | " + " | ".join(builds) + " |")
    md.append("|---|" + "---|" * len(builds))
    for name in names:
        cells = [f"{c['split'][name] / 1e6:.1f} M ({c['split'][name] / c['split']['integration']:.2f}×)"
                 for c in costs.values()]
        md.append(f"| {name} | " + " | ".join(cells) + " |")
    cells = [f"**{c['total'] / 1e6:.1f} M ({c['total'] / c['split']['integration']:.2f}×)**" for c in costs.values()]
    md.append("| **whole process** | " + " | ".join(cells) + " |")
    cells = [f"{c['effective_ground'] / 1e6:.1f} M" for c in costs.values()]
    md.append("| of which the effective ground (`GroundPoints::solve`) | " + " | ".join(cells) + " |")
    md.append("")
    md.append("## Critical path: the instructions a run on two cores waits for\n")
    md.append(
        "callgrind with a profile per thread. The main thread's instructions, plus the longest "
        "effective-ground worker of the set-up (the main thread waits for it), plus what the "
        "sampling thread (its samples, and after: the effective ground it solves beside them) "
        "and the plot thread take beyond the main thread's integration and its own plots "
        "(nothing, when they finish first). As a multiple of the integration above.\n"
    )
    md.append("| build | threads | critical path | × integration |")
    md.append("|---|--:|--:|--:|")
    for b in builds:
        p, integration = paths[b], costs[b]["split"]["integration"]
        md.append(f"| {b} | {p['threads']} | {p['critical'] / 1e6:.1f} M | {p['critical'] / integration:.2f}× |")
    md.append("")
    md.append("## Wall time\n")
    md.append(
        f"{args.reps} runs of each, interleaved: the whole process as the shell sees it; its "
        "run (`summary.json`'s `wall_time_s.integration`: the pipelined run, the integration "
        "with the samples and the effective ground beside it); and, between them, the "
        "integration alone (the library's example `integration_alone`: the same run's steps "
        "in a process of their own, its ground solved first, without samples or output). "
        "Median and fifth-best, in ms; the process as a multiple of the integration alone "
        "and of its run. This machine's speed changes by up to 1.6× for seconds at a time, "
        "so the fifth-best is the figure of a quiet machine.\n"
    )
    md.append("| build | plots | process | run | integration alone | process ÷ integration alone | process ÷ run |")
    md.append("|---|---|--:|--:|--:|--:|--:|")
    for (b, plots), (process, run) in times.items():
        pm, rm = statistics.median(process), statistics.median(run)
        pb, rb = fifth_best(process), fifth_best(run)
        if alone[b]:
            am, ab = statistics.median(alone[b]), fifth_best(alone[b])
            alone_cells = f"{am * 1e3:.1f} ({ab * 1e3:.1f}) | {pm / am:.2f} ({pb / ab:.2f})"
        else:
            alone_cells = "— | —"
        md.append(
            f"| {b} | {'yes' if plots else '`--no-plots`'} | {pm * 1e3:.1f} ({pb * 1e3:.1f}) "
            f"| {rm * 1e3:.1f} ({rb * 1e3:.1f}) | {alone_cells} | {pm / rm:.2f} ({pb / rb:.2f}) |"
        )
    md.append("")
    md.append("## What a run no longer than its integration would leave\n")
    md.append(
        "The part of each process that does not overlap its run (the process less its run, "
        "the same process's two figures): the process's start and exit, the vehicle, road "
        "and set-up before the run, and after it the CSV's last rows, `summary.json`, the "
        "plots and report and the commit of the output folder. Of that, the binary's start "
        "and exit alone: `trackride --version`, timed between the others. Were the run no "
        "longer than the integration alone, the process would still take the integration "
        "plus that part: the least ratio in the last column. Median and fifth-best, in ms.\n"
    )
    md.append("| build | plots | process − run | of which start and exit (`--version`) | least process ÷ integration alone |")
    md.append("|---|---|--:|--:|--:|")
    for (b, plots), (process, run) in times.items():
        rest = [p - r for p, r in zip(process, run)]
        sm, sb = statistics.median(start_exit[b]), fifth_best(start_exit[b])
        if alone[b]:
            am, ab = statistics.median(alone[b]), fifth_best(alone[b])
            least = f"{(am + statistics.median(rest)) / am:.2f} ({(ab + fifth_best(rest)) / ab:.2f})"
        else:
            least = "—"
        md.append(
            f"| {b} | {'yes' if plots else '`--no-plots`'} | {statistics.median(rest) * 1e3:.1f} "
            f"({fifth_best(rest) * 1e3:.1f}) | {sm * 1e3:.2f} ({sb * 1e3:.2f}) | {least} |"
        )
    md.append("")
    detail = paths["after"]
    if detail["sampler"]:
        md.append(
            f"After, by thread: the main thread {detail['main'] / 1e6:.1f} M in all, the longest "
            f"effective-ground worker of the set-up {detail['ground_worker'] / 1e6:.1f} M, the sampling thread "
            f"{detail['sampler'] / 1e6:.1f} M (`Sampling::take`, with the CSV, and the ground it solves), the plot thread "
            f"{detail['plot_thread'] / 1e6:.1f} M. Threads counted: {detail['threads']} slots "
            "(valgrind reuses a finished thread's).\n"
        )
    Path(args.out).write_text("\n".join(md))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
