"""Type stubs of the Rust extension ``trackride._trackride`` (wrapped by ``trackride``)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

BMP1_TOML: str
BMP1_SEED_TOML: str
#: Rate at which a run's summary figures sample the solution [Hz].
STATISTICS_RATE_HZ: float
#: NRMM ride limit of absorbed power at the seat [W].
ABSORBED_POWER_LIMIT_W: float

KeyValue = Union[float, int, str, Sequence[float], Sequence[int], npt.NDArray[Any]]

class SimulationError(RuntimeError):
    """A run that failed: tolerance not met, divergence, no static equilibrium."""

class Vehicle:
    """A half-vehicle (one side), or the whole vehicle on both tracks, as in a vehicle
    TOML file; keys ``section.key``, SI units."""

    @staticmethod
    def bmp1() -> Vehicle:
        """The built-in BMP-1, the physically complete model."""
    @staticmethod
    def bmp1_full() -> Vehicle:
        """The built-in BMP-1 on both tracks (track width B [m]); it rolls, right side down +."""
    @staticmethod
    def bmp1_seed() -> Vehicle:
        """The seed paper's BMP-1: point contact, no road-wheel damping, no track."""
    @staticmethod
    def from_toml(source: Union[str, os.PathLike[str]], overrides: Optional[List[str]] = None) -> Vehicle:
        """A vehicle from TOML text or a file path, with ``section.key=value`` overrides."""
    def set(self, key: str, value: KeyValue) -> None:
        """Sets one key (units of the vehicle file); ValueError for a bad key or value."""
    def set_all(self, edits: Dict[str, KeyValue]) -> None:
        """Sets several keys, checked together."""
    def get(self, key: str) -> Union[float, List[float], List[int], str]:
        """The value of one key."""
    @staticmethod
    def _restore(text: str, source: str, edits: List[str]) -> Vehicle: ...
    @property
    def source(self) -> str:
        """Where it came from, as a run's summary names it."""
    @property
    def overrides(self) -> List[str]:
        """Edits made since, ``section.key=value``."""
    def with_overrides(self, overrides: List[str]) -> Vehicle:
        """A copy with ``section.key=value`` overrides applied (as the CLI's ``--set``)."""
    def to_toml(self) -> str:
        """The vehicle as TOML (reads back to the same vehicle)."""
    def copy(self) -> Vehicle: ...
    @property
    def name(self) -> str: ...
    @property
    def wheel_count(self) -> int: ...
    @property
    def is_whole(self) -> bool:
        """True for a vehicle on both tracks (``hull.track_width``)."""
    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> Tuple[Any, ...]: ...

class Road:
    """A road profile z(X) [m, up] over ground coordinate X [m], one under both tracks
    or one under each (left y = +B/2, right y = -B/2)."""

    def __init__(self, spec: str) -> None:
        """A road from a spec ``KIND[:key=value,...]`` (the CLI's ``--road``), of one
        profile or of two tracks (``left=SPEC;right=SPEC``, ``twist``, ``coherence=``); a
        ``file:PATH`` road (``x,z`` or ``x,z_left,z_right``) and a side's file are read
        as the CLI reads them, within the ``TRACKRIDE_MAX_*`` limits."""
    @staticmethod
    def _from_side_points(
        spec: str, left: Optional[Tuple[List[float], List[float]]], right: Optional[Tuple[List[float], List[float]]]
    ) -> Road: ...
    @staticmethod
    def from_points(
        x: npt.NDArray[np.float64],
        z: npt.NDArray[np.float64],
        z_right: Optional[npt.NDArray[np.float64]] = None,
        name: str = "points",
    ) -> Road:
        """A road through measured points x [m] (increasing), z [m, up] under both
        tracks, or under the left one and `z_right` [m, up] under the right one."""
    @property
    def spec(self) -> str:
        """The canonical spec."""
    @property
    def is_stochastic(self) -> bool: ...
    @property
    def is_two_track(self) -> bool:
        """True for a road with its own profile under each track."""
    def with_seed(self, seed: int) -> Road: ...
    def height(
        self, x: npt.NDArray[np.float64], length: Optional[float] = None, side: Optional[str] = None
    ) -> npt.NDArray[np.float64]:
        """Road height [m, up] at each x [m] under track `side` ("left", "right"; needed
        for a road of two tracks)."""
    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> Tuple[Any, ...]: ...

def simulate(
    vehicle: Vehicle,
    road: Road,
    speed: float,
    duration: float,
    dt_out: float,
    solver_name: str,
    rtol: float,
    atol: float,
    dt: float,
) -> Tuple[List[str], List[npt.NDArray[np.float64]], Dict[str, Any]]:
    """One run: its column names, columns and summary. `solver_name` is read as the CLI's
    --solver: "auto", "dopri5", "tsit5", "dop853", "vern6" (adaptive, `rtol`, `atol`) or
    "rk4" (fixed step `dt` [s])."""
