//! Road height profiles z(X) under the tracks, and the rigid-disc contact filter.
//!
//! Conventions used throughout: ground coordinate X \[m\] is positive forward and the
//! front road wheel stands at X = 0 at t = 0; heights z \[m\] are positive up. Every
//! built-in profile is flat (z = 0) for X < 0, so the vehicle can settle on its static
//! equilibrium before anything reaches it.
//!
//! A road is described by a [`RoadSpec`] (parsed from `KIND[:key=value,...]`) and turned
//! into a [`RoadProfile`] once per run. Stochastic roads are generated on a grid when the
//! profile is built, so that [`RoadProfile::height`] is an O(1) lookup in the integrator's
//! hot loop and the same seed always gives the same bits.

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::error::{Error, Result};

/// Spatial frequency at which ISO 8608 quotes the class PSD [cycle/m].
const ISO_N0: f64 = 0.1;
/// Lowest spatial frequency of the synthesised ISO 8608 band [cycle/m]; waves longer than
/// 100 m are body motion of the whole vehicle, not ride excitation.
const ISO_N_MIN: f64 = 0.01;
/// Highest spatial frequency of the synthesised ISO 8608 band [cycle/m]; shorter waves are
/// filtered out by the road wheels' contact length anyway.
const ISO_N_MAX: f64 = 10.0;
/// Shortest FFT period \[m\], so that the frequency resolution 1/L is at least `ISO_N_MIN`.
const ISO_MIN_PERIOD: f64 = 100.0;
/// Extra FFT period beyond the longest X queried \[m\], so the profile never repeats
/// within a run.
const ISO_PERIOD_MARGIN: f64 = 10.0;
/// Length of the raised-cosine fade-in of the ISO road \[m\]: no wheel meets a jump at X = 0.
const ISO_FADE_LENGTH: f64 = 5.0;
/// Largest ISO grid spacing \[m\]: the grid must resolve `ISO_N_MAX` (Nyquist 1/(2 dx)).
const ISO_MAX_DX: f64 = 0.5 / ISO_N_MAX;
/// Largest grid spacing of any gridded road \[m\].
const MAX_DX: f64 = 1.0;
/// Largest number of grid points a road may allocate (about 512 MiB of f64), so that a
/// typo in the length or dx is refused instead of exhausting memory.
const MAX_GRID_POINTS: usize = 1 << 26;
/// Relative tolerance under which file points count as uniformly spaced.
const UNIFORM_TOLERANCE: f64 = 1e-9;

const KINDS_ALLOWED: &str = "one of flat, sine, random, iso8608, step, ramp, bump, file:PATH.csv";

/// Parsed road specification `KIND[:key=value,...]`.
///
/// Lengths and heights are in metres, X positive forward from the front wheel's position
/// at t = 0, z positive up. Every built-in kind is flat (z = 0) for X < 0. The textual form
/// is parsed by [`FromStr`] and written back, with every key, by [`fmt::Display`].
#[derive(Debug, Clone, PartialEq)]
pub enum RoadSpec {
    /// Level road, z = 0 everywhere. Spec: `flat`.
    Flat,
    /// Sinusoid z = amplitude·sin(2πX/wavelength) for X ≥ 0.
    /// Spec: `sine:amplitude=0.1,wavelength=6`.
    Sine {
        /// Amplitude \[m\]; negative flips the phase (the road first dips). Finite.
        amplitude: f64,
        /// Wavelength \[m\], > 0.
        wavelength: f64,
    },
    /// Ornstein–Uhlenbeck random road with variance sigma² and autocorrelation
    /// sigma²·exp(−rho·|ΔX|), generated exactly on a grid of spacing dx starting at z(0) = 0.
    /// Spec: `random:rho=0.45,sigma=0.01732,seed=1,dx=0.02`.
    Random {
        /// Inverse correlation length [1/m], > 0.
        rho: f64,
        /// Standard deviation of the height \[m\], ≥ 0.
        sigma: f64,
        /// Seed of the `Pcg64Mcg` generator; the same seed gives the same road bits.
        seed: u64,
        /// Grid spacing \[m\], 0 < dx ≤ 1; heights are interpolated linearly between nodes.
        dx: f64,
    },
    /// ISO 8608 road of the given class, harmonic superposition over 0.01–10 cycle/m with
    /// seeded random phases, faded in over the first 5 m.
    /// Spec: `iso8608:class=C,seed=1,dx=0.02`.
    Iso8608 {
        /// Road class A (smoothest) to H (roughest).
        class: IsoClass,
        /// Seed of the `Pcg64Mcg` generator of the phases.
        seed: u64,
        /// Grid spacing \[m\], 0 < dx ≤ 0.05 so that the grid resolves 10 cycle/m.
        dx: f64,
    },
    /// Step z = height for X ≥ at, 0 before. Spec: `step:height=0.1,at=1`.
    Step {
        /// Step height \[m\]; negative for a step down. Finite.
        height: f64,
        /// Position of the edge \[m\], ≥ 0.
        at: f64,
    },
    /// Linear ramp from 0 at X = at to height at X = at + length, height after.
    /// Spec: `ramp:height=0.1,length=1,at=1`.
    Ramp {
        /// Height reached at the top \[m\]; negative for a descent. Finite.
        height: f64,
        /// Horizontal length of the incline \[m\], > 0.
        length: f64,
        /// Position of the foot of the ramp \[m\], ≥ 0.
        at: f64,
    },
    /// Half-sine bump z = height·sin(π(X − at)/length) on [at, at + length], 0 elsewhere.
    /// Spec: `bump:height=0.1,length=1,at=1`.
    Bump {
        /// Peak height \[m\]; negative for a pothole-like dip. Finite.
        height: f64,
        /// Horizontal length of the bump \[m\], > 0.
        length: f64,
        /// Position where the bump starts \[m\], ≥ 0.
        at: f64,
    },
    /// Measured profile in a CSV file. The library does no I/O: the front end reads the
    /// file and builds the profile with [`RoadProfile::from_points`]. Spec: `file:PATH.csv`
    /// (everything after the first `:`, trimmed, is the path).
    File {
        /// Path of the CSV file as written in the spec.
        path: String,
    },
}

/// ISO 8608 road class, A (very good) to H (very poor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IsoClass {
    /// G_d(n0) = 16e-6 m³.
    A,
    /// G_d(n0) = 64e-6 m³.
    B,
    /// G_d(n0) = 256e-6 m³.
    C,
    /// G_d(n0) = 1024e-6 m³.
    D,
    /// G_d(n0) = 4096e-6 m³.
    E,
    /// G_d(n0) = 16384e-6 m³.
    F,
    /// G_d(n0) = 65536e-6 m³.
    G,
    /// G_d(n0) = 262144e-6 m³.
    H,
}

impl IsoClass {
    /// One-sided displacement PSD G_d(n0) of the class at n0 = 0.1 cycle/m \[m³\]
    /// (the geometric mean of the ISO 8608 class band).
    pub fn reference_psd(self) -> f64 {
        match self {
            IsoClass::A => 16e-6,
            IsoClass::B => 64e-6,
            IsoClass::C => 256e-6,
            IsoClass::D => 1024e-6,
            IsoClass::E => 4096e-6,
            IsoClass::F => 16384e-6,
            IsoClass::G => 65536e-6,
            IsoClass::H => 262144e-6,
        }
    }

    /// The class letter, upper case (`'A'`..=`'H'`).
    pub fn letter(self) -> char {
        match self {
            IsoClass::A => 'A',
            IsoClass::B => 'B',
            IsoClass::C => 'C',
            IsoClass::D => 'D',
            IsoClass::E => 'E',
            IsoClass::F => 'F',
            IsoClass::G => 'G',
            IsoClass::H => 'H',
        }
    }

    fn from_letter(c: char) -> Option<IsoClass> {
        Some(match c.to_ascii_uppercase() {
            'A' => IsoClass::A,
            'B' => IsoClass::B,
            'C' => IsoClass::C,
            'D' => IsoClass::D,
            'E' => IsoClass::E,
            'F' => IsoClass::F,
            'G' => IsoClass::G,
            'H' => IsoClass::H,
            _ => return None,
        })
    }
}

/// What a numeric parameter may be; one place for the check and its message, so parsing
/// and [`RoadProfile::from_spec`] (which may get a spec built in code) agree.
#[derive(Debug, Clone, Copy)]
enum Rule {
    Finite,
    NonNegative,
    Positive,
    GridStep,
    IsoGridStep,
    Wavelength,
}

/// Shortest sine wavelength \[m\]: shorter waves are finer than a road wheel's contact
/// feels (the radial contact's effective ground has a grid of a tenth of the wheel
/// radius) and cost the integrator steps without end (1e-300 m took minutes).
const MIN_WAVELENGTH: f64 = 0.1;

impl Rule {
    fn accepts(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Rule::Finite => true,
                Rule::NonNegative => v >= 0.0,
                Rule::Positive => v > 0.0,
                Rule::GridStep => v > 0.0 && v <= MAX_DX,
                Rule::IsoGridStep => v > 0.0 && v <= ISO_MAX_DX,
                Rule::Wavelength => v >= MIN_WAVELENGTH,
            }
    }

    fn allowed(self, unit: &str) -> String {
        match self {
            Rule::Finite => format!("a finite number ({unit})"),
            Rule::NonNegative => format!("a finite number >= 0 ({unit})"),
            Rule::Positive => format!("a finite number > 0 ({unit})"),
            Rule::GridStep => format!("a finite number > 0 and <= {MAX_DX} ({unit})"),
            Rule::IsoGridStep => format!(
                "a finite number > 0 and <= {ISO_MAX_DX} ({unit}), so the grid resolves {ISO_N_MAX} cycle/m"
            ),
            Rule::Wavelength => format!(
                "a finite number >= {MIN_WAVELENGTH} ({unit}): shorter waves are finer than a road wheel's contact resolves"
            ),
        }
    }
}

/// Rule and unit of each numeric key, by kind.
fn rule_of(kind: &str, key: &str) -> (Rule, &'static str) {
    match (kind, key) {
        ("sine", "wavelength") => (Rule::Wavelength, "m"),
        (_, "length") => (Rule::Positive, "m"),
        ("random", "rho") => (Rule::Positive, "1/m"),
        ("random", "sigma") => (Rule::NonNegative, "m"),
        ("random", "dx") => (Rule::GridStep, "m"),
        ("iso8608", "dx") => (Rule::IsoGridStep, "m"),
        (_, "at") => (Rule::NonNegative, "m"),
        _ => (Rule::Finite, "m"),
    }
}

fn key_name(kind: &str, key: &str) -> String {
    format!("road.{kind}.{key}")
}

fn check_number(kind: &str, key: &str, v: f64) -> Result<f64> {
    let (rule, unit) = rule_of(kind, key);
    if rule.accepts(v) {
        Ok(v)
    } else {
        Err(Error::invalid(key_name(kind, key), v, rule.allowed(unit)))
    }
}

const SEED_ALLOWED: &str = "a non-negative integer below 2^64";
const CLASS_ALLOWED: &str = "one letter A to H (ISO 8608 class)";

/// The `key=value` items of one spec, checked against the keys of its kind.
struct Params<'a> {
    kind: &'a str,
    items: Vec<(String, &'a str)>,
}

