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

use crate::contact::{effective_ground, ContactTerrain, LevelGround, LevelTerrain, RadialContact};
use crate::damper::{Damper, SeriesDamper, ShockAbsorber};
use crate::error::{Error, Result};
use crate::linalg;
use crate::road::{HermiteCells, RoadCeiling, RoadProfile, TrackPosition, WheelTrack};
use crate::solver::OdeSystem;
use crate::suspension::Spring;
use crate::track::{BeltLoad, TrackBelt};
use crate::vehicle::{Contact, Vehicle};

/// Gravitational acceleration [m/s²].
pub const GRAVITY: f64 = 9.81;

/// The fastest rate [1/s] (an angular frequency ω or a damping rate c/m) that a run may
/// ask an explicit solver to follow. Dormand–Prince's stability region reaches about
/// 3.3/h along both axes, so at this rate a step is at least some 16 µs and a 30 s run
/// at most some 2·10⁶ steps: bounded in time. A road vehicle's wheel hop is 1e2 1/s.
pub const MAX_RATE_PER_S: f64 = 2e5;

/// One term of a rate bound: a stiffness [N/m] or a damping [N·s/m] that a key sets.
#[derive(Debug, Clone, PartialEq)]
struct RateTerm {
    key: &'static str,
    /// The key's value, in `unit`.
    value: f64,
    unit: &'static str,
    /// Its stiffness or damping in the bound [N/m or N·s/m].
    contribution: f64,
    /// The contribution grows as value^exponent (a ratio acts squared).
    exponent: f64,
}

/// An upper bound of one of the model's fastest rates: the stiffest and most strongly
/// damped state a spring, tyre, stop, belt or damper can reach (a wheel on its bump
/// stop, the whole contact arc loaded), not only the state at rest.
#[derive(Debug, Clone, PartialEq)]
struct RateBound {
    what: &'static str,
    /// ω = √(Σk/m) when true, c/m when false.
    oscillation: bool,
    /// The inertia the terms act on (kg or kg·m², the lever arms inside the terms).
    inertia: f64,
    /// The key and unit of the inertia.
    inertia_key: (&'static str, &'static str),
    /// Whether the inertia is named instead of a term: the hull's springs are the
    /// wheels', so a hull rate beyond the bound means a hull far too light.
    hull: bool,
    terms: Vec<RateTerm>,
}

impl RateBound {
    fn rate(&self) -> f64 {
        let sum: f64 = self.terms.iter().map(|t| t.contribution).sum();
        if self.oscillation {
            (sum / self.inertia).sqrt()
        } else {
            sum / self.inertia
        }
    }

    /// The refusal, naming the term that dominates and how far it may go.
    fn refusal(&self) -> Option<Error> {
        let rate = self.rate();
        if rate <= MAX_RATE_PER_S {
            return None;
        }
        let short = crate::error::short_num;
        let hz = if self.oscillation {
            format!(" ({} Hz)", short(rate / (2.0 * std::f64::consts::PI)))
        } else {
            String::new()
        };
        let why = format!(
            "a value for which {} stays below {} 1/s: it reaches {} 1/s{hz}, faster than an explicit \
             solver follows in bounded time",
            self.what,
            short(MAX_RATE_PER_S),
            short(rate),
        );
        let (inertia_key, inertia_unit) = self.inertia_key;
        let least = if self.oscillation {
            self.inertia * (rate / MAX_RATE_PER_S).powi(2)
        } else {
            self.inertia * rate / MAX_RATE_PER_S
        };
        if self.hull {
            return Some(Error::invalid(
                inertia_key,
                format!("{} {inertia_unit}", short(self.inertia)),
                format!(
                    "{why}; at least {} {inertia_unit} with the other keys as they are",
                    short(least)
                ),
            ));
        }
        let top = self
            .terms
            .iter()
            .max_by(|a, b| a.contribution.total_cmp(&b.contribution))?;
        let allowed_sum = if self.oscillation {
            MAX_RATE_PER_S * MAX_RATE_PER_S * self.inertia
        } else {
            MAX_RATE_PER_S * self.inertia
        };
        let others: f64 = self.terms.iter().map(|t| t.contribution).sum::<f64>() - top.contribution;
        let room = (allowed_sum - others) / top.contribution;
        let largest = if room > 0.0 && top.value > 0.0 {
            format!(
                "; at most {} {} with the other keys as they are,",
                short(top.value * room.powf(1.0 / top.exponent)),
                top.unit
            )
            .replace(" ,", ",")
        } else {
            ";".to_owned()
        };
        Some(Error::invalid(
            top.key,
            format!("{} {}", short(top.value), top.unit).trim_end(),
            format!(
                "{why}{largest} or {inertia_key} at least {} {inertia_unit}",
                short(least)
            ),
        ))
    }
}