def _time_run(
    vehicle: Vehicle, road: Road, speed: float, duration: float, dt_out: float, repeats: int
) -> List[float]:
    """Wall times [s] of runs made entirely in Rust (the benchmark's reference)."""
def _integrate_timed(
    vehicle: Vehicle,
    road: Road,
    speed: float,
    duration: float,
    dt_out: float,
    solver_name: str,
    rtol: float,
    atol: float,
    repeats: int,
) -> Tuple[List[float], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], int]:
    """Wall times [s] of `repeats` integrations of the states alone (set-up untimed), then
    t [s], z_hull [m] and pitch [rad] from the equilibrium, and the RHS evaluations."""

def suspension(
    vehicle: Vehicle, deflection: Optional[npt.NDArray[np.float64]] = None
) -> Tuple[Tuple[List[str], List[npt.NDArray[np.float64]]], Dict[str, Any]]: ...
def modes(vehicle: Vehicle) -> Dict[str, Any]: ...
def frf(
    vehicle: Vehicle,
    speed: float,
    frequencies: Optional[npt.NDArray[np.float64]],
    f_min: float,
    f_max: float,
    points: int,
    amplitude: float,
    input: str,
) -> Tuple[List[str], List[npt.NDArray[np.float64]]]: ...
def comfort(acc: npt.NDArray[np.float64], dt: float, weighting: str) -> Dict[str, Any]: ...
def damper_bench(
    vehicle: Vehicle,
    frequencies: List[float],
    amplitudes: List[float],
    cycles: int,
    samples_per_cycle: int,
    gas_preload: float,
    gas_rate: float,
) -> List[Dict[str, Any]]: ...
def damper_fit(
    records: List[Tuple[str, npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]],
    gas_force: Optional[float],
    frequency: Optional[float],
) -> Dict[str, Any]: ...
class RideLimitRow(TypedDict):
    """One road's ride-limited speed: the library's record, as in the CLI's ``ride_limit.json``."""

    road: str
    #: Seeds of a random road's realisations; None on any other road.
    seeds_used: Optional[List[int]]
    speed_kmh: float
    #: ``power``, ``top-speed`` or ``below-minimum``.
    limited_by: str
    absorbed_power_w: float
    roughness_rms_m: float
    realisations: int
    evaluations: int
    #: One standard error of the speed [km/h]; None where no power law was fitted.
    speed_error_kmh: Optional[float]
    #: Exponent b of the fitted P ∝ v^b; None where no power law was fitted.
    exponent: Optional[float]
    roughness_nrmm_m: float
    roughness_nrmm_in: float
    #: Each track's RMS height [m] of a road whose tracks differ; None where both are one.
    roughness_rms_left_m: Optional[float]
    roughness_rms_right_m: Optional[float]

def ride_limit(
    vehicle: Vehicle,
    roads: List[Road],
    power: float,
    seeds: int,
    distance: float,
    min_speed: float,
    max_speed: float,
    rtol: float,
    atol: float,
    interior_speeds: int,
    solver_name: str = "auto",
    dt: float = 0.0005,
) -> List[RideLimitRow]: ...
def shock_limit(
    vehicle: Vehicle,
    heights: List[float],
    limit: float,
    max_speed: float,
    rtol: float,
    atol: float,
    side: Optional[str] = None,
    solver_name: str = "auto",
    dt: float = 0.0005,
) -> List[Dict[str, Any]]: ...

SHOCK_LIMIT_G: float

class SweepPlan:
    """A checked sweep: every combination of speeds [m/s], roads and swept key values."""

    def __init__(
        self,
        vehicle: Vehicle,
        speeds: List[float],
        roads: List[Road],
        axes: List[Tuple[str, List[str]]],
        duration: float,
        dt_out: float,
        rtol: float,
        atol: float,
        solver: str = "auto",
        dt: float = 0.0005,
    ) -> None: ...
    @property
    def ids(self) -> List[str]: ...
    @property
    def solver(self) -> Dict[str, Any]:
        """The integrator of every case: ``method`` (the one that runs; ``auto`` for auto,
        which each case resolves by its road), ``requested`` and ``rtol``/``atol``, or
        rk4's ``dt`` [s]."""
    @property
    def speeds(self) -> List[float]: ...
    @property
    def header(self) -> List[str]: ...
    def __len__(self) -> int: ...
    def run(self, cases: Optional[List[int]] = None, threads: Optional[int] = None) -> List[List[str]]:
        """The results.csv rows of `cases` (all when None), run in parallel without the GIL."""
    def __reduce__(self) -> Tuple[Any, ...]: ...
