//! The vehicle file: schema, overrides (`section.key=value`) and validation.
//!
//! The file is TOML (schema in `../shared/DESIGN.md` §2, shipped as
//! `vehicles/bmp1.toml`). Parsing happens in three passes so that every refusal
//! names the key, the value and what is allowed: unknown keys are checked against
//! [`SCHEMA`] (with the nearest valid key suggested), each value's type is checked,
//! then serde builds the typed [`Vehicle`] and [`Vehicle::validate`] checks physics.

use serde::{Deserialize, Serialize};

use crate::damper::ShockAbsorber;
use crate::error::{nearest, Error, Result};
use crate::suspension::TorsionBar;

/// The built-in BMP-1 vehicle file (`vehicles/bmp1.toml`), embedded so that the
/// default run needs no file: the physically complete model (tyre damping, radial-spring
/// contact, the track) with documented estimates.
pub const BMP1_TOML: &str = include_str!("../vehicles/bmp1.toml");

/// The seed's BMP-1 exactly as the paper models it (`vehicles/bmp1-seed.toml`): point
/// contact, no road-wheel damping, no track. For reproducing the paper.
pub const BMP1_SEED_TOML: &str = include_str!("../vehicles/bmp1-seed.toml");

/// A complete half-vehicle (one side) description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Display name, e.g. `BMP-1`.
    pub name: String,
    /// Sprung mass (hull) of this side.
    pub hull: Hull,
    /// Road wheels: positions, unsprung mass, tyres.
    pub road_wheels: RoadWheels,
    /// Torsion-bar spring of every road-wheel station.
    pub torsion_bar: TorsionBarSpec,
    /// Hydraulic shock absorbers and the stations carrying them.
    pub shock_absorber: ShockAbsorberSpec,
    /// The track's ground run (idler → road wheels → sprocket); absent: no track, the seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<TrackSpec>,
}

/// The track's ground run as an elastic belt (after Dhir & Sankar, 1994/1995): idler and
/// sprocket fixed to the hull, the belt passing under every road wheel between them.
/// Tension T = max(0, T0 + k_belt·(L − L_static)), L the run's current length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackSpec {
    /// Static belt tension T0 \[N\], ≥ 0.
    pub tension: f64,
    /// Tension change per metre of run length k_belt [N/m], ≥ 0 (belt and tensioner).
    pub belt_stiffness: f64,
    /// Track thickness between the road wheel's rim and the ground \[m\], ≥ 0: the contact
    /// circle's radius is the wheel radius plus this.
    pub thickness: f64,
    /// Idler position forward of the CG \[m\]; outside the road-wheel span.
    pub idler_x: f64,
    /// Height above the ground at static equilibrium where the run leaves the idler \[m\].
    pub idler_height: f64,
    /// Sprocket position forward of the CG \[m\]; outside the road-wheel span, on the
    /// other side from the idler.
    pub sprocket_x: f64,
    /// Height above the ground at static equilibrium where the run leaves the sprocket \[m\].
    pub sprocket_height: f64,
}

/// Sprung mass of one side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hull {
    /// Sprung mass carried by this side \[kg\].
    pub mass: f64,
    /// Pitch moment of inertia about the lateral axis through the CG [kg·m²].
    pub pitch_inertia: f64,
    /// Seat position forward of the CG \[m\], for seat acceleration and comfort.
    pub seat_x: f64,
}

/// How a road wheel takes its input from the profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Contact {
    /// Point contact under the wheel centre (the seed's model).
    #[default]
    Point,
    /// Rigid disc of the wheel's radius rolling over the profile.
    Envelope,
    /// Continuous radial spring (and equivalent damper) spread over the lower arc of a
    /// circle of radius wheel radius + track thickness: the wheel is loaded over a patch.
    /// Integrated once per road into an effective ground (see `contact`).
    Radial,
    /// The same radial springs integrated over the terrain at every evaluation: slower,
    /// for checking the effective ground.
    #[serde(rename = "radial-exact")]
    RadialExact,
}

/// Road-wheel stations and tyres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadWheels {
    /// Wheel positions forward of the hull CG \[m\], front first, strictly decreasing.
    pub x: Vec<f64>,
    /// Unsprung mass per wheel station (wheel, arm share, hub) \[kg\].
    pub mass: f64,
    /// Radial stiffness of the rubber tyre [N/m]; the tyre carries no tension. With radial
    /// contact, the secant stiffness at the mean static wheel load.
    pub tire_stiffness: f64,
    /// Tyre (and track-pad) damping c_t [N·s/m], ≥ 0, Kelvin–Voigt beside the stiffness
    /// and never pulling; absent means 0, the seed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tire_damping: f64,
    /// Wheel radius \[m\], used by envelope contact.
    pub radius: f64,
    /// Contact model, `point` (default), `envelope` or `radial`.
    #[serde(default)]
    pub contact: Contact,
    /// Half-angle of the lower arc carrying the radial springs \[deg\], in (0, 90]
    /// (`contact = "radial"`; default 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_arc: Option<f64>,
}

/// Default half-angle of the radial-spring arc \[deg\]: it reaches a step of 0.5·R.
pub const DEFAULT_CONTACT_ARC_DEG: f64 = 60.0;

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl RoadWheels {
    /// Radius of the wheel/track–terrain contact circle \[m\]: the wheel radius plus the
    /// track's thickness, if there is a track.
    pub fn contact_radius(&self, track: Option<&TrackSpec>) -> f64 {
        self.radius + track.map_or(0.0, |t| t.thickness)
    }

    /// Half-angle of the radial-spring arc \[rad\].
    pub fn contact_arc_rad(&self) -> f64 {
        self.contact_arc.unwrap_or(DEFAULT_CONTACT_ARC_DEG).to_radians()
    }
}

/// Spring characteristic kind of a wheel station.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SpringCharacteristic {
    /// Torsion bar with trailing-arm geometry and stops (DESIGN §1.1).
    #[default]
    Geometric,
    /// Linear spring of `rate` N/m, no stops: for checks against closed forms.
    Linear,
}

/// Torsion bar and trailing arm of one station (all stations identical).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorsionBarSpec {
    /// Bar diameter d \[m\].
    pub diameter: f64,
    /// Active bar length L \[m\].
    pub length: f64,
    /// Shear modulus G \[Pa\].
    pub shear_modulus: f64,
    /// Arm length a \[m\].
    pub arm_length: f64,
    /// Assembly angle beta0 of the arm below horizontal in the free state \[deg\].
    pub assembly_angle: f64,
    /// Twist at full bump beta_max \[deg\].
    pub max_twist: f64,
    /// Extra stiffness of the bump stop (buffer) beyond full bump [N/m].
    pub bump_stop_stiffness: f64,
    /// Extra stiffness of the rebound stop below the free position [N/m].
    pub rebound_stop_stiffness: f64,
    /// `geometric` (default) or `linear`.
    #[serde(default)]
    pub characteristic: SpringCharacteristic,
    /// Wheel rate for `characteristic = "linear"` [N/m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
}

