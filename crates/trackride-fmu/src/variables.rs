//! The FMU's variables and its `modelDescription.xml`, both made from the vehicle file,
//! so that the description the CLI zips and the table the binary serves at run time
//! are one and the same (their GUID is a hash of the description).

use std::fmt::Write as _;

use trackride::road::Side;
use trackride::simulation::{side_letter, Sample};
use trackride::solver::SolverSettings;

use crate::error::FmuError;
use trackride::vehicle::{KeyValue, Stations, ValueKind, SCHEMA};
use trackride::Vehicle;

/// FMI `modelIdentifier`: the binary is `binaries/linux64/trackride.so`.
pub const MODEL_IDENTIFIER: &str = "trackride";

/// Default relative tolerance of the FMU's integrator [-], as `trackride simulate`'s.
pub const DEFAULT_RTOL: f64 = 1e-6;
/// Default absolute tolerance of the FMU's integrator [m, rad, m/s, rad/s].
pub const DEFAULT_ATOL: f64 = 1e-8;
/// Default step of the fixed-step `rk4` integrator \[s\], as `trackride simulate`'s `--dt`.
pub const DEFAULT_DT: f64 = 0.0005;
/// Forward speed at which an FMU starts if the master sets none \[m/s\] (the CLI's 20 km/h).
pub const DEFAULT_SPEED: f64 = 20.0 / 3.6;

/// What a variable stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// A numeric vehicle-file key (`section.key`), or element `index` (0-based) of an
    /// array key, in the key's own unit.
    VehicleKey {
        /// Dotted key.
        key: String,
        /// Element of an array key.
        index: Option<usize>,
    },
    /// Relative tolerance of the integrator [-].
    Rtol,
    /// Absolute tolerance of the integrator [state units].
    Atol,
    /// The integrator, named as `trackride simulate --solver` names it (String).
    Solver,
    /// Step of the fixed-step integrator \[s\].
    SolverDt,
    /// Length of the internal road \[m\] (0: automatic).
    RoadLength,
    /// The internal road's spec (String; empty: the road comes from the inputs).
    RoadSpec,
    /// Forward speed input \[m/s\], ≥ 0.
    Speed,
    /// Road height input under wheel i (0-based) \[m\], up positive; for the whole vehicle
    /// i = k·n + j for station j of side k (0 left, 1 right).
    RoadHeight(usize),
    /// Extra damper force command at station i (0-based) \[N\], rebound positive; for the
    /// whole vehicle i = k·n + j as for [`Role::RoadHeight`].
    DamperCommand(usize),
    /// An output.
    Output(Out),
}

/// The outputs: the library's sample, column by column, and the running comfort figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    /// A column of `timeseries.csv`: its index in [`trackride::simulation::Sample::columns`], read
    /// with [`trackride::simulation::Sample::value`] and served under the column's name.
    Column(usize),
    /// Running ISO 2631-1 W_k-weighted RMS of the seat acceleration \[m/s²\].
    AwSeat,
    /// Running maximum transient vibration value (1 s running RMS) \[m/s²\].
    Mtvv,
    /// Running vibration dose value [m/s^1.75].
    Vdv,
    /// Running NRMM absorbed power at the seat \[W\].
    AbsorbedPower,
    /// Running unweighted RMS of the seat acceleration \[m/s²\].
    RmsAccSeat,
    /// Running NRMM peak: the largest upward seat acceleration after the 30 Hz
    /// low-pass \[g\], ≥ 0.
    ShockPeakUp,
    /// Running largest downward seat acceleration after the 30 Hz low-pass, signed (up
    /// positive) \[g\], ≤ 0.
    ShockPeakDown,
    /// Running ISO 2631-5 equivalent static compressive stress S_e of the spine \[MPa\].
    ShockSe,
}

/// FMI causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Fixed parameter: settable before the end of initialisation.
    Parameter,
    /// Continuous input, held (or interpolated with its derivative) over a step.
    Input,
    /// Continuous output, computed.
    Output,
}

/// A start value.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// A Real's.
    Real(f64),
    /// A String's.
    Text(String),
    /// None (calculated outputs).
    None,
}

