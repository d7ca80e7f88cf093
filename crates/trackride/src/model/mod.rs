//! The half-vehicle model of DESIGN §1: state layout, right-hand side, static
//! equilibrium and mechanical energy.
//!
//! Beyond the seed (DESIGN §1.4): tyre damping (Kelvin–Voigt, never pulling), the
//! radial-spring wheel/track–terrain contact of [`crate::contact`] and the track's
//! ground run of [`crate::track`]. A vehicle without those keys takes exactly the
//! seed's arithmetic.
//!
//! State vector `[z_b, phi, z_w[1..n], z_b', phi', z_w'[1..n], internal..]`, positions
//! measured from the free state (springs unloaded, tyres just touching flat ground), up
//! positive, pitch nose-up positive. Internal states (the series-spring deflection of
//! each frequency-dependent damper, extension positive) follow the mechanical ones.

use std::sync::Arc;

use crate::contact::{
    effective_ground, effective_ground_on_demand, road_pieces, ContactTerrain, LevelGround, LevelTerrain,
    Piece, RadialContact,
};
use crate::damper::{Damper, SeriesDamper, ShockAbsorber};
use crate::error::{Error, Result};
use crate::linalg;
use crate::road::{HermiteTable, RoadCeiling, RoadProfile, TrackPosition, WheelTrack};
use crate::solver::{OdeSystem, Smoothness};
use crate::suspension::Spring;
use crate::track::{BeltLoad, TrackBelt};
use crate::vehicle::{Contact, Vehicle};

mod full;
mod ground_cache;
mod inputs;
mod layout;
mod statics;
mod time_scales;

pub use crate::error::StaticsError;
pub(crate) use full::seat_lateral_acceleration;
pub use full::{side_index, side_letter, FullLayout, FullStaticEquilibrium, FullVehicleModel};
pub use ground_cache::{GroundCache, GROUND_CACHE_CAPACITY};
use inputs::{level_inputs, GivenInputs, RoadInputs, RoadUnder, WheelInputs};
pub use inputs::{DrivenFullModel, DrivenModel, HeldInputs};
pub use layout::{StateLayout, StateView};
pub use statics::{StaticEquilibrium, SMALL_ANGLE_LIMIT_RAD};
use time_scales::check_time_scales;
pub use time_scales::MAX_RATE_PER_S;

/// Gravitational acceleration [m/s²].
pub const GRAVITY: f64 = 9.81;

/// Forces and inputs at one wheel station at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StationState {
    /// Road input under the wheel after the contact filter \[m\].
    pub road: f64,
    /// Suspension deflection from the free state, compression positive \[m\].
    pub deflection: f64,
    /// Spring force, compression positive \[N\].
    pub spring_force: f64,
    /// Damper force, rebound positive \[N\] (0 without a damper).
    pub damper_force: f64,
    /// Tyre force, compression positive, ≥ 0 \[N\].
    pub tire_force: f64,
}
/// Effective ground solved ahead of the front wheel (at X = 0 at t = 0) as a model is
/// built [`GroundSupply::OnDemand`] \[m\], on every core: the static equilibrium reads
/// the ground under the wheels, and this lead covers the pipelined run's start, while
/// its second thread starts and solves its first stretches. Measured over 25 runs each:
/// with 8 m the integrator never had to solve a stretch itself; with 4 m it did in
/// about half the runs, waiting 0.4 ms each time, as much as the shorter set-up saved.
const GROUND_HEAD_START_M: f64 = 8.0;

/// Where a model's effective ground comes from.
#[derive(Debug, Clone, Copy)]
pub(crate) enum GroundSupply<'a> {
    /// Solved in full as the model is built, on every core.
    Now,
    /// From a study's cache, solved in full there when it is missed.
    Cache(&'a GroundCache),
    /// Solved stretch by stretch as the model first reads it, or as a thread with time
    /// to spare advances it ([`HalfVehicleModel::ground_table`]): the same bits.
    OnDemand,
}

/// How the tyre meets the ground.
#[derive(Debug, Clone)]
enum TireContact {
    /// Point contact under the wheel centre (also behind the envelope filter).
    Point,
    /// Radial springs on the road's effective ground (read directly, `None` on a level
    /// road): the level-ground characteristic.
    Radial(Box<(LevelGround, Option<Arc<HermiteTable>>)>),
    /// Radial springs integrated over the terrain at every evaluation, and the road's
    /// height bound for skipping the springs that cannot touch.
    RadialExact(Box<(RadialContact, RoadCeiling)>),
}
/// What damps a wheel station, carrying its own damper: a station cannot be of one kind
/// while the damper is of another.
#[derive(Debug, Clone)]
enum StationDamper {
    None,
    Static(Damper),
    Series {
        damper: SeriesDamper,
        /// Index of the damper's deflection among the side's internal states.
        internal: usize,
    },
}

