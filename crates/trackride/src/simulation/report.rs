//! The record of one run as a front end stores it (`summary.json` of the CLI, the
//! `summary` dict of the Python package): what was run, from which static state, and
//! its figures. One typed struct, so that every front end writes and reads the same
//! fields.

use serde::Serialize;

use crate::comfort::ShockMetrics;
use crate::road::RoadSpec;
use crate::simulation::{
    RideComfort, RollSummary, RunConfig, RunSummary, SignalStats, Simulation, WheelStats,
};
use crate::simulation::{SHOCK_RATE_HZ, STATISTICS_RATE_HZ};
use crate::solver::{Method, SolverStats};
use crate::vehicle::{Contact, Vehicle};

/// The integrator a run used, as recorded: the method that ran, and for an adaptive
/// one the method asked for (`auto`, or the method itself).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum SolverRecord {
    /// [`Method::Auto`] over runs whose roads may differ in smoothness (a sweep's, a
    /// ride-limit search's), each of which runs its own pair.
    Auto {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [m, rad, m/s, rad/s].
        atol: f64,
        /// The method asked for: `auto`.
        requested: &'static str,
    },
    /// Adaptive Dormand–Prince 5(4).
    Dopri5 {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [m, rad, m/s, rad/s].
        atol: f64,
        /// The method asked for: `auto` or `dopri5`.
        requested: &'static str,
    },
    /// Adaptive Tsitouras 5(4).
    Tsit5 {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [m, rad, m/s, rad/s].
        atol: f64,
        /// The method asked for: `tsit5`.
        requested: &'static str,
    },
    /// Adaptive Dormand–Prince 8(5,3), `dop853.f`.
    Dop853 {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [m, rad, m/s, rad/s].
        atol: f64,
        /// The method asked for: `auto` or `dop853`.
        requested: &'static str,
    },
    /// Adaptive Verner 6(5).
    Vern6 {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [m, rad, m/s, rad/s].
        atol: f64,
        /// The method asked for: `vern6`.
        requested: &'static str,
    },
    /// Classical Runge–Kutta with a fixed step.
    Rk4 {
        /// Step \[s\].
        dt: f64,
    },
}

impl SolverRecord {
    /// The record of runs asked for with `requested` whose pairs are not known as one:
    /// [`SolverRecord::Auto`] for [`Method::Auto`], else the method itself.
    pub fn asked(requested: Method) -> Self {
        match requested {
            Method::Auto { rtol, atol } => SolverRecord::Auto {
                rtol,
                atol,
                requested: "auto",
            },
            m => SolverRecord::new(m, m),
        }
    }

    /// The record of a run asked for with `requested` in which `ran` ran (the same but
    /// for [`Method::Auto`], which resolves to a pair).
    pub fn new(requested: Method, ran: Method) -> Self {
        let requested = requested.name();
        match ran {
            Method::Dopri5 { rtol, atol } | Method::Auto { rtol, atol } => SolverRecord::Dopri5 {
                rtol,
                atol,
                requested,
            },
            Method::Tsit5 { rtol, atol } => SolverRecord::Tsit5 {
                rtol,
                atol,
                requested,
            },
            Method::Dop853 { rtol, atol } => SolverRecord::Dop853 {
                rtol,
                atol,
                requested,
            },
            Method::Vern6 { rtol, atol } => SolverRecord::Vern6 {
                rtol,
                atol,
                requested,
            },
            Method::Rk4 { dt } => SolverRecord::Rk4 { dt },
        }
    }
}

/// The static equilibrium a run starts from, measured from the free state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticRecord {
    /// Hull CG height \[m\], up positive (negative: sinkage).
    pub z_hull: f64,
    /// Pitch \[rad\], nose-up positive.
    pub pitch: f64,
    /// Suspension deflection per station \[m\], compression positive, front first.
    pub susp_defl: Vec<f64>,
    /// Tyre load per station \[N\], front first.
    pub tire_force: Vec<f64>,
    /// Roll \[rad\], positive right side down: the whole vehicle only, whose `susp_defl`
    /// and `tire_force` hold the left side's stations, then the right side's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll: Option<f64>,
}

/// Wall-clock cost of a run, split so that the integrator's speed shows apart from the
/// front end's output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallTime {
    /// The simulation: integration, output interpolation and statistics \[s\] (the CLI
    /// takes its samples on a second thread, beside the integration).
    pub integration: f64,
    /// The front end's handling of the samples (formatting, writing, plots) \[s\]; in
    /// the CLI on the sampling thread, overlapping `integration`.
    pub output: f64,
}