impl<'a> Params<'a> {
    fn parse(spec: &str, kind: &'a str, text: Option<&'a str>, known: &[&str]) -> Result<Self> {
        let mut items: Vec<(String, &'a str)> = Vec::new();
        let text = text.map(str::trim).unwrap_or("");
        if !text.is_empty() {
            for item in text.split(',') {
                let item = item.trim();
                let Some((key, value)) = item.split_once('=') else {
                    return Err(Error::Parse {
                        message: format!(
                            "road spec `{spec}`: `{item}` is not key=value (expected KIND[:key=value,...])"
                        ),
                    });
                };
                let key = key.trim().to_ascii_lowercase();
                let value = value.trim();
                if key.is_empty() {
                    return Err(Error::Parse {
                        message: format!("road spec `{spec}`: `{item}` has no key before `=`"),
                    });
                }
                if !known.contains(&key.as_str()) {
                    return Err(Error::unknown_key(key_name(kind, &key), &key, known));
                }
                if items.iter().any(|(k, _)| *k == key) {
                    return Err(Error::invalid(
                        key_name(kind, &key),
                        value,
                        "each key at most once per road spec",
                    ));
                }
                items.push((key, value));
            }
        }
        Ok(Params { kind, items })
    }

    fn raw(&self, key: &str) -> Option<&'a str> {
        self.items.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    fn number(&self, key: &str, default: f64) -> Result<f64> {
        let Some(text) = self.raw(key) else {
            return Ok(default);
        };
        match text.parse::<f64>() {
            Ok(v) if rule_of(self.kind, key).0.accepts(v) => Ok(v),
            _ => {
                let (rule, unit) = rule_of(self.kind, key);
                Err(Error::invalid(key_name(self.kind, key), text, rule.allowed(unit)))
            }
        }
    }

    fn seed(&self) -> Result<u64> {
        match self.raw("seed") {
            None => Ok(1),
            Some(text) => text
                .parse::<u64>()
                .map_err(|_| Error::invalid(key_name(self.kind, "seed"), text, SEED_ALLOWED)),
        }
    }

    fn class(&self) -> Result<IsoClass> {
        let Some(text) = self.raw("class") else {
            return Ok(IsoClass::C);
        };
        let mut chars = text.chars();
        match (chars.next(), chars.next()) {
            (Some(c), None) => IsoClass::from_letter(c),
            _ => None,
        }
        .ok_or_else(|| Error::invalid(key_name(self.kind, "class"), text, CLASS_ALLOWED))
    }
}

impl FromStr for RoadSpec {
    type Err = Error;

    /// Parses `KIND[:key=value,...]`. Kind and keys are case-insensitive, whitespace around
    /// items is ignored, omitted keys take the defaults shown in [`RoadSpec`]'s variants.
    /// `file:` takes the whole rest of the string (trimmed) as the path, so it may contain
    /// `:` or `,`.
    fn from_str(s: &str) -> Result<Self> {
        let spec = s.trim();
        let (kind_written, rest) = match spec.split_once(':') {
            Some((k, r)) => (k.trim(), Some(r)),
            None => (spec, None),
        };
        let kind = kind_written.to_ascii_lowercase();
        let known: &[&str] = match kind.as_str() {
            "flat" => &[],
            "sine" => &["amplitude", "wavelength"],
            "random" => &["rho", "sigma", "seed", "dx"],
            "iso8608" => &["class", "seed", "dx"],
            "step" => &["height", "at"],
            "ramp" | "bump" => &["height", "length", "at"],
            "file" => {
                let path = rest.map(str::trim).unwrap_or("");
                if path.is_empty() {
                    return Err(Error::invalid(
                        "road.file",
                        spec,
                        "a CSV path after `file:`, e.g. file:profile.csv",
                    ));
                }
                return Ok(RoadSpec::File {
                    path: path.to_owned(),
                });
            }
            _ => return Err(Error::invalid("road", kind_written, KINDS_ALLOWED)),
        };
        let p = Params::parse(spec, &kind, rest, known)?;
        Ok(match kind.as_str() {
            "flat" => RoadSpec::Flat,
            "sine" => RoadSpec::Sine {
                amplitude: p.number("amplitude", 0.1)?,
                wavelength: p.number("wavelength", 6.0)?,
            },
            "random" => RoadSpec::Random {
                rho: p.number("rho", 0.45)?,
                sigma: p.number("sigma", 0.01732)?,
                seed: p.seed()?,
                dx: p.number("dx", 0.02)?,
            },
            "iso8608" => RoadSpec::Iso8608 {
                class: p.class()?,
                seed: p.seed()?,
                dx: p.number("dx", 0.02)?,
            },
            "step" => RoadSpec::Step {
                height: p.number("height", 0.1)?,
                at: p.number("at", 1.0)?,
            },
            "ramp" => RoadSpec::Ramp {
                height: p.number("height", 0.1)?,
                length: p.number("length", 1.0)?,
                at: p.number("at", 1.0)?,
            },
            _ => RoadSpec::Bump {
                height: p.number("height", 0.1)?,
                length: p.number("length", 1.0)?,
                at: p.number("at", 1.0)?,
            },
        })
    }
}

impl fmt::Display for RoadSpec {
    /// Canonical spec with every key, e.g. `random:rho=0.45,sigma=0.01732,seed=1,dx=0.02`.
    /// Numbers use Rust's shortest round-trip formatting, so parsing the output gives back
    /// an equal spec.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RoadSpec::Flat => write!(f, "flat"),
            RoadSpec::Sine {
                amplitude,
                wavelength,
            } => write!(f, "sine:amplitude={amplitude},wavelength={wavelength}"),
            RoadSpec::Random { rho, sigma, seed, dx } => {
                write!(f, "random:rho={rho},sigma={sigma},seed={seed},dx={dx}")
            }
            RoadSpec::Iso8608 { class, seed, dx } => {
                write!(f, "iso8608:class={},seed={seed},dx={dx}", class.letter())
            }
            RoadSpec::Step { height, at } => write!(f, "step:height={height},at={at}"),
            RoadSpec::Ramp { height, length, at } => {
                write!(f, "ramp:height={height},length={length},at={at}")
            }
            RoadSpec::Bump { height, length, at } => {
                write!(f, "bump:height={height},length={length},at={at}")
            }
            RoadSpec::File { path } => write!(f, "file:{path}"),
        }
    }
}

impl RoadSpec {
    /// The kind as written in specs: `flat`, `sine`, `random`, `iso8608`, `step`, `ramp`,
    /// `bump` or `file`.
    pub fn kind(&self) -> &'static str {
        match self {
            RoadSpec::Flat => "flat",
            RoadSpec::Sine { .. } => "sine",
            RoadSpec::Random { .. } => "random",
            RoadSpec::Iso8608 { .. } => "iso8608",
            RoadSpec::Step { .. } => "step",
            RoadSpec::Ramp { .. } => "ramp",
            RoadSpec::Bump { .. } => "bump",
            RoadSpec::File { .. } => "file",
        }
    }

    /// True for the seeded random kinds (`random`, `iso8608`), whose profile changes
    /// with [`RoadSpec::with_seed`].
    pub fn is_stochastic(&self) -> bool {
        matches!(self, RoadSpec::Random { .. } | RoadSpec::Iso8608 { .. })
    }

    /// The same spec with another seed, for Monte-Carlo runs over road realisations;
    /// deterministic kinds are returned unchanged.
    pub fn with_seed(&self, seed: u64) -> RoadSpec {
        let mut spec = self.clone();
        match &mut spec {
            RoadSpec::Random { seed: s, .. } | RoadSpec::Iso8608 { seed: s, .. } => *s = seed,
            _ => {}
        }
        spec
    }

    /// Rechecks the numeric ranges: the variants are public, so a spec need not have come
    /// through the parser.
    fn check(&self) -> Result<()> {
        let kind = self.kind();
        let numbers: Vec<(&str, f64)> = match *self {
            RoadSpec::Flat | RoadSpec::File { .. } => vec![],
            RoadSpec::Sine {
                amplitude,
                wavelength,
            } => vec![("amplitude", amplitude), ("wavelength", wavelength)],
            RoadSpec::Random { rho, sigma, dx, .. } => {
                vec![("rho", rho), ("sigma", sigma), ("dx", dx)]
            }
            RoadSpec::Iso8608 { dx, .. } => vec![("dx", dx)],
            RoadSpec::Step { height, at } => vec![("height", height), ("at", at)],
            RoadSpec::Ramp { height, length, at } | RoadSpec::Bump { height, length, at } => {
                vec![("height", height), ("length", length), ("at", at)]
            }
        };
        for (key, v) in numbers {
            check_number(kind, key, v)?;
        }
        Ok(())
    }
}

/// A road height profile z(X) ready for O(1) evaluation.
///
/// X \[m\] forward, z \[m\] up. Built once per run by [`RoadProfile::from_spec`],
/// [`RoadProfile::from_points`] or [`RoadProfile::envelope`], then queried with
/// [`RoadProfile::height`].
#[derive(Debug, Clone)]
pub struct RoadProfile {
    shape: Shape,
    /// Largest X the profile was built for \[m\] (the run's length for a spec, the last
    /// point of a file or tabulated profile).
    length: f64,
}

#[derive(Debug, Clone)]
enum Shape {
    Flat,
    Sine {
        amplitude: f64,
        /// 2π/wavelength [rad/m], kept so the hot path does not divide.
        wavenumber: f64,
    },
    Step {
        height: f64,
        at: f64,
    },
    Ramp {
        height: f64,
        length: f64,
        at: f64,
    },
    Bump {
        height: f64,
        length: f64,
        at: f64,
    },
    /// Uniform grid X_i = x0 + i·dx, linear in between; `before`/`after` hold outside.
    Grid {
        x0: f64,
        dx: f64,
        /// 1/dx [1/m]: the hot path multiplies instead of dividing.
        inv_dx: f64,
        /// Shared: cloning a profile (one per sweep case, one per run) copies no heights.
        z: Arc<[f64]>,
        before: f64,
        after: f64,
    },
    /// Non-uniform points (x strictly increasing), linear in between, first/last value
    /// held outside; located by binary search.
    Points {
        x: Arc<[f64]>,
        z: Arc<[f64]>,
    },
    /// Uniform grid X_i = x0 + i·dx with heights and slopes, cubic Hermite in between (C¹),
    /// stored per cell as the cubic's coefficients in the cell's coordinate u ∈ [0, 1]
    /// (z + u·(m + u·(a2 + u·a3)), m the slope times dx) so that a lookup is one Horner
    /// sum; the end heights hold outside, with zero slope.
    Hermite {
        x0: f64,
        dx: f64,
        inv_dx: f64,
        cells: Arc<[[f64; 4]]>,
        before: f64,
        after: f64,
    },
}

/// The cubic segments of a [`Shape::Hermite`] profile, shared (no heights copied).
#[derive(Debug, Clone)]
pub(crate) struct HermiteCells {
    x0: f64,
    inv_dx: f64,
    cells: Arc<[[f64; 4]]>,
    before: f64,
    after: f64,
}

impl HermiteCells {
    /// Height \[m\] and slope [m/m] at ground coordinate `x` \[m\].
    #[inline(always)]
    pub(crate) fn at(&self, x: f64) -> (f64, f64) {
        hermite(self.x0, self.inv_dx, &self.cells, self.before, self.after, x)
    }
}

/// Height and slope of a [`Shape::Hermite`] profile at `x`.
#[inline(always)]
fn hermite(x0: f64, inv_dx: f64, cells: &[[f64; 4]], before: f64, after: f64, x: f64) -> (f64, f64) {
    let t = (x - x0) * inv_dx;
    let n = cells.len();
    if t >= 0.0 {
        if t >= n as f64 {
            (after, 0.0)
        } else {
            // Through u32 for speed, as in `height`.
            let i = (t as u32 as usize).min(n - 1);
            let u = t - i as f64;
            let [z, m, a2, a3] = cells[i];
            (
                z + u * (m + u * (a2 + u * a3)),
                (m + u * (2.0 * a2 + 3.0 * u * a3)) * inv_dx,
            )
        }
    } else {
        (before, 0.0)
    }
}