/// The hull's motion where one side's stations meet it: the height \[m\] of the side's
/// hull line above the CG's x (z_b for the half model, z_b + y·ψ on a side at y of the
/// whole vehicle), the pitch φ \[rad\], nose-up positive, and their rates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HullMotion {
    pub(crate) z: f64,
    pub(crate) pitch: f64,
    pub(crate) vz: f64,
    pub(crate) vpitch: f64,
}

impl HullMotion {
    /// The half model's hull motion in its state.
    #[inline(always)]
    fn of(state: &layout::StateView<'_>) -> HullMotion {
        HullMotion {
            z: state.z_hull(),
            pitch: state.pitch(),
            vz: state.vz_hull(),
            vpitch: state.vpitch(),
        }
    }
}

/// What one side's struts and track put on the hull: the vertical force \[N\], up
/// positive, its moment about the CG's lateral axis \[N·m\], nose-up positive, and the
/// track's load, if the side has a track.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SideLoad {
    pub(crate) force: f64,
    pub(crate) moment: f64,
    pub(crate) belt: Option<BeltLoad>,
}

/// One side's states: wheel heights \[m\] and velocities [m/s], front first, and the
/// dampers' internal states.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SideState<'a> {
    pub(crate) z_wheel: &'a [f64],
    pub(crate) v_wheel: &'a [f64],
    pub(crate) internal: &'a [f64],
}

/// Where one side's derivatives go: the wheels' dz/dt and dv/dt, the internal states'.
pub(crate) struct SideRates<'a> {
    pub(crate) d_wheel: &'a mut [f64],
    pub(crate) d_wheel_velocity: &'a mut [f64],
    pub(crate) d_internal: &'a mut [f64],
}

/// Which of a station's coordinates a [`Kink`] follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum KinkCoordinate {
    /// The piston velocity [m/s], rebound positive: a static damper's knots.
    PistonVelocity,
    /// The spring deflection δ \[m\], compression positive: the spring's stops.
    Deflection,
}

/// A coordinate of one station's motion at whose knots the station's force stays
/// continuous but its slope jumps; the integrator ends its steps there
/// ([`OdeSystem::kink_coordinates`]).
#[derive(Debug, Clone, PartialEq)]
struct Kink {
    /// Station, 0-based from the front.
    station: usize,
    coordinate: KinkCoordinate,
    /// Increasing, in the coordinate's units.
    knots: Vec<f64>,
}

/// The kinks of a side's stations: the knots of a linearly interpolated damper table
/// (the force's slope jumps at each), the bilinear damper's zero, the torsion bar's
/// free position and full bump (the stops). A monotone cubic table is smooth in slope,
/// a linear damper and a linear spring have no kinks, and a series damper's force
/// follows its own internal state.
fn station_kinks(spring: &Spring, dampers: &[StationDamper]) -> Vec<Kink> {
    let mut kinks = Vec::new();
    for (station, damper) in dampers.iter().enumerate() {
        let knots = match damper {
            StationDamper::Static(Damper::Table { velocity, .. }) => velocity.clone(),
            StationDamper::Static(Damper::Bilinear { compression, rebound }) if compression != rebound => {
                vec![0.0]
            }
            _ => continue,
        };
        kinks.push(Kink {
            station,
            coordinate: KinkCoordinate::PistonVelocity,
            knots,
        });
    }
    if let Spring::TorsionBar(bar) = spring {
        for station in 0..dampers.len() {
            kinks.push(Kink {
                station,
                coordinate: KinkCoordinate::Deflection,
                knots: vec![0.0, bar.full_travel],
            });
        }
    }
    kinks
}

