//! A ride simulation: the model started at rest in its static equilibrium, run over
//! a road at constant speed, sampled at fixed output times, with running statistics.
//!
//! Output samples are streamed to an observer (nothing is stored per sample), so
//! memory does not grow with simulated duration. Every figure of the summary (RMS,
//! peaks, contact fractions, comfort) comes from the solution sampled on its own fixed
//! grid of [`STATISTICS_RATE_HZ`], from the integrator's dense output, so that it does not
//! depend on the output interval.

use std::ops::ControlFlow;

use serde::Serialize;

use crate::comfort::{ComfortMeter, ComfortMetrics, ShockMeter, ShockMetrics, Weighting};
use crate::error::{short_num as short, Error, Result};
use crate::road::{largest_obstacle_height, Obstacle, RoadProfile, Side, TrackPair};
use crate::solver::{Breakpoints, Integrator, OdeSystem, OnGrids, SolverSettings, SolverStats};
use crate::track::BeltLoad;

/// Rate at which the summary's figures sample the solution \[Hz\]: W_k spans 0.5–80 Hz, and
/// the comfort filters are exact at any rate, so 500 Hz resolves it with margin.
pub const STATISTICS_RATE_HZ: f64 = 500.0;

/// Rate at which the shock figures (the NRMM peak, ISO 2631-5) sample the seat's
/// acceleration \[Hz\]: twice [`STATISTICS_RATE_HZ`], so every other sample is one of the
/// statistics' (k/1000 s and j/500 s are the same doubles for k = 2j), and well above the
/// 160 Hz of the spine model and the 30 Hz of the NRMM filter, whatever the output interval.
pub const SHOCK_RATE_HZ: f64 = 2.0 * STATISTICS_RATE_HZ;

/// The seat's sampling for its figures, shared by a run and a co-simulation: sample k of
/// the shock grid at `start` + k/[`SHOCK_RATE_HZ`], and every other one of them, from the
/// first, also a sample of the statistics' grid at [`STATISTICS_RATE_HZ`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeatGrid {
    start: f64,
    taken: u64,
}

impl SeatGrid {
    /// The grid from `start` \[s\], no sample taken yet.
    pub fn new(start: f64) -> SeatGrid {
        SeatGrid { start, taken: 0 }
    }

    /// Time of the next sample \[s\], computed as the integrator's grids compute theirs
    /// (`t0 + k·dt`, never accumulated), so that a run and a co-simulation from the same
    /// start sample the same instants.
    pub fn next_time(&self) -> f64 {
        self.start + self.taken as f64 * (1.0 / SHOCK_RATE_HZ)
    }

    /// Takes the next sample; true when it is also one of the statistics'.
    pub fn take(&mut self) -> bool {
        let statistics = self.taken % 2 == 0;
        self.taken += 1;
        statistics
    }
}

use crate::model::SMALL_ANGLE_LIMIT_RAD;

/// Share of the time off the ground beyond which a wheel's lift-off is reported.
pub const LIFT_OFF_WARNING_FRACTION: f64 = 0.05;
use crate::vehicle::{Contact, RoadWheels, Vehicle};

// The model a run integrates, and the record of a run.
use crate::model::GroundSupply;
pub use crate::model::{
    side_index, side_letter, DrivenFullModel, DrivenModel, FullLayout, FullStaticEquilibrium,
    FullVehicleModel, GroundCache, HalfVehicleModel, HeldInputs, StateLayout, StateView, StaticEquilibrium,
    StaticsError, StationState, GRAVITY, GROUND_CACHE_CAPACITY, MAX_RATE_PER_S,
};
use crate::road::{Advance, HermiteTable};
mod breakpoints;
mod report;
mod sample;
mod summary;
mod timeseries;
use crate::solver::SolverError;
pub use crate::vehicle::Stations;
use breakpoints::RunBreakpoints;
pub use breakpoints::{RoadBreakpoints, StepBreakpoints, TrackStepBreakpoints};
pub use report::{RunReport, SolverRecord, StaticRecord, WallTime};
pub use sample::*;
use summary::Accumulator;
pub use summary::*;
pub use timeseries::TimeSeriesCsv;

/// Run parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// Forward speed [m/s], > 0.
    pub speed: f64,
    /// Simulated duration \[s\].
    pub duration: f64,
    /// Output sample interval \[s\].
    pub dt_out: f64,
    /// Integrator settings.
    pub solver: SolverSettings,
}

impl Default for RunConfig {
    /// The seed's random-road case: 20 km/h for 30 s, 100 Hz output, Dormand–Prince.
    fn default() -> Self {
        RunConfig {
            speed: 20.0 / 3.6,
            duration: 30.0,
            dt_out: 0.01,
            solver: SolverSettings::default(),
        }
    }
}

impl RunConfig {
    /// Checks the run parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.speed.is_finite() && self.speed > 0.0 && self.speed <= 100.0) {
            return Err(Error::invalid(
                "speed",
                format!("{} m/s", short(self.speed)),
                "a speed in (0, 360] km/h",
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 1e6) {
            return Err(Error::invalid(
                "duration",
                format!("{} s", short(self.duration)),
                "a duration in (0, 1e6] s",
            ));
        }
        if !(self.dt_out.is_finite() && self.dt_out > 0.0 && self.dt_out <= self.duration) {
            return Err(Error::invalid(
                "dt_out",
                format!("{} s", short(self.dt_out)),
                "an output interval > 0 and not longer than the duration",
            ));
        }
        if self.duration / self.dt_out > 1e9 {
            return Err(Error::invalid(
                "dt_out",
                self.dt_out,
                "at most 1e9 output samples per run",
            ));
        }
        self.solver.validate()
    }

    /// Road length a run needs ahead of the front wheel's start \[m\] (with margin).
    pub fn road_length(&self) -> f64 {
        self.speed * self.duration + 2.0
    }
}

/// Each station's static deflection and stop deflections \[m\], compression positive,
/// for a run's contact fractions (the whole vehicle's left side first).
struct StationLimits {
    static_defl: Vec<f64>,
    bump: Vec<f64>,
    rebound: Vec<f64>,
}

/// What a sample holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fill {
    /// Every column: the model evaluated with its tyres.
    Whole,
    /// The motion alone (see [`SampleBuilder::fill_motion`]): the same bits as the whole
    /// sample's motion, without the tyres' cost; the forces are the last whole sample's.
    Motion,
}

/// A model whose states a [`SampleBuilder`] turns into output samples.
trait SampledModel: OdeSystem + Sync {
    /// The static equilibrium the samples are measured from (shared with the sampling
    /// thread of a pipelined run, as the model is).
    type Equilibrium: Sync;
    /// The sample of state `y` at time t \[s\], whole or its motion alone.
    fn fill<'b>(
        &self,
        builder: &'b mut SampleBuilder,
        eq: &Self::Equilibrium,
        t: f64,
        y: &[f64],
        what: Fill,
    ) -> &'b Sample;
}

