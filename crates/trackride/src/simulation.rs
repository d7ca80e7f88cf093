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

use crate::comfort::{ComfortMeter, ComfortMetrics, Weighting};
use crate::error::{short_num as short, Error, Result};
use crate::model::{HalfVehicleModel, StaticEquilibrium, StationState};
use crate::road::RoadProfile;
use crate::solver::{Breakpoints, Integrator, OdeSystem, SolverSettings, SolverStats};

/// Rate at which the summary's figures sample the solution \[Hz\]: W_k spans 0.5–80 Hz, and
/// the comfort filters are exact at any rate, so 500 Hz resolves it with margin.
pub const STATISTICS_RATE_HZ: f64 = 500.0;

use crate::model::SMALL_ANGLE_LIMIT_RAD;

/// Share of the time off the ground beyond which a wheel's lift-off is reported.
pub const LIFT_OFF_WARNING_FRACTION: f64 = 0.05;
use crate::vehicle::{Contact, Vehicle};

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
                format!("{} m/s", self.speed),
                "a speed in (0, 360] km/h",
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 1e6) {
            return Err(Error::invalid(
                "duration",
                format!("{} s", self.duration),
                "a duration in (0, 1e6] s",
            ));
        }
        if !(self.dt_out.is_finite() && self.dt_out > 0.0 && self.dt_out <= self.duration) {
            return Err(Error::invalid(
                "dt_out",
                format!("{} s", self.dt_out),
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

/// Per-wheel quantities of one output sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WheelSample {
    /// Road input under the wheel after the contact filter \[m\].
    pub road: f64,
    /// Wheel height from static equilibrium \[m\], up positive.
    pub z_wheel: f64,
    /// Suspension deflection from static equilibrium \[m\], compression positive.
    pub susp_defl: f64,
    /// Spring force \[N\], compression positive (includes the static load).
    pub spring_force: f64,
    /// Damper force \[N\], rebound positive (0 where no damper).
    pub damper_force: f64,
    /// Tyre force \[N\], compression positive (0 when lifted off).
    pub tire_force: f64,
}

/// One output sample (DESIGN §3 columns). Displacements from static equilibrium.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// Distance travelled v·t \[m\].
    pub x: f64,
    /// Hull CG vertical displacement \[m\], up positive.
    pub z_hull: f64,
    /// Hull pitch \[rad\], nose-up positive.
    pub pitch: f64,
    /// Hull CG vertical velocity [m/s].
    pub vz_hull: f64,
    /// Pitch rate [rad/s].
    pub vpitch: f64,
    /// Hull CG vertical acceleration [m/s²].
    pub acc_hull: f64,
    /// Pitch acceleration [rad/s²].
    pub acc_pitch: f64,
    /// Seat vertical acceleration z_b'' + seat_x·phi'' [m/s²].
    pub acc_seat: f64,
    /// Per-wheel quantities, front first.
    pub wheels: Vec<WheelSample>,
    /// Track tension \[N\], if the vehicle has a track (the last column).
    pub track_tension: Option<f64>,
}

impl Sample {
    /// Column names of the time-series file, in order (the output contract).
    pub fn column_names(wheels: usize) -> Vec<String> {
        let mut c: Vec<String> = [
            "t",
            "x",
            "z_hull",
            "pitch",
            "vz_hull",
            "vpitch",
            "acc_hull",
            "acc_pitch",
            "acc_seat",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for i in 1..=wheels {
            for name in [
                "road",
                "z_wheel",
                "susp_defl",
                "spring_force",
                "damper_force",
                "tire_force",
            ] {
                c.push(format!("{name}_{i}"));
            }
        }
        c
    }

    /// Writes the values in [`Simulation::column_names`] order into `row` (cleared first).
    pub fn values_into(&self, row: &mut Vec<f64>) {
        row.clear();
        row.extend_from_slice(&[
            self.t,
            self.x,
            self.z_hull,
            self.pitch,
            self.vz_hull,
            self.vpitch,
            self.acc_hull,
            self.acc_pitch,
            self.acc_seat,
        ]);
        for w in &self.wheels {
            row.extend_from_slice(&[
                w.road,
                w.z_wheel,
                w.susp_defl,
                w.spring_force,
                w.damper_force,
                w.tire_force,
            ]);
        }
        if let Some(t) = self.track_tension {
            row.push(t);
        }
    }
}

/// RMS and peak (largest magnitude) of a signal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SignalStats {
    /// Root mean square over the samples.
    pub rms: f64,
    /// Largest |value|.
    pub peak: f64,
}

/// Per-wheel figures of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WheelStats {
    /// Largest compression beyond static \[m\] (≥ 0).
    pub peak_compression: f64,
    /// Largest extension beyond static \[m\] (≥ 0).
    pub peak_rebound: f64,
    /// Largest |deflection − static| \[m\].
    pub peak_travel: f64,
    /// Fraction of the time on the bump stop (beyond full bump).
    pub bump_stop_fraction: f64,
    /// Fraction of the time on the rebound stop (beyond the free position).
    pub rebound_stop_fraction: f64,
    /// Fraction of the time with the tyre off the ground.
    pub lift_off_fraction: f64,
    /// Largest tyre force \[N\].
    pub peak_tire_force: f64,
}

