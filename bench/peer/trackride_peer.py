#!/usr/bin/env python3
"""Independent reference implementation of the trackride half-vehicle ride model.

Written from /work/shared/DESIGN.md (sections 1, 1.1, 1.2, 1.3), not from the Rust
sources, the way a suspension engineer would write the model in Python: numpy for
the forces, scipy's ``solve_ivp`` (RK45, the Dormand-Prince 5(4) pair) for the
integration, ``fsolve`` for the static equilibrium.

Model (one side, n road wheels, 2 + n degrees of freedom):

    state y = [z_b, phi, z_w[0..n], z_b', phi', z_w'[0..n]]      (up +, nose-up +)
    delta   = z_w - z_b - x*phi                                  (compression +)
    Fs      = S(delta)           torsion bar from its geometry, with stops
    v       = -r * d(delta)/dt   piston velocity, rebound +      (damped wheels only)
    Fd      = D(v)               damper force, rebound +
    U       = Fs - r*Fd          upward force of the strut on the hull
    Ft      = k_t * max(0, z_r(X) - z_w)                         (tyre, lift-off)
    m_b z_b''  = sum(U) - m_b g
    J   phi''  = sum(x*U)
    m_w z_w''  = Ft - U - m_w g

All positions are zero in the free state; the run starts at rest in the static
equilibrium on a flat road and the output is measured from that equilibrium.

Usage:
    python trackride_peer.py --vehicle ../../vehicles/bmp1-seed.toml \
        --road sine:amplitude=0.02,wavelength=6 --speed-kmh 20 --duration 30 \
        --rtol 1e-6 --atol 1e-8 --out out.csv
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

G = 9.81  # m/s^2


# ---------------------------------------------------------------------------
# Vehicle
# ---------------------------------------------------------------------------
class Vehicle:
    """BMP-1-type half vehicle read from the trackride TOML schema (DESIGN.md §2)."""

    def __init__(self, path: str):
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
        self.name = doc.get("name", path)

        hull = doc["hull"]
        self.m_b = float(hull["mass"])
        self.J = float(hull["pitch_inertia"])

        rw = doc["road_wheels"]
        self.x = np.asarray(rw["x"], dtype=float)  # m forward of CG, front first
        self.n = self.x.size
        self.m_w = float(rw["mass"])
        self.k_t = float(rw["tire_stiffness"])
        contact = rw.get("contact", "point")
        if contact != "point":
            raise SystemExit(f"{path}: road_wheels.contact = {contact!r}: the peer models point contact only")
        # The peer is the seed's model: no tyre damping, no track (use vehicles/bmp1-seed.toml).
        if float(rw.get("tire_damping", 0.0)) != 0.0 or "track" in doc:
            raise SystemExit(f"{path}: tyre damping and [track] are beyond the seed's model the peer implements")

        self._init_torsion_bar(doc["torsion_bar"], path)
        self._init_damper(doc.get("shock_absorber", {"wheels": []}), path)

    # --- §1.1 torsion bar -------------------------------------------------
    def _init_torsion_bar(self, tb: dict, path: str):
        kind = tb.get("characteristic", "geometric")
        if kind == "linear":
            # Check option of the schema: linear spring, no stops.
            self.spring_linear_rate = float(tb["rate"])
            self.spring = self._spring_linear
            return
        if kind != "geometric":
            raise SystemExit(f"{path}: torsion_bar.characteristic = {kind!r}: expected 'geometric' or 'linear'")
        d = float(tb["diameter"])
        L = float(tb["length"])
        Gs = float(tb["shear_modulus"])
        a = float(tb["arm_length"])
        b0 = math.radians(float(tb["assembly_angle"]))
        bmax = math.radians(float(tb["max_twist"]))
        k_theta = math.pi * d**4 * Gs / (32.0 * L)  # N·m/rad

        def f_of_beta(beta):  # wheel travel, compression +
            return a * math.sin(b0) - a * math.sin(b0 - beta)

        def P_of_beta(beta):  # vertical force at the wheel
            return k_theta * beta / (a * math.cos(b0 - beta))

        def dPdf(beta):  # dP/df = (dP/dbeta) / (df/dbeta)
            c = math.cos(b0 - beta)
            dP = k_theta / (a * c) - k_theta * beta * math.sin(b0 - beta) / (a * c * c)
            return dP / (a * c)

        self.k_theta = k_theta
        self.k_theta_over_a = k_theta / a
        self.a = a
        self.beta0 = b0
        self.sin_b0 = math.sin(b0)
        self.f_max = f_of_beta(bmax)
        self.P_max = P_of_beta(bmax)
        self.k_0 = dPdf(0.0)
        self.k_max = dPdf(bmax)
        self.k_bump_total = self.k_max + float(tb["bump_stop_stiffness"])
        self.k_reb_total = self.k_0 + float(tb["rebound_stop_stiffness"])
        self.spring = self._spring_geometric

    def _spring_geometric(self, delta: np.ndarray) -> np.ndarray:
        """S(delta), N, compression +: geometric bar in its travel, linear stops outside."""
        dc = np.minimum(np.maximum(delta, 0.0), self.f_max)  # travel clamped to [0, f_max]
        u = np.arcsin(self.sin_b0 - dc / self.a)  # u = beta0 - beta
        P = self.k_theta_over_a * (self.beta0 - u) / np.cos(u)  # k_theta*beta / (a cos(beta0 - beta))
        # Outside the travel P is held at its end value (0 or P_max) and the stop
        # adds the linear continuation; inside the travel both terms are zero.
        return (P + self.k_reb_total * np.minimum(delta, 0.0)
                + self.k_bump_total * np.maximum(delta - self.f_max, 0.0))

    def _spring_linear(self, delta: np.ndarray) -> np.ndarray:
        return self.spring_linear_rate * delta

    # --- §1.2 damper ------------------------------------------------------
    def _init_damper(self, sa: dict, path: str):
        wheels = [int(w) for w in sa.get("wheels", [])]
        self.damped = np.asarray([w - 1 for w in wheels], dtype=np.intp)
        self.r = float(sa.get("ratio", 1.0))
        self.damper_model = sa.get("model", "table") if wheels else "none"
        m = self.damper_model
        if m == "table":
            self.dv = np.asarray(sa["velocity"], dtype=float)
            self.df = np.asarray(sa["force"], dtype=float)
            if self.dv.size < 2 or np.any(np.diff(self.dv) <= 0.0):
                raise SystemExit(f"{path}: shock_absorber.velocity must be strictly increasing")
            self.dslope_lo = (self.df[1] - self.df[0]) / (self.dv[1] - self.dv[0])
            self.dslope_hi = (self.df[-1] - self.df[-2]) / (self.dv[-1] - self.dv[-2])
            self.damper = self._damper_table
        elif m == "linear":
            self.c = float(sa["coefficient"])
            self.damper = lambda v: self.c * v
        elif m == "bilinear":
            self.c_comp = float(sa["compression"])
            self.c_reb = float(sa["rebound"])
            self.damper = lambda v: np.where(v > 0.0, self.c_reb, self.c_comp) * v
        elif m == "none":
            self.damper = lambda v: v * 0.0
        else:
            raise SystemExit(f"{path}: shock_absorber.model = {m!r}: the peer models table, linear, bilinear")

    def _damper_table(self, v: np.ndarray) -> np.ndarray:
        """D(v), N, rebound +: linear interpolation, end segments' slopes outside."""
        # np.interp holds the end values; add the end segments' slopes beyond them
        return (np.interp(v, self.dv, self.df)
                + self.dslope_lo * np.minimum(v - self.dv[0], 0.0)
                + self.dslope_hi * np.maximum(v - self.dv[-1], 0.0))


