"""The seed paper's figures, from Python alone: the torsion-bar characteristic, the
damper's peak force against peak velocity on the rig, and the hull's response on a
6 m sine road (25 mm at 30 km/h, as the README's figure) and on the seed's random road
at 20 km/h, for the seed's BMP-1.

    pip install ./crates/trackride-py matplotlib
    python examples/python/seed_figures.py --out seed-figures   # writes four PNG files

Works as well cell by cell in a Jupyter notebook (drop the ``savefig`` calls).
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import trackride as tr  # noqa: E402


def torsion_bar(vehicle, out):
    s = tr.suspension(vehicle)
    f = s.figures
    inside = (s["deflection"] >= 0) & (s["deflection"] <= f["full_travel_m"])
    travel_mm = s["deflection"][inside] * 1e3
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a.plot(travel_mm, s["force"][inside] * 1e-3)
    a.set(ylabel="force at the wheel P [kN]", title=f"{vehicle.name}: torsion-bar characteristic")
    b.plot(travel_mm, s["stiffness"][inside] * 1e-2, label="dP/df")
    b.axhline(f["mean_stiffness_n_per_m"] * 1e-2, ls="--", c="k", label="mean P_max/f_max")
    b.set(xlabel="wheel travel f [mm]", ylabel="stiffness [N/cm]")
    b.legend()
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "torsion_bar.png"), dpi=120)
    print(f"torsion bar: k_theta {f['torsional_rate_n_m_per_rad']:.1f} N·m/rad, full travel "
          f"{f['full_travel_m'] * 1e3:.1f} mm, mean stiffness {f['mean_stiffness_n_per_m'] * 1e-2:.0f} N/cm")


def damper_peaks(vehicle, out):
    freqs = [1.0, 2.0, 3.0, 4.0, 5.0]
    bench = tr.damper_bench(vehicle, frequencies=freqs, amplitudes=[0.01, 0.02, 0.03, 0.04, 0.05])
    p = bench.peaks
    fig, ax = plt.subplots(figsize=(7, 5))
    for f in freqs:
        sel = p["frequency"] == f
        v = np.concatenate([p["peak_velocity_compression"][sel], p["peak_velocity_rebound"][sel]])
        force = np.concatenate([p["peak_force_compression"][sel], p["peak_force_rebound"][sel]]) * 1e-3
        order = np.argsort(v)
        ax.plot(v[order], force[order], "o-", label=f"{f:g} Hz")
    ax.axhline(0, c="k", lw=0.5)
    ax.axvline(0, c="k", lw=0.5)
    ax.set(xlabel="peak velocity [m/s] (rebound +, compression −)", ylabel="peak force [kN]",
           title=f"{vehicle.name} damper on the rig (10–50 mm):\npeak force against peak velocity")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "damper_peaks.png"), dpi=120)
    print(f"damper: force from {p['peak_force_compression'].min() * 1e-3:.1f} kN (compression) to "
          f"{p['peak_force_rebound'].max() * 1e-3:.1f} kN (rebound)")


def hull_response(vehicle, road, speed_kmh, name, out, duration):
    r = tr.simulate(vehicle, road, speed=speed_kmh / 3.6, duration=duration)
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a.plot(r["t"], r["pitch"] * 1e3)
    a.set(ylabel="pitch [mrad] (nose-up +)", title=f"{vehicle.name} at {speed_kmh:g} km/h on {road.spec}: hull response")
    b.plot(r["t"], r["z_hull"] * 1e3)
    b.set(xlabel="time [s]", ylabel="bounce z_hull [mm] (up +)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"hull_{name}.png"), dpi=120)
    s = r.summary
    print(f"{name} road: bounce RMS {s['z_hull']['rms'] * 1e3:.1f} mm, pitch RMS {s['pitch']['rms'] * 1e3:.1f} mrad, "
          f"seat a_w {s['comfort']['a_w']:.2f} m/s²")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="seed-figures", help="folder for the PNG files")
    p.add_argument("--duration", type=float, default=30.0, help="simulated time of the random-road run [s]")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    seed = tr.Vehicle.bmp1_seed()
    torsion_bar(seed, a.out)
    damper_peaks(seed, a.out)
    hull_response(seed, tr.Road("sine:amplitude=0.025,wavelength=6"), 30, "sine", a.out, min(a.duration, 20.0))
    hull_response(seed, tr.Road("random:rho=0.45,sigma=0.01732,seed=1"), 20, "random", a.out, a.duration)
    print(f"wrote {a.out}/torsion_bar.png, damper_peaks.png, hull_sine.png, hull_random.png")


if __name__ == "__main__":
    main()