/// Ride comfort of a run: the seat's vertical acceleration through ISO 2631-1 W_k and
/// the NRMM absorbed-power filter, and the pitch acceleration through W_e.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RideComfort {
    /// Seat vertical (W_k): a_w [m/s²], crest factor, MTVV, VDV, absorbed power \[W\], label.
    #[serde(flatten)]
    pub seat: ComfortMetrics,
    /// Hull pitch acceleration (W_e): a_w [rad/s²], crest factor, MTVV, VDV.
    pub pitch: PitchComfort,
}

/// W_e-weighted figures of the pitch acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PitchComfort {
    /// Weighted RMS [rad/s²].
    pub a_w: f64,
    /// Peak over RMS of the weighted signal [-].
    pub crest_factor: f64,
    /// Largest 1 s running RMS [rad/s²].
    pub mtvv: f64,
    /// Vibration dose value [rad/s^1.75].
    pub vdv: f64,
}

/// A set of road-wheel stations (at most 64, as vehicles have), 1-based in its display and
/// serialised as a list; a bit set, so that a summary allocates the same whatever it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stations(u64);

impl Stations {
    /// The 1-based stations in the set, front first.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        (0..64).filter(|i| self.0 & (1 << i) != 0).map(|i| i + 1)
    }
    fn insert(&mut self, zero_based: usize) {
        self.0 |= 1 << zero_based;
    }
    fn is_empty(&self) -> bool {
        self.0 == 0
    }
}

impl Serialize for Stations {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl std::fmt::Display for Stations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, i) in self.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{i}")?;
        }
        Ok(())
    }
}

/// Where a run left the model's validity, for the summary to say so.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ValidityWarning {
    /// The pitch (from the free state) went beyond the small-angle limit.
    LargePitch {
        /// Largest |pitch| \[rad\].
        peak_rad: f64,
        /// The limit \[rad\].
        limit_rad: f64,
    },
    /// Stations reached their bump stops (the buffers) at some time.
    BumpStop {
        /// The stations.
        wheels: Stations,
        /// Largest fraction of the time on the stop.
        largest_fraction: f64,
    },
    /// Tyres were off the ground for more than the warning share of the time.
    LiftOff {
        /// The stations.
        wheels: Stations,
        /// Largest fraction of the time off the ground.
        largest_fraction: f64,
    },
}

impl std::fmt::Display for ValidityWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ValidityWarning::LargePitch { peak_rad, limit_rad } => write!(
                f,
                "pitch reached {peak_rad:.3} rad, beyond the small-angle limit of {limit_rad} rad: the model's kinematics no longer hold"
            ),
            ValidityWarning::BumpStop {
                wheels,
                largest_fraction,
            } => write!(
                f,
                "wheels {} reached the bump stop (up to {:.1}% of the time): the buffers carry the load there",
                wheels,
                largest_fraction * 100.0
            ),
            ValidityWarning::LiftOff {
                wheels,
                largest_fraction,
            } => write!(
                f,
                "wheels {} were off the ground more than {:.0}% of the time (up to {:.1}%): the hull is riding on fewer wheels than it has",
                wheels,
                LIFT_OFF_WARNING_FRACTION * 100.0,
                largest_fraction * 100.0
            ),
        }
    }
}