/// One run's record: inputs, static state and figures. Displacements are measured from
/// the static equilibrium; units are SI unless a field's name says otherwise.
///
/// ```
/// use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};
/// use trackride::simulation::RunReport;
/// let vehicle = Vehicle::bmp1();
/// let config = RunConfig { duration: 1.0, ..RunConfig::default() };
/// let spec: RoadSpec = "sine:amplitude=0.02,wavelength=6".parse().unwrap();
/// let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
/// let sim = Simulation::new(&vehicle, &road, config).unwrap();
/// let summary = sim.run(|_| {}).unwrap();
/// let report = RunReport::new(&vehicle, "bmp1", &[], &spec, &sim, &summary);
/// assert_eq!(report.speed_kmh, 20.0);
/// assert!(report.z_hull.peak > 0.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// The vehicle's name.
    pub vehicle: String,
    /// Where the vehicle came from, as the user named it (a built-in name or a path).
    pub vehicle_source: String,
    /// Overrides applied to it, `section.key=value`.
    pub overrides: Vec<String>,
    /// The road's canonical spec.
    pub road: String,
    /// The random road's seed, if the road is random.
    pub seed: Option<u64>,
    /// How the road wheels meet the road.
    pub contact: Contact,
    /// Forward speed [m/s].
    pub speed_m_s: f64,
    /// Forward speed \[km/h\].
    pub speed_kmh: f64,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Output sample interval \[s\].
    pub dt_out_s: f64,
    /// The integrator.
    pub solver: SolverRecord,
    /// The static equilibrium.
    #[serde(rename = "static")]
    pub static_state: StaticRecord,
    /// Output samples taken.
    pub samples: u64,
    /// Rate of the samples the figures come from \[Hz\].
    pub statistics_rate_hz: f64,
    /// Samples the figures come from.
    pub statistics_samples: u64,
    /// Hull bounce from static \[m\].
    pub z_hull: SignalStats,
    /// Hull pitch from static \[rad\].
    pub pitch: SignalStats,
    /// Seat vertical acceleration [m/s²].
    pub acc_seat: SignalStats,
    /// Mean over the wheels of the fraction of time off the ground [-].
    pub mean_lift_off_fraction: f64,
    /// Ride comfort (absent for runs of fewer than 2 samples).
    pub comfort: Option<RideComfort>,
    /// Rate at which the shock figures sample the seat's acceleration \[Hz\].
    pub shock_rate_hz: f64,
    /// Shock of the seat's vertical acceleration: the NRMM 30 Hz peak in g and the
    /// ISO 2631-5 dose (absent for runs of fewer than 2 samples).
    pub shock: Option<ShockMetrics>,
    /// Per wheel, front first (the whole vehicle: the left side's, then the right side's).
    pub wheels: Vec<WheelStats>,
    /// The whole vehicle's figures beyond the half model's: roll, the seat's lateral
    /// acceleration, comfort with roll and the vibration total value, each side's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll: Option<RollSummary>,
    /// Integrator counters.
    pub solver_stats: SolverStats,
    /// Where the run left the model's validity, one sentence each.
    pub warnings: Vec<String>,
    /// Wall-clock cost, when the front end measured it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_time_s: Option<WallTime>,
    /// Simulated seconds per wall second of the integration, with `wall_time_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated_s_per_wall_s: Option<f64>,
}

impl RunReport {
    /// The record of `summary`, a run of `sim` with `vehicle` (named by the user as
    /// `source`, with `overrides` applied) over the road `spec`.
    pub fn new(
        vehicle: &Vehicle,
        source: &str,
        overrides: &[String],
        spec: &RoadSpec,
        sim: &Simulation,
        summary: &RunSummary,
    ) -> RunReport {
        let eq = sim.equilibrium();
        let config: &RunConfig = sim.config();
        let seed = match spec {
            RoadSpec::Random { seed, .. } | RoadSpec::Iso8608 { seed, .. } => Some(*seed),
            _ => None,
        };
        RunReport {
            vehicle: vehicle.name().to_owned(),
            vehicle_source: source.to_owned(),
            overrides: overrides.to_vec(),
            road: spec.to_string(),
            seed,
            contact: vehicle.road_wheels().contact,
            speed_m_s: config.speed,
            speed_kmh: config.speed * 3.6,
            duration_s: config.duration,
            dt_out_s: config.dt_out,
            solver: SolverRecord::new(
                config.solver.method,
                match (summary.solver.auto_fallback_step, config.solver.method) {
                    // Auto left DOP853 during the run: Dormand–Prince took it to the end.
                    (Some(_), Method::Auto { rtol, atol }) => Method::Dopri5 { rtol, atol },
                    _ => sim.method(),
                },
            ),
            static_state: match sim.full_equilibrium() {
                None => StaticRecord {
                    z_hull: eq.z_hull,
                    pitch: eq.pitch,
                    susp_defl: eq.susp_defl.clone(),
                    tire_force: eq.tire_force.clone(),
                    roll: None,
                },
                Some(full) => StaticRecord {
                    z_hull: full.z_hull,
                    pitch: full.pitch,
                    susp_defl: full.sides.iter().flat_map(|s| s.susp_defl.clone()).collect(),
                    tire_force: full.sides.iter().flat_map(|s| s.tire_force.clone()).collect(),
                    roll: Some(full.roll),
                },
            },
            samples: summary.samples,
            statistics_rate_hz: STATISTICS_RATE_HZ,
            statistics_samples: summary.statistics_samples,
            z_hull: summary.z_hull,
            pitch: summary.pitch,
            acc_seat: summary.acc_seat,
            mean_lift_off_fraction: summary.mean_lift_off_fraction,
            comfort: summary.comfort.clone(),
            shock_rate_hz: SHOCK_RATE_HZ,
            shock: summary.shock,
            wheels: summary.wheels.clone(),
            roll: summary.roll.clone(),
            solver_stats: summary.solver,
            warnings: summary.warnings.iter().map(|w| w.to_string()).collect(),
            wall_time_s: None,
            simulated_s_per_wall_s: None,
        }
    }

    /// Adds the wall-clock cost: `integration` and `output` \[s\].
    pub fn with_wall_time(mut self, integration: f64, output: f64) -> RunReport {
        self.wall_time_s = Some(WallTime { integration, output });
        self.simulated_s_per_wall_s = Some(self.duration_s / integration.max(1e-9));
        self
    }

    /// The record as a JSON value whose objects order their keys alphabetically, as
    /// `summary.json` always has.
    pub fn to_json(&self) -> serde_json::Value {
        // A record of plain numbers, strings and lists: serialising it cannot fail, and a
        // non-finite number becomes `null` as serde_json writes it.
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The text of `summary.json`: [`RunReport::to_json`] pretty-printed (two-space
    /// indent) with a final line break.
    pub fn to_json_text(&self) -> String {
        let mut text = serde_json::to_string_pretty(&self.to_json()).unwrap_or_default();
        text.push('\n');
        text
    }
}