/// Damper characteristic kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DamperModel {
    /// F = c·v with `coefficient` [N·s/m].
    Linear,
    /// F = `rebound`·v for v > 0, `compression`·v for v < 0 [N·s/m].
    Bilinear,
    /// Measured `velocity` [m/s] → `force` \[N\] table, linear interpolation.
    Table,
    /// Valve table (`velocity`, `force`) in series with the oil and mount compliance
    /// (`stiffness_rebound`, `stiffness_compression` [N/m]): force depends on frequency.
    Series,
}

/// Shock absorbers: which stations carry one and their characteristic.
/// Piston velocity and force are rebound (extension) positive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShockAbsorberSpec {
    /// 1-based station numbers carrying a damper, front = 1.
    pub wheels: Vec<i64>,
    /// Installation ratio r: piston stroke per unit wheel travel [-].
    pub ratio: f64,
    /// Characteristic kind.
    pub model: DamperModel,
    /// Linear coefficient [N·s/m] (`model = "linear"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficient: Option<f64>,
    /// Compression coefficient [N·s/m], positive (`model = "bilinear"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression: Option<f64>,
    /// Rebound coefficient [N·s/m], positive (`model = "bilinear"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rebound: Option<f64>,
    /// Table piston velocities [m/s], rebound positive, strictly increasing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Table forces \[N\], rebound positive, same length as `velocity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<Vec<f64>>,
    /// Series stiffness while the force is rebound (tension) [N/m] (`model = "series"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_rebound: Option<f64>,
    /// Series stiffness while the force is compression [N/m] (`model = "series"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_compression: Option<f64>,
}

/// The value of a vehicle-file key, as [`Vehicle::set`] takes it and [`Vehicle::get`]
/// gives it: the units are those of the key (see the README's vehicle table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum KeyValue {
    /// A number, e.g. `hull.mass` \[kg\].
    Number(f64),
    /// An array of numbers, e.g. `road_wheels.x` \[m\].
    Numbers(Vec<f64>),
    /// An array of integers, e.g. `shock_absorber.wheels`.
    Integers(Vec<i64>),
    /// A word or name, e.g. `shock_absorber.model`.
    Text(String),
}

impl KeyValue {
    /// The number, if it is one.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            KeyValue::Number(v) => Some(*v),
            _ => None,
        }
    }

    fn to_toml(&self) -> toml::Value {
        match self {
            KeyValue::Number(v) => toml::Value::Float(*v),
            KeyValue::Numbers(v) => toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect()),
            KeyValue::Integers(v) => toml::Value::Array(v.iter().map(|x| toml::Value::Integer(*x)).collect()),
            KeyValue::Text(t) => toml::Value::String(t.clone()),
        }
    }

    fn from_toml(v: &toml::Value) -> KeyValue {
        match v {
            toml::Value::Float(f) => KeyValue::Number(*f),
            toml::Value::Integer(i) => KeyValue::Number(*i as f64),
            toml::Value::Array(a) if a.iter().all(|x| x.as_integer().is_some()) && !a.is_empty() => {
                KeyValue::Integers(a.iter().filter_map(|x| x.as_integer()).collect())
            }
            toml::Value::Array(a) => KeyValue::Numbers(
                a.iter()
                    .map(|x| {
                        x.as_float()
                            .or(x.as_integer().map(|i| i as f64))
                            .unwrap_or(f64::NAN)
                    })
                    .collect(),
            ),
            toml::Value::String(s) => KeyValue::Text(s.clone()),
            other => KeyValue::Text(other.to_string()),
        }
    }
}

impl std::fmt::Display for KeyValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::error::short_num;
        match self {
            KeyValue::Number(v) => f.write_str(&short_num(*v)),
            KeyValue::Numbers(v) => {
                write!(
                    f,
                    "[{}]",
                    v.iter().map(|x| short_num(*x)).collect::<Vec<_>>().join(", ")
                )
            }
            KeyValue::Integers(v) => {
                write!(
                    f,
                    "[{}]",
                    v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")
                )
            }
            KeyValue::Text(t) => f.write_str(t),
        }
    }
}

impl From<f64> for KeyValue {
    fn from(v: f64) -> Self {
        KeyValue::Number(v)
    }
}
impl From<Vec<f64>> for KeyValue {
    fn from(v: Vec<f64>) -> Self {
        KeyValue::Numbers(v)
    }
}
impl From<&[f64]> for KeyValue {
    fn from(v: &[f64]) -> Self {
        KeyValue::Numbers(v.to_vec())
    }
}
impl From<Vec<i64>> for KeyValue {
    fn from(v: Vec<i64>) -> Self {
        KeyValue::Integers(v)
    }
}
impl From<&str> for KeyValue {
    fn from(v: &str) -> Self {
        KeyValue::Text(v.to_owned())
    }
}
impl From<String> for KeyValue {
    fn from(v: String) -> Self {
        KeyValue::Text(v)
    }
}

/// The schema entry of a dotted key, or the refusal with the nearest valid key.
fn schema_entry(key: &str) -> Result<&'static SchemaKey> {
    let key = key.trim();
    if key.is_empty() {
        return Err(Error::invalid(
            "key",
            "",
            "a section.key, e.g. shock_absorber.ratio",
        ));
    }
    let (section, name) = key.split_once('.').unwrap_or(("", key));
    schema_key(section, name).ok_or_else(|| unknown_dotted(key))
}

/// Type of a schema value, for checking before deserialisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// Any TOML string.
    Text,
    /// One of the listed words.
    Word(&'static [&'static str]),
    /// A finite float (integers accepted).
    Number,
    /// An array of floats.
    Numbers,
    /// An array of integers.
    Integers,
}

/// One key of the vehicle-file schema.
#[derive(Debug, Clone, Copy)]
pub struct SchemaKey {
    /// Section (`""` for top level).
    pub section: &'static str,
    /// Key within the section.
    pub key: &'static str,
    /// Expected value type.
    pub kind: ValueKind,
    /// Whether the key must be present.
    pub required: bool,
    /// Unit and meaning, for messages.
    pub help: &'static str,
}

const fn k(
    section: &'static str,
    key: &'static str,
    kind: ValueKind,
    required: bool,
    help: &'static str,
) -> SchemaKey {
    SchemaKey {
        section,
        key,
        kind,
        required,
        help,
    }
}