/// Refuses a tabulated road shorter than the front wheel's `travel` \[m\]: it holds its
/// last height beyond its end, so a run past it would drive on level ground without
/// saying so. `name` (e.g. the road's spec) is shown after the length.
pub(crate) fn check_coverage(road: &RoadProfile, travel: f64, name: &str) -> Result<()> {
    if road.extent().is_some() && road.length() < travel {
        let name = if name.is_empty() {
            String::new()
        } else {
            format!(" ({name})")
        };
        return Err(Error::invalid(
            "road.length",
            format!("{} m{name}", short(road.length())),
            format!(
                "a road covering the front wheel's travel, X up to {} m (speed × duration): \
                 a longer road or a shorter run",
                short(travel)
            ),
        ));
    }
    Ok(())
}

/// Figures of a whole run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RunSummary {
    /// Output samples taken.
    pub samples: u64,
    /// Samples the figures below come from, at [`STATISTICS_RATE_HZ`].
    pub statistics_samples: u64,
    /// Hull bounce z_hull \[m\].
    pub z_hull: SignalStats,
    /// Hull pitch \[rad\].
    pub pitch: SignalStats,
    /// Seat vertical acceleration [m/s²] (unweighted).
    pub acc_seat: SignalStats,
    /// Per wheel, front first.
    pub wheels: Vec<WheelStats>,
    /// Mean over the wheels of the lift-off fraction.
    pub mean_lift_off_fraction: f64,
    /// Ride comfort (absent for runs of fewer than 2 samples).
    pub comfort: Option<RideComfort>,
    /// Integrator counters.
    pub solver: SolverStats,
    /// Where the run left the model's validity.
    pub warnings: Vec<ValidityWarning>,
}

struct Accumulator {
    n: u64,
    sum_sq: [f64; 3],
    peak: [f64; 3],
    /// Largest |pitch| from the free state \[rad\].
    peak_pitch_absolute: f64,
    wheels: Vec<WheelStats>,
    /// Comfort figures of the seat (W_k) and pitch (W_e) accelerations, streamed so that
    /// no signal history is kept.
    seat: Option<ComfortMeter>,
    pitch: Option<ComfortMeter>,
}

impl Accumulator {
    /// An empty accumulator for `wheels` stations sampled every `dt` \[s\].
    fn new(wheels: usize, dt: f64) -> Accumulator {
        Accumulator {
            n: 0,
            sum_sq: [0.0; 3],
            peak: [0.0; 3],
            peak_pitch_absolute: 0.0,
            wheels: vec![WheelStats::default(); wheels],
            seat: ComfortMeter::new(dt, Weighting::Wk).ok(),
            pitch: ComfortMeter::new(dt, Weighting::We).ok(),
        }
    }

    fn add(&mut self, s: &Sample, bump: f64, rebound: f64, static_defl: &[f64], static_pitch: f64) {
        self.n += 1;
        self.peak_pitch_absolute = self.peak_pitch_absolute.max((s.pitch + static_pitch).abs());
        if let (Some(seat), Some(pitch)) = (&mut self.seat, &mut self.pitch) {
            seat.push(s.acc_seat);
            pitch.push(s.acc_pitch);
        }
        for (k, v) in [s.z_hull, s.pitch, s.acc_seat].into_iter().enumerate() {
            self.sum_sq[k] += v * v;
            self.peak[k] = self.peak[k].max(v.abs());
        }
        for ((w, st), d0) in s.wheels.iter().zip(self.wheels.iter_mut()).zip(static_defl) {
            st.peak_compression = st.peak_compression.max(w.susp_defl);
            st.peak_rebound = st.peak_rebound.max(-w.susp_defl);
            let absolute = w.susp_defl + d0;
            if absolute > bump {
                st.bump_stop_fraction += 1.0;
            }
            if absolute < rebound {
                st.rebound_stop_fraction += 1.0;
            }
            if w.tire_force <= 0.0 {
                st.lift_off_fraction += 1.0;
            }
            st.peak_tire_force = st.peak_tire_force.max(w.tire_force);
        }
    }

    fn comfort(&self) -> Option<RideComfort> {
        let seat = self.seat.as_ref()?.finish().ok()?;
        let p = self.pitch.as_ref()?.finish().ok()?;
        Some(RideComfort {
            seat,
            pitch: PitchComfort {
                a_w: p.a_w,
                crest_factor: p.crest_factor,
                mtvv: p.mtvv,
                vdv: p.vdv,
            },
        })
    }

