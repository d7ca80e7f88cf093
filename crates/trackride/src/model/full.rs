//! The whole vehicle on two tracks (DESIGN §1.6): a rigid hull that bounces (z_b), pitches
//! (φ, nose-up positive) and rolls (ψ, positive right side down, about the longitudinal
//! axis through the CG), on two sides that are each the half model's stations, dampers,
//! tyres, contact and track.
//!
//! y is positive to the left; the left track runs at y = +B/2, the right at y = −B/2, and
//! the hull point above station j of a side at y moves z_b + x_j·φ + y·ψ (small angles).
//! Each side is a [`HalfVehicleModel`] built from the side's half vehicle
//! ([`Vehicle::sides`]: half the hull's mass and pitch inertia, the side's overrides) on
//! the side's profile, so that its statics, its radial springs' calibration and its
//! track are those of a side carrying half the hull; its forces come from the one
//! account of a side's physics the half model integrates. With identical terrain under
//! identical sides, both sides' forces are the same doubles, so the hull's equations give
//! the half model's accelerations bit for bit and the roll's stays exactly zero.
//!
//! State vector `[z_b, φ, ψ, z_w,left[1..n], z_w,right[1..n], their rates, the left
//! side's internal states, the right side's]`, positions from the free state.

use super::*;
use crate::road::{Side, TrackPair};

/// Where each quantity sits in the whole vehicle's state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FullLayout {
    /// Road wheels per side n.
    pub wheels: usize,
    /// Internal (series damper) states of the left and the right side.
    pub internal: [usize; 2],
}

/// 0 for the left side, 1 for the right: the order of per-side arrays.
pub fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The letter of a side in column names: `l` or `r`.
pub fn side_letter(side: Side) -> char {
    match side {
        Side::Left => 'l',
        Side::Right => 'r',
    }
}

impl FullLayout {
    /// Index of the hull's vertical position z_b \[m\].
    pub const HULL: usize = 0;
    /// Index of the pitch φ \[rad\].
    pub const PITCH: usize = 1;
    /// Index of the roll ψ \[rad\], positive right side down.
    pub const ROLL: usize = 2;
    /// Number of position coordinates, 3 + 2·n.
    pub fn positions(&self) -> usize {
        3 + 2 * self.wheels
    }
    /// Total state dimension.
    pub fn dim(&self) -> usize {
        2 * self.positions() + self.internal[0] + self.internal[1]
    }
    /// Index of wheel i's position (0-based) on `side`.
    pub fn wheel(&self, side: Side, i: usize) -> usize {
        3 + side_index(side) * self.wheels + i
    }
    /// Index of the velocity of position coordinate j.
    pub fn velocity(&self, j: usize) -> usize {
        self.positions() + j
    }
    /// Index of `side`'s first internal state.
    pub fn internal(&self, side: Side) -> usize {
        2 * self.positions() + if side == Side::Right { self.internal[0] } else { 0 }
    }
    /// Name of state j, for messages (wheels 1-based, as in the output columns).
    pub fn name(&self, j: usize) -> String {
        let p = self.positions();
        if j >= 2 * p {
            let k = j - 2 * p;
            return match k.checked_sub(self.internal[0]) {
                None => format!("damper_state_l{}", k + 1),
                Some(r) => format!("damper_state_r{}", r + 1),
            };
        }
        let (base, prefix) = if j < p { (j, "") } else { (j - p, "v") };
        match base {
            0 => format!("{prefix}z_hull"),
            1 => format!("{prefix}pitch"),
            2 => format!("{prefix}roll"),
            w => {
                let (side, i) = ((w - 3) / self.wheels, (w - 3) % self.wheels);
                format!("{prefix}z_wheel_{}{}", ['l', 'r'][side], i + 1)
            }
        }
    }
}

/// The whole vehicle's static equilibrium, measured from the free state.
#[derive(Debug, Clone, PartialEq)]
pub struct FullStaticEquilibrium {
    /// Hull CG height \[m\] (negative: sinkage).
    pub z_hull: f64,
    /// Pitch \[rad\], nose-up positive.
    pub pitch: f64,
    /// Roll \[rad\], positive right side down.
    pub roll: f64,
    /// Each side's stations at rest, left first: its `z_hull` and `pitch` are those of
    /// the hull's line above the side (z_b ± B/2·ψ, φ).
    pub sides: [StaticEquilibrium; 2],
}

