#!/usr/bin/env python3
"""Work against precision of trackride's adaptive methods and of its peers.

The seed model (`vehicles/bmp1-seed.toml`: point-contact tyres, no wheel damping, no
track, the table damper on wheels 1 and 6) over the 30 mm sine road
(`sine:amplitude=0.03,wavelength=6`, flat for X < 0) at 20 km/h for 30 s, output every
0.01 s (3001 samples), from rest in the static equilibrium, at rtol 1e-3 … 1e-10
(atol = rtol/100), by

- trackride's adaptive methods (`auto`, `dopri5`, `tsit5`, `dop853` and any further
  one `trackride simulate --help` lists), timed through the Python bindings'
  `_integrate_timed`: the integration of the states onto the output grid alone, the
  simulation prepared once and untimed; beside it `trackride simulate`'s own
  `wall_time_s.integration`, which includes the 1 kHz statistics;
- scipy's `solve_ivp` (DOP853, LSODA) with a numba-jitted right-hand side;
- numbalsoda's `lsoda` and `dop853` with a numba cfunc right-hand side;
- diffrax's Tsit5, Dopri5 and Dopri8 (PIDController, float64, jitted; timed after a
  warm-up call, so without the compilation).

The peers integrate the model of `bench/peer/trackride_peer.py` (written from
DESIGN.md, independently of the Rust code), whose numpy right-hand side is ported here
to numba (scalar loops) and to JAX; each port is checked against it at random states
before anything is timed, and every run starts from the equilibrium the numpy peer finds
(fsolve), checked against trackride's.

The error of a run is the larger of max|z_hull − ref| and max|pitch − ref| over the
3001 samples, each divided by the reference's range; the reference is trackride's DOP853
at rtol 1e-13, atol 1e-15. Each of --reps repetitions runs every (solver, rtol) once, in
an order shuffled with --seed, so that drifts of the machine's speed fall on all
solvers alike. Writes bench/peers_work_precision.md (the tables, the machine, the
versions) and bench/peers_work_precision.svg (error against time).

Run through `bash bench/peers_work_precision.sh` (it makes the virtual environment,
builds the CLI and the wheel), or with that environment's python:

    python bench/peers_work_precision.py --trackride target/release/trackride --reps 5
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import os
import platform
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.dont_write_bytecode = True  # nothing written into the checkout by the import below
sys.path.insert(0, str(BENCH / "peer"))
import trackride_peer as peer  # noqa: E402  (the independent model, beside this script)

VEHICLE = ROOT / "vehicles" / "bmp1-seed.toml"
ROAD = "sine:amplitude=0.03,wavelength=6"
SPEED = 20.0 / 3.6  # m/s
DURATION = 30.0  # s
DT_OUT = 0.01  # s
SAMPLES = int(round(DURATION / DT_OUT)) + 1
# From 1e-2 and to 1e-12: at equal error trackride needs a tolerance about ten times tighter than LSODA
# (its error at rtol 1e-10 is 1.7e-9), so the decades down to 1e-10 need its runs there.
RTOLS = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12]
REFERENCE = (1e-13, 1e-15)
TIME_LIMIT_S = 60.0
# The adaptive methods trackride had when this was written; further ones come from --help.
TRACKRIDE_METHODS = ["auto", "dopri5", "tsit5", "dop853"]
PEERS = ["scipy DOP853", "scipy LSODA", "numbalsoda lsoda", "numbalsoda dop853",
         "diffrax Tsit5", "diffrax Dopri5", "diffrax Dopri8"]
G = peer.G
STAGES = {}  # diffrax solver -> right-hand-side evaluations per step (from its tableau)


# ---------------------------------------------------------------------------
# The model's parameters, from the numpy peer
# ---------------------------------------------------------------------------
class Params:
    """The numbers of the peer's model that the ports need, as plain floats and arrays."""

    def __init__(self, model: peer.HalfVehicle, road: str):
        veh = model.veh
        if veh.spring != veh._spring_geometric or veh.damper_model != "table":
            sys.exit(f"{VEHICLE}: the ports model the geometric torsion bar and the table damper")
        kind, _, rest = road.partition(":")
        kv = dict(s.split("=", 1) for s in rest.split(",") if s)
        if kind != "sine":
            sys.exit(f"road {road!r}: the ports model the sine road")
        self.A = float(kv.get("amplitude", 0.1))  # m
        self.kw = 2.0 * math.pi / float(kv.get("wavelength", 6.0))  # rad/m
        self.n = model.n
        self.speed = model.speed
        self.x = veh.x.copy()
        self.x_rel = model.x_rel.copy()
        self.m_b, self.J, self.inv_mw, self.k_t = veh.m_b, veh.J, model.inv_mw, veh.k_t
        self.kta, self.a, self.b0, self.sin_b0 = veh.k_theta_over_a, veh.a, veh.beta0, veh.sin_b0
        self.f_max, self.k_reb, self.k_bump = veh.f_max, veh.k_reb_total, veh.k_bump_total
        self.r = veh.r
        self.r_mask = model.r_mask.copy()
        self.dv, self.df = veh.dv.copy(), veh.df.copy()
        self.slo, self.shi = veh.dslope_lo, veh.dslope_hi