/// The half-vehicle model ready to integrate at a given speed over a given road.
#[derive(Debug, Clone)]
pub struct HalfVehicleModel {
    /// State layout.
    pub layout: StateLayout,
    hull_mass: f64,
    pitch_inertia: f64,
    /// 1/m_b, 1/J_y, 1/m_w: the right-hand side multiplies instead of dividing.
    inv_hull_mass: f64,
    inv_pitch_inertia: f64,
    inv_wheel_mass: f64,
    seat_x: f64,
    x: Vec<f64>,
    wheel_mass: f64,
    tire_stiffness: f64,
    /// Tyre damping c_t [N·s/m] (0: the seed's undamped tyre).
    tire_damping: f64,
    contact: TireContact,
    /// The track's ground run, if the vehicle has a track.
    belt: Option<TrackBelt>,
    spring: Spring,
    /// Per station: no damper, a static one, or a series one with its internal state index.
    station_damper: Vec<StationDamper>,
    ratio: f64,
    /// Road input seen by the wheels (already contact-filtered), at the wheels' ground
    /// offsets behind the front wheel, x[i] − x[0] (≤ 0).
    track: WheelTrack,
    speed: f64,
    /// Why a time integration of this model would not end in bounded time, if it would
    /// not (a linear analysis of it still may).
    too_fast: Option<Error>,
    /// How smooth the road input is between its breakpoints, as the wheels read it.
    smoothness: Smoothness,
    /// The stations' kinks, which the integrator ends its steps on.
    kinks: Vec<Kink>,
}

impl HalfVehicleModel {
    /// Builds the model of `vehicle` on `road` at `speed` [m/s], with the vehicle's
    /// contact filter applied over the road's [`RoadProfile::length`]: the rigid disc's
    /// envelope (`envelope`) or the radial springs' effective ground (`radial`, except on
    /// discrete obstacles ([`RoadProfile::is_obstacle_course`]), where the springs are
    /// integrated exactly at every evaluation, as with `radial-exact`).
    ///
    /// With a track, the static equilibrium is solved here: it fixes the idler and
    /// sprocket to the hull and gives the run's static length.
    ///
    /// The vehicle is valid (it exists no other way) and is not checked again: the
    /// errors are a whole vehicle's (`hull.track_width`: see [`FullVehicleModel`]) and those of the model's numerics on this road at this speed (a contact
    /// patch the tyres cannot carry, the effective ground, the track's equilibrium).
    pub fn new(vehicle: &Vehicle, road: RoadProfile, speed: f64) -> Result<Self> {
        HalfVehicleModel::build(vehicle, road, speed, GroundSupply::Now)
    }

    /// As [`HalfVehicleModel::new`], the effective ground taken from `grounds` if an
    /// earlier model of the same road and tyre put it there (else computed and kept):
    /// the same model to the bit, built without filtering the road again.
    ///
    /// # Errors
    /// As [`HalfVehicleModel::new`].
    pub fn with_grounds(
        vehicle: &Vehicle,
        road: RoadProfile,
        speed: f64,
        grounds: &GroundCache,
    ) -> Result<Self> {
        HalfVehicleModel::build(vehicle, road, speed, GroundSupply::Cache(grounds))
    }

    /// The effective ground's table, when the tyres read one (radial contact off a
    /// level road): a run that built the model [`GroundSupply::OnDemand`] completes it,
    /// or advances it beside the integrator.
    pub(crate) fn ground_table(&self) -> Option<&HermiteTable> {
        match &self.contact {
            TireContact::Radial(rc) => rc.1.as_deref(),
            _ => None,
        }
    }