/// The whole vehicle ready to integrate at a given speed over the terrain under its two
/// tracks.
#[derive(Debug, Clone)]
pub struct FullVehicleModel {
    /// State layout.
    pub layout: FullLayout,
    /// The left and the right side.
    sides: [HalfVehicleModel; 2],
    hull_mass: f64,
    pitch_inertia: f64,
    roll_inertia: f64,
    /// 1/m_b, 1/J_y, 1/J_x: the right-hand side multiplies instead of dividing.
    inv_hull_mass: f64,
    inv_pitch_inertia: f64,
    inv_roll_inertia: f64,
    /// B/2 \[m\]: the left track at y = +B/2, the right at −B/2.
    half_track: f64,
    seat_x: f64,
    seat_y: f64,
    seat_height: f64,
    speed: f64,
    /// Why a time integration would not end in bounded time, if it would not.
    too_fast: Option<Error>,
}

impl FullVehicleModel {
    /// Builds the whole vehicle `vehicle` (one with `hull.track_width`) on the terrain
    /// `road` at `speed` [m/s]: each side the [`HalfVehicleModel`] of the side's half
    /// vehicle on the side's profile.
    ///
    /// # Errors
    /// A vehicle without `hull.track_width` (`hull.track_width` missing), or a side's
    /// model's errors (see [`HalfVehicleModel::new`]), naming the side's key.
    pub fn new(vehicle: &Vehicle, road: TrackPair, speed: f64) -> Result<Self> {
        FullVehicleModel::build(vehicle, road, speed, GroundSupply::Now)
    }

    /// As [`FullVehicleModel::new`], each side's effective ground taken from `grounds`
    /// if an earlier model put it there (see [`HalfVehicleModel::with_grounds`]): the
    /// same model to the bit. Identical tracks under identical sides share one ground.
    ///
    /// # Errors
    /// As [`FullVehicleModel::new`].
    pub fn with_grounds(
        vehicle: &Vehicle,
        road: TrackPair,
        speed: f64,
        grounds: &GroundCache,
    ) -> Result<Self> {
        FullVehicleModel::build(vehicle, road, speed, GroundSupply::Cache(grounds))
    }

    pub(crate) fn build(
        vehicle: &Vehicle,
        road: TrackPair,
        speed: f64,
        grounds: GroundSupply,
    ) -> Result<Self> {
        let (Some(whole), Some([left, right])) = (vehicle.hull().whole(), vehicle.sides()) else {
            return Err(Error::missing(
                "hull.track_width",
                "the whole vehicle's track width (m): this vehicle is a half model",
            ));
        };
        let TrackPair {
            left: left_road,
            right: right_road,
        } = road;
        let side = |v: &Vehicle, r: RoadProfile| HalfVehicleModel::build(v, r, speed, grounds);
        let sides = [side(left, left_road)?, side(right, right_road)?];
        let hull = vehicle.hull();
        let half_track = 0.5 * whole.track_width;
        let internal = [sides[0].layout.internal, sides[1].layout.internal];
        let too_fast = sides[0]
            .check_time_scales()
            .err()
            .or_else(|| sides[1].check_time_scales().err())
            .or_else(|| roll_too_fast([left, right], half_track, whole.roll_inertia));
        Ok(FullVehicleModel {
            layout: FullLayout {
                wheels: sides[0].layout.wheels,
                internal,
            },
            sides,
            hull_mass: hull.mass,
            pitch_inertia: hull.pitch_inertia,
            roll_inertia: whole.roll_inertia,
            inv_hull_mass: 1.0 / hull.mass,
            inv_pitch_inertia: 1.0 / hull.pitch_inertia,
            inv_roll_inertia: 1.0 / whole.roll_inertia,
            half_track,
            seat_x: hull.seat_x,
            seat_y: whole.seat_y,
            seat_height: whole.seat_height,
            speed,
            too_fast,
        })
    }

