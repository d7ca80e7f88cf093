//! The road inputs under the wheels: travelled along the model's road, given per wheel
//! (linearisation), or held over a co-simulation step with damper commands.

use super::*;
use crate::road::Side;

/// The road inputs of one evaluation, under every wheel.
pub(super) trait WheelInputs {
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
pub(super) struct RoadInputs<'a> {
    pub(super) position: TrackPosition<'a>,
    pub(super) speed: f64,
    pub(super) ceiling: Option<&'a RoadCeiling>,
}

/// The profile around one wheel at ground coordinate `x`.
pub(super) struct RoadUnder<'a> {
    pub(super) profile: &'a RoadProfile,
    pub(super) x: f64,
    pub(super) speed: f64,
    pub(super) ceiling: f64,
}

impl ContactTerrain for RoadUnder<'_> {
    #[inline]
    fn at(&self, u: f64) -> (f64, f64) {
        let (z, slope) = self.profile.height_and_slope(self.x + u);
        (z, self.speed * slope)
    }
    #[inline]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
    #[inline]
    fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, visit: F) {
        road_pieces(self.profile, self.x, self.speed, lo, hi, visit);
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
        let (z, slope) = self.position.height_and_damper_slope(i);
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
pub(super) struct GivenInputs<'a> {
    pub(super) road: &'a [f64],
    pub(super) rate: &'a [f64],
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
/// For the whole vehicle ([`DrivenFullModel`]) every per-station vector holds 2·n
/// values, the left side's n stations first, then the right side's.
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
                    inner: m.road_inputs_at(x, self.inputs.speed),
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
    fn kink_coordinates(&self) -> usize {
        self.model.kink_coordinates()
    }
    fn kink_values(&self, t: f64, y: &[f64], c: &mut [f64]) {
        self.model.kink_values(t, &y[..self.model.dim()], c);
    }
    fn kink_knots(&self, j: usize) -> &[f64] {
        self.model.kink_knots(j)
    }
}

/// Each side's road heights `road` \[m\] and rates `rate` [m/s] given directly, the left
/// side's n wheels first, then the right side's.
pub(super) fn level_inputs<'a>(road: &'a [f64], rate: &'a [f64], n: usize) -> [GivenInputs<'a>; 2] {
    [0, 1].map(|k| GivenInputs {
        road: &road[k * n..(k + 1) * n],
        rate: &rate[k * n..(k + 1) * n],
    })
}

/// The whole vehicle driven by [`HeldInputs`] of 2·n stations, the left side's n first
/// and then the right side's (the order of the whole vehicle's wheel columns), as an
/// ODE: the model's state and, last, the distance travelled by the front wheels X \[m\]
/// (dX/dt = speed), which places each side's own road under its wheels when the speed
/// varies. With given road heights each side's wheels meet those under them; the same
/// heights under both sides give both sides' forces as the same doubles, so the roll
/// stays exactly zero.
#[derive(Debug, Clone, Copy)]
pub struct DrivenFullModel<'m> {
    model: &'m FullVehicleModel,
    inputs: &'m HeldInputs,
}

impl<'m> DrivenFullModel<'m> {
    /// The whole vehicle with these inputs held (of 2·n stations, left side first).
    pub fn new(model: &'m FullVehicleModel, inputs: &'m HeldInputs) -> DrivenFullModel<'m> {
        DrivenFullModel { model, inputs }
    }

    /// The right-hand side plus each station's forces (for outputs), `stations` holding
    /// the left side's n then the right side's; returns each side's track load, if any.
    pub fn rhs_with_stations(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        stations: &mut [StationState],
    ) -> [Option<BeltLoad>; 2] {
        let (dim, n) = (self.model.dim(), self.model.layout.wheels);
        dydt[dim] = self.inputs.speed;
        self.evaluate(y, &mut dydt[..dim], |side, i, s| {
            stations[side_index(side) * n + i] = *s
        })
    }

    #[inline]
    fn evaluate<F: FnMut(Side, usize, &StationState)>(
        &self,
        y: &[f64],
        dydt: &mut [f64],
        station: F,
    ) -> [Option<BeltLoad>; 2] {
        let m = self.model;
        let (dim, n) = (m.dim(), m.layout.wheels);
        let commands = |k: usize| self.inputs.damper_command.get(k * n..).unwrap_or(&[]);
        match &self.inputs.road {
            Some(road) => {
                let [left, right] = level_inputs(road, &self.inputs.road_rate, n);
                let given = [
                    Commanded {
                        inner: left,
                        commands: commands(0),
                    },
                    Commanded {
                        inner: right,
                        commands: commands(1),
                    },
                ];
                m.evaluate(&y[..dim], dydt, &given, station)
            }
            None => {
                let (x, speed) = (y[dim], self.inputs.speed);
                let own = Side::BOTH.map(|side| Commanded {
                    inner: m.side(side).road_inputs_at(x, speed),
                    commands: commands(side_index(side)),
                });
                m.evaluate(&y[..dim], dydt, &own, station)
            }
        }
    }
}

impl OdeSystem for DrivenFullModel<'_> {
    fn dim(&self) -> usize {
        self.model.dim() + 1
    }
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        let dim = self.model.dim();
        dydt[dim] = self.inputs.speed;
        self.evaluate(y, &mut dydt[..dim], |_, _, _| {});
    }
    fn state_name(&self, i: usize) -> String {
        if i == self.model.dim() {
            "distance".into()
        } else {
            self.model.state_name(i)
        }
    }
    fn kink_coordinates(&self) -> usize {
        self.model.kink_coordinates()
    }
    fn kink_values(&self, t: f64, y: &[f64], c: &mut [f64]) {
        self.model.kink_values(t, &y[..self.model.dim()], c);
    }
    fn kink_knots(&self, j: usize) -> &[f64] {
        self.model.kink_knots(j)
    }
}

/// Wheel inputs with damper force commands added.
pub(super) struct Commanded<'c, W> {
    pub(super) inner: W,
    pub(super) commands: &'c [f64],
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