impl SampledModel for HalfVehicleModel {
    type Equilibrium = StaticEquilibrium;
    #[inline]
    fn fill<'b>(
        &self,
        builder: &'b mut SampleBuilder,
        eq: &StaticEquilibrium,
        t: f64,
        y: &[f64],
        what: Fill,
    ) -> &'b Sample {
        match what {
            Fill::Whole => builder.fill(self, eq, t, y),
            Fill::Motion => builder.fill_motion(self, eq, t, y),
        }
    }
}

impl SampledModel for FullVehicleModel {
    type Equilibrium = FullStaticEquilibrium;
    #[inline]
    fn fill<'b>(
        &self,
        builder: &'b mut SampleBuilder,
        eq: &FullStaticEquilibrium,
        t: f64,
        y: &[f64],
        what: Fill,
    ) -> &'b Sample {
        match what {
            Fill::Whole => builder.fill_full(self, eq, t, y),
            Fill::Motion => builder.fill_full_motion(self, eq, t, y),
        }
    }
}

/// The model a run integrates, with the static equilibrium it starts from.
#[derive(Debug, Clone)]
enum RunModel {
    /// The half model (one side, the same terrain under both tracks).
    Half(Box<(HalfVehicleModel, StaticEquilibrium)>),
    /// The whole vehicle on two tracks.
    Full(Box<(FullVehicleModel, FullStaticEquilibrium)>),
}

/// Refuses terrain a half vehicle cannot ride: a road whose `spec` gives each track its
/// own profile (`left=…;right=…`, `side=`, `twist`, a `coherence`) or whose `tracks`
/// differ (a file of two tracks), under a `vehicle` without `hull.track_width`. The half
/// model has the same terrain under both tracks; [`Simulation::on_tracks`] would run it
/// on the left one without saying so, which a study over many runs must not do.
///
/// # Errors
/// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) with key `road`.
pub fn check_terrain(vehicle: &Vehicle, spec: &crate::road::RoadSpec, tracks: &TrackPair) -> Result<()> {
    let differ = spec.is_two_track() || !tracks.is_same();
    if vehicle.is_whole() || !differ {
        return Ok(());
    }
    Err(Error::invalid(
        "road",
        spec,
        "a road of one profile under both tracks for a half vehicle (no hull.track_width, e.g. bmp1): \
         a road whose tracks differ needs the whole vehicle (a vehicle with hull.track_width, e.g. bmp1-full)",
    ))
}

/// A prepared run: model, equilibrium and settings.
#[derive(Debug, Clone)]
pub struct Simulation {
    model: RunModel,
    config: RunConfig,
    breakpoints: RunBreakpoints,
    /// The road's obstacle, if it is higher than the contact model represents; with the
    /// whole vehicle, the warning that its hull.mass is likely a half model's.
    obstacle: Vec<ValidityWarning>,
}

impl Simulation {
    /// Prepares a run of `vehicle` over `road` (which must cover [0, config.road_length()]).
    /// Applies the contact filter and solves the static equilibrium. A whole vehicle
    /// (`hull.track_width`) runs with `road` under both tracks (see [`Simulation::on_tracks`]).
    pub fn new(vehicle: &Vehicle, road: &RoadProfile, config: RunConfig) -> Result<Simulation> {
        Simulation::prepare(vehicle, road, config, None)
    }

    fn prepare(
        vehicle: &Vehicle,
        road: &RoadProfile,
        config: RunConfig,
        grounds: Option<&GroundCache>,
    ) -> Result<Simulation> {
        if vehicle.is_whole() {
            return Simulation::on_terrain(vehicle, &TrackPair::same(road.clone()), config, grounds);
        }
        config.validate()?;
        check_coverage(road, config.speed * config.duration, "")?;
        let model = HalfVehicleModel::build(vehicle, road.clone(), config.speed, supply(grounds))?;
        model.check_time_scales()?;
        let equilibrium = model.static_equilibrium()?;
        if let crate::solver::Method::Rk4 { dt } = config.solver.method {
            check_rk4_step(&model, &equilibrium, dt)?;
        }
        let breakpoints = RoadBreakpoints::new(&model, vehicle.road_wheels()).over_run(&config);
        Ok(Simulation {
            model: RunModel::Half(Box::new((model, equilibrium))),
            config,
            breakpoints,
            obstacle: obstacle_warning(vehicle, road).into_iter().collect(),
        })
    }

    /// Prepares a run of `vehicle` over the terrain under its two tracks: the whole
    /// vehicle's model if it has a `hull.track_width`, else the half model on the left
    /// track's profile (the half model assumes the same terrain under both).
    pub fn on_tracks(vehicle: &Vehicle, road: &TrackPair, config: RunConfig) -> Result<Simulation> {
        Simulation::on_terrain(vehicle, road, config, None)
    }

    /// As [`Simulation::on_tracks`], the radial contact's effective ground of each track
    /// taken from `grounds` when an earlier run of the same road and tyre computed it
    /// (else computed and kept there): the same run to the bit, prepared without
    /// filtering the road again. A study gives one cache to all its runs.
    ///
    /// # Errors
    /// As [`Simulation::on_tracks`].
    pub fn on_tracks_in(
        vehicle: &Vehicle,
        road: &TrackPair,
        config: RunConfig,
        grounds: &GroundCache,
    ) -> Result<Simulation> {
        Simulation::on_terrain(vehicle, road, config, Some(grounds))
    }

    fn on_terrain(
        vehicle: &Vehicle,
        road: &TrackPair,
        config: RunConfig,
        grounds: Option<&GroundCache>,
    ) -> Result<Simulation> {
        let Some([left, right]) = vehicle.sides() else {
            return Simulation::prepare(vehicle, &road.left, config, grounds);
        };
        config.validate()?;
        let travel = config.speed * config.duration;
        check_coverage(&road.left, travel, "left")?;
        check_coverage(&road.right, travel, "right")?;
        let model = FullVehicleModel::build(vehicle, road.clone(), config.speed, supply(grounds))?;
        model.check_time_scales()?;
        let equilibrium = model.static_equilibrium()?;
        if let crate::solver::Method::Rk4 { dt } = config.solver.method {
            for side in Side::BOTH {
                let k = side_index(side);
                check_rk4_step(model.side(side), &equilibrium.sides[k], dt)?;
            }
        }
        let breakpoints = RunBreakpoints::both(
            RoadBreakpoints::new(model.side(Side::Left), left.road_wheels()).over_run(&config),
            RoadBreakpoints::new(model.side(Side::Right), right.road_wheels()).over_run(&config),
        );
        let mut warnings: Vec<ValidityWarning> = Vec::new();
        for (side, v, profile) in [(Side::Left, left, &road.left), (Side::Right, right, &road.right)] {
            if let Some(w) = obstacle_warning(v, profile) {
                warnings.push(ValidityWarning::OnSide {
                    side: side.name(),
                    warning: Box::new(w),
                });
            }
        }
        warnings.extend(light_hull(vehicle, [left, right], &equilibrium));
        Ok(Simulation {
            model: RunModel::Full(Box::new((model, equilibrium))),
            config,
            breakpoints,
            obstacle: warnings,
        })
    }