/// One scalar variable of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// FMI name (structured naming convention).
    pub name: String,
    /// Value reference: the index in [`Interface::variables`].
    pub vr: u32,
    /// What it stands for.
    pub role: Role,
    /// Causality (variability follows: fixed, continuous, continuous).
    pub causality: Causality,
    /// Unit name, declared in `UnitDefinitions`.
    pub unit: &'static str,
    /// Description, with the sign convention.
    pub description: String,
    /// Start value.
    pub start: Start,
}

impl Variable {
    /// Whether it is a String variable (the road spec and the solver's name).
    pub fn is_string(&self) -> bool {
        matches!(self.start, Start::Text(_))
    }
}

/// The FMU's interface for one vehicle: its variables, description and GUID.
#[derive(Debug, Clone)]
pub struct Interface {
    /// The vehicle from the FMU's resources (the parameters' start values).
    pub vehicle: Vehicle,
    /// Every variable, indexed by value reference.
    pub variables: Vec<Variable>,
    /// Stations that carry a damper, which take a force command (the whole vehicle's:
    /// see [`Interface::damped_sides`]).
    pub damped: Stations,
    /// The whole vehicle's stations that carry a damper on the left and on the right
    /// side (`None` for the half model).
    pub damped_sides: Option<[Stations; 2]>,
    /// The `modelDescription.xml`.
    pub xml: String,
    /// Its GUID.
    pub guid: String,
}

/// Exponents of kg, m, s, rad and the factor to them.
type BaseUnit = ([i32; 4], f64);

/// Units: (name, base unit), `None` for a unit without base units.
const UNITS: &[(&str, Option<BaseUnit>)] = &[
    ("1", Some(([0, 0, 0, 0], 1.0))),
    ("m", Some(([0, 1, 0, 0], 1.0))),
    ("s", Some(([0, 0, 1, 0], 1.0))),
    ("m/s", Some(([0, 1, -1, 0], 1.0))),
    ("m/s2", Some(([0, 1, -2, 0], 1.0))),
    ("rad", Some(([0, 0, 0, 1], 1.0))),
    ("rad/s", Some(([0, 0, -1, 1], 1.0))),
    ("rad/s2", Some(([0, 0, -2, 1], 1.0))),
    ("deg", Some(([0, 0, 0, 1], std::f64::consts::PI / 180.0))),
    ("kg", Some(([1, 0, 0, 0], 1.0))),
    ("kg.m2", Some(([1, 2, 0, 0], 1.0))),
    ("N", Some(([1, 1, -2, 0], 1.0))),
    ("N/m", Some(([1, 0, -2, 0], 1.0))),
    ("N.s/m", Some(([1, 0, -1, 0], 1.0))),
    ("Pa", Some(([1, -1, -2, 0], 1.0))),
    ("W", Some(([1, 2, -3, 0], 1.0))),
    ("MPa", Some(([1, -1, -2, 0], 1e6))),
    // The shock peaks' g is 9.81 m/s² (NRMM's), not the standard 9.80665.
    ("g", Some(([0, 1, -2, 0], 9.81))),
    // FMI 2.0 base-unit exponents are integers: the VDV's m·s^-1.75 has none.
    ("m/s1.75", None),
];

/// The FMI unit of a schema key's SI unit.
fn key_unit(unit: &str) -> &'static str {
    match unit {
        "kg" => "kg",
        "kg·m²" => "kg.m2",
        "m" => "m",
        "m/s" => "m/s",
        "N" => "N",
        "N/m" => "N/m",
        "N·s/m" => "N.s/m",
        "Pa" => "Pa",
        "deg" => "deg",
        _ => "1",
    }
}

