//! Sweeps: every combination of speeds, roads and vehicle-key values, run in parallel
//! with rayon and the GIL released, one `results.csv` row per case as the CLI's sweep
//! writes it. A plan gives the case ids, so that a front end (the local sweep, the Dask
//! one) can run any subset of the cases and get the same rows.

use std::collections::HashSet;

use pyo3::prelude::*;
use rayon::prelude::*;
use trackride::{
    cases, speed_key_kmh, RoadProfile, RunConfig, RunSummary, Simulation, SolverSettings, SweepCase, Vehicle,
};

use crate::road::PyRoad;
use crate::vehicle::PyVehicle;
use crate::{to_py_err, value_error};

/// Largest number of cases in one sweep, as the CLI.
const MAX_CASES: usize = 1_000_000;

/// Figures of each case in results.csv, after `case_id, speed_kmh, road` and the swept
/// keys (the CLI's columns).
const METRICS: [&str; 12] = [
    "z_hull_rms",
    "z_hull_peak",
    "pitch_rms",
    "pitch_peak",
    "acc_seat_rms",
    "a_w",
    "vdv",
    "absorbed_power",
    "comfort",
    "mean_lift_off_fraction",
    "max_peak_travel",
    "max_bump_stop_fraction",
];

/// The cases of a sweep and what every case shares.
struct Plan {
    base_vehicle: Vehicle,
    speeds: Vec<f64>,
    roads: Vec<PyRoad>,
    axes: Vec<(String, Vec<String>)>,
    cases: Vec<SweepCase>,
    base: RunConfig,
    /// Length of every road profile [m]: the longest run's (so every speed sees the same
    /// terrain, and a chunk of cases builds the same profiles as the whole sweep).
    road_length: f64,
}

impl Plan {
    fn variants(&self) -> usize {
        self.axes.iter().map(|(_, v)| v.len()).product()
    }

    /// (road, variant) of case `i`, from the documented order of `cases`.
    fn variant_of(&self, i: usize) -> (usize, usize) {
        let per_road = self.variants() * self.speeds.len();
        (i / per_road, (i / self.speeds.len()) % self.variants())
    }

    fn vehicle(&self, i: usize) -> trackride::Result<Vehicle> {
        self.base_vehicle.with_overrides(&self.cases[i].overrides)
    }
}

/// Checks the inputs and lists the cases; builds no vehicle variant and no road.
#[allow(clippy::too_many_arguments)]
fn plan(
    vehicle: &Vehicle,
    speeds: Vec<f64>,
    roads: Vec<PyRoad>,
    axes: Vec<(String, Vec<String>)>,
    duration: f64,
    dt_out: f64,
    rtol: f64,
    atol: f64,
) -> PyResult<Plan> {
    if speeds.is_empty() || roads.is_empty() {
        return Err(value_error("sweep: give at least one speed and one road"));
    }
    let mut keys = HashSet::new();
    for (key, values) in &axes {
        if !keys.insert(key.trim()) {
            return Err(value_error(format!(
                "vary: `{key}` is given twice: each key once"
            )));
        }
        if values.is_empty() {
            return Err(value_error(format!("vary: `{key}` has no values")));
        }
        for (i, v) in values.iter().enumerate() {
            if values[..i].contains(v) {
                return Err(value_error(format!(
                    "vary: `{key}` = {v} is given twice: each value once"
                )));
            }
        }
    }
    let n_variants = axes.iter().fold(1usize, |n, (_, v)| n.saturating_mul(v.len()));
    let n_cases = n_variants
        .saturating_mul(roads.len())
        .saturating_mul(speeds.len());
    if n_cases > MAX_CASES {
        return Err(value_error(format!(
            "{} roads × {n_variants} variants × {} speeds = {n_cases} cases: at most {MAX_CASES} per sweep",
            roads.len(),
            speeds.len()
        )));
    }
    let mut seen = HashSet::new();
    for &v in &speeds {
        if !seen.insert(speed_key_kmh(v)) {
            return Err(value_error(format!(
                "speeds: {} km/h is given twice: each speed once",
                speed_key_kmh(v)
            )));
        }
    }
    let base = RunConfig {
        speed: speeds[0],
        duration,
        dt_out,
        solver: SolverSettings::dopri5(rtol, atol),
    };
    for &v in &speeds {
        RunConfig { speed: v, ..base }.validate().map_err(to_py_err)?;
    }
    let mut canonical = HashSet::new();
    for r in &roads {
        if !canonical.insert(r.spec.to_string()) {
            return Err(value_error(format!(
                "roads: the same road ({}) is given twice: each road once",
                r.spec
            )));
        }
    }
    let road_length = speeds
        .iter()
        .map(|&v| RunConfig { speed: v, ..base }.road_length())
        .fold(0.0, f64::max);
    let specs: Vec<_> = roads.iter().map(|r| r.spec.clone()).collect();
    let cases = cases(&speeds, &specs, &axes);
    Ok(Plan {
        base_vehicle: vehicle.clone(),
        speeds,
        roads,
        axes,
        cases,
        base,
        road_length,
    })
}