impl RoadProfile {
    /// Builds the profile of `spec`.
    ///
    /// `length_m` \[m\] is the largest X the run will query (front wheel travel + margin);
    /// grid roads (`random`, `iso8608`) are generated over [0, length_m] and hold their
    /// last value beyond it. It must be finite and ≥ 0; analytic kinds do not use it.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] for a parameter out of range (the spec's fields are public,
    /// so they are checked again here), for a bad `length_m` (key `road.length`), for a grid
    /// larger than 2^26 points, and for `file:` (key `road`): the library does no I/O, so
    /// the front end must read the CSV and call [`RoadProfile::from_points`].
    pub fn from_spec(spec: &RoadSpec, length_m: f64) -> Result<RoadProfile> {
        if !(length_m.is_finite() && length_m >= 0.0) {
            return Err(Error::invalid(
                "road.length",
                length_m,
                "a finite number >= 0 (m): the largest X the run queries",
            ));
        }
        spec.check()?;
        let shape =
            match *spec {
                RoadSpec::Flat => Shape::Flat,
                RoadSpec::Sine {
                    amplitude,
                    wavelength,
                } => Shape::Sine {
                    amplitude,
                    wavenumber: TAU / wavelength,
                },
                RoadSpec::Step { height, at } => Shape::Step { height, at },
                RoadSpec::Ramp { height, length, at } => Shape::Ramp { height, length, at },
                RoadSpec::Bump { height, length, at } => Shape::Bump { height, length, at },
                RoadSpec::Random { rho, sigma, seed, dx } => {
                    let n = grid_points(length_m, dx)?;
                    grid_shape(0.0, dx, ou_grid(rho, sigma, seed, dx, n))
                }
                RoadSpec::Iso8608 { class, seed, dx } => {
                    grid_shape(0.0, dx, iso8608_grid(class, seed, dx, length_m)?)
                }
                RoadSpec::File { .. } => return Err(Error::invalid(
                    "road",
                    spec,
                    "a file road is loaded by the front end: read the CSV and call RoadProfile::from_points",
                )),
            };
        Ok(RoadProfile {
            shape,
            length: length_m,
        })
    }

    /// Level ground at z = 0 everywhere: the road of a static equilibrium or a
    /// linearisation.
    pub fn level() -> RoadProfile {
        RoadProfile {
            shape: Shape::Flat,
            length: 0.0,
        }
    }