    /// The model being integrated: the half model, or the whole vehicle's left side.
    pub fn model(&self) -> &HalfVehicleModel {
        match &self.model {
            RunModel::Half(half) => &half.0,
            RunModel::Full(full) => full.0.side(Side::Left),
        }
    }
    /// The static equilibrium the run starts from: the half model's, or the whole
    /// vehicle's left side's (see [`Simulation::full_equilibrium`]).
    pub fn equilibrium(&self) -> &StaticEquilibrium {
        match &self.model {
            RunModel::Half(half) => &half.1,
            RunModel::Full(full) => &full.1.sides[0],
        }
    }
    /// The whole vehicle's model, if the run is of the whole vehicle.
    pub fn full_model(&self) -> Option<&FullVehicleModel> {
        match &self.model {
            RunModel::Half(..) => None,
            RunModel::Full(full) => Some(&full.0),
        }
    }
    /// The whole vehicle's static equilibrium, if the run is of the whole vehicle.
    pub fn full_equilibrium(&self) -> Option<&FullStaticEquilibrium> {
        match &self.model {
            RunModel::Half(..) => None,
            RunModel::Full(full) => Some(&full.1),
        }
    }
    /// The run settings.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// The method that runs: the configuration's, [`Method::Auto`] resolved by the
    /// smoothness of this model's road input ([`OdeSystem::smoothness`]).
    ///
    /// [`Method::Auto`]: crate::solver::Method::Auto
    pub fn method(&self) -> crate::solver::Method {
        let smoothness = match &self.model {
            RunModel::Half(half) => half.0.smoothness(),
            RunModel::Full(full) => full.0.smoothness(),
        };
        self.config.solver.method.resolved_for(smoothness)
    }

    /// The state vector at rest in the static equilibrium (absolute, from the free state).
    pub fn rest_state(&self) -> Vec<f64> {
        match &self.model {
            RunModel::Half(half) => half.0.rest_state(&half.1),
            RunModel::Full(full) => full.0.rest_state(&full.1),
        }
    }

    /// The effective grounds the tyres read (none, one, or one per track): solved as
    /// the run reaches them unless [`Simulation::complete_grounds`] solved them first.
    fn ground_tables(&self) -> Vec<&HermiteTable> {
        match &self.model {
            RunModel::Half(half) => half.0.ground_table().into_iter().collect(),
            RunModel::Full(full) => Side::BOTH
                .iter()
                .filter_map(|&side| full.0.side(side).ground_table())
                .collect(),
        }
    }

    /// Solves what is left of the effective grounds, on every core: a run in sequence
    /// would otherwise solve them on its own thread as its wheels reach them.
    fn complete_grounds(&self) -> Result<()> {
        self.ground_tables()
            .iter()
            .try_for_each(|t| t.complete(crate::math::cores()))
    }

    /// Runs from rest in equilibrium, streaming every output sample to `observer`.
    pub fn run<F: FnMut(&Sample)>(&self, observer: F) -> Result<RunSummary> {
        let y0 = self.rest_state();
        self.run_from(&y0, observer)
    }

    /// [`Simulation::run`] with its sampling on a second thread: the samples' model
    /// evaluations, statistics and `observer` (the CLI's CSV rows) run beside the
    /// integrator instead of between its steps. The samples, summary and error are those
    /// of [`Simulation::run`], in the same order; only the wall time is shorter. On a
    /// machine with one core, or without threads (WebAssembly), it runs in sequence.
    ///
    /// The second thread also solves the effective ground ahead of the wheels while it
    /// waits for samples, so that the run need not wait for the whole ground first.
    pub fn run_pipelined<F: FnMut(&Sample) + Send>(&self, observer: F) -> Result<RunSummary> {
        let y0 = self.rest_state();
        if crate::math::cores() > 1 {
            let grounds = self.ground_tables();
            self.run_scheduled(&y0, observer, Pipelined { grounds: &grounds })
        } else {
            self.complete_grounds()?;
            self.run_scheduled(&y0, observer, InSequence)
        }
    }

    /// Runs from an arbitrary initial state (absolute, from the free state); outputs
    /// are still measured from the static equilibrium.
    pub fn run_from<F: FnMut(&Sample)>(&self, y0: &[f64], observer: F) -> Result<RunSummary> {
        self.complete_grounds()?;
        self.run_scheduled(y0, observer, InSequence)
    }

    fn run_scheduled<F: FnMut(&Sample), S: Schedule<F>>(
        &self,
        y0: &[f64],
        observer: F,
        schedule: S,
    ) -> Result<RunSummary> {
        let statistics_dt = 1.0 / STATISTICS_RATE_HZ;
        let shock_dt = 1.0 / SHOCK_RATE_HZ;
        match &self.model {
            RunModel::Half(half) => {
                let (m, eq) = (&half.0, &half.1);
                let spring = m.spring();
                let n = m.layout.wheels;
                let limits = StationLimits {
                    static_defl: eq.susp_defl.clone(),
                    bump: vec![spring.bump_stop_deflection(); n],
                    rebound: vec![spring.rebound_stop_deflection(); n],
                };
                let acc = Accumulator::new(n, statistics_dt, shock_dt);
                self.integrate(
                    m,
                    eq,
                    SampleBuilder::new(m),
                    y0,
                    acc,
                    &limits,
                    eq.pitch,
                    observer,
                    schedule,
                )
            }
            RunModel::Full(full) => {
                let (m, eq) = (&full.0, &full.1);
                let mut limits = StationLimits {
                    static_defl: Vec::new(),
                    bump: Vec::new(),
                    rebound: Vec::new(),
                };
                for side in Side::BOTH {
                    let spring = m.side(side).spring();
                    let n = m.layout.wheels;
                    limits.static_defl.extend(&eq.sides[side_index(side)].susp_defl);
                    limits
                        .bump
                        .extend(std::iter::repeat_n(spring.bump_stop_deflection(), n));
                    limits
                        .rebound
                        .extend(std::iter::repeat_n(spring.rebound_stop_deflection(), n));
                }
                let track = m.side(Side::Left).track_belt().is_some();
                let acc = Accumulator::whole(m.layout.wheels, statistics_dt, shock_dt, track);
                let builder = SampleBuilder::for_full(m);
                self.integrate(m, eq, builder, y0, acc, &limits, eq.pitch, observer, schedule)
            }
        }
    }