    pub(crate) fn build(
        vehicle: &Vehicle,
        road: RoadProfile,
        speed: f64,
        grounds: GroundSupply,
    ) -> Result<Self> {
        if let Some(whole) = vehicle.hull().whole() {
            // Its hull.mass is the whole vehicle's: as one side it would carry twice its load.
            return Err(Error::invalid(
                "hull.track_width",
                format!("{} m", crate::error::short_num(whole.track_width)),
                "a half vehicle (no hull.track_width): this model is one side; the whole vehicle \
                 runs in a simulation (Simulation::on_tracks, `trackride simulate`), or take one \
                 side's half vehicle (Vehicle::sides)",
            ));
        }
        let wheels = vehicle.road_wheels();
        let x = wheels.x.clone();
        let n = x.len();
        let ground_offset = x.iter().map(|xi| xi - x[0]).collect();
        let dampers = vehicle.shock_absorber();
        let absorber = dampers.absorber();
        let mut station_damper = vec![StationDamper::None; n];
        let mut internal = 0;
        for i in dampers.wheels().iter_zero_based() {
            station_damper[i] = match absorber {
                ShockAbsorber::Static(d) => StationDamper::Static(d.clone()),
                ShockAbsorber::Series(sd) => {
                    internal += 1;
                    StationDamper::Series {
                        damper: sd.clone(),
                        internal: internal - 1,
                    }
                }
            };
        }
        let radius = wheels.contact_radius(vehicle.track());
        // The filtered input must reach from behind the rear wheel's start to beyond the
        // road's end.
        let (x_start, x_end) = (x[n - 1] - x[0] - radius - 1.0, road.length() + radius);
        // One tyre for all stations, calibrated at the mean static wheel load (the
        // track's forces are internal, so it is the weight shared equally).
        let hull = vehicle.hull();
        let mean_load = (hull.mass / n as f64 + wheels.mass) * GRAVITY;
        if wheels.contact != Contact::Point && mean_load / wheels.tire_stiffness >= 0.5 * radius {
            let short = crate::error::short_num;
            return Err(Error::invalid(
                "road_wheels.tire_stiffness",
                short(wheels.tire_stiffness),
                format!(
                    "at least {} N/m for the mean wheel load of {} N (hull.mass = {} kg): softer, the \
                     tyres sink {} m, beyond half the contact radius of {} m",
                    short(2.0 * mean_load / radius),
                    short(mean_load),
                    short(hull.mass),
                    short(mean_load / wheels.tire_stiffness),
                    short(radius)
                ),
            ));
        }
        let radial = || {
            RadialContact::calibrated(
                radius,
                wheels.contact_arc_rad(),
                wheels.tire_stiffness,
                wheels.tire_damping,
                mean_load,
            )
        };
        let source = road.smoothness();
        let (input, contact) = match wheels.contact {
            Contact::Point => (road, TireContact::Point),
            Contact::Envelope if road.is_flat() => (road, TireContact::Point),
            Contact::Envelope => {
                // Fine enough that the disc's shape, not the grid, sets the rise (R/40 ≤ 9 mm).
                let dx = (radius / 40.0).min(0.005);
                (road.envelope(radius, x_start, x_end, dx), TireContact::Point)
            }
            // Over discrete obstacles the effective ground misses the tyre forces (by 80 %
            // of their range over a 100 mm step at 20 km/h): there the springs are
            // integrated at every evaluation, which costs little on a few exact pieces.
            Contact::Radial if !road.is_obstacle_course() => {
                let level = LevelGround::calibrated(
                    radius,
                    wheels.contact_arc_rad(),
                    wheels.tire_stiffness,
                    wheels.tire_damping,
                    mean_load,
                )?;
                // A tenth of the radius, a quarter of the static patch's length: the
                // effective ground, an average over the patch, is smooth on it (the
                // summary's figures move by 0.1 % between R/10 and R/40), and the cubic
                // spline through it is C².
                let dx = radius / 10.0;
                let ground = match grounds {
                    GroundSupply::Now => effective_ground(&radial()?, &road, x_start, x_end, dx)?,
                    GroundSupply::Cache(cache) => {
                        (*cache.effective_ground(&radial()?, &road, x_start, x_end, dx)?).clone()
                    }
                    GroundSupply::OnDemand => {
                        let ground = effective_ground_on_demand(&radial()?, &road, x_start, x_end, dx);
                        if let Some(table) = ground.hermite_table() {
                            table.fill_through(GROUND_HEAD_START_M, crate::math::cores())?;
                        }
                        ground
                    }
                };
                let table = ground.hermite_table();
                (ground, TireContact::Radial(Box::new((level, table))))
            }
            Contact::Radial | Contact::RadialExact => {
                let contact = radial()?;
                let ceiling = road.ceiling(contact.reach());
                (road, TireContact::RadialExact(Box::new((contact, ceiling))))
            }
        };
        // The tyre forces are as smooth as the ground the wheels read, and no smoother
        // than a spline where the springs' patch is integrated over the road.
        let smoothness = source.min(input.smoothness()).min(match contact {
            TireContact::Point => Smoothness::Analytic,
            TireContact::Radial(_) | TireContact::RadialExact(_) => Smoothness::Spline,
        });
        let spring = vehicle.spring().clone();
        let tyre_rates = match &contact {
            TireContact::Point => (wheels.tire_stiffness, wheels.tire_damping),
            TireContact::Radial(rc) => rc.0.largest_rates(),
            TireContact::RadialExact(rc) => rc.0.largest_rates(),
        };
        let damper_slope = (!dampers.wheels().is_empty()).then(|| match absorber {
            ShockAbsorber::Static(d) => d.largest_slope(),
            ShockAbsorber::Series(sd) => sd.valve.largest_slope(),
        });
        let too_fast = check_time_scales(vehicle, tyre_rates, &spring, damper_slope).err();
        let mut model = HalfVehicleModel {
            too_fast,
            layout: StateLayout { wheels: n, internal },
            hull_mass: hull.mass,
            pitch_inertia: hull.pitch_inertia,
            inv_hull_mass: 1.0 / hull.mass,
            inv_pitch_inertia: 1.0 / hull.pitch_inertia,
            inv_wheel_mass: 1.0 / wheels.mass,
            seat_x: hull.seat_x,
            x,
            wheel_mass: wheels.mass,
            tire_stiffness: wheels.tire_stiffness,
            tire_damping: wheels.tire_damping,
            contact,
            belt: vehicle.track().map(TrackBelt::new),
            ratio: dampers.ratio(),
            track: WheelTrack::new(input, ground_offset),
            speed,
            smoothness,
            kinks: station_kinks(&spring, &station_damper),
            spring,
            station_damper,
        };
        if model.belt.is_some() {
            let eq = model.static_equilibrium()?;
            let ground = model.rest_ground();
            if let Some(belt) = &mut model.belt {
                belt.fix_to_hull(
                    eq.z_hull,
                    eq.pitch,
                    &model.x,
                    &eq.z_wheel,
                    (ground[0], ground[n - 1]),
                );
            }
        }
        Ok(model)
    }