    /// Builds a profile from measured points (X \[m\], z \[m\]): linear interpolation in
    /// between, the first z before the first point and the last z after the last one.
    ///
    /// If the x are uniformly spaced (each within 1e-9 of the spacing from its ideal
    /// position) the profile is stored as a grid and [`RoadProfile::height`] is O(1);
    /// otherwise it is a general piecewise-linear profile located by binary search,
    /// O(log n) per query.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] with key `road.file.x` for fewer than 2 points, a non-finite
    /// x or x not strictly increasing, and `road.file.z` for a non-finite z or a length
    /// different from x's.
    pub fn from_points(x: &[f64], z: &[f64]) -> Result<RoadProfile> {
        if x.len() < 2 {
            return Err(Error::invalid(
                "road.file.x",
                format!("{} point(s)", x.len()),
                "at least 2 points",
            ));
        }
        if z.len() != x.len() {
            return Err(Error::invalid(
                "road.file.z",
                format!("{} value(s)", z.len()),
                format!("as many values as x ({})", x.len()),
            ));
        }
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid("road.file.x", bad, "finite numbers (m)"));
        }
        if let Some(bad) = z.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid("road.file.z", bad, "finite numbers (m)"));
        }
        if let Some(i) = x.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "road.file.x",
                format!("{} at point {} after {}", x[i + 1], i + 1, x[i]),
                "strictly increasing X (m)",
            ));
        }
        let n = x.len();
        let dx = (x[n - 1] - x[0]) / (n - 1) as f64;
        let uniform = dx > 0.0
            && x.iter()
                .enumerate()
                .all(|(i, &xi)| (xi - (x[0] + i as f64 * dx)).abs() <= UNIFORM_TOLERANCE * dx);
        let shape = if uniform {
            grid_shape(x[0], dx, z.to_vec())
        } else {
            Shape::Points {
                x: x.into(),
                z: z.into(),
            }
        };
        Ok(RoadProfile {
            shape,
            length: x[n - 1],
        })
    }

    /// A profile of heights `z` \[m\] and slopes `slope` [m/m] at X_i = x0 + i·dx \[m\],
    /// cubic Hermite in between, so that both height and slope are continuous; the end
    /// heights hold outside. Built by the front of a contact model (the effective ground of
    /// radial contact), not from user input.
    ///
    /// # Panics
    /// If `z` and `slope` differ in length or hold fewer than 2 values, or `dx` is not
    /// finite and > 0: these are the caller's numerics.
    pub fn from_hermite(x0: f64, dx: f64, z: Vec<f64>, slope: Vec<f64>) -> RoadProfile {
        assert!(
            z.len() >= 2 && z.len() == slope.len(),
            "from_hermite: need ≥ 2 heights and as many slopes"
        );
        assert!(
            dx.is_finite() && dx > 0.0,
            "from_hermite: dx = {dx} must be finite and > 0"
        );
        let length = x0 + (z.len() - 1) as f64 * dx;
        let cells: Vec<[f64; 4]> = (0..z.len() - 1)
            .map(|i| {
                let (z0, z1, m0, m1) = (z[i], z[i + 1], slope[i] * dx, slope[i + 1] * dx);
                [z0, m0, 3.0 * (z1 - z0) - 2.0 * m0 - m1, 2.0 * (z0 - z1) + m0 + m1]
            })
            .collect();
        RoadProfile {
            shape: Shape::Hermite {
                x0,
                dx,
                inv_dx: 1.0 / dx,
                cells: cells.into(),
                before: z[0],
                after: z[z.len() - 1],
            },
            length,
        }
    }

    /// Largest ground coordinate X \[m\] the profile was built to cover: the length asked of
    /// [`RoadProfile::from_spec`], the last point of a file or tabulated profile. Beyond
    /// it a profile holds its last value (analytic ones go on).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The cubic segments of a tabulated C¹ profile (see [`RoadProfile::from_hermite`]), for
    /// a contact model that reads them directly in its hot loop.
    pub(crate) fn hermite_cells(&self) -> Option<HermiteCells> {
        match &self.shape {
            Shape::Hermite {
                x0,
                inv_dx,
                cells,
                before,
                after,
                ..
            } => Some(HermiteCells {
                x0: *x0,
                inv_dx: *inv_dx,
                cells: cells.clone(),
                before: *before,
                after: *after,
            }),
            _ => None,
        }
    }

    /// True for the level road `flat`, whose contact filters are the identity.
    pub fn is_flat(&self) -> bool {
        matches!(self.shape, Shape::Flat)
    }

    /// Road height z(X) [m, up] at ground coordinate `x` [m, forward].
    ///
    /// O(1) for analytic and grid roads (O(log n) for non-uniform file points), never
    /// allocates and never panics. Outside a grid or point set the end values hold.
    /// Non-finite input: −∞ and NaN give the value before the start of the profile (0 for
    /// built-in roads, the first point for file roads), +∞ the value after the end (0 for
    /// `sine`, whose sin(∞) has no value).
    #[inline]
    pub fn height(&self, x: f64) -> f64 {
        // Every comparison below is written so that NaN takes the "before" branch.
        match &self.shape {
            Shape::Flat => 0.0,
            Shape::Sine {
                amplitude,
                wavenumber,
            } => {
                // The phase overflows to ∞ for x near f64::MAX, where sin has no value.
                let phase = wavenumber * x;
                if x >= 0.0 && phase.is_finite() {
                    amplitude * phase.sin()
                } else {
                    0.0
                }
            }
            Shape::Step { height, at } => {
                if x >= *at {
                    *height
                } else {
                    0.0
                }
            }
            Shape::Ramp { height, length, at } => {
                if x > *at {
                    if x >= at + length {
                        *height
                    } else {
                        height * (x - at) / length
                    }
                } else {
                    0.0
                }
            }
            Shape::Bump { height, length, at } => {
                if x > *at && x < at + length {
                    height * (PI * (x - at) / length).sin()
                } else {
                    0.0
                }
            }
            Shape::Grid {
                x0,
                inv_dx,
                z,
                before,
                after,
                ..
            } => {
                let t = (x - x0) * inv_dx;
                let last = z.len() - 1;
                if t >= 0.0 {
                    if t >= last as f64 {
                        *after
                    } else {
                        // 0 ≤ t < last, so i ≤ last − 1; the min only guards against
                        // rounding. Through u32: x86-64 converts f64 to a 32-bit integer
                        // in one instruction but to usize through a branchy sequence (a
                        // tenth of a smooth-road run's instructions). No grid is near
                        // 2^32 nodes (32 GiB).
                        let i = (t as u32 as usize).min(last - 1);
                        let f = t - i as f64;
                        z[i] + f * (z[i + 1] - z[i])
                    }
                } else {
                    *before
                }
            }
            Shape::Points { x: xs, z } => {
                let last = xs.len() - 1;
                if x > xs[0] {
                    if x >= xs[last] {
                        z[last]
                    } else {
                        let i = xs.partition_point(|&v| v <= x).clamp(1, last);
                        let (xa, xb) = (xs[i - 1], xs[i]);
                        z[i - 1] + (x - xa) / (xb - xa) * (z[i] - z[i - 1])
                    }
                } else {
                    z[0]
                }
            }
            Shape::Hermite {
                x0,
                inv_dx,
                cells,
                before,
                after,
                ..
            } => hermite(*x0, *inv_dx, cells, *before, *after, x).0,
        }
    }

    /// Height z(X) \[m, up\] and slope dz/dX [m/m] at ground coordinate `x` \[m, forward\].
    ///
    /// The slope is the derivative of [`RoadProfile::height`]: the segment's slope on grid
    /// and file roads (the right-hand one at a node), 0 where the height holds (before and
    /// after a profile, on a step's two levels) and at a step's edge, whose jump has no
    /// slope. Same conventions as `height` for non-finite input (slope 0). A tyre damper
    /// sees the road rate dz/dt = v·dz/dX under a wheel moving forward at v.
    #[inline(always)]
    pub fn height_and_slope(&self, x: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Flat => (0.0, 0.0),
            Shape::Sine {
                amplitude,
                wavenumber,
            } => {
                let phase = wavenumber * x;
                if x >= 0.0 && phase.is_finite() {
                    let (s, c) = phase.sin_cos();
                    (amplitude * s, amplitude * wavenumber * c)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::Step { .. } => (self.height(x), 0.0),
            Shape::Ramp { height, length, at } => {
                if x > *at && x < at + length {
                    (height * (x - at) / length, height / length)
                } else {
                    (self.height(x), 0.0)
                }
            }
            Shape::Bump { height, length, at } => {
                if x > *at && x < at + length {
                    let (s, c) = (PI * (x - at) / length).sin_cos();
                    (height * s, height * PI / length * c)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::Grid {
                x0,
                inv_dx,
                z,
                before,
                after,
                ..
            } => {
                let t = (x - x0) * inv_dx;
                let last = z.len() - 1;
                if t >= 0.0 {
                    if t >= last as f64 {
                        (*after, 0.0)
                    } else {
                        // Through u32 for speed, as in `height`.
                        let i = (t as u32 as usize).min(last - 1);
                        let f = t - i as f64;
                        let dz = z[i + 1] - z[i];
                        (z[i] + f * dz, dz * inv_dx)
                    }
                } else {
                    (*before, 0.0)
                }
            }
            Shape::Points { x: xs, z } => {
                let last = xs.len() - 1;
                if x > xs[0] && x < xs[last] {
                    let i = xs.partition_point(|&v| v <= x).clamp(1, last);
                    let (xa, xb) = (xs[i - 1], xs[i]);
                    let slope = (z[i] - z[i - 1]) / (xb - xa);
                    (z[i - 1] + (x - xa) / (xb - xa) * (z[i] - z[i - 1]), slope)
                } else {
                    (self.height(x), 0.0)
                }
            }
            Shape::Hermite {
                x0,
                inv_dx,
                cells,
                before,
                after,
                ..
            } => hermite(*x0, *inv_dx, cells, *before, *after, x),
        }
    }

    /// Height \[m, up\] and slope dz/dX [m/m] as [`RoadProfile::height_and_slope`], but with
    /// grid roads read through a quadratic B-spline of their nodes, whose slope is
    /// continuous: a damper that sees the terrain's rate then meets no slope jumps at the
    /// nodes. The spline averages over about one grid spacing (a node's value is
    /// (z_{k−1} + 6·z_k + z_{k+1})/8); it stays within the nodes' range. Other profiles
    /// are as `height_and_slope`.
    #[inline]
    pub fn smooth_height_and_slope(&self, x: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Grid { x0, inv_dx, z, .. } => {
                let t = (x - x0) * inv_dx;
                let last = z.len() - 1;
                // Beyond the ends the spline sees the end values repeated, so it holds them
                // (and is level) a little beyond the grid.
                if t >= -2.0 && t < last as f64 + 2.0 {
                    let (k, u, za, zb, zc, zd) = if t >= 1.0 && t < last as f64 - 1.0 {
                        // Interior: no clamping, and the truncation is the floor.
                        let k = t as u32 as usize;
                        (k as isize, t - k as f64, z[k - 1], z[k], z[k + 1], z[k + 2])
                    } else {
                        let node = |k: isize| z[k.clamp(0, last as isize) as usize];
                        let k = t.floor() as isize;
                        (k, t - k as f64, node(k - 1), node(k), node(k + 1), node(k + 2))
                    };
                    let _ = k;
                    let v = 1.0 - u;
                    let (u2, u3) = (u * u, u * u * u);
                    let height = (v * v * v * za
                        + (3.0 * u3 - 6.0 * u2 + 4.0) * zb
                        + (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * zc
                        + u3 * zd)
                        / 6.0;
                    let slope = (-3.0 * v * v * za
                        + (9.0 * u2 - 12.0 * u) * zb
                        + (-9.0 * u2 + 6.0 * u + 3.0) * zc
                        + 3.0 * u2 * zd)
                        * (inv_dx / 6.0);
                    (height, slope)
                } else {
                    self.height_and_slope(x)
                }
            }
            _ => self.height_and_slope(x),
        }
    }

    /// X range \[m\] over which the profile is tabulated (grid, file and Hermite profiles),
    /// `None` for analytic ones.
    pub fn extent(&self) -> Option<(f64, f64)> {
        match &self.shape {
            Shape::Grid { x0, dx, z, .. } => Some((*x0, x0 + (z.len() - 1) as f64 * dx)),
            Shape::Hermite { x0, dx, cells, .. } => Some((*x0, x0 + cells.len() as f64 * dx)),
            Shape::Points { x, .. } => Some((x[0], x[x.len() - 1])),
            _ => None,
        }
    }

    /// An upper bound of the height over every window [X − half_width, X + half_width]
    /// \[m\], for skipping the parts of a contact patch that cannot touch the ground.
    ///
    /// Grid roads get a sliding maximum over their nodes (widened by two nodes, so that
    /// interpolation between nodes and a window end inside a cell stay covered);
    /// analytic and non-uniform file roads get one global bound. Build it once per run:
    /// it allocates as much as the road grid.
    pub(crate) fn ceiling(&self, half_width: f64) -> RoadCeiling {
        let half_width = if half_width.is_finite() {
            half_width.max(0.0)
        } else {
            0.0
        };
        let constant = |z: f64| RoadCeiling {
            x0: 0.0,
            inv_dx: 0.0,
            max: Arc::from(vec![z]),
        };
        match &self.shape {
            Shape::Flat => constant(0.0),
            Shape::Sine { amplitude, .. } => constant(amplitude.abs()),
            Shape::Step { height, .. } | Shape::Ramp { height, .. } | Shape::Bump { height, .. } => {
                constant(height.max(0.0))
            }
            Shape::Points { z, .. } => constant(z.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            // A cubic between nodes overshoots them by at most a quarter of its end slopes'
            // reach.
            Shape::Hermite { cells, after, .. } => {
                let top = cells.iter().fold(*after, |a, c| a.max(c[0]));
                let steep = cells.iter().fold(0.0_f64, |a, c| a.max(c[1].abs()));
                constant(top + 0.25 * steep)
            }
            Shape::Grid {
                x0, dx, inv_dx, z, ..
            } => {
                let reach = ((half_width / dx).ceil() as usize).saturating_add(2);
                RoadCeiling {
                    x0: *x0,
                    inv_dx: *inv_dx,
                    max: sliding_max(z, reach).into(),
                }
            }
        }
    }

    /// Height just before `x` (the left limit): differs from [`RoadProfile::height`] only at
    /// a step edge, where the disc can rest on the lower corner.
    fn height_left(&self, x: f64) -> f64 {
        match self.shape {
            Shape::Step { height, at } => {
                if x > at {
                    height
                } else {
                    0.0
                }
            }
            _ => self.height(x),
        }
    }

    /// X positions \[m\] where the height or its slope jumps, in increasing order, so an
    /// integrator can stop there instead of stepping over them: sine `[0]`, step `[at]`,
    /// ramp and bump `[at, at + length]`, flat and grid or file roads none (their kinks are
    /// at every node and too dense to stop at).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self.shape {
            Shape::Sine { .. } => vec![0.0],
            Shape::Step { at, .. } => vec![at],
            Shape::Ramp { length, at, .. } | Shape::Bump { length, at, .. } => {
                vec![at, at + length]
            }
            Shape::Flat | Shape::Grid { .. } | Shape::Points { .. } | Shape::Hermite { .. } => vec![],
        }
    }

    /// Origin and spacing (x0, dx) \[m\] of a uniform-grid profile, whose slope changes at
    /// every node X = x0 + k·dx; `None` for analytic and non-uniform profiles.
    pub fn grid(&self) -> Option<(f64, f64)> {
        match self.shape {
            Shape::Grid { x0, dx, .. } => Some((x0, dx)),
            _ => None,
        }
    }

    /// Rigid-disc contact filter: centre height of a disc of radius `radius` \[m\] rolling on
    /// this profile, minus the radius,
    /// e(X) = max over |u| ≤ R of z(X + u) + sqrt(R² − u²) − R  [m, up],
    /// sampled at X_j = x_start + j·dx for j = 0.. until X_j ≥ x_end (at least 2 points),
    /// returned as a grid profile holding its end values outside.
    ///
    /// The maximum is taken over the profile sampled on the same grid (O(N·R/dx)), plus the
    /// exact corners at the analytic profiles' [`RoadProfile::breakpoints`], so a step is
    /// climbed exactly: the centre starts rising sqrt(2Rh − h²) before an edge of height
    /// 0 < h < R. On smooth stretches the sampled maximum is low by at most about
    /// dx²/(8R). A `radius` ≤ 0 or NaN means a point contact: the profile itself is sampled.
    /// Build it once per run: it allocates.
    ///
    /// # Panics
    /// If `dx` is not finite and > 0, or `x_start`, `x_end` are not finite with
    /// x_start ≤ x_end: these are the caller's numerics, not user input.
    pub fn envelope(&self, radius: f64, x_start: f64, x_end: f64, dx: f64) -> RoadProfile {
        assert!(
            dx.is_finite() && dx > 0.0,
            "envelope: dx = {dx} must be finite and > 0"
        );
        assert!(
            x_start.is_finite() && x_end.is_finite() && x_start <= x_end,
            "envelope: need finite x_start <= x_end, got [{x_start}, {x_end}]"
        );
        let r = if radius > 0.0 { radius } else { 0.0 };
        // The tolerance keeps a span that is a whole number of dx from gaining a point
        // through rounding.
        let n = (((x_end - x_start) / dx - 1e-9).ceil().max(1.0) as usize) + 1;
        let m = (r / dx + 1e-12).floor() as usize;
        let kernel: Vec<f64> = (0..=2 * m)
            .map(|i| {
                let u = (i as f64 - m as f64) * dx;
                (r * r - u * u).max(0.0).sqrt() - r
            })
            .collect();
        let samples: Vec<f64> = (0..n + 2 * m)
            .map(|k| self.height(x_start + (k as f64 - m as f64) * dx))
            .collect();
        let mut e: Vec<f64> = samples
            .windows(2 * m + 1)
            .map(|w| {
                w.iter()
                    .zip(&kernel)
                    .map(|(z, c)| z + c)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        if r > 0.0 {
            // The grid misses corners between nodes; at a step the sampled edge would be up
            // to dx late. The disc can touch a corner from either side, so both limits count.
            for b in self.breakpoints() {
                let zb = self.height(b).max(self.height_left(b));
                let j_lo = ((b - r - x_start) / dx).ceil().max(0.0) as usize;
                let j_hi = ((b + r - x_start) / dx).floor();
                if j_hi < 0.0 {
                    continue;
                }
                let j_hi = (j_hi as usize).min(n - 1);
                for (j, ej) in e.iter_mut().enumerate().take(j_hi + 1).skip(j_lo) {
                    let u = b - (x_start + j as f64 * dx);
                    let c = (r * r - u * u).max(0.0).sqrt() - r;
                    *ej = ej.max(zb + c);
                }
            }
        }
        RoadProfile {
            shape: grid_shape(x_start, dx, e),
            length: x_end,
        }
    }

    #[cfg(test)]
    fn grid_values(&self) -> &[f64] {
        match &self.shape {
            Shape::Grid { z, .. } => z,
            _ => panic!("not a grid profile"),
        }
    }
}

/// One profile under several points that travel together at fixed ground offsets (the
/// road wheels of one track): z(X + offset_i) for every i at once.
///
/// X \[m\] is the position of the point with offset 0, forward; offsets \[m\] are added to
/// it (negative behind); heights \[m\] are up. Evaluating all points together lets a sine
/// road share one sin/cos pair per evaluation: sin(k(X + d)) = sin kX·cos kd + cos kX·sin kd
/// with cos kd, sin kd precomputed, instead of one sine per wheel (a quarter of a sine-road
/// run's time went to `sin`). Other profiles are looked up point by point.
#[derive(Debug, Clone)]
pub struct WheelTrack {
    profile: RoadProfile,
    offsets: Vec<f64>,
    /// Sine roads only: (cos k·d_i, sin k·d_i) per offset d_i; empty otherwise.
    rotations: Vec<(f64, f64)>,
}

impl WheelTrack {
    /// Track of `profile` under points at ground offsets `offsets` \[m\] from the reference.
    pub fn new(profile: RoadProfile, offsets: Vec<f64>) -> WheelTrack {
        let rotations = match profile.shape {
            Shape::Sine { wavenumber, .. } => offsets
                .iter()
                .map(|d| {
                    let (s, c) = (wavenumber * d).sin_cos();
                    (c, s)
                })
                .collect(),
            _ => Vec::new(),
        };
        WheelTrack {
            profile,
            offsets,
            rotations,
        }
    }

    /// The profile itself.
    pub fn profile(&self) -> &RoadProfile {
        &self.profile
    }

    /// Ground offsets of the points \[m\], forward positive.
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// The track with its reference point at ground coordinate `x` \[m\]: the shared part
    /// of the height evaluation, done once for all points.
    #[inline]
    pub fn at(&self, x: f64) -> TrackPosition<'_> {
        let phase = match self.profile.shape {
            Shape::Sine { wavenumber, .. } if !self.rotations.is_empty() => {
                let p = wavenumber * x;
                // Far beyond any road length the product overflows; fall back to the
                // per-point lookup, which handles it.
                p.is_finite().then(|| p.sin_cos())
            }
            _ => None,
        };
        TrackPosition {
            track: self,
            x,
            phase,
        }
    }
}

/// A [`WheelTrack`] placed at one ground coordinate; cheap to build and to query.
#[derive(Debug, Clone, Copy)]
pub struct TrackPosition<'a> {
    track: &'a WheelTrack,
    x: f64,
    /// (sin kX, cos kX) of a sine road at the reference point.
    phase: Option<(f64, f64)>,
}

impl<'a> TrackPosition<'a> {
    /// Height z(X + offset_i) [m, up] under point `i`; equals
    /// [`RoadProfile::height`] there (to rounding for a sine road).
    ///
    /// # Panics
    /// If `i` is not below the number of offsets.
    #[inline]
    pub fn height(&self, i: usize) -> f64 {
        let xi = self.x + self.track.offsets[i];
        match (self.phase, &self.track.profile.shape) {
            (Some((s, c)), Shape::Sine { amplitude, .. }) => {
                if xi >= 0.0 {
                    let (cd, sd) = self.track.rotations[i];
                    amplitude * (s * cd + c * sd)
                } else {
                    0.0
                }
            }
            _ => self.track.profile.height(xi),
        }
    }

    /// Height \[m, up\] and slope dz/dX [m/m] under point `i`; equal to
    /// [`RoadProfile::height_and_slope`] there (to rounding for a sine road).
    ///
    /// # Panics
    /// If `i` is not below the number of offsets.
    #[inline(always)]
    pub fn height_and_slope(&self, i: usize) -> (f64, f64) {
        let xi = self.x + self.track.offsets[i];
        match (self.phase, &self.track.profile.shape) {
            (
                Some((s, c)),
                Shape::Sine {
                    amplitude,
                    wavenumber,
                },
            ) => {
                if xi >= 0.0 {
                    let (cd, sd) = self.track.rotations[i];
                    (
                        amplitude * (s * cd + c * sd),
                        amplitude * wavenumber * (c * cd - s * sd),
                    )
                } else {
                    (0.0, 0.0)
                }
            }
            _ => self.track.profile.height_and_slope(xi),
        }
    }

    /// The profile under the points.
    #[inline]
    pub fn profile(&self) -> &'a RoadProfile {
        &self.track.profile
    }

    /// Ground coordinate of point `i` \[m\].
    #[inline]
    pub fn position(&self, i: usize) -> f64 {
        self.x + self.track.offsets[i]
    }
}