def numba_rhs(p: Params):
    """The right-hand side in numba: `core(t, y, dy)` (scalar loops), `f(t, y)` for
    scipy, and the numbalsoda cfunc, plain and counting its calls in data[0]."""
    import numbalsoda
    from numba import carray, cfunc, njit

    n, dim = p.n, 2 * (p.n + 2)
    x, x_rel, r_mask, dv, df = p.x, p.x_rel, p.r_mask, p.dv, p.df
    A, kw, speed = p.A, p.kw, p.speed
    m_b, J, inv_mw, k_t = p.m_b, p.J, p.inv_mw, p.k_t
    kta, a, b0, sin_b0 = p.kta, p.a, p.b0, p.sin_b0
    f_max, k_reb, k_bump, r = p.f_max, p.k_reb, p.k_bump, p.r
    slo, shi, nd = p.slo, p.shi, dv.size

    @njit(inline="always")
    def damper(v):
        # the table, linear between its points, its end segments continued outside
        if v <= dv[0]:
            return df[0] + slo * (v - dv[0])
        if v >= dv[nd - 1]:
            return df[nd - 1] + shi * (v - dv[nd - 1])
        j = 0
        while v > dv[j + 1]:
            j += 1
        return df[j] + (df[j + 1] - df[j]) / (dv[j + 1] - dv[j]) * (v - dv[j])

    @njit
    def core(t, y, dy):
        zb, phi, vzb, vphi = y[0], y[1], y[n + 2], y[n + 3]
        force = 0.0
        moment = 0.0
        for i in range(n):
            zw = y[2 + i]
            delta = zw - zb - x[i] * phi  # compression +
            dc = min(max(delta, 0.0), f_max)
            u = math.asin(sin_b0 - dc / a)  # beta0 - beta
            U = (kta * (b0 - u) / math.cos(u) + k_reb * min(delta, 0.0)
                 + k_bump * max(delta - f_max, 0.0))
            if r_mask[i] != 0.0:
                ddelta = y[n + 4 + i] - vzb - x[i] * vphi
                U -= r_mask[i] * damper(-r * ddelta)  # piston velocity, rebound +
            zr = A * math.sin(kw * max(speed * t + x_rel[i], 0.0))
            ft = k_t * max(zr - zw, 0.0)
            force += U
            moment += x[i] * U
            dy[n + 4 + i] = (ft - U) * inv_mw - G
        for j in range(n + 2):
            dy[j] = y[n + 2 + j]
        dy[n + 2] = force / m_b - G
        dy[n + 3] = moment / J

    @njit
    def f(t, y):
        dy = np.empty_like(y)
        core(t, y, dy)
        return dy

    @cfunc(numbalsoda.lsoda_sig)
    def f_c(t, u_, du_, data):
        core(t, carray(u_, (dim,)), carray(du_, (dim,)))

    @cfunc(numbalsoda.lsoda_sig)
    def f_counting(t, u_, du_, data):
        calls = carray(data, (1,))
        calls[0] += 1.0
        core(t, carray(u_, (dim,)), carray(du_, (dim,)))

    return core, f, f_c, f_counting