use ValueKind::{Integers, Number, Numbers, Text, Word};

/// Every key a vehicle file may contain.
pub const SCHEMA: &[SchemaKey] = &[
    k("", "name", Text, true, "vehicle name"),
    k("hull", "mass", Number, true, "kg"),
    k("hull", "pitch_inertia", Number, true, "kg·m²"),
    k("hull", "seat_x", Number, true, "m forward of CG"),
    k("road_wheels", "x", Numbers, true, "m forward of CG, front first"),
    k("road_wheels", "mass", Number, true, "kg per wheel"),
    k("road_wheels", "tire_stiffness", Number, true, "N/m"),
    k("road_wheels", "radius", Number, true, "m"),
    k("road_wheels", "tire_damping", Number, false, "N·s/m"),
    k(
        "road_wheels",
        "contact",
        Word(&["point", "envelope", "radial", "radial-exact"]),
        false,
        "contact model",
    ),
    k(
        "road_wheels",
        "contact_arc",
        Number,
        false,
        "deg, half-angle of the radial-spring arc",
    ),
    k("torsion_bar", "diameter", Number, true, "m"),
    k("torsion_bar", "length", Number, true, "m"),
    k("torsion_bar", "shear_modulus", Number, true, "Pa"),
    k("torsion_bar", "arm_length", Number, true, "m"),
    k("torsion_bar", "assembly_angle", Number, true, "deg"),
    k("torsion_bar", "max_twist", Number, true, "deg"),
    k("torsion_bar", "bump_stop_stiffness", Number, true, "N/m"),
    k("torsion_bar", "rebound_stop_stiffness", Number, true, "N/m"),
    k(
        "torsion_bar",
        "characteristic",
        Word(&["geometric", "linear"]),
        false,
        "spring kind",
    ),
    k(
        "torsion_bar",
        "rate",
        Number,
        false,
        "N/m, for characteristic = \"linear\"",
    ),
    k(
        "shock_absorber",
        "wheels",
        Integers,
        true,
        "1-based station numbers",
    ),
    k(
        "shock_absorber",
        "ratio",
        Number,
        true,
        "piston stroke per wheel travel",
    ),
    k(
        "shock_absorber",
        "model",
        Word(&["linear", "bilinear", "table", "series"]),
        true,
        "damper kind",
    ),
    k("shock_absorber", "coefficient", Number, false, "N·s/m"),
    k("shock_absorber", "compression", Number, false, "N·s/m"),
    k("shock_absorber", "rebound", Number, false, "N·s/m"),
    k(
        "shock_absorber",
        "velocity",
        Numbers,
        false,
        "m/s, rebound positive",
    ),
    k("shock_absorber", "force", Numbers, false, "N, rebound positive"),
    k(
        "shock_absorber",
        "stiffness_rebound",
        Number,
        false,
        "N/m, series compliance in rebound",
    ),
    k(
        "shock_absorber",
        "stiffness_compression",
        Number,
        false,
        "N/m, series compliance in compression",
    ),
    k("track", "tension", Number, true, "N, static belt tension"),
    k(
        "track",
        "belt_stiffness",
        Number,
        true,
        "N/m, tension per metre of run length",
    ),
    k("track", "thickness", Number, true, "m"),
    k("track", "idler_x", Number, true, "m forward of CG"),
    k("track", "idler_height", Number, true, "m above ground"),
    k("track", "sprocket_x", Number, true, "m forward of CG"),
    k("track", "sprocket_height", Number, true, "m above ground"),
];

const SECTIONS: &[&str] = &["hull", "road_wheels", "torsion_bar", "shock_absorber", "track"];

/// Sections that may be absent as a whole; their keys are required only when present.
const OPTIONAL_SECTIONS: &[&str] = &["track"];

fn dotted(section: &str, key: &str) -> String {
    if section.is_empty() {
        key.to_owned()
    } else {
        format!("{section}.{key}")
    }
}

fn all_dotted_keys() -> Vec<String> {
    SCHEMA.iter().map(|s| dotted(s.section, s.key)).collect()
}

fn schema_key(section: &str, key: &str) -> Option<&'static SchemaKey> {
    SCHEMA.iter().find(|s| s.section == section && s.key == key)
}

fn unknown_dotted(written: &str) -> Error {
    let keys = all_dotted_keys();
    let refs: Vec<&str> = keys.iter().map(String::as_str).collect();
    Error::UnknownKey {
        key: written.to_owned(),
        suggestion: nearest(written, &refs).map(str::to_owned),
    }
}

fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

/// Checks one value against its schema type; integers become floats where a float is wanted.
fn check_value(s: &SchemaKey, v: &toml::Value) -> Result<toml::Value> {
    let key = dotted(s.section, s.key);
    let bad = |allowed: &str| Error::invalid(key.clone(), show(v), allowed.to_owned());
    let num = |x: &toml::Value| -> Option<f64> {
        match x {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    };
    match s.kind {
        Text => match v {
            toml::Value::String(_) => Ok(v.clone()),
            _ => Err(bad("a quoted string")),
        },
        Word(words) => match v {
            toml::Value::String(w) if words.contains(&w.as_str()) => Ok(v.clone()),
            _ => Err(bad(&format!("one of {}", words.join(", ")))),
        },
        Number => match num(v) {
            Some(f) if f.is_finite() => Ok(toml::Value::Float(f)),
            _ => Err(bad(&format!("a finite number ({})", s.help))),
        },
        Numbers => match v {
            toml::Value::Array(a) => {
                let mut out = Vec::with_capacity(a.len());
                for (i, x) in a.iter().enumerate() {
                    match num(x) {
                        Some(f) if f.is_finite() => out.push(toml::Value::Float(f)),
                        _ => {
                            return Err(Error::invalid(
                                format!("{key}[{}]", i + 1),
                                show(x),
                                format!("a finite number ({})", s.help),
                            ))
                        }
                    }
                }
                Ok(toml::Value::Array(out))
            }
            _ => Err(bad(&format!("an array of numbers ({})", s.help))),
        },
        Integers => match v {
            toml::Value::Array(a) if a.iter().all(|x| x.as_integer().is_some()) => Ok(v.clone()),
            _ => Err(bad(&format!("an array of integers ({})", s.help))),
        },
    }
}

/// Parses the value of a `section.key=value` override: TOML syntax, or a bare word as a string.
fn parse_override_value(text: &str) -> toml::Value {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.to_owned())),
        Err(_) => toml::Value::String(text.trim().to_owned()),
    }
}

impl Vehicle {
    /// The built-in BMP-1: the physically complete model (`vehicles/bmp1.toml`).
    pub fn bmp1() -> Vehicle {
        // The embedded file is part of the build and covered by tests, so failure is a bug.
        Vehicle::from_toml(BMP1_TOML, &[]).unwrap_or_else(|e| panic!("built-in BMP-1 is invalid: {e}"))
    }