    fn finish(mut self, solver: SolverStats) -> RunSummary {
        let comfort = self.comfort();
        let n = self.n.max(1) as f64;
        let stats = |k: usize| SignalStats {
            rms: (self.sum_sq[k] / n).sqrt(),
            peak: self.peak[k],
        };
        for w in &mut self.wheels {
            w.peak_travel = w.peak_compression.max(w.peak_rebound);
            w.bump_stop_fraction /= n;
            w.rebound_stop_fraction /= n;
            w.lift_off_fraction /= n;
        }
        let mean_lift =
            self.wheels.iter().map(|w| w.lift_off_fraction).sum::<f64>() / self.wheels.len().max(1) as f64;
        // Room for every kind, so that the summary allocates the same whatever it holds.
        let mut warnings = Vec::with_capacity(3);
        if self.peak_pitch_absolute > SMALL_ANGLE_LIMIT_RAD {
            warnings.push(ValidityWarning::LargePitch {
                peak_rad: self.peak_pitch_absolute,
                limit_rad: SMALL_ANGLE_LIMIT_RAD,
            });
        }
        let stations = |pick: &dyn Fn(&WheelStats) -> f64, above: f64| {
            let mut wheels = Stations::default();
            for (i, w) in self.wheels.iter().enumerate() {
                if pick(w) > above {
                    wheels.insert(i);
                }
            }
            let largest = self.wheels.iter().map(pick).fold(0.0, f64::max);
            (wheels, largest)
        };
        let (wheels, largest_fraction) = stations(&|w| w.bump_stop_fraction, 0.0);
        if !wheels.is_empty() {
            warnings.push(ValidityWarning::BumpStop {
                wheels,
                largest_fraction,
            });
        }
        let (wheels, largest_fraction) = stations(&|w| w.lift_off_fraction, LIFT_OFF_WARNING_FRACTION);
        if !wheels.is_empty() {
            warnings.push(ValidityWarning::LiftOff {
                wheels,
                largest_fraction,
            });
        }
        RunSummary {
            samples: 0,
            statistics_samples: self.n,
            warnings,
            z_hull: stats(0),
            pitch: stats(1),
            acc_seat: stats(2),
            mean_lift_off_fraction: mean_lift,
            wheels: self.wheels,
            comfort,
            solver,
        }
    }
}

/// Times \[s\] at which some wheel crosses a node of a grid road: the input's slope
/// jumps there, and stopping on them spares the error control from rejecting the steps
/// that straddle them. Wheels a whole number of nodes apart cross together, so only the
/// distinct phases are kept and the times are generated on demand: memory does not
/// grow with the run's length.
#[derive(Debug, Clone, PartialEq)]
struct GridCrossings {
    /// Time between two nodes under one wheel, dx/v \[s\].
    period: f64,
    /// Distinct crossing phases in [0, 1) of a period.
    phases: Vec<f64>,
}

impl GridCrossings {
    fn new(x0: f64, dx: f64, x: &[f64], speed: f64) -> GridCrossings {
        let mut phases: Vec<f64> = x
            .iter()
            .map(|xi| ((x0 - (xi - x[0])) / dx).rem_euclid(1.0))
            .collect();
        phases.sort_by(f64::total_cmp);
        phases.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        if phases.len() > 1 && phases[phases.len() - 1] - phases[0] > 1.0 - 1e-6 {
            phases.pop();
        }
        GridCrossings {
            period: dx / speed,
            phases,
        }
    }

    fn next_after(&self, t: f64) -> Option<f64> {
        self.phases
            .iter()
            .map(|&ph| {
                let mut m = (t / self.period - ph).floor() + 1.0;
                let mut cand = (ph + m) * self.period;
                while cand <= t {
                    m += 1.0;
                    cand = (ph + m) * self.period;
                }
                cand
            })
            .min_by(f64::total_cmp)
    }
}

/// Every breakpoint of a run: obstacle edges under each wheel, and grid-node crossings.
#[derive(Debug, Clone, PartialEq)]
struct RunBreakpoints {
    listed: Vec<f64>,
    grid: Option<GridCrossings>,
    /// Whether f jumps at a grid-node crossing: with tyre damping the road rate, the
    /// segment's slope, does.
    grid_jumps: bool,
}