/// Upper bound of a road's height over a window around each ground coordinate, built by
/// [`RoadProfile::ceiling`].
#[derive(Debug, Clone)]
pub struct RoadCeiling {
    x0: f64,
    /// 1/dx [1/m]; 0 for a single global bound.
    inv_dx: f64,
    /// Bound per grid node (one value for a global bound) \[m\].
    max: Arc<[f64]>,
}

impl RoadCeiling {
    /// The bound \[m\] of the height over the window around ground coordinate `x` \[m\].
    #[inline]
    pub fn at(&self, x: f64) -> f64 {
        let last = self.max.len() - 1;
        let t = (x - self.x0) * self.inv_dx;
        // NaN and negative t clamp to the first node, beyond the grid to the last.
        let i = if t >= 0.0 {
            (t.min(last as f64) as u32 as usize).min(last)
        } else {
            0
        };
        self.max[i]
    }
}

/// Maximum of `z` over every window [i − reach, i + reach] (clamped to the ends), in O(n)
/// with a monotone queue of candidate indices.
fn sliding_max(z: &[f64], reach: usize) -> Vec<f64> {
    let n = z.len();
    let mut out = Vec::with_capacity(n);
    let mut queue: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut pushed = 0;
    for i in 0..n {
        let hi = (i + reach).min(n - 1);
        while pushed <= hi {
            while queue.back().is_some_and(|&b| z[b] <= z[pushed]) {
                queue.pop_back();
            }
            queue.push_back(pushed);
            pushed += 1;
        }
        while queue.front().is_some_and(|&f| f + reach < i) {
            queue.pop_front();
        }
        out.push(queue.front().map_or(f64::NEG_INFINITY, |&f| z[f]));
    }
    out
}

/// Grid profile holding its end values outside (continuous at both ends).
fn grid_shape(x0: f64, dx: f64, z: Vec<f64>) -> Shape {
    let before = z[0];
    let after = z[z.len() - 1];
    Shape::Grid {
        x0,
        dx,
        inv_dx: 1.0 / dx,
        z: z.into(),
        before,
        after,
    }
}

/// Number of nodes k·dx needed to cover [0, length] (at least 2), refused past the cap.
fn grid_points(length: f64, dx: f64) -> Result<usize> {
    let cells = (length / dx - 1e-9).ceil().max(1.0);
    if cells >= MAX_GRID_POINTS as f64 {
        return Err(Error::invalid(
            "road.length",
            length,
            format!("at most {MAX_GRID_POINTS} grid points of dx = {dx} m: shorten the run or coarsen dx"),
        ));
    }
    Ok(cells as usize + 1)
}

/// Exact discretisation of the Ornstein–Uhlenbeck process on X_k = k·dx, k = 0..n, from
/// z[0] = 0 (no Euler error whatever dx is).
fn ou_grid(rho: f64, sigma: f64, seed: u64, dx: f64, n: usize) -> Vec<f64> {
    let a = (-rho * dx).exp();
    // 1 − e^{−2ρdx} via expm1: a fine grid would otherwise lose digits to cancellation.
    let b = sigma * (-(-2.0 * rho * dx).exp_m1()).sqrt();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut z = Vec::with_capacity(n);
    let mut zk = 0.0;
    z.push(zk);
    for _ in 1..n {
        let xi: f64 = rng.sample(StandardNormal);
        zk = a * zk + b * xi;
        z.push(zk);
    }
    z
}

/// One harmonic of the ISO road: FFT bin k (frequency k/L), amplitude \[m\], phase \[rad\].
#[derive(Debug, Clone, Copy)]
struct Harmonic {
    bin: usize,
    amplitude: f64,
    phase: f64,
}

/// Harmonics of an ISO 8608 road of FFT period `period` \[m\] with bins below `nyquist_bin`.
///
/// Bin k stands for the band [(k − ½)/L, (k + ½)/L]; its variance a²/2 is the class PSD
/// integrated over that band clipped to [n_min, n_max]. This tends to the textbook
/// a = sqrt(2·G_d(n_k)·Δn) as Δn → 0, but makes the total variance exactly
/// G_d(n0)·n0²·(1/n_min − 1/n_max) for any period: with the minimum 100 m period the
/// point rule would overstate it by some 60 %, as G_d changes fourfold between the first
/// two bins. Phases are drawn in order of increasing k, uniform in [0, 2π).
fn iso8608_harmonics(class: IsoClass, seed: u64, period: f64, nyquist_bin: usize) -> Vec<Harmonic> {
    let c = class.reference_psd() * ISO_N0 * ISO_N0; // G_d(n) = c / n²
    let k_lo = (ISO_N_MIN * period + 0.5).floor().max(1.0) as usize;
    let k_hi = ((ISO_N_MAX * period + 0.5).floor() as usize).min(nyquist_bin.saturating_sub(1));
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut out = Vec::with_capacity(k_hi.saturating_sub(k_lo) + 1);
    for k in k_lo..=k_hi {
        let lo = ((k as f64 - 0.5) / period).max(ISO_N_MIN);
        let hi = ((k as f64 + 0.5) / period).min(ISO_N_MAX);
        let phase = rng.random::<f64>() * TAU;
        if hi > lo {
            let variance = c * (1.0 / lo - 1.0 / hi);
            out.push(Harmonic {
                bin: k,
                amplitude: (2.0 * variance).sqrt(),
                phase,
            });
        }
    }
    out
}

/// Period \[m\] and FFT size of the ISO road: N = 2^p nodes of exactly dx, period N·dx ≥
/// max(length + margin, 100 m).
fn iso8608_period(dx: f64, length: f64) -> Result<(f64, usize)> {
    let required = (length + ISO_PERIOD_MARGIN).max(ISO_MIN_PERIOD);
    let cells = (required / dx).ceil();
    if cells > MAX_GRID_POINTS as f64 {
        return Err(Error::invalid(
            "road.length",
            length,
            format!("at most {MAX_GRID_POINTS} grid points of dx = {dx} m: shorten the run or coarsen dx"),
        ));
    }
    let n = (cells as usize).next_power_of_two();
    Ok((n as f64 * dx, n))
}

/// ISO 8608 road on X_k = k·dx over [0, length], unfaded and the full period, for tests.
fn iso8608_unfaded(class: IsoClass, seed: u64, dx: f64, length: f64) -> Result<Vec<f64>> {
    let (period, n) = iso8608_period(dx, length)?;
    let mut spectrum = vec![Complex::new(0.0, 0.0); n / 2 + 1];
    for h in iso8608_harmonics(class, seed, period, n / 2) {
        // realfft's inverse is unnormalised: x_j = Σ_k X_k e^{+2πi kj/N} over the full
        // Hermitian spectrum, so bin k with X_k = (a/2)e^{iφ} yields a·cos(2πkj/N + φ).
        spectrum[h.bin] = Complex::from_polar(0.5 * h.amplitude, h.phase);
    }
    let mut z = vec![0.0; n];
    RealFftPlanner::<f64>::new()
        .plan_fft_inverse(n)
        .process(&mut spectrum, &mut z)
        .map_err(|e| Error::invalid("road.iso8608", e, "an inverse FFT that succeeds"))?;
    Ok(z)
}