    /// The seed's BMP-1 (`vehicles/bmp1-seed.toml`): point contact, no road-wheel damping,
    /// no track.
    pub fn bmp1_seed() -> Vehicle {
        Vehicle::from_toml(BMP1_SEED_TOML, &[])
            .unwrap_or_else(|e| panic!("built-in BMP-1 (seed) is invalid: {e}"))
    }

    /// Parses and validates a vehicle file, applying `section.key=value` overrides first.
    pub fn from_toml(text: &str, overrides: &[String]) -> Result<Vehicle> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Parse {
            message: format!("TOML syntax: {}", one_line(e.message())) + &line_of(text, e.span()),
        })?;
        check_keys(&table)?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let mut checked = toml::Table::new();
        for s in SCHEMA {
            let present = if s.section.is_empty() {
                table.get(s.key)
            } else {
                table.get(s.section).and_then(|t| t.get(s.key))
            };
            match present {
                Some(v) => {
                    let v = check_value(s, v)?;
                    if s.section.is_empty() {
                        checked.insert(s.key.to_owned(), v);
                    } else {
                        checked
                            .entry(s.section)
                            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                            .as_table_mut()
                            .map(|t| t.insert(s.key.to_owned(), v));
                    }
                }
                None if s.required
                    && (!OPTIONAL_SECTIONS.contains(&s.section) || table.contains_key(s.section)) =>
                {
                    return Err(Error::MissingKey {
                        key: dotted(s.section, s.key),
                        allowed: format!("required ({})", s.help),
                    })
                }
                None => {}
            }
        }
        let vehicle = Vehicle::deserialize(toml::Value::Table(checked)).map_err(|e| Error::Parse {
            message: format!("vehicle schema: {}", one_line(e.message())),
        })?;
        vehicle.validate()?;
        for o in overrides {
            if let Some((key, value)) = o.split_once('=') {
                vehicle.check_used(key.trim(), value.trim())?;
            }
        }
        Ok(vehicle)
    }

    /// Refuses an override of a key that the vehicle's models in effect do not read (a
    /// damper coefficient on a table damper, the bar's rate on the geometric bar...): a
    /// sweep over it would give identical rows.
    fn check_used(&self, key: &str, value: &str) -> Result<()> {
        let (section, name) = key.split_once('.').unwrap_or(("", key));
        let not_read = |model: String, reads: &[&str]| {
            Err(Error::invalid(
                key,
                value,
                format!(
                    "a key the vehicle does not use: with {model} it reads {}",
                    reads.join(", ")
                ),
            ))
        };
        match section {
            "road_wheels" => {
                let contact = self.road_wheels.contact;
                let reads_radius = !matches!(contact, Contact::Point);
                let reads_arc = matches!(contact, Contact::Radial | Contact::RadialExact);
                let model = format!("road_wheels.contact = \"{}\"", contact_name(contact));
                let base = ["x", "mass", "tire_stiffness", "tire_damping", "contact"];
                match name {
                    "radius" if !reads_radius => not_read(model, &base),
                    "contact_arc" if !reads_arc => {
                        let mut reads = base.to_vec();
                        if reads_radius {
                            reads.push("radius");
                        }
                        not_read(model, &reads)
                    }
                    _ => Ok(()),
                }
            }
            "torsion_bar" => {
                let geometric = [
                    "diameter",
                    "length",
                    "shear_modulus",
                    "arm_length",
                    "assembly_angle",
                    "max_twist",
                    "bump_stop_stiffness",
                    "rebound_stop_stiffness",
                ];
                match self.torsion_bar.characteristic {
                    SpringCharacteristic::Geometric if name == "rate" => {
                        not_read("torsion_bar.characteristic = \"geometric\"".into(), &geometric)
                    }
                    SpringCharacteristic::Linear if geometric.contains(&name) => {
                        not_read("torsion_bar.characteristic = \"linear\"".into(), &["rate"])
                    }
                    _ => Ok(()),
                }
            }
            "shock_absorber" if name != "wheels" => {
                let s = &self.shock_absorber;
                if s.wheels.is_empty() {
                    return not_read("shock_absorber.wheels = []".into(), &["wheels"]);
                }
                let reads: &[&str] = match s.model {
                    DamperModel::Linear => &["coefficient"],
                    DamperModel::Bilinear => &["compression", "rebound"],
                    DamperModel::Table => &["velocity", "force"],
                    DamperModel::Series => {
                        &["velocity", "force", "stiffness_rebound", "stiffness_compression"]
                    }
                };
                if ["ratio", "model"].contains(&name) || reads.contains(&name) {
                    Ok(())
                } else {
                    let mut all = vec!["wheels", "ratio", "model"];
                    all.extend_from_slice(reads);
                    not_read(
                        format!("shock_absorber.model = \"{}\"", damper_model_name(s.model)),
                        &all,
                    )
                }
            }
            _ => Ok(()),
        }
    }

    /// Applies `section.key=value` overrides (values in TOML syntax, or a bare word) to
    /// an already valid vehicle, as [`Vehicle::set_all`] does.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Vehicle> {
        let mut edits = Vec::with_capacity(overrides.len());
        for o in overrides {
            let Some((key, value)) = o.split_once('=') else {
                return Err(Error::invalid(
                    "override",
                    o,
                    "section.key=value, e.g. shock_absorber.ratio=0.8",
                ));
            };
            let key = key.trim();
            let s = schema_entry(key)?;
            let parsed = check_value(s, &parse_override_value(value.trim()))?;
            edits.push((key.to_owned(), KeyValue::from_toml(&parsed)));
        }
        let mut v = self.clone();
        v.set_all(edits.iter().map(|(k, v)| (k.as_str(), v.clone())))?;
        Ok(v)
    }

    /// Sets one vehicle-file key (`section.key`) to a value, edits the vehicle and checks
    /// it again; refuses an unknown key, a value of the wrong type or range, and a key the
    /// vehicle's models in effect do not read (with the keys they do). On error the
    /// vehicle is unchanged.
    ///
    /// ```
    /// use trackride::Vehicle;
    /// let mut v = Vehicle::bmp1();
    /// v.set("shock_absorber.ratio", 0.8).unwrap();
    /// assert_eq!(v.get("shock_absorber.ratio").unwrap().as_number(), Some(0.8));
    /// assert!(v.set("shock_absorber.coefficient", 9000.0).is_err()); // a table damper
    /// ```
    pub fn set(&mut self, key: &str, value: impl Into<KeyValue>) -> Result<()> {
        self.set_all([(key, value.into())])
    }

    /// Sets several keys at once and checks the vehicle once, after all of them: needed
    /// when the keys depend on each other (`shock_absorber.model = "linear"` with its
    /// `coefficient`). On error the vehicle is unchanged.
    pub fn set_all<'k>(&mut self, edits: impl IntoIterator<Item = (&'k str, KeyValue)>) -> Result<()> {
        let mut v = self.clone();
        let mut keys = Vec::new();
        for (key, value) in edits {
            if keys.contains(&key) {
                return Err(Error::invalid(key, value.to_string(), "each key once"));
            }
            v.set_field(key, &value)?;
            keys.push(key);
        }
        if let Some(t) = &v.track {
            for (name, value) in t.fields() {
                if value.is_nan() {
                    return Err(Error::MissingKey {
                        key: format!("track.{name}"),
                        allowed: "required with the other [track] keys".into(),
                    });
                }
            }
        }
        v.validate()?;
        for key in &keys {
            let shown = v.get(key).map(|x| x.to_string()).unwrap_or_default();
            v.check_used(key, &shown)?;
        }
        *self = v;
        Ok(())
    }

    /// The value of one vehicle-file key (`section.key`); an optional key the vehicle does
    /// not set gives its default (absent track keys an error).
    pub fn get(&self, key: &str) -> Result<KeyValue> {
        schema_entry(key)?;
        let (section, name) = key.split_once('.').unwrap_or(("", key));
        let n = |v: f64| Ok(KeyValue::Number(v));
        let opt = |v: Option<f64>| {
            v.map(KeyValue::Number).ok_or_else(|| Error::MissingKey {
                key: key.to_owned(),
                allowed: "not set in this vehicle".into(),
            })
        };
        let (h, w, b, d) = (
            &self.hull,
            &self.road_wheels,
            &self.torsion_bar,
            &self.shock_absorber,
        );
        match (section, name) {
            ("", "name") => Ok(KeyValue::Text(self.name.clone())),
            ("hull", "mass") => n(h.mass),
            ("hull", "pitch_inertia") => n(h.pitch_inertia),
            ("hull", "seat_x") => n(h.seat_x),
            ("road_wheels", "x") => Ok(KeyValue::Numbers(w.x.clone())),
            ("road_wheels", "mass") => n(w.mass),
            ("road_wheels", "tire_stiffness") => n(w.tire_stiffness),
            ("road_wheels", "tire_damping") => n(w.tire_damping),
            ("road_wheels", "radius") => n(w.radius),
            ("road_wheels", "contact") => Ok(KeyValue::Text(contact_name(w.contact).into())),
            ("road_wheels", "contact_arc") => n(w.contact_arc.unwrap_or(DEFAULT_CONTACT_ARC_DEG)),
            ("torsion_bar", "diameter") => n(b.diameter),
            ("torsion_bar", "length") => n(b.length),
            ("torsion_bar", "shear_modulus") => n(b.shear_modulus),
            ("torsion_bar", "arm_length") => n(b.arm_length),
            ("torsion_bar", "assembly_angle") => n(b.assembly_angle),
            ("torsion_bar", "max_twist") => n(b.max_twist),
            ("torsion_bar", "bump_stop_stiffness") => n(b.bump_stop_stiffness),
            ("torsion_bar", "rebound_stop_stiffness") => n(b.rebound_stop_stiffness),
            ("torsion_bar", "characteristic") => Ok(KeyValue::Text(
                match b.characteristic {
                    SpringCharacteristic::Geometric => "geometric",
                    SpringCharacteristic::Linear => "linear",
                }
                .into(),
            )),
            ("torsion_bar", "rate") => opt(b.rate),
            ("shock_absorber", "wheels") => Ok(KeyValue::Integers(d.wheels.clone())),
            ("shock_absorber", "ratio") => n(d.ratio),
            ("shock_absorber", "model") => Ok(KeyValue::Text(damper_model_name(d.model).into())),
            ("shock_absorber", "coefficient") => opt(d.coefficient),
            ("shock_absorber", "compression") => opt(d.compression),
            ("shock_absorber", "rebound") => opt(d.rebound),
            ("shock_absorber", "stiffness_rebound") => opt(d.stiffness_rebound),
            ("shock_absorber", "stiffness_compression") => opt(d.stiffness_compression),
            ("shock_absorber", "velocity") => {
                d.velocity
                    .clone()
                    .map(KeyValue::Numbers)
                    .ok_or_else(|| Error::MissingKey {
                        key: key.into(),
                        allowed: "not set in this vehicle".into(),
                    })
            }
            ("shock_absorber", "force") => {
                d.force
                    .clone()
                    .map(KeyValue::Numbers)
                    .ok_or_else(|| Error::MissingKey {
                        key: key.into(),
                        allowed: "not set in this vehicle".into(),
                    })
            }
            ("track", _) => {
                let t = self.track.as_ref().ok_or_else(|| Error::MissingKey {
                    key: key.into(),
                    allowed: "the vehicle has no [track]".into(),
                })?;
                t.fields()
                    .into_iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| KeyValue::Number(v))
                    .ok_or_else(|| unknown_dotted(key))
            }
            _ => Err(unknown_dotted(key)),
        }
    }

    /// Assigns one key's value to its field, with the schema's type check; the vehicle is
    /// checked as a whole by the caller.
    fn set_field(&mut self, key: &str, value: &KeyValue) -> Result<()> {
        let s = schema_entry(key)?;
        let value = KeyValue::from_toml(&check_value(s, &value.to_toml())?);
        let (section, name) = (s.section, s.key);
        let num = || value.as_number().unwrap_or(f64::NAN);
        let word = || match &value {
            KeyValue::Text(t) => t.clone(),
            other => other.to_string(),
        };
        let numbers = || match &value {
            KeyValue::Numbers(v) => v.clone(),
            KeyValue::Integers(v) => v.iter().map(|i| *i as f64).collect(),
            KeyValue::Number(v) => vec![*v],
            KeyValue::Text(_) => Vec::new(),
        };
        let (h, w, b, d) = (
            &mut self.hull,
            &mut self.road_wheels,
            &mut self.torsion_bar,
            &mut self.shock_absorber,
        );
        match (section, name) {
            ("", "name") => self.name = word(),
            ("hull", "mass") => h.mass = num(),
            ("hull", "pitch_inertia") => h.pitch_inertia = num(),
            ("hull", "seat_x") => h.seat_x = num(),
            ("road_wheels", "x") => w.x = numbers(),
            ("road_wheels", "mass") => w.mass = num(),
            ("road_wheels", "tire_stiffness") => w.tire_stiffness = num(),
            ("road_wheels", "tire_damping") => w.tire_damping = num(),
            ("road_wheels", "radius") => w.radius = num(),
            ("road_wheels", "contact") => {
                w.contact = match word().as_str() {
                    "point" => Contact::Point,
                    "envelope" => Contact::Envelope,
                    "radial" => Contact::Radial,
                    _ => Contact::RadialExact,
                }
            }
            ("road_wheels", "contact_arc") => w.contact_arc = Some(num()),
            ("torsion_bar", "diameter") => b.diameter = num(),
            ("torsion_bar", "length") => b.length = num(),
            ("torsion_bar", "shear_modulus") => b.shear_modulus = num(),
            ("torsion_bar", "arm_length") => b.arm_length = num(),
            ("torsion_bar", "assembly_angle") => b.assembly_angle = num(),
            ("torsion_bar", "max_twist") => b.max_twist = num(),
            ("torsion_bar", "bump_stop_stiffness") => b.bump_stop_stiffness = num(),
            ("torsion_bar", "rebound_stop_stiffness") => b.rebound_stop_stiffness = num(),
            ("torsion_bar", "characteristic") => {
                b.characteristic = match word().as_str() {
                    "linear" => SpringCharacteristic::Linear,
                    _ => SpringCharacteristic::Geometric,
                }
            }
            ("torsion_bar", "rate") => b.rate = Some(num()),
            ("shock_absorber", "wheels") => {
                d.wheels = match &value {
                    KeyValue::Integers(v) => v.clone(),
                    _ => Vec::new(),
                }
            }
            ("shock_absorber", "ratio") => d.ratio = num(),
            ("shock_absorber", "model") => {
                d.model = match word().as_str() {
                    "linear" => DamperModel::Linear,
                    "bilinear" => DamperModel::Bilinear,
                    "series" => DamperModel::Series,
                    _ => DamperModel::Table,
                }
            }
            ("shock_absorber", "coefficient") => d.coefficient = Some(num()),
            ("shock_absorber", "compression") => d.compression = Some(num()),
            ("shock_absorber", "rebound") => d.rebound = Some(num()),
            ("shock_absorber", "velocity") => d.velocity = Some(numbers()),
            ("shock_absorber", "force") => d.force = Some(numbers()),
            ("shock_absorber", "stiffness_rebound") => d.stiffness_rebound = Some(num()),
            ("shock_absorber", "stiffness_compression") => d.stiffness_compression = Some(num()),
            ("track", name) => {
                let t = self.track.get_or_insert_with(TrackSpec::unset);
                let v = num();
                match name {
                    "tension" => t.tension = v,
                    "belt_stiffness" => t.belt_stiffness = v,
                    "thickness" => t.thickness = v,
                    "idler_x" => t.idler_x = v,
                    "idler_height" => t.idler_height = v,
                    "sprocket_x" => t.sprocket_x = v,
                    _ => t.sprocket_height = v,
                }
            }
            _ => return Err(unknown_dotted(key)),
        }
        Ok(())
    }

    /// The vehicle as a TOML document in the canonical schema.
    pub fn to_toml(&self) -> String {
        // Serialising plain data with finite numbers cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Number of road wheels.
    pub fn wheel_count(&self) -> usize {
        self.road_wheels.x.len()
    }

    /// Checks every physical range; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        positive("hull.mass", self.hull.mass, "kg")?;
        positive("hull.pitch_inertia", self.hull.pitch_inertia, "kg·m²")?;
        within("hull.seat_x", self.hull.seat_x, -50.0, 50.0, "m forward of CG")?;
        let x = &self.road_wheels.x;
        if x.is_empty() || x.len() > 64 {
            return Err(Error::invalid(
                "road_wheels.x",
                format!("{x:?}"),
                "1 to 64 wheel positions (m forward of CG)",
            ));
        }
        for (i, w) in x.windows(2).enumerate() {
            if w[1] >= w[0] {
                return Err(Error::invalid(
                    format!("road_wheels.x[{}]", i + 2),
                    w[1],
                    format!(
                        "strictly less than the wheel in front ({}): positions run front to rear",
                        w[0]
                    ),
                ));
            }
        }
        for (i, xi) in x.iter().enumerate() {
            within(
                &format!("road_wheels.x[{}]", i + 1),
                *xi,
                -50.0,
                50.0,
                "m forward of CG",
            )?;
        }
        positive("road_wheels.mass", self.road_wheels.mass, "kg")?;
        positive(
            "road_wheels.tire_stiffness",
            self.road_wheels.tire_stiffness,
            "N/m",
        )?;
        within("road_wheels.radius", self.road_wheels.radius, 1e-3, 5.0, "m")?;
        within(
            "road_wheels.tire_damping",
            self.road_wheels.tire_damping,
            0.0,
            1e7,
            "N·s/m",
        )?;
        if let Some(arc) = self.road_wheels.contact_arc {
            if !(arc.is_finite() && arc > 0.0 && arc <= 90.0) {
                return Err(Error::invalid(
                    "road_wheels.contact_arc",
                    arc,
                    "a half-angle in (0, 90] deg: the arc must cover some terrain",
                ));
            }
        }
        if let Some(t) = &self.track {
            t.validate(x)?;
        }
        TorsionBar::try_from_spec(&self.torsion_bar)?;
        let n = x.len() as i64;
        let mut seen = Vec::new();
        for (i, &w) in self.shock_absorber.wheels.iter().enumerate() {
            let key = format!("shock_absorber.wheels[{}]", i + 1);
            if w < 1 || w > n {
                return Err(Error::invalid(key, w, format!("a station number from 1 to {n}")));
            }
            if seen.contains(&w) {
                return Err(Error::invalid(key, w, "each station at most once"));
            }
            seen.push(w);
        }
        within(
            "shock_absorber.ratio",
            self.shock_absorber.ratio,
            1e-3,
            10.0,
            "piston stroke per unit wheel travel",
        )?;
        ShockAbsorber::try_from_spec(&self.shock_absorber)?;
        Ok(())
    }
}