    /// Refuses a time integration of this model when one of its fastest rates (wheel hop,
    /// damping, the hull's modes, bounded from above over every state the springs, stops,
    /// tyres, belt and dampers can reach) is beyond [`MAX_RATE_PER_S`]: an explicit solver
    /// would need steps without bound. The error names the key that dominates the rate and
    /// the value it may take. A linear analysis (modes, frf) needs no such bound.
    pub fn check_time_scales(&self) -> Result<()> {
        match &self.too_fast {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    /// The track's ground run, if any.
    pub(crate) fn track_belt(&self) -> Option<&TrackBelt> {
        self.belt.as_ref()
    }

    /// Tyre force \[N\] on level ground `p` \[m\] above the wheel's lowest point (the
    /// tyre's compression), with the ground moving up relative to the wheel at `rate`
    /// [m/s].
    pub fn level_ground_tire_force(&self, p: f64, rate: f64) -> f64 {
        match &self.contact {
            TireContact::Point => {
                if p > 0.0 {
                    (self.tire_stiffness * p + self.tire_damping * rate).max(0.0)
                } else {
                    0.0
                }
            }
            TireContact::Radial(rc) => rc.0.force(p, rate),
            TireContact::RadialExact(rc) => rc.0.force(0.0, 0.0, &LevelTerrain(p, rate)),
        }
    }

    fn road_inputs(&self, t: f64) -> RoadInputs<'_> {
        self.road_inputs_at(self.speed * t, self.speed)
    }

    /// The model's own road under the wheels, the front one at ground position `x` \[m\],
    /// moving forward at `speed` [m/s].
    #[inline(always)]
    fn road_inputs_at(&self, x: f64, speed: f64) -> RoadInputs<'_> {
        RoadInputs {
            position: self.track.at(x),
            speed,
            ceiling: match &self.contact {
                TireContact::RadialExact(rc) => Some(&rc.1),
                TireContact::Point | TireContact::Radial(_) => None,
            },
        }
    }

    /// Diagonal of the mass matrix for the position coordinates:
    /// [m_b (kg), J_y (kg·m²), m_w (kg) per wheel].
    pub fn mass_diagonal(&self) -> Vec<f64> {
        let mut m = vec![self.hull_mass, self.pitch_inertia];
        m.extend(std::iter::repeat_n(self.wheel_mass, self.layout.wheels));
        m
    }

    /// Forward speed [m/s].
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Wheel positions forward of the CG \[m\].
    pub fn wheel_x(&self) -> &[f64] {
        &self.x
    }
    /// Seat position forward of the CG \[m\].
    pub fn seat_x(&self) -> f64 {
        self.seat_x
    }
    /// The station spring.
    pub fn spring(&self) -> &Spring {
        &self.spring
    }
    /// Ground coordinate of wheel i at time t \[m\]; the front wheel is at 0 at t = 0.
    #[inline]
    pub fn ground_position(&self, i: usize, t: f64) -> f64 {
        self.speed * t + self.track.offsets()[i]
    }
    /// Road input (after contact filter) at ground coordinate X \[m\].
    pub fn input(&self) -> &RoadProfile {
        self.track.profile()
    }

