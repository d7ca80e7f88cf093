//! Linear analysis, comfort, the damper rig and identification, and the ride limit:
//! each the library call the CLI's command makes, without the CLI's files and plots.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use serde_json::json;
use trackride::analysis::{EquivalentFrequencyResponse, LinearModel, TrackInput};
use trackride::comfort::{comfort_metrics, Weighting};
use trackride::rig::{
    analyse_record as analyse, fit_damper as fit, to_shock_absorber_toml, DamperFitReport, GasForceOption,
    MeasuredRecord,
};
use trackride::rig::{run_test, GasForce, RigTest};
use trackride::study::{RideLimit, RideLimitRoad, RideLimitRow};
use trackride::vehicle::DamperModel;
use trackride::vehicle::Spring;
use trackride::Vehicle;

use crate::road::PyRoad;
use crate::run::solver;
use crate::vehicle::PyVehicle;
use crate::{check_finite, to_py_err, to_python, value_error, Columns, PyRecord};

/// Modes of the linearised vehicle (dampers at zero velocity): a dict as the CLI's
/// `modes --json`; the whole vehicle's modes carry roll shapes and `roll_energy_share`.
#[pyfunction]
pub fn modes<'py>(py: Python<'py>, vehicle: PyRef<'py, PyVehicle>) -> PyResult<Bound<'py, PyAny>> {
    let v = vehicle.inner.clone();
    let analysis = py
        .detach(move || LinearModel::for_vehicle(&v).and_then(|l| l.modes()))
        .map_err(to_py_err)?;
    to_python(py, &analysis)
}

/// Frequencies `f_min·(f_max/f_min)^(k/(points−1))` [Hz], as the CLI's `frf`.
fn log_frequencies(f_min: f64, f_max: f64, points: usize) -> PyResult<Vec<f64>> {
    if !(f_min.is_finite() && f_min > 0.0 && f_max.is_finite() && f_max > f_min) {
        return Err(value_error(format!(
            "f_min = {f_min}, f_max = {f_max}: need 0 < f_min < f_max (Hz)"
        )));
    }
    if !(2..=100_000).contains(&points) {
        return Err(value_error(format!("points = {points}: from 2 to 100000")));
    }
    let ratio = (f_max / f_min).ln();
    Ok((0..points)
        .map(|k| f_min * (ratio * k as f64 / (points - 1) as f64).exp())
        .collect())
}

/// The columns of the CLI's `frf.csv`, then the real and imaginary parts of the complex
/// responses (`*_re`, `*_im`; the whole vehicle's also `roll` and
/// `seat_lateral_acceleration`).
type FrfColumns = (Vec<String>, Vec<Vec<f64>>);

fn frf_columns(
    vehicle: &Vehicle,
    speed: f64,
    freqs: Vec<f64>,
    amplitude: f64,
    input: TrackInput,
) -> trackride::Result<FrfColumns> {
    let eq = EquivalentFrequencyResponse::of_vehicle_on_tracks(vehicle, speed, &freqs, amplitude, input)?;
    let (mut names, mut cols): (Vec<String>, Vec<Vec<f64>>) = eq.columns().into_iter().unzip();
    let r = &eq.response;
    let mut responses = vec![
        ("bounce", &r.bounce),
        ("pitch", &r.pitch),
        ("seat_acceleration", &r.seat_acceleration),
    ];
    if let (Some(roll), Some(lateral)) = (&r.roll, &r.seat_lateral_acceleration) {
        responses.push(("roll", roll));
        responses.push(("seat_lateral_acceleration", lateral));
    }
    for (name, v) in responses {
        names.push(format!("{name}_re"));
        cols.push(v.iter().map(|c| c.re).collect());
        names.push(format!("{name}_im"));
        cols.push(v.iter().map(|c| c.im).collect());
    }
    Ok((names, cols))
}

