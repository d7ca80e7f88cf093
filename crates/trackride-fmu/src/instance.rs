//! One FMU instance in safe Rust: parameters, inputs, the stepping model and its outputs.
//! The C layer (`ffi`) only converts arguments and turns errors into `fmi2Error` with a
//! logged message.

use std::cell::RefCell;
use std::ops::ControlFlow;
use std::sync::Arc;

use trackride::comfort::{ComfortMeter, ShockMeter, Weighting};
use trackride::road::{Side, TrackPair};
use trackride::simulation::{
    DrivenFullModel, DrivenModel, FullStaticEquilibrium, FullVehicleModel, HalfVehicleModel, HeldInputs,
    RoadBreakpoints, Sample, SampleBuilder, SeatGrid, StaticEquilibrium, TrackStepBreakpoints, SHOCK_RATE_HZ,
    STATISTICS_RATE_HZ,
};
use trackride::solver::{Breakpoints, OdeSystem, SolverSettings, Step, Stepper};
use trackride::vehicle::{Contact, KeyValue};
use trackride::{RoadProfile, RoadSpec};

use crate::error::{Call, FmuError, Result, TimeArg, VarType};
use crate::phase::Phase;
use crate::variables::{Causality, Interface, Out, Role, Start};

/// An instance: the interface it serves and its mutable state.
#[derive(Debug)]
pub struct Instance {
    /// The variables, shared with saved states.
    pub iface: Arc<Interface>,
    /// Everything `fmi2GetFMUstate` saves.
    pub sim: Sim,
    /// Warnings for the logger, taken by the C layer after each call.
    pub warnings: Vec<String>,
}

/// The complete mutable state of an instance; a clone is a saved FMU state (the
/// built model is shared, the stepper copied: a clone continues bit for bit).
#[derive(Debug, Clone)]
pub struct Sim {
    /// State-machine phase.
    pub phase: Phase,
    /// Real values by value reference (parameters, inputs, last outputs).
    values: Vec<f64>,
    /// First derivatives of the inputs by value reference (0 unless set).
    derivatives: Vec<f64>,
    /// The internal road's spec (`road.spec`).
    road_spec: String,
    /// The integrator's name (`solver`), read by the library when the model is built.
    solver: String,
    /// `fmi2SetupExperiment`'s start time \[s\].
    start_time: f64,
    /// Its stop time \[s\], if defined.
    stop_time: Option<f64>,
    /// Its relative tolerance [-], if defined: the integrator's while `solver.rtol` has its default.
    tolerance: Option<f64>,
    /// The running model, from initialisation on.
    run: Option<Run>,
}

/// The vehicle an FMU steps, with the static equilibrium its outputs are measured from.
#[derive(Debug)]
enum Body {
    /// The half model.
    Half(Box<(HalfVehicleModel, StaticEquilibrium)>),
    /// The whole vehicle on two tracks; its per-station inputs hold the left side's n
    /// stations, then the right side's.
    Full(Box<(FullVehicleModel, FullStaticEquilibrium)>),
}

impl Body {
    /// The model's state dimension (without the distance travelled).
    fn dim(&self) -> usize {
        match self {
            Body::Half(half) => half.0.dim(),
            Body::Full(full) => full.0.dim(),
        }
    }

    /// Stations that take a road height and a damper command: n, or 2·n for both sides.
    fn stations(&self) -> usize {
        match self {
            Body::Half(half) => half.0.layout.wheels,
            Body::Full(full) => 2 * full.0.layout.wheels,
        }
    }

    fn rest_state(&self) -> Vec<f64> {
        match self {
            Body::Half(half) => half.0.rest_state(&half.1),
            Body::Full(full) => full.0.rest_state(&full.1),
        }
    }

    fn rhs(&self, inputs: &HeldInputs, t: f64, y: &[f64], dydt: &mut [f64]) {
        match self {
            Body::Half(half) => DrivenModel::new(&half.0, inputs).rhs(t, y, dydt),
            Body::Full(full) => DrivenFullModel::new(&full.0, inputs).rhs(t, y, dydt),
        }
    }

    /// The model's kink coordinates, which depend on its state alone (see
    /// [`OdeSystem::kink_coordinates`]).
    fn kinks(&self) -> &dyn OdeSystem {
        match self {
            Body::Half(half) => &half.0,
            Body::Full(full) => &full.0,
        }
    }

    fn state_name(&self, inputs: &HeldInputs, i: usize) -> String {
        match self {
            Body::Half(half) => DrivenModel::new(&half.0, inputs).state_name(i),
            Body::Full(full) => DrivenFullModel::new(&full.0, inputs).state_name(i),
        }
    }

    /// Seat vertical acceleration [m/s²] from a state derivative.
    fn seat_acceleration(&self, dydt: &[f64]) -> f64 {
        match self {
            Body::Half(half) => half.0.seat_acceleration(dydt),
            Body::Full(full) => full.0.seat_acceleration(dydt),
        }
    }

