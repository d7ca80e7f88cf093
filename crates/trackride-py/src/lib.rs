//! `trackride._trackride`: the Python extension module of the trackride library.
//!
//! A thin layer: each function checks and converts its arguments, releases the GIL
//! around the library call, and turns the result into numpy arrays, lists and dicts.
//! The pure-Python package `trackride` (python/trackride) wraps these functions in
//! tables with `.to_pandas()` and documents them for `help()`.
//!
//! Sign conventions are the library's: positions up positive, pitch nose-up positive,
//! suspension deflection compression positive, damper velocity and force rebound
//! positive. Every quantity is in SI units (speeds in m/s).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod analysis;
mod road;
mod run;
mod shock;
mod sweep;
mod vehicle;

pyo3::create_exception!(
    trackride,
    SimulationError,
    PyRuntimeError,
    "A run that failed: the solver could not meet its tolerance, the state diverged or \
     the static equilibrium was not found. The message says when and which state."
);

/// A library error as a Python exception: bad input (a key, value, road or file) is a
/// `ValueError`, a run that failed is a `SimulationError`, each with the library's message.
pub(crate) fn to_py_err(e: trackride::Error) -> PyErr {
    if e.is_input_error() {
        PyValueError::new_err(e.to_string())
    } else {
        SimulationError::new_err(e.to_string())
    }
}

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Named float64 columns as the extension returns them: the names and one array each.
pub(crate) type Columns<'py> = (Vec<String>, Vec<Bound<'py, numpy::PyArray1<f64>>>);

/// One rig record from Python: name, t [s], displacement [m], force [N].
pub(crate) type PyRecord<'py> = (
    String,
    numpy::PyReadonlyArray1<'py, f64>,
    numpy::PyReadonlyArray1<'py, f64>,
    numpy::PyReadonlyArray1<'py, f64>,
);

/// A serialisable value as the Python object `json.loads` gives for its JSON text:
/// numbers keep their bits (shortest round-trip text both ways), NaN becomes None as
/// in the CLI's summary.json.
pub(crate) fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Checks that every value is finite, naming the argument and the first bad index.
pub(crate) fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(value_error(format!(
            "{name}[{i}] = {}: every value must be finite (no NaN or infinity)",
            values[i]
        ))),
        None => Ok(()),
    }
}

/// Ride dynamics of tracked vehicles (Rust extension of the `trackride` package).
#[pymodule]
fn _trackride(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("BMP1_TOML", trackride::vehicle::BMP1_TOML)?;
    m.add("BMP1_SEED_TOML", trackride::vehicle::BMP1_SEED_TOML)?;
    m.add("STATISTICS_RATE_HZ", trackride::simulation::STATISTICS_RATE_HZ)?;
    m.add(
        "ABSORBED_POWER_LIMIT_W",
        trackride::comfort::ABSORBED_POWER_LIMIT_W,
    )?;
    m.add_class::<vehicle::PyVehicle>()?;
    m.add_class::<road::PyRoad>()?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::_time_run, m)?)?;
    m.add_function(wrap_pyfunction!(run::_integrate_timed, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::suspension, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::modes, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::frf, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::comfort, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::damper_bench, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::damper_fit, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::ride_limit, m)?)?;
    m.add_function(wrap_pyfunction!(shock::shock_limit, m)?)?;
    m.add("SHOCK_LIMIT_G", trackride::comfort::SHOCK_LIMIT_G)?;
    m.add_class::<sweep::PySweepPlan>()?;
    Ok(())
}