    /// Refuses a time integration whose fastest rate is beyond [`MAX_RATE_PER_S`]: a
    /// side's (see [`HalfVehicleModel::check_time_scales`]) or the hull's roll.
    pub fn check_time_scales(&self) -> Result<()> {
        match &self.too_fast {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    /// The model of one side.
    pub fn side(&self, side: Side) -> &HalfVehicleModel {
        &self.sides[side_index(side)]
    }

    /// The lateral position y \[m\] of a side's track, positive left.
    pub fn track_y(&self, side: Side) -> f64 {
        match side {
            Side::Left => self.half_track,
            Side::Right => -self.half_track,
        }
    }

    /// Forward speed [m/s].
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Diagonal of the mass matrix for the position coordinates:
    /// [m_b (kg), J_y, J_x (kg·m²), m_w (kg) per wheel, left then right].
    pub fn mass_diagonal(&self) -> Vec<f64> {
        let mut m = vec![self.hull_mass, self.pitch_inertia, self.roll_inertia];
        for s in &self.sides {
            m.extend(s.mass_diagonal().into_iter().skip(2));
        }
        m
    }

    /// Evaluates the equations of motion, reporting each station's forces to `station`
    /// (side, 0-based station); returns each side's track load, if any.
    /// `inputs` are the left side's road inputs and the right side's.
    #[inline(always)]
    pub(super) fn evaluate<R: WheelInputs, F: FnMut(Side, usize, &StationState)>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        inputs: &[R; 2],
        station: F,
    ) -> [Option<BeltLoad>; 2] {
        self.evaluate_as::<R, F, true>(y, dydt, inputs, station)
    }

    /// [`Self::evaluate`], with the wheels' tyres and rates only when `WHEELS` (see
    /// [`HalfVehicleModel::side_forces`]): without them the hull's rows of `dydt` are the
    /// same bits and the wheels' rows are not written.
    #[inline(always)]
    fn evaluate_as<R: WheelInputs, F: FnMut(Side, usize, &StationState), const WHEELS: bool>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        inputs: &[R; 2],
        mut station: F,
    ) -> [Option<BeltLoad>; 2] {
        let l = self.layout;
        let (n, p) = (l.wheels, l.positions());
        let (vb, vphi, vpsi) = (y[p], y[p + 1], y[p + 2]);
        let (d_position, rest) = dydt.split_at_mut(p);
        let (d_velocity, d_internal) = rest.split_at_mut(p);
        let (d_hull, d_wheels) = d_position.split_at_mut(3);
        let (d_hull_velocity, d_wheel_velocities) = d_velocity.split_at_mut(3);
        let (d_left, d_right) = d_wheels.split_at_mut(n);
        let (dv_left, dv_right) = d_wheel_velocities.split_at_mut(n);
        let (di_left, di_right) = d_internal.split_at_mut(l.internal[0]);
        let internal = &y[2 * p..];
        let (i_left, i_right) = internal.split_at(l.internal[0]);
        let [left_inputs, right_inputs] = inputs;
        let left = self.side_load::<R, F, WHEELS>(
            Side::Left,
            y,
            d_left,
            dv_left,
            di_left,
            i_left,
            left_inputs,
            &mut station,
        );
        let right = self.side_load::<R, F, WHEELS>(
            Side::Right,
            y,
            d_right,
            dv_right,
            di_right,
            i_right,
            right_inputs,
            &mut station,
        );
        d_hull[0] = vb;
        d_hull[1] = vphi;
        d_hull[2] = vpsi;
        d_hull_velocity[0] = (left.force + right.force) * self.inv_hull_mass - GRAVITY;
        d_hull_velocity[1] = (left.moment + right.moment) * self.inv_pitch_inertia;
        d_hull_velocity[2] = self.half_track * (left.force - right.force) * self.inv_roll_inertia;
        [left.belt, right.belt]
    }

    /// The hull's line above `side` in state `y`: z_b + y·ψ and its rate, the pitch and
    /// its rate.
    #[inline(always)]
    fn side_hull(&self, side: Side, y: &[f64]) -> HullMotion {
        let (p, ys) = (self.layout.positions(), self.track_y(side));
        HullMotion {
            z: y[0] + ys * y[2],
            pitch: y[1],
            vz: y[p] + ys * y[p + 2],
            vpitch: y[p + 1],
        }
    }