/// `v` as results.csv writes it: Rust's shortest text that reads back to the same f64.
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The results.csv row of case `i` (the CLI's format).
fn row(p: &Plan, i: usize, result: &Result<RunSummary, String>) -> Vec<String> {
    let case = &p.cases[i];
    let mut r = vec![case.id.clone(), speed_key_kmh(case.speed), case.road.to_string()];
    r.extend(
        case.overrides
            .iter()
            .map(|o| o.split_once('=').map(|(_, v)| v).unwrap_or("").to_owned()),
    );
    match result {
        Ok(s) => {
            let c = s.comfort.as_ref().map(|c| &c.seat);
            let opt = |v: Option<f64>| v.map(num).unwrap_or_default();
            let max = |f: fn(&trackride::WheelStats) -> f64| s.wheels.iter().map(f).fold(0.0, f64::max);
            r.extend([
                num(s.z_hull.rms),
                num(s.z_hull.peak),
                num(s.pitch.rms),
                num(s.pitch.peak),
                num(s.acc_seat.rms),
                opt(c.map(|c| c.a_w)),
                opt(c.map(|c| c.vdv)),
                opt(c.map(|c| c.absorbed_power)),
                c.map(|c| c.comfort.to_owned()).unwrap_or_default(),
                num(s.mean_lift_off_fraction),
                num(max(|w| w.peak_travel)),
                num(max(|w| w.bump_stop_fraction)),
                "ok".into(),
            ]);
        }
        Err(message) => {
            r.extend(METRICS.iter().map(|_| String::new()));
            r.push(message.replace(['\n', '\r'], " "));
        }
    }
    r
}

/// Runs the cases `todo` (indices into the plan's cases) in parallel; rows in `todo` order.
fn run_cases(p: &Plan, todo: &[usize], road_length: f64) -> Vec<Vec<String>> {
    // Only the variants and roads these cases use are built: a chunk of a large sweep
    // pays for its own share.
    let mut vehicles: Vec<Option<Result<Vehicle, String>>> = vec![None; p.variants()];
    let mut profiles: Vec<Option<Result<RoadProfile, String>>> = vec![None; p.roads.len()];
    for &i in todo {
        let (road, variant) = p.variant_of(i);
        if vehicles[variant].is_none() {
            vehicles[variant] = Some(p.vehicle(i).map_err(|e| e.to_string()));
        }
        if profiles[road].is_none() {
            profiles[road] = Some(p.roads[road].profile(road_length).map_err(|e| e.to_string()));
        }
    }
    todo.par_iter()
        .map(|&i| {
            let (road, variant) = p.variant_of(i);
            let result = match (&vehicles[variant], &profiles[road]) {
                (Some(Ok(v)), Some(Ok(profile))) => Simulation::new(
                    v,
                    profile,
                    RunConfig {
                        speed: p.cases[i].speed,
                        ..p.base
                    },
                )
                .and_then(|sim| sim.run(|_| {}))
                .map_err(|e| e.to_string()),
                (Some(Err(e)), _) | (_, Some(Err(e))) => Err(e.clone()),
                _ => Err("internal error: case not prepared".to_owned()),
            };
            row(p, i, &result)
        })
        .collect()
}

/// The header of results.csv for a sweep over the keys `axis_keys` (the CLI's).
#[pyfunction]
pub fn sweep_header(axis_keys: Vec<String>) -> Vec<String> {
    let mut h: Vec<String> = ["case_id", "speed_kmh", "road"].map(String::from).into();
    h.extend(axis_keys.into_iter().map(|k| k.trim().to_owned()));
    h.extend(METRICS.map(String::from));
    h.push("status".into());
    h
}

/// Checks a sweep and lists its case ids (in the CLI's order: roads, then the swept
/// keys' values, first key slowest, then speeds) and the road length every case uses
/// [m]. Every variant's vehicle and every road is built once, so that bad input is a
/// ValueError here rather than a failed case later.
#[pyfunction]
#[pyo3(signature = (vehicle, speeds, roads, axes, duration, dt_out, rtol, atol))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_plan(
    py: Python<'_>,
    vehicle: PyRef<'_, PyVehicle>,
    speeds: Vec<f64>,
    roads: Vec<PyRef<'_, PyRoad>>,
    axes: Vec<(String, Vec<String>)>,
    duration: f64,
    dt_out: f64,
    rtol: f64,
    atol: f64,
) -> PyResult<(Vec<String>, f64)> {
    let roads: Vec<PyRoad> = roads.iter().map(|r| (**r).clone()).collect();
    let p = plan(&vehicle.inner, speeds, roads, axes, duration, dt_out, rtol, atol)?;
    py.detach(|| -> PyResult<()> {
        let per_variant = p.speeds.len();
        for i in (0..p.cases.len().min(p.variants() * per_variant)).step_by(per_variant) {
            p.vehicle(i)
                .map_err(|e| value_error(format!("variant {}: {e}", p.cases[i].overrides.join(" "))))?;
        }
        for r in &p.roads {
            r.profile(p.road_length)
                .map_err(|e| value_error(format!("road {}: {e}", r.spec)))?;
        }
        Ok(())
    })?;
    Ok((p.cases.into_iter().map(|c| c.id).collect(), p.road_length))
}