def jax_rhs(p: Params):
    """The right-hand side in JAX, f(t, y, args), vectorised over the wheels."""
    import jax.numpy as jnp

    n = p.n
    x, x_rel, r_mask = jnp.asarray(p.x), jnp.asarray(p.x_rel), jnp.asarray(p.r_mask)
    dv, df = jnp.asarray(p.dv), jnp.asarray(p.df)

    def f(t, y, args):
        zw, vel = y[2:n + 2], y[n + 2:]
        delta = zw - y[0] - x * y[1]
        ddelta = vel[2:] - vel[0] - x * vel[1]
        dc = jnp.clip(delta, 0.0, p.f_max)
        u = jnp.arcsin(p.sin_b0 - dc / p.a)
        U = (p.kta * (p.b0 - u) / jnp.cos(u) + p.k_reb * jnp.minimum(delta, 0.0)
             + p.k_bump * jnp.maximum(delta - p.f_max, 0.0))
        v = -p.r * ddelta
        D = (jnp.interp(v, dv, df) + p.slo * jnp.minimum(v - dv[0], 0.0)
             + p.shi * jnp.maximum(v - dv[-1], 0.0))
        U = U - r_mask * D
        zr = p.A * jnp.sin(p.kw * jnp.maximum(p.speed * t + x_rel, 0.0))
        ft = p.k_t * jnp.maximum(zr - zw, 0.0)
        hull = jnp.stack([jnp.sum(U) / p.m_b - G, jnp.sum(x * U) / p.J])
        return jnp.concatenate([vel, hull, (ft - U) * p.inv_mw - G])

    return f


def check_ports(model, q_eq, ports, rng):
    """Each port against the numpy right-hand side at random states: deflections
    through both stops, tyres off the ground, piston speeds beyond the damper table,
    times on the flat and on the sine; 1e-12 relative per block (velocities,
    accelerations)."""
    n = model.n
    worst = {name: 0.0 for name in ports}
    for _ in range(2000):
        y = np.concatenate((q_eq + rng.uniform(-0.2, 0.2, n + 2) * np.r_[1.0, 0.2, np.ones(n)],
                            rng.uniform(-3.0, 3.0, n + 2) * np.r_[1.0, 0.3, np.ones(n)]))
        t = rng.uniform(0.0, DURATION)
        ref = model.rhs(t, y)
        for name, f in ports.items():
            got = np.asarray(f(t, y))
            for blk in (slice(0, n + 2), slice(n + 2, None)):
                rel = np.max(np.abs(got[blk] - ref[blk])) / np.max(np.abs(ref[blk]))
                worst[name] = max(worst[name], rel)
    for name, w in worst.items():
        assert w <= 1e-12, f"the {name} right-hand side differs from the numpy peer's by {w:.2e}"
    return worst