    /// One side's forces on the hull and its wheels' and dampers' rates, the hull's line
    /// above the side moving with z_b + y·ψ.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn side_load<R: WheelInputs, F: FnMut(Side, usize, &StationState), const WHEELS: bool>(
        &self,
        side: Side,
        y: &[f64],
        d_wheel: &mut [f64],
        d_wheel_velocity: &mut [f64],
        d_internal: &mut [f64],
        internal: &[f64],
        inputs: &R,
        station: &mut F,
    ) -> SideLoad {
        let l = self.layout;
        let (n, p) = (l.wheels, l.positions());
        let m = &self.sides[side_index(side)];
        let hull = self.side_hull(side, y);
        let first = 3 + side_index(side) * n;
        let state = SideState {
            z_wheel: &y[first..first + n],
            v_wheel: &y[p + first..p + first + n],
            internal,
        };
        let rates = SideRates {
            d_wheel,
            d_wheel_velocity,
            d_internal,
        };
        m.side_forces::<R, _, WHEELS>(hull, state, rates, inputs, |i, s| station(side, i, s))
    }

    /// Right-hand side plus the per-station forces (for output), `stations` holding the
    /// left side's n then the right side's; returns each side's track load, if any.
    pub fn rhs_with_stations(
        &self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        stations: &mut [StationState],
    ) -> [Option<BeltLoad>; 2] {
        let n = self.layout.wheels;
        self.evaluate(y, dydt, &self.road_inputs(t), |side, i, s| {
            stations[side_index(side) * n + i] = *s
        })
    }

    /// The hull's rates at time t \[s\] of state `y` written to `dydt`, the same bits as
    /// [`OdeSystem::rhs`]'s, without evaluating the tyres; the wheels' rows are left as
    /// they were (see [`HalfVehicleModel::hull_rates`]).
    pub(crate) fn hull_rates(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.evaluate_as::<_, _, false>(y, dydt, &self.road_inputs(t), |_, _, _| {});
    }

    /// Each side's road inputs at time t \[s\]: its own profile travelled at the model's speed.
    #[inline(always)]
    fn road_inputs(&self, t: f64) -> [RoadInputs<'_>; 2] {
        [self.sides[0].road_inputs(t), self.sides[1].road_inputs(t)]
    }

    /// Right-hand side with the road inputs under the wheels given directly, for
    /// linearisation and frequency response: `road[k]` the height \[m\] and `road_rate[k]`
    /// its rate dz_r/dt [m/s] under wheel k, the left side's n wheels then the right's
    /// (each of length 2·n), as [`HalfVehicleModel::rhs_with_road`] takes them per side.
    pub fn rhs_with_road(&self, y: &[f64], road: &[f64], road_rate: &[f64], dydt: &mut [f64]) {
        let n = self.layout.wheels;
        let (left, right) = (
            GivenInputs {
                road: &road[..n],
                rate: &road_rate[..n],
            },
            GivenInputs {
                road: &road[n..2 * n],
                rate: &road_rate[n..2 * n],
            },
        );
        self.evaluate(y, dydt, &[left, right], |_, _, _| {});
    }

    /// Seat position forward of the CG \[m\].
    pub fn seat_x(&self) -> f64 {
        self.seat_x
    }

    /// Seat position left of the CG \[m\], y positive left.
    pub fn seat_y(&self) -> f64 {
        self.seat_y
    }

    /// Seat height above the roll axis through the CG \[m\].
    pub fn seat_height(&self) -> f64 {
        self.seat_height
    }

    /// Seat vertical acceleration z_b'' + seat_x·φ'' + seat_y·ψ'' [m/s²] from a state
    /// derivative.
    pub fn seat_acceleration(&self, dydt: &[f64]) -> f64 {
        let p = self.layout.positions();
        dydt[p] + self.seat_x * dydt[p + 1] + self.seat_y * dydt[p + 2]
    }

    /// The seat's lateral acceleration [m/s²], y positive left, as an accelerometer fixed
    /// to the seat reads it: −seat_height·ψ'' from the roll's rotation about the axis
    /// through the CG (a seat above the axis moves right as the right side goes down),
    /// plus g·ψ, gravity's component along the tilted seat's y axis. `roll` is the roll
    /// from the static equilibrium \[rad\] (so that a static tilt, which ISO 2631-1's
    /// weighting removes anyway, does not show), `roll_acceleration` ψ'' [rad/s²].
    pub fn seat_lateral_acceleration(&self, roll: f64, roll_acceleration: f64) -> f64 {
        seat_lateral_acceleration(self.seat_height, roll, roll_acceleration)
    }

    /// Total mechanical energy \[J\]: the hull's kinetic and gravitational energy and each
    /// side's (see [`HalfVehicleModel::mechanical_energy`]). Dampers only remove it.
    pub fn mechanical_energy(&self, t: f64, y: &[f64]) -> f64 {
        let l = self.layout;
        let (n, p) = (l.wheels, l.positions());
        let (zb, phi, psi) = (y[0], y[1], y[2]);
        let (vb, vphi, vpsi) = (y[p], y[p + 1], y[p + 2]);
        let mut e = 0.5 * self.hull_mass * vb * vb
            + 0.5 * self.pitch_inertia * vphi * vphi
            + 0.5 * self.roll_inertia * vpsi * vpsi
            + self.hull_mass * GRAVITY * zb;
        for side in Side::BOTH {
            let first = 3 + side_index(side) * n;
            let k = l.internal[side_index(side)];
            let from = l.internal(side);
            let state = SideState {
                z_wheel: &y[first..first + n],
                v_wheel: &y[p + first..p + first + n],
                internal: &y[from..from + k],
            };
            let zs = zb + self.track_y(side) * psi;
            self.sides[side_index(side)].add_side_energy(&mut e, t, zs, phi, state);
        }
        e
    }

    /// The static equilibrium on the terrain under the wheels at t = 0: each side's half
    /// equilibrium (each side carries half the hull: the roll's balance requires it), the
    /// hull placed through the two sides' lines (z_b their mean, ψ their difference over
    /// B). When the sides rest at different pitches (sides whose springs or tyres differ),
    /// Newton's method on the whole vehicle's forces then finds the common pitch; the
    /// tracks keep the static lengths of their sides' half equilibria.
    ///
    /// # Errors
    /// A side's statics' (see [`HalfVehicleModel::static_equilibrium`]), or Newton's failure.
    pub fn static_equilibrium(&self) -> Result<FullStaticEquilibrium> {
        let left = self.sides[0].static_equilibrium()?;
        let right = self.sides[1].static_equilibrium()?;
        self.joined(left, right, None)
    }

    /// Settles the whole vehicle at rest on level ground of height `ground[k]` \[m\] under
    /// each wheel, the left side's n stations first, then the right side's (a
    /// co-simulation host's road inputs at its start): each side settled on its ground as
    /// [`HalfVehicleModel::settle_on`] does (its track's ends fixed to the hull there),
    /// the hull then placed as [`FullVehicleModel::static_equilibrium`] places it, so that
    /// a run starting from it starts at rest.
    ///
    /// # Errors
    /// A ground of other than 2·n heights (`road_height`), a side's statics' (see
    /// [`HalfVehicleModel::settle_on`]), or Newton's failure.
    pub fn settle_on(&mut self, ground: &[f64]) -> Result<FullStaticEquilibrium> {
        let n = self.layout.wheels;
        if ground.len() != 2 * n {
            return Err(Error::invalid(
                "road_height",
                format!("{} heights", ground.len()),
                format!("one height per road wheel of both sides, {}", 2 * n),
            ));
        }
        let left = self.sides[0].settle_on(&ground[..n])?;
        let right = self.sides[1].settle_on(&ground[n..])?;
        self.joined(left, right, Some(ground))
    }

    /// The hull through the two sides' lines at rest, `left` and `right`, on the model's
    /// own road at t = 0 or on the level `ground` under each wheel (left side first).
    fn joined(
        &self,
        left: StaticEquilibrium,
        right: StaticEquilibrium,
        ground: Option<&[f64]>,
    ) -> Result<FullStaticEquilibrium> {
        let z_hull = 0.5 * (left.z_hull + right.z_hull);
        let roll = (left.z_hull - right.z_hull) / (2.0 * self.half_track);
        if left.pitch == right.pitch {
            return Ok(FullStaticEquilibrium {
                z_hull,
                pitch: left.pitch,
                roll,
                sides: [left, right],
            });
        }
        let mut eq = FullStaticEquilibrium {
            z_hull,
            pitch: 0.5 * (left.pitch + right.pitch),
            roll,
            sides: [left, right],
        };
        let n = self.layout.wheels;
        let zeros = vec![0.0; 2 * n];
        let level = ground.map(|g| level_inputs(g, &zeros, n));
        // At rest: each side's own road where it lies at t = 0, standing still, so that
        // the tyres' damping does not see the road's rate under the moving vehicle (the
        // half model's statics do not either).
        let standing = Side::BOTH.map(|side| self.side(side).road_inputs_at(0.0, 0.0));
        let rhs = |y: &[f64], dydt: &mut [f64], stations: &mut [StationState]| {
            let report = |side: Side, i: usize, s: &StationState| stations[side_index(side) * n + i] = *s;
            match &level {
                Some(level) => self.evaluate(y, dydt, level, report),
                None => self.evaluate(y, dydt, &standing, report),
            };
        };
        let mut stations = vec![StationState::default(); 2 * n];
        let y = self.settle(self.rest_state(&eq), |y, dydt| rhs(y, dydt, &mut stations))?;
        let mut dydt = vec![0.0; self.layout.dim()];
        rhs(&y, &mut dydt, &mut stations);
        eq.z_hull = y[0];
        eq.pitch = y[1];
        eq.roll = y[2];
        for side in Side::BOTH {
            let s = side_index(side);
            let rest = &mut eq.sides[s];
            rest.z_hull = y[0] + self.track_y(side) * y[2];
            rest.pitch = y[1];
            for i in 0..n {
                rest.z_wheel[i] = y[self.layout.wheel(side, i)];
                rest.susp_defl[i] = stations[s * n + i].deflection;
                rest.tire_force[i] = stations[s * n + i].tire_force;
            }
        }
        Ok(eq)
    }

    /// Newton's method on the positions of `y` (at rest) until every generalised force
    /// balances under the right-hand side `rhs`, with a Jacobian by central differences.
    fn settle<F: FnMut(&[f64], &mut [f64])>(&self, mut y: Vec<f64>, mut rhs: F) -> Result<Vec<f64>> {
        let p = self.layout.positions();
        let mass = self.mass_diagonal();
        let weight = (self.hull_mass + mass[3..].iter().sum::<f64>()) * GRAVITY;
        let mut dydt = vec![0.0; self.layout.dim()];
        let mut residual = |y: &[f64], r: &mut [f64]| {
            rhs(y, &mut dydt);
            for j in 0..p {
                r[j] = mass[j] * dydt[p + j];
            }
        };
        let norm = |r: &[f64]| r.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let (mut r, mut plus, mut minus) = (vec![0.0; p], vec![0.0; p], vec![0.0; p]);
        let mut jac = vec![0.0; p * p];
        residual(&y, &mut r);
        let mut iterations = 0;
        while norm(&r) > 1e-10 * weight {
            if iterations >= 50 {
                return Err(StaticsError::NotConverged {
                    iterations,
                    residual: norm(&r),
                }
                .into());
            }
            iterations += 1;
            for j in 0..p {
                let h = 1e-7;
                let q = y[j];
                y[j] = q + h;
                residual(&y, &mut plus);
                y[j] = q - h;
                residual(&y, &mut minus);
                y[j] = q;
                for i in 0..p {
                    jac[i * p + j] = (plus[i] - minus[i]) / (2.0 * h);
                }
            }
            let minus_r: Vec<f64> = r.iter().map(|v| -v).collect();
            let step = linalg::solve(&jac, &minus_r, p).ok_or(StaticsError::SingularStiffness {
                iterations,
                residual: norm(&r),
            })?;
            let before = norm(&r);
            let mut lambda = 1.0;
            let start = y.clone();
            loop {
                for j in 0..p {
                    y[j] = start[j] + lambda * step[j];
                }
                residual(&y, &mut r);
                if norm(&r) < before || lambda < 1e-6 {
                    break;
                }
                lambda *= 0.5;
            }
        }
        Ok(y)
    }

    /// The state vector at rest in the given equilibrium.
    pub fn rest_state(&self, eq: &FullStaticEquilibrium) -> Vec<f64> {
        let mut y = vec![0.0; self.layout.dim()];
        y[FullLayout::HULL] = eq.z_hull;
        y[FullLayout::PITCH] = eq.pitch;
        y[FullLayout::ROLL] = eq.roll;
        for side in Side::BOTH {
            let first = self.layout.wheel(side, 0);
            let z = &eq.sides[side_index(side)].z_wheel;
            y[first..first + z.len()].copy_from_slice(z);
        }
        y
    }
}