/// Runs the cases `cases` (indices into the plan's case list; all when None) on
/// `threads` threads (all cores when None) with the GIL released, and returns their
/// results.csv rows as text, in the order of `cases`. `road_length` [m] is the plan's
/// (given by a caller that runs the cases in chunks, so every chunk builds the roads of
/// the whole sweep).
#[pyfunction]
#[pyo3(signature = (vehicle, speeds, roads, axes, duration, dt_out, rtol, atol, cases = None, road_length = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_run(
    py: Python<'_>,
    vehicle: PyRef<'_, PyVehicle>,
    speeds: Vec<f64>,
    roads: Vec<PyRef<'_, PyRoad>>,
    axes: Vec<(String, Vec<String>)>,
    duration: f64,
    dt_out: f64,
    rtol: f64,
    atol: f64,
    cases: Option<Vec<usize>>,
    road_length: Option<f64>,
    threads: Option<usize>,
) -> PyResult<Vec<Vec<String>>> {
    let roads: Vec<PyRoad> = roads.iter().map(|r| (**r).clone()).collect();
    let p = plan(&vehicle.inner, speeds, roads, axes, duration, dt_out, rtol, atol)?;
    let todo: Vec<usize> = cases.unwrap_or_else(|| (0..p.cases.len()).collect());
    if let Some(&bad) = todo.iter().find(|&&i| i >= p.cases.len()) {
        return Err(value_error(format!(
            "cases: index {bad} is beyond the sweep's {} cases",
            p.cases.len()
        )));
    }
    let road_length = match road_length {
        Some(l) if l.is_finite() && l >= p.road_length => l,
        Some(l) => {
            return Err(value_error(format!(
                "road_length = {l} m: at least the sweep's {} m",
                p.road_length
            )))
        }
        None => p.road_length,
    };
    let pool = match threads {
        Some(0) => return Err(value_error("threads = 0: at least 1 (None for every core)")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
        ),
        None => None,
    };
    Ok(py.detach(|| match &pool {
        Some(pool) => pool.install(|| run_cases(&p, &todo, road_length)),
        None => run_cases(&p, &todo, road_length),
    }))
}
