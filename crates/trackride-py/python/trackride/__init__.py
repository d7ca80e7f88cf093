"""trackride: ride dynamics of tracked vehicles, from Python.

A half-vehicle model (hull bounce and pitch plus n road wheels) with nonlinear
torsion-bar springs and stops, hydraulic shock absorbers, rubber tyres that can lift
off and the track, run over sinusoidal, random (Ornstein–Uhlenbeck, ISO 8608),
obstacle or measured roads. The built-in vehicle is the BMP-1; ``Vehicle.bmp1_full()``
is the whole vehicle on both tracks, which also rolls, on roads of one profile or of
two tracks (``Road("left=step:height=0.1,at=5;right=flat")``).

Units are SI throughout: speeds in m/s (``20 / 3.6`` for 20 km/h), lengths in m,
times in s, forces in N. Sign conventions: positions up positive, pitch nose-up
positive, roll right side down positive, suspension deflection compression positive, damper velocity and force
rebound positive. Displacements are measured from the static equilibrium.

>>> import trackride
>>> run = trackride.simulate(trackride.Vehicle.bmp1(), trackride.Road("sine"), speed=20 / 3.6, duration=2.0)
>>> run["z_hull"].shape
(201,)

Bad input raises ``ValueError`` with the library's message (naming the key, the value
and what is allowed); a run that fails raises ``trackride.SimulationError``.
Studies on a Dask cluster: ``trackride.dask.sweep``.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _trackride
from ._table import SimulationResult, SweepTable, Table
from ._trackride import (
    ABSORBED_POWER_LIMIT_W,
    BMP1_SEED_TOML,
    BMP1_TOML,
    SHOCK_LIMIT_G,
    STATISTICS_RATE_HZ,
    Road,
    SimulationError,
    SweepPlan,
    Vehicle,
)

__all__ = [
    "Vehicle",
    "Road",
    "SimulationError",
    "SweepPlan",
    "Table",
    "SimulationResult",
    "SweepTable",
    "DamperBench",
    "Modes",
    "Suspension",
    "simulate",
    "suspension",
    "modes",
    "frf",
    "comfort",
    "damper_bench",
    "damper_fit",
    "ride_limit",
    "shock_limit",
    "sweep",
    "KMH",
    "ABSORBED_POWER_LIMIT_W",
    "SHOCK_LIMIT_G",
    "STATISTICS_RATE_HZ",
    "BMP1_TOML",
    "BMP1_SEED_TOML",
]

#: One km/h in m/s: ``30 * trackride.KMH`` is 30 km/h.
KMH = 1 / 3.6

RoadLike = Union[Road, str]


def _vehicle(vehicle: Optional[Vehicle]) -> Vehicle:
    if vehicle is None:
        return Vehicle.bmp1()
    if not isinstance(vehicle, Vehicle):
        raise ValueError(f"vehicle: expected a trackride.Vehicle, got {type(vehicle).__name__}")
    return vehicle


def _road(road: RoadLike) -> Road:
    if isinstance(road, Road):
        return road
    if isinstance(road, str):
        return Road(road)
    raise ValueError(f"road: expected a trackride.Road or a road spec string, got {type(road).__name__}")


def _float(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r}: expected a number")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number") from None


def _array(name: str, values: Any) -> np.ndarray:
    """A 1-D float64 array of `values`, or a ValueError naming the argument."""
    try:
        a = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of numbers") from None
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    return a


def simulate(
    vehicle: Optional[Vehicle] = None,
    road: RoadLike = "random",
    speed: float = 20 / 3.6,
    duration: float = 30.0,
    *,
    dt_out: float = 0.01,
    solver: str = "auto",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    dt: float = 0.0005,
) -> SimulationResult:
    """Simulates one run of `vehicle` over `road` at constant `speed`.

    The vehicle starts at rest in its static equilibrium with its front wheel at
    X = 0 and runs forward; every built-in road is flat before X = 0.

    A vehicle on both tracks (``Vehicle.bmp1_full()``, ``vehicle.is_whole``) runs on
    the road's left and right profiles, as the CLI's ``simulate`` runs it, and its
    result has the roll columns (``roll`` [rad, right side down +], ``vroll``,
    ``acc_roll``, ``acc_seat_y``) and the wheel columns per side (``z_wheel_l3``,
    ``z_wheel_r3``, ...). A half vehicle runs on the road's single profile; it refuses a
    road of two tracks (``road.is_two_track``) with the library's message.

    Args:
        vehicle: the vehicle (default: ``Vehicle.bmp1()``).
        road: a ``Road`` or a road spec string (default: the seed's random road), of
            one profile or of two tracks (``"left=step:height=0.1,at=5;right=flat"``).
        speed: forward speed [m/s] (default 20 km/h = 5.556 m/s), in (0, 100].
        duration: simulated time [s].
        dt_out: output sample interval [s]; the summary's figures are sampled at
            500 Hz internally whatever it is.
        solver: ``"auto"`` (the default: the adaptive pair with the fewest evaluations
            at `rtol`, as on the CLI), ``"dopri5"``, ``"tsit5"``, ``"dop853"``,
            ``"vern6"`` (adaptive, `rtol`, `atol` [m, rad, m/s, rad/s]) or ``"rk4"``
            (fixed step `dt` [s]).

    Returns:
        A ``SimulationResult``: the columns of the CLI's ``timeseries.csv`` as numpy
        arrays (``result["acc_seat"]``), ``.summary`` (a dict, the CLI's
        ``summary.json``), ``.comfort`` and ``.to_pandas()``.

    Raises:
        ValueError: a bad speed, duration, solver setting, vehicle or road, or a half
            vehicle on a road of two tracks.
        SimulationError: the run failed (tolerance not met, divergence, no equilibrium).
    """
    names, arrays, summary = _trackride.simulate(
        _vehicle(vehicle),
        _road(road),
        _float("speed", speed),
        _float("duration", duration),
        _float("dt_out", dt_out),
        solver,
        _float("rtol", rtol),
        _float("atol", atol),
        _float("dt", dt),
    )
    return SimulationResult(dict(zip(names, arrays)), summary)


class Suspension(Table):
    """The torsion-bar characteristic at the wheel: ``deflection`` [m, compression +
    from the free position], ``force`` [N, compression +] and ``stiffness`` dP/df
    [N/m], beyond full bump on the bump stop and below 0 on the rebound stop.
    ``figures`` holds the bar's figures as the CLI's ``suspension.json``: torsional
    rate [N·m/rad], full travel [m] and its force [N], mean, free and full-travel
    stiffness [N/m]."""

    def __init__(self, columns: Mapping[str, Any], figures: Dict[str, Any]):
        super().__init__(columns)
        self.figures: Dict[str, Any] = figures


def suspension(vehicle: Optional[Vehicle] = None, deflection: Optional[Any] = None) -> Suspension:
    """The torsion-bar characteristic S(δ) of `vehicle` (DESIGN §1.1), as the CLI's
    ``suspension``: at `deflection` [m] (default: 401 points from 5 % below the free
    position to 5 % beyond full bump)."""
    d = None if deflection is None else _array("deflection", deflection)
    (names, arrays), figures = _trackride.suspension(_vehicle(vehicle), d)
    return Suspension(dict(zip(names, arrays)), figures)


class Modes(Table):
    """Modes of the linearised vehicle, one row per oscillatory mode, by frequency.

    Columns: ``natural_frequency_hz`` (|λ|/2π), ``damped_frequency_hz``,
    ``damping_ratio``, ``undamped_frequency_hz`` (all damping removed), ``label``
    (``hull pitch``, ``hull bounce``, ``hull roll``, ``wheel hop``), ``energy_bounce``,
    ``energy_pitch``, ``energy_wheels`` (shares of the kinetic energy), and for the
    whole vehicle (``Vehicle.bmp1_full()``) ``energy_roll``.
    ``shapes`` holds the mode shapes (rows: modes; columns: z_hull [m], pitch [rad],
    z_wheel 1..n [m]; for the whole vehicle z_hull, pitch, roll [rad, right side down],
    z_wheel left 1..n, right 1..n; largest component 1) and
    ``relaxation_time_constants_s`` the time constants of the real eigenvalues [s].
    """

    def __init__(self, analysis: Dict[str, Any]):
        modes = analysis["modes"]
        super().__init__(
            {
                "natural_frequency_hz": [m["natural_frequency_hz"] for m in modes],
                "damped_frequency_hz": [m["damped_frequency_hz"] for m in modes],
                "damping_ratio": [m["damping_ratio"] for m in modes],
                "undamped_frequency_hz": [m["undamped_frequency_hz"] for m in modes],
                "label": np.array([m["label"] for m in modes], dtype=object),
                "energy_bounce": [m["energy_share"][0] for m in modes],
                "energy_pitch": [m["energy_share"][1] for m in modes],
                "energy_wheels": [m["energy_share"][2] for m in modes],
                **(
                    {"energy_roll": [m["roll_energy_share"] for m in modes]}
                    if modes and "roll_energy_share" in modes[0]
                    else {}
                ),
            }
        )
        self.shapes: np.ndarray = np.array([m["shape"] for m in modes], dtype=np.float64)
        self.relaxation_time_constants_s: np.ndarray = np.array(
            analysis["relaxation_time_constants_s"], dtype=np.float64
        )
        self.raw: Dict[str, Any] = analysis
        """The analysis as the CLI's ``modes --json`` prints it."""


def modes(vehicle: Optional[Vehicle] = None) -> Modes:
    """Modes of `vehicle` linearised about its static equilibrium on flat ground, the
    dampers at zero velocity (mean of their compression and rebound slopes), as the
    CLI's ``modes``. The BMP-1: pitch near 0.81 Hz, bounce near 1.30 Hz, wheel hop
    near 18 Hz."""
    return Modes(_trackride.modes(_vehicle(vehicle)))


def frf(
    vehicle: Optional[Vehicle] = None,
    speed: float = 20 / 3.6,
    frequencies: Optional[Any] = None,
    *,
    f_min: float = 0.1,
    f_max: float = 30.0,
    points: int = 400,
    amplitude: float = 0.0,
    input: str = "in-phase",
) -> Table:
    """Frequency response of the linearised vehicle to a sinusoidal road, each wheel
    delayed by (x_1 − x_i)/speed, as the CLI's ``frf``.

    Args:
        speed: forward speed [m/s]; sets the delay between the wheels.
        frequencies: frequencies [Hz]; default `points` log-spaced from `f_min` to
            `f_max` (the CLI's grid).
        amplitude: road amplitude [m] at which each damper is linearised
            (describing function, per frequency); 0 linearises at zero velocity (the
            whole vehicle's only linearisation).
        input: the road under the whole vehicle's two tracks: ``"in-phase"`` (the same
            under both: the half model's response) or ``"antiphase"`` (+Z under the
            left track, −Z under the right: roll alone); a half model takes
            ``"in-phase"`` only, as the CLI's ``--input``.

    Returns:
        A ``Table`` with the columns of the CLI's ``frf.csv`` (``frequency_hz``,
        ``bounce_m_per_m``, ``bounce_phase_deg``, ``pitch_rad_per_m``,
        ``pitch_phase_deg``, ``seat_acc_per_m``, ``seat_acc_phase_deg``,
        ``road_amplitude_m``, ``tyre_load_ratio``, ``stroke_ratio``, per damped station
        i ``damper_coefficient_i_n_s_per_m`` and ``damper_velocity_amplitude_i_m_per_s``)
        and the complex responses per metre of road amplitude ``bounce`` [m/m],
        ``pitch`` [rad/m], ``seat_acceleration`` [(m/s²)/m], phases against the road
        under the front wheel. The whole vehicle adds ``roll_rad_per_m``,
        ``roll_phase_deg``, ``seat_lat_acc_per_m``, ``seat_lat_acc_phase_deg``
        (damped stations named ``l1``, ``r1``...) and the complex ``roll`` [rad/m] and
        ``seat_lateral_acceleration`` [(m/s²)/m].
    """
    f = None if frequencies is None else _array("frequencies", frequencies)
    names, arrays = _trackride.frf(
        _vehicle(vehicle),
        _float("speed", speed),
        f,
        _float("f_min", f_min),
        _float("f_max", f_max),
        int(points),
        _float("amplitude", amplitude),
        str(input),
    )
    cols = dict(zip(names, arrays))
    for name in ("bounce", "pitch", "seat_acceleration", "roll", "seat_lateral_acceleration"):
        if name + "_re" in cols:
            cols[name] = cols.pop(name + "_re") + 1j * cols.pop(name + "_im")
    return Table(cols)


def comfort(acc: Any, dt: float, weighting: str = "Wk") -> Dict[str, Any]:
    """ISO 2631-1 and NRMM ride-comfort figures of an acceleration record, as the CLI's
    ``comfort``.

    Args:
        acc: acceleration samples, uniformly spaced: m/s² for ``Wk`` (vertical, seated)
            and ``Wd`` (horizontal), rad/s² for ``We`` (rotational).
        dt: sample interval [s] (at least 200 Hz resolves the weightings' 80 Hz band).

    Returns:
        A dict: ``a_w`` (weighted RMS), ``crest_factor``, ``mtvv`` (largest 1 s running
        RMS), ``vdv`` [m/s^1.75 or rad/s^1.75]; for Wk and Wd also ``absorbed_power``
        [W] (NRMM, 6 W is the ride limit) and ``comfort`` (the ISO 2631-1 Annex C label).
    """
    return _trackride.comfort(_array("acc", acc), _float("dt", dt), weighting)


class DamperBench:
    """Result of the virtual damper rig: ``peaks`` (a ``Table`` as the CLI's
    ``peaks.csv``: ``frequency`` [Hz], ``amplitude`` [m], ``peak_velocity_rebound``
    [m/s], ``peak_force_rebound`` [N], ``peak_velocity_compression`` [m/s, negative],
    ``peak_force_compression`` [N, negative], ``loop_energy`` [J per cycle]) and
    ``records``, one ``Table`` per test (``t`` [s], ``displacement`` [m, extension +],
    ``velocity`` [m/s, rebound +], ``force`` [N, rebound +]) with its ``frequency`` and
    ``amplitude`` attributes."""

    def __init__(self, tests: List[Dict[str, Any]]):
        keys = [
            "frequency",
            "amplitude",
            "peak_velocity_rebound",
            "peak_force_rebound",
            "peak_velocity_compression",
            "peak_force_compression",
            "loop_energy",
        ]
        self.peaks = Table({k: np.array([t[k] for t in tests], dtype=np.float64) for k in keys})
        self.records: List[Table] = []
        for t in tests:
            rec = Table({k: t[k] for k in ("t", "displacement", "velocity", "force")})
            rec.frequency = t["frequency"]  # type: ignore[attr-defined]
            rec.amplitude = t["amplitude"]  # type: ignore[attr-defined]
            self.records.append(rec)

    def __repr__(self) -> str:
        return f"DamperBench({len(self.records)} tests)"


def damper_bench(
    vehicle: Optional[Vehicle] = None,
    frequencies: Sequence[float] = (1.0, 2.0, 3.0, 4.0, 5.0),
    amplitudes: Sequence[float] = (0.01, 0.02, 0.03, 0.04, 0.05),
    *,
    cycles: int = 2,
    samples_per_cycle: int = 400,
    gas_preload: float = 0.0,
    gas_rate: float = 0.0,
) -> DamperBench:
    """Drives the vehicle's shock absorber on a virtual rig (as the seed's MTS 793) with
    strokes x(t) = A·sin(2πf·t), extension positive, for every frequency [Hz] and
    amplitude [m], as the CLI's ``damper bench``. A gas force ``gas_preload +
    gas_rate·x`` [N, rebound +] is added as a load cell would read it."""
    tests = _trackride.damper_bench(
        _vehicle(vehicle),
        [float(f) for f in frequencies],
        [float(a) for a in amplitudes],
        int(cycles),
        int(samples_per_cycle),
        _float("gas_preload", gas_preload),
        _float("gas_rate", gas_rate),
    )
    return DamperBench(tests)


def _record(k: int, r: Any) -> Tuple[str, np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(r, (tuple, list)) and len(r) == 3:
        t, x, f = r
        name = f"record {k + 1}"
    else:
        try:
            t, x, f = r["t"], r["displacement"], r["force"]
        except (KeyError, TypeError, IndexError):
            raise ValueError(
                f"records[{k}]: expected (t, displacement, force) or a mapping with those keys"
            ) from None
        name = getattr(r, "name", None) or (r.get("name") if isinstance(r, dict) else None) or f"record {k + 1}"
    return (
        str(name),
        _array(f"records[{k}].t", t),
        _array(f"records[{k}].displacement", x),
        _array(f"records[{k}].force", f),
    )


def damper_fit(
    records: Iterable[Any],
    gas_force: Union[str, float] = "auto",
    frequency: Optional[float] = None,
) -> Dict[str, Any]:
    """Identifies a damper from sinusoidal rig records, as the CLI's ``damper fit``.

    Args:
        records: each ``(t, displacement, force)`` or a mapping/table with those keys
            (``damper_bench(...).records`` works): t [s], displacement [m, extension
            +], force [N, rebound +] including the gas force as measured.
        gas_force: ``"auto"`` (mean force at the stroke's turning points) or the gas
            force to remove [N, rebound +].
        frequency: frequency [Hz] of the trend line for the average coefficient: one of
            the tested frequencies (default 3 Hz, or the nearest tested one).

    Returns:
        A dict with the keys of the CLI's ``summary.json`` (``gas_force``,
        ``bilinear`` [N·s/m], ``average_coefficient`` [N·s/m], ``series``, ``fit``,
        ``per_record``) and ``toml``: the ``[shock_absorber]`` section for each model
        (``table``, ``bilinear``, ``series``, ``linear``).
    """
    recs = [_record(k, r) for k, r in enumerate(records)]
    if isinstance(gas_force, str):
        if gas_force.strip().lower() != "auto":
            raise ValueError(f"gas_force = {gas_force!r}: \"auto\" or a force in N")
        gas: Optional[float] = None
    else:
        gas = _float("gas_force", gas_force)
    return _trackride.damper_fit(recs, gas, None if frequency is None else _float("frequency", frequency))


def ride_limit(
    vehicle: Optional[Vehicle] = None,
    roads: Sequence[RoadLike] = ("iso8608:class=B", "iso8608:class=C", "iso8608:class=D", "iso8608:class=E"),
    *,
    power: float = ABSORBED_POWER_LIMIT_W,
    seeds: int = 3,
    distance: float = 300.0,
    min_speed: float = 2 / 3.6,
    max_speed: float = 65 / 3.6,
    solver: str = "auto",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    dt: float = 0.0005,
    interior_speeds: int = 3,
) -> Table:
    """Ride-limited speed on each road: the speed [m/s] at which the absorbed power at
    the seat (NRMM) reaches `power` [W], as the CLI's ``ride-limit``.

    Every run covers `distance` [m]; random roads are averaged over the realisations
    seed = 1..`seeds` (replacing the spec's seed). The search steps up from `min_speed`
    by 25 % to `max_speed` [m/s] until the power reaches the limit, evaluates
    `interior_speeds` more speeds inside that bracket and reads the limit off the power
    law P ∝ v^b fitted through them (robust to the scatter of a partly chaotic ride).
    Every run integrates with `solver`, `rtol`, `atol` and `dt` as ``simulate`` does
    (the CLI's ``--solver``, ``--rtol``, ``--atol``, ``--dt``).

    Returns:
        A ``Table``, one row per road, the columns of the CLI's ``ride_limit.json``
        results (the library's ride-limit record): ``road``, ``seeds_used`` (the list
        of seeds on a random road, else None), ``speed_kmh`` [km/h], ``limited_by``
        (``power``, ``top-speed`` or ``below-minimum``), ``absorbed_power_w`` [W] at
        that speed, ``roughness_rms_m`` [m], ``realisations``, ``evaluations``,
        ``speed_error_kmh`` [km/h] (one standard error of the speed from the scatter
        about the fitted law) and ``exponent`` (b), both NaN where no law was fitted,
        then ``roughness_nrmm_m`` [m] and ``roughness_nrmm_in`` [in]: NRMM's roughness,
        the RMS elevation once the centred 10-ft (3.048 m) moving average is subtracted
        (the measure on the roughness axis of NRMM's ride curves), where
        ``roughness_rms_m`` is the RMS height of the whole road, long waves included;
        of a road of two tracks both are the mean of the two tracks', and
        ``roughness_rms_left_m`` and ``roughness_rms_right_m`` [m] give each track's RMS
        height (NaN where both tracks are one profile).

    A road of two tracks (``left=…;right=…``, a random road with a ``coherence``,
    points or a file of ``x,z_left,z_right``) needs the whole vehicle
    (``Vehicle.bmp1_full()``), which then runs on both tracks of every realisation
    (each seed redraws both); a half vehicle refuses it (ValueError naming ``road``).
    The limit is the absorbed power of the seat's vertical acceleration for either
    model, so on identical tracks the whole vehicle's limit is the half model's.
    """
    if int(interior_speeds) < 1:  # a negative int would not convert to the binding's usize
        raise ValueError(f"interior_speeds = {interior_speeds}: at least 1")
    rows = _trackride.ride_limit(
        _vehicle(vehicle),
        [_road(r) for r in roads],
        _float("power", power),
        int(seeds),
        _float("distance", distance),
        _float("min_speed", min_speed),
        _float("max_speed", max_speed),
        _float("rtol", rtol),
        _float("atol", atol),
        int(interior_speeds),
        solver,
        _float("dt", dt),
    )
    keys = [
        "road",
        "seeds_used",
        "speed_kmh",
        "limited_by",
        "absorbed_power_w",
        "roughness_rms_m",
        "realisations",
        "evaluations",
        "speed_error_kmh",
        "exponent",
        "roughness_nrmm_m",
        "roughness_nrmm_in",
        "roughness_rms_left_m",
        "roughness_rms_right_m",
    ]
    dtype = {"road": object, "limited_by": object, "evaluations": np.int64, "realisations": np.int64}
    columns = {}
    for k in keys:
        if k == "seeds_used":
            # One list per row: np.array would make equal-length lists a 2-D array.
            columns[k] = np.empty(len(rows), dtype=object)
            columns[k][:] = [r[k] for r in rows]
        else:
            # None (no fitted law) becomes NaN in a float column.
            columns[k] = np.array([r[k] for r in rows], dtype=dtype.get(k, np.float64))
    return Table(columns)


def _value_text(key: str, v: Any) -> str:
    """A swept value as the TOML text the CLI's `--vary` takes (and case ids show)."""
    if isinstance(v, (bool, np.bool_)):
        raise ValueError(f"vary[{key!r}]: {v!r}: expected numbers, lists of numbers or strings")
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ",".join(_value_text(key, x) for x in v) + "]"
    raise ValueError(f"vary[{key!r}]: {v!r}: expected numbers, lists of numbers or strings")


def _plan(
    vehicle: Optional[Vehicle],
    speeds: Union[float, Sequence[float]],
    roads: Union[RoadLike, Sequence[RoadLike]],
    vary: Optional[Mapping[str, Sequence[Any]]],
    duration: float,
    dt_out: float,
    solver: str,
    rtol: float,
    atol: float,
    dt: float,
) -> SweepPlan:
    """The checked plan of a sweep, from the arguments of ``sweep``."""
    if isinstance(speeds, (int, float)):
        speeds = [speeds]
    if isinstance(roads, (str, Road)):
        roads = [roads]
    axes: List[Tuple[str, List[str]]] = []
    for key, values in (vary or {}).items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            raise ValueError(f"vary[{key!r}]: expected a list of values, got {values!r}")
        axes.append((str(key), [_value_text(key, v) for v in values]))
    return SweepPlan(
        _vehicle(vehicle),
        [_float("speeds", s) for s in speeds],
        [_road(r) for r in roads],
        axes,
        _float("duration", duration),
        _float("dt_out", dt_out),
        _float("rtol", rtol),
        _float("atol", atol),
        solver,
        _float("dt", dt),
    )


def sweep(
    vehicle: Optional[Vehicle] = None,
    speeds: Sequence[float] = (10 / 3.6, 20 / 3.6, 30 / 3.6),
    roads: Union[RoadLike, Sequence[RoadLike]] = ("random",),
    vary: Optional[Mapping[str, Sequence[Any]]] = None,
    duration: float = 30.0,
    *,
    dt_out: float = 0.01,
    solver: str = "auto",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    dt: float = 0.0005,
    threads: Optional[int] = None,
) -> SweepTable:
    """Runs every combination of `speeds` [m/s], `roads` and the values of each key in
    `vary` (``{"shock_absorber.ratio": [0.8, 1.0]}``) in parallel in Rust, with the GIL
    released, as the CLI's ``sweep``.

    Cases are ordered as the CLI's: roads outermost, then the swept keys' values (first
    key slowest), speeds innermost. Each road is generated once, long enough for the
    fastest case, so every speed sees the same terrain.

    With a whole vehicle (``Vehicle.bmp1_full()``) roads of two tracks run too, a side's
    own keys can be swept (``{"left.shock_absorber.wheels": [[1, 6], []]}``: the left
    dampers failed), and the table gains the run summary's roll columns ``roll_rms``,
    ``roll_peak`` [rad], ``acc_seat_y_rms``, ``a_w_seat_y`` [m/s²], ``a_w_roll``
    [rad/s²] and ``vibration_total_value`` [m/s²] before ``status``. A half vehicle
    refuses a road whose tracks differ.

    Args:
        duration: simulated time of each case [s].
        dt_out: output interval [s].
        solver, rtol, atol, dt: the integrator of every case, as ``simulate``'s
            (``"auto"`` by default; the CLI's ``--solver``, ``--rtol``, ``--atol``,
            ``--dt``).
        threads: worker threads (default: every core).

    Returns:
        A ``SweepTable`` with the columns of the CLI's ``results.csv`` (plus ``speed``
        [m/s]); a case that failed has its message in ``status`` and NaN figures.

    Raises:
        ValueError: a bad vehicle key or value in `vary`, speed, road or setting (the
            whole sweep is checked before any case runs).
    """
    plan = _plan(vehicle, speeds, roads, vary, duration, dt_out, solver, rtol, atol, dt)
    return SweepTable(plan.header, plan.run(None, threads), plan.speeds)


def shock_limit(
    vehicle: Optional[Vehicle] = None,
    heights: Sequence[float] = (0.10, 0.15, 0.20, 0.25, 0.30),
    *,
    limit: float = SHOCK_LIMIT_G,
    max_speed: float = 65 / 3.6,
    solver: str = "auto",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    dt: float = 0.0005,
    side: Optional[str] = None,
) -> Table:
    """Obstacle-limited speed per half-round obstacle height [m], as the CLI's
    ``shock-limit``: the lowest speed at which the seat's peak upward acceleration,
    low-passed at 30 Hz (NRMM), reaches `limit` [g] (2.5 g by default).

    `side` ``"left"`` or ``"right"`` puts the obstacles under that track only (the other
    level), for a whole vehicle (``Vehicle.bmp1_full()``); ``None`` across both tracks.

    Each height's crossing is scanned from 5 km/h in steps of 2.5 km/h to `max_speed`
    [m/s]; the first scanned crossing of the limit is refined by bisection to 0.05 km/h.
    Every crossing integrates with `solver`, `rtol`, `atol` and `dt` as ``simulate``
    does (the CLI's ``--solver``, ``--rtol``, ``--atol``, ``--dt``).

    Returns:
        A ``Table``, one row per height: ``height_m``, ``limited_by`` (``peak``,
        ``top-speed`` or ``below-minimum``), ``speed_kmh`` [km/h] (the limit), and the
        crossing at that speed: ``peak_up_g``, ``peak_down_g`` [g], ``dz_m_s2`` [m/s²],
        ``se_mpa`` [MPa] (ISO 2631-5), ``bump_stop_s`` and ``lift_off_s`` [s] (the longest
        time any wheel spent on its bump stop or off the ground), ``peak_pitch_rad``;
        ``evaluations``; and the scanned curve of each height as arrays in
        ``scan_speed_kmh`` and ``scan_peak_up_g``.
    """
    curves = _trackride.shock_limit(
        _vehicle(vehicle),
        [_float("heights", h) for h in heights],
        _float("limit", limit),
        _float("max_speed", max_speed),
        _float("rtol", rtol),
        _float("atol", atol),
        side,
        solver,
        _float("dt", dt),
    )
    at = [c["at_limit"] for c in curves]
    columns: Dict[str, Any] = {
        "height_m": np.array([c["height_m"] for c in curves], dtype=np.float64),
        "limited_by": np.array([c["kind"] for c in curves], dtype=object),
        "speed_kmh": np.array([c["limit_speed_kmh"] for c in curves], dtype=np.float64),
    }
    for k in ["peak_up_g", "peak_down_g", "dz_m_s2", "se_mpa", "bump_stop_s", "lift_off_s", "peak_pitch_rad"]:
        columns[k] = np.array([p[k] for p in at], dtype=np.float64)
    columns["evaluations"] = np.array([len(c["scanned"]) + len(c["refined"]) for c in curves], dtype=np.int64)
    for name, key in [("scan_speed_kmh", "speed_kmh"), ("scan_peak_up_g", "peak_up_g")]:
        # One array per row: np.array would make equal-length lists a 2-D array.
        columns[name] = np.empty(len(curves), dtype=object)
        columns[name][:] = [np.array([p[key] for p in c["scanned"]], dtype=np.float64) for c in curves]
    return Table(columns)