    /// Integrates the model's states from rest in the static equilibrium onto the output
    /// grid alone, every `config.dt_out` \[s\] from 0 to `config.duration`, and hands
    /// `observer` each sample's time \[s\] and state (absolute, from the free state, in the
    /// model's [`StateLayout`] or [`FullLayout`]; the hull's height \[m, up +\] and pitch
    /// \[rad, nose-up +\] first).
    ///
    /// The steps, breakpoints and samples are those of [`Simulation::run`], which samples
    /// the same grid (sampling never changes the steps), but nothing else is computed: no
    /// output samples, summary statistics, comfort or shock figures and no divergence
    /// check. This is the solver's own cost, as a work–precision comparison with other
    /// ODE solvers that return the states on an output grid measures it.
    ///
    /// # Errors
    /// The solver's, as [`Simulation::run`] reports them.
    pub fn integrate_states<F: FnMut(f64, &[f64])>(&self, mut observer: F) -> Result<SolverStats> {
        self.complete_grounds()?;
        let y0 = self.rest_state();
        let mut integrator = Integrator::new(self.config.solver, y0.len());
        let span = 0.0..=self.config.duration;
        let (dt_out, bps) = (self.config.dt_out, &self.breakpoints);
        let observe = |t: f64, y: &[f64]| {
            observer(t, y);
            ControlFlow::Continue(())
        };
        match &self.model {
            RunModel::Half(half) => integrator.integrate_with(&half.0, span, &y0, dt_out, bps, observe),
            RunModel::Full(full) => integrator.integrate_with(&full.0, span, &y0, dt_out, bps, observe),
        }
    }

    /// The one integration loop of a run, for either model, its samples taken as
    /// `schedule` has them.
    #[allow(clippy::too_many_arguments)]
    fn integrate<M: SampledModel, F: FnMut(&Sample), S: Schedule<F>>(
        &self,
        m: &M,
        eq: &M::Equilibrium,
        builder: SampleBuilder,
        y0: &[f64],
        acc: Accumulator,
        limits: &StationLimits,
        static_pitch: f64,
        observer: F,
        schedule: S,
    ) -> Result<RunSummary> {
        let sampling = Sampling {
            m,
            eq,
            builder,
            acc,
            limits,
            static_pitch,
            seat: SeatGrid::new(0.0),
            outputs: 0,
            failure: None,
            observer,
        };
        let mut integrator = Integrator::new(self.config.solver, m.dim());
        // The second grid is the shock figures'.
        let grids = [self.config.dt_out, 1.0 / SHOCK_RATE_HZ];
        let span = 0.0..=self.config.duration;
        let (stats, sampling) = schedule.run(sampling, m.dim(), |take| {
            integrator.integrate_on_grids(m, span, y0, &grids, &self.breakpoints, take)
        });
        // A ground that could not be solved reads as NaN from there on: its error is the
        // cause of whatever the run met after it.
        if let Some(e) = self.ground_tables().iter().find_map(|t| t.failure()) {
            return Err(e.clone());
        }
        // A divergence stops the integration, so it comes before whatever the integrator
        // met after it (the pipelined integrator may have run on for a few samples).
        if let Some(e) = sampling.failure {
            return Err(e);
        }
        let mut summary = sampling.acc.finish(stats?);
        summary.samples = sampling.outputs;
        summary.warnings.extend(self.obstacle.iter().cloned());
        Ok(summary)
    }

    /// Column names of this run's time series: [`Sample::column_names`], then
    /// `track_tension` if the vehicle has a track; for the whole vehicle
    /// [`Sample::full_columns`].
    pub fn column_names(&self) -> Vec<String> {
        match &self.model {
            RunModel::Half(half) => Sample::columns(half.0.layout.wheels, half.0.track_belt().is_some()),
            RunModel::Full(full) => {
                let m = &full.0;
                Sample::full_columns(m.layout.wheels, m.side(Side::Left).track_belt().is_some())
            }
        }
    }
}

/// A run's effective grounds: from the study's cache, else solved as the run reaches
/// them (or ahead of it, beside the integrator).
fn supply(grounds: Option<&GroundCache>) -> GroundSupply<'_> {
    grounds.map_or(GroundSupply::OnDemand, GroundSupply::Cache)
}

/// The warning that the road's obstacle is higher than `vehicle`'s contact model
/// represents, if it is.
fn obstacle_warning(vehicle: &Vehicle, road: &RoadProfile) -> Option<ValidityWarning> {
    road.obstacle().and_then(|o| {
        let (Obstacle::Rise(height_m) | Obstacle::HalfRound(height_m)) = o;
        let limit_m = largest_obstacle_height(vehicle, o);
        (height_m > limit_m).then_some(ValidityWarning::ObstacleBeyondContact {
            height_m,
            limit_m,
            contact: vehicle.road_wheels().contact,
        })
    })
}

/// The warning that the whole vehicle's `hull.mass` is likely a half model's: the
/// stations' mean static deflection below [`LIGHT_HULL_DEFLECTION_SHARE`] of the travel
/// to full bump.
fn light_hull(
    vehicle: &Vehicle,
    sides: [&Vehicle; 2],
    eq: &FullStaticEquilibrium,
) -> Option<ValidityWarning> {
    let deflections: Vec<f64> = eq
        .sides
        .iter()
        .flat_map(|s| s.susp_defl.iter().copied())
        .collect();
    let mean_deflection_m = deflections.iter().sum::<f64>() / deflections.len().max(1) as f64;
    let travel_m = 0.5
        * sides
            .iter()
            .map(|v| v.spring().bump_stop_deflection())
            .sum::<f64>();
    (mean_deflection_m < LIGHT_HULL_DEFLECTION_SHARE * travel_m).then_some(ValidityWarning::LightHull {
        mass_kg: vehicle.hull().mass,
        mean_deflection_m,
        travel_m,
    })
}

/// Refuses an RK4 step beyond the method's stability for the model's fastest mode, from
/// the eigenvalues of the model linearised about its equilibrium (a diverging fixed-step
/// run reported a bounce peak of 3e253 mm).
fn check_rk4_step(model: &HalfVehicleModel, eq: &StaticEquilibrium, dt: f64) -> Result<()> {
    use num_complex::Complex64;
    let analysis = crate::linear::LinearModel::about_equilibrium(model, eq).modes()?;
    let mut eigenvalues: Vec<Complex64> = analysis
        .modes
        .iter()
        .map(|m| {
            let w = 2.0 * std::f64::consts::PI * m.natural_frequency_hz;
            Complex64::new(
                -m.damping_ratio * w,
                w * (1.0 - m.damping_ratio.powi(2)).max(0.0).sqrt(),
            )
        })
        .collect();
    eigenvalues.extend(
        analysis
            .relaxation_time_constants_s
            .iter()
            .map(|tau| Complex64::new(-1.0 / tau, 0.0)),
    );
    // |R(hλ)| ≤ 1 with R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, RK4's amplification factor.
    let stable = |h: f64| {
        eigenvalues.iter().all(|l| {
            let z = l * h;
            (1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))).norm() <= 1.0 + 1e-12
        })
    };
    if stable(dt) {
        return Ok(());
    }
    let (mut lo, mut hi) = (0.0, dt);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fastest = eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let short = crate::error::short_num;
    Err(Error::invalid(
        "solver.dt",
        format!("{} s", short(dt)),
        format!(
            "a step of at most {} s: beyond it RK4 is unstable for the model's fastest mode (|λ| = {} 1/s, {} Hz)",
            short(lo),
            short(fastest),
            short(fastest / (2.0 * std::f64::consts::PI))
        ),
    ))
}