/// Frequency response to a sinusoidal road (see `trackride.frf`): column names and
/// float64 arrays. `input` is the road under the two tracks, `in-phase` or `antiphase`.
#[pyfunction]
#[pyo3(signature = (vehicle, speed, frequencies, f_min, f_max, points, amplitude, input))]
#[allow(clippy::too_many_arguments)]
pub fn frf<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    speed: f64,
    frequencies: Option<PyReadonlyArray1<'py, f64>>,
    f_min: f64,
    f_max: f64,
    points: usize,
    amplitude: f64,
    input: &str,
) -> PyResult<Columns<'py>> {
    let input: TrackInput = input.parse().map_err(to_py_err)?;
    let freqs = match frequencies {
        Some(f) => {
            let f = f.as_array().to_vec();
            check_finite("frequencies", &f)?;
            if f.is_empty() || f.iter().any(|&x| x <= 0.0) {
                return Err(value_error("frequencies: at least one, each > 0 Hz"));
            }
            f
        }
        None => log_frequencies(f_min, f_max, points)?,
    };
    if !(speed.is_finite() && speed > 0.0) {
        return Err(value_error(format!("speed = {speed} m/s: a speed > 0")));
    }
    if !(amplitude.is_finite() && amplitude >= 0.0) {
        return Err(value_error(format!(
            "amplitude = {amplitude} m: a road amplitude >= 0 (0 linearises the dampers at zero velocity)"
        )));
    }
    let v = vehicle.inner.clone();
    let (names, cols) = py
        .detach(move || frf_columns(&v, speed, freqs, amplitude, input))
        .map_err(to_py_err)?;
    Ok((
        names,
        cols.into_iter().map(|c| PyArray1::from_vec(py, c)).collect(),
    ))
}

/// ISO 2631-1 / NRMM figures of an acceleration record (see `trackride.comfort`).
#[pyfunction]
#[pyo3(signature = (acc, dt, weighting))]
pub fn comfort<'py>(
    py: Python<'py>,
    acc: PyReadonlyArray1<'py, f64>,
    dt: f64,
    weighting: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let w = match weighting {
        "Wk" | "wk" => Weighting::Wk,
        "Wd" | "wd" => Weighting::Wd,
        "We" | "we" => Weighting::We,
        other => {
            return Err(value_error(format!(
                "weighting = {other:?}: one of \"Wk\", \"Wd\", \"We\""
            )))
        }
    };
    let a = acc.as_array().to_vec();
    check_finite("acc", &a)?;
    let m = py.detach(move || comfort_metrics(&a, dt, w)).map_err(to_py_err)?;
    let mut out = json!({
        "weighting": w.name(), "samples": acc.len()?, "dt_s": dt,
        "a_w": m.a_w, "crest_factor": m.crest_factor, "mtvv": m.mtvv, "vdv": m.vdv,
    });
    // As the CLI: the label and absorbed power are for translational seat vibration.
    if w != Weighting::We {
        out["absorbed_power"] = json!(m.absorbed_power);
        out["comfort"] = json!(m.comfort);
    }
    to_python(py, &out)
}

/// The virtual damper rig (see `trackride.damper_bench`): per test a dict with its
/// frequency, amplitude, peaks, loop energy and the record as arrays.
#[pyfunction]
#[pyo3(signature = (vehicle, frequencies, amplitudes, cycles, samples_per_cycle, gas_preload, gas_rate))]
#[allow(clippy::too_many_arguments)]
pub fn damper_bench<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    frequencies: Vec<f64>,
    amplitudes: Vec<f64>,
    cycles: usize,
    samples_per_cycle: usize,
    gas_preload: f64,
    gas_rate: f64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    check_finite("frequencies", &frequencies)?;
    check_finite("amplitudes", &amplitudes)?;
    if cycles == 0 || cycles > 100 {
        return Err(value_error(format!("cycles = {cycles}: from 1 to 100")));
    }
    if !(16..=100_000).contains(&samples_per_cycle) {
        return Err(value_error(format!(
            "samples_per_cycle = {samples_per_cycle}: from 16 to 100000"
        )));
    }
    let absorber = vehicle.inner.shock_absorber().absorber().clone();
    let gas = GasForce {
        preload: gas_preload,
        rate: gas_rate,
    };
    let tests: Vec<RigTest> = frequencies
        .iter()
        .flat_map(|&frequency| {
            amplitudes.iter().map(move |&amplitude| RigTest {
                frequency,
                amplitude,
                cycles,
                samples_per_cycle,
            })
        })
        .collect();
    let records = py
        .detach(move || {
            tests
                .par_iter()
                .map(|t| run_test(&absorber, t, gas))
                .collect::<trackride::Result<Vec<_>>>()
        })
        .map_err(to_py_err)?;
    records
        .into_iter()
        .map(|r| {
            let d = PyDict::new(py);
            let p = r.peaks();
            d.set_item("frequency", r.frequency)?;
            d.set_item("amplitude", r.amplitude)?;
            d.set_item("peak_velocity_rebound", p.peak_velocity_rebound)?;
            d.set_item("peak_force_rebound", p.peak_force_rebound)?;
            d.set_item("peak_velocity_compression", p.peak_velocity_compression)?;
            d.set_item("peak_force_compression", p.peak_force_compression)?;
            d.set_item("loop_energy", r.loop_energy())?;
            d.set_item("t", PyArray1::from_vec(py, r.t))?;
            d.set_item("displacement", PyArray1::from_vec(py, r.displacement))?;
            d.set_item("velocity", PyArray1::from_vec(py, r.velocity))?;
            d.set_item("force", PyArray1::from_vec(py, r.force))?;
            Ok(d)
        })
        .collect()
}