/// Unit and description of each column of the library's sample that the FMU serves, by
/// the column's name (a wheel's without its `_i`, which `{w}` stands for in the text). The
/// names, their order and the values are the library's ([`Sample::columns`]).
const COLUMNS: &[(&str, &str, &str)] = &[
    ("z_hull", "m", "hull bounce from static equilibrium, up positive"),
    (
        "pitch",
        "rad",
        "hull pitch from static equilibrium, nose up positive",
    ),
    ("vz_hull", "m/s", "hull bounce rate, up positive"),
    ("vpitch", "rad/s", "pitch rate, nose up positive"),
    ("acc_hull", "m/s2", "hull bounce acceleration, up positive"),
    ("acc_pitch", "rad/s2", "pitch acceleration, nose up positive"),
    (
        "acc_seat",
        "m/s2",
        "seat acceleration z_b'' + seat_x * phi'', up positive",
    ),
    ("x", "m", "distance travelled by the front wheel"),
    (
        "road",
        "m",
        "road under wheel {w} after the contact filter, up positive",
    ),
    (
        "z_wheel",
        "m",
        "wheel {w} height from static equilibrium, up positive",
    ),
    (
        "susp_defl",
        "m",
        "suspension deflection at wheel {w} from static equilibrium, compression positive",
    ),
    (
        "spring_force",
        "N",
        "torsion-bar force at wheel {w}, compression positive",
    ),
    (
        "damper_force",
        "N",
        "damper force at wheel {w} including the command, rebound positive (0 without a damper)",
    ),
    (
        "tire_force",
        "N",
        "tyre force at wheel {w}, pushing the wheel up (0 off the ground)",
    ),
    ("track_tension", "N", "track belt tension"),
    (
        "roll",
        "rad",
        "hull roll from static equilibrium, right side down positive",
    ),
    ("vroll", "rad/s", "roll rate, right side down positive"),
    (
        "acc_roll",
        "rad/s2",
        "roll acceleration, right side down positive",
    ),
    (
        "acc_seat_y",
        "m/s2",
        "seat lateral acceleration as a seat accelerometer reads it, -seat_height * psi'' + g * psi \
         (psi the roll from static equilibrium), left positive",
    ),
];

/// The whole vehicle's seat acceleration, which its roll moves too.
const WHOLE_ACC_SEAT: &str = "seat acceleration z_b'' + seat_x * phi'' + seat_y * psi'', up positive";

/// The unit and description of column `name` (from [`COLUMNS`]): a wheel's `_i`, or
/// the whole vehicle's `_li`/`_ri` (wheel i of the left or right track) and `_l`/`_r`
/// (the left or right track's).
fn column_doc(name: &str) -> Option<(&'static str, String)> {
    let side_of = |letter: &str| {
        Side::BOTH
            .into_iter()
            .find(|&side| letter.chars().eq([side_letter(side)]))
    };
    let (base, wheel, side) = match name.rsplit_once('_') {
        Some((base, i)) if i.parse::<usize>().is_ok() => (base, Some(i.to_owned()), None),
        Some((base, suffix)) => match suffix.split_at_checked(1) {
            Some((letter, i)) if i.parse::<usize>().is_ok() => match side_of(letter) {
                Some(side) => (base, Some(format!("{i} of the {} track", side.name())), None),
                None => (name, None, None),
            },
            Some((letter, "")) => match side_of(letter) {
                Some(side) => (base, None, Some(side)),
                None => (name, None, None),
            },
            _ => (name, None, None),
        },
        _ => (name, None, None),
    };
    let (_, unit, text) = COLUMNS.iter().find(|(n, ..)| *n == base)?;
    let text = match (wheel, side) {
        (Some(w), _) => text.replace("{w}", &w),
        (None, Some(side)) => format!("{text} of the {} track", side.name()),
        (None, None) => text.to_string(),
    };
    Some((unit, text))
}

/// The indices of the library's `columns` that the FMU serves, in its order: every one
/// but `t` (the master's time is the FMU's), with `x` after `acc_seat`, where the first
/// FMUs put it, so that the value references stay.
fn served_columns(columns: &[String]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..columns.len()).filter(|&c| columns[c] != "t").collect();
    if let Some(from) = order.iter().position(|&c| columns[c] == "x") {
        let x = order.remove(from);
        let at = order
            .iter()
            .position(|&c| columns[c] == "acc_seat")
            .map_or(0, |i| i + 1);
        order.insert(at, x);
    }
    order
}