    /// Evaluates the equations of motion with the road inputs under the wheels given by
    /// `inputs`, reporting each station's forces to `station`. One implementation serves
    /// the integrator (no-op callback, inlined away), the output and the linearisation.
    /// Returns the track's load, if there is a track.
    #[inline(always)]
    fn evaluate<R: WheelInputs, F: FnMut(usize, &StationState)>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        inputs: &R,
        station: F,
    ) -> Option<BeltLoad> {
        self.evaluate_as::<R, F, true>(y, dydt, inputs, station)
    }

    /// [`Self::evaluate`], with the wheels' tyres and rates only when `WHEELS`: without
    /// them the hull's rows of `dydt` are the same bits (the tyres act on the hull only
    /// through the wheels' motion, which the state holds), the wheels' rows are not
    /// written and no station is reported.
    #[inline(always)]
    fn evaluate_as<R: WheelInputs, F: FnMut(usize, &StationState), const WHEELS: bool>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        inputs: &R,
        station: F,
    ) -> Option<BeltLoad> {
        let n = self.layout.wheels;
        let p = n + 2;
        let state = self.layout.view(y);
        let hull = HullMotion::of(&state);
        let (d_position, rest) = dydt.split_at_mut(p);
        let (d_velocity, d_internal) = rest.split_at_mut(p);
        let side = SideState {
            z_wheel: state.z_wheels(),
            v_wheel: state.v_wheels(),
            internal: &y[2 * p..],
        };
        let rates = SideRates {
            d_wheel: &mut d_position[2..2 + n],
            d_wheel_velocity: &mut d_velocity[2..2 + n],
            d_internal,
        };
        let load = self.side_forces::<R, F, WHEELS>(hull, side, rates, inputs, station);
        d_position[0] = hull.vz;
        d_position[1] = hull.vpitch;
        d_velocity[0] = load.force * self.inv_hull_mass - GRAVITY;
        d_velocity[1] = load.moment * self.inv_pitch_inertia;
        load.belt
    }

    /// The stations' and the track's forces of this side on the hull moving as `hull`,
    /// with the wheels' and the dampers' rates written to `rates` and each station's
    /// forces reported to `station`: the one account of a side's physics, for the half
    /// model and for each side of the whole vehicle.
    /// Without `WHEELS` only the hull's load: the tyres are not evaluated, `rates.d_wheel`
    /// is not written and `station` is not called.
    #[inline(always)]
    fn side_forces<R: WheelInputs, F: FnMut(usize, &StationState), const WHEELS: bool>(
        &self,
        hull: HullMotion,
        side: SideState<'_>,
        rates: SideRates<'_>,
        inputs: &R,
        mut station: F,
    ) -> SideLoad {
        let n = self.layout.wheels;
        let (zb, phi, vb, vphi) = (hull.z, hull.pitch, hull.vz, hull.vpitch);
        // Slices of exactly n let the compiler drop the per-wheel bounds checks.
        let (x, dampers) = (&self.x[..n], &self.station_damper[..n]);
        let (z_wheel, v_wheel) = (&side.z_wheel[..n], &side.v_wheel[..n]);
        let (d_wheel, d_wheel_velocity) = (&mut rates.d_wheel[..n], &mut rates.d_wheel_velocity[..n]);
        let (internal, d_internal) = (side.internal, rates.d_internal);
        let mut sum_u = 0.0;
        let mut sum_xu = 0.0;
        // The belt's forces on the wheels go through d_wheel_velocity as scratch.
        let belt = self
            .belt
            .as_ref()
            .map(|b| b.load(zb, phi, x, z_wheel, d_wheel_velocity));
        for i in 0..n {
            let xi = x[i];
            let zw = z_wheel[i];
            let vw = v_wheel[i];
            let delta = zw - zb - xi * phi;
            let spring_force = self.spring.force(delta);
            let mut u = spring_force;
            let mut damper_force = 0.0;
            match &dampers[i] {
                StationDamper::None => {}
                StationDamper::Static(d) => {
                    let piston_velocity = -self.ratio * (vw - vb - xi * vphi);
                    damper_force = d.force(piston_velocity);
                }
                StationDamper::Series { damper, internal: k } => {
                    let piston_velocity = -self.ratio * (vw - vb - xi * vphi);
                    damper_force = damper.force(internal[*k]);
                    d_internal[*k] = damper.deflection_rate(internal[*k], piston_velocity);
                }
            }
            if !matches!(dampers[i], StationDamper::None) {
                if let Some(command) = inputs.damper_command(i) {
                    damper_force += command;
                }
            }
            u -= self.ratio * damper_force;
            sum_u += u;
            sum_xu += xi * u;
            if !WHEELS {
                continue;
            }
            let (road, tire_force) = match &self.contact {
                TireContact::Point if self.tire_damping == 0.0 => {
                    let road = inputs.height(i);
                    (road, self.tire_stiffness * (road - zw).max(0.0))
                }
                TireContact::Point => {
                    let (road, rate) = inputs.height_and_rate(i);
                    let p = road - zw;
                    let force = if p > 0.0 {
                        (self.tire_stiffness * p + self.tire_damping * (rate - vw)).max(0.0)
                    } else {
                        0.0
                    };
                    (road, force)
                }
                TireContact::Radial(rc) => {
                    let (level, cells) = (&rc.0, &rc.1);
                    // The effective ground directly, without the profile's dispatch: this
                    // is the hot loop of the default run.
                    let (road, rate) = match (inputs.travelling(i), cells) {
                        (Some((x, speed)), Some(cells)) => {
                            let (z, slope) = cells.at(x);
                            (z, speed * slope)
                        }
                        _ => inputs.height_and_rate(i),
                    };
                    (road, level.force(road - zw, rate - vw))
                }
                TireContact::RadialExact(rc) => {
                    let under = inputs.under(i);
                    (under.at(0.0).0, rc.0.force(zw, vw, &under))
                }
            };
            d_wheel[i] = vw;
            let external = if belt.is_some() {
                tire_force + d_wheel_velocity[i]
            } else {
                tire_force
            };
            d_wheel_velocity[i] = (external - u) * self.inv_wheel_mass - GRAVITY;
            station(
                i,
                &StationState {
                    road,
                    deflection: delta,
                    spring_force,
                    damper_force,
                    tire_force,
                },
            );
        }
        if let Some(load) = &belt {
            sum_u += load.hull_force;
            sum_xu += load.hull_moment;
        }
        SideLoad {
            force: sum_u,
            moment: sum_xu,
            belt,
        }
    }

    /// Right-hand side plus the per-station forces (for output); returns the track's
    /// load, if there is a track.
    pub fn rhs_with_stations(
        &self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        stations: &mut [StationState],
    ) -> Option<BeltLoad> {
        self.evaluate(y, dydt, &self.road_inputs(t), |i, s| stations[i] = *s)
    }

    /// Right-hand side with the road inputs under the wheels given directly, for
    /// linearisation and frequency response: `road[i]` the height \[m\] and `road_rate[i]`
    /// its rate of change dz_r/dt [m/s] under wheel i (each of length wheels). The rate
    /// drives the tyre damping; with radial contact the height is a level terrain under
    /// the whole contact arc.
    pub fn rhs_with_road(&self, y: &[f64], road: &[f64], road_rate: &[f64], dydt: &mut [f64]) {
        let inputs = GivenInputs {
            road,
            rate: road_rate,
        };
        self.evaluate(y, dydt, &inputs, |_, _| {});
    }

    /// Road input under wheel i's centre at time t \[m\] (after the contact filter).
    #[inline]
    pub fn road_under(&self, i: usize, t: f64) -> f64 {
        self.track.at(self.speed * t).height(i)
    }

    /// The hull's rates at time t \[s\] of state `y` written to `dydt`: its rows of
    /// [`OdeSystem::rhs`] (the same bits, so [`Self::seat_acceleration`] of them is the
    /// full evaluation's), without evaluating the tyres. The wheels' rows are left as
    /// they were: this is for samples that need only the hull's accelerations.
    pub(crate) fn hull_rates(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.evaluate_as::<_, _, false>(y, dydt, &self.road_inputs(t), |_, _| {});
    }

    /// Seat vertical acceleration z_b'' + seat_x·phi'' [m/s²] from a state derivative.
    pub fn seat_acceleration(&self, dydt: &[f64]) -> f64 {
        let p = self.layout.positions();
        dydt[p] + self.seat_x * dydt[p + 1]
    }

    /// Total mechanical energy \[J\]: kinetic + spring + tyre + track + gravitational (zero
    /// datum: free state; the track's from its static length). Dampers only remove it, so
    /// on a flat road it never rises.
    pub fn mechanical_energy(&self, t: f64, y: &[f64]) -> f64 {
        let state = self.layout.view(&y[..self.layout.dim()]);
        let (zb, phi, vb, vphi) = (state.z_hull(), state.pitch(), state.vz_hull(), state.vpitch());
        let mut e = 0.5 * self.hull_mass * vb * vb
            + 0.5 * self.pitch_inertia * vphi * vphi
            + self.hull_mass * GRAVITY * zb;
        let side = SideState {
            z_wheel: state.z_wheels(),
            v_wheel: state.v_wheels(),
            internal: &y[self.layout.internal(0)..self.layout.dim()],
        };
        self.add_side_energy(&mut e, t, zb, phi, side);
        e
    }

    /// Adds to `e` the energy \[J\] of this side's wheels, springs, tyres, series dampers
    /// and track, the hull's line at the side at height `zb` \[m\] and pitch `phi` \[rad\].
    fn add_side_energy(&self, e: &mut f64, t: f64, zb: f64, phi: f64, side: SideState<'_>) {
        let n = self.layout.wheels;
        for i in 0..n {
            let zw = side.z_wheel[i];
            let vw = side.v_wheel[i];
            let delta = zw - zb - self.x[i] * phi;
            let tire = match &self.contact {
                TireContact::Point => {
                    let pen = (self.input().height(self.ground_position(i, t)) - zw).max(0.0);
                    0.5 * self.tire_stiffness * pen * pen
                }
                TireContact::Radial(rc) => {
                    rc.0.potential_energy(self.input().height(self.ground_position(i, t)) - zw)
                }
                TireContact::RadialExact(rc) => rc.0.potential_energy(zw, &self.road_inputs(t).under(i)),
            };
            *e += 0.5 * self.wheel_mass * vw * vw
                + self.wheel_mass * GRAVITY * zw
                + self.spring.potential_energy(delta)
                + tire;
            if let StationDamper::Series { damper, internal } = &self.station_damper[i] {
                *e += damper.stored_energy(side.internal[*internal]);
            }
        }
        if let Some(belt) = &self.belt {
            let mut scratch = vec![0.0; n];
            let load = belt.load(zb, phi, &self.x, side.z_wheel, &mut scratch);
            *e += belt.stored_energy(load.length);
        }
    }

    /// This side's kink coordinates ([`OdeSystem::kink_values`]) with the hull moving as
    /// `hull` and the wheels at `z_wheel` \[m\] with `v_wheel` [m/s], written to `c`
    /// (one per kink).
    #[inline]
    pub(crate) fn side_kinks(&self, hull: HullMotion, z_wheel: &[f64], v_wheel: &[f64], c: &mut [f64]) {
        for (kink, c) in self.kinks.iter().zip(c) {
            let (i, xi) = (kink.station, self.x[kink.station]);
            *c = match kink.coordinate {
                // As in `side_forces`.
                KinkCoordinate::PistonVelocity => -self.ratio * (v_wheel[i] - hull.vz - xi * hull.vpitch),
                KinkCoordinate::Deflection => z_wheel[i] - hull.z - xi * hull.pitch,
            };
        }
    }

    /// The knots of this side's kink j, increasing.
    pub(crate) fn side_kink_knots(&self, j: usize) -> &[f64] {
        &self.kinks[j].knots
    }

    /// How many kinks this side's stations have.
    pub(crate) fn side_kink_count(&self) -> usize {
        self.kinks.len()
    }

    /// The station (0-based) whose series damper's deflection is internal state `k` of
    /// this side, if any.
    fn internal_station(&self, k: usize) -> Option<usize> {
        self.station_damper
            .iter()
            .position(|d| matches!(d, StationDamper::Series { internal, .. } if *internal == k))
    }
}

impl OdeSystem for HalfVehicleModel {
    fn dim(&self) -> usize {
        self.layout.dim()
    }
    #[inline]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.evaluate(y, dydt, &self.road_inputs(t), |_, _| {});
    }
    fn smoothness(&self) -> Smoothness {
        self.smoothness
    }
    fn kink_coordinates(&self) -> usize {
        self.side_kink_count()
    }
    fn kink_values(&self, _t: f64, y: &[f64], c: &mut [f64]) {
        let state = self.layout.view(y);
        self.side_kinks(HullMotion::of(&state), state.z_wheels(), state.v_wheels(), c);
    }
    fn kink_knots(&self, j: usize) -> &[f64] {
        self.side_kink_knots(j)
    }
    fn state_name(&self, i: usize) -> String {
        let first = self.layout.internal(0);
        match (i >= first).then(|| self.internal_station(i - first)).flatten() {
            Some(station) => format!("damper_deflection_{}", station + 1),
            None => self.layout.name(i),
        }
    }
}

#[cfg(test)]
mod tests;
