//! One output sample of a run (hull, roll, each wheel), its columns, and the builder
//! that fills it from the model's state.

use super::*;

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
    /// Track tension \[N\], if the vehicle has a track (the last column); of the left
    /// track for the whole vehicle.
    pub track_tension: Option<f64>,
    /// The whole vehicle's roll, the seat's lateral acceleration and the right track's
    /// tension (`None` for the half model); `wheels` then holds the left side's stations
    /// and then the right side's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll: Option<RollSample>,
}

/// The whole vehicle's quantities of one output sample beyond the half model's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RollSample {
    /// Hull roll from static equilibrium \[rad\], positive right side down.
    pub roll: f64,
    /// Roll rate [rad/s].
    pub vroll: f64,
    /// Roll acceleration [rad/s²].
    pub acc_roll: f64,
    /// The seat's lateral acceleration [m/s²], y positive left, as a seat accelerometer
    /// reads it: −seat_height·ψ'' + g·ψ (ψ from static equilibrium), see
    /// [`FullVehicleModel::seat_lateral_acceleration`].
    pub acc_seat_y: f64,
    /// The right track's tension \[N\], if the vehicle has a track.
    pub track_tension_right: Option<f64>,
}

/// A column's name and the field it reads.
type Column<S> = (&'static str, fn(&S) -> f64);

/// The hull's columns of a sample, in the output order: each name with its field. With
/// [`WHEEL_COLUMNS`] and [`TRACK_TENSION_COLUMN`] the one table that the time series'
/// header, its rows and the FMU's outputs are read from.
const HULL_COLUMNS: [Column<Sample>; 9] = [
    ("t", |s| s.t),
    ("x", |s| s.x),
    ("z_hull", |s| s.z_hull),
    ("pitch", |s| s.pitch),
    ("vz_hull", |s| s.vz_hull),
    ("vpitch", |s| s.vpitch),
    ("acc_hull", |s| s.acc_hull),
    ("acc_pitch", |s| s.acc_pitch),
    ("acc_seat", |s| s.acc_seat),
];

/// Each wheel's columns, in the output order (named `{name}_{i}`, i from 1 at the front).
const WHEEL_COLUMNS: [Column<WheelSample>; 6] = [
    ("road", |w| w.road),
    ("z_wheel", |w| w.z_wheel),
    ("susp_defl", |w| w.susp_defl),
    ("spring_force", |w| w.spring_force),
    ("damper_force", |w| w.damper_force),
    ("tire_force", |w| w.tire_force),
];

/// The last column, present when the vehicle has a track.
const TRACK_TENSION_COLUMN: &str = "track_tension";

/// The whole vehicle's columns after the hull's, in the output order.
const ROLL_COLUMNS: [Column<RollSample>; 4] = [
    ("roll", |r| r.roll),
    ("vroll", |r| r.vroll),
    ("acc_roll", |r| r.acc_roll),
    ("acc_seat_y", |r| r.acc_seat_y),
];

impl Sample {
    /// An empty sample of the model's shape: one [`WheelSample`] per station, and a track
    /// tension if the model has a track.
    pub fn of(model: &HalfVehicleModel) -> Sample {
        Sample {
            wheels: vec![WheelSample::default(); model.layout.wheels],
            track_tension: model.track_belt().map(|_| 0.0),
            ..Sample::default()
        }
    }

    /// Column names of the time-series file, in order (the output contract), without
    /// the track tension (see [`Sample::columns`]).
    pub fn column_names(wheels: usize) -> Vec<String> {
        Sample::columns(wheels, false)
    }

    /// Every column name of a sample of the whole vehicle with `wheels` stations per side,
    /// in order: the hull's columns, `roll, vroll, acc_roll, acc_seat_y`, each station's
    /// columns of the left side (`road_l1`, `z_wheel_l1`, …) then of the right (`_r1`, …),
    /// and with a track `track_tension_l, track_tension_r`.
    pub fn full_columns(wheels: usize, track: bool) -> Vec<String> {
        let mut c: Vec<String> = HULL_COLUMNS.iter().map(|(name, _)| name.to_string()).collect();
        c.extend(ROLL_COLUMNS.iter().map(|(name, _)| name.to_string()));
        for side in Side::BOTH {
            let l = side_letter(side);
            for i in 1..=wheels {
                c.extend(WHEEL_COLUMNS.iter().map(|(name, _)| format!("{name}_{l}{i}")));
            }
        }
        if track {
            c.extend(Side::BOTH.map(|side| format!("{TRACK_TENSION_COLUMN}_{}", side_letter(side))));
        }
        c
    }

    /// Every column name of a sample of `wheels` stations, in order: [`Sample::column_names`],
    /// then `track_tension` if `track`. [`Sample::value`] reads them by index.
    pub fn columns(wheels: usize, track: bool) -> Vec<String> {
        let mut c: Vec<String> = HULL_COLUMNS.iter().map(|(name, _)| name.to_string()).collect();
        for i in 1..=wheels {
            c.extend(WHEEL_COLUMNS.iter().map(|(name, _)| format!("{name}_{i}")));
        }
        if track {
            c.push(TRACK_TENSION_COLUMN.into());
        }
        c
    }

    /// The value of column `column` (an index into [`Sample::columns`] of this sample's
    /// stations and track), `None` beyond the last.
    pub fn value(&self, column: usize) -> Option<f64> {
        let (hull, wheel) = (HULL_COLUMNS.len(), WHEEL_COLUMNS.len());
        if let Some((_, field)) = HULL_COLUMNS.get(column) {
            return Some(field(self));
        }
        let c = column - hull;
        if let Some(roll) = &self.roll {
            if let Some((_, field)) = ROLL_COLUMNS.get(c) {
                return Some(field(roll));
            }
            let c = c - ROLL_COLUMNS.len();
            return match self.wheels.get(c / wheel) {
                Some(w) => Some(WHEEL_COLUMNS[c % wheel].1(w)),
                None if c == self.wheels.len() * wheel => self.track_tension,
                None if c == self.wheels.len() * wheel + 1 => roll.track_tension_right,
                None => None,
            };
        }
        match self.wheels.get(c / wheel) {
            Some(w) => Some(WHEEL_COLUMNS[c % wheel].1(w)),
            None if c == self.wheels.len() * wheel => self.track_tension,
            None => None,
        }
    }

    /// Writes the values in [`Simulation::column_names`] order into `row` (cleared first).
    pub fn values_into(&self, row: &mut Vec<f64>) {
        row.clear();
        row.extend(HULL_COLUMNS.iter().map(|(_, field)| field(self)));
        if let Some(roll) = &self.roll {
            row.extend(ROLL_COLUMNS.iter().map(|(_, field)| field(roll)));
        }
        for w in &self.wheels {
            row.extend(WHEEL_COLUMNS.iter().map(|(_, field)| field(w)));
        }
        if let Some(t) = self.track_tension {
            row.push(t);
        }
        if let Some(t) = self.roll.and_then(|r| r.track_tension_right) {
            row.push(t);
        }
    }

    /// An empty sample of the whole vehicle's shape: both sides' stations, roll, and each
    /// track's tension if the vehicle has tracks.
    pub fn of_full(model: &FullVehicleModel) -> Sample {
        let track = model.side(Side::Left).track_belt().map(|_| 0.0);
        Sample {
            wheels: vec![WheelSample::default(); 2 * model.layout.wheels],
            track_tension: track,
            roll: Some(RollSample {
                track_tension_right: track,
                ..RollSample::default()
            }),
            ..Sample::default()
        }
    }
}

/// Fills a [`Sample`] from the model's state: the one place where outputs are computed,
/// for [`Simulation::run`]'s samples as for a co-simulation step's (the FMU's outputs).
/// Holds the buffers it evaluates the model into, so that filling allocates nothing.
#[derive(Debug, Clone)]
pub struct SampleBuilder {
    sample: Sample,
    /// The state derivative: the model's, then dX/dt when driven.
    dydt: Vec<f64>,
    stations: Vec<StationState>,
}

impl SampleBuilder {
    /// A builder for samples of `model`.
    pub fn new(model: &HalfVehicleModel) -> SampleBuilder {
        SampleBuilder {
            sample: Sample::of(model),
            dydt: vec![0.0; model.dim() + 1],
            stations: vec![StationState::default(); model.layout.wheels],
        }
    }

    /// The sample at time t \[s\] of state `y` (the model's, absolute from the free state)
    /// on the model's own road at its own speed (distance x = v·t), measured from `eq`.
    #[inline]
    pub fn fill(&mut self, model: &HalfVehicleModel, eq: &StaticEquilibrium, t: f64, y: &[f64]) -> &Sample {
        let n = model.dim();
        let belt = model.rhs_with_stations(t, y, &mut self.dydt[..n], &mut self.stations);
        self.finish(model, eq, t, model.speed() * t, y, belt)
    }

    /// The sample at time t \[s\] of the state `y` of the model driven by `inputs` (a
    /// [`DrivenModel`]'s: the model's state, then the distance travelled X \[m\], which is
    /// the sample's x), measured from `eq`.
    pub fn fill_driven(
        &mut self,
        model: &HalfVehicleModel,
        inputs: &HeldInputs,
        eq: &StaticEquilibrium,
        t: f64,
        y: &[f64],
    ) -> &Sample {
        let n = model.dim();
        let belt = DrivenModel::new(model, inputs).rhs_with_stations(y, &mut self.dydt, &mut self.stations);
        self.finish(model, eq, t, y[n], &y[..n], belt)
    }

    /// A builder for samples of the whole vehicle `model`.
    pub fn for_full(model: &FullVehicleModel) -> SampleBuilder {
        SampleBuilder {
            sample: Sample::of_full(model),
            dydt: vec![0.0; model.dim() + 1],
            stations: vec![StationState::default(); 2 * model.layout.wheels],
        }
    }

    /// The sample at time t \[s\] of the state `y` of the whole vehicle driven by `inputs`
    /// (a [`DrivenFullModel`]'s: the model's state, then the distance travelled X \[m\],
    /// which is the sample's x), measured from `eq`; the wheels of the left side, then
    /// the right's.
    pub fn fill_full_driven(
        &mut self,
        m: &FullVehicleModel,
        inputs: &HeldInputs,
        eq: &FullStaticEquilibrium,
        t: f64,
        y: &[f64],
    ) -> &Sample {
        let dim = m.dim();
        let belts = DrivenFullModel::new(m, inputs).rhs_with_stations(y, &mut self.dydt, &mut self.stations);
        self.finish_full(m, eq, t, y[dim], &y[..dim], belts)
    }

    /// The sample at time t \[s\] of the whole vehicle's state `y` (absolute, from the
    /// free state), measured from `eq`; the wheels of the left side, then the right's.
    #[inline]
    pub fn fill_full(
        &mut self,
        m: &FullVehicleModel,
        eq: &FullStaticEquilibrium,
        t: f64,
        y: &[f64],
    ) -> &Sample {
        let belts = m.rhs_with_stations(t, y, &mut self.dydt[..m.dim()], &mut self.stations);
        self.finish_full(m, eq, t, m.speed() * t, y, belts)
    }

    #[inline]
    fn finish_full(
        &mut self,
        m: &FullVehicleModel,
        eq: &FullStaticEquilibrium,
        t: f64,
        x: f64,
        y: &[f64],
        belts: [Option<BeltLoad>; 2],
    ) -> &Sample {
        self.finish_full_motion(m, eq, t, x, y);
        let n = m.layout.wheels;
        let sample = &mut self.sample;
        for side in Side::BOTH {
            let k = side_index(side);
            let rest = &eq.sides[k];
            for i in 0..n {
                let s = &self.stations[k * n + i];
                let w = &mut sample.wheels[k * n + i];
                w.road = s.road;
                w.susp_defl = s.deflection - rest.susp_defl[i];
                w.spring_force = s.spring_force;
                w.damper_force = s.damper_force;
                w.tire_force = s.tire_force;
            }
        }
        if let (Some(tension), Some(load)) = (&mut sample.track_tension, belts[0]) {
            *tension = load.tension;
        }
        if let (Some(r), Some(load)) = (&mut sample.roll, belts[1]) {
            if let Some(tension) = &mut r.track_tension_right {
                *tension = load.tension;
            }
        }
        sample
    }

    /// The whole vehicle's motion in the sample (see [`Self::finish_motion`]), with the
    /// roll and the seat's lateral acceleration.
    #[inline]
    fn finish_full_motion(
        &mut self,
        m: &FullVehicleModel,
        eq: &FullStaticEquilibrium,
        t: f64,
        x: f64,
        y: &[f64],
    ) {
        let l = m.layout;
        let (n, p) = (l.wheels, l.positions());
        let dy = &self.dydt;
        let sample = &mut self.sample;
        sample.t = t;
        sample.x = x;
        sample.z_hull = y[FullLayout::HULL] - eq.z_hull;
        sample.pitch = y[FullLayout::PITCH] - eq.pitch;
        sample.vz_hull = y[p + FullLayout::HULL];
        sample.vpitch = y[p + FullLayout::PITCH];
        sample.acc_hull = dy[p];
        sample.acc_pitch = dy[p + 1];
        sample.acc_seat = m.seat_acceleration(dy);
        let roll = y[FullLayout::ROLL] - eq.roll;
        for side in Side::BOTH {
            let k = side_index(side);
            let rest = &eq.sides[k];
            for i in 0..n {
                sample.wheels[k * n + i].z_wheel = y[l.wheel(side, i)] - rest.z_wheel[i];
            }
        }
        if let Some(r) = &mut sample.roll {
            r.roll = roll;
            r.vroll = y[p + FullLayout::ROLL];
            r.acc_roll = dy[p + 2];
            r.acc_seat_y = m.seat_lateral_acceleration(roll, dy[p + 2]);
        }
    }

    /// The last sample filled.
    pub fn sample(&self) -> &Sample {
        &self.sample
    }

    #[inline]
    fn finish(
        &mut self,
        m: &HalfVehicleModel,
        eq: &StaticEquilibrium,
        t: f64,
        x: f64,
        y: &[f64],
        belt: Option<BeltLoad>,
    ) -> &Sample {
        self.finish_motion(m, eq, t, x, y);
        let sample = &mut self.sample;
        for (i, (w, s)) in sample.wheels.iter_mut().zip(&self.stations).enumerate() {
            w.road = s.road;
            w.susp_defl = s.deflection - eq.susp_defl[i];
            w.spring_force = s.spring_force;
            w.damper_force = s.damper_force;
            w.tire_force = s.tire_force;
        }
        if let (Some(tension), Some(load)) = (&mut sample.track_tension, belt) {
            *tension = load.tension;
        }
        sample
    }

    /// The sample's motion, read from the state and the hull's rows of `dydt`: time,
    /// distance, the hull's displacements, rates and accelerations, the seat's
    /// acceleration and the wheels' heights.
    #[inline]
    fn finish_motion(&mut self, m: &HalfVehicleModel, eq: &StaticEquilibrium, t: f64, x: f64, y: &[f64]) {
        let p = m.layout.positions();
        let dy = &self.dydt;
        let sample = &mut self.sample;
        sample.t = t;
        sample.x = x;
        let state = m.layout.view(y);
        sample.z_hull = state.z_hull() - eq.z_hull;
        sample.pitch = state.pitch() - eq.pitch;
        sample.vz_hull = state.vz_hull();
        sample.vpitch = state.vpitch();
        sample.acc_hull = dy[p];
        sample.acc_pitch = dy[p + 1];
        sample.acc_seat = m.seat_acceleration(dy);
        for (i, w) in sample.wheels.iter_mut().enumerate() {
            w.z_wheel = state.z_wheels()[i] - eq.z_wheel[i];
        }
    }

    /// The motion of the sample at time t \[s\] of state `y`, as [`Self::fill`] gives it
    /// (the same bits), without the tyres: the wheels' road, deflection and forces and
    /// the track's tension are left from the last full sample. For the shock grid's
    /// samples, which need only the seat's acceleration and the divergence check's states.
    #[inline]
    pub(super) fn fill_motion(
        &mut self,
        model: &HalfVehicleModel,
        eq: &StaticEquilibrium,
        t: f64,
        y: &[f64],
    ) -> &Sample {
        model.hull_rates(t, y, &mut self.dydt[..model.dim()]);
        self.finish_motion(model, eq, t, model.speed() * t, y);
        &self.sample
    }

    /// The whole vehicle's [`Self::fill_motion`]: its motion (hull, roll, the seat's
    /// accelerations, the wheels' heights) the same bits as [`Self::fill_full`]'s.
    #[inline]
    pub(super) fn fill_full_motion(
        &mut self,
        m: &FullVehicleModel,
        eq: &FullStaticEquilibrium,
        t: f64,
        y: &[f64],
    ) -> &Sample {
        m.hull_rates(t, y, &mut self.dydt[..m.dim()]);
        self.finish_full_motion(m, eq, t, m.speed() * t, y);
        &self.sample
    }
}