    fn builder(&self) -> SampleBuilder {
        match self {
            Body::Half(half) => SampleBuilder::new(&half.0),
            Body::Full(full) => SampleBuilder::for_full(&full.0),
        }
    }

    /// The library's sample of the driven state `y` (the model's, then X) at t.
    fn sample<'b>(
        &self,
        builder: &'b mut SampleBuilder,
        inputs: &HeldInputs,
        t: f64,
        y: &[f64],
    ) -> &'b Sample {
        match self {
            Body::Half(half) => builder.fill_driven(&half.0, inputs, &half.1, t, y),
            Body::Full(full) => builder.fill_full_driven(&full.0, inputs, &full.1, t, y),
        }
    }
}

/// The built model of one initialisation, shared by saved states.
#[derive(Debug)]
struct Plant {
    body: Body,
    /// Whether the model drives on its own road (`road.spec` set).
    internal: bool,
    /// Where the internal road's height or slope jumps or kinks under the wheels: the
    /// half model's road's, or the whole vehicle's left track's and, when they differ,
    /// the right's (none for a road from the inputs).
    breaks: Vec<RoadBreakpoints>,
    /// Length the internal road was built to \[m\], and whether it holds beyond it.
    road_length: f64,
    road_holds: bool,
    vr_speed: usize,
    vr_road: Vec<usize>,
    /// (station, value reference) of each damper command.
    vr_command: Vec<(usize, usize)>,
    outputs: Vec<(usize, Out)>,
}

/// The inputs over one step: values at `t0` and first derivatives (road heights and
/// commands move linearly over the step; the speed is held).
#[derive(Debug, Clone, PartialEq)]
struct Held {
    t0: f64,
    speed: f64,
    road: Vec<f64>,
    road_der: Vec<f64>,
    command: Vec<f64>,
    command_der: Vec<f64>,
}

impl Held {
    fn read(plant: &Plant, values: &[f64], der: &[f64], t0: f64, wheels: usize) -> Held {
        let mut command = vec![0.0; wheels];
        let mut command_der = vec![0.0; wheels];
        for &(i, vr) in &plant.vr_command {
            command[i] = values[vr];
            command_der[i] = der[vr];
        }
        Held {
            t0,
            speed: values[plant.vr_speed],
            road: plant.vr_road.iter().map(|&vr| values[vr]).collect(),
            road_der: plant.vr_road.iter().map(|&vr| der[vr]).collect(),
            command,
            command_der,
        }
    }

    /// Whether `next` (set at `next.t0`) continues these inputs: the same speed, the
    /// same derivatives and the values these reach at that time. Otherwise the
    /// right-hand side changed under the stepper, which must restart.
    fn continued_by(&self, next: &Held) -> bool {
        let dt = next.t0 - self.t0;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
        let same = |v: &[f64], d: &[f64], nv: &[f64], nd: &[f64]| {
            v.iter()
                .zip(d)
                .zip(nv.iter().zip(nd))
                .all(|((v, d), (nv, nd))| d == nd && close(v + d * dt, *nv))
        };
        self.speed == next.speed
            && same(&self.road, &self.road_der, &next.road, &next.road_der)
            && same(&self.command, &self.command_der, &next.command, &next.command_der)
    }

    fn fill(&self, t: f64, internal: bool, inputs: &mut HeldInputs) {
        let s = t - self.t0;
        inputs.speed = self.speed;
        if !internal {
            if let Some(road) = &mut inputs.road {
                for (i, r) in road.iter_mut().enumerate() {
                    *r = self.road[i] + self.road_der[i] * s;
                }
            }
            inputs.road_rate.copy_from_slice(&self.road_der);
        }
        for (i, c) in inputs.damper_command.iter_mut().enumerate() {
            *c = self.command[i] + self.command_der[i] * s;
        }
    }
}

/// The model with the inputs of one step, as the ODE the stepper integrates.
struct Driven<'a> {
    plant: &'a Plant,
    held: &'a Held,
    inputs: RefCell<HeldInputs>,
}

impl OdeSystem for Driven<'_> {
    fn dim(&self) -> usize {
        self.plant.body.dim() + 1
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let mut inputs = self.inputs.borrow_mut();
        self.held.fill(t, self.plant.internal, &mut inputs);
        self.plant.body.rhs(&inputs, t, y, dydt);
    }
    fn state_name(&self, i: usize) -> String {
        let inputs = self.inputs.borrow();
        self.plant.body.state_name(&inputs, i)
    }
    fn kink_coordinates(&self) -> usize {
        self.plant.body.kinks().kink_coordinates()
    }
    fn kink_values(&self, t: f64, y: &[f64], c: &mut [f64]) {
        let model = self.plant.body.kinks();
        model.kink_values(t, &y[..model.dim()], c);
    }
    fn kink_knots(&self, j: usize) -> &[f64] {
        self.plant.body.kinks().kink_knots(j)
    }
}