/// Refuses a model whose fastest rate is beyond [`MAX_RATE_PER_S`], naming the key that
/// dominates it. `tyre` is the contact's largest (stiffness, damping), `damper` the
/// absorber's largest slope.
fn check_time_scales(
    vehicle: &Vehicle,
    tyre: (f64, f64),
    spring: &Spring,
    damper: Option<f64>,
) -> Result<()> {
    let w = &vehicle.road_wheels;
    let d = &vehicle.shock_absorber;
    let term = |key, value, unit, contribution, exponent| RateTerm {
        key,
        value,
        unit,
        contribution,
        exponent,
    };
    let (spring_key, spring_value, spring_unit, spring_rate, spring_exponent) =
        spring.stiffest(&vehicle.torsion_bar);
    let mut wheel = vec![
        term("road_wheels.tire_stiffness", w.tire_stiffness, "N/m", tyre.0, 1.0),
        term(
            spring_key,
            spring_value,
            spring_unit,
            spring_rate,
            spring_exponent,
        ),
    ];
    if let Some(t) = &vehicle.track {
        // A string's lateral stiffness is T·(1/l₁ + 1/l₂) on its shortest spans, and a
        // wheel stretches the run at most twice as fast as it moves.
        let mut xs = w.x.clone();
        xs.extend([t.idler_x, t.sprocket_x]);
        xs.sort_by(f64::total_cmp);
        let span = xs
            .windows(2)
            .map(|p| p[1] - p[0])
            .fold(f64::INFINITY, f64::min)
            .max(1e-3);
        wheel.push(term(
            "track.belt_stiffness",
            t.belt_stiffness,
            "N/m",
            4.0 * t.belt_stiffness,
            1.0,
        ));
        wheel.push(term("track.tension", t.tension, "N", 2.0 * t.tension / span, 1.0));
    }
    let damped = d.wheels.len() as f64;
    let r = d.ratio;
    let c = damper.unwrap_or(0.0);
    let mut wheel_damping = vec![term(
        "road_wheels.tire_damping",
        w.tire_damping,
        "N·s/m",
        tyre.1,
        1.0,
    )];
    if damper.is_some() {
        wheel_damping.push(term("shock_absorber.ratio", r, "", r * r * c, 2.0));
    }
    let n = w.x.len() as f64;
    let sum_x2: f64 = w.x.iter().map(|x| x * x).sum();
    let damped_x2: f64 = d
        .wheels
        .iter()
        .filter_map(|s| w.x.get((*s - 1) as usize))
        .map(|x| x * x)
        .sum();
    let hull = |what, oscillation, inertia, key, unit, contribution| RateBound {
        what,
        oscillation,
        inertia,
        inertia_key: (key, unit),
        hull: true,
        terms: vec![term(key, inertia, unit, contribution, 1.0)],
    };
    let (m_b, j) = (vehicle.hull.mass, vehicle.hull.pitch_inertia);
    let bounds = [
        RateBound {
            what: "the wheel hop",
            oscillation: true,
            inertia: w.mass,
            inertia_key: ("road_wheels.mass", "kg"),
            hull: false,
            terms: wheel,
        },
        RateBound {
            what: "the wheel's damping",
            oscillation: false,
            inertia: w.mass,
            inertia_key: ("road_wheels.mass", "kg"),
            hull: false,
            terms: wheel_damping,
        },
        hull("the hull's bounce", true, m_b, "hull.mass", "kg", n * spring_rate),
        hull(
            "the hull's pitch",
            true,
            j,
            "hull.pitch_inertia",
            "kg·m²",
            sum_x2 * spring_rate,
        ),
        hull(
            "the hull's damping in bounce",
            false,
            m_b,
            "hull.mass",
            "kg",
            damped * r * r * c,
        ),
        hull(
            "the hull's damping in pitch",
            false,
            j,
            "hull.pitch_inertia",
            "kg·m²",
            damped_x2 * r * r * c,
        ),
    ];
    match bounds
        .iter()
        .filter(|b| b.rate().is_nan() || b.rate() > MAX_RATE_PER_S)
        .max_by(|a, b| a.rate().total_cmp(&b.rate()))
    {
        Some(b) => Err(b
            .refusal()
            .unwrap_or_else(|| Error::invalid("vehicle", "", "finite rates"))),
        None => Ok(()),
    }
}

/// Where each quantity sits in the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Number of road wheels n.
    pub wheels: usize,
    /// Number of internal (damper) states after the 2·(n + 2) mechanical ones.
    pub internal: usize,
}

impl StateLayout {
    /// Index of the hull vertical position z_b \[m\].
    pub const HULL: usize = 0;
    /// Index of the pitch angle phi \[rad\].
    pub const PITCH: usize = 1;
    /// Number of position coordinates (n + 2).
    pub fn positions(&self) -> usize {
        self.wheels + 2
    }
    /// Total state dimension 2·(n + 2) + internal.
    pub fn dim(&self) -> usize {
        2 * self.positions() + self.internal
    }
    /// Index of internal state k.
    pub fn internal(&self, k: usize) -> usize {
        2 * self.positions() + k
    }
    /// Index of wheel i's position (0-based i).
    pub fn wheel(&self, i: usize) -> usize {
        2 + i
    }
    /// Index of the velocity of position coordinate j.
    pub fn velocity(&self, j: usize) -> usize {
        self.positions() + j
    }
    /// Name of state j, for messages (wheels 1-based as in the output columns).
    pub fn name(&self, j: usize) -> String {
        let p = self.positions();
        if j >= 2 * p {
            return format!("damper_state_{}", j - 2 * p + 1);
        }
        let (base, prefix) = if j < p { (j, "") } else { (j - p, "v") };
        match base {
            0 => format!("{prefix}z_hull"),
            1 => format!("{prefix}pitch"),
            w => format!("{prefix}z_wheel_{}", w - 1),
        }
    }
}

impl StateLayout {
    /// The state vector `y` (of length [`StateLayout::dim`]) read by name.
    #[inline(always)]
    pub fn view<'a>(&self, y: &'a [f64]) -> StateView<'a> {
        debug_assert_eq!(y.len(), self.dim());
        StateView { layout: *self, y }
    }
}

/// The model's state vector read by name, so that no caller computes an index: positions
/// from the free state, up and nose-up positive \[m, rad\], then their rates
/// [m/s, rad/s], then the dampers' internal states.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    layout: StateLayout,
    y: &'a [f64],
}