/// Records within this fraction of a frequency are tests at that frequency (as the
/// library and the CLI group them).
const SAME_FREQUENCY: f64 = 0.02;
/// The seed's trend-line frequency [Hz].
const DEFAULT_TREND_FREQUENCY: f64 = 3.0;

/// Damper identification from rig records (see `trackride.damper_fit`).
#[pyfunction]
#[pyo3(signature = (records, gas_force, frequency))]
pub fn damper_fit<'py>(
    py: Python<'py>,
    records: Vec<PyRecord<'py>>,
    gas_force: Option<f64>,
    frequency: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    if records.is_empty() {
        return Err(value_error("damper_fit: give at least one record"));
    }
    let mut measured = Vec::with_capacity(records.len());
    for (name, t, x, f) in &records {
        let (t, x, f) = (
            t.as_array().to_vec(),
            x.as_array().to_vec(),
            f.as_array().to_vec(),
        );
        for (what, v) in [("t", &t), ("displacement", &x), ("force", &f)] {
            check_finite(&format!("{name}: {what}"), v)?;
        }
        if t.len() != x.len() || t.len() != f.len() {
            return Err(value_error(format!(
                "{name}: t, displacement and force have {}, {} and {} samples: give one of each per sample",
                t.len(),
                x.len(),
                f.len()
            )));
        }
        measured.push(MeasuredRecord {
            name: name.clone(),
            t,
            displacement: x,
            force: f,
        });
    }
    let gas = match gas_force {
        None => GasForceOption::Auto,
        Some(v) if v.is_finite() => GasForceOption::Known(v),
        Some(v) => {
            return Err(value_error(format!(
                "gas_force = {v}: None (auto) or a finite force in N"
            )))
        }
    };
    let out = py.detach(move || -> PyResult<serde_json::Value> {
        let analyses = measured
            .iter()
            .map(|r| analyse(r, gas).map_err(|e| value_error(format!("{}: {e}", r.name))))
            .collect::<PyResult<Vec<_>>>()?;
        let tested = |f: f64| {
            analyses
                .iter()
                .any(|a| (a.frequency - f).abs() <= SAME_FREQUENCY * f)
        };
        // As the CLI: a given frequency must be a tested one; the default is 3 Hz, or the
        // nearest tested frequency when no record is at 3 Hz.
        let trend = match frequency {
            Some(f) if f.is_finite() && f > 0.0 && tested(f) => f,
            Some(f) => {
                return Err(value_error(format!(
                    "frequency = {f} Hz: no record was tested there: give one of the records' frequencies"
                )))
            }
            None if tested(DEFAULT_TREND_FREQUENCY) => DEFAULT_TREND_FREQUENCY,
            None => analyses
                .iter()
                .map(|a| a.frequency)
                .min_by(|x, y| {
                    (x - DEFAULT_TREND_FREQUENCY)
                        .abs()
                        .total_cmp(&(y - DEFAULT_TREND_FREQUENCY).abs())
                })
                .unwrap_or(DEFAULT_TREND_FREQUENCY),
        };
        let fitted = fit(&analyses, trend).map_err(to_py_err)?;
        // Sections for the built-in BMP-1's stations and ratio, as the CLI's default.
        let bmp1 = trackride::Vehicle::bmp1();
        let dampers = bmp1.shock_absorber();
        let mut toml = serde_json::Map::new();
        for (m, kind) in [
            ("table", DamperModel::Table),
            ("bilinear", DamperModel::Bilinear),
            ("series", DamperModel::Series),
            ("linear", DamperModel::Linear),
        ] {
            toml.insert(
                m.into(),
                to_shock_absorber_toml(&fitted, kind, dampers.wheels(), dampers.ratio()).into(),
            );
        }
        let mut report = serde_json::to_value(DamperFitReport::new(&fitted, &analyses))
            .map_err(|e| value_error(e.to_string()))?;
        report["toml"] = serde_json::Value::Object(toml);
        Ok(report)
    })?;
    to_python(py, &out)
}

