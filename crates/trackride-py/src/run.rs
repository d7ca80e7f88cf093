//! `simulate`: one run, its samples as numpy columns and its summary as a dict.

use numpy::PyArray1;
use pyo3::prelude::*;
use trackride::simulation::RunReport;
use trackride::solver::SolverSettings;
use trackride::{RunConfig, Simulation, Vehicle};

use crate::road::PyRoad;
use crate::vehicle::PyVehicle;
use crate::{to_py_err, to_python};

/// The solver settings named as on the CLI (`auto`, `dopri5`, `tsit5`, `dop853`, `vern6`
/// with rtol/atol, `rk4` with dt), read by the library.
pub fn solver(name: &str, rtol: f64, atol: f64, dt: f64) -> PyResult<SolverSettings> {
    SolverSettings::named(name, rtol, atol, dt).map_err(to_py_err)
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

/// A run's columns (one `Vec` each, in `Simulation::column_names` order) and summary.
type RunOutput = (Vec<String>, Vec<Vec<f64>>, RunReport);

/// The simulation of `vehicle` over `road`, decided as the CLI's `simulate` decides:
/// a vehicle of both tracks (`Vehicle::is_whole`) runs on both tracks' profiles
/// (`Simulation::on_tracks`); a half vehicle on the road's single profile
/// (`Simulation::new`, as before), which the library refuses for a two-track road.
pub fn simulation(vehicle: &Vehicle, road: &PyRoad, config: RunConfig) -> trackride::Result<Simulation> {
    if vehicle.is_whole() {
        Simulation::on_tracks(vehicle, &road.pair(config.road_length())?, config)
    } else {
        Simulation::new(vehicle, &road.profile(config.road_length())?, config)
    }
}

/// Runs `vehicle` over `road` and keeps every output sample. Runs without the GIL.
fn run(vehicle: PyVehicle, road: PyRoad, config: RunConfig) -> trackride::Result<RunOutput> {
    let sim = simulation(&vehicle.inner, &road, config)?;
    let names = sim.column_names();
    let width = names.len();
    let rows = (config.duration / config.dt_out + 1e-9).floor() as usize + 1;
    // Samples are kept row by row, one contiguous write per sample, and split into
    // columns at the end: writing each sample across one vector per column (46 streams)
    // slowed the integration between the samples by a fifth.
    let mut data: Vec<f64> = Vec::with_capacity(rows * width);
    let mut row = Vec::with_capacity(width);
    let summary = sim.run(|s| {
        s.values_into(&mut row);
        data.extend_from_slice(&row);
    })?;
    let mut columns: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(rows)).collect();
    for sample in data.chunks_exact(width.max(1)) {
        for (c, v) in columns.iter_mut().zip(sample) {
            c.push(*v);
        }
    }
    let report = RunReport::new(
        &vehicle.inner,
        &vehicle.source,
        &vehicle.edits,
        &road.spec,
        &sim,
        &summary,
    );
    Ok((names, columns, report))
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
    let (vehicle, road) = ((*vehicle).clone(), road.clone());
    let (names, columns, summary) = py.detach(move || run(vehicle, road, config)).map_err(to_py_err)?;
    let arrays = columns.into_iter().map(|c| PyArray1::from_vec(py, c)).collect();
    Ok((names, arrays, to_python(py, &summary)?))
}

/// Wall times [s] of `repeats` runs made entirely in Rust, the calls `simulate` makes
/// (road, simulation, run) without keeping the samples: the reference that the
/// benchmark measures the cost of a Python `simulate` call against.
#[pyfunction]
#[pyo3(signature = (vehicle, road, speed, duration, dt_out, repeats))]
pub fn _time_run(
    py: Python<'_>,
    vehicle: PyRef<'_, PyVehicle>,
    road: PyRef<'_, PyRoad>,
    speed: f64,
    duration: f64,
    dt_out: f64,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let config = config(speed, duration, dt_out, SolverSettings::default())?;
    let (vehicle, road) = (vehicle.inner.clone(), road.clone());
    py.detach(move || {
        (0..repeats)
            .map(|_| {
                let started = std::time::Instant::now();
                let sim = simulation(&vehicle, &road, config)?;
                let summary = sim.run(|_| {})?;
                std::hint::black_box(summary);
                Ok(started.elapsed().as_secs_f64())
            })
            .collect::<trackride::Result<Vec<f64>>>()
    })
    .map_err(to_py_err)
}

/// What `_integrate_timed` returns: the wall times \[s\] of the repeats, then the output
/// times \[s\], the hull's height \[m, up +\] and pitch \[rad, nose-up +\] from the static
/// equilibrium, and the right-hand-side evaluations of one integration.
type TimedStates = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, u64);

/// The integration alone, timed `repeats` times: the simulation (the static equilibrium,
/// the breakpoints) is prepared once, untimed, and each repeat integrates the states onto
/// the output grid (`Simulation::integrate_states`), keeping every sample's state in
/// memory, without the statistics and comfort figures that `simulate` also computes:
/// what a work–precision benchmark against other ODE solvers times. Runs without the GIL.
#[pyfunction]
#[pyo3(signature = (vehicle, road, speed, duration, dt_out, solver_name, rtol, atol, repeats))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn _integrate_timed<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    road: PyRef<'py, PyRoad>,
    speed: f64,
    duration: f64,
    dt_out: f64,
    solver_name: &str,
    rtol: f64,
    atol: f64,
    repeats: usize,
) -> PyResult<(
    Vec<f64>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    u64,
)> {
    if repeats == 0 {
        return Err(crate::value_error(
            "repeats = 0: expected at least one integration",
        ));
    }
    let config = config(speed, duration, dt_out, solver(solver_name, rtol, atol, 0.0005)?)?;
    let (vehicle, road) = (vehicle.inner.clone(), road.clone());
    let (times, t, z_hull, pitch, rhs) = py
        .detach(move || -> trackride::Result<TimedStates> {
            let sim = simulation(&vehicle, &road, config)?;
            let rest = sim.rest_state();
            let dim = rest.len();
            let rows = (config.duration / config.dt_out + 1e-9).floor() as usize + 1;
            let mut times = Vec::with_capacity(repeats);
            let mut states: Vec<f64> = Vec::new();
            let mut stats = Default::default();
            for _ in 0..repeats {
                let started = std::time::Instant::now();
                // The samples are kept, as the other solvers return theirs.
                let mut kept: Vec<f64> = Vec::with_capacity(rows * (dim + 1));
                stats = sim.integrate_states(|t, y| {
                    kept.push(t);
                    kept.extend_from_slice(y);
                })?;
                times.push(started.elapsed().as_secs_f64());
                states = std::hint::black_box(kept);
            }
            let (mut t, mut z, mut p) = (Vec::new(), Vec::new(), Vec::new());
            for row in states.chunks_exact(dim + 1) {
                t.push(row[0]);
                z.push(row[1] - rest[0]);
                p.push(row[2] - rest[1]);
            }
            Ok((times, t, z, p, stats.rhs_evaluations))
        })
        .map_err(to_py_err)?;
    Ok((
        times,
        PyArray1::from_vec(py, t),
        PyArray1::from_vec(py, z_hull),
        PyArray1::from_vec(py, pitch),
        rhs,
    ))
}
