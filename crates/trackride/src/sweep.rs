//! Parameter sweeps and the ride-limited speed.
//!
//! A sweep is the cartesian product of speeds, roads and vehicle-key variants
//! ([`cases`]); each [`SweepCase`] carries a stable, human-readable [`SweepCase::id`]
//! so that a front end can record finished cases and resume an interrupted sweep.
//! The ride-limited speed ([`speed_at_limit`]) is the speed at which a ride measure
//! (usually the NRMM absorbed power at the seat, limit 6 W) reaches its limit.
//!
//! Physics and numerics only: this module runs nothing in parallel and touches no
//! files; the front end decides how to run the cases.
//!
//! ```
//! use trackride::{cases, speed_at_limit, LimitKind};
//! use trackride::RoadSpec;
//! let roads: Vec<RoadSpec> = vec!["flat".parse().unwrap()];
//! let sets = vec![("shock_absorber.ratio".to_string(), vec!["0.8".into(), "1.0".into()])];
//! let all = cases(&[10.0 / 3.6, 20.0 / 3.6], &roads, &sets);
//! assert_eq!(all.len(), 4);
//! assert_eq!(all[0].id, "v=10km/h|road=flat|shock_absorber.ratio=0.8");
//!
//! // Absorbed power growing as 0.01·v² \[W\] reaches 6 W at v = sqrt(600) m/s.
//! let limit = speed_at_limit(|v| Ok(0.01 * v * v), 6.0, 0.5, 30.0, 3).unwrap();
//! assert_eq!(limit.kind, LimitKind::Power);
//! assert!((limit.speed - 600f64.sqrt()).abs() <= 1e-9);
//! assert!((limit.exponent.unwrap() - 2.0).abs() < 1e-9); // P ∝ v²
//! ```

use serde::Serialize;

use crate::error::{Error, Result};
use crate::road::{RoadProfile, RoadSpec};
use crate::simulation::{check_coverage, RunConfig, RunSummary, Simulation, ValidityWarning, WheelStats};
use crate::vehicle::Vehicle;

/// Growth factor of the speed between bracketing evaluations of [`speed_at_limit`].
pub const BRACKET_FACTOR: f64 = 1.25;

/// One run of a sweep: a speed, a road and the vehicle overrides of one variant.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCase {
    /// Stable key built from the inputs, e.g.
    /// `v=20km/h|road=sine:amplitude=0.1,wavelength=6|shock_absorber.ratio=0.8`
    /// (speed in km/h rounded to 1e-6, the road's canonical spec, then each swept
    /// `key=value` in the order the keys were given).
    pub id: String,
    /// Forward speed [m/s].
    pub speed: f64,
    /// Road of this case.
    pub road: RoadSpec,
    /// Vehicle overrides `section.key=value` of this case, one per swept key, in the
    /// order the keys were given (applied on top of any fixed overrides).
    pub overrides: Vec<String>,
}

/// Speed [m/s] as km/h text for ids and tables: rounded to 1e-6 km/h, shortest form
/// (`20`, `12.5`), so that `20km/h` and `5.555…m/s` give the same key.
pub fn speed_key_kmh(speed: f64) -> String {
    let kmh = (speed * 3.6 * 1e6).round() / 1e6;
    // -0.0 and 0.0 print differently; speeds are > 0 anyway.
    format!("{}", kmh + 0.0)
}

/// Every combination of `speeds` [m/s], `roads` and the values of each swept key in
/// `sets` (`(key, values)`): the cartesian product, roads outermost, then the keys in
/// the order given (the first key varies slowest), speeds innermost, each in the order
/// given. So the cases of one variant (road × key values) are adjacent and in speed
/// order. A key with no values contributes nothing (it is skipped, not an empty product).
///
/// Ids are unique as long as the inputs hold no duplicates (two equal speeds, roads
/// or values of one key give equal ids: a front end should refuse those).
pub fn cases(speeds: &[f64], roads: &[RoadSpec], sets: &[(String, Vec<String>)]) -> Vec<SweepCase> {
    let sets: Vec<&(String, Vec<String>)> = sets.iter().filter(|(_, v)| !v.is_empty()).collect();
    // Every combination of the swept values, first key slowest.
    let mut variants: Vec<Vec<String>> = vec![Vec::new()];
    for (key, values) in &sets {
        variants = variants
            .iter()
            .flat_map(|prefix| {
                values.iter().map(move |v| {
                    let mut o = prefix.clone();
                    o.push(format!("{}={}", key.trim(), v.trim()));
                    o
                })
            })
            .collect();
    }
    let mut out = Vec::with_capacity(roads.len() * variants.len() * speeds.len());
    for road in roads {
        let road_text = road.to_string();
        for overrides in &variants {
            for &speed in speeds {
                let mut id = format!("v={}km/h|road={road_text}", speed_key_kmh(speed));
                for o in overrides {
                    id.push('|');
                    id.push_str(o);
                }
                out.push(SweepCase {
                    id,
                    speed,
                    road: road.clone(),
                    overrides: overrides.clone(),
                });
            }
        }
    }
    out
}

/// Splits `text` on the commas that are outside brackets `[..]`, braces `{..}` and
/// quotes, so that TOML arrays and strings stay whole. Items are trimmed.
fn split_top_level(text: &str) -> std::result::Result<Vec<String>, &'static str> {
    let mut items = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut current = String::new();
    for c in text.chars() {
        match quote {
            Some(q) => {
                if c == q {
                    quote = None;
                }
                current.push(c);
            }
            None => match c {
                '"' | '\'' => {
                    quote = Some(c);
                    current.push(c);
                }
                '[' | '{' => {
                    depth += 1;
                    current.push(c);
                }
                ']' | '}' => {
                    depth -= 1;
                    if depth < 0 {
                        return Err("a closing bracket without an opening one");
                    }
                    current.push(c);
                }
                ',' if depth == 0 => items.push(std::mem::take(&mut current).trim().to_owned()),
                _ => current.push(c),
            },
        }
    }
    if quote.is_some() {
        return Err("an unclosed quote");
    }
    if depth != 0 {
        return Err("an unclosed bracket");
    }
    items.push(current.trim().to_owned());
    Ok(items)
}