/// The lateral acceleration [m/s²] of a seat `seat_height` \[m\] above the roll axis, as
/// [`FullVehicleModel::seat_lateral_acceleration`] defines it: linear in the roll \[rad\]
/// and its acceleration [rad/s²], so that it applies to complex amplitudes part by part.
pub(crate) fn seat_lateral_acceleration(seat_height: f64, roll: f64, roll_acceleration: f64) -> f64 {
    -seat_height * roll_acceleration + GRAVITY * roll
}

/// Why the hull's roll would be faster than an explicit solver follows in bounded time,
/// if it would: ω² ≤ Σ k_max·(B/2)²/J_x over both sides' stations, with each side's
/// stiffest spring rate.
fn roll_too_fast(sides: [&Vehicle; 2], half_track: f64, roll_inertia: f64) -> Option<Error> {
    let sum: f64 = sides
        .iter()
        .map(|v| v.wheel_count() as f64 * v.spring().stiffest(v.torsion_bar()).3)
        .sum();
    let rate = (sum * half_track * half_track / roll_inertia).sqrt();
    (rate.is_nan() || rate > MAX_RATE_PER_S).then(|| {
        let short = crate::error::short_num;
        Error::invalid(
            "hull.roll_inertia",
            format!("{} kg·m²", short(roll_inertia)),
            format!(
                "a roll inertia for which the hull's roll stays below {} 1/s: it reaches {} 1/s, \
                 faster than an explicit solver follows in bounded time; at least {} kg·m²",
                short(MAX_RATE_PER_S),
                short(rate),
                short(roll_inertia * (rate / MAX_RATE_PER_S).powi(2))
            ),
        )
    })
}