impl Breakpoints for RunBreakpoints {
    fn next_after(&self, t: f64) -> Option<f64> {
        let a = self.listed.next_after(t);
        let b = self.grid.as_ref().and_then(|g| g.next_after(t));
        match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Grid-node crossings are kinks: the interpolated height is continuous there, so f
    /// is too, unless a tyre damper sees the slope. Listed edges may be steps, where the
    /// height jumps.
    fn jumps_at(&self, t: f64) -> bool {
        self.grid_jumps || self.listed.binary_search_by(|b| b.total_cmp(&t)).is_ok()
    }
}

/// A prepared run: model, equilibrium and settings.
#[derive(Debug, Clone)]
pub struct Simulation {
    model: HalfVehicleModel,
    config: RunConfig,
    equilibrium: StaticEquilibrium,
    breakpoints: RunBreakpoints,
}

impl Simulation {
    /// Prepares a run of `vehicle` over `road` (which must cover [0, config.road_length()]).
    /// Applies the contact filter and solves the static equilibrium.
    pub fn new(vehicle: &Vehicle, road: &RoadProfile, config: RunConfig) -> Result<Simulation> {
        config.validate()?;
        check_coverage(road, config.speed * config.duration, "")?;
        let x = &vehicle.road_wheels.x;
        // Only a point contact meets a road's edges at once; the envelope and the radial
        // springs take them over their arc.
        let road_breaks = match vehicle.road_wheels.contact {
            Contact::Point => road.breakpoints(),
            _ => Vec::new(),
        };
        let model = HalfVehicleModel::new(vehicle, road.clone(), config.speed)?;
        model.check_time_scales()?;
        let equilibrium = model.static_equilibrium()?;
        if let crate::solver::Method::Rk4 { dt } = config.solver.method {
            check_rk4_step(&model, &equilibrium, dt)?;
        }
        let mut listed: Vec<f64> = road_breaks
            .iter()
            .flat_map(|xb| (0..x.len()).map(move |i| (xb - (x[i] - x[0])) / config.speed))
            .filter(|t| *t > 0.0 && *t < config.duration)
            .collect();
        listed.sort_by(f64::total_cmp);
        listed.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * config.dt_out);
        // Under exact radial contact every spring crosses the grid's nodes at its own time.
        let grid = match vehicle.road_wheels.contact {
            Contact::RadialExact => None,
            _ => model
                .input()
                .grid()
                .map(|(x0, dx)| GridCrossings::new(x0, dx, x, config.speed)),
        };
        let breakpoints = RunBreakpoints {
            listed,
            grid,
            grid_jumps: vehicle.road_wheels.tire_damping > 0.0,
        };
        Ok(Simulation {
            model,
            config,
            equilibrium,
            breakpoints,
        })
    }

    /// The model being integrated.
    pub fn model(&self) -> &HalfVehicleModel {
        &self.model
    }
    /// The static equilibrium the run starts from.
    pub fn equilibrium(&self) -> &StaticEquilibrium {
        &self.equilibrium
    }
    /// The run settings.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// Runs from rest in equilibrium, streaming every output sample to `observer`.
    pub fn run<F: FnMut(&Sample)>(&self, observer: F) -> Result<RunSummary> {
        let y0 = self.model.rest_state(&self.equilibrium);
        self.run_from(&y0, observer)
    }

    /// Runs from an arbitrary initial state (absolute, from the free state); outputs
    /// are still measured from the static equilibrium.
    pub fn run_from<F: FnMut(&Sample)>(&self, y0: &[f64], mut observer: F) -> Result<RunSummary> {
        let m = &self.model;
        let n = m.layout.wheels;
        let p = m.layout.positions();
        let eq = &self.equilibrium;
        let mut integrator = Integrator::new(self.config.solver, m.dim());
        let mut dy = vec![0.0; m.dim()];
        let mut stations = vec![StationState::default(); n];
        let mut sample = Sample {
            wheels: vec![WheelSample::default(); n],
            track_tension: m.track_belt().map(|_| 0.0),
            ..Sample::default()
        };
        let statistics_dt = 1.0 / STATISTICS_RATE_HZ;
        let mut acc = Accumulator::new(n, statistics_dt);
        let bump = m.spring().bump_stop_deflection();
        let rebound = m.spring().rebound_stop_deflection();
        let mut outputs = 0;
        let mut failure = None;
        let stats = integrator.integrate_on_grids(
            m,
            0.0..=self.config.duration,
            y0,
            &[self.config.dt_out, statistics_dt],
            &self.breakpoints,
            |t, y, on| {
                let belt = m.rhs_with_stations(t, y, &mut dy, &mut stations);
                sample.t = t;
                sample.x = m.speed() * t;
                let state = m.layout.view(y);
                sample.z_hull = state.z_hull() - eq.z_hull;
                sample.pitch = state.pitch() - eq.pitch;
                sample.vz_hull = state.vz_hull();
                sample.vpitch = state.vpitch();
                sample.acc_hull = dy[p];
                sample.acc_pitch = dy[p + 1];
                sample.acc_seat = m.seat_acceleration(&dy);
                for (i, (w, s)) in sample.wheels.iter_mut().zip(&stations).enumerate() {
                    *w = WheelSample {
                        road: s.road,
                        z_wheel: state.z_wheels()[i] - eq.z_wheel[i],
                        susp_defl: s.deflection - eq.susp_defl[i],
                        spring_force: s.spring_force,
                        damper_force: s.damper_force,
                        tire_force: s.tire_force,
                    };
                }
                if let (Some(tension), Some(load)) = (&mut sample.track_tension, belt) {
                    *tension = load.tension;
                }
                if on.second {
                    if let Some((state, value, bound)) = diverged(&sample) {
                        failure = Some(Error::Diverged {
                            time: t,
                            state,
                            value,
                            bound,
                        });
                        return ControlFlow::Break(());
                    }
                    acc.add(&sample, bump, rebound, &eq.susp_defl, eq.pitch);
                }
                if on.first {
                    outputs += 1;
                    observer(&sample);
                }
                ControlFlow::Continue(())
            },
        );
        let stats = stats?;
        if let Some(e) = failure {
            return Err(e);
        }
        let mut summary = acc.finish(stats);
        summary.samples = outputs;
        Ok(summary)
    }

