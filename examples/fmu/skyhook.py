#!/usr/bin/env python3
"""A skyhook controller closed around the trackride FMU, with FMPy as the master.

The BMP-1 drives the seed's random road (Ornstein-Uhlenbeck, rho = 0.45 1/m,
sigma^2 = 300 mm^2, seed 1) at 20 km/h for 30 s. At every 10 ms communication point
the controller reads the hull's bounce and pitch rates and sets an extra damper force
at stations 1 and 6 (the damped ones), so that the force on the hull above station i
is -c_sky * zdot_i, zdot_i = zdot_hull + x_i * pitchdot the absolute vertical velocity
of the hull there (for x_i = 0 it is the CG's zdot_hull). The FMU's damper command is
rebound positive and pulls the hull down by ratio * F, so the command is
F_i = c_sky * zdot_i / ratio. It is the ideal (active) skyhook: the force is not
limited to what a semi-active valve could dissipate.

It prints the RMS and ISO 2631-1 weighted RMS seat acceleration (the FMU's running
outputs, sampled at 500 Hz from its dense output) of the passive run and of the
skyhook runs, and draws the seat acceleration of both into docs/img/fmu_skyhook.svg.

    cargo build --release --workspace
    python3 -m venv target/ci-venv && target/ci-venv/bin/pip install fmpy
    target/ci-venv/bin/python examples/fmu/skyhook.py            # print, draw
    target/ci-venv/bin/python examples/fmu/skyhook.py --write    # and update README.md
    target/ci-venv/bin/python examples/fmu/skyhook.py --check    # exit 1 if README.md or
                                                                 # the figure disagree (CI)

The README's table sits between the markers <!-- skyhook-table --> and
<!-- /skyhook-table -->. TRACKRIDE_BIN names the trackride executable (default target/release/trackride).
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("TRACKRIDE_BIN", ROOT / "target" / "release" / "trackride"))
FIGURE = ROOT / "docs" / "img" / "fmu_skyhook.svg"
README = ROOT / "README.md"
MARKER = re.compile(r"(<!-- skyhook-table -->\n)(.*?)(<!-- /skyhook-table -->)", re.S)

ROAD = "random:rho=0.45,sigma=0.01732,seed=1,dx=0.02"  # the seed's random road
SPEED = 20 / 3.6  # m/s
DURATION = 30.0  # s
H = 0.01  # s, communication step
C_SKY = [0.0, 10e3, 20e3, 40e3]  # N*s/m per station; 0 is the passive run
SHOWN = 20e3  # the skyhook run drawn against the passive one


def run(fmu_dir, md, c_sky):
    """One closed-loop run; returns the seat acceleration trace and the final figures."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    x = {i: float(v.start) for i in (1, 6) for v in md.modelVariables if v.name == f"road_wheels.x[{i}]"}
    ratio = float(next(v.start for v in md.modelVariables if v.name == "shock_absorber.ratio"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmu_dir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="skyhook")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=DURATION)
    fmu.setString([vr["road.spec"]], [ROAD])
    fmu.setReal([vr["speed"]], [SPEED])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rates = [vr["vz_hull"], vr["vpitch"]]
    commands = [vr["damper_command_1"], vr["damper_command_6"]]
    seat = [vr["acc_seat"]]
    trace = []
    steps = int(round(DURATION / H))
    for k in range(steps):
        t = k * H
        vz, vpitch = fmu.getReal(rates)
        # The force on the hull above station i is -ratio * F_i: F_i = c * zdot_i / ratio.
        fmu.setReal(commands, [c_sky * (vz + x[i] * vpitch) / ratio for i in (1, 6)])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        trace.append((t + H, fmu.getReal(seat)[0]))
    rms, a_w = fmu.getReal([vr["rms_acc_seat"], vr["a_w_seat"]])
    fmu.terminate()
    fmu.freeInstance()
    return trace, rms, a_w