impl Interface {
    /// The interface of the vehicle in `vehicle_toml` (a vehicle file, validated).
    ///
    /// # Errors
    /// [`FmuError::Trackride`] with the library's error for an invalid vehicle file.
    pub fn new(vehicle_toml: &str) -> Result<Interface, FmuError> {
        let vehicle = Vehicle::from_toml(vehicle_toml, &[])?;
        let n = vehicle.wheel_count();
        let damped = vehicle.shock_absorber().wheels();
        let damped_sides = vehicle
            .sides()
            .map(|sides| sides.map(|v| v.shock_absorber().wheels()));
        let whole = damped_sides.is_some();
        let mut vars: Vec<Variable> = Vec::new();
        let mut push = |name: String, role: Role, causality, unit, description: String, start| {
            let vr = vars.len() as u32;
            vars.push(Variable {
                name,
                vr,
                role,
                causality,
                unit,
                description,
                start,
            });
        };
        use Causality::{Input, Output as O, Parameter as P};
        for s in SCHEMA {
            if !matches!(s.kind, ValueKind::Number | ValueKind::Numbers) || s.section.is_empty() {
                continue;
            }
            let key = format!("{}.{}", s.section, s.key);
            let Ok(value) = vehicle.get(&key) else {
                continue;
            };
            // A key the models in effect do not read is refused by `Vehicle::set`: offering
            // it as a parameter would only give an error at initialisation.
            let mut probe = vehicle.clone();
            if probe.set(&key, value.clone()).is_err() {
                continue;
            }
            let unit = key_unit(s.unit);
            match value {
                KeyValue::Number(v) => push(
                    key.clone(),
                    Role::VehicleKey {
                        key: key.clone(),
                        index: None,
                    },
                    P,
                    unit,
                    format!("vehicle key {key} [{}]", s.help),
                    Start::Real(v),
                ),
                KeyValue::Numbers(vs) => {
                    for (i, v) in vs.into_iter().enumerate() {
                        push(
                            format!("{key}[{}]", i + 1),
                            Role::VehicleKey {
                                key: key.clone(),
                                index: Some(i),
                            },
                            P,
                            unit,
                            format!("vehicle key {key}, element {} [{}]", i + 1, s.help),
                            Start::Real(v),
                        );
                    }
                }
                _ => {}
            }
        }
        push(
            "solver.rtol".into(),
            Role::Rtol,
            P,
            "1",
            "relative tolerance of the adaptive integrators (see solver), in (0, 0.1]".into(),
            Start::Real(DEFAULT_RTOL),
        );
        push(
            "solver.atol".into(),
            Role::Atol,
            P,
            "1",
            "absolute tolerance of the adaptive integrators, in the states' units (m, rad, m/s, rad/s), > 0"
                .into(),
            Start::Real(DEFAULT_ATOL),
        );
        push(
            "road.spec".into(),
            Role::RoadSpec,
            P,
            "",
            if whole {
                "internal road under both tracks, a trackride road spec: a single-profile one the \
                 same under both (e.g. sine:amplitude=0.02,wavelength=6), or each track's \
                 (left=SPEC;right=SPEC, a random or iso8608 road with coherence=..., an obstacle \
                 with side=left, twist:...); empty: the road heights come from the inputs \
                 road_height_li and road_height_ri"
            } else {
                "internal road, a trackride road spec (e.g. sine:amplitude=0.02,wavelength=6 or \
                 random:seed=1); empty: the road heights come from the inputs road_height_i"
            }
            .into(),
            Start::Text(String::new()),
        );
        push(
            "road.length".into(),
            Role::RoadLength,
            P,
            "m",
            "length of the internal road from X = 0 (grid roads hold their last value beyond \
             it); 0: the initial speed times the experiment's duration plus 2 m, or 1000 m \
             without a stop time"
                .into(),
            Start::Real(0.0),
        );
        push(
            "speed".into(),
            Role::Speed,
            Input,
            "m/s",
            "forward speed, >= 0, held over each communication step (it moves the internal road under the wheels)".into(),
            Start::Real(DEFAULT_SPEED),
        );
        // The whole vehicle's inputs per side, left first, named as its columns are.
        let sides: Vec<(String, String, usize, Stations)> = match damped_sides {
            None => vec![(String::new(), String::new(), 0, damped)],
            Some(per_side) => Side::BOTH
                .into_iter()
                .zip(per_side)
                .enumerate()
                .map(|(k, (side, stations))| {
                    (
                        side_letter(side).to_string(),
                        format!(" of the {} track", side.name()),
                        k * n,
                        stations,
                    )
                })
                .collect(),
        };
        for (letter, track, first, _) in &sides {
            for i in 0..n {
                push(
                    format!("road_height_{letter}{}", i + 1),
                    Role::RoadHeight(first + i),
                    Input,
                    "m",
                    format!(
                        "road height under wheel {}{track} (1 = front), up positive; used when \
                         road.spec is empty; interpolated over a step with its derivative if the \
                         master sets one",
                        i + 1
                    ),
                    Start::Real(0.0),
                );
            }
        }
        for (letter, track, first, stations) in &sides {
            for i in stations.iter_zero_based() {
                push(
                    format!("damper_command_{letter}{}", i + 1),
                    Role::DamperCommand(first + i),
                    Input,
                    "N",
                    format!(
                        "extra damper force at station {}{track}, rebound (extension) positive, \
                         added to the passive damper's; it pulls hull and wheel together with \
                         ratio times the force",
                        i + 1
                    ),
                    Start::Real(0.0),
                );
            }
        }
        let mut out = |name: &str, o: Out, unit, description: String| {
            push(
                name.to_owned(),
                Role::Output(o),
                O,
                unit,
                description,
                Start::None,
            )
        };
        let track = vehicle.track().is_some();
        let columns = if whole {
            Sample::full_columns(n, track)
        } else {
            Sample::columns(n, track)
        };
        for c in served_columns(&columns) {
            let name = &columns[c];
            let (unit, mut description) =
                column_doc(name).ok_or_else(|| FmuError::UndocumentedColumn { name: name.clone() })?;
            if whole && name == "acc_seat" {
                description = WHOLE_ACC_SEAT.to_owned();
            }
            out(name, Out::Column(c), unit, description);
        }
        let running = "since the start, sampled at 500 Hz from the dense output";
        out(
            "a_w_seat",
            Out::AwSeat,
            "m/s2",
            format!("ISO 2631-1 W_k-weighted RMS of acc_seat {running}"),
        );
        out(
            "mtvv_seat",
            Out::Mtvv,
            "m/s2",
            format!("maximum transient vibration value (largest 1 s running RMS of the W_k-weighted acc_seat) {running}"),
        );
        out(
            "vdv_seat",
            Out::Vdv,
            "m/s1.75",
            format!("vibration dose value of the W_k-weighted acc_seat {running}"),
        );
        out(
            "absorbed_power_seat",
            Out::AbsorbedPower,
            "W",
            format!("NRMM absorbed power of acc_seat {running}"),
        );
        out(
            "rms_acc_seat",
            Out::RmsAccSeat,
            "m/s2",
            format!("unweighted RMS of acc_seat {running}"),
        );
        // The shock figures' names and units are the CLI summary's and sweep's columns.
        let running = "since the start, sampled at 1000 Hz from the dense output";
        out(
            "shock_peak_up_g",
            Out::ShockPeakUp,
            "g",
            format!("NRMM peak: largest upward acc_seat after the 30 Hz 4th-order Butterworth low-pass, in g = 9.81 m/s2, {running}"),
        );
        out(
            "shock_peak_down_g",
            Out::ShockPeakDown,
            "g",
            format!("largest downward acc_seat after the 30 Hz low-pass, signed (up positive, so <= 0), in g = 9.81 m/s2, {running}"),
        );
        out(
            "shock_se_mpa",
            Out::ShockSe,
            "MPa",
            format!("ISO 2631-5 equivalent static compressive stress S_e of the lumbar spine from acc_seat, {running}"),
        );
        // Appended after every earlier variable, so that their value references (and a
        // host's saved settings) stay as they were.
        push(
            "solver".into(),
            Role::Solver,
            P,
            "",
            "integrator, named as trackride simulate --solver names it: auto (the adaptive \
             pair with the fewest right-hand-side evaluations for solver.rtol), an adaptive \
             method (dopri5, tsit5, dop853, vern6; solver.rtol, solver.atol) or rk4 (fixed step \
             solver.dt)"
                .into(),
            Start::Text(SolverSettings::default().method.name().to_owned()),
        );
        push(
            "solver.dt".into(),
            Role::SolverDt,
            P,
            "s",
            "step of the fixed-step integrator rk4, > 0 (the adaptive ones ignore it)".into(),
            Start::Real(DEFAULT_DT),
        );
        let mut iface = Interface {
            vehicle,
            variables: vars,
            damped,
            damped_sides,
            xml: String::new(),
            guid: String::new(),
        };
        let draft = iface.render("{GUID}");
        iface.guid = guid_of(&draft);
        iface.xml = iface.render(&iface.guid);
        Ok(iface)
    }