impl TrackSpec {
    /// A track whose every value is still to be set (NaN), for building one key by key.
    fn unset() -> TrackSpec {
        TrackSpec {
            tension: f64::NAN,
            belt_stiffness: f64::NAN,
            thickness: f64::NAN,
            idler_x: f64::NAN,
            idler_height: f64::NAN,
            sprocket_x: f64::NAN,
            sprocket_height: f64::NAN,
        }
    }

    /// Every key of the section with its value.
    fn fields(&self) -> [(&'static str, f64); 7] {
        [
            ("tension", self.tension),
            ("belt_stiffness", self.belt_stiffness),
            ("thickness", self.thickness),
            ("idler_x", self.idler_x),
            ("idler_height", self.idler_height),
            ("sprocket_x", self.sprocket_x),
            ("sprocket_height", self.sprocket_height),
        ]
    }

    /// Checks the ranges and that idler and sprocket lie outside the road-wheel span, one
    /// ahead of the front wheel and one behind the rear one (`x` front first).
    fn validate(&self, x: &[f64]) -> Result<()> {
        within(
            "track.tension",
            self.tension,
            0.0,
            1e7,
            "N, static belt tension ≥ 0",
        )?;
        within("track.belt_stiffness", self.belt_stiffness, 0.0, 1e10, "N/m, ≥ 0")?;
        within("track.thickness", self.thickness, 0.0, 0.5, "m, ≥ 0")?;
        within(
            "track.idler_height",
            self.idler_height,
            0.0,
            5.0,
            "m above ground",
        )?;
        within(
            "track.sprocket_height",
            self.sprocket_height,
            0.0,
            5.0,
            "m above ground",
        )?;
        let (front, rear) = (x[0], x[x.len() - 1]);
        for (key, v) in [
            ("track.idler_x", self.idler_x),
            ("track.sprocket_x", self.sprocket_x),
        ] {
            within(key, v, -50.0, 50.0, "m forward of CG")?;
            if v <= front && v >= rear {
                return Err(Error::invalid(
                    key,
                    v,
                    format!(
                        "outside the road-wheel span [{rear}, {front}] m: the belt runs from one \
                         end, under every road wheel, to the other"
                    ),
                ));
            }
        }
        if (self.idler_x > front) == (self.sprocket_x > front) {
            return Err(Error::invalid(
                "track.sprocket_x",
                self.sprocket_x,
                format!(
                    "on the other side of the road wheels from the idler (idler_x = {})",
                    self.idler_x
                ),
            ));
        }
        Ok(())
    }
}

fn contact_name(c: Contact) -> &'static str {
    match c {
        Contact::Point => "point",
        Contact::Envelope => "envelope",
        Contact::Radial => "radial",
        Contact::RadialExact => "radial-exact",
    }
}