/// Running state from initialisation on.
#[derive(Debug, Clone)]
struct Run {
    plant: Arc<Plant>,
    stepper: Stepper,
    /// The inputs of the last step (or of the start).
    held: Held,
    /// Reused buffers of the model's inputs.
    inputs: HeldInputs,
    meter: ComfortMeter,
    /// The shock figures' meter, fed on the library's grid of [`SHOCK_RATE_HZ`].
    shock: ShockMeter,
    sum_sq: f64,
    /// Comfort samples taken (every other shock sample).
    samples: u64,
    /// The library's seat sampling from the start time: the shock figures' grid, every
    /// other sample of which is the comfort figures'.
    seat: SeatGrid,
    y: Vec<f64>,
    dydt: Vec<f64>,
    /// The outputs' sample, filled by the library.
    builder: SampleBuilder,
    warned_road_end: bool,
}

const STAT_DT: f64 = 1.0 / STATISTICS_RATE_HZ;
/// Interval of the shock grid \[s\]: half the statistics', as in the library's runs, so that
/// sample 2j of this grid is sample j of the statistics' (the same doubles).
const SHOCK_DT: f64 = 1.0 / SHOCK_RATE_HZ;

impl Instance {
    /// A fresh instance of `iface` (state Instantiated, every start value set).
    pub fn new(iface: Arc<Interface>) -> Instance {
        let sim = Sim::new(&iface);
        Instance {
            iface,
            sim,
            warnings: Vec::new(),
        }
    }

    fn var(&self, vr: u32) -> Result<&crate::variables::Variable> {
        self.iface.variable(vr).ok_or(FmuError::UnknownVr {
            vr,
            count: self.iface.variables.len(),
        })
    }

    /// Refuses `call` unless the instance is in `phase`.
    fn expect_phase(&self, call: Call, phase: Phase) -> Result<()> {
        if self.sim.phase == phase {
            Ok(())
        } else {
            Err(FmuError::WrongPhase {
                call,
                phase: self.sim.phase,
            })
        }
    }

