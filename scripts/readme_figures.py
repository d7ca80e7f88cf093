#!/usr/bin/env python3
"""Every figure the README quotes, made by running trackride.

The README holds each figure between markers,

    <!-- figure:ID -->
    ...generated text...
    <!-- /figure:ID -->

and each number quoted in its prose as <!--v:ID-->number<!--/v-->, and this script
regenerates the text between them (and the pictures in docs/img) from the commands
below. Wall times are left out: they are the only figures that
change between two runs of the same inputs.

    python3 scripts/readme_figures.py --write      # update README.md and docs/img
    python3 scripts/readme_figures.py --check      # exit 1, with a diff, if they disagree
    python3 scripts/readme_figures.py --check --fast   # what CI runs (skips the slow ones)
    python3 scripts/readme_figures.py --write --bench  # also the speed tables (cargo bench)

Standard library only, so CI needs nothing but Python 3.
"""

import argparse
import csv
import difflib
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = os.path.join(ROOT, "README.md")
IMG = os.path.join(ROOT, "docs", "img")


class Runner:
    """Runs trackride in a scratch folder that sees the repository's data/."""

    def __init__(self, binary):
        self.binary = binary
        self.dir = tempfile.mkdtemp(prefix="trackride-figures-")
        self.cache = {}
        os.symlink(os.path.join(ROOT, "data"), os.path.join(self.dir, "data"))

    def run(self, args):
        expanded = []
        for a in args:
            matches = glob.glob(os.path.join(self.dir, a)) if any(c in a for c in "*?[") else []
            if matches:
                expanded += sorted(os.path.relpath(p, self.dir) for p in matches)
            else:
                expanded.append(a)
        p = subprocess.run([self.binary] + expanded, cwd=self.dir, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"trackride {' '.join(args)} failed ({p.returncode}):\n{p.stderr}")
        return p.stdout

    def json(self, args):
        key = tuple(args)
        if key not in self.cache:
            self.cache[key] = json.loads(self.run(args + ["--json"]))
        return self.cache[key]

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def timeless(text):
    """Drops the wall times, which differ between runs of the same inputs."""
    text = re.sub(r" in [0-9.]+ ms \([^)]*\)", "", text)
    text = re.sub(r" in [0-9.]+ s on ", " on ", text)
    text = re.sub(r" crossings in [0-9.]+ s", " crossings", text)
    return text


def console(runner, command, keep=None):
    """A console block: `$ trackride ARGS` and its output (`keep` limits the lines)."""
    args = command.split()
    out = timeless(runner.run(args)).rstrip("\n").split("\n")
    if keep is not None and len(out) > keep[0] + keep[1]:
        out = out[: keep[0]] + ["..."] + (out[-keep[1] :] if keep[1] else [])
    shown = "$ trackride " + command
    if len(shown) > 90:
        # Break long commands before their flags, as one would type them.
        parts, line, lines = shown.split(" --"), "", []
        line = parts[0]
        for p in parts[1:]:
            if len(line) + len(p) + 3 > 88:
                lines.append(line + " \\")
                line = "    --" + p
            else:
                line += " --" + p
        lines.append(line)
        shown = "\n".join(lines)
    return "```console\n" + shown + "\n" + "\n".join(out) + "\n```"