/// Parses `section.key=v1,v2,...` into the key and its values. Values are split on
/// commas outside brackets and quotes, so TOML arrays stay whole:
/// `shock_absorber.wheels=[1,6],[1,2,5,6]` gives two values. A single value (no comma
/// at the top level) gives a list of one.
///
/// The values are not checked against the vehicle schema here (that needs the vehicle);
/// only the form is.
///
/// # Errors
/// [`Error::InvalidValue`] with key `override` for a missing `=`, an empty key, an empty
/// value (`k=`, `k=1,,2`), an unbalanced bracket or quote, or a value given twice.
pub fn parse_set_list(text: &str) -> Result<(String, Vec<String>)> {
    let form = "section.key=value or section.key=v1,v2,... (TOML arrays in brackets, e.g. [1,6])";
    let Some((key, values)) = text.split_once('=') else {
        return Err(Error::invalid("override", text, format!("expected {form}")));
    };
    let key = key.trim();
    if key.is_empty() || key.contains(char::is_whitespace) {
        return Err(Error::invalid(
            "override",
            text,
            format!("expected a key before `=`: {form}"),
        ));
    }
    let items = split_top_level(values)
        .map_err(|what| Error::invalid("override", text, format!("{what} in the values: {form}")))?;
    if items.iter().any(String::is_empty) {
        return Err(Error::invalid(
            "override",
            text,
            format!("an empty value for `{key}`: {form}"),
        ));
    }
    for (i, v) in items.iter().enumerate() {
        if items[..i].contains(v) {
            return Err(Error::invalid(
                "override",
                text,
                format!("`{key}` = {v} is given twice: each value once"),
            ));
        }
    }
    Ok((key.to_owned(), items))
}

/// Figures of each case in a sweep's table, after `case_id, speed_kmh, road` and the
/// swept keys (then a `status` column): hull bounce RMS and peak \[m\], pitch RMS and
/// peak \[rad\], seat acceleration RMS [m/s²], ISO 2631-1 a_w [m/s²], VDV [m/s^1.75],
/// absorbed power \[W\], the comfort label, the mean lift-off fraction, the largest
/// peak travel \[m\] and the largest bump-stop fraction over the wheels.
pub const SWEEP_METRICS: [&str; 12] = [
    "z_hull_rms",
    "z_hull_peak",
    "pitch_rms",
    "pitch_peak",
    "acc_seat_rms",
    "a_w",
    "vdv",
    "absorbed_power",
    "comfort",
    "mean_lift_off_fraction",
    "max_peak_travel",
    "max_bump_stop_fraction",
];

/// A swept vehicle key and its values, each the TOML text of one value (`0.8`, `[1,6]`,
/// `"table"`), as ids and tables show them.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// Dotted vehicle key, e.g. `shock_absorber.ratio`.
    pub key: String,
    /// Its values, in the order they are run.
    pub values: Vec<String>,
}

impl SweepAxis {
    /// An axis of numbers, written as the shortest text that reads back to the same f64.
    pub fn numbers(key: impl Into<String>, values: &[f64]) -> SweepAxis {
        SweepAxis {
            key: key.into(),
            values: values.iter().map(|v| format!("{v:?}")).collect(),
        }
    }
}

/// A road of a sweep: its spec (which names it in ids) and its profile, built once and
/// long enough for the fastest case, so that every speed sees the same terrain.
#[derive(Debug, Clone)]
pub struct SweepRoad {
    /// The road's spec.
    pub spec: RoadSpec,
    /// Its profile over at least [0, speed × duration] of the fastest case.
    pub profile: RoadProfile,
}

impl SweepRoad {
    /// The road of a built-in `spec`, long enough for every speed of `base` in `speeds`
    /// [m/s] (a `file:` road is read by the front end and given with its profile).
    pub fn from_spec(spec: RoadSpec, speeds: &[f64], base: &RunConfig) -> Result<SweepRoad> {
        let longest = speeds
            .iter()
            .map(|&speed| RunConfig { speed, ..*base }.road_length())
            .fold(0.0, f64::max);
        let profile = RoadProfile::from_spec(&spec, longest)?;
        Ok(SweepRoad { spec, profile })
    }
}

/// A sweep checked and prepared before its first case runs: every variant's vehicle
/// built, every road and speed checked. The cases are those of [`cases`], in its order.
///
/// ```
/// use trackride::{SweepAxis, SweepPlan, SweepRoad};
/// use trackride::{RunConfig, Vehicle};
/// let base = RunConfig { duration: 1.0, ..RunConfig::default() };
/// let speeds = [10.0 / 3.6, 20.0 / 3.6];
/// let road = SweepRoad::from_spec("sine:amplitude=0.02,wavelength=6".parse().unwrap(), &speeds, &base).unwrap();
/// let ratio = SweepAxis::numbers("shock_absorber.ratio", &[0.8, 1.0]);
/// let plan = SweepPlan::new(&Vehicle::bmp1(), &[], vec![ratio], &speeds, vec![road], base).unwrap();
/// assert_eq!(plan.cases().len(), 4);
/// let summary = plan.run_case(3).unwrap();
/// let row = plan.row(3, &Ok(summary));
/// assert_eq!(plan.header().len(), row.len());
/// assert_eq!(row.last().map(String::as_str), Some("ok"));
/// ```
#[derive(Debug, Clone)]
pub struct SweepPlan {
    fixed: Vec<String>,
    axes: Vec<SweepAxis>,
    speeds: Vec<f64>,
    roads: Vec<SweepRoad>,
    /// One vehicle per variant (combination of axis values), in [`cases`] order.
    vehicles: Vec<Vehicle>,
    cases: Vec<SweepCase>,
    base: RunConfig,
}