    /// `fmi2SetupExperiment`: start time and optional stop time \[s\], and the master's
    /// relative tolerance [-], which replaces the default of `solver.rtol`.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>, tolerance: Option<f64>) -> Result<()> {
        self.expect_phase(Call::SetupExperiment, Phase::Instantiated)?;
        if !start.is_finite() {
            return Err(FmuError::Time {
                which: TimeArg::StartTime,
                value: start,
            });
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(FmuError::Time {
                    which: TimeArg::StopTime { start },
                    value: s,
                });
            }
        }
        self.sim.start_time = start;
        self.sim.stop_time = stop;
        self.sim.tolerance = tolerance;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<()> {
        self.expect_phase(Call::EnterInitializationMode, Phase::Instantiated)?;
        self.sim.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: builds the model from the parameters and starts
    /// the integration from rest in static equilibrium.
    pub fn exit_initialization(&mut self) -> Result<()> {
        self.expect_phase(Call::ExitInitializationMode, Phase::Initialization)?;
        if self.sim.run.is_none() {
            self.build()?;
        }
        self.sim.phase = Phase::Stepping;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        match self.sim.phase {
            Phase::Stepping | Phase::Failed => {
                self.sim.phase = Phase::Terminated;
                Ok(())
            }
            phase => Err(FmuError::WrongPhase {
                call: Call::Terminate,
                phase,
            }),
        }
    }

    /// `fmi2Reset`: back to the state after instantiation.
    pub fn reset(&mut self) {
        self.sim = Sim::new(&self.iface);
    }

    /// `fmi2SetReal` of one variable.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<()> {
        let v = self.var(vr)?;
        check_type(v, VarType::Real)?;
        if !value.is_finite() {
            return Err(FmuError::NotFinite {
                name: v.name.clone(),
                value,
            });
        }
        match v.causality {
            Causality::Output => Err(FmuError::IsOutput { name: v.name.clone() }),
            Causality::Parameter => {
                self.check_parameter_phase(&v.name)?;
                self.sim.values[vr as usize] = value;
                // Outputs read during initialisation came from the old parameters.
                self.sim.run = None;
                Ok(())
            }
            Causality::Input => {
                self.check_input_phase(&v.name)?;
                if v.role == Role::Speed && value < 0.0 {
                    return Err(FmuError::OutOfRange {
                        name: v.name.clone(),
                        value,
                        unit: "m/s",
                        allowed: "must be >= 0 (the model drives forward)",
                    });
                }
                self.sim.values[vr as usize] = value;
                Ok(())
            }
        }
    }

    /// `fmi2SetRealInputDerivatives` of one input, `order` 1 only.
    pub fn set_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<()> {
        let v = self.var(vr)?;
        if v.causality != Causality::Input {
            return Err(FmuError::NotInput { name: v.name.clone() });
        }
        self.check_input_phase(&v.name)?;
        if order != 1 {
            return Err(FmuError::DerivativeOrder {
                name: v.name.clone(),
                order,
            });
        }
        if !value.is_finite() {
            return Err(FmuError::DerivativeNotFinite {
                name: v.name.clone(),
                value,
            });
        }
        if v.role == Role::Speed && value != 0.0 {
            return Err(FmuError::SpeedDerivative { value });
        }
        self.sim.derivatives[vr as usize] = value;
        Ok(())
    }

    /// `fmi2SetString` of one variable: `road.spec`, checked here, or `solver`, whose
    /// name the library reads when the model is built (as the tolerances are).
    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<()> {
        let v = self.var(vr)?;
        check_type(v, VarType::String)?;
        self.check_parameter_phase(&v.name)?;
        let trimmed = value.trim();
        if v.role == Role::Solver {
            self.sim.solver = trimmed.to_owned();
            self.sim.run = None;
            return Ok(());
        }
        if !trimmed.is_empty() {
            let spec: RoadSpec = trimmed.parse().map_err(|source| FmuError::RoadSpec {
                spec: value.to_owned(),
                source,
            })?;
            let file = |s: &RoadSpec| matches!(s, RoadSpec::File { .. });
            if file(&spec) || matches!(&spec, RoadSpec::TwoTrack { left, right } if file(left) || file(right))
            {
                return Err(FmuError::FileRoad {
                    spec: value.to_owned(),
                });
            }
        }
        self.sim.road_spec = trimmed.to_owned();
        self.sim.run = None;
        Ok(())
    }

    /// `fmi2GetReal` of one variable; during initialisation outputs are computed from
    /// the parameters set so far.
    pub fn get_real(&mut self, vr: u32) -> Result<f64> {
        let v = self.var(vr)?;
        check_type(v, VarType::Real)?;
        if v.causality == Causality::Output {
            match self.sim.phase {
                Phase::Instantiated => return Err(FmuError::OutputNotYet { name: v.name.clone() }),
                Phase::Initialization if self.sim.run.is_none() => self.build()?,
                _ => {}
            }
        }
        Ok(self.sim.values[vr as usize])
    }

    /// `fmi2GetString` of one variable.
    pub fn get_string(&self, vr: u32) -> Result<&str> {
        let v = self.var(vr)?;
        check_type(v, VarType::String)?;
        Ok(match v.role {
            Role::Solver => &self.sim.solver,
            _ => &self.sim.road_spec,
        })
    }

    fn check_parameter_phase(&self, name: &str) -> Result<()> {
        match self.sim.phase {
            Phase::Instantiated | Phase::Initialization => Ok(()),
            phase => Err(FmuError::ParameterFixed {
                name: name.to_owned(),
                phase,
            }),
        }
    }

    fn check_input_phase(&self, name: &str) -> Result<()> {
        match self.sim.phase {
            phase @ (Phase::Terminated | Phase::Failed) => Err(FmuError::InputClosed {
                name: name.to_owned(),
                phase,
            }),
            _ => Ok(()),
        }
    }

    /// The time of the last communication point \[s\].
    pub fn time(&self) -> f64 {
        self.sim
            .run
            .as_ref()
            .map_or(self.sim.start_time, |r| r.stepper.time())
    }

    /// Builds the model from the parameters, solves the static equilibrium and starts
    /// the stepper there, at rest.
    fn build(&mut self) -> Result<()> {
        let iface = Arc::clone(&self.iface);
        let sim = &mut self.sim;
        let mut vehicle = iface.vehicle.clone();
        let mut edits: Vec<(String, KeyValue)> = Vec::new();
        for v in &iface.variables {
            let (Role::VehicleKey { key, index }, Start::Real(start)) = (&v.role, &v.start) else {
                continue;
            };
            let value = sim.values[v.vr as usize];
            if value.to_bits() == start.to_bits() {
                continue;
            }
            match index {
                None => edits.push((key.clone(), KeyValue::Number(value))),
                Some(i) => {
                    let pos = match edits.iter().position(|(k, _)| k == key) {
                        Some(p) => p,
                        None => {
                            let current = vehicle.get(key)?;
                            edits.push((key.clone(), current));
                            edits.len() - 1
                        }
                    };
                    if let KeyValue::Numbers(vs) = &mut edits[pos].1 {
                        if let Some(slot) = vs.get_mut(*i) {
                            *slot = value;
                        }
                    }
                }
            }
        }
        vehicle
            .set_all(edits.iter().map(|(k, v)| (k.as_str(), v.clone())))
            .map_err(FmuError::library_at("vehicle parameters"))?;
        let mut rtol = self_real(&iface, sim, &Role::Rtol);
        if let (Some(tol), true) = (sim.tolerance, rtol == crate::variables::DEFAULT_RTOL) {
            rtol = tol;
        }
        let atol = self_real(&iface, sim, &Role::Atol);
        let dt = self_real(&iface, sim, &Role::SolverDt);
        let settings = SolverSettings::named(&sim.solver, rtol, atol, dt)
            .map_err(|source| FmuError::Solver { source })?;
        settings.validate().map_err(|source| match source.key() {
            Some("solver.rtol" | "solver.atol") => FmuError::Tolerances { rtol, atol, source },
            _ => FmuError::Solver { source },
        })?;
        let vr_speed = vr_of(&iface, &Role::Speed);
        let speed = sim.values[vr_speed];
        let internal = !sim.road_spec.is_empty();
        let contact = vehicle.road_wheels().contact;
        let whole = vehicle.sides();
        let mut warnings = Vec::new();
        let (spec, road_length, road_holds) = if internal {
            let spec: RoadSpec = sim.road_spec.parse().map_err(|source| FmuError::RoadSpec {
                spec: sim.road_spec.clone(),
                source,
            })?;
            let asked = self_real(&iface, sim, &Role::RoadLength);
            let length = if asked > 0.0 {
                asked
            } else {
                match sim.stop_time {
                    Some(stop) => speed * (stop - sim.start_time) + 2.0,
                    None => 1000.0,
                }
            };
            let holds = spec.is_stochastic() || contact != Contact::Point;
            if asked <= 0.0 && sim.stop_time.is_none() && holds {
                warnings.push(format!(
                    "road.length not set and no stop time: the internal road is built to {length} m and holds its last value beyond"
                ));
            }
            (spec, length, holds)
        } else {
            (RoadSpec::Flat, 0.0, false)
        };
        let road_error = |source| FmuError::RoadBuild {
            spec: sim.road_spec.clone(),
            length: road_length,
            source,
        };
        let heights = iface
            .variables
            .iter()
            .filter(|v| matches!(v.role, Role::RoadHeight(_)))
            .count();
        let vr_road: Vec<usize> = (0..heights)
            .map(|i| vr_of(&iface, &Role::RoadHeight(i)))
            .collect();
        // The vehicle starts at rest on the terrain under its wheels at the start: the
        // internal road's, or the host's road heights as set before initialisation.
        let ground: Vec<f64> = vr_road.iter().map(|&vr| sim.values[vr]).collect();
        let statics = FmuError::library_at("static equilibrium");
        let (body, breaks) = match whole {
            None => {
                let road = RoadProfile::from_spec(&spec, road_length).map_err(road_error)?;
                let mut model =
                    HalfVehicleModel::new(&vehicle, road, speed).map_err(FmuError::library_at("model"))?;
                model.check_time_scales().map_err(FmuError::library_at("model"))?;
                let eq = if internal {
                    model.static_equilibrium()
                } else {
                    model.settle_on(&ground)
                }
                .map_err(statics)?;
                let breaks = if internal {
                    vec![RoadBreakpoints::new(&model, vehicle.road_wheels())]
                } else {
                    vec![RoadBreakpoints::default()]
                };
                (Body::Half(Box::new((model, eq))), breaks)
            }
            Some([left, right]) => {
                let road = TrackPair::from_spec(&spec, road_length).map_err(road_error)?;
                let mut model =
                    FullVehicleModel::new(&vehicle, road, speed).map_err(FmuError::library_at("model"))?;
                model.check_time_scales().map_err(FmuError::library_at("model"))?;
                let eq = if internal {
                    model.static_equilibrium()
                } else {
                    model.settle_on(&ground)
                }
                .map_err(statics)?;
                let mut breaks = vec![RoadBreakpoints::default()];
                if internal {
                    breaks = vec![
                        RoadBreakpoints::new(model.side(Side::Left), left.road_wheels()),
                        RoadBreakpoints::new(model.side(Side::Right), right.road_wheels()),
                    ];
                    breaks.dedup();
                }
                (Body::Full(Box::new((model, eq))), breaks)
            }
        };
        let n = body.stations();
        let plant = Plant {
            breaks,
            road_length,
            road_holds,
            internal,
            vr_speed,
            vr_road,
            vr_command: iface
                .variables
                .iter()
                .filter_map(|v| match v.role {
                    Role::DamperCommand(i) => Some((i, v.vr as usize)),
                    _ => None,
                })
                .collect(),
            outputs: iface
                .variables
                .iter()
                .filter_map(|v| match v.role {
                    Role::Output(o) => Some((v.vr as usize, o)),
                    _ => None,
                })
                .collect(),
            body,
        };
        let plant = Arc::new(plant);
        let mut y0 = plant.body.rest_state();
        y0.push(0.0);
        let dim = y0.len();
        let held = Held::read(&plant, &sim.values, &sim.derivatives, sim.start_time, n);
        let mut inputs = HeldInputs::new(n);
        if !internal {
            inputs.road = Some(vec![0.0; n]);
        }
        let meter = ComfortMeter::new(STAT_DT, Weighting::Wk)?;
        let shock = ShockMeter::new(SHOCK_DT)?;
        let mut run = Run {
            stepper: Stepper::new(settings, dim),
            held,
            inputs,
            meter,
            shock,
            sum_sq: 0.0,
            samples: 0,
            seat: SeatGrid::new(sim.start_time),
            y: y0.clone(),
            dydt: vec![0.0; dim],
            builder: plant.body.builder(),
            warned_road_end: false,
            plant: Arc::clone(&plant),
        };
        {
            let driven = Driven {
                plant: &plant,
                held: &run.held,
                inputs: RefCell::new(std::mem::replace(&mut run.inputs, HeldInputs::new(0))),
            };
            run.stepper
                .start(&driven, sim.start_time, &y0)
                .map_err(FmuError::library_at("start"))?;
            // The comfort record starts at rest, at the start time.
            driven.rhs(sim.start_time, &y0, &mut run.dydt);
            let a = plant.body.seat_acceleration(&run.dydt);
            run.meter.push(a);
            run.shock.push(a);
            run.sum_sq += a * a;
            run.samples = 1;
            run.seat.take();
            let t0 = sim.start_time;
            let comfort = Comfort::of(&run.meter, &run.shock, run.sum_sq, run.samples);
            write_outputs(&mut sim.values, &driven, &mut run.builder, comfort, t0, &y0);
            run.inputs = driven.inputs.into_inner();
        }
        sim.run = Some(run);
        self.warnings.extend(warnings);
        Ok(())
    }

    /// `fmi2DoStep(t, h)`: advances from t to t + h with the inputs set at t held (road
    /// heights and commands moving with their derivatives), restarting the integrator's
    /// controller only if the inputs do not continue those of the last step.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        self.expect_phase(Call::DoStep, Phase::Stepping)?;
        if !(h.is_finite() && h > 0.0) {
            return Err(FmuError::Time {
                which: TimeArg::CommunicationStepSize,
                value: h,
            });
        }
        if !t.is_finite() {
            return Err(FmuError::Time {
                which: TimeArg::CurrentCommunicationPoint,
                value: t,
            });
        }
        let sim = &mut self.sim;
        let Some(run) = sim.run.as_mut() else {
            return Err(FmuError::NoModel);
        };
        let now = run.stepper.time();
        if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(FmuError::NotFmuTime { t, now });
        }
        let t_end = t + h;
        let plant = Arc::clone(&run.plant);
        let n = plant.body.stations();
        let held = Held::read(&plant, &sim.values, &sim.derivatives, now, n);
        if !run.held.continued_by(&held) {
            run.stepper.restart();
        }
        run.held = held;
        let x0 = run.stepper.state()[plant.body.dim()];
        let driven = Driven {
            plant: &plant,
            held: &run.held,
            inputs: RefCell::new(std::mem::replace(&mut run.inputs, HeldInputs::new(0))),
        };
        // One road's breakpoints, or both tracks' when they differ.
        let speed = run.held.speed;
        let first = plant.breaks[0].over_step(now, x0, speed);
        let both;
        let bps: &dyn Breakpoints = match plant.breaks.get(1) {
            None => &first,
            Some(right) => {
                both = TrackStepBreakpoints([first, right.over_step(now, x0, speed)]);
                &both
            }
        };
        let Run {
            stepper,
            meter,
            shock,
            sum_sq,
            samples,
            seat,
            y,
            dydt,
            builder,
            ..
        } = run;
        let result = stepper.advance_to(&driven, t_end, bps, |step: &mut Step<'_>| {
            // Samples on the library's fixed grids, whatever the communication step: the
            // shock figures' at 1 kHz, every other of them (from the start) the comfort's.
            while seat.next_time() <= step.end() {
                let ts = seat.next_time();
                step.interpolate(ts, y);
                driven.rhs(ts, y, dydt);
                let a = plant.body.seat_acceleration(dydt);
                shock.push(a);
                if seat.take() {
                    meter.push(a);
                    *sum_sq += a * a;
                    *samples += 1;
                }
            }
            ControlFlow::Continue(())
        });
        if let Err(source) = result {
            sim.phase = Phase::Failed;
            return Err(FmuError::Step {
                from: now,
                to: t_end,
                source,
            });
        }
        y.copy_from_slice(stepper.state());
        let comfort = Comfort::of(meter, shock, *sum_sq, *samples);
        write_outputs(&mut sim.values, &driven, builder, comfort, t_end, y);
        let x = y[plant.body.dim()];
        run.inputs = driven.inputs.into_inner();
        if plant.internal && plant.road_holds && !run.warned_road_end && x > plant.road_length {
            run.warned_road_end = true;
            self.warnings.push(format!(
                "t = {t_end} s: the front wheel passed road.length = {} m; the internal road holds its last value beyond (set road.length or a stop time)",
                plant.road_length
            ));
        }
        Ok(())
    }

    /// A saved copy of the whole state (`fmi2GetFMUstate`).
    pub fn save(&self) -> Sim {
        self.sim.clone()
    }

    /// Restores a saved copy (`fmi2SetFMUstate`).
    pub fn restore(&mut self, saved: &Sim) {
        self.sim = saved.clone();
    }
}

