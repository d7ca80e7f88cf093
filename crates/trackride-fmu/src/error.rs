//! Typed errors of the FMU: each says which call, variable or value was wrong and keeps
//! the library's own error where the library refused, so that a Rust host can tell a
//! bad use of the fmi2 API from a refused vehicle from a failed step without reading
//! text. The C layer logs them with `Display`, the one line a host shows.

use std::path::PathBuf;

use thiserror::Error;

use crate::phase::Phase;

/// A call of the FMI 2.0 state machine whose phase is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// `fmi2SetupExperiment`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2DoStep`.
    DoStep,
}

impl Call {
    /// The C function's name.
    pub fn name(self) -> &'static str {
        match self {
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::DoStep => "fmi2DoStep",
        }
    }

    /// When the call is allowed, as the message words it.
    pub fn allowed(self) -> &'static str {
        match self {
            Call::SetupExperiment | Call::EnterInitializationMode => "after fmi2Instantiate or fmi2Reset",
            Call::ExitInitializationMode => "in initialization mode",
            Call::Terminate => "while stepping",
            Call::DoStep => "after fmi2ExitInitializationMode",
        }
    }
}

impl std::fmt::Display for Call {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `fmi2Real`.
    Real,
    /// `fmi2String`.
    String,
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::String => "String",
        })
    }
}

/// A time argument of `fmi2SetupExperiment` or `fmi2DoStep`, with what it must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeArg {
    /// `startTime` \[s\]: finite.
    StartTime,
    /// `stopTime` \[s\]: finite and ≥ the start time `start` \[s\].
    StopTime {
        /// The experiment's start time \[s\].
        start: f64,
    },
    /// `communicationStepSize` \[s\]: finite and > 0.
    CommunicationStepSize,
    /// `currentCommunicationPoint` \[s\]: finite.
    CurrentCommunicationPoint,
}

impl TimeArg {
    fn explain(self, value: f64) -> String {
        match self {
            TimeArg::StartTime => format!("startTime {value}: must be finite"),
            TimeArg::StopTime { start } => {
                format!("stopTime {value}: must be finite and >= startTime {start}")
            }
            TimeArg::CommunicationStepSize => {
                format!("communicationStepSize {value} s: must be > 0 and finite")
            }
            TimeArg::CurrentCommunicationPoint => {
                format!("currentCommunicationPoint {value} s: must be finite")
            }
        }
    }
}