impl<'a> StateView<'a> {
    /// Hull CG height z_b \[m\].
    #[inline(always)]
    pub fn z_hull(&self) -> f64 {
        self.y[StateLayout::HULL]
    }
    /// Pitch φ \[rad\], nose-up positive.
    #[inline(always)]
    pub fn pitch(&self) -> f64 {
        self.y[StateLayout::PITCH]
    }
    /// Hull vertical velocity [m/s].
    #[inline(always)]
    pub fn vz_hull(&self) -> f64 {
        self.y[self.layout.velocity(StateLayout::HULL)]
    }
    /// Pitch rate [rad/s].
    #[inline(always)]
    pub fn vpitch(&self) -> f64 {
        self.y[self.layout.velocity(StateLayout::PITCH)]
    }
    /// Wheel heights \[m\], front first.
    #[inline(always)]
    pub fn z_wheels(&self) -> &'a [f64] {
        let n = self.layout.wheels;
        &self.y[self.layout.wheel(0)..self.layout.wheel(0) + n]
    }
    /// Wheel vertical velocities [m/s], front first.
    #[inline(always)]
    pub fn v_wheels(&self) -> &'a [f64] {
        let (n, first) = (self.layout.wheels, self.layout.velocity(self.layout.wheel(0)));
        &self.y[first..first + n]
    }
}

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

/// The static equilibrium on flat ground, measured from the free state.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticEquilibrium {
    /// Hull CG height \[m\] (negative: sinkage).
    pub z_hull: f64,
    /// Pitch \[rad\], nose-up positive.
    pub pitch: f64,
    /// Wheel heights \[m\].
    pub z_wheel: Vec<f64>,
    /// Suspension deflections, compression positive \[m\].
    pub susp_defl: Vec<f64>,
    /// Tyre (wheel) loads \[N\].
    pub tire_force: Vec<f64>,
    /// Height of the ground each wheel rests on at t = 0 \[m\] (see
    /// [`HalfVehicleModel::rest_ground`]; 0 on built-in roads).
    pub ground: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
}

impl StaticEquilibrium {
    /// How far the hull's CG sits below its free-state height over the ground the wheels
    /// rest on (their mean height) \[m\], positive down.
    pub fn hull_sinkage(&self) -> f64 {
        let n = self.ground.len().max(1) as f64;
        self.ground.iter().sum::<f64>() / n - self.z_hull
    }
}

/// How the tyre meets the ground.
#[derive(Debug, Clone)]
enum TireContact {
    /// Point contact under the wheel centre (also behind the envelope filter).
    Point,
    /// Radial springs on the road's effective ground (read directly, `None` on a level
    /// road): the level-ground characteristic.
    Radial(Box<(LevelGround, Option<HermiteCells>)>),
    /// Radial springs integrated over the terrain at every evaluation, and the road's
    /// height bound for skipping the springs that cannot touch.
    RadialExact(Box<(RadialContact, RoadCeiling)>),
}

/// The road inputs of one evaluation, under every wheel.
trait WheelInputs {
    /// The terrain under one wheel, for radial contact.
    type Under<'s>: ContactTerrain
    where
        Self: 's;
    /// Height under wheel i's centre \[m\].
    fn height(&self, i: usize) -> f64;
    /// Height \[m\] and its rate dz/dt [m/s] under wheel i's centre.
    fn height_and_rate(&self, i: usize) -> (f64, f64);
    /// The terrain under wheel i's contact arc.
    fn under(&self, i: usize) -> Self::Under<'_>;
    /// Wheel i's ground coordinate \[m\] and the forward speed [m/s], when the inputs
    /// come from a road moving under the wheels (`None` when they are given directly).
    fn travelling(&self, i: usize) -> Option<(f64, f64)>;
    /// An extra damper force commanded at damped station i \[N\], rebound positive (a
    /// semi-active controller's), if the inputs carry one.
    #[inline(always)]
    fn damper_command(&self, _i: usize) -> Option<f64> {
        None
    }
}

/// The road profile under wheels moving forward at `speed`.
struct RoadInputs<'a> {
    position: TrackPosition<'a>,
    speed: f64,
    ceiling: Option<&'a RoadCeiling>,
}

/// The profile around one wheel at ground coordinate `x`.
struct RoadUnder<'a> {
    profile: &'a RoadProfile,
    x: f64,
    speed: f64,
    ceiling: f64,
}

impl ContactTerrain for RoadUnder<'_> {
    #[inline]
    fn at(&self, u: f64) -> (f64, f64) {
        let (z, slope) = self.profile.smooth_height_and_slope(self.x + u);
        (z, self.speed * slope)
    }
    #[inline]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
}

impl<'a> WheelInputs for RoadInputs<'a> {
    type Under<'s>
        = RoadUnder<'s>
    where
        Self: 's;
    #[inline]
    fn height(&self, i: usize) -> f64 {
        self.position.height(i)
    }
    #[inline]
    fn height_and_rate(&self, i: usize) -> (f64, f64) {
        let (z, slope) = self.position.height_and_slope(i);
        (z, self.speed * slope)
    }
    #[inline]
    fn under(&self, i: usize) -> RoadUnder<'_> {
        let x = self.position.position(i);
        RoadUnder {
            profile: self.position.profile(),
            x,
            speed: self.speed,
            ceiling: self.ceiling.map_or(f64::INFINITY, |c| c.at(x)),
        }
    }
    #[inline(always)]
    fn travelling(&self, i: usize) -> Option<(f64, f64)> {
        Some((self.position.position(i), self.speed))
    }
}

/// Road heights and rates given directly per wheel (level terrain under each arc).
struct GivenInputs<'a> {
    road: &'a [f64],
    rate: &'a [f64],
}

impl WheelInputs for GivenInputs<'_> {
    type Under<'s>
        = LevelTerrain
    where
        Self: 's;
    #[inline]
    fn height(&self, i: usize) -> f64 {
        self.road[i]
    }
    #[inline]
    fn height_and_rate(&self, i: usize) -> (f64, f64) {
        (self.road[i], self.rate[i])
    }
    #[inline]
    fn under(&self, i: usize) -> LevelTerrain {
        LevelTerrain(self.road[i], self.rate[i])
    }
    #[inline(always)]
    fn travelling(&self, _i: usize) -> Option<(f64, f64)> {
        None
    }
}