impl SweepPlan {
    /// Plans the sweep of `vehicle` with the `fixed` overrides (`section.key=value`),
    /// over every combination of the `axes`' values, `roads` and `speeds` [m/s], each
    /// run with `base`'s duration, output interval and solver.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] (key `sweep.speeds`, `sweep.roads` or `sweep.axes`) for
    /// an empty list or a speed, road, key or value given twice; a speed's
    /// [`RunConfig::validate`] error; [`Error::Variant`] naming the variant whose
    /// vehicle is refused.
    pub fn new(
        vehicle: &Vehicle,
        fixed: &[String],
        axes: Vec<SweepAxis>,
        speeds: &[f64],
        roads: Vec<SweepRoad>,
        base: RunConfig,
    ) -> Result<SweepPlan> {
        if speeds.is_empty() || roads.is_empty() {
            return Err(Error::invalid(
                if speeds.is_empty() {
                    "sweep.speeds"
                } else {
                    "sweep.roads"
                },
                "none",
                "at least one",
            ));
        }
        let mut seen = std::collections::HashSet::new();
        for &v in speeds {
            RunConfig { speed: v, ..base }.validate()?;
            if !seen.insert(speed_key_kmh(v)) {
                return Err(Error::invalid(
                    "sweep.speeds",
                    format!("{} km/h", speed_key_kmh(v)),
                    "each speed once",
                ));
            }
        }
        let mut seen = std::collections::HashSet::new();
        for road in &roads {
            if !seen.insert(road.spec.to_string()) {
                return Err(Error::invalid("sweep.roads", &road.spec, "each road once"));
            }
            let longest = speeds.iter().fold(0.0f64, |m, &v| m.max(v)) * base.duration;
            check_coverage(&road.profile, longest, &road.spec.to_string())?;
        }
        for (i, axis) in axes.iter().enumerate() {
            if axis.values.is_empty() || axes[..i].iter().any(|a| a.key == axis.key) {
                return Err(Error::invalid(
                    "sweep.axes",
                    &axis.key,
                    "each key once, with at least one value",
                ));
            }
            let repeated = axis
                .values
                .iter()
                .enumerate()
                .find(|(j, v)| axis.values[..*j].contains(v));
            if let Some((_, v)) = repeated {
                return Err(Error::invalid(
                    format!("sweep.axes.{}", axis.key),
                    v,
                    "each value once",
                ));
            }
        }
        let sets: Vec<(String, Vec<String>)> =
            axes.iter().map(|a| (a.key.clone(), a.values.clone())).collect();
        let specs: Vec<RoadSpec> = roads.iter().map(|r| r.spec.clone()).collect();
        let cases = cases(speeds, &specs, &sets);
        let per_variant = speeds.len();
        let variants = cases.len() / (roads.len() * per_variant);
        let vehicles = cases[..variants * per_variant]
            .iter()
            .step_by(per_variant)
            .map(|case| {
                let all: Vec<String> = fixed.iter().chain(&case.overrides).cloned().collect();
                vehicle.with_overrides(&all).map_err(|e| {
                    if case.overrides.is_empty() {
                        e
                    } else {
                        Error::Variant {
                            overrides: case.overrides.join(" "),
                            error: Box::new(e),
                        }
                    }
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SweepPlan {
            fixed: fixed.to_vec(),
            axes,
            speeds: speeds.to_vec(),
            roads,
            vehicles,
            cases,
            base,
        })
    }

    /// Every case, roads outermost, then the axes (the first slowest), speeds innermost.
    pub fn cases(&self) -> &[SweepCase] {
        &self.cases
    }
    /// The swept keys.
    pub fn axes(&self) -> &[SweepAxis] {
        &self.axes
    }
    /// The overrides every case has.
    pub fn fixed(&self) -> &[String] {
        &self.fixed
    }
    /// The speeds [m/s].
    pub fn speeds(&self) -> &[f64] {
        &self.speeds
    }
    /// The roads.
    pub fn roads(&self) -> &[SweepRoad] {
        &self.roads
    }
    /// One vehicle per variant, in the order of the cases.
    pub fn vehicles(&self) -> &[Vehicle] {
        &self.vehicles
    }
    /// The settings every case shares (its speed is the first case's).
    pub fn base(&self) -> &RunConfig {
        &self.base
    }

    /// (road, variant) indices of case `i`.
    pub fn variant_of(&self, i: usize) -> (usize, usize) {
        let per_road = self.vehicles.len() * self.speeds.len();
        (i / per_road, (i / self.speeds.len()) % self.vehicles.len())
    }

    /// The run settings of case `i`.
    pub fn config(&self, i: usize) -> RunConfig {
        RunConfig {
            speed: self.cases[i].speed,
            ..self.base
        }
    }

    /// Runs case `i` (no output samples kept): its figures, or why it failed.
    pub fn run_case(&self, i: usize) -> Result<RunSummary> {
        let (road, variant) = self.variant_of(i);
        Simulation::new(&self.vehicles[variant], &self.roads[road].profile, self.config(i))?.run(|_| {})
    }

    /// The table's column names: `case_id, speed_kmh, road`, the swept keys, the
    /// [`SWEEP_METRICS`], then `status`.
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["case_id", "speed_kmh", "road"].map(String::from).into();
        h.extend(self.axes.iter().map(|a| a.key.clone()));
        h.extend(SWEEP_METRICS.map(String::from));
        h.push("status".into());
        h
    }

    /// The table row of case `i` with its `result` (a failure's message in `status`,
    /// the figures then empty). Numbers are the shortest text that reads back to the
    /// same f64, so a table read back holds the run's exact figures.
    pub fn row(&self, i: usize, result: &std::result::Result<RunSummary, String>) -> Vec<String> {
        let case = &self.cases[i];
        let mut r = vec![case.id.clone(), speed_key_kmh(case.speed), case.road.to_string()];
        r.extend(
            case.overrides
                .iter()
                .map(|o| o.split_once('=').map(|(_, v)| v).unwrap_or("").to_owned()),
        );
        let num = |v: f64| format!("{v:?}");
        match result {
            Ok(s) => {
                let c = s.comfort.as_ref().map(|c| &c.seat);
                let opt = |v: Option<f64>| v.map(num).unwrap_or_default();
                let max = |f: fn(&WheelStats) -> f64| s.wheels.iter().map(f).fold(0.0, f64::max);
                r.extend([
                    num(s.z_hull.rms),
                    num(s.z_hull.peak),
                    num(s.pitch.rms),
                    num(s.pitch.peak),
                    num(s.acc_seat.rms),
                    opt(c.map(|c| c.a_w)),
                    opt(c.map(|c| c.vdv)),
                    opt(c.map(|c| c.absorbed_power)),
                    c.map(|c| c.comfort.to_owned()).unwrap_or_default(),
                    num(s.mean_lift_off_fraction),
                    num(max(|w| w.peak_travel)),
                    num(max(|w| w.bump_stop_fraction)),
                    "ok".into(),
                ]);
            }
            Err(message) => {
                r.extend(SWEEP_METRICS.iter().map(|_| String::new()));
                r.push(message.replace(['\n', '\r'], " "));
            }
        }
        r
    }
}

/// What set the ride-limited speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimitKind {
    /// The ride measure reached its limit between the minimum and the top speed.
    Power,
    /// The measure stays below the limit up to the top speed: the vehicle's top speed
    /// limits, not the ride.
    TopSpeed,
    /// The measure is at or above the limit already at the minimum speed.
    BelowMinimum,
}

impl LimitKind {
    /// The name used in files: `power`, `top-speed` or `below-minimum`.
    pub fn as_str(self) -> &'static str {
        match self {
            LimitKind::Power => "power",
            LimitKind::TopSpeed => "top-speed",
            LimitKind::BelowMinimum => "below-minimum",
        }
    }
}

