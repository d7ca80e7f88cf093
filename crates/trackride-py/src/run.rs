//! `simulate`: one run, its samples as numpy columns and its summary as a dict.

use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::{json, Value};
use trackride::{Method, RoadSpec, RunConfig, RunSummary, Simulation, SolverSettings, Vehicle};

use crate::road::PyRoad;
use crate::vehicle::PyVehicle;
use crate::{to_py_err, to_python, value_error};

/// The solver settings named as on the CLI (`dopri5` with rtol/atol, `rk4` with dt).
pub fn solver(name: &str, rtol: f64, atol: f64, dt: f64) -> PyResult<SolverSettings> {
    match name {
        "dopri5" => Ok(SolverSettings::dopri5(rtol, atol)),
        "rk4" => Ok(SolverSettings::rk4(dt)),
        other => Err(value_error(format!(
            "solver = {other:?}: one of \"dopri5\", \"rk4\""
        ))),
    }
}

/// A checked run configuration: speed [m/s], duration [s], output interval [s].
pub fn config(speed: f64, duration: f64, dt_out: f64, solver: SolverSettings) -> PyResult<RunConfig> {
    let config = RunConfig {
        speed,
        duration,
        dt_out,
        solver,
    };
    config.validate().map_err(to_py_err)?;
    Ok(config)
}

fn solver_json(config: &RunConfig) -> Value {
    match config.solver.method {
        Method::Dopri5 { rtol, atol } => json!({"method": "dopri5", "rtol": rtol, "atol": atol}),
        Method::Rk4 { dt } => json!({"method": "rk4", "dt": dt}),
    }
}

/// The keys of the CLI's `summary.json` that describe the run (not the CLI's own:
/// vehicle source, `--set` list, wall times). Mirrors the CLI's `summary_json` until the
/// library's `RunReport` replaces both.
fn summary_json(
    vehicle: &Vehicle,
    spec: &RoadSpec,
    config: &RunConfig,
    sim: &Simulation,
    s: &RunSummary,
) -> Value {
    let eq = sim.equilibrium();
    let seed = match spec {
        RoadSpec::Random { seed, .. } | RoadSpec::Iso8608 { seed, .. } => json!(seed),
        _ => Value::Null,
    };
    json!({
        "vehicle": vehicle.name,
        "road": spec.to_string(),
        "seed": seed,
        "contact": serde_json::to_value(vehicle.road_wheels.contact).unwrap_or(Value::Null),
        "speed_m_s": config.speed,
        "speed_kmh": config.speed * 3.6,
        "duration_s": config.duration,
        "dt_out_s": config.dt_out,
        "solver": solver_json(config),
        "static": {
            "z_hull": eq.z_hull,
            "pitch": eq.pitch,
            "susp_defl": eq.susp_defl,
            "tire_force": eq.tire_force,
        },
        "samples": s.samples,
        "statistics_rate_hz": trackride::STATISTICS_RATE_HZ,
        "statistics_samples": s.statistics_samples,
        "z_hull": s.z_hull,
        "pitch": s.pitch,
        "acc_seat": s.acc_seat,
        "mean_lift_off_fraction": s.mean_lift_off_fraction,
        "comfort": s.comfort,
        "wheels": s.wheels,
        "solver_stats": s.solver,
        "warnings": s.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}

/// A run's columns (one `Vec` each, in `Simulation::column_names` order) and summary.
type RunOutput = (Vec<String>, Vec<Vec<f64>>, Value);

/// Runs `vehicle` over `road` and keeps every output sample. Runs without the GIL.
fn run(vehicle: Vehicle, road: PyRoad, config: RunConfig) -> trackride::Result<RunOutput> {
    let profile = road.profile(config.road_length())?;
    let sim = Simulation::new(&vehicle, &profile, config)?;
    let names = sim.column_names();
    let rows = (config.duration / config.dt_out + 1e-9).floor() as usize + 1;
    let mut columns: Vec<Vec<f64>> = (0..names.len()).map(|_| Vec::with_capacity(rows)).collect();
    let mut row = Vec::with_capacity(names.len());
    let summary = sim.run(|s| {
        s.values_into(&mut row);
        for (c, v) in columns.iter_mut().zip(&row) {
            c.push(*v);
        }
    })?;
    let json = summary_json(&vehicle, &road.spec, &config, &sim, &summary);
    Ok((names, columns, json))
}

/// One run; see `trackride.simulate` for the documentation. Returns the column names,
/// one float64 array per column and the summary dict.
#[pyfunction]
#[pyo3(signature = (vehicle, road, speed, duration, dt_out, solver_name, rtol, atol, dt))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn simulate<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    road: PyRef<'py, PyRoad>,
    speed: f64,
    duration: f64,
    dt_out: f64,
    solver_name: &str,
    rtol: f64,
    atol: f64,
    dt: f64,
) -> PyResult<(Vec<String>, Vec<Bound<'py, PyArray1<f64>>>, Bound<'py, PyAny>)> {
    // (column names, one array per column, the summary dict)
    let config = config(speed, duration, dt_out, solver(solver_name, rtol, atol, dt)?)?;
    let (vehicle, road) = (vehicle.inner.clone(), road.clone());
    let (names, columns, summary) = py.detach(move || run(vehicle, road, config)).map_err(to_py_err)?;
    let arrays = columns.into_iter().map(|c| PyArray1::from_vec(py, c)).collect();
    Ok((names, arrays, to_python(py, &summary)?))
}