/// ISO 8608 road on X_k = k·dx over [0, length], faded in over the first 5 m.
fn iso8608_grid(class: IsoClass, seed: u64, dx: f64, length: f64) -> Result<Vec<f64>> {
    let keep = grid_points(length, dx)?;
    let mut z = iso8608_unfaded(class, seed, dx, length)?;
    z.truncate(keep);
    for (k, zk) in z.iter_mut().enumerate() {
        let x = k as f64 * dx;
        if x >= ISO_FADE_LENGTH {
            break;
        }
        *zk *= 0.5 * (1.0 - (PI * x / ISO_FADE_LENGTH).cos());
    }
    Ok(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<RoadSpec> {
        s.parse()
    }

    fn invalid_key(err: &Error) -> &str {
        match err {
            Error::InvalidValue { key, .. } => key,
            other => panic!("expected InvalidValue, got {other:?}"),
        }
    }

    fn mean_var(z: &[f64]) -> (f64, f64) {
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let var = z.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        (mean, var)
    }

    // ---------------------------------------------------------------- parsing

    #[test]
    fn defaults_parse_to_documented_values() {
        assert_eq!(parse("flat").unwrap(), RoadSpec::Flat);
        assert_eq!(
            parse("sine").unwrap(),
            RoadSpec::Sine {
                amplitude: 0.1,
                wavelength: 6.0
            }
        );
        assert_eq!(
            parse("random").unwrap(),
            RoadSpec::Random {
                rho: 0.45,
                sigma: 0.01732,
                seed: 1,
                dx: 0.02
            }
        );
        assert_eq!(
            parse("iso8608").unwrap(),
            RoadSpec::Iso8608 {
                class: IsoClass::C,
                seed: 1,
                dx: 0.02
            }
        );
        assert_eq!(parse("step").unwrap(), RoadSpec::Step { height: 0.1, at: 1.0 });
        assert_eq!(
            parse("ramp").unwrap(),
            RoadSpec::Ramp {
                height: 0.1,
                length: 1.0,
                at: 1.0
            }
        );
        assert_eq!(
            parse("bump").unwrap(),
            RoadSpec::Bump {
                height: 0.1,
                length: 1.0,
                at: 1.0
            }
        );
    }

    #[test]
    fn display_is_canonical_and_round_trips() {
        let canonical = [
            "flat",
            "sine:amplitude=0.1,wavelength=6",
            "random:rho=0.45,sigma=0.01732,seed=1,dx=0.02",
            "iso8608:class=C,seed=1,dx=0.02",
            "step:height=0.1,at=1",
            "ramp:height=0.1,length=1,at=1",
            "bump:height=0.1,length=1,at=1",
        ];
        for text in canonical {
            let kind = text.split(':').next().unwrap();
            let spec = parse(kind).unwrap();
            assert_eq!(spec.to_string(), text, "defaults of {kind}");
            assert_eq!(parse(&spec.to_string()).unwrap(), spec);
            assert_eq!(spec.kind(), kind);
        }
        let explicit = [
            "sine:wavelength=12.5,amplitude=-0.025",
            "random:dx=0.005,seed=18446744073709551615,sigma=0,rho=1e-3",
            "iso8608:class=h,seed=0,dx=0.05",
            "step:height=-0.3,at=0",
            "ramp:at=2.5,height=0.2,length=0.3",
            "bump:length=0.7,at=10,height=1.5e-2",
            "file:C:\\roads\\a,b.csv",
            "file:/data/x:y.csv",
        ];
        for text in explicit {
            let spec = parse(text).unwrap();
            let again = parse(&spec.to_string()).unwrap();
            assert_eq!(again, spec, "{text} -> {spec}");
        }
        assert_eq!(
            parse("sine:wavelength=12.5,amplitude=-0.025")
                .unwrap()
                .to_string(),
            "sine:amplitude=-0.025,wavelength=12.5"
        );
        assert_eq!(
            parse("file:/data/x:y.csv").unwrap(),
            RoadSpec::File {
                path: "/data/x:y.csv".into()
            }
        );
        assert_eq!(
            parse("iso8608:class=h").unwrap().to_string(),
            "iso8608:class=H,seed=1,dx=0.02"
        );
    }

    #[test]
    fn whitespace_and_case_are_tolerated() {
        assert_eq!(
            parse("  Sine : amplitude = 0.2 ,  wavelength=3  ").unwrap(),
            RoadSpec::Sine {
                amplitude: 0.2,
                wavelength: 3.0
            }
        );
        assert_eq!(parse("flat:").unwrap(), RoadSpec::Flat);
        assert_eq!(
            parse(" file:  road one.csv ").unwrap(),
            RoadSpec::File {
                path: "road one.csv".into()
            }
        );
    }

    #[test]
    fn unknown_kind_lists_the_kinds() {
        let err = parse("bumpy:height=1").unwrap_err();
        assert_eq!(err, Error::invalid("road", "bumpy", KINDS_ALLOWED));
        assert!(err.to_string().contains("file:PATH.csv"));
        assert_eq!(invalid_key(&parse("").unwrap_err()), "road");
    }

    #[test]
    fn unknown_key_suggests_the_nearest() {
        let err = parse("sine:amplitud=0.1").unwrap_err();
        assert_eq!(
            err,
            Error::UnknownKey {
                key: "road.sine.amplitud".into(),
                suggestion: Some("amplitude".into())
            }
        );
        assert!(err.to_string().contains("did you mean `amplitude`"));
        match parse("random:sgima=0.1").unwrap_err() {
            Error::UnknownKey { suggestion, .. } => {
                assert_eq!(suggestion.as_deref(), Some("sigma"))
            }
            other => panic!("{other:?}"),
        }
        match parse("flat:height=1").unwrap_err() {
            Error::UnknownKey { key, suggestion } => {
                assert_eq!(key, "road.flat.height");
                assert_eq!(suggestion, None);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let cases = [
            ("sine:amplitude=abc", "road.sine.amplitude"),
            ("sine:wavelength=-6", "road.sine.wavelength"),
            ("sine:wavelength=0", "road.sine.wavelength"),
            ("sine:amplitude=NaN", "road.sine.amplitude"),
            ("sine:amplitude=inf", "road.sine.amplitude"),
            ("step:height=", "road.step.height"),
            ("step:at=-1", "road.step.at"),
            ("ramp:length=0", "road.ramp.length"),
            ("bump:length=-1", "road.bump.length"),
            ("random:rho=0", "road.random.rho"),
            ("random:sigma=-0.01", "road.random.sigma"),
            ("random:dx=1.5", "road.random.dx"),
            ("random:seed=-1", "road.random.seed"),
            ("random:seed=1.5", "road.random.seed"),
            ("iso8608:class=Z", "road.iso8608.class"),
            ("iso8608:class=CD", "road.iso8608.class"),
            ("iso8608:dx=0.1", "road.iso8608.dx"),
            ("sine:amplitude=0.1,amplitude=0.2", "road.sine.amplitude"),
            ("file:", "road.file"),
            ("file", "road.file"),
        ];
        for (text, key) in cases {
            let err = parse(text).unwrap_err();
            assert_eq!(invalid_key(&err), key, "{text}: {err}");
            assert!(!err.to_string().contains('\n'), "one line: {err}");
        }
        assert_eq!(
            parse("sine:wavelength=-6").unwrap_err(),
            Error::invalid(
                "road.sine.wavelength",
                "-6",
                "a finite number >= 0.1 (m): shorter waves are finer than a road wheel's contact resolves"
            )
        );
        // Waves the contact cannot resolve, and that took minutes to integrate.
        assert_eq!(
            invalid_key(&parse("sine:wavelength=1e-300").unwrap_err()),
            "road.sine.wavelength"
        );
        assert!(parse("sine:wavelength=0.1").is_ok());
        assert!(parse("random:sigma=0").is_ok(), "sigma = 0 is a flat random road");
    }

    #[test]
    fn missing_equals_is_a_parse_error() {
        for text in [
            "sine:amplitude",
            "sine:amplitude=0.1,wavelength",
            "step:=0.1",
            "sine:amplitude=0.1,",
        ] {
            let err = parse(text).unwrap_err();
            assert!(matches!(err, Error::Parse { .. }), "{text}: {err:?}");
        }
    }

    #[test]
    fn seeds_only_change_stochastic_specs() {
        let r = parse("random").unwrap();
        assert!(r.is_stochastic());
        assert_eq!(
            r.with_seed(7).to_string(),
            "random:rho=0.45,sigma=0.01732,seed=7,dx=0.02"
        );
        let i = parse("iso8608:class=D").unwrap();
        assert!(i.is_stochastic());
        assert_eq!(i.with_seed(3).to_string(), "iso8608:class=D,seed=3,dx=0.02");
        for text in ["flat", "sine", "step", "ramp", "bump", "file:a.csv"] {
            let s = parse(text).unwrap();
            assert!(!s.is_stochastic());
            assert_eq!(s.with_seed(99), s);
        }
    }

    #[test]
    fn iso_class_table() {
        let letters = "ABCDEFGH";
        let classes = [
            IsoClass::A,
            IsoClass::B,
            IsoClass::C,
            IsoClass::D,
            IsoClass::E,
            IsoClass::F,
            IsoClass::G,
            IsoClass::H,
        ];
        for (i, (c, l)) in classes.iter().zip(letters.chars()).enumerate() {
            assert_eq!(c.letter(), l);
            assert_eq!(IsoClass::from_letter(l.to_ascii_lowercase()), Some(*c));
            let expected = 16e-6 * 4f64.powi(i as i32);
            assert!((c.reference_psd() / expected - 1.0).abs() < 1e-12);
        }
    }

    // ---------------------------------------------------------------- from_spec

    #[test]
    fn from_spec_rechecks_specs_built_in_code() {
        let bad = RoadSpec::Sine {
            amplitude: 0.1,
            wavelength: -1.0,
        };
        assert_eq!(
            invalid_key(&RoadProfile::from_spec(&bad, 10.0).unwrap_err()),
            "road.sine.wavelength"
        );
        let bad = RoadSpec::Random {
            rho: f64::NAN,
            sigma: 0.01,
            seed: 1,
            dx: 0.02,
        };
        assert_eq!(
            invalid_key(&RoadProfile::from_spec(&bad, 10.0).unwrap_err()),
            "road.random.rho"
        );
        for length in [f64::NAN, -1.0, f64::INFINITY] {
            let err = RoadProfile::from_spec(&RoadSpec::Flat, length).unwrap_err();
            assert_eq!(invalid_key(&err), "road.length");
        }
        let huge = RoadProfile::from_spec(&parse("random:dx=0.001").unwrap(), 1e9).unwrap_err();
        assert_eq!(invalid_key(&huge), "road.length");
    }

    #[test]
    fn file_spec_must_be_loaded_by_the_front_end() {
        let err = RoadProfile::from_spec(&parse("file:road.csv").unwrap(), 100.0).unwrap_err();
        assert_eq!(invalid_key(&err), "road");
        assert!(err.to_string().contains("from_points"), "{err}");
    }

    // ---------------------------------------------------------------- analytic roads

    fn profile(text: &str) -> RoadProfile {
        RoadProfile::from_spec(&parse(text).unwrap(), 100.0).unwrap()
    }

    #[test]
    fn flat_and_sine_values() {
        let flat = profile("flat");
        for x in [-5.0, 0.0, 3.3, 1e9] {
            assert_eq!(flat.height(x), 0.0);
        }
        assert!(flat.breakpoints().is_empty());
        let s = profile("sine:amplitude=0.1,wavelength=6");
        assert_eq!(s.height(-0.001), 0.0);
        assert_eq!(s.height(-3.0), 0.0, "flat before 0, not the sine continued");
        assert_eq!(s.height(0.0), 0.0);
        assert!((s.height(1.5) - 0.1).abs() < 1e-15);
        assert!((s.height(4.5) + 0.1).abs() < 1e-15);
        assert!(s.height(3.0).abs() < 1e-15);
        let x = 0.7_f64;
        assert!((s.height(x) - 0.1 * (TAU * x / 6.0).sin()).abs() < 1e-16);
        assert!((s.height(6.0 + x) - s.height(x)).abs() < 1e-15, "periodic");
        assert_eq!(s.breakpoints(), vec![0.0]);
    }

    #[test]
    fn wheel_track_matches_the_profile_under_every_wheel() {
        // BMP-1-like offsets behind the front wheel, and one ahead of it.
        let offsets = vec![0.0, -0.61, -1.35, -2.09, -2.83, -3.57, 0.4];
        for text in [
            "sine:amplitude=0.02,wavelength=6",
            "sine:amplitude=-0.1,wavelength=0.37",
            "flat",
            "bump:height=0.1,length=1,at=1",
            "random",
            "iso8608:class=C",
        ] {
            let p = profile(text);
            let track = WheelTrack::new(p.clone(), offsets.clone());
            for j in 0..4000 {
                // From behind the start of the road to well past it, with -0 and 0 hit.
                let x = -8.0 + j as f64 * 0.0271;
                let at = track.at(x);
                for (i, d) in offsets.iter().enumerate() {
                    let (got, want) = (at.height(i), p.height(x + d));
                    // Both forms carry the rounding of a phase of size k·|X|.
                    let tol = 1e-15 * (1.0 + 20.0 * (x + d).abs());
                    assert!(
                        (got - want).abs() <= tol,
                        "{text}: wheel {i} at X = {x}: {got} vs {want}"
                    );
                    if x + d < 0.0 {
                        assert_eq!(got, 0.0, "{text}: flat before the start");
                    }
                }
            }
            // Non-finite and huge positions fall back to the profile's own handling.
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX] {
                assert_eq!(
                    track.at(x).height(1).to_bits(),
                    p.height(x + offsets[1]).to_bits()
                );
            }
        }
    }

    #[test]
    fn step_ramp_bump_values() {
        let st = profile("step:height=0.1,at=1");
        assert_eq!(st.height(0.999_999), 0.0);
        assert_eq!(st.height(1.0), 0.1);
        assert_eq!(st.height(50.0), 0.1);
        assert_eq!(st.breakpoints(), vec![1.0]);
        let dip = profile("step:height=-0.05,at=2");
        assert_eq!(dip.height(1.0), 0.0);
        assert_eq!(dip.height(2.5), -0.05);

        let r = profile("ramp:height=0.1,length=2,at=1");
        assert_eq!(r.height(0.5), 0.0);
        assert_eq!(r.height(1.0), 0.0);
        assert!((r.height(1.5) - 0.025).abs() < 1e-16);
        assert!((r.height(2.0) - 0.05).abs() < 1e-16);
        assert_eq!(r.height(3.0), 0.1);
        assert_eq!(r.height(10.0), 0.1);
        assert_eq!(r.breakpoints(), vec![1.0, 3.0]);

        let b = profile("bump:height=0.1,length=1,at=1");
        assert_eq!(b.height(0.9), 0.0);
        assert_eq!(b.height(1.0), 0.0);
        assert!((b.height(1.5) - 0.1).abs() < 1e-16);
        assert!((b.height(1.25) - 0.1 * (PI / 4.0).sin()).abs() < 1e-16);
        assert_eq!(b.height(2.0), 0.0, "exactly 0 at the end, not sin(pi)");
        assert_eq!(b.height(2.1), 0.0);
        assert_eq!(b.breakpoints(), vec![1.0, 2.0]);
    }

    #[test]
    fn height_never_panics_on_extreme_input() {
        let profiles = [
            profile("flat"),
            profile("sine"),
            profile("step"),
            profile("ramp"),
            profile("bump"),
            profile("random"),
            profile("iso8608"),
            RoadProfile::from_points(&[0.0, 1.0, 3.0], &[0.1, 0.2, 0.4]).unwrap(),
            RoadProfile::from_points(&[0.0, 1.0, 2.0], &[0.1, 0.2, 0.4]).unwrap(),
        ];
        for p in &profiles {
            for x in [1e9, -1e9, f64::MAX, f64::MIN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(p.height(x).is_finite(), "{x} on {p:?}");
            }
            // NaN gives the value before the start (documented), never a panic.
            assert_eq!(p.height(f64::NAN), p.height(-1e9));
            assert_eq!(p.height(f64::NEG_INFINITY), p.height(-1e9));
        }
        let random = &profiles[5];
        assert_eq!(random.height(1e9), random.height(100.0), "holds its last value");
        assert_eq!(profiles[7].height(f64::NAN), 0.1);
    }

    // ---------------------------------------------------------------- file points

    #[test]
    fn from_points_interpolates_and_holds_ends() {
        // Non-uniform: general piecewise-linear variant.
        let x = [1.0, 2.0, 4.0, 4.5];
        let z = [0.1, 0.3, -0.1, 0.0];
        let p = RoadProfile::from_points(&x, &z).unwrap();
        assert!(matches!(p.shape, Shape::Points { .. }));
        assert_eq!(p.height(-10.0), 0.1);
        assert_eq!(p.height(1.0), 0.1);
        assert!((p.height(1.5) - 0.2).abs() < 1e-15);
        assert_eq!(p.height(2.0), 0.3);
        assert!((p.height(3.0) - 0.1).abs() < 1e-15);
        assert!((p.height(4.25) + 0.05).abs() < 1e-15);
        assert_eq!(p.height(4.5), 0.0);
        assert_eq!(p.height(100.0), 0.0);
        assert!(p.breakpoints().is_empty());

        // Uniform (decimal steps that are not exact in binary): grid variant, same values.
        let x: Vec<f64> = (0..11).map(|i| 10.0 + 0.1 * i as f64).collect();
        let z: Vec<f64> = x.iter().map(|v| 2.0 * v - 20.0).collect();
        let g = RoadProfile::from_points(&x, &z).unwrap();
        assert!(matches!(g.shape, Shape::Grid { .. }));
        assert_eq!(g.height(9.0), 0.0);
        assert!((g.height(10.05) - 0.1).abs() < 1e-12);
        assert!((g.height(10.73) - 1.46).abs() < 1e-12);
        assert!((g.height(11.0) - 2.0).abs() < 1e-12);
        assert!((g.height(12.0) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn from_points_rejects_bad_input() {
        let key = |x: &[f64], z: &[f64]| invalid_key(&RoadProfile::from_points(x, z).unwrap_err()).to_owned();
        assert_eq!(key(&[1.0], &[0.0]), "road.file.x");
        assert_eq!(key(&[], &[]), "road.file.x");
        assert_eq!(key(&[0.0, 1.0], &[0.0]), "road.file.z");
        assert_eq!(key(&[0.0, 1.0, 1.0], &[0.0; 3]), "road.file.x");
        assert_eq!(key(&[0.0, 2.0, 1.0], &[0.0; 3]), "road.file.x");
        assert_eq!(key(&[0.0, f64::NAN, 1.0], &[0.0; 3]), "road.file.x");
        assert_eq!(key(&[0.0, 1.0, f64::INFINITY], &[0.0; 3]), "road.file.x");
        assert_eq!(key(&[0.0, 1.0], &[0.0, f64::NAN]), "road.file.z");
    }

    // ---------------------------------------------------------------- random (OU) road

    #[test]
    fn random_road_has_ou_variance_and_autocorrelation() {
        let (rho, sigma, dx) = (0.45, 0.01732, 0.02);
        let n = 2_000_000; // 40 km: the relative error of the variance is about 1 %
        let length = (n - 1) as f64 * dx;
        let spec = RoadSpec::Random {
            rho,
            sigma,
            seed: 1,
            dx,
        };
        let p = RoadProfile::from_spec(&spec, length).unwrap();
        let z = p.grid_values();
        assert_eq!(z.len(), n);
        assert_eq!(z[0], 0.0);
        let skip = (50.0 / dx) as usize; // start-up deficit σ²e^{−2ρX} is e^{−45} here
        let z = &z[skip..];
        let (mean, var) = mean_var(z);
        let s2 = sigma * sigma;
        let ratio = var / s2;
        eprintln!("OU variance / sigma^2 = {ratio:.4}, mean = {mean:.2e} m");
        assert!((ratio - 1.0).abs() < 0.03, "variance ratio {ratio}");
        for lag in [0.5, 1.0, 2.0, 4.0] {
            let k = (lag / dx).round() as usize;
            let m = z.len() - k;
            let cov = (0..m).map(|i| (z[i] - mean) * (z[i + k] - mean)).sum::<f64>() / m as f64;
            let expected = s2 * (-rho * lag).exp();
            eprintln!(
                "OU autocovariance at {lag} m: {:.4} sigma^2 (expected {:.4})",
                cov / s2,
                expected / s2
            );
            assert!(
                (cov - expected).abs() < 0.03 * s2,
                "lag {lag}: {cov} vs {expected}"
            );
        }
    }

    #[test]
    fn random_road_follows_the_exact_update_and_seed() {
        let spec = parse("random:rho=0.45,sigma=0.01732,seed=5,dx=0.02").unwrap();
        let p = RoadProfile::from_spec(&spec, 10.0).unwrap();
        let z = p.grid_values();
        assert_eq!(z.len(), 501);
        let a = (-0.45f64 * 0.02).exp();
        let b = 0.01732 * (1.0 - (-2.0 * 0.45f64 * 0.02).exp()).sqrt();
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let mut zk = 0.0;
        for (k, &zg) in z.iter().enumerate().skip(1) {
            let xi: f64 = rng.sample(StandardNormal);
            zk = a * zk + b * xi;
            assert!((zg - zk).abs() < 1e-15, "node {k}");
        }
        assert_eq!(p.height(-0.5), 0.0);
        assert!(
            (p.height(0.03) - 0.5 * (z[1] + z[2])).abs() < 1e-15,
            "linear in between"
        );

        let again = RoadProfile::from_spec(&spec, 10.0).unwrap();
        let bits = |p: &RoadProfile| p.grid_values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&p), bits(&again));
        let other = RoadProfile::from_spec(&spec.with_seed(6), 10.0).unwrap();
        assert_ne!(bits(&p), bits(&other));
    }

    // ---------------------------------------------------------------- ISO 8608 road

    fn iso_variance(class: IsoClass) -> f64 {
        class.reference_psd() * ISO_N0 * ISO_N0 * (1.0 / ISO_N_MIN - 1.0 / ISO_N_MAX)
    }

    #[test]
    fn iso_class_c_closed_form_variance() {
        let v = iso_variance(IsoClass::C);
        assert!((v - 2.5574e-4).abs() < 1e-8, "{v}");
        assert!((v.sqrt() - 0.016).abs() < 2e-4);
    }

    #[test]
    fn iso_fft_matches_the_harmonic_sum() {
        // The FFT must reproduce z = Σ a cos(2π n X + φ) itself, not just its variance.
        let (class, seed, dx, length) = (IsoClass::C, 3, 0.02, 40.0);
        let z = iso8608_unfaded(class, seed, dx, length).unwrap();
        let (period, n) = iso8608_period(dx, length).unwrap();
        assert_eq!(n, 8192);
        assert!(period >= ISO_MIN_PERIOD && period / n as f64 <= dx);
        let harmonics = iso8608_harmonics(class, seed, period, n / 2);
        for j in [0, 1, 17, 333, 4096, 8191] {
            let x = j as f64 * dx;
            let direct: f64 = harmonics
                .iter()
                .map(|h| h.amplitude * (TAU * h.bin as f64 / period * x + h.phase).cos())
                .sum();
            assert!((z[j] - direct).abs() < 1e-12, "node {j}: {} vs {direct}", z[j]);
        }
        // Over one full period the mean square is exactly Σ a²/2 (Parseval), and that is
        // exactly the PSD integrated over [n_min, n_max].
        let ms = z.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let sum_a2: f64 = harmonics.iter().map(|h| 0.5 * h.amplitude * h.amplitude).sum();
        assert!((ms / sum_a2 - 1.0).abs() < 1e-12, "{}", ms / sum_a2);
        assert!(
            (ms / iso_variance(class) - 1.0).abs() < 1e-9,
            "{}",
            ms / iso_variance(class)
        );
    }

    #[test]
    fn iso_class_c_variance_matches_closed_form() {
        // A 1300 m run gets a 1310.72 m period (2^16 nodes of 2 cm), so the record holds
        // nearly every harmonic over whole cycles and its variance is close to the
        // ensemble value; shorter windows of the 100 m waves scatter by several %.
        let dx = 0.02;
        let mut ratios = Vec::new();
        for seed in 1..=4 {
            let spec = RoadSpec::Iso8608 {
                class: IsoClass::C,
                seed,
                dx,
            };
            let p = RoadProfile::from_spec(&spec, 1300.0).unwrap();
            let z = &p.grid_values()[(ISO_FADE_LENGTH / dx) as usize..];
            ratios.push(mean_var(z).1 / iso_variance(IsoClass::C));
        }
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
        eprintln!("ISO C variance / closed form per seed {ratios:.4?}, mean {mean_ratio:.4}");
        assert!((mean_ratio - 1.0).abs() < 0.03, "{mean_ratio}");
        for r in ratios {
            assert!((r - 1.0).abs() < 0.06, "{r}");
        }
    }

    #[test]
    fn iso_psd_follows_the_class_curve() {
        let dx = 0.02;
        let seeds = 1..=4u64;
        let bands: Vec<(f64, f64)> = (0..5)
            .map(|i| (0.0625 * 2f64.powi(i), 0.125 * 2f64.powi(i)))
            .collect();
        let mut measured = vec![0.0; bands.len()];
        let mut planner = RealFftPlanner::<f64>::new();
        for seed in seeds.clone() {
            let spec = RoadSpec::Iso8608 {
                class: IsoClass::C,
                seed,
                dx,
            };
            let p = RoadProfile::from_spec(&spec, 1300.0).unwrap();
            let z = &p.grid_values()[(ISO_FADE_LENGTH / dx) as usize..];
            let m = z.len();
            // Hann window: through a rectangular window's slow sidelobes the steep n^-2
            // spectrum would leak low-frequency power into the higher bands.
            let w: Vec<f64> = (0..m)
                .map(|j| 0.5 - 0.5 * (TAU * j as f64 / m as f64).cos())
                .collect();
            let w2: f64 = w.iter().map(|v| v * v).sum();
            let mut input: Vec<f64> = z.iter().zip(&w).map(|(a, b)| a * b).collect();
            let mut spectrum = vec![Complex::new(0.0, 0.0); m / 2 + 1];
            planner
                .plan_fft_forward(m)
                .process(&mut input, &mut spectrum)
                .unwrap();
            let dn = 1.0 / (m as f64 * dx);
            for (b, &(lo, hi)) in bands.iter().enumerate() {
                // One-sided periodogram G(n_k) = 2|X_k|²·dx/Σw², integrated over the band.
                measured[b] += spectrum
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| (lo..hi).contains(&(*k as f64 * dn)))
                    .map(|(_, x)| 2.0 * x.norm_sqr() * dx / w2 * dn)
                    .sum::<f64>();
            }
        }
        let c = IsoClass::C.reference_psd() * ISO_N0 * ISO_N0;
        for (b, &(lo, hi)) in bands.iter().enumerate() {
            let ratio = measured[b] / seeds.clone().count() as f64 / (c * (1.0 / lo - 1.0 / hi));
            eprintln!("ISO C band {lo:.4}-{hi:.4} cycle/m: measured/class PSD = {ratio:.4}");
            assert!((ratio - 1.0).abs() < 0.10, "band {lo}-{hi}: {ratio}");
        }
    }

    #[test]
    fn iso_class_d_is_four_times_class_c() {
        let c = RoadProfile::from_spec(&parse("iso8608:class=C,seed=9").unwrap(), 300.0).unwrap();
        let d = RoadProfile::from_spec(&parse("iso8608:class=D,seed=9").unwrap(), 300.0).unwrap();
        let vc = mean_var(c.grid_values()).1;
        let vd = mean_var(d.grid_values()).1;
        assert!((vd / vc - 4.0).abs() < 1e-9, "{}", vd / vc);
    }

    #[test]
    fn iso_road_fades_in_from_zero() {
        for text in ["iso8608:class=C,seed=1", "iso8608:class=H,seed=4,dx=0.005"] {
            let spec = parse(text).unwrap();
            let p = RoadProfile::from_spec(&spec, 200.0).unwrap();
            assert_eq!(p.height(0.0), 0.0);
            assert_eq!(p.height(-2.0), 0.0);
            let RoadSpec::Iso8608 { class, .. } = spec else {
                unreachable!()
            };
            let sigma = iso_variance(class).sqrt();
            for i in 0..500 {
                let x = i as f64 * 0.01;
                let w = 0.5 * (1.0 - (PI * x / ISO_FADE_LENGTH).cos());
                // The unfaded road essentially never exceeds 6 sigma over 5 m.
                assert!(p.height(x).abs() <= w * 6.0 * sigma + 1e-15, "{text} at {x}");
            }
            assert!(p.breakpoints().is_empty());
        }
        // The fade touches the first 5 m only; beyond, the grid is the inverse FFT as is.
        let raw = iso8608_unfaded(IsoClass::C, 1, 0.02, 100.0).unwrap();
        let p = RoadProfile::from_spec(&parse("iso8608").unwrap(), 100.0).unwrap();
        let z = p.grid_values();
        assert_eq!(z.len(), 5001);
        assert_eq!(&z[250..], &raw[250..5001]);
    }

    // ---------------------------------------------------------------- envelope

    const R: f64 = 0.37;

    /// Exact envelope of a step of height h at `at` for |h| < R.
    fn step_envelope(h: f64, at: f64, x: f64) -> f64 {
        let d = x - at;
        if h >= 0.0 {
            if d >= 0.0 {
                h
            } else if d > -R {
                (h - R + (R * R - d * d).sqrt()).max(0.0)
            } else {
                0.0
            }
        } else if d < 0.0 {
            0.0
        } else if d < R {
            h.max((R * R - d * d).sqrt() - R)
        } else {
            h
        }
    }

    #[test]
    fn envelope_of_flat_road_is_zero() {
        let e = profile("flat").envelope(R, -1.0, 10.0, 0.01);
        let z = e.grid_values();
        assert_eq!(z.len(), 1101);
        assert!(z.iter().all(|&v| v == 0.0));
        assert_eq!(e.height(-5.0), 0.0);
    }

    #[test]
    fn envelope_climbs_a_step_early_by_the_chord() {
        let (h, dx) = (0.05, 0.005);
        for at in [1.0, 1.0023] {
            let p = RoadProfile::from_spec(&RoadSpec::Step { height: h, at }, 10.0).unwrap();
            let e = p.envelope(R, 0.0, 2.0, dx);
            let z = e.grid_values();
            let first = z.iter().position(|&v| v > 0.0).unwrap();
            let leave = first as f64 * dx;
            let chord = (2.0 * R * h - h * h).sqrt();
            assert!(
                (leave - (at - chord)).abs() <= 2.0 * dx,
                "at {at}: leaves 0 at {leave}"
            );
            for (j, &v) in z.iter().enumerate() {
                let x = j as f64 * dx;
                assert!((v - step_envelope(h, at, x)).abs() < 1e-12, "at {at}, x {x}: {v}");
                if x >= at {
                    assert_eq!(v, h);
                }
            }
        }
    }

    #[test]
    fn envelope_bridges_a_step_down() {
        let (h, at, dx) = (-0.05, 1.0031, 0.005);
        let p = RoadProfile::from_spec(&RoadSpec::Step { height: h, at }, 10.0).unwrap();
        let e = p.envelope(R, 0.0, 2.0, dx);
        for (j, &v) in e.grid_values().iter().enumerate() {
            let x = j as f64 * dx;
            assert!((v - step_envelope(h, at, x)).abs() < 1e-12, "x {x}: {v}");
        }
    }

    #[test]
    fn envelope_of_a_long_sine_is_the_rolling_offset() {
        // Curvature radius 203 m ≫ R: one contact point p, where the centre sits R along
        // the normal: X = p − R·s/√(1+s²), e = z(p) + R/√(1+s²) − R, s = z'(p).
        let (a, lambda, dx) = (0.05, 20.0, 0.005);
        let p = profile("sine:amplitude=0.05,wavelength=20");
        let e = p.envelope(R, 0.0, 45.0, dx);
        let k = TAU / lambda;
        let bound = dx * dx / (8.0 * R) * 1.5 + 1e-12;
        let mut worst = 0.0f64;
        for i in 400..9000 {
            let x = i as f64 * dx;
            let mut q = x;
            for _ in 0..50 {
                let s = a * k * (k * q).cos();
                q = x + R * s / (1.0 + s * s).sqrt();
            }
            let s = a * k * (k * q).cos();
            let exact = a * (k * q).sin() + R / (1.0 + s * s).sqrt() - R;
            let got = e.height(x);
            assert!(
                got <= exact + 1e-12 && got >= exact - bound,
                "x {x}: {got} vs {exact}"
            );
            // And the envelope is close to the profile itself.
            assert!((got - p.height(x)).abs() <= R * (a * k).powi(2) / 2.0 + bound);
            worst = worst.max((got - exact).abs());
        }
        eprintln!("long sine: worst |e - exact| = {worst:.2e} m (bound {bound:.2e})");
    }

    #[test]
    fn envelope_rides_the_top_of_a_gentle_bump() {
        // Top curvature h(π/L)² = 0.99 1/m < 1/R: the disc touches only the crest.
        let p = profile("bump:height=0.1,length=1,at=1");
        let e = p.envelope(R, 0.0, 3.0, 0.005);
        assert!((e.height(1.5) - 0.1).abs() < 1e-15);
        assert!((e.height(1.5) - p.height(1.5)).abs() < 1e-15);
    }

    #[test]
    fn envelope_bounds_a_rough_road() {
        let dx = 0.01;
        for text in ["random:seed=3,dx=0.01", "iso8608:class=E,seed=3,dx=0.01"] {
            let p = RoadProfile::from_spec(&parse(text).unwrap(), 60.0).unwrap();
            let e = p.envelope(R, -1.0, 55.0, dx);
            let ez = e.grid_values();
            for (j, &v) in ez.iter().enumerate() {
                let x = -1.0 + j as f64 * dx;
                // Lower bound: the u = 0 candidate; upper bound: the highest road under the disc.
                assert!(v >= p.height(x), "{text} x {x}");
                let m = (R / dx + 1e-12).floor() as i64;
                let top = (-m..=m)
                    .map(|i| p.height(x + i as f64 * dx))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(v <= top + 1e-15, "{text} x {x}");
            }
            for j in 0..5000 {
                let x = -1.0 + (j as f64 + 0.5) * dx;
                // Both are linear between the same nodes, so the bound holds there too.
                assert!(e.height(x) >= p.height(x) - 1e-12, "{text} mid {x}");
            }
            assert!(e.breakpoints().is_empty());
        }
    }

    #[test]
    fn envelope_with_zero_radius_is_the_profile() {
        let p = profile("ramp:height=0.1,length=1,at=1");
        let e = p.envelope(0.0, 0.0, 3.0, 0.01);
        for j in 0..=300 {
            let x = j as f64 * 0.01;
            assert!((e.height(x) - p.height(x)).abs() < 1e-15);
        }
        assert_eq!(e.height(10.0), 0.1);
    }
}