# ---------------------------------------------------------------------------
# Runners: each returns (wall time [s] of the integration, z_hull, pitch, evaluations
# or None, a failure message or None)
# ---------------------------------------------------------------------------
def make_runners(p, model, q_eq, tr, tr_vehicle, tr_road, methods):
    import diffrax
    import jax
    import jax.numpy as jnp
    import numbalsoda
    from scipy.integrate import solve_ivp

    n = p.n
    y0 = np.concatenate((q_eq, np.zeros(n + 2)))
    t_eval = np.arange(SAMPLES) * DT_OUT
    t_end = t_eval[-1]
    _, f_scipy, f_c, f_counting = numba_rhs(p)
    f_jax = jax_rhs(p)
    runners = {}

    def deviations(Y):  # Y: samples × states
        return Y[:, 0] - q_eq[0], Y[:, 1] - q_eq[1]

    def scipy_runner(method):
        def run(rtol, atol):
            t0 = time.perf_counter()
            sol = solve_ivp(f_scipy, (0.0, t_end), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
            wall = time.perf_counter() - t0
            if not sol.success:
                return wall, None, None, int(sol.nfev), f"failed: {sol.message}"
            return (wall, *deviations(sol.y.T), int(sol.nfev), None)
        return run

    def numbalsoda_runner(solve):
        counted = {}

        def run(rtol, atol):
            if (rtol, atol) not in counted:  # evaluations from an untimed counting run
                calls = np.zeros(1)
                solve(f_counting.address, y0, t_eval, data=calls, rtol=rtol, atol=atol, mxstep=10**9)
                counted[(rtol, atol)] = int(calls[0])
            t0 = time.perf_counter()
            usol, success = solve(f_c.address, y0, t_eval, rtol=rtol, atol=atol, mxstep=10**9)
            wall = time.perf_counter() - t0
            if not success:
                return wall, None, None, counted[(rtol, atol)], "failed (success = False)"
            return (wall, *deviations(usol), counted[(rtol, atol)], None)
        return run

    def diffrax_runner(solver):
        term = diffrax.ODETerm(f_jax)
        ts = jnp.asarray(t_eval)
        tab = solver.tableau
        # Evaluations per step: every stage but the first, which an FSAL pair carries over.
        per_step = len(tab.c) + (0 if tab.fsal else 1)
        STAGES[type(solver).__name__] = per_step

        @jax.jit
        def solve(y, rtol, atol):
            sol = diffrax.diffeqsolve(
                term, solver, t0=0.0, t1=t_end, dt0=None, y0=y,
                saveat=diffrax.SaveAt(ts=ts),
                stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
                max_steps=4 * 10**6, throw=False)
            ok = sol.result == diffrax.RESULTS.successful
            return sol.ys, ok, sol.result == diffrax.RESULTS.max_steps_reached, sol.stats["num_steps"]

        jy0 = jnp.asarray(y0)
        jax.block_until_ready(solve(jy0, 1e-3, 1e-5))  # compiles once: rtol, atol are traced

        def run(rtol, atol):
            t0 = time.perf_counter()
            ys, ok, max_steps, steps = jax.block_until_ready(solve(jy0, rtol, atol))
            wall = time.perf_counter() - t0
            evaluations = int(steps) * per_step + 1
            if not bool(ok):
                why = "max_steps reached" if bool(max_steps) else "unsuccessful (sol.result)"
                return wall, None, None, evaluations, f"failed: {why}"
            return (wall, *deviations(np.asarray(ys)), evaluations, None)
        return run

    runners["scipy DOP853"] = scipy_runner("DOP853")
    runners["scipy LSODA"] = scipy_runner("LSODA")
    runners["numbalsoda lsoda"] = numbalsoda_runner(numbalsoda.lsoda)
    runners["numbalsoda dop853"] = numbalsoda_runner(numbalsoda.dop853)
    runners["diffrax Tsit5"] = diffrax_runner(diffrax.Tsit5())
    runners["diffrax Dopri5"] = diffrax_runner(diffrax.Dopri5())
    runners["diffrax Dopri8"] = diffrax_runner(diffrax.Dopri8())

    def trackride_runner(method):
        def run(rtol, atol):
            times, t, z, pitch, rhs = tr._trackride._integrate_timed(
                tr_vehicle, tr_road, SPEED, DURATION, DT_OUT, method, rtol, atol, 1)
            assert np.array_equal(t, t_eval), "trackride's output grid is not k·dt_out"
            return times[0], z, pitch, int(rhs), None
        return run

    for m in methods:
        runners[f"trackride {m}"] = trackride_runner(m)
    checks = {"numba": lambda t, y: f_scipy(t, y), "JAX": lambda t, y: f_jax(t, jnp.asarray(y), None)}
    return runners, checks


def cli_integration(binary, method, rtol, atol, out):
    """`trackride simulate`'s own wall_time_s.integration [s] (with the statistics) and
    its summary."""
    cmd = [binary, "simulate", "--vehicle", str(VEHICLE), "--road", ROAD, "--speed", "20km/h",
           "--duration", "30s", "--dt-out", "0.01s", "--solver", method, "--rtol", repr(rtol),
           "--atol", repr(atol), "--no-plots", "--json", "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{proc.stderr}")
    summary = json.loads(proc.stdout)
    return summary["wall_time_s"]["integration"], summary


def trackride_methods(binary):
    """The adaptive methods of `trackride simulate --solver` (all but rk4): the values its
    --help lists (clap's "Possible values"), else the list with which, as --help says, it
    refuses a name it does not know."""
    text = subprocess.run([binary, "simulate", "--help"], capture_output=True, text=True, check=True).stdout
    names, inside = [], False
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("--solver"):
            inside = True
        elif inside and s.startswith("- ") and ":" in s:
            names.append(s[2:].split(":", 1)[0].strip())
        elif inside and s.startswith("--"):
            break
    if not names:
        with tempfile.TemporaryDirectory() as tmp:
            refusal = subprocess.run([binary, "simulate", "--solver", "no-such-method", "--duration", "0.1s",
                                      "--no-plots", "--out", str(Path(tmp) / "out")],
                                     capture_output=True, text=True).stderr.strip()
        # "… --solver = no-such-method: auto, dopri5, tsit5, dop853 or rk4"
        listed = refusal.rsplit(": ", 1)[-1].replace(" or ", ", ")
        names = [w.strip() for w in listed.split(",") if w.strip()]
    found = [m for m in names if m != "rk4"]
    missing = [m for m in TRACKRIDE_METHODS if m not in found]
    if missing:
        sys.exit(f"{binary} simulate --help lists no {', '.join(missing)} (found: {', '.join(names) or 'none'})")
    return TRACKRIDE_METHODS + [m for m in found if m not in TRACKRIDE_METHODS]


# ---------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------
def at_error(points, target):
    """Time [s] at error `target` from (rtol, error, time) points: log-log interpolation
    between the two runs of consecutive tolerances whose errors bracket it (the loosest
    such pair), None outside the range the runs cover."""
    pts = sorted(points, key=lambda q: -q[0])
    for (_, e1, t1), (_, e2, t2) in zip(pts, pts[1:]):
        lo, hi = min(e1, e2), max(e1, e2)
        if lo <= target <= hi:
            if e1 == e2:
                return min(t1, t2)
            w = (math.log(target) - math.log(e1)) / (math.log(e2) - math.log(e1))
            return math.exp(math.log(t1) + w * (math.log(t2) - math.log(t1)))
    for _, e, t in pts:  # a single run exactly on the target
        if e == target:
            return t
    return None


def ms(s):
    """Seconds as milliseconds with three significant digits, never in exponent form."""
    v = s * 1e3
    return f"{v:.0f}" if v >= 100 else f"{v:.1f}" if v >= 10 else f"{v:.2f}"


def versions():
    out = {"Python": platform.python_version()}
    for name in ["numpy", "scipy", "numba", "jax", "jaxlib", "diffrax", "equinox", "numbalsoda",
                 "matplotlib", "trackride"]:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine(binary):
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        rustc = "?"
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    return {"CPU": cpu, "nproc": str(os.cpu_count()), "OS": platform.platform(), "rustc": rustc,
            "trackride commit": commit or "?", "trackride CLI": binary}


def plot(path, rows, names):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no figure", file=sys.stderr)
        return False
    fig, ax = plt.subplots(figsize=(8.0, 5.5))
    styles = {"trackride": ("-", "o"), "scipy": ("--", "s"), "numbalsoda": ("-.", "^"), "diffrax": (":", "D")}
    for name in names:
        # joined in the order of the tolerances, loosest first
        pts = [(r["median"], r["err"]) for r in sorted(rows, key=lambda q: -q["rtol"])
               if r["solver"] == name and r["err"] is not None]
        if not pts:
            continue
        ls, mk = styles[name.split()[0]]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], ls, marker=mk, ms=4, lw=1.3, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("integration wall time [s] (median)")
    ax.set_ylabel("error / range (max over z_hull, pitch)")
    ax.set_title("BMP-1 seed model, 30 mm sine road, 20 km/h, 30 s, 3001 samples")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, format="svg", metadata={"Date": None})
    plt.close(fig)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trackride", default=str(ROOT / "target" / "release" / "trackride"),
                    help="the trackride CLI binary")
    ap.add_argument("--reps", type=int, default=5, help="repetitions of every (solver, rtol)")
    ap.add_argument("--seed", type=int, default=22, help="seed of the shuffled orders")
    ap.add_argument("--rtols", default=",".join(f"{r:.0e}" for r in RTOLS),
                    help="comma-separated relative tolerances (atol = rtol/100)")
    ap.add_argument("--solvers", default="", help="comma-separated subset of the solvers (default: all)")
    ap.add_argument("--out", default=str(BENCH / "peers_work_precision"),
                    help="path of the .md and .svg without the suffix")
    args = ap.parse_args()
    if args.reps < 1:
        sys.exit(f"--reps {args.reps}: expected at least 1")
    rtols = [float(s) for s in args.rtols.split(",")]
    load_start = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())

    import jax
    jax.config.update("jax_enable_x64", True)
    import trackride as tr

    methods = trackride_methods(args.trackride)
    veh = peer.Vehicle(str(VEHICLE))
    model = peer.HalfVehicle(veh, peer.make_road(ROAD), SPEED)
    q_eq = model.static_equilibrium()
    p = Params(model, ROAD)
    tr_vehicle, tr_road = tr.Vehicle.from_toml(str(VEHICLE)), tr.Road(ROAD)

    # The equilibrium the peers start from is trackride's (positions from the free state).
    with tempfile.TemporaryDirectory() as tmp:
        _, summary = cli_integration(args.trackride, "dop853", 1e-6, 1e-8, Path(tmp) / "eq")
    st = summary["static"]
    delta_eq = q_eq[2:] - q_eq[0] - veh.x * q_eq[1]
    eq_diff = max(abs(st["z_hull"] - q_eq[0]), abs(st["pitch"] - q_eq[1]),
                  float(np.max(np.abs(np.asarray(st["susp_defl"]) - delta_eq))))
    assert eq_diff <= 1e-9, f"the peer's equilibrium differs from trackride's by {eq_diff:.2e}"
    print(f"equilibrium: peer and trackride agree to {eq_diff:.1e} (z_hull {q_eq[0]:.9f} m, pitch {q_eq[1]:.9f} rad)")

    runners, checks = make_runners(p, model, q_eq, tr, tr_vehicle, tr_road, methods)
    names = [f"trackride {m}" for m in methods] + PEERS
    if args.solvers:
        wanted = [s.strip() for s in args.solvers.split(",")]
        unknown = [s for s in wanted if s not in runners]
        if unknown:
            sys.exit(f"--solvers {', '.join(unknown)}: expected some of {', '.join(runners)}")
        names = [s for s in names if s in wanted]
    port_error = check_ports(model, q_eq, checks, np.random.default_rng(1))
    print("ports against the numpy right-hand side: "
          + ", ".join(f"{k} {v:.1e}" for k, v in port_error.items()))

    _, zr, pr, _, _ = runners["trackride dop853"](*REFERENCE)
    zrange, prange = float(np.ptp(zr)), float(np.ptp(pr))

    def error(z, pitch):
        return max(float(np.max(np.abs(z - zr))) / zrange, float(np.max(np.abs(pitch - pr))) / prange)

    # Interleaved repetitions: every (solver, rtol) once per repetition, in a shuffled order.
    rng = random.Random(args.seed)
    jobs = [(s, r) for s in names for r in rtols]
    cli = list(methods)
    times = {j: [] for j in jobs}
    cli_times = {(m, r): [] for m in cli for r in rtols}
    result = {}
    too_slow = {}  # solver -> the loosest rtol at which it took longer than the limit
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.reps):
            order = jobs + [("cli", (m, r)) for m in cli for r in rtols]
            rng.shuffle(order)
            for solver, r in order:
                if solver == "cli":
                    m, rt = r
                    cli_times[(m, rt)].append(cli_integration(args.trackride, m, rt, rt / 100, Path(tmp) / "cli")[0])
                    continue
                if solver in too_slow and r <= too_slow[solver]:
                    continue
                if result.get((solver, r), {}).get("failed"):
                    continue
                try:
                    wall, z, pitch, evals, failed = runners[solver](r, r / 100)
                except Exception as e:  # a peer that raises is recorded, not dropped
                    wall, z, pitch, evals, failed = float("nan"), None, None, None, f"raised {type(e).__name__}: {e}"
                entry = result.setdefault((solver, r), {"evals": evals, "failed": failed})
                if failed:
                    entry["failed"] = failed
                    print(f"rep {rep + 1}: {solver:20} rtol {r:.0e}: {failed}", flush=True)
                    continue
                times[(solver, r)].append(wall)
                if "err" not in entry:
                    entry["err"] = error(z, pitch)
                if wall > TIME_LIMIT_S:
                    too_slow[solver] = max(too_slow.get(solver, 0.0), r)
                print(f"rep {rep + 1}: {solver:20} rtol {r:.0e}: err {entry['err']:.2e}, {wall * 1e3:9.2f} ms",
                      flush=True)
    load_end = os.getloadavg()

    rows = []
    for s in names:
        for r in rtols:
            e = result.get((s, r), {})
            ts = times[(s, r)]
            note = e.get("failed")
            if not note and s in too_slow and r < too_slow[s] and not ts:
                note = f"not run: rtol {too_slow[s]:.0e} took longer than {TIME_LIMIT_S:.0f} s"
            elif not note and ts and max(ts) > TIME_LIMIT_S:
                note = f"longer than {TIME_LIMIT_S:.0f} s: not repeated"
            rows.append({"solver": s, "rtol": r, "err": e.get("err") if ts else None, "evals": e.get("evals"),
                         "median": statistics.median(ts) if ts else None, "min": min(ts) if ts else None,
                         "max": max(ts) if ts else None, "runs": len(ts), "note": note,
                         "cli": statistics.median(cli_times[(s.split()[1], r)])
                         if s.startswith("trackride") and cli_times.get((s.split()[1], r)) else None})

    floor = {s: min((q["err"] for q in rows if q["solver"] == s and q["err"] is not None), default=None)
             for s in names}
    out = Path(args.out)
    md = ["# Work against precision: trackride and its peers", "",
          f"Written by `bench/peers_work_precision.py` ({started}, --reps {args.reps}): the seed",
          f"model (`vehicles/bmp1-seed.toml`) on `{ROAD}` (flat for X < 0), 20 km/h, 30 s,",
          f"output every 0.01 s ({SAMPLES} samples), from rest in the static equilibrium, atol =",
          "rtol/100. **Error** = the larger of max|z_hull − ref| and max|pitch − ref| over the samples,",
          "each divided by the reference's range; reference = trackride DOP853 at rtol 1e-13, atol",
          "1e-15. **Time** = the integration alone, with the states at the samples in memory: for",
          "trackride `_integrate_timed` (the simulation prepared once and untimed, no statistics),",
          "for scipy and numbalsoda the solve call (numba right-hand side, compiled beforehand), for",
          "diffrax the jitted solve after a warm-up call (compilation excluded, `block_until_ready`).",
          "Median and spread (min–max) over the repetitions, which ran every (solver, rtol) once each",
          f"in an order shuffled with seed {args.seed}. **`simulate`** = `trackride simulate`'s own",
          "`wall_time_s.integration` (median), which also computes the 1 kHz statistics and the",
          "comfort figures.",
          "**Evaluations**: trackride and scipy count them; numbalsoda's come from a counting copy",
          "of the cfunc in an untimed run; diffrax's are `sol.stats[\"num_steps\"]` × the stages a",
          "step evaluates (its tableau's, the first carried over: "
          + ", ".join(f"{k} {v}" for k, v in STAGES.items()) + ") + 1, so about.", "",
          "Checks made before timing: the peer's static equilibrium (fsolve) equals trackride's to",
          f"{eq_diff:.1e} (positions in m and rad); the numba and JAX right-hand sides equal the",
          "numpy peer's at 2000 random states (both stops, lift-off, beyond the damper table) to "
          + ", ".join(f"{v:.1e} ({k})" for k, v in port_error.items()) + " relative.", "",
          "## 1. Every run", "",
          "| solver | rtol | error / range | evaluations | median [ms] | spread [ms] | `simulate` [ms] | note |",
          "|---|---:|---:|---:|---:|---:|---:|---|"]
    for q in rows:
        md.append("| {} | {:.0e} | {} | {} | {} | {} | {} | {} |".format(
            q["solver"], q["rtol"], f"{q['err']:.2e}" if q["err"] is not None else "—",
            q["evals"] if q["evals"] is not None else "—",
            ms(q["median"]) if q["median"] is not None else "—",
            f"{ms(q['min'])}–{ms(q['max'])}" if q["median"] is not None else "—",
            ms(q["cli"]) if q["cli"] is not None else "", q["note"] or ""))
    md += ["", "Error floor (smallest error of any run; the peers converge to the reference when it",
           "falls with the tolerance down to about their tightest rtol):", "",
           "| solver | error floor |", "|---|---:|"]
    md += [f"| {s} | {floor[s]:.2e} |" if floor[s] is not None else f"| {s} | — |" for s in names]

    decades = [10.0 ** -k for k in range(3, 11)]
    peers_here = [s for s in names if not s.startswith("trackride")]
    tr_here = [s for s in names if s.startswith("trackride")]
    interp = {s: {d: at_error([(q["rtol"], q["err"], q["median"]) for q in rows
                                if q["solver"] == s and q["err"] is not None], d) for d in decades}
              for s in names}
    # The same from each (solver, rtol)'s fastest repetition: this machine's speed changes by
    # up to 1.7× for seconds at a time, and a median of a few repetitions can fall in either.
    fastest_runs = {s: {d: at_error([(q["rtol"], q["err"], q["min"]) for q in rows
                                      if q["solver"] == s and q["err"] is not None], d) for d in decades}
                    for s in names}
    md += ["", "## 2. At equal error", "",
           "Each solver's median time [ms] at the error, interpolated log-log between its runs of",
           "neighbouring tolerances that bracket it (— outside its range: not extrapolated). The",
           "ratios are the fastest peer's time over trackride `auto`'s and over trackride's fastest",
           "method's; the last is the first from every (solver, rtol)'s fastest repetition instead",
           "of its median, interpolated alike. This machine's speed changes by up to 1.7× for",
           "seconds at a time, so that a median of a few repetitions can fall in either state:",
           "`auto` runs the same steps as `tsit5` at rtol ≥ 1e-5 and as `dop853` below, and",
           "their medians differ by that much.", "",
           "| error | " + " | ".join(names)
           + " | fastest peer / trackride auto | fastest peer / trackride best | fastest runs: fastest peer / trackride auto |",
           "|---:|" + "---:|" * (len(names) + 3)]
    for d in decades:
        cells = [ms(interp[s][d]) if interp[s][d] is not None else "—" for s in names]
        pt = [(interp[s][d], s) for s in peers_here if interp[s][d] is not None]
        tt = [(interp[s][d], s) for s in tr_here if interp[s][d] is not None]
        auto = interp.get("trackride auto", {}).get(d)
        fastest = min(pt) if pt else None
        best = min(tt) if tt else None
        r_auto = f"{fastest[0] / auto:.1f}× ({fastest[1]})" if fastest and auto else "—"
        r_best = f"{fastest[0] / best[0]:.1f}× ({best[1].split()[1]})" if fastest and best else "—"
        quick = [(fastest_runs[s][d], s) for s in peers_here if fastest_runs[s][d] is not None]
        quick_auto = fastest_runs.get("trackride auto", {}).get(d)
        r_quick = (f"{min(quick)[0] / quick_auto:.1f}× ({min(quick)[1]})" if quick and quick_auto else "—")
        md.append(f"| {d:.0e} | " + " | ".join(cells) + f" | {r_auto} | {r_best} | {r_quick} |")
    mach = machine(args.trackride)
    md += ["", "## Machine and versions", "",
           "Shared machine: other jobs may use the cores (see the load average); the times are",
           "noisy, the errors and evaluations are not.", "", "| | |", "|---|---|"]
    md += [f"| {k} | {v} |" for k, v in mach.items()]
    md.append(f"| load average (1, 5, 15 min) | at start {' '.join(f'{v:.2f}' for v in load_start)}; "
              f"at end {' '.join(f'{v:.2f}' for v in load_end)} |")
    md.append("| versions | " + " · ".join(f"{k} {v}" for k, v in versions().items()) + " |")
    md.append(f"| trackride methods (from `simulate --help`) | {', '.join(methods)} |")
    svg = plot(out.with_suffix(".svg"), rows, names)
    if svg:
        md += ["", f"![error against time]({out.with_suffix('.svg').name})"]
    out.with_suffix(".md").write_text("\n".join(md) + "\n")
    print(f"wrote {out.with_suffix('.md')}" + (f" and {out.with_suffix('.svg')}" if svg else ""))


if __name__ == "__main__":
    main()