/// Refuses a variable that is not of base type `asked`.
fn check_type(v: &crate::variables::Variable, asked: VarType) -> Result<()> {
    let is = if v.is_string() {
        VarType::String
    } else {
        VarType::Real
    };
    if is == asked {
        Ok(())
    } else {
        Err(FmuError::WrongType {
            name: v.name.clone(),
            vr: v.vr,
            is,
            asked,
        })
    }
}

fn vr_of(iface: &Interface, role: &Role) -> usize {
    iface
        .variables
        .iter()
        .find(|v| &v.role == role)
        .map_or(usize::MAX, |v| v.vr as usize)
}

fn self_real(iface: &Interface, sim: &Sim, role: &Role) -> f64 {
    sim.values.get(vr_of(iface, role)).copied().unwrap_or(f64::NAN)
}

/// The running comfort and shock figures.
#[derive(Debug, Clone, Copy)]
struct Comfort {
    metrics: Option<trackride::comfort::ComfortMetrics>,
    shock: Option<trackride::comfort::ShockMetrics>,
    rms: f64,
}

impl Comfort {
    fn of(meter: &ComfortMeter, shock: &ShockMeter, sum_sq: f64, samples: u64) -> Comfort {
        Comfort {
            // The meters need two samples; before that every figure is 0.
            metrics: if samples >= 2 { meter.finish().ok() } else { None },
            shock: shock.finish().ok(),
            rms: (sum_sq / samples.max(1) as f64).sqrt(),
        }
    }
}