/// Result of [`speed_at_limit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedLimit {
    /// Ride-limited speed [m/s]: for [`LimitKind::Power`] where the power law fitted
    /// over the crossing's bracket reaches the limit; `v_max` for
    /// [`LimitKind::TopSpeed`]; `v_min` for [`LimitKind::BelowMinimum`].
    pub speed: f64,
    /// What limits.
    pub kind: LimitKind,
    /// The measure at `speed` [W for absorbed power]: the fitted law's value for
    /// [`LimitKind::Power`] (the limit, unless the crossing was held inside the
    /// bracket), the evaluated value otherwise.
    pub power_at_speed: f64,
    /// Number of calls of the measure.
    pub evaluations: usize,
    /// For [`LimitKind::Power`]: the exponent b of the power law P ∝ v^b fitted over
    /// the bracket [-] (`None` where the crossing had to be interpolated instead).
    pub exponent: Option<f64>,
    /// For [`LimitKind::Power`] with a fitted law: one standard error of `speed` [m/s]
    /// from the scatter of the bracket's powers about the law. It is the part of the
    /// uncertainty that differs from speed to speed, the scatter a partly chaotic ride
    /// redraws with another solver tolerance; the choice of road realisations is common
    /// to every speed and is not in it (more seeds narrow that).
    pub speed_error: Option<f64>,
}

/// Speeds evaluated inside the crossing's bracket by [`RideLimit`] by default.
pub const INTERIOR_SPEEDS: usize = 3;
/// Most speeds [`speed_at_limit`] evaluates inside the bracket: past a few, more points
/// on a 25 % span of speed narrow the fit less than more realisations would.
pub const MAX_INTERIOR_SPEEDS: usize = 20;

/// Speed at which `power_at(v)` (for instance the mean absorbed power at the seat, in W,
/// at speed v [m/s]) first reaches `limit`, searched between `v_min` and `v_max` [m/s].
///
/// The speed is stepped up geometrically from `v_min` (×[`BRACKET_FACTOR`], the last
/// step clipped to `v_max`) until the power is ≥ `limit` or `v_max` has been evaluated.
/// Then `interior` more speeds, spaced geometrically inside that bracket, are evaluated,
/// and ln P = a + b·ln v is fitted by least squares to the bracket's ends and interior
/// speeds; the limit is where the fit reaches `limit`, held inside the bracket.
///
/// Why a fit and not bisection: on rough roads the ride is partly chaotic (wheels lift
/// off and land, stops are hit), so the power measured at one speed carries a scatter of
/// several per cent that another seed or solver tolerance redraws. Bisection follows that
/// scatter into whichever crossing it meets; a local power law (NRMM's practice of
/// reading the 6 W speed off a curve through several speeds) averages it out. Where the
/// fit cannot be taken (a power ≤ 0, or a fitted exponent ≤ 0), the crossing is
/// interpolated linearly between the two bracketing evaluations around it.
///
/// Absorbed power is not strictly monotone in speed: resonances (the wheel spacing or
/// a road wavelength in tune with a body mode) can make it rise and fall again. This
/// finds the *first* crossing above `v_min` seen on the geometric grid; a dip back
/// below the limit at higher speed is not reported, and a narrow peak that lies between
/// two grid speeds can be missed. For a power law the result is exact.
///
/// # Errors
/// [`Error::InvalidValue`] for a limit that is not finite and > 0, speeds not finite
/// with 0 < v_min < v_max, or `interior` outside 1..=[`MAX_INTERIOR_SPEEDS`]; [`Error::Numerics`] for a non-finite
/// power; and any error of `power_at`, returned unchanged.
pub fn speed_at_limit<F: FnMut(f64) -> Result<f64>>(
    mut power_at: F,
    limit: f64,
    v_min: f64,
    v_max: f64,
    interior: usize,
) -> Result<SpeedLimit> {
    if !(limit.is_finite() && limit > 0.0) {
        return Err(Error::invalid("power limit", limit, "a finite limit > 0 (W)"));
    }
    if !(v_min.is_finite() && v_min > 0.0) {
        return Err(Error::invalid("min speed", v_min, "a finite speed > 0 (m/s)"));
    }
    if !(v_max.is_finite() && v_max > v_min) {
        return Err(Error::invalid(
            "max speed",
            v_max,
            format!("a finite speed above the minimum of {v_min} m/s"),
        ));
    }
    if !(1..=MAX_INTERIOR_SPEEDS).contains(&interior) {
        return Err(Error::invalid(
            "interior speeds",
            interior,
            format!("from 1 to {MAX_INTERIOR_SPEEDS} speeds inside the bracket"),
        ));
    }
    let mut evaluations = 0usize;
    let mut eval = |v: f64| -> Result<f64> {
        evaluations += 1;
        let p = power_at(v)?;
        if p.is_finite() {
            Ok(p)
        } else {
            Err(Error::Numerics {
                what: format!("ride measure at {v} m/s is {p}"),
            })
        }
    };
    let p_min = eval(v_min)?;
    if p_min >= limit {
        return Ok(SpeedLimit {
            speed: v_min,
            kind: LimitKind::BelowMinimum,
            power_at_speed: p_min,
            evaluations,
            exponent: None,
            speed_error: None,
        });
    }
    let (mut lo, mut p_lo) = (v_min, p_min);
    let (hi, p_hi) = loop {
        let v = (lo * BRACKET_FACTOR).min(v_max);
        let p = eval(v)?;
        if p >= limit {
            break (v, p);
        }
        if v >= v_max {
            return Ok(SpeedLimit {
                speed: v_max,
                kind: LimitKind::TopSpeed,
                power_at_speed: p,
                evaluations,
                exponent: None,
                speed_error: None,
            });
        }
        (lo, p_lo) = (v, p);
    };
    let mut points = vec![(lo, p_lo)];
    for k in 1..=interior {
        let v = lo * (hi / lo).powf(k as f64 / (interior + 1) as f64);
        points.push((v, eval(v)?));
    }
    points.push((hi, p_hi));
    let (speed, power_at_speed, exponent, speed_error) = match power_law(&points) {
        Some(law) if law.b > 0.0 => {
            let speed = law.speed_at(limit).clamp(lo, hi);
            (
                speed,
                law.power_at(speed),
                Some(law.b),
                Some(law.speed_error(speed)),
            )
        }
        _ => {
            // The first evaluated speed at or above the limit and the one before it:
            // points[0] is below the limit and the last point reaches it, so
            // p0 < limit ≤ p1.
            let i = points
                .iter()
                .position(|&(_, p)| p >= limit)
                .unwrap_or(points.len() - 1)
                .max(1);
            let ((v0, p0), (v1, p1)) = (points[i - 1], points[i]);
            (v0 + (v1 - v0) * (limit - p0) / (p1 - p0), limit, None, None)
        }
    };
    Ok(SpeedLimit {
        speed,
        kind: LimitKind::Power,
        power_at_speed,
        evaluations,
        exponent,
        speed_error,
    })
}