    /// The variable of value reference `vr`.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        self.variables.get(vr as usize)
    }

    /// The value reference of the variable called `name`.
    pub fn vr_of(&self, name: &str) -> Option<u32> {
        self.variables.iter().find(|v| v.name == name).map(|v| v.vr)
    }

    fn render(&self, guid: &str) -> String {
        let mut x = String::with_capacity(64 * 1024);
        let name = xml_escape(self.vehicle.name());
        let model = if self.damped_sides.is_some() {
            format!(
                "Whole-vehicle ride model of a tracked vehicle ({name}) on two tracks: hull bounce, \
                 pitch and roll, {} road wheels per side, torsion bars, dampers, tyres, tracks",
                self.vehicle.wheel_count()
            )
        } else {
            format!(
                "Half-vehicle ride model of a tracked vehicle ({name}): hull bounce and pitch, \
                 {} road wheels, torsion bars, dampers, tyres, track",
                self.vehicle.wheel_count()
            )
        };
        let _ = write!(
            x,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <fmiModelDescription fmiVersion=\"2.0\" modelName=\"trackride {name}\" guid=\"{guid}\"\n  \
             description=\"{model}\"\n  \
             generationTool=\"trackride {version}\" version=\"{version}\"\n  \
             variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n  \
             <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\"\n    \
             canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"true\"\n    \
             maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\"\n    \
             canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\"\n    \
             canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>\n",
            version = env!("CARGO_PKG_VERSION"),
        );
        x.push_str("  <UnitDefinitions>\n");
        for (unit, base) in UNITS {
            match base {
                Some(([kg, m, s, rad], factor)) => {
                    let _ = write!(x, "    <Unit name=\"{unit}\"><BaseUnit");
                    for (attr, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
                        if *e != 0 {
                            let _ = write!(x, " {attr}=\"{e}\"");
                        }
                    }
                    if *factor != 1.0 {
                        let _ = write!(x, " factor=\"{factor:?}\"");
                    }
                    x.push_str("/></Unit>\n");
                }
                None => {
                    let _ = writeln!(x, "    <Unit name=\"{unit}\"/>");
                }
            }
        }
        x.push_str("  </UnitDefinitions>\n");
        x.push_str(
            "  <LogCategories>\n    <Category name=\"logStatusError\" description=\"bad use and failed steps\"/>\n    \
             <Category name=\"logStatusWarning\" description=\"results that need care\"/>\n    \
             <Category name=\"logAll\" description=\"every message\"/>\n  </LogCategories>\n",
        );
        x.push_str("  <DefaultExperiment startTime=\"0\" stopTime=\"10\" stepSize=\"0.01\"/>\n");
        x.push_str("  <ModelVariables>\n");
        for v in &self.variables {
            let (causality, variability, initial) = match v.causality {
                Causality::Parameter => ("parameter", "fixed", Some("exact")),
                Causality::Input => ("input", "continuous", None),
                Causality::Output => ("output", "continuous", Some("calculated")),
            };
            let _ = write!(
                x,
                "    <!-- {} --><ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"",
                v.vr + 1,
                xml_escape(&v.name),
                v.vr,
                xml_escape(&v.description),
            );
            if let Some(i) = initial {
                let _ = write!(x, " initial=\"{i}\"");
            }
            x.push('>');
            match &v.start {
                Start::Text(s) => {
                    let _ = write!(x, "<String start=\"{}\"/>", xml_escape(s));
                }
                Start::Real(r) => {
                    let _ = write!(x, "<Real unit=\"{}\" start=\"{r:?}\"/>", v.unit);
                }
                Start::None => {
                    let _ = write!(x, "<Real unit=\"{}\"/>", v.unit);
                }
            }
            x.push_str("</ScalarVariable>\n");
        }
        x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
        let outputs: Vec<u32> = self
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.vr + 1)
            .collect();
        for i in &outputs {
            let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
        }
        x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
        for i in &outputs {
            let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
        }
        x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
        x
    }
}