/// Writes every output at time t for state y: the library's sample, read by column, and
/// the running comfort figures.
fn write_outputs(
    values: &mut [f64],
    driven: &Driven<'_>,
    builder: &mut SampleBuilder,
    comfort: Comfort,
    t: f64,
    y: &[f64],
) {
    let plant = driven.plant;
    let mut inputs = driven.inputs.borrow_mut();
    driven.held.fill(t, plant.internal, &mut inputs);
    let sample = plant.body.sample(builder, &inputs, t, y);
    let c = comfort.metrics;
    for &(vr, o) in &plant.outputs {
        values[vr] = match o {
            Out::Column(column) => sample.value(column).unwrap_or(0.0),
            Out::AwSeat => c.map_or(0.0, |c| c.a_w),
            Out::Mtvv => c.map_or(0.0, |c| c.mtvv),
            Out::Vdv => c.map_or(0.0, |c| c.vdv),
            Out::AbsorbedPower => c.map_or(0.0, |c| c.absorbed_power),
            Out::RmsAccSeat => comfort.rms,
            Out::ShockPeakUp => comfort.shock.map_or(0.0, |s| s.peak_up_g),
            Out::ShockPeakDown => comfort.shock.map_or(0.0, |s| s.peak_down_g),
            Out::ShockSe => comfort.shock.map_or(0.0, |s| s.se_mpa),
        };
    }
}