def fig_vehicle_keys(_r):
    """The vehicle table, printed from the schema by the library's example."""
    p = subprocess.run(
        ["cargo", "run", "-q", "--release", "-p", "trackride", "--example", "vehicle_keys"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return p.stdout.rstrip("\n")


def fig_suspension(r):
    return console(r, "suspension")


def fig_modes(r):
    return console(r, "modes")


def fig_simulate_default(r):
    text = console(r, "simulate")
    r.copy("trackride-out/hull_response.svg", "hull_response_random.svg")
    return text


def fig_simulate_seed(r):
    return console(r, "simulate --vehicle bmp1-seed --out seed")


def fig_sine(r):
    text = console(r, "simulate --road sine:amplitude=0.025,wavelength=6 --speed 30km/h --duration 20s --out sine30")
    r.copy("sine30/hull_response.svg", "hull_response_sine.svg")
    return text


def fig_frf(r):
    return console(r, "frf --speed 30km/h --amplitude 25mm")


def fig_frf_roll(r):
    r.run(["frf", "--vehicle", "bmp1-full", "--input", "antiphase", "--out", "frf-roll"])
    r.copy("frf-roll/frf_amplitude.svg", "frf_roll.svg")
    return "![bmp1-full's roll response to antiphase roads](docs/img/frf_roll.svg)"


def fig_damper_fit(r):
    return console(r, "damper fit data/damper-rig/*.csv --gas-force -250 --model series", keep=(6, 1))


def fig_sweep(r):
    return console(
        r,
        "sweep --speeds 10,20,30km/h --road sine:amplitude=0.03 --road iso8608:class=C "
        "--set shock_absorber.ratio=0.8,1.0,1.2 --duration 10s",
        keep=(12, 2),
    )


def fig_ride_limit(r):
    return console(r, "ride-limit")


def row(label, s):
    c = s["comfort"]
    return (
        f"| {label} | {c['a_w']:.4f} | {c['vdv']:.4f} | {c['absorbed_power']:.4f} | "
        f"{s['z_hull']['rms'] * 1e3:.3f} | {s['pitch']['rms'] * 1e3:.4f} | "
        f"{s['mean_lift_off_fraction'] * 100:.1f} % |"
    )


def convergence_table(r, cases):
    head = (
        "| run | a_w [m/s²] | VDV [m/s^1.75] | absorbed power [W] | RMS bounce [mm] | "
        "RMS pitch [mrad] | lift-off |\n|---|--:|--:|--:|--:|--:|--:|"
    )
    lines = [head]
    for title, base in cases:
        for label, extra in [
            ("rtol 1e-6 (default)", []),
            ("rtol 1e-8", ["--rtol", "1e-8", "--atol", "1e-10"]),
            ("rtol 1e-10", ["--rtol", "1e-10", "--atol", "1e-12"]),
            ("rtol 1e-6, `--dt-out 0.002`", ["--dt-out", "0.002"]),
        ]:
            s = r.json(["simulate", "--no-plots", "--out", "convergence"] + base + extra)
            lines.append(row(f"{title}, {label}", s))
    return "\n".join(lines)


def fig_convergence(r):
    return convergence_table(
        r,
        [
            ("`bmp1`, seed's random road, 20 km/h", []),
            ("`bmp1`, ISO 8608 class D, 30 km/h", ["--road", "iso8608:class=D", "--speed", "30km/h"]),
        ],
    )


def fig_seed_convergence(r):
    return convergence_table(r, [("`bmp1-seed`, seed's random road, 20 km/h", ["--vehicle", "bmp1-seed"])])


def fig_ride_limit_tolerance(r):
    """The ride-limited speed at three solver tolerances; fails if any class moves by
    3 % or more (the README's claim)."""
    tolerances = [
        ("1e-6", []),
        ("1e-8", ["--rtol", "1e-8", "--atol", "1e-10"]),
        ("1e-9", ["--rtol", "1e-9", "--atol", "1e-11"]),
        ("1e-10", ["--rtol", "1e-10", "--atol", "1e-12"]),
    ]
    runs = [r.json(["ride-limit", "--out", f"rl-{tag}"] + extra)["results"] for tag, extra in tolerances]
    head = " | ".join(f"rtol {tag} [km/h]" for tag, _ in tolerances)
    lines = [f"| road | {head} | largest difference |", "|---|" + "--:|" * (len(tolerances) + 1)]
    for rows in zip(*runs):
        if all(x["limited_by"] == "top-speed" for x in rows):
            lines.append(f"| `{rows[0]['road']}` | " + " | ".join("top speed" for _ in rows) + " | |")
            continue
        speeds = [x["speed_kmh"] for x in rows]
        spread = (max(speeds) - min(speeds)) / min(speeds) * 100
        if spread >= 3.0:
            raise SystemExit(f"ride-limit on {rows[0]['road']} moves {spread:.1f} % with the tolerance: {speeds}")
        cells = " | ".join(
            f"{x['speed_kmh']:.1f} ± {x['speed_error_kmh']:.1f}" if x.get("speed_error_kmh") is not None else f"{x['speed_kmh']:.1f}"
            for x in rows
        )
        lines.append(f"| `{rows[0]['road']}` | {cells} | {spread:.1f} % |")
    return "\n".join(lines)


def fig_shock_limit(r):
    """The complete BMP-1's obstacle-crossing curve: the console table and its plot."""
    text = console(r, "shock-limit --out sl-bmp1")
    r.copy("sl-bmp1/shock_limit.svg", "shock_limit.svg")
    r.copy("sl-bmp1/shock_peak.svg", "shock_peak.svg")
    return text


def fig_shock_limit_seed(r):
    return console(r, "shock-limit --vehicle bmp1-seed --out sl-seed")


def fig_shock_limit_convergence(r):
    """Each height's obstacle-limited speed at rtol 1e-6 and 1e-9, for both vehicles;
    fails if a height moves by 3 % or more (the README's claim)."""
    lines = ["| vehicle | height | rtol 1e-6 [km/h] | rtol 1e-9 [km/h] | difference |", "|---|--:|--:|--:|--:|"]
    for vehicle in ["bmp1", "bmp1-seed"]:
        runs = [
            r.json(["shock-limit", "--vehicle", vehicle, "--out", f"slc-{vehicle}-{tag}"] + extra)["results"]
            for tag, extra in [("6", []), ("9", ["--rtol", "1e-9", "--atol", "1e-11"])]
        ]
        for a, b in zip(*runs):
            height = f"{a['height_m'] * 1e3:.0f} mm"
            if a["kind"] != "peak" or b["kind"] != "peak":
                lines.append(f"| `{vehicle}` | {height} | {a['kind']} | {b['kind']} | |")
                continue
            va, vb = a["limit_speed_kmh"], b["limit_speed_kmh"]
            spread = abs(va - vb) / min(va, vb) * 100
            if spread >= 3.0:
                raise SystemExit(f"shock-limit {vehicle} {height} moves {spread:.1f} % with the tolerance: {va}, {vb}")
            lines.append(f"| `{vehicle}` | {height} | {va:.1f} | {vb:.1f} | {spread:.1f} % |")
    return "\n".join(lines)


def fig_contact_agreement(r):
    """`radial` (the default, its effective ground with exact integration over discrete
    obstacles) against `radial-exact` (the springs integrated at every evaluation) over
    a 100 mm step and a 0.2 m half-round at 20 km/h: the largest difference of the hull's
    bounce and pitch, and of each tyre force, in % of that signal's range over the run,
    and of the absorbed power. Fails beyond the issue's bounds (0.5 % of range in bounce
    and pitch, 5 % in tyre force)."""

    def series(road, contact):
        out = f"ca-{road.split(':')[0]}-{contact}"
        r.run(["simulate", "--road", road, "--speed", "20km/h", "--duration", "6s", "--dt-out", "0.002",
               "--no-plots", "--set", f"road_wheels.contact={contact}", "--out", out])
        with open(r.path(out, "timeseries.csv")) as f:
            rows = list(csv.DictReader(f))
        with open(r.path(out, "summary.json")) as f:
            summary = json.load(f)
        cols = {k: [float(row[k]) for row in rows] for k in rows[0]}
        return cols, summary["comfort"]["absorbed_power"]

    lines = ["| road at 20 km/h | bounce | pitch | tyre force (worst wheel) | absorbed power |", "|---|--:|--:|--:|--:|"]
    for label, road in [("100 mm step", "step:height=0.1,at=5"), ("0.2 m half-round", "halfround:height=0.2,at=5")]:
        (a, pa), (b, pb) = series(road, "radial"), series(road, "radial-exact")

        def of_range(k):
            span = max(b[k]) - min(b[k])
            return max(abs(x - y) for x, y in zip(a[k], b[k])) / span * 100

        tyre = max(of_range(k) for k in a if k.startswith("tire_force_"))
        bounce, pitch = of_range("z_hull"), of_range("pitch")
        if bounce > 0.5 or pitch > 0.5 or tyre > 5.0:
            raise SystemExit(f"radial departs from radial-exact over {road}: {bounce:.2f} %, {pitch:.2f} %, {tyre:.2f} %")
        power = abs(pa - pb) / pb * 100
        lines.append(f"| {label} | {bounce:.1e} % | {pitch:.1e} % | {tyre:.1e} % | {power:.1e} % |")
    return "\n".join(lines)


# Runs of `cargo bench` the speed figures take the fastest of.
BENCH_RUNS = 3
_FASTEST = {}


def sample_cost(bench_id, sample):
    """One run's figure [ns per iteration] of a benchmark from criterion's `sample.json`:
    for a right-hand side, whose cost varies along the road its samples step through,
    the mean over all of them; for a whole run, each iteration the same work, its
    fastest sample (each the mean of its iterations)."""
    times, iters = sample["times"], sample["iters"]
    if bench_id.split("/")[-1].startswith("rhs"):
        return sum(times) / sum(iters)
    return min(t / n for t, n in zip(times, iters))


def fastest(name):
    """The fastest of BENCH_RUNS runs of `cargo bench -p trackride` in this invocation
    (the first caller runs them) of benchmark `name`'s figure [ns] (`sample_cost`). Not
    one run's median: this shared machine slows by up to 1.6× for seconds to minutes at
    a time, so one run's medians mix its states (a default run without its set-up has
    read slower than with it); the fastest of three is the figure of a quiet machine."""
    if not _FASTEST:
        base = os.path.join(ROOT, "target", "criterion")
        for _ in range(BENCH_RUNS):
            for bench in ["simulate", "studies"]:
                subprocess.run(["cargo", "bench", "-p", "trackride", "--bench", bench], cwd=ROOT, check=True)
            for path in glob.glob(os.path.join(base, "**", "new", "sample.json"), recursive=True):
                bench_id = os.path.relpath(os.path.dirname(os.path.dirname(path)), base).replace(os.sep, "/")
                with open(path) as f:
                    cost = sample_cost(bench_id, json.load(f))
                _FASTEST[bench_id] = min(cost, _FASTEST.get(bench_id, cost))
    return _FASTEST[name]


def fig_speed_core(r):
    """The fastest of three `cargo bench -p trackride` runs' figures (`fastest`; run with
    --bench)."""
    rows = [
        ("right-hand side, complete BMP-1 (radial contact on its effective ground, tyre damping, track)", "rhs_evaluation_bmp1_complete_random"),
        ("right-hand side, complete BMP-1, radial springs integrated at every evaluation", "rhs_evaluation_bmp1_complete_radial_exact_random"),
        ("right-hand side, seed's BMP-1", "rhs_evaluation_bmp1_seed_random"),
        ("30 s default run (complete BMP-1, seed's random road), with its set-up", "run_30s_bmp1/complete_default_with_setup"),
        ("30 s default run, without the set-up", "run_30s_bmp1/complete_default"),
        ("30 s, complete BMP-1, 20 mm sine road", "run_30s_bmp1/complete_sine_small"),
        ("30 s, seed's BMP-1, seed's random road", "run_30s_bmp1/seed_random_point"),
        ("30 s, seed's BMP-1, envelope contact", "run_30s_bmp1/seed_random_envelope"),
        ("30 s, seed's BMP-1, 20 mm sine road", "run_30s_bmp1/seed_sine_small"),
        ("30 s, seed's BMP-1, smooth class B road of the comparison", "run_30s_bmp1/seed_smooth_random_class_b"),
        ("`shock-limit`, complete BMP-1, five default heights, all threads", "shock_limit/bmp1_five_heights"),
    ]
    lines = ["| benchmark | time | per unit |", "|---|--:|--:|"]
    for label, name in rows:
        ns = fastest(name)
        if name.startswith("rhs"):
            lines.append(f"| {label} | {ns:.0f} ns | |")
        elif name.startswith("shock_limit"):
            lines.append(f"| {label} | {ns / 1e9:.2f} s | |")
        else:
            lines.append(f"| {label} | {ns / 1e6:.1f} ms | {30.0 / (ns / 1e9):,.0f} simulated s per wall s |")
    return "\n".join(lines)


def fig_peers(r):
    """The equal-error table of `bench/peers_work_precision.md`, which
    `bash bench/peers_work_precision.sh` writes (run with --bench; this copies it)."""
    path = os.path.join(ROOT, "bench", "peers_work_precision.md")
    with open(path) as f:
        text = f.read()
    section = text.split("## 2. At equal error", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    head = [c.strip() for c in rows[0].strip("|").split("|")]
    lines = [
        "| error | trackride `auto` [ms] | trackride's fastest method [ms] | fastest peer [ms] | fastest peer / `auto` "
        "| the same, fastest runs |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows[2:]:
        cells = dict(zip(head, [c.strip() for c in row.strip("|").split("|")]))
        mine = {k: v for k, v in cells.items() if k.startswith("trackride ") and v not in ("—", "")}
        peers = {k: v for k, v in cells.items() if k not in mine and k != "error" and not k.startswith("fastest")
                 and not k.startswith("trackride ") and v not in ("—", "")}
        best = min(mine.items(), key=lambda kv: float(kv[1])) if mine else None
        peer = min(peers.items(), key=lambda kv: float(kv[1])) if peers else None
        auto = cells.get("trackride auto", "—")
        ratio = f"{float(peer[1]) / float(auto):.1f}×" if peer and auto != "—" else "—"
        lines.append(
            f"| {cells['error']} | {auto} | "
            + (f"{best[1]} ({best[0].removeprefix('trackride ')})" if best else "—")
            + " | "
            + (f"{peer[1]} ({peer[0]})" if peer else "—")
            + f" | {ratio} | {cells.get('fastest runs: fastest peer / trackride auto', '—').split(' (')[0]} |"
        )
    return "\n".join(lines)


def sweep_bench_section(title):
    """The tables of one section of `bench/sweep.md`, which `python3 bench/sweep_bench.py`
    writes (run with --bench; this copies them)."""
    with open(os.path.join(ROOT, "bench", "sweep.md")) as f:
        text = f.read()
    section = text.split(f"## {title}", 1)[1].split("\n## ", 1)[0]
    return section


def fig_sweep_width(r):
    """The 200-case sweep's parallel efficiency and CPU time per case, and the ride-limit
    over classes B-E, before and after, from `bench/sweep.md`."""
    sweep = [line for line in sweep_bench_section("A 200-case sweep").splitlines() if line.startswith("|")]
    # The second table: efficiency and CPU time per case.
    second = [i for i, line in enumerate(sweep) if "parallel efficiency" in line][0]
    lines = ["| build | parallel efficiency on 2 threads | CPU time on 1 thread / on 2 | CPU per case [ms] | ride-limit B-E, wall [s] |",
             "|---|--:|--:|--:|--:|"]
    ride = {}
    for line in sweep_bench_section("Ride-limited speed over ISO 8608 classes B-E").splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("|") and len(cells) == 3 and cells[0] not in ("build", "---"):
            ride[cells[0]] = cells[1]
    for line in sweep[second + 2:]:
        b, eff, cpu, per_case = [c.strip() for c in line.strip("|").split("|")]
        lines.append(f"| {b} | {eff} | {cpu} | {per_case} | {ride.get(b, '—')} |")
    return "\n".join(lines)


def fig_output_cost(r):
    """The default run's instructions by part and its critical path on two cores, before
    and after, from `bench/output_cost.md` (`python3 bench/output_cost.py`)."""
    with open(os.path.join(ROOT, "bench", "output_cost.md")) as f:
        sections = f.read().split("\n## ")[1:]
    tables = ["\n".join(line for line in s.splitlines() if line.startswith("|")) for s in sections]
    return "\n\n".join(tables)


def modes(r, vehicle):
    return {m["label"]: m for m in r.json(["modes", "--vehicle", vehicle])["modes"]}


def default_run(r, vehicle="bmp1", contact=None):
    extra = ["--set", f"road_wheels.contact={contact}"] if contact else []
    return r.json(["simulate", "--vehicle", vehicle, "--no-plots", "--out", f"v-{vehicle}-{contact}"] + extra)


def radial_agreement(r):
    """Largest relative difference of the summary's figures between radial and radial-exact."""
    a, b = default_run(r), default_run(r, contact="radial-exact")
    pairs = [(a["comfort"][k], b["comfort"][k]) for k in ["a_w", "vdv", "absorbed_power"]]
    pairs += [(a[k]["rms"], b[k]["rms"]) for k in ["z_hull", "pitch"]]
    return f"{max(abs(x - y) / abs(y) for x, y in pairs) * 100:.1f}"


def side_limit(r, side):
    """`bmp1-full`'s obstacle-limited speed over a 0.2 m half-round [km/h], under one
    track (`left`, `right`) or across both (`both`); "above 65" at the top speed."""
    extra = [] if side == "both" else ["--side", side]
    row = r.json(["shock-limit", "--vehicle", "bmp1-full", "--heights", "0.2", "--out", f"sl-side-{side}"] + extra)["results"][0]
    return "above 65" if row["kind"] == "top-speed" else f"{row['limit_speed_kmh']:.1f}"


def class_e_limit(r, seeds):
    """The class E ride-limited speed [km/h] with `seeds` realisations."""
    rows = r.json(["ride-limit", "--road", "iso8608:class=E", "--seeds", str(seeds), "--out", f"rl-e-{seeds}"])["results"]
    return f"{rows[0]['speed_kmh']:.1f}"


CLASS_C_TRACKS = "iso8608:class=C,seed=1,coherence=isotropic,width=2.54"


def full_class_c(r, road=CLASS_C_TRACKS):
    """`bmp1-full` at 30 km/h on a class C road (by default two isotropic tracks 2.54 m
    apart): its summary."""
    return r.json(["simulate", "--vehicle", "bmp1-full", "--road", road, "--speed", "30km/h", "--no-plots",
                   "--out", "full-c-" + re.sub(r"[^a-z0-9]+", "-", road)])


def full_limit_e(r, road):
    """`bmp1-full`'s class E ride-limited speed [km/h] on `road`, ± the error of its
    power law through the seeds' absorbed powers (the class E runs lift the wheels off
    half the time, so the limit moves within it with round-off)."""
    rows = r.json(["ride-limit", "--vehicle", "bmp1-full", "--road", road, "--out", "rl-full-" + re.sub(r"[^a-z0-9]+", "-", road)])
    row = rows["results"][0]
    return f"{row['speed_kmh']:.1f} ± {row['speed_error_kmh']:.1f}"


def failed_left_dampers(r, column, case):
    """A figure of `bmp1-full`'s sweep at 30 km/h on one class C profile under both tracks,
    with the left side's dampers intact (case 0) or failed (case 1)."""
    r.run(["sweep", "--vehicle", "bmp1-full", "--speeds", "30km/h", "--road", "iso8608:class=C",
           "--vary", "left.shock_absorber.wheels=[1,6],[]", "--out", "sweep-failed"])
    with open(r.path("sweep-failed", "results.csv")) as f:
        rows = sorted(csv.DictReader(f), key=lambda row: row["left.shock_absorber.wheels"] == "[]")
    return float(rows[case][column])


TWO_RANDOM_TRACKS = ("left=random:rho=0.45,sigma=0.01732,seed=1,dx=0.02;"
                     "right=random:rho=0.45,sigma=0.01732,seed=2,dx=0.02")


def whole_vehicle_cost(r, figure):
    """The whole vehicle's cost against the half model's on the seed's random road, from
    criterion's `whole_vehicle` group (`fastest`; run with --bench) and the CLI's
    evaluation counts of the same runs (the same road under both tracks, and seeds 1 and
    2 side by side)."""
    def evaluations(vehicle, road=None):
        extra = ["--road", road] if road else []
        out = "wv-" + vehicle + ("-two" if road else "")
        return r.json(["simulate", "--vehicle", vehicle, "--no-plots", "--out", out] + extra)["solver_stats"]["rhs_evaluations"]

    half_rhs, full_rhs = fastest("whole_vehicle/rhs_bmp1"), fastest("whole_vehicle/rhs_bmp1_full")
    half_run, full_run = fastest("whole_vehicle/run_30s_bmp1"), fastest("whole_vehicle/run_30s_bmp1_full_same_terrain")
    two_run = fastest("whole_vehicle/run_30s_bmp1_full_independent_tracks")
    half_n, full_n, two_n = evaluations("bmp1"), evaluations("bmp1-full"), evaluations("bmp1-full", TWO_RANDOM_TRACKS)
    return {
        "rhs-ratio": f"{full_rhs / half_rhs:.1f}",
        "rhs-ns": f"{full_rhs:.0f} against {half_rhs:.0f} ns",
        "run-ratio": f"{full_run / half_run:.1f}",
        "run-ms": f"{full_run / 1e6:.1f} against {half_run / 1e6:.1f} ms",
        "evaluations": f"{full_n / 1e3:.0f} k against {half_n / 1e3:.0f} k",
        "per-evaluation": f"{full_run / full_n:.0f} against {half_run / half_n:.0f} ns",
        "two-ratio": f"{two_run / half_run:.1f}",
        "two-run": f"{two_run / 1e6:.1f} ms, {two_n / 1e3:.0f} k",
    }[figure]


def compare_ratios(_r):
    """The range of peer-solve over trackride-simulation ratios in bench/results.md."""
    with open(os.path.join(ROOT, "bench", "results.md")) as f:
        ratios = [float(x) for x in re.findall(r"\*\*([0-9]+)×\*\*", f.read())]
    return f"{min(ratios):.0f}–{max(ratios):.0f}"


# id → function of the runner giving the number as text, or (function, kind) with the
# kinds of FIGURES below; all cheap or cached.
VALUES = {
    "bounce-hz-seed": lambda r: f"{modes(r, 'bmp1-seed')['hull bounce']['undamped_frequency_hz']:.2f}",
    "bounce-hz": lambda r: f"{modes(r, 'bmp1')['hull bounce']['undamped_frequency_hz']:.2f}",
    "radial-agreement": radial_agreement,
    "default-evaluations": lambda r: f"{default_run(r)['solver_stats']['rhs_evaluations'] / 1e3:.0f} k",
    "default-steps": lambda r: f"{default_run(r)['solver_stats']['accepted_steps'] / 1e3:.0f} k",
    "linear-damper-evaluations": lambda r: (
        f"{r.json(['simulate', '--no-plots', '--out', 'v-linear', '--set', 'shock_absorber.interpolation=linear'])['solver_stats']['rhs_evaluations'] / 1e3:.0f} k"
    ),
    "seed-evaluations": lambda r: f"{default_run(r, 'bmp1-seed')['solver_stats']['rhs_evaluations'] / 1e3:.0f} k",
    "compare-ratios": compare_ratios,
    "side-limit-left": lambda r: side_limit(r, "left"),
    "side-limit-right": lambda r: side_limit(r, "right"),
    "side-limit-both": lambda r: side_limit(r, "both"),
    "limit-e-3-seeds": lambda r: class_e_limit(r, 3),
    "limit-e-6-seeds": lambda r: class_e_limit(r, 6),
    "full-c-aw": lambda r: f"{full_class_c(r)['comfort']['a_w']:.3f}",
    "full-c-vtv": lambda r: f"{full_class_c(r)['roll']['comfort']['vibration_total_value']:.3f}",
    "full-c-roll-rms": lambda r: f"{full_class_c(r)['roll']['roll']['rms'] * 1e3:.1f}",
    "full-c-roll-peak": lambda r: f"{full_class_c(r)['roll']['roll']['peak'] * 1e3:.0f}",
    "full-c-seat-y-rms": lambda r: f"{full_class_c(r)['roll']['acc_seat_y']['rms']:.3f}",
    "full-c-seat-y-aw": lambda r: f"{full_class_c(r)['roll']['comfort']['seat_y']['a_w']:.3f}",
    "full-c-roll-we": lambda r: f"{full_class_c(r)['roll']['comfort']['roll']['a_w']:.3f}",
    "full-c-independent-roll-rms": lambda r: (
        f"{full_class_c(r, 'iso8608:class=C,seed=1,coherence=0')['roll']['roll']['rms'] * 1e3:.1f}"
    ),
    "full-c-measured-roll-rms": lambda r: (
        f"{full_class_c(r, 'iso8608:class=C,seed=1,coherence=measured,width=2.54')['roll']['roll']['rms'] * 1e3:.1f}"
    ),
    "roll-hz": lambda r: f"{modes(r, 'bmp1-full')['hull roll']['natural_frequency_hz']:.2f}",
    "roll-zeta": lambda r: f"{modes(r, 'bmp1-full')['hull roll']['damping_ratio']:.2f}",
    "roll-undamped-hz": lambda r: f"{modes(r, 'bmp1-full')['hull roll']['undamped_frequency_hz']:.2f}",
    "failed-roll-rms": lambda r: f"{failed_left_dampers(r, 'roll_rms', 1) * 1e3:.1f}",
    "intact-vtv": lambda r: f"{failed_left_dampers(r, 'vibration_total_value', 0):.2f}",
    "failed-vtv": lambda r: f"{failed_left_dampers(r, 'vibration_total_value', 1):.2f}",
    "intact-power": lambda r: f"{failed_left_dampers(r, 'absorbed_power', 0):.2f}",
    "failed-power": lambda r: f"{failed_left_dampers(r, 'absorbed_power', 1):.2f}",
    **{f"whole-{k}": ((lambda k: lambda r: whole_vehicle_cost(r, k))(k), "bench")
       for k in ["rhs-ratio", "rhs-ns", "run-ratio", "run-ms", "evaluations", "per-evaluation",
                 "two-ratio", "two-run"]},
    # A whole-vehicle ride-limit costs about 40 s of CPU: regenerated without --fast only.
    "full-limit-e-isotropic": (lambda r: full_limit_e(r, "iso8608:class=E,coherence=isotropic,width=2.54"), "slow"),
    "full-limit-e-identical": (lambda r: full_limit_e(r, "iso8608:class=E"), "slow"),
}

# id → (function, kind): "fast" runs in CI, "slow" only without --fast, "bench" only with --bench.
FIGURES = {
    "vehicle-keys": (fig_vehicle_keys, "fast"),
    "suspension": (fig_suspension, "fast"),
    "modes": (fig_modes, "fast"),
    "simulate-default": (fig_simulate_default, "fast"),
    "convergence": (fig_convergence, "fast"),
    "simulate-seed": (fig_simulate_seed, "fast"),
    "seed-convergence": (fig_seed_convergence, "fast"),
    "sine": (fig_sine, "fast"),
    "frf": (fig_frf, "fast"),
    "frf-roll": (fig_frf_roll, "fast"),
    "damper-fit": (fig_damper_fit, "fast"),
    "sweep": (fig_sweep, "fast"),
    "ride-limit": (fig_ride_limit, "fast"),
    "ride-limit-tolerance": (fig_ride_limit_tolerance, "fast"),
    "shock-limit": (fig_shock_limit, "fast"),
    "shock-limit-seed": (fig_shock_limit_seed, "fast"),
    "shock-limit-convergence": (fig_shock_limit_convergence, "fast"),
    "contact-agreement": (fig_contact_agreement, "fast"),
    "speed-core": (fig_speed_core, "bench"),
    "peers": (fig_peers, "bench"),
    "sweep-width": (fig_sweep_width, "bench"),
    "output-cost": (fig_output_cost, "bench"),
}

MARKER = re.compile(r"(<!-- figure:([a-z0-9-]+) -->\n)(.*?)(<!-- /figure:\2 -->)", re.S)
VALUE = re.compile(r"(<!--v:([a-z0-9-]+)-->)(.*?)(<!--/v-->)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="update README.md and docs/img")
    mode.add_argument("--check", action="store_true", help="exit 1 if README.md or docs/img disagree")
    ap.add_argument("--fast", action="store_true", help="only the figures CI regenerates")
    ap.add_argument("--bench", action="store_true", help="also the speed tables (runs cargo bench)")
    ap.add_argument("--only", action="append", default=[], help="only these figure and value ids")
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "trackride"))
    ap.add_argument("--no-build", action="store_true", help="use --binary as it is")
    a = ap.parse_args()
    if not a.no_build:
        subprocess.run(["cargo", "build", "--release", "-p", "trackride-cli"], cwd=ROOT, check=True)

    with open(README) as f:
        readme = f.read()
    present = [m.group(2) for m in MARKER.finditer(readme)]
    values = sorted({m.group(2) for m in VALUE.finditer(readme)})
    unknown = [p for p in present if p not in FIGURES] + [v for v in values if v not in VALUES]
    if unknown:
        sys.exit(f"README.md has figure markers this script does not know: {unknown}")

    def wanted(fid):
        kind = FIGURES[fid][1]
        if a.only and fid not in a.only:
            return False
        if kind == "bench":
            return a.bench
        return not (a.fast and kind == "slow")

    runner = Runner(a.binary)
    pictures = {}

    def copy(src, name):
        pictures[name] = runner.path(*src.split("/"))

    runner.copy = copy
    generated = {}
    try:
        for fid in present:
            if wanted(fid):
                print(f"figure {fid} ...", file=sys.stderr)
                generated[fid] = FIGURES[fid][0](runner) + "\n"
        numbers = {}
        for vid in values:
            if not a.only or vid in a.only:
                make, kind = VALUES[vid] if isinstance(VALUES[vid], tuple) else (VALUES[vid], "fast")
                if (a.fast and kind == "slow") or (kind == "bench" and not a.bench):
                    continue
                print(f"value {vid} ...", file=sys.stderr)
                numbers[vid] = make(runner)
        new = MARKER.sub(lambda m: m.group(1) + generated.get(m.group(2), m.group(3)) + m.group(4), readme)
        new = VALUE.sub(lambda m: m.group(1) + numbers.get(m.group(2), m.group(3)) + m.group(4), new)
        problems = []
        if new != readme:
            problems.append(
                "".join(
                    difflib.unified_diff(
                        readme.splitlines(True), new.splitlines(True), "README.md", "README.md (regenerated)"
                    )
                )
            )
        for name, src in pictures.items():
            dst = os.path.join(IMG, name)
            with open(src, "rb") as f:
                fresh = f.read()
            old = open(dst, "rb").read() if os.path.exists(dst) else b""
            if fresh != old:
                problems.append(f"docs/img/{name} differs from what its command draws\n")
                if a.write:
                    os.makedirs(IMG, exist_ok=True)
                    with open(dst, "wb") as f:
                        f.write(fresh)
        if a.write:
            with open(README, "w") as f:
                f.write(new)
            print(f"updated {len(generated)} figure(s), {len(pictures)} picture(s)", file=sys.stderr)
        elif problems:
            sys.stdout.write("".join(problems))
            sys.exit("README.md disagrees with its figures: run `python3 scripts/readme_figures.py --write`")
        else:
            print(f"README.md agrees with its {len(generated)} regenerated figure(s)", file=sys.stderr)
    finally:
        runner.close()


if __name__ == "__main__":
    main()