/// A GUID from two FNV-1a hashes of the text: the same description, the same GUID, so a
/// binary that rebuilds the description from its resources can check that it matches.
fn guid_of(text: &str) -> String {
    let fnv = |basis: u64| {
        text.bytes()
            .fold(basis, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// Text for XML 1.0 element content and quoted attribute values alike. Characters that
/// XML 1.0 does not allow at all (C0 controls but tab, LF and CR; U+FFFE, U+FFFF), not
/// even as a character reference, become U+FFFD: a tool that reads the description
/// refuses the whole file for one of them. Tab, LF and CR are written as references, so
/// that an attribute keeps them (a parser turns them into spaces when written raw).
fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' => o.push_str("&#9;"),
            '\n' => o.push_str("&#10;"),
            '\r' => o.push_str("&#13;"),
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => o.push('\u{fffd}'),
            c => o.push(c),
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_numeric_key_the_bmp1_reads_is_a_parameter_with_its_value() {
        let iface = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        let v = &iface.vehicle;
        for (name, key) in [
            ("hull.mass", "hull.mass"),
            ("torsion_bar.diameter", "torsion_bar.diameter"),
            ("road_wheels.tire_stiffness", "road_wheels.tire_stiffness"),
            ("shock_absorber.ratio", "shock_absorber.ratio"),
            ("track.tension", "track.tension"),
        ] {
            let vr = iface.vr_of(name).unwrap_or_else(|| panic!("{name}"));
            let var = iface.variable(vr).unwrap();
            assert_eq!(var.causality, Causality::Parameter);
            assert_eq!(var.start, Start::Real(v.get(key).unwrap().as_number().unwrap()));
        }
        // Array keys by element; the table damper's coefficient is not read, so not offered.
        assert!(iface.vr_of("road_wheels.x[6]").is_some());
        assert!(iface.vr_of("shock_absorber.force[11]").is_some());
        assert!(iface.vr_of("shock_absorber.coefficient").is_none());
        assert_eq!(iface.damped.iter_zero_based().collect::<Vec<_>>(), vec![0, 5]);
        assert!(iface.vr_of("damper_command_1").is_some());
        assert!(iface.vr_of("damper_command_6").is_some());
        assert!(iface.vr_of("damper_command_2").is_none());
        assert!(iface.vr_of("tire_force_6").is_some());
        assert!(iface.vr_of("track_tension").is_some());
        // The shock figures, under the CLI summary's names, after the comfort figures.
        let shock: Vec<u32> = ["shock_peak_up_g", "shock_peak_down_g", "shock_se_mpa"]
            .iter()
            .map(|n| iface.vr_of(n).unwrap_or_else(|| panic!("{n}")))
            .collect();
        assert!(shock[0] > iface.vr_of("rms_acc_seat").unwrap());
        assert_eq!(iface.variable(shock[2]).unwrap().unit, "MPa");
    }

    #[test]
    fn the_outputs_are_the_library_columns_but_t_with_x_after_the_hull() {
        let iface = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        let columns = Sample::columns(6, true);
        let served: Vec<&str> = iface
            .variables
            .iter()
            .filter_map(|v| match v.role {
                Role::Output(Out::Column(c)) => {
                    assert_eq!(v.name, columns[c]);
                    Some(v.name.as_str())
                }
                _ => None,
            })
            .collect();
        assert_eq!(served.len(), columns.len() - 1);
        assert_eq!(
            served[..9],
            [
                "z_hull",
                "pitch",
                "vz_hull",
                "vpitch",
                "acc_hull",
                "acc_pitch",
                "acc_seat",
                "x",
                "road_1"
            ]
        );
        assert_eq!(served.last(), Some(&"track_tension"));
        for c in &columns[2..] {
            assert!(column_doc(c).is_some(), "{c}");
        }
    }

    #[test]
    fn the_whole_vehicle_serves_its_simulation_columns_and_inputs_per_side() {
        let iface = Interface::new(trackride::vehicle::BMP1_FULL_TOML).unwrap();
        let columns = Sample::full_columns(6, true);
        let mut served = 0;
        for v in &iface.variables {
            if let Role::Output(Out::Column(c)) = v.role {
                assert_eq!(v.name, columns[c]);
                served += 1;
            }
        }
        assert_eq!(served, columns.len() - 1);
        for c in &columns[1..] {
            assert!(column_doc(c).is_some(), "{c}");
        }
        let (_, text) = column_doc("tire_force_r6").unwrap();
        assert!(text.contains("wheel 6 of the right track"), "{text}");
        let (_, text) = column_doc("track_tension_l").unwrap();
        assert!(text.ends_with("of the left track"), "{text}");
        assert!(column_doc("tire_force_x6").is_none() && column_doc("track_tension_q").is_none());
        // Road heights left then right, station k·n + i; the damped stations of each side.
        let role = |name: &str| iface.variable(iface.vr_of(name).unwrap()).unwrap().role.clone();
        assert_eq!(role("road_height_l1"), Role::RoadHeight(0));
        assert_eq!(role("road_height_r1"), Role::RoadHeight(6));
        assert_eq!(role("road_height_r6"), Role::RoadHeight(11));
        assert_eq!(role("damper_command_r6"), Role::DamperCommand(11));
        assert!(iface.vr_of("road_height_1").is_none() && iface.vr_of("damper_command_r2").is_none());
        assert_eq!(
            role("hull.track_width").clone(),
            Role::VehicleKey {
                key: "hull.track_width".into(),
                index: None
            }
        );
        let inputs = iface
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .count();
        assert_eq!(inputs, 1 + 12 + 4);
        assert!(iface.xml.contains("Whole-vehicle ride model"));
        let half = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        assert!(half.damped_sides.is_none() && half.xml.contains("Half-vehicle ride model"));
    }

    #[test]
    fn the_guid_follows_the_description() {
        let a = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        let b = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        let seed = Interface::new(trackride::vehicle::BMP1_SEED_TOML).unwrap();
        assert_eq!(a.guid, b.guid);
        assert_ne!(a.guid, seed.guid);
        assert!(a.xml.contains(&a.guid));
        assert_eq!(a.guid.len(), 38);
    }

    #[test]
    fn units_of_every_variable_are_declared() {
        let iface = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
        for v in iface.variables.iter().filter(|v| !v.is_string()) {
            assert!(UNITS.iter().any(|(u, _)| *u == v.unit), "{}: {}", v.name, v.unit);
        }
        assert_eq!(key_unit("kg·m²"), "kg.m2");
        assert_eq!(key_unit("N·s/m"), "N.s/m");
        // Every key's unit comes from the schema's own unit, never from its help text.
        for s in trackride::vehicle::SCHEMA.iter().filter(|s| s.range.is_some()) {
            let fmi = key_unit(s.unit);
            assert_eq!(
                fmi == "1",
                s.unit.is_empty(),
                "{}.{}: {} -> {fmi}",
                s.section,
                s.key,
                s.unit
            );
        }
        assert_eq!(key_unit(""), "1");
        assert_eq!(key_unit("deg"), "deg");
    }
}