/// Inputs held over a co-simulation step: the forward speed, the road under each wheel
/// (or the model's own road, travelled at that speed) and extra damper force commands.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldInputs {
    /// Forward speed [m/s], ≥ 0.
    pub speed: f64,
    /// Road height under each wheel \[m\], up positive (radial contact: a level terrain
    /// under the whole arc); `None` to drive on the model's own road at the distance
    /// travelled.
    pub road: Option<Vec<f64>>,
    /// Rate of change of each given road height [m/s] (for tyre damping); zeros when the
    /// heights are held constant. Unused with the model's own road.
    pub road_rate: Vec<f64>,
    /// Extra damper force per station \[N\], rebound positive, added to the damper's own
    /// at the stations that carry a damper (ignored at the others).
    pub damper_command: Vec<f64>,
}

impl HeldInputs {
    /// Standing still on the model's own road, with no commands, for `wheels` stations.
    pub fn new(wheels: usize) -> HeldInputs {
        HeldInputs {
            speed: 0.0,
            road: None,
            road_rate: vec![0.0; wheels],
            damper_command: vec![0.0; wheels],
        }
    }
}

/// The model driven by [`HeldInputs`], as an ODE: the model's state and, last, the
/// distance travelled by the front wheel X \[m\] (dX/dt = speed), which places the
/// model's own road under the wheels when the speed varies.
#[derive(Debug, Clone, Copy)]
pub struct DrivenModel<'m> {
    model: &'m HalfVehicleModel,
    inputs: &'m HeldInputs,
}

impl<'m> DrivenModel<'m> {
    /// The model with these inputs held.
    pub fn new(model: &'m HalfVehicleModel, inputs: &'m HeldInputs) -> DrivenModel<'m> {
        DrivenModel { model, inputs }
    }

    /// The right-hand side plus each station's forces (for outputs); returns the track's
    /// load, if any.
    pub fn rhs_with_stations(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        stations: &mut [StationState],
    ) -> Option<BeltLoad> {
        let n = self.model.dim();
        dydt[n] = self.inputs.speed;
        self.evaluate(y, &mut dydt[..n], |i, s| stations[i] = *s)
    }

    #[inline]
    fn evaluate<F: FnMut(usize, &StationState)>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        station: F,
    ) -> Option<BeltLoad> {
        let m = self.model;
        let commands = &self.inputs.damper_command;
        match &self.inputs.road {
            Some(road) => {
                let given = Commanded {
                    inner: GivenInputs {
                        road,
                        rate: &self.inputs.road_rate,
                    },
                    commands,
                };
                m.evaluate(&y[..m.dim()], dydt, &given, station)
            }
            None => {
                let x = y[m.dim()];
                let own = Commanded {
                    inner: RoadInputs {
                        position: m.track.at(x),
                        speed: self.inputs.speed,
                        ceiling: match &m.contact {
                            TireContact::RadialExact(rc) => Some(&rc.1),
                            TireContact::Point | TireContact::Radial(_) => None,
                        },
                    },
                    commands,
                };
                m.evaluate(&y[..m.dim()], dydt, &own, station)
            }
        }
    }
}

impl OdeSystem for DrivenModel<'_> {
    fn dim(&self) -> usize {
        self.model.dim() + 1
    }
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.model.dim();
        dydt[n] = self.inputs.speed;
        self.evaluate(y, &mut dydt[..n], |_, _| {});
    }
    fn state_name(&self, i: usize) -> String {
        if i == self.model.dim() {
            "distance".into()
        } else {
            self.model.state_name(i)
        }
    }
}

/// Wheel inputs with damper force commands added.
struct Commanded<'c, W> {
    inner: W,
    commands: &'c [f64],
}

impl<W: WheelInputs> WheelInputs for Commanded<'_, W> {
    type Under<'s>
        = W::Under<'s>
    where
        Self: 's;
    #[inline]
    fn height(&self, i: usize) -> f64 {
        self.inner.height(i)
    }
    #[inline]
    fn height_and_rate(&self, i: usize) -> (f64, f64) {
        self.inner.height_and_rate(i)
    }
    #[inline]
    fn under(&self, i: usize) -> Self::Under<'_> {
        self.inner.under(i)
    }
    #[inline]
    fn travelling(&self, i: usize) -> Option<(f64, f64)> {
        self.inner.travelling(i)
    }
    #[inline]
    fn damper_command(&self, i: usize) -> Option<f64> {
        Some(self.commands.get(i).copied().unwrap_or(0.0))
    }
}

/// What damps a wheel station, carrying its own damper: a station cannot be of one kind
/// while the damper is of another.
#[derive(Debug, Clone)]
enum StationDamper {
    None,
    Static(Damper),
    Series {
        damper: SeriesDamper,
        /// Index of the damper's deflection in the state vector.
        state: usize,
    },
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
}