impl Sim {
    fn new(iface: &Interface) -> Sim {
        let values = iface
            .variables
            .iter()
            .map(|v| match v.start {
                Start::Real(r) => r,
                _ => 0.0,
            })
            .collect();
        Sim {
            phase: Phase::Instantiated,
            values,
            derivatives: vec![0.0; iface.variables.len()],
            road_spec: String::new(),
            solver: iface
                .variables
                .iter()
                .find_map(|v| match (&v.role, &v.start) {
                    (Role::Solver, Start::Text(name)) => Some(name.clone()),
                    _ => None,
                })
                .unwrap_or_default(),
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            run: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn whole() -> (Instance, impl Fn(&str) -> u32) {
        let iface = Arc::new(Interface::new(trackride::vehicle::BMP1_FULL_TOML).unwrap());
        let names = Arc::clone(&iface);
        (Instance::new(iface), move |name: &str| names.vr_of(name).unwrap())
    }

    fn run(inst: &mut Instance, to: f64, h: f64) {
        let mut t = inst.time();
        while t < to - 0.5 * h {
            inst.do_step(t, h).unwrap();
            t += h;
        }
    }

    /// Level ground raised by h under the left track and lowered by h under the right one
    /// after a start on level ground: each side's stations end shifted by ±h, whatever the
    /// springs' and tyres' characteristics, so the hull comes to rest rolled by 2h/B (right
    /// side down) at its starting height.
    #[test]
    fn held_heights_of_opposite_sign_roll_the_hull_by_twice_the_height_over_the_track_width() {
        let (mut inst, vr) = whole();
        inst.set_real(vr("speed"), 0.0).unwrap();
        inst.enter_initialization().unwrap();
        inst.exit_initialization().unwrap();
        let h = 0.005;
        for i in 1..=6 {
            inst.set_real(vr(&format!("road_height_l{i}")), h).unwrap();
            inst.set_real(vr(&format!("road_height_r{i}")), -h).unwrap();
        }
        run(&mut inst, 20.0, 0.05);
        let b = inst.iface.vehicle.hull().whole().unwrap().track_width;
        let roll = inst.get_real(vr("roll")).unwrap();
        let bounce = inst.get_real(vr("z_hull")).unwrap();
        let expected = 2.0 * h / b;
        assert!((roll - expected).abs() < 1e-6 * expected, "{roll} vs {expected}");
        assert!(bounce.abs() < 1e-6 * h, "{bounce}");
        // The wheels follow their ground; each track's tension stays its own.
        let z_l1 = inst.get_real(vr("z_wheel_l1")).unwrap();
        let z_r1 = inst.get_real(vr("z_wheel_r1")).unwrap();
        assert!(
            (z_l1 - h).abs() < 1e-6 * h && (z_r1 + h).abs() < 1e-6 * h,
            "{z_l1} {z_r1}"
        );
        assert!(inst.get_real(vr("track_tension_r")).unwrap() > 0.0);
    }

    /// The same heights under both tracks, moving with their derivatives, and the same
    /// commands on both sides: the roll stays exactly zero while the hull bounces.
    #[test]
    fn the_same_inputs_under_both_tracks_never_roll_the_hull() {
        let (mut inst, vr) = whole();
        inst.enter_initialization().unwrap();
        inst.exit_initialization().unwrap();
        let (mut t, step) = (0.0, 0.01);
        let mut bounce = 0.0_f64;
        for k in 0..200 {
            let w = 2.0 * std::f64::consts::PI * 1.5;
            for i in 1..=6 {
                let phase = w * t - 0.6 * i as f64;
                for side in ["l", "r"] {
                    let name = format!("road_height_{side}{i}");
                    inst.set_real(vr(&name), 0.01 * phase.sin()).unwrap();
                    inst.set_input_derivative(vr(&name), 1, 0.01 * w * phase.cos())
                        .unwrap();
                }
            }
            for name in ["damper_command_l1", "damper_command_r1"] {
                inst.set_real(vr(name), if k % 50 < 25 { 500.0 } else { -300.0 })
                    .unwrap();
            }
            inst.do_step(t, step).unwrap();
            t += step;
            assert_eq!(inst.get_real(vr("roll")).unwrap(), 0.0);
            assert_eq!(inst.get_real(vr("acc_seat_y")).unwrap(), 0.0);
            bounce = bounce.max(inst.get_real(vr("z_hull")).unwrap().abs());
        }
        assert!(bounce > 1e-4, "{bounce}");
    }

    /// A two-track spec is the whole vehicle's internal road; a file under a track is
    /// refused when it is set.
    #[test]
    fn the_internal_road_takes_two_track_specs_but_no_file() {
        let (mut inst, vr) = whole();
        let spec = vr("road.spec");
        assert!(matches!(
            inst.set_string(spec, "left=flat;right=file:z.csv"),
            Err(FmuError::FileRoad { .. })
        ));
        inst.set_string(spec, "bump:height=0.05,length=0.5,at=3,side=left")
            .unwrap();
        inst.setup_experiment(0.0, Some(2.0), None).unwrap();
        inst.enter_initialization().unwrap();
        inst.exit_initialization().unwrap();
        // The bump lifts the left side first: right side down, positive roll.
        let (mut t, mut first) = (0.0, None);
        let mut left_road = 0.0_f64;
        while t < 2.0 - 0.005 {
            inst.do_step(t, 0.01).unwrap();
            t += 0.01;
            let roll = inst.get_real(vr("roll")).unwrap();
            if first.is_none() && roll.abs() > 1e-6 {
                first = Some(roll);
            }
            left_road = left_road.max(inst.get_real(vr("road_l1")).unwrap());
            assert_eq!(inst.get_real(vr("road_r1")).unwrap(), 0.0);
        }
        assert!(first.is_some_and(|r| r > 0.0), "{first:?}");
        assert!(left_road > 0.02, "{left_road}");
    }
}
