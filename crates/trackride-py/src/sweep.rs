//! `SweepPlan`: the library's sweep planner, picklable, so that a front end (the local
//! sweep, the Dask one) builds it once per process and runs any subset of its cases in
//! parallel with rayon and the GIL released, each case giving its `results.csv` row.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rayon::prelude::*;
use trackride::simulation::SolverRecord;
use trackride::study::{SweepAxis, SweepPlan, SweepRoad};
use trackride::RunConfig;

use crate::road::PyRoad;
use crate::vehicle::PyVehicle;
use crate::{run, to_py_err, to_python, value_error};

/// A rayon pool of `threads` threads, made once per size: a Dask worker runs many chunks,
/// and starting threads for each would add to every chunk's overhead.
fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
    );
    pools.insert(threads, p.clone());
    Ok(p)
}

/// A checked sweep: every combination of speeds [m/s], roads and the values of each
/// swept key, in the CLI's order (roads outermost, then the keys' values with the first
/// key slowest, speeds innermost). Every variant's vehicle and every road profile (long
/// enough for the fastest case) is built once, when the plan is made.
#[pyclass(name = "SweepPlan", module = "trackride")]
pub struct PySweepPlan {
    plan: SweepPlan,
    /// The constructor's arguments, for pickling (a worker rebuilds the same plan).
    args: Py<PyTuple>,
}

#[pymethods]
impl PySweepPlan {
    /// Plans the sweep. `axes` is `[(key, [TOML value text, ...]), ...]`; duration and
    /// dt_out in s; `solver` named as on the CLI (`auto` by default), with the adaptive
    /// methods' tolerances rtol [-] and atol [m, rad, m/s, rad/s] and rk4's step dt \[s\].
    /// Raises ValueError for any bad input (a refused variant names its overrides).
    #[new]
    #[pyo3(signature = (vehicle, speeds, roads, axes, duration, dt_out, rtol, atol, solver = "auto", dt = 0.0005))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        vehicle: PyRef<'_, PyVehicle>,
        speeds: Vec<f64>,
        roads: Vec<PyRef<'_, PyRoad>>,
        axes: Vec<(String, Vec<String>)>,
        duration: f64,
        dt_out: f64,
        rtol: f64,
        atol: f64,
        solver: &str,
        dt: f64,
    ) -> PyResult<PySweepPlan> {
        let settings = run::solver(solver, rtol, atol, dt)?;
        let args = (
            (*vehicle).clone(),
            speeds.clone(),
            roads.iter().map(|r| (**r).clone()).collect::<Vec<_>>(),
            axes.clone(),
            duration,
            dt_out,
            rtol,
            atol,
            solver,
            dt,
        )
            .into_pyobject(py)?
            .unbind();
        let base = RunConfig {
            speed: speeds.first().copied().unwrap_or(1.0),
            duration,
            dt_out,
            solver: settings,
        };
        let roads: Vec<PyRoad> = roads.iter().map(|r| (**r).clone()).collect();
        let vehicle = vehicle.inner.clone();
        let plan = py.detach(move || {
            let longest = speeds
                .iter()
                .map(|&speed| RunConfig { speed, ..base }.road_length())
                .fold(0.0, f64::max);
            let roads = roads
                .iter()
                .map(|r| {
                    r.pair(longest).map(|tracks| SweepRoad {
                        spec: r.spec.clone(),
                        tracks,
                    })
                })
                .collect::<trackride::Result<Vec<_>>>()?;
            let axes = axes
                .iter()
                .map(|(key, values)| SweepAxis::new(key, values))
                .collect::<trackride::Result<Vec<_>>>()?;
            SweepPlan::new(&vehicle, &[], axes, &speeds, roads, base)
        });
        Ok(PySweepPlan {
            plan: plan.map_err(to_py_err)?,
            args,
        })
    }

    /// The case ids, in case order (e.g. `v=20km/h|road=flat|shock_absorber.ratio=0.8`).
    #[getter]
    fn ids(&self) -> Vec<String> {
        self.plan.cases().iter().map(|c| c.id.clone()).collect()
    }

    /// Each case's speed [m/s], in case order.
    #[getter]
    fn speeds(&self) -> Vec<f64> {
        self.plan.cases().iter().map(|c| c.speed).collect()
    }

    /// The integrator of every case, as the CLI's summary.json records it: `method` (the
    /// one that runs; `auto` for auto, whose pair each case's road chooses), `requested`
    /// (the one asked for) and `rtol`/`atol`, or rk4's `dt`.
    #[getter]
    fn solver<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &SolverRecord::asked(self.plan.base().solver.method))
    }

    /// The method name a resume compares, as the CLI's `sweep_inputs.json` records it:
    /// auto by the rule for rough roads (`Method::resolved`), so that records written
    /// before the method was recorded (Dormand–Prince 5(4)) resume under the default.
    #[getter]
    fn _resume_solver(&self) -> &'static str {
        self.plan.base().solver.method.resolved().name()
    }

    /// The header of results.csv (the CLI's).
    #[getter]
    fn header(&self) -> Vec<String> {
        self.plan.header()
    }

    fn __len__(&self) -> usize {
        self.plan.cases().len()
    }

    /// Runs the cases `cases` (indices in case order; all when None) on `threads`
    /// threads (all cores when None) with the GIL released; their results.csv rows as
    /// text, in the order of `cases`. A case that fails has its message in `status`.
    #[pyo3(signature = (cases = None, threads = None))]
    fn run(
        &self,
        py: Python<'_>,
        cases: Option<Vec<usize>>,
        threads: Option<usize>,
    ) -> PyResult<Vec<Vec<String>>> {
        let n = self.plan.cases().len();
        let todo: Vec<usize> = cases.unwrap_or_else(|| (0..n).collect());
        if let Some(&bad) = todo.iter().find(|&&i| i >= n) {
            return Err(value_error(format!(
                "cases: index {bad} is beyond the sweep's {n} cases"
            )));
        }
        let pool = match threads {
            Some(0) => return Err(value_error("threads = 0: at least 1 (None for every core)")),
            Some(t) => Some(pool(t)?),
            None => None,
        };
        let plan = &self.plan;
        let run = || -> Vec<Vec<String>> {
            todo.par_iter()
                .map(|&i| plan.row(i, &plan.run_case(i).map_err(|e| e.to_string())))
                .collect()
        };
        Ok(py.detach(|| match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        }))
    }

    /// Pickled as its arguments: unpickling plans the same sweep again.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let args = slf.borrow().args.clone_ref(py).into_bound(py);
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "SweepPlan({} cases: {} roads × {} variants × {} speeds)",
            self.plan.cases().len(),
            self.plan.roads().len(),
            self.plan.vehicles().len(),
            self.plan.speeds().len()
        )
    }
}