def svg(passive, skyhook, labels, path):
    """Seat acceleration of both runs over the last 10 s, as a plain SVG."""
    w, h, left, right, top, bottom = 760, 340, 60, 20, 30, 45
    t0 = DURATION - 10.0
    series = [[(t, a) for t, a in s if t >= t0] for s in (passive, skyhook)]
    amax = max(abs(a) for s in series for _, a in s)
    amax = max(0.5, float(int(amax * 2 + 1)) / 2)
    px = lambda t: left + (t - t0) / 10.0 * (w - left - right)
    py = lambda a: top + (amax - a) / (2 * amax) * (h - top - bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="18" text-anchor="middle" font-size="14">BMP-1 on the seed\'s random road at 20 km/h: seat acceleration, passive and skyhook (FMU + FMPy)</text>']
    for a in (-amax, -amax / 2, 0.0, amax / 2, amax):
        y = py(a)
        out.append(f'<line x1="{left}" y1="{y:.1f}" x2="{w - right}" y2="{y:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end">{a:g}</text>')
    for k in range(11):
        t = t0 + k
        x = px(t)
        out.append(f'<line x1="{x:.1f}" y1="{top}" x2="{x:.1f}" y2="{h - bottom}" stroke="#eee"/>')
        out.append(f'<text x="{x:.1f}" y="{h - bottom + 16}" text-anchor="middle">{t:g}</text>')
    out.append(f'<text x="{w / 2}" y="{h - 8}" text-anchor="middle">time t [s]</text>')
    out.append(f'<text x="16" y="{h / 2}" text-anchor="middle" transform="rotate(-90 16 {h / 2})">acc_seat [m/s²]</text>')
    for s, colour, label, dy in zip(series, ("#888", "#c22"), labels, (0, 16)):
        pts = " ".join(f"{px(t):.1f},{py(a):.1f}" for t, a in s)
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.2" points="{pts}"/>')
        out.append(f'<line x1="{left + 10}" y1="{top + 12 + dy}" x2="{left + 30}" y2="{top + 12 + dy}" stroke="{colour}" stroke-width="2"/>')
        out.append(f'<text x="{left + 36}" y="{top + 16 + dy}">{label}</text>')
    out.append("</svg>")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out) + "\n")


def table(results):
    """The README's table of the runs, in Markdown."""
    passive = results[0.0]
    rows = ["| c_sky [kN·s/m] | RMS acc_seat [m/s²] | a_w (W_k) [m/s²] | change of a_w |",
            "|---|---|---|---|"]
    for c, (_, rms, a_w) in results.items():
        label = "passive" if c == 0 else f"{c / 1e3:g}"
        change = "" if c == 0 else f"{(a_w / passive[2] - 1) * 100:.1f} %".replace("-", "−")
        rows.append(f"| {label} | {rms:.3f} | {a_w:.3f} | {change} |")
    return "\n".join(rows) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="also update the table in README.md")
    mode.add_argument("--check", action="store_true", help="exit 1 if README.md or the figure disagree")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_path = Path(tmp) / "bmp1.fmu"
        subprocess.run([str(BIN), "fmu", "--vehicle", "bmp1", "--out", str(fmu_path)],
                       check=True, capture_output=True)
        md = read_model_description(str(fmu_path))
        fmu_dir = extract(str(fmu_path), unzipdir=str(Path(tmp) / "fmu"))
        results = {c: run(fmu_dir, md, c) for c in C_SKY}
        passive = results[0.0]
        print(f"BMP-1, {ROAD} at 20 km/h, {DURATION:g} s, skyhook at stations 1 and 6, steps of {H * 1e3:g} ms")
        print(table(results), end="")
        shown = results[SHOWN]
        figure = Path(tmp) / FIGURE.name if args.check else FIGURE
        svg(passive[0], shown[0],
            [f"passive: RMS {passive[1]:.2f} m/s², a_w {passive[2]:.2f} m/s²",
             f"skyhook c_sky = {SHOWN / 1e3:g} kN·s/m: RMS {shown[1]:.2f} m/s², a_w {shown[2]:.2f} m/s²"],
            figure)
        readme = README.read_text()
        m = MARKER.search(readme)
        if m is None:
            sys.exit("README.md has no <!-- skyhook-table --> markers")
        if args.check:
            problems = []
            if m.group(2) != table(results):
                problems.append("README.md's skyhook table")
            if not FIGURE.exists() or FIGURE.read_text() != figure.read_text():
                problems.append(str(FIGURE.relative_to(ROOT)))
            if problems:
                sys.exit(f"out of date: {', '.join(problems)}: run examples/fmu/skyhook.py --write")
            print("README.md and the figure agree with the runs")
            return 0
        print(f"wrote {FIGURE.relative_to(ROOT)}")
        if args.write:
            README.write_text(readme[:m.start(2)] + table(results) + readme[m.end(2):])
            print("updated README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
