//! The obstacle-limited speed (`trackride.shock_limit`): the library's search, its
//! crossings run in parallel as the CLI's `shock-limit` runs them.

use pyo3::prelude::*;
use rayon::prelude::*;
use trackride::road::Side;
use trackride::study::ShockLimit;

use crate::run::solver;
use crate::vehicle::PyVehicle;
use crate::{to_py_err, to_python, value_error};

/// Per obstacle height \[m\], the lowest speed at which the seat's peak upward
/// acceleration (30 Hz low-pass) over a half-round obstacle reaches `limit` \[g\]: one dict
/// per height, the library's `ShockCurve` (the rows of the CLI's `shock_limit.json`).
#[pyfunction]
#[pyo3(signature = (vehicle, heights, limit, max_speed, rtol, atol, side=None, solver_name="auto", dt=0.0005))]
#[allow(clippy::too_many_arguments)]
pub fn shock_limit<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    heights: Vec<f64>,
    limit: f64,
    max_speed: f64,
    rtol: f64,
    atol: f64,
    side: Option<&str>,
    solver_name: &str,
    dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let mut search = ShockLimit::new(limit, max_speed, solver(solver_name, rtol, atol, dt)?)
        .map_err(|e| value_error(e.to_string()))?;
    match side {
        None => {}
        Some("left") => search = search.on_side(Side::Left),
        Some("right") => search = search.on_side(Side::Right),
        Some(other) => {
            return Err(value_error(format!(
                "side = {other}: left, right or None (both tracks)"
            )))
        }
    }
    ShockLimit::check_heights(&heights).map_err(|e| value_error(e.to_string()))?;
    let v = vehicle.inner.clone();
    let curves =
        py.detach(move || search.curves_with(&v, &heights, |jobs, run| jobs.par_iter().map(run).collect()));
    to_python(py, &curves.map_err(to_py_err)?)
}