impl OdeSystem for FullVehicleModel {
    fn dim(&self) -> usize {
        self.layout.dim()
    }
    #[inline]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.evaluate(y, dydt, &self.road_inputs(t), |_, _, _| {});
    }
    fn smoothness(&self) -> Smoothness {
        self.sides[0].smoothness().min(self.sides[1].smoothness())
    }
    fn kink_coordinates(&self) -> usize {
        self.sides.iter().map(HalfVehicleModel::side_kink_count).sum()
    }
    fn kink_values(&self, _t: f64, y: &[f64], c: &mut [f64]) {
        let (n, p) = (self.layout.wheels, self.layout.positions());
        let split = self.sides[0].side_kink_count();
        let (left, right) = c.split_at_mut(split);
        for (side, c) in [(Side::Left, left), (Side::Right, right)] {
            let hull = self.side_hull(side, y);
            let first = 3 + side_index(side) * n;
            let (z, v) = (&y[first..first + n], &y[p + first..p + first + n]);
            self.sides[side_index(side)].side_kinks(hull, z, v, c);
        }
    }
    fn kink_knots(&self, j: usize) -> &[f64] {
        let split = self.sides[0].side_kink_count();
        if j < split {
            self.sides[0].side_kink_knots(j)
        } else {
            self.sides[1].side_kink_knots(j - split)
        }
    }
    fn state_name(&self, i: usize) -> String {
        let p = self.layout.positions();
        if i >= 2 * p {
            for side in Side::BOTH {
                let from = self.layout.internal(side);
                let k = self.layout.internal[side_index(side)];
                if (from..from + k).contains(&i) {
                    if let Some(station) = self.sides[side_index(side)].internal_station(i - from) {
                        return format!("damper_deflection_{}{}", side_letter(side), station + 1);
                    }
                }
            }
        }
        self.layout.name(i)
    }
}

#[cfg(test)]
#[path = "full_tests.rs"]
mod tests;