impl HalfVehicleModel {
    /// Builds the model of `vehicle` on `road` at `speed` [m/s], with the vehicle's
    /// contact filter applied over the road's [`RoadProfile::length`]: the rigid disc's
    /// envelope (`envelope`) or the radial springs' effective ground (`radial`).
    ///
    /// With a track, the static equilibrium is solved here: it fixes the idler and
    /// sprocket to the hull and gives the run's static length.
    pub fn new(vehicle: &Vehicle, road: RoadProfile, speed: f64) -> Result<Self> {
        vehicle.validate()?;
        let x = vehicle.road_wheels.x.clone();
        let n = x.len();
        let ground_offset = x.iter().map(|xi| xi - x[0]).collect();
        let absorber = ShockAbsorber::try_from_spec(&vehicle.shock_absorber)?;
        let mut station_damper = vec![StationDamper::None; n];
        let mut internal = 0;
        let mut stations: Vec<usize> = vehicle
            .shock_absorber
            .wheels
            .iter()
            .map(|&w| (w - 1) as usize)
            .collect();
        stations.sort_unstable();
        for i in stations {
            station_damper[i] = match &absorber {
                ShockAbsorber::Static(d) => StationDamper::Static(d.clone()),
                ShockAbsorber::Series(sd) => {
                    internal += 1;
                    StationDamper::Series {
                        damper: sd.clone(),
                        state: 2 * (n + 2) + internal - 1,
                    }
                }
            };
        }
        let wheels = &vehicle.road_wheels;
        let radius = wheels.contact_radius(vehicle.track.as_ref());
        // The filtered input must reach from behind the rear wheel's start to beyond the
        // road's end.
        let (x_start, x_end) = (x[n - 1] - x[0] - radius - 1.0, road.length() + radius);
        // One tyre for all stations, calibrated at the mean static wheel load (the
        // track's forces are internal, so it is the weight shared equally).
        let mean_load = (vehicle.hull.mass / n as f64 + wheels.mass) * GRAVITY;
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
                    short(vehicle.hull.mass),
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
        let (input, contact) = match wheels.contact {
            Contact::Point => (road, TireContact::Point),
            Contact::Envelope if road.is_flat() => (road, TireContact::Point),
            Contact::Envelope => {
                // Fine enough that the disc's shape, not the grid, sets the rise (R/40 ≤ 9 mm).
                let dx = (radius / 40.0).min(0.005);
                (road.envelope(radius, x_start, x_end, dx), TireContact::Point)
            }
            Contact::Radial => {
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
                let ground = effective_ground(&radial()?, &road, x_start, x_end, dx)?;
                let cells = ground.hermite_cells();
                (ground, TireContact::Radial(Box::new((level, cells))))
            }
            Contact::RadialExact => {
                let contact = radial()?;
                let ceiling = road.ceiling(contact.reach());
                (road, TireContact::RadialExact(Box::new((contact, ceiling))))
            }
        };
        let spring = Spring::try_from_spec(&vehicle.torsion_bar)?;
        let tyre_rates = match &contact {
            TireContact::Point => (wheels.tire_stiffness, wheels.tire_damping),
            TireContact::Radial(rc) => rc.0.largest_rates(),
            TireContact::RadialExact(rc) => rc.0.largest_rates(),
        };
        let damper_slope = (!vehicle.shock_absorber.wheels.is_empty()).then(|| match &absorber {
            ShockAbsorber::Static(d) => d.largest_slope(),
            ShockAbsorber::Series(sd) => sd.valve.largest_slope(),
        });
        let too_fast = check_time_scales(vehicle, tyre_rates, &spring, damper_slope).err();
        let mut model = HalfVehicleModel {
            too_fast,
            layout: StateLayout { wheels: n, internal },
            hull_mass: vehicle.hull.mass,
            pitch_inertia: vehicle.hull.pitch_inertia,
            inv_hull_mass: 1.0 / vehicle.hull.mass,
            inv_pitch_inertia: 1.0 / vehicle.hull.pitch_inertia,
            inv_wheel_mass: 1.0 / vehicle.road_wheels.mass,
            seat_x: vehicle.hull.seat_x,
            x,
            wheel_mass: vehicle.road_wheels.mass,
            tire_stiffness: vehicle.road_wheels.tire_stiffness,
            tire_damping: wheels.tire_damping,
            contact,
            belt: vehicle.track.as_ref().map(TrackBelt::new),
            spring,
            station_damper,
            ratio: vehicle.shock_absorber.ratio,
            track: WheelTrack::new(input, ground_offset),
            speed,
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

    /// The height \[m\] of the level ground each wheel rests on at t = 0, as its contact
    /// sees it: the terrain under a point contact, the envelope or the effective ground
    /// under the others (under exact radial springs, the terrain under the wheel centre;
    /// their force reads the terrain under the whole arc). Built-in roads give 0.
    pub fn rest_ground(&self) -> Vec<f64> {
        let radial = matches!(self.contact, TireContact::Radial(_));
        (0..self.layout.wheels)
            .map(|i| self.input().height(self.ground_position(i, 0.0)))
            .map(|g| {
                // The effective ground's round-off on level terrain is not terrain.
                if radial && g.abs() <= crate::contact::EFFECTIVE_GROUND_TOLERANCE {
                    0.0
                } else {
                    g
                }
            })
            .collect()
    }

    /// Tyre force \[N\] of wheel i at height `z_w` \[m\] on the terrain under it at t = 0,
    /// everything at rest; `ground` is [`HalfVehicleModel::rest_ground`].
    fn rest_tire_force(&self, i: usize, z_w: f64, ground: &[f64]) -> f64 {
        match &self.contact {
            TireContact::RadialExact(rc) => {
                let under = RoadUnder {
                    profile: self.input(),
                    x: self.ground_position(i, 0.0),
                    speed: 0.0,
                    ceiling: rc.1.at(self.ground_position(i, 0.0)),
                };
                rc.0.force(z_w, 0.0, &under)
            }
            _ => self.level_ground_tire_force(ground[i] - z_w, 0.0),
        }
    }

    fn road_inputs(&self, t: f64) -> RoadInputs<'_> {
        RoadInputs {
            position: self.track.at(self.speed * t),
            speed: self.speed,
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
        mut station: F,
    ) -> Option<BeltLoad> {
        let n = self.layout.wheels;
        let p = n + 2;
        let state = self.layout.view(y);
        let (zb, phi, vb, vphi) = (state.z_hull(), state.pitch(), state.vz_hull(), state.vpitch());
        // Slices of exactly n let the compiler drop the per-wheel bounds checks.
        let (x, dampers) = (&self.x[..n], &self.station_damper[..n]);
        let (z_wheel, v_wheel) = (state.z_wheels(), state.v_wheels());
        let (d_position, rest) = dydt.split_at_mut(p);
        let (d_velocity, d_internal) = rest.split_at_mut(p);
        let (d_wheel, d_wheel_velocity) = (&mut d_position[2..2 + n], &mut d_velocity[2..2 + n]);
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
                StationDamper::Series { damper, state } => {
                    let piston_velocity = -self.ratio * (vw - vb - xi * vphi);
                    damper_force = damper.force(y[*state]);
                    d_internal[*state - 2 * p] = damper.deflection_rate(y[*state], piston_velocity);
                }
            }
            if !matches!(dampers[i], StationDamper::None) {
                if let Some(command) = inputs.damper_command(i) {
                    damper_force += command;
                }
            }
            u -= self.ratio * damper_force;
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
            sum_u += u;
            sum_xu += xi * u;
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
        d_position[0] = vb;
        d_position[1] = vphi;
        if let Some(load) = &belt {
            sum_u += load.hull_force;
            sum_xu += load.hull_moment;
        }
        d_velocity[0] = sum_u * self.inv_hull_mass - GRAVITY;
        d_velocity[1] = sum_xu * self.inv_pitch_inertia;
        belt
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

    /// Seat vertical acceleration z_b'' + seat_x·phi'' [m/s²] from a state derivative.
    pub fn seat_acceleration(&self, dydt: &[f64]) -> f64 {
        let p = self.layout.positions();
        dydt[p] + self.seat_x * dydt[p + 1]
    }

    /// Total mechanical energy \[J\]: kinetic + spring + tyre + track + gravitational (zero
    /// datum: free state; the track's from its static length). Dampers only remove it, so
    /// on a flat road it never rises.
    pub fn mechanical_energy(&self, t: f64, y: &[f64]) -> f64 {
        let n = self.layout.wheels;
        let state = self.layout.view(&y[..self.layout.dim()]);
        let (zb, phi, vb, vphi) = (state.z_hull(), state.pitch(), state.vz_hull(), state.vpitch());
        let mut e = 0.5 * self.hull_mass * vb * vb
            + 0.5 * self.pitch_inertia * vphi * vphi
            + self.hull_mass * GRAVITY * zb;
        for i in 0..n {
            let zw = state.z_wheels()[i];
            let vw = state.v_wheels()[i];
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
            e += 0.5 * self.wheel_mass * vw * vw
                + self.wheel_mass * GRAVITY * zw
                + self.spring.potential_energy(delta)
                + tire;
            if let StationDamper::Series { damper, state } = &self.station_damper[i] {
                e += damper.stored_energy(y[*state]);
            }
        }
        if let Some(belt) = &self.belt {
            let mut scratch = vec![0.0; n];
            let load = belt.load(zb, phi, &self.x, state.z_wheels(), &mut scratch);
            e += belt.stored_energy(load.length);
        }
        e
    }

    /// Adds to the residual `r` (and, if given, its Jacobian, row-major m×m) the forces
    /// beyond the seed's point tyre on level ground at rest: the radial contact's and the
    /// track's, with the track's ends at their static heights and its tension T0. Their
    /// Jacobian is by central differences: Newton only needs it approximately.
    fn add_static_extras(&self, q: &[f64], ground: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) {
        let n = self.layout.wheels;
        let m = n + 2;
        let tire = |i: usize, zw: f64| match &self.contact {
            TireContact::Point => 0.0,
            _ => self.rest_tire_force(i, zw, ground),
        };
        let belt = |z_wheel: &[f64], wheel_force: &mut [f64]| -> (f64, f64) {
            match &self.belt {
                Some(b) => {
                    // The ends' heights are above the ground under the nearest wheel.
                    let (front, rear) = b.end_heights();
                    let (front, rear) = (front + ground[0], rear + ground[n - 1]);
                    let (xf, xr) = b.end_x();
                    let (_, qf, qr) =
                        b.forces_between(front, rear, &self.x, z_wheel, b.static_tension(), wheel_force);
                    (qf + qr, xf * qf + xr * qr)
                }
                None => {
                    wheel_force.iter_mut().for_each(|f| *f = 0.0);
                    (0.0, 0.0)
                }
            }
        };
        let mut wheel_force = vec![0.0; n];
        let (hull, moment) = belt(&q[2..], &mut wheel_force);
        r[0] += hull;
        r[1] += moment;
        for i in 0..n {
            r[2 + i] += tire(i, q[2 + i]) + wheel_force[i];
        }
        let Some(jac) = jac else { return };
        let h = 1e-8;
        let mut z = q[2..].to_vec();
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let zj = z[j];
            jac[(2 + j) * m + 2 + j] += (tire(j, zj + h) - tire(j, zj - h)) / (2.0 * h);
            if self.belt.is_some() {
                z[j] = zj + h;
                let (hp, mp) = belt(&z, &mut plus);
                z[j] = zj - h;
                let (hm, mm) = belt(&z, &mut minus);
                z[j] = zj;
                let col = 2 + j;
                jac[col] += (hp - hm) / (2.0 * h);
                jac[m + col] += (mp - mm) / (2.0 * h);
                for i in 0..n {
                    jac[(2 + i) * m + col] += (plus[i] - minus[i]) / (2.0 * h);
                }
            }
        }
    }

    /// Static equilibrium by Newton's method on the nonlinear forces.
    ///
    /// # Errors
    /// As the statics' validity check says (a station beyond full bump or on its rebound
    /// stop, a wheel off the ground, a pitch beyond small angles) or Newton's failure; a
    /// failure that only the track's static tension causes names `track.tension`.
    pub fn static_equilibrium(&self) -> Result<StaticEquilibrium> {
        let result = self.solve_statics();
        if let (Err(e), Some(belt)) = (&result, &self.belt) {
            let tension = belt.static_tension();
            let mut slack = self.clone();
            slack.belt = None;
            if tension > 0.0 && slack.solve_statics().is_ok() {
                // The validity check's finding without its advice for the other key.
                let why = match e {
                    Error::InvalidValue { allowed, .. } => {
                        let finding = allowed
                            .find("at rest")
                            .map_or(allowed.as_str(), |i| &allowed[i..]);
                        finding.split("; ").next().unwrap_or(finding).to_owned()
                    }
                    other => other.to_string(),
                };
                return Err(Error::invalid(
                    "track.tension",
                    format!("{} N", crate::error::short_num(tension)),
                    format!(
                        "a static belt tension the stations carry under a hull.mass of {} kg: with \
                         it {why}; without it the vehicle rests within its travel",
                        crate::error::short_num(self.hull_mass)
                    ),
                ));
            }
        }
        result
    }

    fn solve_statics(&self) -> Result<StaticEquilibrium> {
        let n = self.layout.wheels;
        let m = n + 2;
        let kt = self.tire_stiffness;
        let mg = self.hull_mass * GRAVITY;
        let wg = self.wheel_mass * GRAVITY;
        let point = matches!(self.contact, TireContact::Point);
        let extras = !point || self.belt.is_some();
        // The ground each wheel rests on at t = 0: zero on built-in roads, where the
        // arithmetic below is then the same as on level ground at zero.
        let ground = self.rest_ground();
        // Start from equal loads on all stations: the lever arms fix the rest.
        let load = mg / n as f64;
        let mut q = vec![0.0; m];
        let k0 = self.spring.stiffness(1e-3).max(1.0);
        for i in 0..n {
            q[2 + i] = ground[i] - (load + wg) / kt;
        }
        q[0] = q[2] - load / k0;
        let residual = |q: &[f64], r: &mut [f64], jac: Option<&mut [f64]>| {
            r.iter_mut().for_each(|v| *v = 0.0);
            r[0] = -mg;
            let mut jac = jac;
            if let Some(j) = jac.as_deref_mut() {
                j.iter_mut().for_each(|v| *v = 0.0);
            }
            for i in 0..n {
                let xi = self.x[i];
                let delta = q[2 + i] - q[0] - xi * q[1];
                let fs = self.spring.force(delta);
                let ks = self.spring.stiffness(delta);
                let pen = ground[i] - q[2 + i];
                // Radial contact adds its force with the extras.
                let ft = if point { kt * pen.max(0.0) } else { 0.0 };
                let kti = if point && pen > 0.0 { kt } else { 0.0 };
                r[0] += fs;
                r[1] += xi * fs;
                r[2 + i] = ft - fs - wg;
                if let Some(j) = jac.as_deref_mut() {
                    // d(delta)/d(z_b, phi, z_w) = (−1, −x, 1)
                    let d = [(0, -1.0), (1, -xi), (2 + i, 1.0)];
                    for &(col, dd) in &d {
                        j[col] += ks * dd;
                        j[m + col] += xi * ks * dd;
                        j[(2 + i) * m + col] -= ks * dd;
                    }
                    j[(2 + i) * m + 2 + i] -= kti;
                }
            }
            if extras {
                self.add_static_extras(q, &ground, r, jac);
            }
        };
        let scale = mg + n as f64 * wg;
        let mut r = vec![0.0; m];
        let mut jac = vec![0.0; m * m];
        let mut trial = vec![0.0; m];
        let mut r_trial = vec![0.0; m];
        let norm = |r: &[f64]| r.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let mut iterations = 0;
        residual(&q, &mut r, Some(&mut jac));
        let at = |q: &[f64], iterations: usize| {
            let susp_defl: Vec<f64> = (0..n).map(|i| q[2 + i] - q[0] - self.x[i] * q[1]).collect();
            StaticEquilibrium {
                z_hull: q[0],
                pitch: q[1],
                z_wheel: q[2..].to_vec(),
                tire_force: (0..n)
                    .map(|i| self.rest_tire_force(i, q[2 + i], &ground))
                    .collect(),
                ground: ground.clone(),
                susp_defl,
                iterations,
            }
        };
        while norm(&r) > 1e-12 * scale {
            if iterations >= 100 {
                // Newton lost where the load takes the model beyond its validity: say so.
                self.check_static_validity(&at(&q, iterations))?;
                return Err(Error::EquilibriumNotConverged {
                    iterations,
                    residual: norm(&r),
                    hint: "check the spring rates against the vehicle's weight".into(),
                });
            }
            iterations += 1;
            let minus_r: Vec<f64> = r.iter().map(|v| -v).collect();
            let Some(step) = linalg::solve(&jac, &minus_r, m) else {
                return Err(Error::EquilibriumNotConverged {
                    iterations,
                    residual: norm(&r),
                    hint: "singular stiffness matrix (a wheel station carries no load path)".into(),
                });
            };
            // Backtracking keeps Newton from overshooting across the stops' kinks.
            let mut lambda = 1.0;
            loop {
                for j in 0..m {
                    trial[j] = q[j] + lambda * step[j];
                }
                residual(&trial, &mut r_trial, None);
                if norm(&r_trial) < norm(&r) || lambda < 1e-6 {
                    break;
                }
                lambda *= 0.5;
            }
            q.copy_from_slice(&trial);
            residual(&q, &mut r, Some(&mut jac));
        }
        let eq = at(&q, iterations);
        self.check_static_validity(&eq)?;
        Ok(eq)
    }

    /// Refuses a static equilibrium outside the model's validity, naming the key that
    /// puts it there: a station on its bump stop or hanging on its rebound stop under the
    /// static load, a wheel off the ground at rest, or a pitch beyond small angles.
    fn check_static_validity(&self, eq: &StaticEquilibrium) -> Result<()> {
        let short = crate::error::short_num;
        let full = self.spring.bump_stop_deflection();
        for (i, d) in eq.susp_defl.iter().enumerate() {
            if *d > full {
                return Err(Error::invalid(
                    "hull.mass",
                    short(self.hull_mass),
                    format!(
                        "a mass the suspension carries: at rest station {} is beyond full bump \
                         ({} m > {} m of travel); lighten the hull or stiffen the torsion bars",
                        i + 1,
                        short(*d),
                        short(full)
                    ),
                ));
            }
            if *d < self.spring.rebound_stop_deflection() {
                return Err(Error::invalid(
                    "road_wheels.x",
                    format!(
                        "[{}]",
                        self.x.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", ")
                    ),
                    format!(
                        "stations that the hull loads: at rest station {} hangs on its rebound stop \
                         (extended {} m)",
                        i + 1,
                        short(-*d)
                    ),
                ));
            }
        }
        if let Some(i) = eq.tire_force.iter().position(|f| *f <= 0.0) {
            return Err(Error::invalid(
                "road_wheels.x",
                format!(
                    "[{}]",
                    self.x.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", ")
                ),
                format!(
                    "stations that carry load: at rest wheel {} is off the ground",
                    i + 1
                ),
            ));
        }
        if eq.pitch.abs() > crate::simulation::SMALL_ANGLE_LIMIT_RAD {
            return Err(Error::invalid(
                "road_wheels.x",
                format!(
                    "[{}]",
                    self.x.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", ")
                ),
                format!(
                    "wheels placed about the CG so that the static pitch ({} rad) stays within \
                     the model's small angles ({} rad)",
                    short(eq.pitch),
                    crate::simulation::SMALL_ANGLE_LIMIT_RAD
                ),
            ));
        }
        Ok(())
    }

    /// The state vector at rest in the given equilibrium.
    pub fn rest_state(&self, eq: &StaticEquilibrium) -> Vec<f64> {
        let mut y = vec![0.0; self.layout.dim()];
        y[0] = eq.z_hull;
        y[1] = eq.pitch;
        y[2..2 + self.layout.wheels].copy_from_slice(&eq.z_wheel);
        y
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
    fn state_name(&self, i: usize) -> String {
        match self
            .station_damper
            .iter()
            .position(|d| matches!(d, StationDamper::Series { state, .. } if *state == i))
        {
            Some(station) => format!("damper_deflection_{}", station + 1),
            None => self.layout.name(i),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{RoadProfile, RoadSpec};

    fn model_of(vehicle: &Vehicle) -> HalfVehicleModel {
        let road = RoadProfile::from_spec(&RoadSpec::Flat, 100.0).unwrap();
        HalfVehicleModel::new(vehicle, road, 20.0 / 3.6).unwrap()
    }

    fn bmp1_model() -> HalfVehicleModel {
        model_of(&Vehicle::bmp1_seed())
    }

    #[test]
    fn complete_model_rests_in_its_equilibrium_with_the_track_loads() {
        let m = model_of(&Vehicle::bmp1());
        let eq = m.static_equilibrium().unwrap();
        let y = m.rest_state(&eq);
        let mut dy = vec![0.0; m.dim()];
        let mut stations = vec![StationState::default(); 6];
        let load = m.rhs_with_stations(0.0, &y, &mut dy, &mut stations).unwrap();
        let p = m.layout.positions();
        for (j, a) in dy[p..].iter().enumerate() {
            assert!(
                a.abs() < 1e-9 * GRAVITY,
                "state {} acceleration {a}",
                m.layout.name(p + j)
            );
        }
        // At rest the belt holds its static tension and length.
        let belt = m.track_belt().unwrap();
        assert!(
            (load.tension - belt.static_tension()).abs() < 1e-6,
            "{}",
            load.tension
        );
        assert!((load.length - belt.static_length()).abs() < 1e-12);
        // The belt's forces are internal: the tyres carry the whole weight...
        let total: f64 = eq.tire_force.iter().sum();
        let weight = (5500.0 + 6.0 * 120.0) * GRAVITY;
        assert!(((total - weight) / weight).abs() < 1e-9, "{total} vs {weight}");
        // ...and the tension unloads the end wheels, which it lifts towards the raised
        // idler and sprocket, compared with the seed's vehicle.
        let seed = model_of(&Vehicle::bmp1_seed()).static_equilibrium().unwrap();
        assert!(eq.tire_force[0] < seed.tire_force[0] && eq.tire_force[5] < seed.tire_force[5]);
        assert_eq!(stations[2].tire_force, eq.tire_force[2]);
    }

    #[test]
    fn static_equilibrium_balances_forces_and_moments() {
        let m = bmp1_model();
        let eq = m.static_equilibrium().unwrap();
        let y = m.rest_state(&eq);
        let mut dy = vec![0.0; m.dim()];
        m.rhs(0.0, &y, &mut dy);
        let p = m.layout.positions();
        // Relative to the accelerations gravity would cause: forces/g and moments/(g·J).
        for (j, a) in dy[p..].iter().enumerate() {
            assert!(
                a.abs() < 1e-9 * GRAVITY,
                "state {} acceleration {a}",
                m.layout.name(p + j)
            );
        }
        let total: f64 = eq.tire_force.iter().sum();
        let weight = (5500.0 + 6.0 * 120.0) * GRAVITY;
        assert!(((total - weight) / weight).abs() < 1e-9);
        let moment: f64 = eq
            .tire_force
            .iter()
            .zip(m.wheel_x())
            .map(|(f, x)| f * x)
            .sum::<f64>()
            - 120.0 * GRAVITY * m.wheel_x().iter().sum::<f64>();
        assert!(moment.abs() < 1e-9 * weight, "moment {moment}");
        assert!(eq.z_hull < 0.0 && eq.susp_defl.iter().all(|d| *d > 0.0));
    }

    #[test]
    fn state_names_follow_output_columns() {
        let l = StateLayout {
            wheels: 6,
            internal: 2,
        };
        assert_eq!(l.name(0), "z_hull");
        assert_eq!(l.name(1), "pitch");
        assert_eq!(l.name(2), "z_wheel_1");
        assert_eq!(l.name(7), "z_wheel_6");
        assert_eq!(l.name(8), "vz_hull");
        assert_eq!(l.name(15), "vz_wheel_6");
        assert_eq!(l.name(17), "damper_state_2");
        assert_eq!(l.dim(), 18);
    }
}