    /// Column names of this run's time series: [`Sample::column_names`], then
    /// `track_tension` if the vehicle has a track.
    pub fn column_names(&self) -> Vec<String> {
        let mut c = Sample::column_names(self.model.layout.wheels);
        if self.model.track_belt().is_some() {
            c.push("track_tension".into());
        }
        c
    }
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
    sample
        .wheels
        .iter()
        .position(|w| beyond(w.z_wheel, DIVERGED_DISPLACEMENT_M))
        .map(|i| {
            (
                format!("z_wheel_{}", i + 1),
                sample.wheels[i].z_wheel,
                DIVERGED_DISPLACEMENT_M,
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_with(overrides: &[&str]) -> Vehicle {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Vehicle::bmp1_seed().with_overrides(&o).unwrap()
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
        let Error::InvalidValue { key, allowed, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!(key, "solver.dt");
        // The limit is the RK4 stability bound of the fastest (wheel-hop) mode, 2.6–2.9/|λ|.
        let limit: f64 = allowed
            .split_whitespace()
            .find_map(|w| w.parse().ok())
            .unwrap_or_else(|| panic!("{allowed}"));
        assert!(limit > 0.015 && limit < 0.025, "{allowed}");
        Simulation::new(&Vehicle::bmp1(), &road, config(0.9 * limit)).unwrap();
        assert!(Simulation::new(&Vehicle::bmp1(), &road, config(1.1 * limit)).is_err());
    }

    #[test]
    fn a_run_that_diverges_stops_with_when_and_which_state() {
        // Stable at rest, but a bump stop of 1e9 N/m is a mode far beyond the step's reach
        // once a wheel hits it.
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
        let e = Simulation::new(&vehicle, &road, config)
            .unwrap()
            .run(|_| {})
            .unwrap_err();
        let Error::Diverged {
            time, value, bound, ..
        } = &e
        else {
            panic!("{e}")
        };
        assert!(*time > 0.0 && *time < 5.0 && value.abs() > *bound, "{e}");
        assert!(!e.is_input_error());
    }

    #[test]
    fn grid_crossings_enumerate_every_node_once_in_order() {
        // Wheels 0.7 m apart on a 0.02 m grid share one phase; a wheel 0.01 m off adds one.
        let x = [1.6, 0.9, 0.2, 0.19];
        let g = GridCrossings::new(0.0, 0.02, &x, 5.0);
        assert_eq!(g.phases.len(), 2);
        let (mut t, mut times) = (0.0, Vec::new());
        while let Some(next) = g.next_after(t) {
            if next > 0.1 {
                break;
            }
            assert!(next > t);
            times.push(next);
            t = next;
        }
        // Nodes every 4 ms under the front wheel, shifted by 2 ms for the odd wheel.
        assert_eq!(times.len(), 50);
        for (k, t) in times.iter().enumerate() {
            assert!((t - 0.002 * (k + 1) as f64).abs() < 1e-12, "{k}: {t}");
        }
    }
}