/// Every failure of an FMU call. The texts are the messages the host's logger receives
/// after the call's name (`fmi2SetReal: speed = NaN: must be a finite number`).
#[derive(Debug, Error)]
pub enum FmuError {
    /// A call in a phase of the state machine that does not allow it.
    #[error("{call} is allowed only {} (now {phase:?})", call.allowed())]
    WrongPhase {
        /// The call.
        call: Call,
        /// The instance's phase.
        phase: Phase,
    },
    /// A parameter set after initialisation.
    #[error("parameter {name} is fixed: set it before fmi2ExitInitializationMode (now {phase:?}; fmi2Reset starts over)")]
    ParameterFixed {
        /// The parameter's name.
        name: String,
        /// The instance's phase.
        phase: Phase,
    },
    /// An input set after `fmi2Terminate` or a failed step.
    #[error("input {name} cannot be set after fmi2Terminate or a failed step")]
    InputClosed {
        /// The input's name.
        name: String,
        /// The instance's phase (terminated or failed).
        phase: Phase,
    },
    /// An output read before initialisation.
    #[error("output {name} is computed from fmi2EnterInitializationMode on")]
    OutputNotYet {
        /// The output's name.
        name: String,
    },
    /// A step without a model: initialisation failed.
    #[error("no model: fmi2ExitInitializationMode did not succeed")]
    NoModel,
    /// A value reference beyond the variables.
    #[error("unknown value reference {vr}: this FMU has {count} variables (0..{})", count.saturating_sub(1))]
    UnknownVr {
        /// The value reference asked for.
        vr: u32,
        /// How many variables the FMU has.
        count: usize,
    },
    /// A variable read or set as the other base type.
    #[error("{name} (value reference {vr}) is a {is}, not a {asked}")]
    WrongType {
        /// The variable's name.
        name: String,
        /// Its value reference.
        vr: u32,
        /// Its type.
        is: VarType,
        /// The type of the call.
        asked: VarType,
    },
    /// An Integer or Boolean value reference: the FMU has none.
    #[error("value reference {vr}: this FMU has no {kind} variables (only Real and one String)")]
    NoSuchType {
        /// The first value reference of the call.
        vr: u32,
        /// `Integer` or `Boolean`.
        kind: &'static str,
    },
    /// A NaN or infinite value of a variable.
    #[error("{name} = {value}: must be a finite number")]
    NotFinite {
        /// The variable's name.
        name: String,
        /// The value set.
        value: f64,
    },
    /// A finite value outside what the variable accepts.
    #[error("{name} = {value} {unit}: {allowed}")]
    OutOfRange {
        /// The variable's name.
        name: String,
        /// The value set, in `unit`.
        value: f64,
        /// The variable's unit.
        unit: &'static str,
        /// What it accepts.
        allowed: &'static str,
    },
    /// An output set.
    #[error("{name} is an output: it cannot be set")]
    IsOutput {
        /// The output's name.
        name: String,
    },
    /// An input derivative of a variable that is not an input.
    #[error("{name} is not an input: it has no input derivative")]
    NotInput {
        /// The variable's name.
        name: String,
    },
    /// An input derivative of an order other than 1.
    #[error("derivative order {order} of {name}: only order 1 is supported (linear inputs over a step)")]
    DerivativeOrder {
        /// The input's name.
        name: String,
        /// The order asked for.
        order: i32,
    },
    /// A NaN or infinite input derivative [unit/s].
    #[error("derivative of {name} = {value}: must be finite")]
    DerivativeNotFinite {
        /// The input's name.
        name: String,
        /// The derivative set [unit/s].
        value: f64,
    },
    /// A non-zero derivative of the speed \[m/s²\], which is held over each step.
    #[error("derivative of speed = {value} m/s²: the speed is held over each step (set a new speed at each communication point)")]
    SpeedDerivative {
        /// The derivative set \[m/s²\].
        value: f64,
    },
    /// A time argument that is not finite or out of order \[s\].
    #[error("{}", which.explain(*value))]
    Time {
        /// Which argument.
        which: TimeArg,
        /// Its value \[s\].
        value: f64,
    },
    /// A step that does not start at the FMU's time \[s\].
    #[error("currentCommunicationPoint {t} s is not the FMU's time {now} s: step on from the last communication point, or roll back with fmi2SetFMUstate")]
    NotFmuTime {
        /// The step's start \[s\].
        t: f64,
        /// The FMU's time \[s\].
        now: f64,
    },
    /// A null array for `n` values.
    #[error("null array for {n} values")]
    NullArray {
        /// How many values it should hold.
        n: usize,
    },
    /// A null or non-UTF-8 string set.
    #[error("value reference {vr}: a null or non-UTF-8 string")]
    NullString {
        /// The value reference it was for.
        vr: u32,
    },
    /// A null pointer to where `fmi2GetFMUstate` writes the state.
    #[error("null FMUstate pointer")]
    NullStatePointer,
    /// A null state given to `fmi2SetFMUstate`.
    #[error("null FMUstate")]
    NullState,
    /// A capability the model description declares absent.
    #[error("not supported ({capability}){hint}")]
    Unsupported {
        /// The capability flag as declared, e.g. `canSerializeFMUstate = false`.
        capability: &'static str,
        /// What to use instead, with its separator, or empty.
        hint: &'static str,
    },
    /// `fmi2CancelStep`: steps are never asynchronous.
    #[error("no asynchronous step to cancel (canRunAsynchronuously = false)")]
    NoStepToCancel,
    /// `fmi2Instantiate` without a resource location.
    #[error("fmuResourceLocation is missing: the vehicle file is read from the FMU's resources folder")]
    MissingResources,
    /// A resource location that is not a `file:` URI.
    #[error("fmuResourceLocation \"{uri}\": expected a file: URI, e.g. file:///tmp/fmu/resources")]
    ResourceUri {
        /// The location given.
        uri: String,
    },
    /// The vehicle file in the resources could not be read.
    #[error("fmuResourceLocation {location}: cannot read {}: {source}", path.display())]
    ReadResource {
        /// The location given.
        location: String,
        /// The file's path.
        path: PathBuf,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// The vehicle file in the resources was refused.
    #[error("{}: {source}", path.display())]
    Resource {
        /// The file's path.
        path: PathBuf,
        /// Why.
        source: Box<FmuError>,
    },
    /// An `fmuType` other than co-simulation.
    #[error("fmuType {fmu_type}: this FMU is for co-simulation only (fmi2CoSimulation = 1)")]
    FmuType {
        /// The type asked for.
        fmu_type: i32,
    },
    /// A GUID that is not the one of the description built from the resources.
    #[error("fmuGUID {}: this binary with resources/{resource} describes {expected}; the modelDescription.xml and the resources do not belong together", given.as_deref().unwrap_or("(null)"))]
    Guid {
        /// The vehicle file in the resources that the description was built from.
        resource: &'static str,
        /// The GUID given (none for a null pointer).
        given: Option<String>,
        /// The GUID of the description.
        expected: String,
    },
    /// A column of the library's sample the variable table has no unit for.
    #[error("output column {name}: no unit or description")]
    UndocumentedColumn {
        /// The column's name.
        name: String,
    },
    /// `road.spec` refused by the library's parser.
    #[error("road.spec = \"{spec}\": {source}")]
    RoadSpec {
        /// The spec as set.
        spec: String,
        /// The library's error.
        source: trackride::Error,
    },
    /// A file road, which the FMU does not read.
    #[error("road.spec = \"{spec}\": a file road is not read by the FMU: feed its heights to road_height_i with road.spec empty")]
    FileRoad {
        /// The spec as set.
        spec: String,
    },
    /// The internal road could not be built to its length.
    #[error("road.spec = \"{spec}\", road.length = {length} m: {source}")]
    RoadBuild {
        /// The spec.
        spec: String,
        /// The length it was built to \[m\].
        length: f64,
        /// The library's error.
        source: trackride::Error,
    },
    /// The integrator's tolerances refused.
    #[error("solver.rtol (or fmi2SetupExperiment's tolerance) = {rtol}, solver.atol = {atol}: {source}")]
    Tolerances {
        /// Relative tolerance [-].
        rtol: f64,
        /// Absolute tolerance [state units].
        atol: f64,
        /// The library's error.
        source: trackride::Error,
    },
    /// The library refused the integrator: an unknown `solver` name (its message names
    /// `solver` and lists the methods) or rk4's `solver.dt`.
    #[error("{source}")]
    Solver {
        /// The library's error.
        source: trackride::Error,
    },
    /// The library refused at one stage of building the model: `context` is `model`,
    /// `static equilibrium`, `vehicle parameters` or `start`.
    #[error("{context}: {source}")]
    Library {
        /// The stage.
        context: &'static str,
        /// The library's error.
        source: trackride::Error,
    },
    /// A failed step from `from` to `to` \[s\]; the instance is failed.
    #[error("step from t = {from} s to {to} s failed: {source}")]
    Step {
        /// Start of the step \[s\].
        from: f64,
        /// Its end \[s\].
        to: f64,
        /// The library's error.
        source: trackride::Error,
    },
    /// The library's error where its own message says it all (a vehicle file).
    #[error(transparent)]
    Trackride(#[from] trackride::Error),
}

impl FmuError {
    /// The library's error inside, if the library refused.
    pub fn library(&self) -> Option<&trackride::Error> {
        match self {
            FmuError::RoadSpec { source, .. }
            | FmuError::RoadBuild { source, .. }
            | FmuError::Tolerances { source, .. }
            | FmuError::Solver { source }
            | FmuError::Library { source, .. }
            | FmuError::Step { source, .. }
            | FmuError::Trackride(source) => Some(source),
            FmuError::Resource { source, .. } => source.library(),
            _ => None,
        }
    }

    /// A library error at stage `context` of building the model.
    pub(crate) fn library_at(context: &'static str) -> impl FnOnce(trackride::Error) -> FmuError {
        move |source| FmuError::Library { context, source }
    }
}

/// A result of an FMU call.
pub type Result<T, E = FmuError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::{Instance, Interface};

    fn instance() -> Instance {
        Instance::new(Arc::new(Interface::new(trackride::vehicle::BMP1_TOML).unwrap()))
    }

    fn vr(i: &Instance, name: &str) -> u32 {
        i.iface.vr_of(name).unwrap()
    }

    #[test]
    fn a_call_in_the_wrong_phase_names_the_call_and_the_phase() {
        let mut i = instance();
        i.enter_initialization().unwrap();
        let e = i.enter_initialization().unwrap_err();
        assert!(matches!(
            e,
            FmuError::WrongPhase {
                call: Call::EnterInitializationMode,
                phase: Phase::Initialization
            }
        ));
        assert_eq!(
            e.to_string(),
            "fmi2EnterInitializationMode is allowed only after fmi2Instantiate or fmi2Reset (now Initialization)"
        );
        let e = i.do_step(0.0, 0.01).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fmi2DoStep is allowed only after fmi2ExitInitializationMode (now Initialization)"
        );
        i.exit_initialization().unwrap();
        let mass = vr(&i, "hull.mass");
        let e = i.set_real(mass, 6000.0).unwrap_err();
        assert!(
            matches!(&e, FmuError::ParameterFixed { name, phase: Phase::Stepping } if name == "hull.mass")
        );
        assert_eq!(
            e.to_string(),
            "parameter hull.mass is fixed: set it before fmi2ExitInitializationMode (now Stepping; fmi2Reset starts over)"
        );
        i.terminate().unwrap();
        let e = i.terminate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "fmi2Terminate is allowed only while stepping (now Terminated)"
        );
        let speed = vr(&i, "speed");
        let e = i.set_real(speed, 1.0).unwrap_err();
        assert!(matches!(
            e,
            FmuError::InputClosed {
                phase: Phase::Terminated,
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            "input speed cannot be set after fmi2Terminate or a failed step"
        );
        let e = instance().get_real(vr(&i, "z_hull")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "output z_hull is computed from fmi2EnterInitializationMode on"
        );
    }

    #[test]
    fn an_unknown_reference_or_the_wrong_type_names_the_reference() {
        let mut i = instance();
        let count = i.iface.variables.len();
        let e = i.set_real(99_999, 1.0).unwrap_err();
        assert!(matches!(e, FmuError::UnknownVr { vr: 99_999, count: c } if c == count));
        assert_eq!(
            e.to_string(),
            format!(
                "unknown value reference 99999: this FMU has {count} variables (0..{})",
                count - 1
            )
        );
        let spec = vr(&i, "road.spec");
        let e = i.get_real(spec).unwrap_err();
        assert!(matches!(
            e,
            FmuError::WrongType {
                is: VarType::String,
                asked: VarType::Real,
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            format!("road.spec (value reference {spec}) is a String, not a Real")
        );
        let mass = vr(&i, "hull.mass");
        let e = i.set_string(mass, "flat").unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("hull.mass (value reference {mass}) is a Real, not a String")
        );
        let e = FmuError::NoSuchType {
            vr: 3,
            kind: "Integer",
        };
        assert_eq!(
            e.to_string(),
            "value reference 3: this FMU has no Integer variables (only Real and one String)"
        );
    }

    #[test]
    fn a_bad_value_names_the_variable_and_the_value() {
        let mut i = instance();
        let mass = vr(&i, "hull.mass");
        let e = i.set_real(mass, f64::NAN).unwrap_err();
        assert!(matches!(&e, FmuError::NotFinite { name, value } if name == "hull.mass" && value.is_nan()));
        assert_eq!(e.to_string(), "hull.mass = NaN: must be a finite number");
        let speed = vr(&i, "speed");
        let e = i.set_real(speed, f64::INFINITY).unwrap_err();
        assert_eq!(e.to_string(), "speed = inf: must be a finite number");
        let e = i.set_real(speed, -1.0).unwrap_err();
        assert!(
            matches!(&e, FmuError::OutOfRange { name, value, unit: "m/s", .. } if name == "speed" && *value == -1.0)
        );
        assert_eq!(
            e.to_string(),
            "speed = -1 m/s: must be >= 0 (the model drives forward)"
        );
        let e = i.set_real(vr(&i, "z_hull"), 0.0).unwrap_err();
        assert!(matches!(&e, FmuError::IsOutput { name } if name == "z_hull"));
        assert_eq!(e.to_string(), "z_hull is an output: it cannot be set");
    }

    #[test]
    fn a_bad_input_derivative_names_the_input_and_the_order() {
        let mut i = instance();
        let road = vr(&i, "road_height_1");
        let e = i.set_input_derivative(road, 2, 0.5).unwrap_err();
        assert!(matches!(&e, FmuError::DerivativeOrder { name, order: 2 } if name == "road_height_1"));
        assert_eq!(
            e.to_string(),
            "derivative order 2 of road_height_1: only order 1 is supported (linear inputs over a step)"
        );
        let e = i.set_input_derivative(road, 1, f64::NAN).unwrap_err();
        assert_eq!(e.to_string(), "derivative of road_height_1 = NaN: must be finite");
        let e = i.set_input_derivative(vr(&i, "speed"), 1, 0.5).unwrap_err();
        assert!(matches!(e, FmuError::SpeedDerivative { value } if value == 0.5));
        assert_eq!(
            e.to_string(),
            "derivative of speed = 0.5 m/s²: the speed is held over each step (set a new speed at each communication point)"
        );
        let e = i.set_input_derivative(vr(&i, "hull.mass"), 1, 0.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "hull.mass is not an input: it has no input derivative"
        );
    }

    #[test]
    fn a_bad_experiment_time_names_the_argument_and_the_value() {
        let mut i = instance();
        let e = i.setup_experiment(f64::NAN, None, None).unwrap_err();
        assert!(matches!(e, FmuError::Time { which: TimeArg::StartTime, value } if value.is_nan()));
        assert_eq!(e.to_string(), "startTime NaN: must be finite");
        let e = i.setup_experiment(1.0, Some(0.5), None).unwrap_err();
        assert!(matches!(
            e,
            FmuError::Time {
                which: TimeArg::StopTime { start },
                value
            } if start == 1.0 && value == 0.5
        ));
        assert_eq!(e.to_string(), "stopTime 0.5: must be finite and >= startTime 1");
        i.enter_initialization().unwrap();
        i.exit_initialization().unwrap();
        let e = i.do_step(0.0, -0.01).unwrap_err();
        assert_eq!(
            e.to_string(),
            "communicationStepSize -0.01 s: must be > 0 and finite"
        );
        let e = i.do_step(f64::NAN, 0.01).unwrap_err();
        assert_eq!(e.to_string(), "currentCommunicationPoint NaN s: must be finite");
        let e = i.do_step(1.0, 0.01).unwrap_err();
        assert!(matches!(e, FmuError::NotFmuTime { t, now } if t == 1.0 && now == 0.0));
        assert_eq!(
            e.to_string(),
            "currentCommunicationPoint 1 s is not the FMU's time 0 s: step on from the last \
             communication point, or roll back with fmi2SetFMUstate"
        );
    }

    #[test]
    fn the_library_error_is_kept_typed_with_its_context() {
        let mut i = instance();
        let spec = vr(&i, "road.spec");
        let e = i.set_string(spec, "sine:amplitude=oops").unwrap_err();
        assert!(
            matches!(&e, FmuError::RoadSpec { spec, source: trackride::Error::Input(_) } if spec == "sine:amplitude=oops")
        );
        assert!(
            e.to_string().starts_with("road.spec = \"sine:amplitude=oops\": "),
            "{e}"
        );
        let e = i.set_string(spec, "file:road.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "road.spec = \"file:road.csv\": a file road is not read by the FMU: feed its heights \
             to road_height_i with road.spec empty"
        );
        i.set_real(vr(&i, "hull.mass"), -5.0).unwrap();
        i.enter_initialization().unwrap();
        let e = i.exit_initialization().unwrap_err();
        let library = e.library().expect("the library's error");
        assert!(matches!(library, trackride::Error::Input(_)), "{library:?}");
        assert!(
            matches!(
                e,
                FmuError::Library {
                    context: "vehicle parameters",
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(e.to_string(), format!("vehicle parameters: {library}"));
        assert!(e.to_string().contains("hull.mass"), "{e}");
        // A master's tolerance the integrator refuses keeps both figures.
        let mut i = instance();
        i.setup_experiment(0.0, None, Some(0.5)).unwrap();
        i.enter_initialization().unwrap();
        let e = i.exit_initialization().unwrap_err();
        assert!(
            matches!(e, FmuError::Tolerances { rtol, .. } if rtol == 0.5),
            "{e:?}"
        );
        assert!(
            e.to_string().starts_with(
                "solver.rtol (or fmi2SetupExperiment's tolerance) = 0.5, solver.atol = 0.00000001: "
            ),
            "{e}"
        );
        let e = FmuError::Step {
            from: 1.0,
            to: 1.01,
            source: trackride::Error::parse("why"),
        };
        assert_eq!(e.to_string(), "step from t = 1 s to 1.01 s failed: why");
    }

    #[test]
    fn an_unknown_solver_fails_initialisation_with_the_librarys_message() {
        let library = trackride::solver::SolverSettings::named("euler", 1e-6, 1e-8, 5e-4).unwrap_err();
        let mut i = instance();
        let solver = vr(&i, "solver");
        // The name is the library's to read, when the model is built.
        i.set_string(solver, "euler").unwrap();
        assert_eq!(i.get_string(solver).unwrap(), "euler");
        i.enter_initialization().unwrap();
        let e = i.exit_initialization().unwrap_err();
        assert!(
            matches!(&e, FmuError::Solver { source } if *source == library),
            "{e:?}"
        );
        assert_eq!(e.to_string(), library.to_string());
        assert_eq!(e.library().and_then(|l| l.key()), Some("solver"));
        // rk4's step is refused by the library too, naming its key.
        let mut i = instance();
        i.set_string(solver, "rk4").unwrap();
        i.set_real(vr(&i, "solver.dt"), -1e-3).unwrap();
        i.enter_initialization().unwrap();
        let e = i.exit_initialization().unwrap_err();
        assert!(matches!(&e, FmuError::Solver { .. }), "{e:?}");
        assert!(e.to_string().starts_with("solver.dt = -0.001: "), "{e}");
    }

    #[test]
    fn instantiation_and_pointer_errors_say_what_was_given() {
        let e = crate::ffi::resource_folder("http://host/fmu").unwrap_err();
        assert!(matches!(&e, FmuError::ResourceUri { uri } if uri == "http://host/fmu"));
        assert_eq!(
            e.to_string(),
            "fmuResourceLocation \"http://host/fmu\": expected a file: URI, e.g. file:///tmp/fmu/resources"
        );
        let e = FmuError::Guid {
            resource: crate::ffi::VEHICLE_RESOURCE,
            given: None,
            expected: "{g}".into(),
        };
        assert_eq!(
            e.to_string(),
            "fmuGUID (null): this binary with resources/vehicle.toml describes {g}; the modelDescription.xml and the resources do not belong together"
        );
        assert_eq!(
            FmuError::FmuType { fmu_type: 0 }.to_string(),
            "fmuType 0: this FMU is for co-simulation only (fmi2CoSimulation = 1)"
        );
        let e = FmuError::ReadResource {
            location: "file:///r".into(),
            path: "/r/vehicle.toml".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(
            e.to_string(),
            "fmuResourceLocation file:///r: cannot read /r/vehicle.toml: gone"
        );
        let bad = Interface::new("[hull]\nmass = -1\n").unwrap_err();
        assert!(bad.library().is_some());
        let e = FmuError::Resource {
            path: "/r/vehicle.toml".into(),
            source: Box::new(bad),
        };
        assert!(e.to_string().starts_with("/r/vehicle.toml: "), "{e}");
        assert!(e.library().is_some());
        assert_eq!(
            FmuError::NullArray { n: 3 }.to_string(),
            "null array for 3 values"
        );
        assert_eq!(
            FmuError::Unsupported {
                capability: "canSerializeFMUstate = false",
                hint: ": use fmi2GetFMUstate"
            }
            .to_string(),
            "not supported (canSerializeFMUstate = false): use fmi2GetFMUstate"
        );
        assert_eq!(
            FmuError::NullString { vr: 7 }.to_string(),
            "value reference 7: a null or non-UTF-8 string"
        );
    }
}