fn damper_model_name(m: DamperModel) -> &'static str {
    match m {
        DamperModel::Linear => "linear",
        DamperModel::Bilinear => "bilinear",
        DamperModel::Table => "table",
        DamperModel::Series => "series",
    }
}

/// Joins a multi-line parser message into one line.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

fn line_of(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    match span {
        Some(r) => {
            let line = text[..r.start.min(text.len())].matches('\n').count() + 1;
            format!(" (line {line})")
        }
        None => String::new(),
    }
}

fn check_keys(table: &toml::Table) -> Result<()> {
    for (name, value) in table {
        match value {
            toml::Value::Table(t) => {
                if !SECTIONS.contains(&name.as_str()) {
                    let mut known: Vec<&str> = SECTIONS.to_vec();
                    known.push("name");
                    return Err(Error::unknown_key(format!("[{name}]"), name, &known));
                }
                for key in t.keys() {
                    if schema_key(name, key).is_none() {
                        return Err(unknown_dotted(&dotted(name, key)));
                    }
                }
            }
            _ => {
                if schema_key("", name).is_none() {
                    return Err(unknown_dotted(name));
                }
            }
        }
    }
    Ok(())
}

fn apply_override(table: &mut toml::Table, o: &str) -> Result<()> {
    let Some((key, value)) = o.split_once('=') else {
        return Err(Error::invalid(
            "override",
            o,
            "section.key=value, e.g. shock_absorber.ratio=0.8",
        ));
    };
    let key = key.trim();
    let (section, name) = key.split_once('.').unwrap_or(("", key));
    if schema_key(section, name).is_none() {
        return Err(unknown_dotted(key));
    }
    let v = parse_override_value(value.trim());
    if section.is_empty() {
        table.insert(name.to_owned(), v);
    } else {
        let entry = table
            .entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry.as_table_mut() {
            Some(t) => {
                t.insert(name.to_owned(), v);
            }
            None => return Err(Error::invalid(section, show(entry), "a [section] table")),
        }
    }
    Ok(())
}