/// Physical bounds of a run's states, from the static equilibrium: far beyond any
/// suspension travel or road, so that a run past them has diverged.
const DIVERGED_DISPLACEMENT_M: f64 = 5.0;
/// Pitch bound \[rad\]: five times the small-angle limit.
const DIVERGED_PITCH_RAD: f64 = 1.0;
/// Velocity bound [m/s] of the hull and the wheels.
const DIVERGED_VELOCITY_M_S: f64 = 100.0;

/// What a run makes of each state the integrator interpolates onto its grids: the
/// sample, its divergence check, the statistics and the observer's call.
struct Sampling<'a, M: SampledModel, F> {
    m: &'a M,
    eq: &'a M::Equilibrium,
    builder: SampleBuilder,
    acc: Accumulator,
    limits: &'a StationLimits,
    static_pitch: f64,
    seat: SeatGrid,
    /// Samples of the output grid handed to the observer.
    outputs: u64,
    /// The divergence that stopped the run.
    failure: Option<Error>,
    observer: F,
}

impl<M: SampledModel, F: FnMut(&Sample)> Sampling<'_, M, F> {
    /// Takes state `y` at time t \[s\], on the grids `on`; breaks off on a divergence.
    fn take(&mut self, t: f64, y: &[f64], on: OnGrids) -> ControlFlow<()> {
        let statistics = on.second && self.seat.take();
        // Half the shock grid's samples feed only the seat's shock figures: their
        // motion is the full sample's, without the tyres' cost.
        let what = if on.first || statistics {
            Fill::Whole
        } else {
            Fill::Motion
        };
        let sample = self.m.fill(&mut self.builder, self.eq, t, y, what);
        if on.second {
            if let Some((state, value, bound)) = diverged(sample) {
                self.failure = Some(Error::Solver(SolverError::Diverged {
                    time: t,
                    state,
                    value,
                    bound,
                }));
                return ControlFlow::Break(());
            }
            self.acc.add_shock(sample.acc_seat);
            if statistics {
                self.acc.add(sample, self.limits, self.static_pitch);
            }
        }
        if on.first {
            self.outputs += 1;
            (self.observer)(sample);
        }
        ControlFlow::Continue(())
    }
}

/// Samples in a batch handed from the integrator to the sampling thread: large enough
/// that handing one over costs nothing beside its samples, small enough to stay in cache.
const PIPELINE_BATCH_SAMPLES: usize = 256;

/// Batches in flight between the two threads: the integrator fills one while the
/// sampling thread takes another and two wait.
const PIPELINE_BATCHES: usize = 4;

/// The integrator's closure that takes each interpolated state: time \[s\], states, the
/// grids it is on.
type Take<'t> = dyn FnMut(f64, &[f64], OnGrids) -> ControlFlow<()> + 't;

/// How a run's integration and its sampling share the work.
trait Schedule<F> {
    /// Runs `integrate`, which hands every interpolated state to the closure it is given,
    /// and takes each with `sampling`; returns the integrator's result and the sampling.
    fn run<'a, M, I>(
        self,
        sampling: Sampling<'a, M, F>,
        dim: usize,
        integrate: I,
    ) -> (Result<SolverStats>, Sampling<'a, M, F>)
    where
        M: SampledModel,
        I: FnOnce(&mut Take<'_>) -> Result<SolverStats>;
}

/// Each sample taken as the integrator interpolates it, on its thread.
struct InSequence;

impl<F: FnMut(&Sample)> Schedule<F> for InSequence {
    fn run<'a, M, I>(
        self,
        mut sampling: Sampling<'a, M, F>,
        _dim: usize,
        integrate: I,
    ) -> (Result<SolverStats>, Sampling<'a, M, F>)
    where
        M: SampledModel,
        I: FnOnce(&mut Take<'_>) -> Result<SolverStats>,
    {
        let stats = integrate(&mut |t, y, on| sampling.take(t, y, on));
        (stats, sampling)
    }
}

/// The integrator on this thread and the sampling on a second one: the integrator copies
/// each interpolated state (time, grids, the `dim` states) into a batch and goes on. Both
/// threads then work at once, and the samples are taken in the same order and with the
/// same arithmetic as in sequence, so the run's every figure and row are the same. A
/// divergence found by the sampling thread stops the integrator at its next sample.
///
/// While no batch waits, the sampling thread solves the next stretch of the effective
/// `grounds`, so that the integrator seldom reaches a stretch not yet solved (it then
/// solves that one itself).
struct Pipelined<'g> {
    grounds: &'g [&'g HermiteTable],
}

