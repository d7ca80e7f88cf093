//! Arguments that several subcommands share (`--vehicle`/`--set`, `--out`/`--json`,
//! `--threads`, `--solver`/`--rtol`/`--atol`/`--dt`).

use std::path::PathBuf;

use clap::Args;
use trackride::simulation::SolverRecord;
use trackride::solver::{Method, SolverSettings};

use crate::common::input_error;
use crate::units::{parse_duration, parse_positive};

/// The vehicle to use: `bmp1` (built in) or a TOML file, plus overrides.
#[derive(Args, Debug, Clone)]
pub struct VehicleArgs {
    /// `bmp1` (built in, complete), `bmp1-seed` (the seed paper's model), `bmp1-full` (the whole vehicle on two tracks) or the path of a vehicle TOML file.
    #[arg(long, default_value = "bmp1")]
    pub vehicle: String,
    /// Override a vehicle-file key, e.g. `--set shock_absorber.ratio=0.8` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

/// Output directory option shared by the subcommands.
#[derive(Args, Debug, Clone)]
pub struct OutArgs {
    /// Output directory (created; results appear only when the command succeeded, and
    /// replace the folder of an earlier run whole). Default: `trackride-out` for simulate,
    /// `trackride-out/<command>` for the others, so that one command's summary.json never
    /// replaces another's. A symlink, a file or a non-empty folder that trackride did not
    /// make is refused.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON to stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
}

impl OutArgs {
    /// The directory given, or `trackride-out/<sub>` (`trackride-out` for an empty `sub`).
    pub fn dir(&self, sub: &str) -> PathBuf {
        let base = PathBuf::from("trackride-out");
        self.out
            .clone()
            .unwrap_or_else(|| if sub.is_empty() { base } else { base.join(sub) })
    }
}

/// The worker threads of a command that runs its cases in parallel.
#[derive(Args, Debug, Clone)]
pub struct ThreadsArgs {
    /// Worker threads running the cases, ≥ 1 (default: every core, or RAYON_NUM_THREADS).
    /// The figures do not depend on it.
    #[arg(long, value_name = "N", value_parser = parse_threads)]
    pub threads: Option<usize>,
}

impl ThreadsArgs {
    /// Sizes the process's worker pool before the first case runs (a command runs once
    /// per process, so the global pool is this command's).
    pub fn apply(&self) -> anyhow::Result<()> {
        if let Some(n) = self.threads {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .map_err(|e| anyhow::anyhow!("--threads {n}: cannot start the worker threads: {e}"))?;
        }
        Ok(())
    }
}

/// A thread count ≥ 1 (0 would leave rayon to choose, which `--threads` does not mean).
fn parse_threads(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!(
            "`{text}`: expected a whole number of threads ≥ 1, e.g. 2"
        )),
    }
}

/// The integrator of every run a command makes, read by the library's
/// [`SolverSettings::named`] so that every front end knows the same names.
#[derive(Args, Debug, Clone)]
pub struct SolverArgs {
    /// Integrator: `auto` (the adaptive pair with the fewest right-hand-side evaluations
    /// for --rtol and the road: Tsitouras 5(4) at rtol ≥ 1e-5 (on the radial tyre's
    /// spline ground of a smooth road ≥ 1e-8); below, Dormand–Prince 5(4) on grid and
    /// file roads and DOP853 on smooth ones, left for Dormand–Prince if it rejects too
    /// many steps; see bench/work_precision.md), an adaptive method by name (dopri5, tsit5,
    /// dop853, vern6: error control with --rtol and --atol) or rk4 (fixed step --dt). A name
    /// it does not know is refused with the list of those it does.
    #[arg(long, default_value = "auto", value_name = "METHOD")]
    pub solver: String,
    /// Relative tolerance of the adaptive methods [-].
    #[arg(long, default_value = "1e-6", value_parser = parse_positive, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods [m, rad, m/s, rad/s].
    #[arg(long, default_value = "1e-8", value_parser = parse_positive, allow_hyphen_values = true)]
    pub atol: f64,
    /// Fixed step of rk4 [s].
    #[arg(long, default_value = "0.0005", value_parser = parse_duration, allow_hyphen_values = true)]
    pub dt: f64,
}

impl SolverArgs {
    /// The settings named by `--solver` with `--rtol`/`--atol`/`--dt`, checked by the
    /// library; a refusal is an input error (exit 2) naming the flag.
    pub fn settings(&self) -> anyhow::Result<SolverSettings> {
        let settings = SolverSettings::named(&self.solver, self.rtol, self.atol, self.dt)
            .and_then(|s| s.validate().map(|()| s))
            .map_err(|e| input_error(format!("command line: {e}")))?;
        Ok(settings)
    }

    /// The record of the integrator for a command's JSON: the method that ran (`ran`, as
    /// [`trackride::Simulation::method`] gives it for the command's runs), the one asked
    /// for and its tolerances or step, as `summary.json` writes it. Without `ran` (runs
    /// over roads of different smoothness), `auto` is recorded as `auto`: each run's pair
    /// follows its own road.
    pub fn record(settings: &SolverSettings, ran: Option<Method>) -> serde_json::Value {
        let record = match ran {
            Some(ran) => SolverRecord::new(settings.method, ran),
            None => SolverRecord::asked(settings.method),
        };
        serde_json::to_value(record).unwrap_or(serde_json::Value::Null)
    }
}