/// ln P = a + b·ln v fitted by least squares, with what its scatter says of a crossing.
#[derive(Debug, Clone, Copy)]
struct PowerLaw {
    a: f64,
    b: f64,
    /// Mean of ln v over the points.
    mean_ln_v: f64,
    /// Σ (ln v − mean)².
    sxx: f64,
    /// Residual variance of ln P (n − 2 degrees of freedom; 0 with two points).
    variance: f64,
    n: usize,
}

impl PowerLaw {
    fn speed_at(&self, power: f64) -> f64 {
        ((power.ln() - self.a) / self.b).exp()
    }
    fn power_at(&self, speed: f64) -> f64 {
        (self.a + self.b * speed.ln()).exp()
    }
    /// Standard error of the speed where the law is read at `speed` [m/s]: that of
    /// the fitted ln P there, divided by the slope b.
    fn speed_error(&self, speed: f64) -> f64 {
        let dx = speed.ln() - self.mean_ln_v;
        let var_fit = self.variance * (1.0 / self.n as f64 + dx * dx / self.sxx);
        speed * var_fit.sqrt() / self.b
    }
}

/// The least-squares power law through `points` (speed [m/s], power), if every power
/// is > 0 and the speeds differ.
fn power_law(points: &[(f64, f64)]) -> Option<PowerLaw> {
    if points.len() < 2 || points.iter().any(|&(v, p)| !(v > 0.0 && p > 0.0)) {
        return None;
    }
    let n = points.len();
    let xs: Vec<f64> = points.iter().map(|&(v, _)| v.ln()).collect();
    let ys: Vec<f64> = points.iter().map(|&(_, p)| p.ln()).collect();
    let mean_x = xs.iter().sum::<f64>() / n as f64;
    let mean_y = ys.iter().sum::<f64>() / n as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mean_x).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mean_x) * (y - mean_y)).sum();
    let b = sxy / sxx;
    let a = mean_y - b * mean_x;
    let rss: f64 = xs.iter().zip(&ys).map(|(x, y)| (y - a - b * x).powi(2)).sum();
    let variance = if n > 2 { rss / (n - 2) as f64 } else { 0.0 };
    Some(PowerLaw {
        a,
        b,
        mean_ln_v: mean_x,
        sxx,
        variance,
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roads() -> Vec<RoadSpec> {
        vec![
            "sine:amplitude=0.05,wavelength=6".parse().unwrap(),
            "random".parse().unwrap(),
        ]
    }

    #[test]
    fn cases_are_the_cartesian_product_in_order() {
        let speeds = [10.0 / 3.6, 20.0 / 3.6, 30.0 / 3.6];
        let sets = vec![
            (
                "shock_absorber.ratio".to_string(),
                vec!["0.8".into(), "1.2".into()],
            ),
            (
                "hull.mass".to_string(),
                vec!["5000".into(), "5500".into(), "6000".into()],
            ),
        ];
        let all = cases(&speeds, &roads(), &sets);
        assert_eq!(all.len(), 3 * 2 * 2 * 3);
        // Speeds innermost, then the last key, then the first key, roads outermost.
        assert_eq!(
            all[0].id,
            "v=10km/h|road=sine:amplitude=0.05,wavelength=6|shock_absorber.ratio=0.8|hull.mass=5000"
        );
        assert_eq!(all[1].speed, speeds[1]);
        assert_eq!(
            all[3].overrides,
            vec!["shock_absorber.ratio=0.8", "hull.mass=5500"]
        );
        assert_eq!(
            all[9].overrides,
            vec!["shock_absorber.ratio=1.2", "hull.mass=5000"]
        );
        assert_eq!(all[18].road, roads()[1]);
        assert!(all[18]
            .id
            .starts_with("v=10km/h|road=random:rho=0.45,sigma=0.01732,seed=1,dx=0.02|"));
        let mut ids: Vec<&str> = all.iter().map(|c| c.id.as_str()).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), all.len(), "ids are unique");
        // Deterministic: the same inputs give the same cases.
        assert_eq!(all, cases(&speeds, &roads(), &sets));
    }

    #[test]
    fn cases_without_sets_and_speed_keys() {
        let all = cases(&[5.5, 12.5 / 3.6], &roads()[..1], &[]);
        assert_eq!(all.len(), 2);
        assert_eq!(all[0].id, "v=19.8km/h|road=sine:amplitude=0.05,wavelength=6");
        assert_eq!(all[1].id, "v=12.5km/h|road=sine:amplitude=0.05,wavelength=6");
        assert!(all[0].overrides.is_empty());
        assert_eq!(speed_key_kmh(20.0 / 3.6), "20");
        assert!(cases(&[], &roads(), &[]).is_empty());
    }

    #[test]
    fn set_lists_keep_arrays_whole() {
        assert_eq!(
            parse_set_list("shock_absorber.ratio=0.8, 1.0 ,1.2").unwrap(),
            (
                "shock_absorber.ratio".to_string(),
                vec!["0.8".to_string(), "1.0".into(), "1.2".into()]
            )
        );
        let (k, v) = parse_set_list("shock_absorber.wheels=[1,6],[1, 2,5,6],[]").unwrap();
        assert_eq!(k, "shock_absorber.wheels");
        assert_eq!(v, vec!["[1,6]", "[1, 2,5,6]", "[]"]);
        assert_eq!(
            parse_set_list("road_wheels.x=[1.5,0,-1.5]").unwrap().1,
            vec!["[1.5,0,-1.5]"]
        );
        assert_eq!(
            parse_set_list("name=\"a,b\",'c'").unwrap().1,
            vec!["\"a,b\"", "'c'"]
        );
        assert_eq!(
            parse_set_list("road_wheels.contact=envelope").unwrap().1,
            vec!["envelope"]
        );
        for bad in [
            "ratio", "=1", "k=", "k=1,,2", "k=[1,2", "k=1]", "k=\"a", "k=1,1", "a b=1",
        ] {
            let e = parse_set_list(bad).unwrap_err();
            assert!(
                matches!(&e, Error::InvalidValue { key, .. } if key == "override"),
                "{bad}: {e}"
            );
        }
    }

    const INTERIOR: usize = INTERIOR_SPEEDS;

    #[test]
    fn power_law_crosses_at_the_closed_form() {
        for (c, b, limit) in [
            (0.01_f64, 2.0, 6.0),
            (0.2, 2.0, 6.0),
            (1.0, 2.0, 0.5),
            (1e-3, 3.5, 6.0),
        ] {
            let exact = (limit / c).powf(1.0 / b);
            let r = speed_at_limit(|v| Ok(c * v.powf(b)), limit, 0.5, 40.0, INTERIOR).unwrap();
            assert_eq!(r.kind, LimitKind::Power);
            assert!((r.speed - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.speed);
            assert!((r.exponent.unwrap() - b).abs() < 1e-9);
            assert!((r.power_at_speed - limit).abs() < 1e-9 * limit);
            // No scatter about an exact law: no uncertainty.
            assert!(r.speed_error.unwrap() < 1e-9 * exact);
            assert!(r.evaluations < 40, "{}", r.evaluations);
        }
    }

    #[test]
    fn bracket_then_interior_speeds_are_evaluated() {
        let mut calls = Vec::new();
        let r = speed_at_limit(
            |v| {
                calls.push(v);
                Ok(0.01 * v * v)
            },
            6.0,
            0.5,
            40.0,
            INTERIOR,
        )
        .unwrap();
        // 0.5·1.25^k up to the first ≥ 6 W (k = 15: 14.2 m/s, 2.0 W; k = 16: 17.8, 3.2 W;
        // ... k = 17: 22.2 m/s, 4.9 W; k = 18: 27.8 m/s, 7.7 W), then three inside.
        let bracket = calls.len() - INTERIOR;
        assert_eq!(bracket, 19);
        let (lo, hi) = (calls[bracket - 2], calls[bracket - 1]);
        assert!((lo - 0.5 * 1.25f64.powi(17)).abs() < 1e-12 && (hi - 0.5 * 1.25f64.powi(18)).abs() < 1e-9);
        for (k, &v) in calls[bracket..].iter().enumerate() {
            let expected = lo * (hi / lo).powf((k + 1) as f64 / 4.0);
            assert!((v - expected).abs() < 1e-12, "{v} vs {expected}");
        }
        assert_eq!(r.evaluations, calls.len());
    }

    #[test]
    fn scatter_is_averaged_and_reported() {
        // ±5 % alternating scatter on P = c·v³: bisection would land wherever the
        // scatter puts the first crossing; the fit stays near the law's crossing and
        // says how sure it is.
        let c = 6.0 / 10f64.powi(3);
        let mut k = 0;
        let noisy = |v: f64| {
            k += 1;
            Ok(c * v.powi(3) * if k % 2 == 0 { 1.05 } else { 0.95 })
        };
        let r = speed_at_limit(noisy, 6.0, 1.0, 40.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::Power);
        let err = r.speed_error.unwrap();
        assert!((r.speed - 10.0).abs() < 0.02 * 10.0, "{r:?}");
        assert!(err > 0.0 && err < 0.05 * 10.0, "{r:?}");
        assert!((r.exponent.unwrap() - 3.0).abs() < 1.0, "{r:?}");
    }

    #[test]
    fn crossing_in_the_last_clipped_step() {
        // 0.5·1.25^17 ≈ 22.2 > 20: the last bracket step is clipped to v_max = 20.
        let r = speed_at_limit(Ok, 19.5, 0.5, 20.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::Power);
        assert!((r.speed - 19.5).abs() <= 1e-9);
    }

    #[test]
    fn zero_power_below_the_crossing_is_interpolated() {
        // Nothing absorbed until 15 m/s, then linear: no power law through a 0 (the
        // bracket is 14.55..18.19 m/s).
        let p = |v: f64| Ok(3.0 * (v - 15.0).max(0.0));
        let r = speed_at_limit(p, 6.0, 1.0, 40.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::Power);
        assert_eq!((r.exponent, r.speed_error), (None, None));
        assert!((r.speed - 17.0).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn never_reaching_the_limit_is_top_speed() {
        let mut calls = Vec::new();
        let r = speed_at_limit(
            |v| {
                calls.push(v);
                Ok(1.0 - 1.0 / (1.0 + v))
            },
            6.0,
            0.5,
            18.0,
            INTERIOR,
        )
        .unwrap();
        assert_eq!(r.kind, LimitKind::TopSpeed);
        assert_eq!(r.speed, 18.0);
        assert_eq!(*calls.last().unwrap(), 18.0, "v_max itself is evaluated");
        assert_eq!(r.evaluations, calls.len());
        assert!(calls.windows(2).all(|w| w[1] > w[0]));
        assert!(
            (r.power_at_speed - (1.0 - 1.0 / 19.0)).abs() < 1e-15,
            "{}",
            r.power_at_speed
        );
    }

    #[test]
    fn above_the_limit_at_the_minimum() {
        let r = speed_at_limit(|v| Ok(10.0 + v), 6.0, 0.5, 18.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::BelowMinimum);
        assert_eq!((r.speed, r.power_at_speed, r.evaluations), (0.5, 10.5, 1));
        // Exactly at the limit counts as reached.
        let r = speed_at_limit(|_| Ok(6.0), 6.0, 0.5, 18.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::BelowMinimum);
    }

    #[test]
    fn first_crossing_of_a_non_monotone_measure() {
        // A resonance peak near 5 m/s above the limit, then below again, then rising.
        let p = |v: f64| Ok(8.0 * (-(v - 5.0) * (v - 5.0)).exp() + 0.01 * v * v);
        let r = speed_at_limit(p, 6.0, 1.0, 40.0, INTERIOR).unwrap();
        assert_eq!(r.kind, LimitKind::Power);
        assert!(r.speed < 5.0, "{}", r.speed);
    }

    #[test]
    fn bad_arguments_and_errors_are_reported() {
        let ok = |v: f64| Ok(v);
        assert!(speed_at_limit(ok, 0.0, 1.0, 2.0, 1).is_err());
        assert!(speed_at_limit(ok, 6.0, 0.0, 2.0, 1).is_err());
        assert!(speed_at_limit(ok, 6.0, 2.0, 2.0, 1).is_err());
        assert!(speed_at_limit(ok, 6.0, 1.0, 2.0, 0).is_err());
        assert!(speed_at_limit(ok, 6.0, 1.0, 2.0, MAX_INTERIOR_SPEEDS + 1).is_err());
        assert!(matches!(
            speed_at_limit(|_| Ok(f64::NAN), 6.0, 1.0, 2.0, 1),
            Err(Error::Numerics { .. })
        ));
        let failing = |v: f64| {
            if v > 3.0 {
                Err(Error::TooManySteps {
                    time: 1.0,
                    max_steps: 5,
                })
            } else {
                Ok(0.0)
            }
        };
        assert!(matches!(
            speed_at_limit(failing, 6.0, 1.0, 10.0, 1),
            Err(Error::TooManySteps { .. })
        ));
        assert_eq!(LimitKind::TopSpeed.as_str(), "top-speed");
        assert_eq!(
            serde_json_like(LimitKind::BelowMinimum),
            LimitKind::BelowMinimum.as_str()
        );
    }

    /// The serde name of a kind, via the TOML serializer the crate already has.
    fn serde_json_like(kind: LimitKind) -> String {
        #[derive(Serialize)]
        struct W {
            k: LimitKind,
        }
        let text = toml::to_string(&W { k: kind }).unwrap();
        text.trim()
            .trim_start_matches("k = ")
            .trim_matches('"')
            .to_owned()
    }
}

/// Spacing at which the roughness (RMS height) of a ride-limit road is sampled \[m\].
const ROUGHNESS_DX: f64 = 0.01;
/// Road length beyond the run distance \[m\]: the front wheel's margin of every run.
const RIDE_LIMIT_ROAD_MARGIN: f64 = 3.0;
/// Longest output interval of a ride-limit run \[s\]; shorter runs sample finer.
const RIDE_LIMIT_DT_OUT: f64 = 0.01;

/// A road of the ride-limit search, its realisations built once so that every speed
/// sees the same terrain: a random road is averaged over seeds 1..=N (which replace the
/// spec's own seed), any other road is one realisation.
#[derive(Debug, Clone)]
pub struct RideLimitRoad {
    /// The road's spec as given.
    pub spec: RoadSpec,
    /// The road as run: the spec, with the seeds used on random roads (`seed=1-3`).
    pub label: String,
    /// The realisations averaged at every speed.
    pub realisations: Vec<RoadProfile>,
    /// Mean over the realisations of the RMS height over the run distance \[m\].
    pub roughness: f64,
}

impl RideLimitRoad {
    /// The realisations of a built-in `spec` over `distance` \[m\] (plus a margin):
    /// `seeds` of them for a random road.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] for `seeds` = 0 and those of [`RoadProfile::from_spec`].
    pub fn new(spec: &RoadSpec, seeds: u64, distance: f64) -> Result<RideLimitRoad> {
        if seeds == 0 {
            return Err(Error::invalid(
                "ride_limit.seeds",
                seeds,
                "at least 1 realisation",
            ));
        }
        if !spec.is_stochastic() {
            let profile = RoadProfile::from_spec(spec, distance + RIDE_LIMIT_ROAD_MARGIN)?;
            return Ok(RideLimitRoad::from_profile(spec.clone(), profile, distance));
        }
        let realisations = (1..=seeds)
            .map(|s| RoadProfile::from_spec(&spec.with_seed(s), distance + RIDE_LIMIT_ROAD_MARGIN))
            .collect::<Result<Vec<_>>>()?;
        let roughness =
            realisations.iter().map(|p| rms_height(p, distance)).sum::<f64>() / realisations.len() as f64;
        Ok(RideLimitRoad {
            label: seeds_label(spec, seeds),
            spec: spec.clone(),
            realisations,
            roughness,
        })
    }

    /// One given realisation (a measured road read by the front end).
    pub fn from_profile(spec: RoadSpec, profile: RoadProfile, distance: f64) -> RideLimitRoad {
        RideLimitRoad {
            label: spec.to_string(),
            spec,
            roughness: rms_height(&profile, distance),
            realisations: vec![profile],
        }
    }
}

/// RMS height \[m\] of `profile` over [0, distance], sampled every 10 mm.
fn rms_height(profile: &RoadProfile, distance: f64) -> f64 {
    let n = (distance / ROUGHNESS_DX).round().max(1.0) as usize;
    let dx = distance / n as f64;
    let sum: f64 = (0..=n)
        .map(|k| {
            let z = profile.height(k as f64 * dx);
            z * z
        })
        .sum();
    (sum / (n + 1) as f64).sqrt()
}

/// A random road's spec with `seed=1-N` for the realisations averaged.
fn seeds_label(spec: &RoadSpec, seeds: u64) -> String {
    let text = spec.with_seed(1).to_string();
    let used = if seeds == 1 {
        "seed=1".to_owned()
    } else {
        format!("seed=1-{seeds}")
    };
    let parts: Vec<String> = text
        .split(',')
        .map(|p| {
            if p.ends_with("seed=1") {
                p.replace("seed=1", &used)
            } else {
                p.to_owned()
            }
        })
        .collect();
    parts.join(",")
}

/// The ride-limited speed search: the speed at which the absorbed power at the seat,
/// averaged over a road's realisations, reaches a limit, over the same distance at
/// every speed.
///
/// ```
/// use trackride::{LimitKind, RideLimit, RideLimitRoad};
/// use trackride::{SolverSettings, Vehicle};
/// let search = RideLimit {
///     power_limit: 6.0,
///     min_speed: 5.0 / 3.6,
///     max_speed: 30.0 / 3.6,
///     distance: 30.0,
///     solver: SolverSettings::dopri5(1e-6, 1e-8),
///     interior_speeds: trackride::INTERIOR_SPEEDS,
/// };
/// let road = RideLimitRoad::new(&"iso8608:class=B".parse().unwrap(), 1, search.distance).unwrap();
/// let limit = search.search(|v| search.mean_power(&Vehicle::bmp1(), &road, v)).unwrap();
/// assert_eq!(limit.kind, LimitKind::TopSpeed); // a smooth road: the top speed limits
/// ```
#[derive(Debug, Clone, Copy)]
pub struct RideLimit {
    /// Absorbed-power limit at the seat \[W\] (6 W by NRMM practice).
    pub power_limit: f64,
    /// Lowest speed searched [m/s]; the search steps up from it by 25 %.
    pub min_speed: f64,
    /// Top speed of the vehicle [m/s]; the search stops there.
    pub max_speed: f64,
    /// Distance run at every speed \[m\].
    pub distance: f64,
    /// The integrator of every run.
    pub solver: crate::solver::SolverSettings,
    /// Speeds evaluated inside the crossing's bracket for the power-law fit
    /// ([`INTERIOR_SPEEDS`] by default), ≥ 1.
    pub interior_speeds: usize,
}

impl RideLimit {
    /// The run at `speed` [m/s]: the search's distance, sampled at 100 Hz or finer (at
    /// least 100 samples).
    pub fn config(&self, speed: f64) -> RunConfig {
        let duration = self.distance / speed;
        RunConfig {
            speed,
            duration,
            dt_out: RIDE_LIMIT_DT_OUT.min(duration / 100.0),
            solver: self.solver,
        }
    }

    /// Absorbed power at the seat \[W\] of `vehicle` over one realisation at `speed` [m/s].
    ///
    /// # Errors
    /// Those of the run; [`Error::Numerics`] if it is too short for the absorbed power.
    pub fn absorbed_power(&self, vehicle: &Vehicle, profile: &RoadProfile, speed: f64) -> Result<f64> {
        let summary = self.run(vehicle, profile, speed)?;
        summary
            .comfort
            .map(|c| c.seat.absorbed_power)
            .ok_or_else(|| Error::Numerics {
                what: "too few samples for the absorbed power".into(),
            })
    }

    /// The run of `vehicle` over one realisation at `speed` [m/s].
    pub fn run(&self, vehicle: &Vehicle, profile: &RoadProfile, speed: f64) -> Result<RunSummary> {
        Simulation::new(vehicle, profile, self.config(speed))?.run(|_| {})
    }

    /// Where the runs at `speed` [m/s] leave the model's validity: each kind of warning
    /// once, from the first realisation (0-based index) that shows it. A limit found
    /// where the wheels lift off much of the time or ride the stops is the model's, not
    /// the vehicle's, and it moves with the solver's tolerance.
    pub fn warnings_at(
        &self,
        vehicle: &Vehicle,
        road: &RideLimitRoad,
        speed: f64,
    ) -> Result<Vec<(usize, ValidityWarning)>> {
        let mut found: Vec<(usize, ValidityWarning)> = Vec::new();
        for (k, profile) in road.realisations.iter().enumerate() {
            for w in self.run(vehicle, profile, speed)?.warnings {
                if !found
                    .iter()
                    .any(|(_, f)| std::mem::discriminant(f) == std::mem::discriminant(&w))
                {
                    found.push((k, w));
                }
            }
        }
        Ok(found)
    }

    /// Mean of per-realisation `powers` \[W\], summed in realisation order so that the
    /// same bits come out however the powers were computed (in parallel or not).
    pub fn mean(powers: &[f64]) -> f64 {
        powers.iter().sum::<f64>() / powers.len() as f64
    }

    /// Mean absorbed power \[W\] over `road`'s realisations at `speed` [m/s], one after
    /// the other (a front end may run [`RideLimit::absorbed_power`] in parallel and
    /// take [`RideLimit::mean`]).
    pub fn mean_power(&self, vehicle: &Vehicle, road: &RideLimitRoad, speed: f64) -> Result<f64> {
        let powers = road
            .realisations
            .iter()
            .map(|p| self.absorbed_power(vehicle, p, speed))
            .collect::<Result<Vec<_>>>()?;
        Ok(RideLimit::mean(&powers))
    }

    /// The ride-limited speed for the mean power `power_at(v)` \[W\] at v [m/s]: see
    /// [`speed_at_limit`].
    pub fn search<F: FnMut(f64) -> Result<f64>>(&self, power_at: F) -> Result<SpeedLimit> {
        speed_at_limit(
            power_at,
            self.power_limit,
            self.min_speed,
            self.max_speed,
            self.interior_speeds,
        )
    }
}