/// Refuses non-positive or non-finite values.
pub(crate) fn positive(key: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(key, v, format!("a finite number > 0 ({unit})")))
    }
}

/// Refuses negative or non-finite values.
pub(crate) fn non_negative(key: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(key, v, format!("a finite number ≥ 0 ({unit})")))
    }
}

/// Refuses values outside [lo, hi].
pub(crate) fn within(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::invalid(
            key,
            v,
            format!("a number from {lo} to {hi} ({unit})"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_bmp1_parses_with_six_wheels() {
        let v = Vehicle::bmp1();
        assert_eq!(v.name, "BMP-1");
        assert_eq!(v.wheel_count(), 6);
        assert_eq!(v.shock_absorber.wheels, vec![1, 6]);
        assert_eq!(v.road_wheels.contact, Contact::Radial);
        assert!(v.road_wheels.tire_damping > 0.0 && v.track.is_some());
        // The seed's vehicle is the same but for the keys beyond the seed.
        let seed = Vehicle::bmp1_seed();
        assert_eq!(seed.road_wheels.contact, Contact::Point);
        assert_eq!(seed.road_wheels.tire_damping, 0.0);
        assert!(seed.track.is_none());
        let mut stripped = v.clone();
        stripped.name = seed.name.clone();
        stripped.road_wheels.contact = Contact::Point;
        stripped.road_wheels.tire_damping = 0.0;
        stripped.road_wheels.contact_arc = None;
        stripped.track = None;
        assert_eq!(stripped, seed);
    }

    #[test]
    fn round_trip_through_toml_is_identity() {
        let v = Vehicle::bmp1();
        let again = Vehicle::from_toml(&v.to_toml(), &[]).unwrap();
        assert_eq!(v, again);
    }

    #[test]
    fn override_changes_value_and_accepts_bare_words() {
        let v = Vehicle::bmp1()
            .with_overrides(&[
                "shock_absorber.ratio=0.8".into(),
                "shock_absorber.model=linear".into(),
                "shock_absorber.coefficient=12000".into(),
                "road_wheels.x=[1.0,-1.0]".into(),
                "shock_absorber.wheels=[1,2]".into(),
            ])
            .unwrap();
        assert_eq!(v.shock_absorber.ratio, 0.8);
        assert_eq!(v.shock_absorber.model, DamperModel::Linear);
        assert_eq!(v.wheel_count(), 2);
    }

    fn err(text_edit: (&str, &str)) -> Error {
        let text = BMP1_TOML.replacen(text_edit.0, text_edit.1, 1);
        assert_ne!(text, BMP1_TOML, "edit {text_edit:?} did not apply");
        Vehicle::from_toml(&text, &[]).unwrap_err()
    }

    fn key_of(e: &Error) -> String {
        match e {
            Error::InvalidValue { key, .. }
            | Error::UnknownKey { key, .. }
            | Error::MissingKey { key, .. } => key.clone(),
            other => panic!("unexpected error kind {other:?}"),
        }
    }

    #[test]
    fn set_edits_the_vehicle_and_get_reads_every_key_back() {
        let complete = Vehicle::bmp1();
        // Every key the vehicle holds reads back and sets to itself without a change.
        for s in SCHEMA {
            let key = dotted(s.section, s.key);
            let Ok(value) = complete.get(&key) else { continue };
            let mut v = complete.clone();
            match v.set(&key, value.clone()) {
                Ok(()) => assert_eq!(v, complete, "{key} = {value}"),
                // Keys the models in effect do not read are refused even unchanged.
                Err(e) => assert!(e.to_string().contains("does not use"), "{key}: {e}"),
            }
        }
        let mut v = complete.clone();
        v.set("hull.mass", 6000.0).unwrap();
        assert_eq!(v.hull.mass, 6000.0);
        // Four stations: the dampers on the sixth must move with them.
        assert!(v.set("road_wheels.x", vec![1.6, 0.5, -0.5, -1.9]).is_err());
        v.set_all([
            ("road_wheels.x", KeyValue::from(vec![1.6, 0.5, -0.5, -1.9])),
            ("shock_absorber.wheels", KeyValue::from(vec![1i64, 4])),
        ])
        .unwrap();
        assert_eq!(v.wheel_count(), 4);
        // A refused edit leaves the vehicle as it was.
        let before = v.clone();
        assert!(v.set("hull.mass", -1.0).is_err());
        assert!(
            v.set("shock_absorber.model", "linear").is_err(),
            "no coefficient yet"
        );
        assert_eq!(v, before);
        // Keys that depend on each other go together.
        v.set_all([
            ("shock_absorber.model", KeyValue::from("linear")),
            ("shock_absorber.coefficient", KeyValue::from(9000.0)),
        ])
        .unwrap();
        assert_eq!(v.shock_absorber.coefficient, Some(9000.0));
        // A track, key by key, on the seed's vehicle; a partial one is refused.
        let mut seed = Vehicle::bmp1_seed();
        let e = seed.set("track.tension", 5000.0).unwrap_err();
        assert!(matches!(e, Error::MissingKey { .. }), "{e}");
        let track = complete.track.clone().unwrap();
        seed.set_all(
            track
                .fields()
                .map(|(k, v)| (format!("track.{k}"), KeyValue::Number(v)))
                .iter()
                .map(|(k, v)| (k.as_str(), v.clone())),
        )
        .unwrap();
        assert_eq!(seed.track, Some(track));
        assert!(seed.get("hull.mas").is_err());
        assert!(seed.set("hull.mass", "heavy").is_err());
    }

    #[test]
    fn overrides_of_keys_the_models_do_not_read_are_refused() {
        let refused = |base: &Vehicle, o: &[&str], key: &str, says: &str| {
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            let e = base.with_overrides(&o).unwrap_err();
            assert_eq!(key_of(&e), key, "{o:?}: {e}");
            assert!(e.to_string().contains(says), "{o:?}: {e}");
        };
        let (seed, complete) = (Vehicle::bmp1_seed(), Vehicle::bmp1());
        refused(
            &seed,
            &["shock_absorber.coefficient=9000"],
            "shock_absorber.coefficient",
            "\"table\" it reads",
        );
        refused(&seed, &["torsion_bar.rate=1e5"], "torsion_bar.rate", "geometric");
        refused(
            &seed,
            &[
                "torsion_bar.characteristic=linear",
                "torsion_bar.rate=1e5",
                "torsion_bar.diameter=0.04",
            ],
            "torsion_bar.diameter",
            "reads rate",
        );
        refused(&seed, &["road_wheels.radius=0.4"], "road_wheels.radius", "point");
        refused(
            &seed,
            &["road_wheels.contact_arc=45"],
            "road_wheels.contact_arc",
            "point",
        );
        refused(
            &seed,
            &["shock_absorber.wheels=[]", "shock_absorber.ratio=0.8"],
            "shock_absorber.ratio",
            "wheels = []",
        );
        // What the models do read is accepted, in any order.
        for o in [
            &["shock_absorber.coefficient=9000", "shock_absorber.model=linear"][..],
            &["road_wheels.contact_arc=45"][..],
            &["road_wheels.radius=0.4", "road_wheels.contact=envelope"][..],
            &["torsion_bar.characteristic=linear", "torsion_bar.rate=1e5"][..],
        ] {
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            let base = if o[0].contains("contact_arc") {
                &complete
            } else {
                &seed
            };
            base.with_overrides(&o).unwrap();
        }
    }

    #[test]
    fn unknown_key_suggests_nearest() {
        let e = err(("mass = 5500.0", "mas = 5500.0"));
        assert_eq!(
            e,
            Error::UnknownKey {
                key: "hull.mas".into(),
                suggestion: Some("hull.mass".into())
            }
        );
        let e = Vehicle::bmp1()
            .with_overrides(&["torsion_bar.diamter=0.04".into()])
            .unwrap_err();
        assert!(e.to_string().contains("torsion_bar.diameter"), "{e}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let cases: &[((&str, &str), &str)] = &[
            (("mass = 5500.0", "mass = -1.0"), "hull.mass"),
            (("mass = 120.0", "mass = \"heavy\""), "road_wheels.mass"),
            (("x = [1.60, 0.90", "x = [0.80, 0.90"), "road_wheels.x[2]"),
            (("wheels = [1, 6]", "wheels = [1, 7]"), "shock_absorber.wheels[2]"),
            (("wheels = [1, 6]", "wheels = [1, 1]"), "shock_absorber.wheels[2]"),
            (
                ("assembly_angle = 35.0", "assembly_angle = 95.0"),
                "torsion_bar.assembly_angle",
            ),
            (("max_twist = 50.0", "max_twist = 130.0"), "torsion_bar.max_twist"),
            (("model = \"table\"", "model = \"magic\""), "shock_absorber.model"),
            (("1.0, 1.6]", "1.0]"), "shock_absorber.force"),
            (("-0.2, -0.1", "-0.1, -0.2"), "shock_absorber.velocity[5]"),
            (
                ("tire_stiffness = 1.5e6", "tire_stiffness = nan"),
                "road_wheels.tire_stiffness",
            ),
            (("diameter = 0.038", "#"), "torsion_bar.diameter"),
        ];
        for (edit, key) in cases {
            let e = err(*edit);
            assert_eq!(key_of(&e), *key, "{edit:?}: {e}");
        }
    }
}