impl<F: FnMut(&Sample) + Send> Schedule<F> for Pipelined<'_> {
    fn run<'a, M, I>(
        self,
        mut sampling: Sampling<'a, M, F>,
        dim: usize,
        integrate: I,
    ) -> (Result<SolverStats>, Sampling<'a, M, F>)
    where
        M: SampledModel,
        I: FnOnce(&mut Take<'_>) -> Result<SolverStats>,
    {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::mpsc::{sync_channel, TryRecvError};
        let record = dim + 2;
        let (full_tx, full_rx) = sync_channel::<Vec<f64>>(PIPELINE_BATCHES);
        let (empty_tx, empty_rx) = sync_channel::<Vec<f64>>(PIPELINE_BATCHES);
        for _ in 1..PIPELINE_BATCHES {
            let _ = empty_tx.send(Vec::with_capacity(PIPELINE_BATCH_SAMPLES * record));
        }
        let stopped = AtomicBool::new(false);
        std::thread::scope(|scope| {
            let stop = &stopped;
            // The taker owns its ends of both channels: when it stops early, the
            // integrator's waits for an empty batch or to hand a full one over fail.
            let grounds = self.grounds;
            let taker = scope.spawn(move || {
                // While no batch waits, the ground: the least solved of the tracks'
                // grounds that are not settled.
                let mut settled = vec![false; grounds.len()];
                let mut next_batch = || loop {
                    match full_rx.try_recv() {
                        Ok(batch) => return Some(batch),
                        Err(TryRecvError::Disconnected) => return None,
                        Err(TryRecvError::Empty) => {}
                    }
                    let behind = (0..grounds.len())
                        .filter(|&k| !settled[k])
                        .min_by_key(|&k| grounds[k].ready());
                    let Some(k) = behind else {
                        return full_rx.recv().ok();
                    };
                    match grounds[k].advance() {
                        Advance::Advanced => {}
                        // The integrator is solving the stretch it reached.
                        Advance::Busy => std::thread::yield_now(),
                        Advance::Settled => settled[k] = true,
                    }
                };
                while let Some(batch) = next_batch() {
                    for r in batch.chunks_exact(record) {
                        let on = OnGrids {
                            first: r[1] as u8 & 1 != 0,
                            second: r[1] as u8 & 2 != 0,
                        };
                        if sampling.take(r[0], &r[2..], on).is_break() {
                            stop.store(true, Ordering::Relaxed);
                            return sampling;
                        }
                    }
                    // Never blocks: there are no more batches than the channel holds.
                    let _ = empty_tx.send(batch);
                }
                sampling
            });
            let mut batch = Vec::with_capacity(PIPELINE_BATCH_SAMPLES * record);
            let mut hand_over = |t: f64, y: &[f64], on: OnGrids| {
                if stopped.load(Ordering::Relaxed) {
                    return ControlFlow::Break(());
                }
                batch.push(t);
                batch.push(f64::from(u8::from(on.first) | u8::from(on.second) << 1));
                batch.extend_from_slice(y);
                if batch.len() >= PIPELINE_BATCH_SAMPLES * record {
                    let next = match empty_rx.recv() {
                        Ok(next) => next,
                        Err(_) => return ControlFlow::Break(()),
                    };
                    if full_tx.send(std::mem::replace(&mut batch, next)).is_err() {
                        return ControlFlow::Break(());
                    }
                    batch.clear();
                }
                ControlFlow::Continue(())
            };
            let stats = integrate(&mut hand_over);
            if !batch.is_empty() {
                let _ = full_tx.send(batch);
            }
            drop(full_tx);
            match taker.join() {
                Ok(sampling) => (stats, sampling),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    }
}

/// The first state of `sample` beyond the physical bounds, with its value and bound
/// (checked at every statistics sample, so it allocates only when it finds one).
fn diverged(sample: &Sample) -> Option<(String, f64, f64)> {
    let beyond = |v: f64, bound: f64| v.is_nan() || v.abs() > bound;
    let hull = [
        ("z_hull", sample.z_hull, DIVERGED_DISPLACEMENT_M),
        ("pitch", sample.pitch, DIVERGED_PITCH_RAD),
        ("vz_hull", sample.vz_hull, DIVERGED_VELOCITY_M_S),
    ];
    if let Some((name, v, bound)) = hull.into_iter().find(|(_, v, b)| beyond(*v, *b)) {
        return Some((name.to_owned(), v, bound));
    }
    if let Some(r) = &sample.roll {
        if beyond(r.roll, DIVERGED_PITCH_RAD) {
            return Some(("roll".to_owned(), r.roll, DIVERGED_PITCH_RAD));
        }
    }
    sample
        .wheels
        .iter()
        .position(|w| beyond(w.z_wheel, DIVERGED_DISPLACEMENT_M))
        .map(|i| {
            // The whole vehicle's wheels are named by side, as its columns are.
            let name = match sample.roll {
                None => format!("z_wheel_{}", i + 1),
                Some(_) => {
                    let n = sample.wheels.len() / 2;
                    format!("z_wheel_{}{}", ['l', 'r'][i / n], i % n + 1)
                }
            };
            (name, sample.wheels[i].z_wheel, DIVERGED_DISPLACEMENT_M)
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::InputError;

    fn seed_with(overrides: &[&str]) -> Vehicle {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Vehicle::bmp1_seed().with_overrides(&o).unwrap()
    }

    /// Auto's pair follows the ground the wheels read: analytic under point contact, a
    /// spline under the radial tyre's effective ground, rough on a grid road whatever the
    /// contact; and the run records the pair that ran.
    #[test]
    fn auto_resolves_by_the_ground_the_wheels_read() {
        use crate::solver::{Method, SolverSettings};
        let full = Vehicle::bmp1_full();
        let cases = [
            (Vehicle::bmp1_seed(), "sine", 1e-6, "dop853"),
            (Vehicle::bmp1_seed(), "sine", 1e-4, "tsit5"),
            (Vehicle::bmp1_seed(), "random", 1e-6, "dopri5"),
            (Vehicle::bmp1(), "sine", 1e-6, "tsit5"),
            (Vehicle::bmp1(), "sine", 1e-9, "dop853"),
            (Vehicle::bmp1(), "random", 1e-9, "dopri5"),
            (seed_with(&["road_wheels.contact=radial"]), "sine", 1e-9, "dop853"),
            (
                seed_with(&["road_wheels.contact=envelope"]),
                "random",
                1e-9,
                "dopri5",
            ),
            (full, "sine", 1e-9, "dop853"),
        ];
        for (vehicle, road, rtol, expect) in cases {
            let config = RunConfig {
                duration: 0.5,
                solver: SolverSettings::auto(rtol, rtol * 1e-2),
                ..RunConfig::default()
            };
            let spec: crate::road::RoadSpec = road.parse().unwrap();
            let tracks = crate::road::TrackPair::from_spec(&spec, config.road_length()).unwrap();
            let sim = Simulation::on_tracks(&vehicle, &tracks, config).unwrap();
            let ran = sim.method();
            assert_eq!(
                ran.name(),
                expect,
                "{} on {road} at rtol {rtol:e}",
                vehicle.name()
            );
            assert_eq!(ran.tolerances(), Some((rtol, rtol * 1e-2)));
            assert!(!matches!(ran, Method::Auto { .. }));
        }
    }

    /// The shock figures come from their own 1 kHz grid: the output interval does not
    /// move them by a bit, and they are those of the seat acceleration sampled there.
    #[test]
    fn shock_figures_do_not_depend_on_the_output_interval() {
        let spec: crate::road::RoadSpec = "bump:height=0.1,length=0.5,at=3".parse().unwrap();
        let run = |dt_out: f64| {
            let config = RunConfig {
                speed: 25.0 / 3.6,
                duration: 3.0,
                dt_out,
                ..RunConfig::default()
            };
            let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
            let mut acc = Vec::new();
            let summary = Simulation::new(&Vehicle::bmp1(), &road, config)
                .unwrap()
                .run(|s| acc.push(s.acc_seat))
                .unwrap();
            (summary, acc)
        };
        let (coarse, _) = run(0.01);
        let (fine, acc) = run(1.0 / SHOCK_RATE_HZ);
        let (odd, _) = run(0.0037);
        let shock = coarse.shock.unwrap();
        assert_eq!(Some(shock), fine.shock);
        assert_eq!(Some(shock), odd.shock);
        // The statistics' samples are the same too: every other shock sample.
        assert_eq!(coarse.comfort, odd.comfort);
        assert_eq!(coarse.statistics_samples, 1501);
        let record = crate::comfort::shock_metrics(&acc, 1.0 / SHOCK_RATE_HZ).unwrap();
        assert_eq!(record, shock);
        assert!(shock.peak_up_g > 0.2 && shock.dz_m_s2 > 1.0, "{shock:?}");
    }

    /// The states alone are the run's: the same samples to the bit (the hull's height and
    /// pitch, measured from the equilibrium as the run measures them), on the same grid
    /// t_k = k·dt_out, after the same steps, for the half model and the whole vehicle.
    #[test]
    fn integrate_states_samples_the_runs_states_after_the_same_steps() {
        let spec = crate::road::RoadSpec::Sine {
            amplitude: 0.03,
            wavelength: 6.0,
        };
        let config = RunConfig {
            duration: 3.0,
            solver: SolverSettings::dop853(1e-7, 1e-9),
            ..RunConfig::default()
        };
        let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
        for vehicle in [Vehicle::bmp1_seed(), Vehicle::bmp1_full()] {
            let sim = Simulation::new(&vehicle, &road, config).unwrap();
            let (z0, pitch0) = match sim.full_equilibrium() {
                Some(eq) => (eq.z_hull, eq.pitch),
                None => (sim.equilibrium().z_hull, sim.equilibrium().pitch),
            };
            let mut run = Vec::new();
            let summary = sim.run(|s| run.push((s.t, s.z_hull, s.pitch))).unwrap();
            let mut states = Vec::new();
            let stats = sim
                .integrate_states(|t, y| states.push((t, y[0] - z0, y[1] - pitch0)))
                .unwrap();
            assert_eq!(states.len(), 301, "{}", vehicle.name());
            assert_eq!(states, run, "{}", vehicle.name());
            for (k, s) in states.iter().enumerate() {
                assert_eq!(s.0, k as f64 * config.dt_out);
            }
            // The same steps; DOP853's dense output costs three evaluations on each step
            // that holds a sample, which the run's 1 kHz statistics ask of every step.
            let name = vehicle.name();
            assert_eq!(stats.accepted_steps, summary.solver.accepted_steps, "{name}");
            assert_eq!(stats.rejected_steps, summary.solver.rejected_steps, "{name}");
            assert!(stats.rhs_evaluations < summary.solver.rhs_evaluations, "{name}");
        }
    }

    /// The static equilibrium is a fixed point: on a flat road the states stay at rest, up
    /// to the solver's tolerance (the undamped middle wheels keep what it lets through).
    #[test]
    fn integrate_states_stays_at_rest_on_a_flat_road() {
        let config = RunConfig {
            duration: 5.0,
            solver: SolverSettings::dopri5(1e-10, 1e-12),
            ..RunConfig::default()
        };
        let road = RoadProfile::from_spec(&crate::road::RoadSpec::Flat, config.road_length()).unwrap();
        let sim = Simulation::new(&Vehicle::bmp1_seed(), &road, config).unwrap();
        let rest = sim.rest_state();
        let positions = sim.model().layout.positions();
        let (mut position, mut velocity) = (0.0_f64, 0.0_f64);
        let mut samples = 0;
        sim.integrate_states(|_, y| {
            samples += 1;
            for (i, (a, b)) in y.iter().zip(&rest).enumerate() {
                let moved = if i < positions {
                    &mut position
                } else {
                    &mut velocity
                };
                *moved = moved.max((a - b).abs());
            }
        })
        .unwrap();
        assert_eq!(samples, 501);
        assert!(
            position < 1e-10 && velocity < 1e-8,
            "moved {position:e} m, {velocity:e} m/s"
        );
    }

    #[test]
    fn an_rk4_step_beyond_stability_is_refused_with_the_limit() {
        let road = RoadProfile::from_spec(&crate::road::RoadSpec::Flat, 100.0).unwrap();
        let config = |dt: f64| RunConfig {
            duration: 1.0,
            solver: SolverSettings::rk4(dt),
            ..RunConfig::default()
        };
        let e = Simulation::new(&Vehicle::bmp1(), &road, config(0.05)).unwrap_err();
        let Error::Input(InputError::InvalidValue { key, allowed, .. }) = &e else {
            panic!("{e}")
        };
        assert_eq!(key, "solver.dt");
        // The limit is the RK4 stability bound of the fastest (wheel-hop) mode, 2.6–2.9/|λ|.
        let allowed = allowed.to_string();
        let limit: f64 = allowed
            .split_whitespace()
            .find_map(|w| w.parse().ok())
            .unwrap_or_else(|| panic!("{allowed}"));
        assert!(limit > 0.015 && limit < 0.025, "{allowed}");
        Simulation::new(&Vehicle::bmp1(), &road, config(0.9 * limit)).unwrap();
        assert!(Simulation::new(&Vehicle::bmp1(), &road, config(1.1 * limit)).is_err());
    }

    /// A run that diverges: stable at rest, but a bump stop of 1e9 N/m is a mode far
    /// beyond the step's reach once a wheel hits it.
    fn diverging_run() -> Simulation {
        let vehicle = seed_with(&["torsion_bar.bump_stop_stiffness=1e9"]);
        let config = RunConfig {
            duration: 5.0,
            solver: SolverSettings::rk4(0.004),
            ..RunConfig::default()
        };
        let spec = crate::road::RoadSpec::Sine {
            amplitude: 0.1,
            wavelength: 6.0,
        };
        let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
        Simulation::new(&vehicle, &road, config).unwrap()
    }

    #[test]
    fn a_run_that_diverges_stops_with_when_and_which_state() {
        let e = diverging_run().run(|_| {}).unwrap_err();
        let Error::Solver(SolverError::Diverged {
            time, value, bound, ..
        }) = &e
        else {
            panic!("{e}")
        };
        assert!(*time > 0.0 && *time < 5.0 && value.abs() > *bound, "{e}");
        assert!(!e.is_input_error());
    }

    /// Every row and figure of a run and the run's error, in sequence and pipelined.
    /// Runs from two simulations made by `make`: in sequence, and pipelined, the second
    /// with its effective ground not yet solved beyond the head start.
    fn in_sequence_and_pipelined(make: impl Fn() -> Simulation) -> [(Vec<f64>, Result<RunSummary>); 2] {
        let rows = |pipelined: bool| {
            let sim = make();
            let (mut rows, mut row) = (Vec::new(), Vec::new());
            let observe = |s: &Sample| {
                s.values_into(&mut row);
                rows.extend_from_slice(&row);
            };
            let summary = if pipelined {
                sim.run_pipelined(observe)
            } else {
                sim.run(observe)
            };
            (rows, summary)
        };
        [rows(false), rows(true)]
    }

    #[test]
    fn a_pipelined_run_has_the_rows_and_figures_of_one_in_sequence() {
        let config = RunConfig {
            duration: 6.0,
            ..RunConfig::default()
        };
        let road = RoadProfile::from_spec(&"random".parse().unwrap(), config.road_length()).unwrap();
        for vehicle in [Vehicle::bmp1(), Vehicle::bmp1_full()] {
            let make = || Simulation::new(&vehicle, &road, config).unwrap();
            let tables = make().ground_tables().len();
            assert_eq!(tables, if vehicle.is_whole() { 2 } else { 1 });
            assert!(make().ground_tables().iter().all(|t| !t.is_complete()));
            let [(rows, summary), (piped_rows, piped)] = in_sequence_and_pipelined(make);
            let (summary, piped) = (summary.unwrap(), piped.unwrap());
            assert_eq!(rows.len(), 601 * make().column_names().len());
            // Bit for bit, NaNs aside (there are none).
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&rows), bits(&piped_rows));
            assert_eq!(summary, piped);
            assert!(summary.solver.accepted_steps > 100);
        }
    }

    #[test]
    fn a_pipelined_run_that_diverges_stops_where_one_in_sequence_does() {
        let [(rows, e), (piped_rows, piped_e)] = in_sequence_and_pipelined(diverging_run);
        let (e, piped_e) = (e.unwrap_err(), piped_e.unwrap_err());
        assert!(matches!(e, Error::Solver(SolverError::Diverged { .. })), "{e}");
        assert_eq!(e.to_string(), piped_e.to_string());
        assert!(!rows.is_empty() && rows.len() < 501 * diverging_run().column_names().len());
        assert_eq!(rows.len(), piped_rows.len());
    }

    #[test]
    fn a_sample_reads_every_column_by_index_as_its_row_does() {
        let spec = crate::road::RoadSpec::Sine {
            amplitude: 0.02,
            wavelength: 6.0,
        };
        let config = RunConfig {
            duration: 0.5,
            ..RunConfig::default()
        };
        let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
        let sim = Simulation::new(&Vehicle::bmp1(), &road, config).unwrap();
        let names = sim.column_names();
        let mut row = Vec::new();
        sim.run(|s| {
            s.values_into(&mut row);
            assert_eq!(row.len(), names.len());
            for (c, v) in row.iter().enumerate() {
                assert_eq!(s.value(c).map(f64::to_bits), Some(v.to_bits()), "{}", names[c]);
            }
            assert_eq!(s.value(names.len()), None);
        })
        .unwrap();
    }

    /// The motion fields of a sample: what [`SampleBuilder::fill_motion`] promises.
    fn motion(s: &Sample) -> Vec<u64> {
        let mut v = vec![
            s.t,
            s.x,
            s.z_hull,
            s.pitch,
            s.vz_hull,
            s.vpitch,
            s.acc_hull,
            s.acc_pitch,
            s.acc_seat,
        ];
        v.extend(s.wheels.iter().map(|w| w.z_wheel));
        if let Some(r) = &s.roll {
            v.extend([r.roll, r.vroll, r.acc_roll, r.acc_seat_y]);
        }
        v.into_iter().map(f64::to_bits).collect()
    }

    /// A state off the equilibrium in every position and velocity, the hull's and the
    /// wheels', so that springs, dampers and the track all carry load changes.
    fn disturbed(mut y: Vec<f64>, positions: usize) -> Vec<f64> {
        use crate::math::PortableMath;
        for (k, v) in y.iter_mut().take(2 * positions).enumerate() {
            *v += if k < positions { 0.004 } else { 0.3 } * (1.0 + 0.37 * k as f64).psin();
        }
        y
    }

    /// The shock grid's samples without the tyres are the full samples' motion, bit for
    /// bit, for point contact with table dampers (the seed), radial contact with a track
    /// (the complete BMP-1) and the whole vehicle, so that skipping the tyres changes no
    /// shock figure.
    #[test]
    fn the_motion_without_the_tyres_is_the_full_samples() {
        let spec = crate::road::RoadSpec::Sine {
            amplitude: 0.03,
            wavelength: 6.0,
        };
        let (t, t_other) = (0.8, 1.3);
        for vehicle in [Vehicle::bmp1_seed(), Vehicle::bmp1()] {
            let road = RoadProfile::from_spec(&spec, 50.0).unwrap();
            let model = HalfVehicleModel::new(&vehicle, road, 5.0).unwrap();
            let eq = model.static_equilibrium().unwrap();
            let y = disturbed(model.rest_state(&eq), model.layout.positions());
            let full = SampleBuilder::new(&model).fill(&model, &eq, t, &y).clone();
            let mut builder = SampleBuilder::new(&model);
            builder.fill(&model, &eq, t_other, &model.rest_state(&eq));
            let light = builder.fill_motion(&model, &eq, t, &y);
            assert_eq!(motion(light), motion(&full), "{}", vehicle.name());
            let touching = full.wheels.iter().filter(|w| w.tire_force > 0.0).count();
            assert!(
                full.acc_seat.abs() > 0.1 && touching >= 4,
                "{} {touching}",
                full.acc_seat
            );
        }
        let road = crate::road::TrackPair::from_spec(
            &"left=sine:amplitude=0.03,wavelength=6;right=sine:amplitude=0.02,wavelength=4"
                .parse()
                .unwrap(),
            50.0,
        )
        .unwrap();
        let model = FullVehicleModel::new(&Vehicle::bmp1_full(), road, 5.0).unwrap();
        let eq = model.static_equilibrium().unwrap();
        let y = disturbed(model.rest_state(&eq), model.layout.positions());
        let full = SampleBuilder::for_full(&model)
            .fill_full(&model, &eq, t, &y)
            .clone();
        let mut builder = SampleBuilder::for_full(&model);
        builder.fill_full(&model, &eq, t_other, &model.rest_state(&eq));
        let light = builder.fill_full_motion(&model, &eq, t, &y);
        assert_eq!(motion(light), motion(&full));
        assert!(full.roll.unwrap().acc_roll.abs() > 0.01);
    }

    #[test]
    fn the_driven_model_at_the_run_speed_gives_the_runs_sample() {
        let spec = crate::road::RoadSpec::Sine {
            amplitude: 0.02,
            wavelength: 6.0,
        };
        let road = RoadProfile::from_spec(&spec, 50.0).unwrap();
        let model = HalfVehicleModel::new(&Vehicle::bmp1(), road, 5.0).unwrap();
        let eq = model.static_equilibrium().unwrap();
        let mut y = model.rest_state(&eq);
        y[crate::model::StateLayout::HULL] += 0.01;
        let t = 0.8;
        let own = SampleBuilder::new(&model).fill(&model, &eq, t, &y).clone();
        y.push(5.0 * t);
        let mut inputs = HeldInputs::new(model.layout.wheels);
        inputs.speed = 5.0;
        let driven = SampleBuilder::new(&model)
            .fill_driven(&model, &inputs, &eq, t, &y)
            .clone();
        assert_eq!(own, driven);
        assert!(own.wheels[0].road != 0.0 && own.track_tension.is_some());
    }
}
