//! trackride: ride dynamics of tracked vehicles.
//!
//! A half-vehicle model (hull bounce and pitch plus n road wheels) with nonlinear
//! torsion-bar springs and stops, hydraulic shock absorbers, rubber tyres that can
//! lift off, and sinusoidal, random (Ornstein–Uhlenbeck, ISO 8608) and obstacle
//! roads. Physics and numerics only: no files, terminals or plotting, so that any
//! front end can reuse it.
//!
//! Sign conventions: positions up positive, pitch nose-up positive, suspension
//! deflection compression positive, damper velocity and force rebound positive.
//!
//! ```
//! use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};
//! let vehicle = Vehicle::bmp1();
//! let config = RunConfig { duration: 2.0, ..RunConfig::default() };
//! let spec: RoadSpec = "sine:amplitude=0.05,wavelength=6".parse().unwrap();
//! let road = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
//! let sim = Simulation::new(&vehicle, &road, config).unwrap();
//! let summary = sim.run(|_sample| {}).unwrap();
//! assert_eq!(summary.samples, 201);
//! assert!(summary.z_hull.peak > 0.0);
//! ```
#![warn(missing_docs)]

pub mod bench;
pub mod comfort;
pub mod contact;
pub mod damper;
pub mod error;
pub mod identify;
pub mod linalg;
pub mod linear;
pub mod model;
mod report;
pub mod road;
pub mod simulation;
pub mod solver;
pub mod suspension;
pub mod sweep;
pub mod track;
pub mod vehicle;

pub use damper::{Damper, SeriesDamper, ShockAbsorber};
pub use error::{Error, Result};
pub use linear::LinearModel;
pub use model::{DrivenModel, HalfVehicleModel, HeldInputs, StateLayout, StaticEquilibrium, GRAVITY};
pub use report::{RunReport, SolverRecord, StaticRecord, WallTime};
pub use road::{IsoClass, RoadProfile, RoadSpec, WheelTrack};
pub use simulation::{
    RideComfort, RunConfig, RunSummary, Sample, Simulation, ValidityWarning, WheelSample, STATISTICS_RATE_HZ,
};
pub use solver::{Method, OnGrids, SolverSettings, SolverStats};
pub use suspension::{Spring, TorsionBar};
pub use vehicle::{Contact, Vehicle};

// Items the Python bindings (crates/trackride-py) use, reachable from the crate root
// while the modules become private.
pub use bench::{run_test, GasForce, RigRecord, RigTest};
pub use comfort::{comfort_metrics, ComfortMetrics, Weighting, ABSORBED_POWER_LIMIT_W};
pub use identify::{analyse, fit, to_shock_absorber_toml, DamperFit, GasForceOption, MeasuredRecord};
pub use linear::{EquivalentLinearisation, ModalAnalysis, ResponseMargins};
pub use simulation::WheelStats;
pub use sweep::{
    speed_at_limit, speed_key_kmh, LimitKind, SpeedLimit, SweepAxis, SweepCase, SweepPlan, SweepRoad,
};
pub use vehicle::{KeyValue, BMP1_SEED_TOML, BMP1_TOML};