/// Ride-limited speed per road (see `trackride.ride_limit`), the library's search as the
/// CLI's `ride-limit` runs it: one dict per road, the library's `RideLimitRow` (the rows of
/// the CLI's `ride_limit.json` but their timing and warnings).
#[pyfunction]
#[pyo3(signature = (vehicle, roads, power, seeds, distance, min_speed, max_speed, rtol, atol, interior_speeds, solver_name = "auto", dt = 0.0005))]
#[allow(clippy::too_many_arguments)]
pub fn ride_limit<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    roads: Vec<PyRef<'py, PyRoad>>,
    power: f64,
    seeds: u64,
    distance: f64,
    min_speed: f64,
    max_speed: f64,
    rtol: f64,
    atol: f64,
    interior_speeds: usize,
    solver_name: &str,
    dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    trackride::study::check_interior_speeds(interior_speeds).map_err(|e| value_error(e.to_string()))?;
    if !(1..=1000).contains(&seeds) {
        return Err(value_error(format!("seeds = {seeds}: from 1 to 1000")));
    }
    if !(distance.is_finite() && distance > 0.0) {
        return Err(value_error(format!("distance = {distance} m: a distance > 0")));
    }
    if min_speed >= max_speed {
        return Err(value_error(format!(
            "min_speed = {min_speed} m/s: must be below max_speed = {max_speed} m/s"
        )));
    }
    let search = RideLimit::new(
        power,
        min_speed,
        max_speed,
        distance,
        solver(solver_name, rtol, atol, dt)?,
        interior_speeds,
    )
    .map_err(|e| value_error(e.to_string()))?;
    for (name, v) in [("min_speed", min_speed), ("max_speed", max_speed)] {
        search
            .config(v)
            .validate()
            .map_err(|e| value_error(format!("{name} with distance = {distance} m: {e}")))?;
    }
    let mut jobs = Vec::new();
    for road in &roads {
        let job = match road.pair_if_read().map_err(to_py_err)? {
            Some(tracks) => RideLimitRoad::from_tracks(road.spec.clone(), tracks, distance),
            None => RideLimitRoad::new(&road.spec, seeds, distance)
                .map_err(|e| value_error(format!("road {}: {e}", road.spec)))?,
        };
        // A half model rides no road whose tracks differ: refused before any run.
        job.check_vehicle(&vehicle.inner)
            .map_err(|e| value_error(e.to_string()))?;
        jobs.push(job);
    }
    let v = vehicle.inner.clone();
    let results = py.detach(move || {
        jobs.par_iter()
            .map(|road| {
                // Realisations in parallel, as the CLI runs them.
                let mean_power = |speed: f64| {
                    search.mean_power_with(&v, road, speed, |profiles, power| {
                        profiles.par_iter().map(power).collect()
                    })
                };
                search
                    .search(mean_power)
                    .map(|limit| RideLimitRow::new(road, &limit))
                    .map_err(|e| (road.label.clone(), e))
            })
            .collect::<Result<Vec<_>, _>>()
    });
    match results {
        Ok(rows) => to_python(py, &rows),
        Err((road, e)) => Err(match e.is_input_error() {
            true => value_error(format!("road {road}: {e}")),
            false => crate::SimulationError::new_err(format!("road {road}: {e}")),
        }),
    }
}

/// The torsion-bar characteristic (see `trackride.suspension`): columns deflection [m,
/// compression +], force [N] and stiffness [N/m] at the wheel, and the bar's figures.
#[pyfunction]
#[pyo3(signature = (vehicle, deflection = None))]
pub fn suspension<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    deflection: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<(Columns<'py>, Bound<'py, PyAny>)> {
    let Spring::TorsionBar(bar) = vehicle.inner.spring() else {
        return Err(value_error(
            "torsion_bar.characteristic = \"linear\": the characteristic shown is the geometric torsion bar's",
        ));
    };
    let defl: Vec<f64> = match deflection {
        Some(d) => {
            let d = d.as_array().to_vec();
            check_finite("deflection", &d)?;
            d
        }
        // The CLI's grid: 5 % beyond both ends of the travel, onto the stops.
        None => {
            let (lo, hi) = (-0.05 * bar.full_travel, 1.05 * bar.full_travel);
            (0..=400).map(|k| lo + (hi - lo) * k as f64 / 400.0).collect()
        }
    };
    let force: Vec<f64> = defl.iter().map(|&d| bar.force(d)).collect();
    let stiffness: Vec<f64> = defl.iter().map(|&d| bar.stiffness(d)).collect();
    let figures = serde_json::to_value(bar.figures()).map_err(|e| value_error(e.to_string()))?;
    let names = ["deflection", "force", "stiffness"].map(String::from).to_vec();
    let arrays = [defl, force, stiffness]
        .into_iter()
        .map(|c| PyArray1::from_vec(py, c))
        .collect();
    Ok(((names, arrays), to_python(py, &figures)?))
}