# ---------------------------------------------------------------------------
# Roads (§1.3): functions of the ground coordinate X (array), metres
# ---------------------------------------------------------------------------
def make_road(spec: str):
    kind, _, rest = spec.partition(":")
    if kind == "file":
        data = np.genfromtxt(rest, delimiter=",", names=True)
        xs = np.asarray(data["x"], dtype=float)
        zs = np.asarray(data["z"], dtype=float)
        # np.interp holds the end values outside [xs[0], xs[-1]]
        return lambda X: np.interp(X, xs, zs)
    params = dict(kv.split("=", 1) for kv in rest.split(",") if kv) if rest else {}
    if kind == "sine":
        A = float(params.get("amplitude", 0.1))
        k = 2.0 * math.pi / float(params.get("wavelength", 6.0))
        # flat for X < 0; sin(0) = 0, so clamping X at 0 is the same thing
        return lambda X: A * np.sin(k * np.maximum(X, 0.0))
    if kind == "flat":
        return lambda X: np.zeros_like(X)
    raise SystemExit(f"road {spec!r}: the peer knows sine, flat and file:PATH.csv")


# ---------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------
class HalfVehicle:
    """Equations of motion (DESIGN.md §1) of one vehicle on one road at constant speed."""

    def __init__(self, veh: Vehicle, road, speed: float):
        self.veh = veh
        self.road = road
        self.speed = speed  # m/s
        self.n = n = veh.n
        self.x_rel = veh.x - veh.x[0]  # wheel i at X_i = speed*t + (x_i - x_1)
        # kinematics: hull point above wheel i moves B[i] @ [z_b, phi] = z_b + x_i*phi
        self.B = np.column_stack((np.ones(n), veh.x))
        # hull accelerations from strut forces: diag(1/m_b, 1/J) @ B.T @ U
        self.A_hull = np.diag([1.0 / veh.m_b, 1.0 / veh.J]) @ self.B.T
        self.g_hull = np.array([-G, 0.0])
        self.inv_mw = 1.0 / veh.m_w
        # damper force enters U as -r*Fd on the damped wheels only
        mask = np.zeros(n)
        mask[veh.damped] = 1.0
        self.r_mask = veh.r * mask
        self.has_damper = veh.damped.size > 0

    def strut_forces(self, delta, ddelta):
        """U = Fs - r*Fd, N, upward on the hull, from deflection and its rate (compression +)."""
        U = self.veh.spring(delta)
        if self.has_damper:
            U -= self.r_mask * self.veh.damper(-self.veh.r * ddelta)  # piston v = -r*ddelta
        return U

    def rhs(self, t, y):
        n = self.n
        zw = y[2:n + 2]
        vel = y[n + 2:]
        delta = zw - self.B @ y[:2]
        ddelta = vel[2:] - self.B @ vel[:2]
        U = self.strut_forces(delta, ddelta)
        Ft = self.veh.k_t * np.maximum(self.road(self.speed * t + self.x_rel) - zw, 0.0)
        dy = np.empty_like(y)
        dy[:n + 2] = vel
        dy[n + 2:n + 4] = self.A_hull @ U + self.g_hull
        dy[n + 4:] = (Ft - U) * self.inv_mw - G
        return dy

    def static_equilibrium(self):
        """Positions [z_b, phi, z_w...] at rest on a flat road (Newton via fsolve)."""
        veh = self.veh
        n = self.n
        zeros = np.zeros(n)
        weight = np.array([veh.m_b * G, 0.0])
        scale = 1.0 / (veh.m_b * G)

        def residual(q):  # force balance, relative to the hull weight
            zw = q[2:]
            U = self.strut_forces(zw - self.B @ q[:2], zeros)
            Ft = veh.k_t * np.maximum(-zw, 0.0)
            return np.concatenate((self.B.T @ U - weight, Ft - U - veh.m_w * G)) * scale

        # start guess: the whole weight shared by the tyres, a 10 cm sag of the bars
        w = (veh.m_b + n * veh.m_w) * G / n / veh.k_t
        q0 = np.concatenate(([-0.1 - w, 0.0], np.full(n, -w)))
        q, info, ier, msg = fsolve(residual, q0, full_output=True, xtol=1e-14)
        res = np.max(np.abs(residual(q)))
        if ier != 1 and res > 1e-10:
            raise SystemExit(f"static equilibrium not found: {msg} (residual {res:.3g})")
        return q


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle", required=True, help="vehicle TOML file (trackride schema)")
    ap.add_argument("--road", default="sine:amplitude=0.02,wavelength=6",
                    help="sine:amplitude=A,wavelength=L | flat | file:PATH.csv")
    ap.add_argument("--speed-kmh", type=float, default=20.0)
    ap.add_argument("--duration", type=float, default=30.0, help="s")
    ap.add_argument("--dt-out", type=float, default=0.01, help="output interval, s")
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--atol", type=float, default=1e-8)
    ap.add_argument("--out", default="out.csv", help="output CSV")
    ap.add_argument("--json", action="store_true", help="print a JSON summary line instead of text")
    args = ap.parse_args(argv)

    veh = Vehicle(args.vehicle)
    model = HalfVehicle(veh, make_road(args.road), args.speed_kmh / 3.6)
    n = veh.n

    q_eq = model.static_equilibrium()
    y0 = np.concatenate((q_eq, np.zeros(n + 2)))
    n_out = int(round(args.duration / args.dt_out))
    t_eval = np.linspace(0.0, n_out * args.dt_out, n_out + 1)

    t0 = time.perf_counter()
    sol = solve_ivp(model.rhs, (0.0, t_eval[-1]), y0, method="RK45",
                    t_eval=t_eval, rtol=args.rtol, atol=args.atol)
    solve_s = time.perf_counter() - t0
    if not sol.success:
        raise SystemExit(f"solve_ivp failed: {sol.message}")

    Y = sol.y
    cols = [sol.t, model.speed * sol.t, Y[0] - q_eq[0], Y[1] - q_eq[1], Y[n + 2], Y[n + 3]]
    names = ["t", "x", "z_hull", "pitch", "vz_hull", "vpitch"]
    for i in range(n):
        cols.append(Y[2 + i] - q_eq[2 + i])
        names.append(f"z_wheel_{i + 1}")
    np.savetxt(args.out, np.column_stack(cols), delimiter=",", header=",".join(names),
               comments="", fmt="%.17g")

    # static figures measured from the free state, as trackride's summary reports them
    zeros = np.zeros(n)
    delta_eq = q_eq[2:] - model.B @ q_eq[:2]
    U_eq = model.strut_forces(delta_eq, zeros)
    static = {
        "z_hull": float(q_eq[0]),
        "pitch": float(q_eq[1]),
        "susp_defl": delta_eq.tolist(),
        "tire_force": (veh.k_t * np.maximum(-q_eq[2:], 0.0)).tolist(),
        "spring_force": U_eq.tolist(),
    }
    summary = {"solve_wall_s": solve_s, "nfev": int(sol.nfev), "samples": int(sol.t.size),
               "rtol": args.rtol, "atol": args.atol, "road": args.road, "static": static}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{veh.name} on {args.road} at {args.speed_kmh} km/h for {args.duration} s, "
              f"RK45 rtol {args.rtol:g} atol {args.atol:g}")
        print(f"static: hull sinkage {-1e3 * q_eq[0]:.1f} mm, pitch {1e3 * q_eq[1]:.2f} mrad, "
              "wheel loads " + " ".join(f"{f:.0f}" for f in static["tire_force"]) + " N")
        print(f"solve wall time {solve_s:.3f} s ({sol.nfev} right-hand-side evaluations)")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
