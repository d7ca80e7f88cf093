//! The ride-limited speed: the speed at which a ride measure (usually the NRMM absorbed
//! power at the seat, limit 6 W) reaches its limit ([`speed_at_limit`]), the search over
//! a road's realisations ([`RideLimit`], [`RideLimitRoad`]) and its record per road
//! ([`RideLimitRow`]), which every front end writes as it is.
//!
//! Physics and numerics only: this module runs nothing in parallel and touches no
//! files; the front end decides how to run the realisations.
//!
//! ```
//! use trackride::study::{speed_at_limit, LimitKind};
//! // Absorbed power growing as 0.01·v² \[W\] reaches 6 W at v = sqrt(600) m/s.
//! let limit = speed_at_limit(|v| Ok(0.01 * v * v), 6.0, 0.5, 30.0, 3).unwrap();
//! assert_eq!(limit.kind, LimitKind::Power);
//! assert!((limit.speed - 600f64.sqrt()).abs() <= 1e-9);
//! assert!((limit.exponent.unwrap() - 2.0).abs() < 1e-9); // P ∝ v²
//! ```

use crate::math::PortableMath;
use serde::Serialize;

use crate::error::NumericsError;
use crate::error::{Error, Result};
use crate::road::{RoadProfile, RoadSpec, Side, TrackPair};
use crate::roughness::{nrmm_roughness, METRES_PER_INCH};
use crate::simulation::{check_terrain, GroundCache, RunConfig, RunSummary, Simulation, ValidityWarning};
use crate::vehicle::Vehicle;
/// Growth factor of the speed between bracketing evaluations of [`speed_at_limit`] [-].
pub const BRACKET_FACTOR: f64 = 1.25;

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

/// Checks a count of interior speeds [-] of [`speed_at_limit`]: 1..=[`MAX_INTERIOR_SPEEDS`].
///
/// # Errors
/// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) (key `interior speeds`) outside that range.
pub fn check_interior_speeds(interior: usize) -> Result<()> {
    if (1..=MAX_INTERIOR_SPEEDS).contains(&interior) {
        Ok(())
    } else {
        Err(Error::invalid(
            "interior speeds",
            interior,
            format!("from 1 to {MAX_INTERIOR_SPEEDS} speeds inside the bracket"),
        ))
    }
}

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
/// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for a limit that is not finite and > 0, speeds not finite
/// with 0 < v_min < v_max, or `interior` outside 1..=[`MAX_INTERIOR_SPEEDS`]; [`Error::Numerics`](crate::Error::Numerics) for a non-finite
/// power; and any error of `power_at`, returned unchanged.
pub fn speed_at_limit<F: FnMut(f64) -> Result<f64>>(
    mut power_at: F,
    limit: f64,
    v_min: f64,
    v_max: f64,
    interior: usize,
) -> Result<SpeedLimit> {
    check_search(limit, v_min, v_max, interior)?;
    let mut evaluations = 0usize;
    let mut eval = |v: f64| -> Result<f64> {
        evaluations += 1;
        let p = power_at(v)?;
        if p.is_finite() {
            Ok(p)
        } else {
            Err(NumericsError::RideMeasure { speed: v, value: p }.into())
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
        let v = lo * (hi / lo).ppowf(k as f64 / (interior + 1) as f64);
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

/// The argument checks of [`speed_at_limit`], shared with [`RideLimit::new`].
fn check_search(limit: f64, v_min: f64, v_max: f64, interior: usize) -> Result<()> {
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
    check_interior_speeds(interior)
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
        ((power.pln() - self.a) / self.b).pexp()
    }
    fn power_at(&self, speed: f64) -> f64 {
        (self.a + self.b * speed.pln()).pexp()
    }
    /// Standard error of the speed where the law is read at `speed` [m/s]: that of
    /// the fitted ln P there, divided by the slope b.
    fn speed_error(&self, speed: f64) -> f64 {
        let dx = speed.pln() - self.mean_ln_v;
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
    let xs: Vec<f64> = points.iter().map(|&(v, _)| v.pln()).collect();
    let ys: Vec<f64> = points.iter().map(|&(_, p)| p.pln()).collect();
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

/// Spacing at which the roughness (RMS height) of a ride-limit road is sampled \[m\].
const ROUGHNESS_DX: f64 = 0.01;
/// Road length beyond the run distance \[m\]: the front wheel's margin of every run.
const RIDE_LIMIT_ROAD_MARGIN: f64 = 3.0;
/// Longest output interval of a ride-limit run \[s\]; shorter runs sample finer.
const RIDE_LIMIT_DT_OUT: f64 = 0.01;

/// A road of the ride-limit search, its realisations built once so that every speed
/// sees the same terrain: a random road is averaged over seeds 1..=N (which replace the
/// spec's own seed), any other road is one realisation. Each realisation is the terrain
/// under both tracks: a single-profile road lies under both, a two-track spec
/// (`left=…;right=…`, a random road with a `coherence`) gives each track its own.
#[derive(Debug, Clone)]
pub struct RideLimitRoad {
    /// The road's spec as given.
    pub spec: RoadSpec,
    /// The road as run: the spec, with the seeds used on random roads (`seed=1-3`).
    pub label: String,
    /// The realisations averaged at every speed, each the profiles under both tracks.
    pub realisations: Vec<TrackPair>,
    /// Mean over the realisations and both tracks of the RMS height over the run
    /// distance \[m\]: the whole band of the road, its longest waves included (of a
    /// single-profile road, its one profile's).
    pub roughness: f64,
    /// Mean over the realisations and both tracks of NRMM's roughness over the run
    /// distance \[m\]: the RMS elevation once the 10-ft moving average is subtracted
    /// ([`nrmm_roughness`]), the measure on the roughness axis of NRMM's ride-limited
    /// speed curves.
    pub roughness_nrmm: f64,
    /// Of a road whose tracks differ, each track's RMS height \[m\], left then right,
    /// each the mean over the realisations; `None` where both tracks are one profile.
    pub roughness_sides: Option<[f64; 2]>,
    /// The effective grounds of the realisations, computed at the first speed and read
    /// at every other (the ground does not depend on the speed).
    grounds: GroundCache,
}

impl RideLimitRoad {
    /// The realisations of a built-in `spec` over `distance` \[m\] (plus a margin):
    /// `seeds` of them for a random road, each under both tracks
    /// ([`TrackPair::from_spec`]).
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for `seeds` = 0 and those of [`TrackPair::from_spec`].
    pub fn new(spec: &RoadSpec, seeds: u64, distance: f64) -> Result<RideLimitRoad> {
        if seeds == 0 {
            return Err(Error::invalid(
                "ride_limit.seeds",
                seeds,
                "at least 1 realisation",
            ));
        }
        let length = distance + RIDE_LIMIT_ROAD_MARGIN;
        if !spec.is_stochastic() {
            let tracks = TrackPair::from_spec(spec, length)?;
            return Ok(RideLimitRoad::from_tracks(spec.clone(), tracks, distance));
        }
        let realisations = (1..=seeds)
            .map(|s| TrackPair::from_spec(&spec.with_seed(s), length))
            .collect::<Result<Vec<_>>>()?;
        Ok(RideLimitRoad::measured(
            spec.clone(),
            seeds_label(spec, seeds),
            realisations,
            distance,
        ))
    }

    /// One given realisation of a single profile (a measured road read by the front
    /// end), under both tracks.
    pub fn from_profile(spec: RoadSpec, profile: RoadProfile, distance: f64) -> RideLimitRoad {
        RideLimitRoad::from_tracks(spec, TrackPair::same(profile), distance)
    }

    /// One given realisation under both tracks (a measured road of two tracks read by
    /// the front end, or built from a spec).
    pub fn from_tracks(spec: RoadSpec, tracks: TrackPair, distance: f64) -> RideLimitRoad {
        let label = spec.to_string();
        RideLimitRoad::measured(spec, label, vec![tracks], distance)
    }

    /// The road with its roughness measured over `distance` \[m\].
    fn measured(spec: RoadSpec, label: String, realisations: Vec<TrackPair>, distance: f64) -> RideLimitRoad {
        // Each track's measure averaged over the realisations, left then right.
        let per_side = |measure: fn(&RoadProfile, f64) -> f64| {
            Side::BOTH.map(|side| {
                realisations
                    .iter()
                    .map(|t| measure(t.side(side), distance))
                    .sum::<f64>()
                    / realisations.len() as f64
            })
        };
        let same = realisations.iter().all(TrackPair::is_same);
        let (rms, nrmm) = (per_side(rms_height), per_side(nrmm_roughness));
        RideLimitRoad {
            spec,
            label,
            // Of identical tracks the mean is each track's own figure, bit for bit.
            roughness: (rms[0] + rms[1]) / 2.0,
            roughness_nrmm: (nrmm[0] + nrmm[1]) / 2.0,
            roughness_sides: (!same).then_some(rms),
            realisations,
            grounds: GroundCache::new(),
        }
    }

    /// Refuses this road for `vehicle` if its tracks differ and the vehicle is a half
    /// model (see [`check_terrain`]).
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) with key `road`.
    pub fn check_vehicle(&self, vehicle: &Vehicle) -> Result<()> {
        self.realisations
            .iter()
            .try_for_each(|tracks| check_terrain(vehicle, &self.spec, tracks))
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

/// A random road's spec with `seed=1-N` for the realisations averaged (of a two-track
/// spec, each random track's seeds).
fn seeds_label(spec: &RoadSpec, seeds: u64) -> String {
    // Of a two-track spec each track's seeds: the right one's run from its own first seed.
    let text = spec.with_seed(1).to_string();
    let parts: Vec<String> = text
        .split(',')
        .map(|p| match p.rfind("seed=") {
            Some(i) => match p[i + 5..].parse::<u64>() {
                Ok(first) if seeds > 1 => {
                    format!("{}seed={first}-{}", &p[..i], first.wrapping_add(seeds - 1))
                }
                _ => p.to_owned(),
            },
            None => p.to_owned(),
        })
        .collect();
    parts.join(",")
}

/// The ride-limited speed search: the speed at which the absorbed power at the seat,
/// averaged over a road's realisations, reaches a limit, over the same distance at
/// every speed.
///
/// ```
/// use trackride::study::{LimitKind, RideLimit, RideLimitRoad, RideLimitRow};
/// use trackride::Vehicle;
/// use trackride::solver::SolverSettings;
/// let solver = SolverSettings::dopri5(1e-6, 1e-8);
/// let search = RideLimit::new(6.0, 5.0 / 3.6, 30.0 / 3.6, 30.0, solver, trackride::study::INTERIOR_SPEEDS).unwrap();
/// let road = RideLimitRoad::new(&"iso8608:class=B".parse().unwrap(), 1, search.distance).unwrap();
/// let limit = search.search(|v| search.mean_power(&Vehicle::bmp1(), &road, v)).unwrap();
/// assert_eq!(limit.kind, LimitKind::TopSpeed); // a smooth road: the top speed limits
/// let row = RideLimitRow::new(&road, &limit);
/// assert!((row.speed_kmh - 30.0).abs() < 1e-12 && row.seeds_used == Some(vec![1]));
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
    /// A checked search: `power_limit` \[W\], speeds `min_speed` < `max_speed` [m/s],
    /// `distance` per run \[m\], `interior_speeds` [-] in 1..=[`MAX_INTERIOR_SPEEDS`].
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for a limit or a speed that is not finite and > 0, a top
    /// speed not above the minimum, a distance that is not finite and > 0, or interior
    /// speeds out of range (see [`check_interior_speeds`]).
    pub fn new(
        power_limit: f64,
        min_speed: f64,
        max_speed: f64,
        distance: f64,
        solver: crate::solver::SolverSettings,
        interior_speeds: usize,
    ) -> Result<RideLimit> {
        check_search(power_limit, min_speed, max_speed, interior_speeds)?;
        if !(distance.is_finite() && distance > 0.0) {
            return Err(Error::invalid("distance", distance, "a finite distance > 0 (m)"));
        }
        Ok(RideLimit {
            power_limit,
            min_speed,
            max_speed,
            distance,
            solver,
            interior_speeds,
        })
    }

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

    /// Absorbed power at the seat \[W\] of `vehicle` over one realisation at `speed` [m/s]:
    /// the NRMM absorbed power of the seat's vertical acceleration, of the half model and
    /// of the whole vehicle alike (whose seat's vertical acceleration carries its roll,
    /// the lateral acceleration and the roll left out), so that on identical tracks the
    /// whole vehicle's limit is the half model's.
    ///
    /// # Errors
    /// Those of [`RideLimit::run`]; [`Error::Numerics`](crate::Error::Numerics) if it is too short for the absorbed power.
    pub fn absorbed_power(&self, vehicle: &Vehicle, tracks: &TrackPair, speed: f64) -> Result<f64> {
        self.absorbed_power_in(vehicle, tracks, speed, None)
    }

    fn absorbed_power_in(
        &self,
        vehicle: &Vehicle,
        tracks: &TrackPair,
        speed: f64,
        grounds: Option<&GroundCache>,
    ) -> Result<f64> {
        let summary = self.run_in(vehicle, tracks, speed, grounds)?;
        summary
            .comfort
            .map(|c| c.seat.absorbed_power)
            .ok_or(Error::Numerics(NumericsError::TooFewSamples))
    }

    /// The run of `vehicle` over one realisation (the terrain under both tracks) at
    /// `speed` [m/s]: the whole vehicle on both tracks, a half vehicle on their one
    /// profile.
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) with key `road` for tracks that differ under a half
    /// vehicle; those of the run.
    pub fn run(&self, vehicle: &Vehicle, tracks: &TrackPair, speed: f64) -> Result<RunSummary> {
        self.run_in(vehicle, tracks, speed, None)
    }

    /// [`RideLimit::run`], the effective ground from `grounds` if given (the same bits).
    fn run_in(
        &self,
        vehicle: &Vehicle,
        tracks: &TrackPair,
        speed: f64,
        grounds: Option<&GroundCache>,
    ) -> Result<RunSummary> {
        if !vehicle.is_whole() && !tracks.is_same() {
            return Err(Error::invalid(
                "road",
                "two tracks that differ",
                "one profile under both tracks for a half vehicle (no hull.track_width): \
                 tracks that differ need the whole vehicle (e.g. bmp1-full)",
            ));
        }
        match grounds {
            Some(g) => Simulation::on_tracks_in(vehicle, tracks, self.config(speed), g),
            None => Simulation::on_tracks(vehicle, tracks, self.config(speed)),
        }?
        .run(|_| {})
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
        road.check_vehicle(vehicle)?;
        for (k, tracks) in road.realisations.iter().enumerate() {
            for w in self.run_in(vehicle, tracks, speed, Some(&road.grounds))?.warnings {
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
    /// the other (see [`RideLimit::mean_power_with`] to run them in parallel).
    ///
    /// # Errors
    /// As [`RideLimit::mean_power_with`].
    pub fn mean_power(&self, vehicle: &Vehicle, road: &RideLimitRoad, speed: f64) -> Result<f64> {
        self.mean_power_with(vehicle, road, speed, |realisations, power| {
            realisations.iter().map(power).collect()
        })
    }

    /// Mean absorbed power \[W\] over `road`'s realisations at `speed` [m/s], where
    /// `collect(realisations, power)` applies `power` (the absorbed power of one
    /// realisation under both tracks, \[W\]) to each realisation and returns the powers in realisation order,
    /// in parallel if the front end likes: the mean is summed in that order, so every way
    /// of running them gives the same bits.
    ///
    /// # Errors
    /// [`RideLimitRoad::check_vehicle`]'s refusal of a road whose tracks differ under a
    /// half vehicle; those of [`RideLimit::absorbed_power`], as `collect` returns them.
    pub fn mean_power_with<C>(
        &self,
        vehicle: &Vehicle,
        road: &RideLimitRoad,
        speed: f64,
        collect: C,
    ) -> Result<f64>
    where
        C: FnOnce(&[TrackPair], &(dyn Fn(&TrackPair) -> Result<f64> + Sync)) -> Result<Vec<f64>>,
    {
        road.check_vehicle(vehicle)?;
        let power = |tracks: &TrackPair| self.absorbed_power_in(vehicle, tracks, speed, Some(&road.grounds));
        let powers = collect(&road.realisations, &power)?;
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

/// The record of one road's ride-limited speed, as every front end writes it (the CLI's
/// `ride_limit.csv` and `ride_limit.json` rows, Python's `ride_limit` rows): one set of
/// names, their units in them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RideLimitRow {
    /// The road as run ([`RideLimitRoad::label`]).
    pub road: String,
    /// The seeds of a random road's realisations (1..=N); `None` on any other road.
    pub seeds_used: Option<Vec<u64>>,
    /// Ride-limited speed [km/h] ([`SpeedLimit::speed`]).
    pub speed_kmh: f64,
    /// What limits.
    pub limited_by: LimitKind,
    /// Absorbed power at the seat at that speed \[W\] ([`SpeedLimit::power_at_speed`]).
    pub absorbed_power_w: f64,
    /// Mean RMS height of the road over the run distance \[m\], of both tracks
    /// ([`RideLimitRoad::roughness`]).
    pub roughness_rms_m: f64,
    /// Realisations averaged at every speed [-].
    pub realisations: usize,
    /// Calls of the mean power [-] ([`SpeedLimit::evaluations`]).
    pub evaluations: usize,
    /// One standard error of the speed [km/h] ([`SpeedLimit::speed_error`]).
    pub speed_error_kmh: Option<f64>,
    /// Exponent b of the power law P ∝ v^b fitted about the limit [-].
    pub exponent: Option<f64>,
    /// NRMM's roughness of the road \[m\]: the mean RMS elevation once the 10-ft moving
    /// average is subtracted ([`RideLimitRoad::roughness_nrmm`]), unlike
    /// `roughness_rms_m` free of the long waves.
    pub roughness_nrmm_m: f64,
    /// `roughness_nrmm_m` in inches, the unit of NRMM's curves \[in\].
    pub roughness_nrmm_in: f64,
    /// Of a road whose tracks differ, the left track's mean RMS height \[m\]
    /// ([`RideLimitRoad::roughness_sides`]); `None` where both are one profile.
    pub roughness_rms_left_m: Option<f64>,
    /// Likewise the right track's \[m\].
    pub roughness_rms_right_m: Option<f64>,
}

impl RideLimitRow {
    /// The record of `limit`, found on `road`.
    pub fn new(road: &RideLimitRoad, limit: &SpeedLimit) -> RideLimitRow {
        let seeds = road.realisations.len() as u64;
        RideLimitRow {
            road: road.label.clone(),
            seeds_used: road.spec.is_stochastic().then(|| (1..=seeds).collect()),
            speed_kmh: limit.speed * 3.6,
            limited_by: limit.kind,
            absorbed_power_w: limit.power_at_speed,
            roughness_rms_m: road.roughness,
            realisations: road.realisations.len(),
            evaluations: limit.evaluations,
            speed_error_kmh: limit.speed_error.map(|e| e * 3.6),
            exponent: limit.exponent,
            roughness_nrmm_m: road.roughness_nrmm,
            roughness_nrmm_in: road.roughness_nrmm / METRES_PER_INCH,
            roughness_rms_left_m: road.roughness_sides.map(|r| r[0]),
            roughness_rms_right_m: road.roughness_sides.map(|r| r[1]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::InputError;
    use crate::solver::SolverError;

    const INTERIOR: usize = INTERIOR_SPEEDS;

    #[test]
    fn power_law_crosses_at_the_closed_form() {
        for (c, b, limit) in [
            (0.01_f64, 2.0, 6.0),
            (0.2, 2.0, 6.0),
            (1.0, 2.0, 0.5),
            (1e-3, 3.5, 6.0),
        ] {
            let exact = (limit / c).ppowf(1.0 / b);
            let r = speed_at_limit(|v| Ok(c * v.ppowf(b)), limit, 0.5, 40.0, INTERIOR).unwrap();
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
            let expected = lo * (hi / lo).ppowf((k + 1) as f64 / 4.0);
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
        let p = |v: f64| Ok(8.0 * (-(v - 5.0) * (v - 5.0)).pexp() + 0.01 * v * v);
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
            Err(Error::Numerics(NumericsError::RideMeasure { .. }))
        ));
        let failing = |v: f64| {
            if v > 3.0 {
                Err(Error::Solver(SolverError::TooManySteps {
                    time: 1.0,
                    max_steps: 5,
                }))
            } else {
                Ok(0.0)
            }
        };
        assert!(matches!(
            speed_at_limit(failing, 6.0, 1.0, 10.0, 1),
            Err(Error::Solver(SolverError::TooManySteps { .. }))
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

    fn search() -> RideLimit {
        let solver = crate::solver::SolverSettings::dopri5(1e-6, 1e-8);
        RideLimit::new(6.0, 5.0 / 3.6, 30.0 / 3.6, 20.0, solver, INTERIOR_SPEEDS).unwrap()
    }

    #[test]
    fn new_refuses_what_the_search_would() {
        let solver = crate::solver::SolverSettings::dopri5(1e-6, 1e-8);
        let new = |p: f64, lo: f64, hi: f64, d: f64, n: usize| RideLimit::new(p, lo, hi, d, solver, n);
        assert!(new(6.0, 1.0, 2.0, 10.0, 1).is_ok());
        for (p, lo, hi, d, n, key) in [
            (0.0, 1.0, 2.0, 10.0, 1, "power limit"),
            (f64::NAN, 1.0, 2.0, 10.0, 1, "power limit"),
            (6.0, 0.0, 2.0, 10.0, 1, "min speed"),
            (6.0, 2.0, 2.0, 10.0, 1, "max speed"),
            (6.0, 1.0, f64::INFINITY, 10.0, 1, "max speed"),
            (6.0, 1.0, 2.0, 0.0, 1, "distance"),
            (6.0, 1.0, 2.0, f64::NAN, 1, "distance"),
            (6.0, 1.0, 2.0, 10.0, 0, "interior speeds"),
            (6.0, 1.0, 2.0, 10.0, MAX_INTERIOR_SPEEDS + 1, "interior speeds"),
        ] {
            match new(p, lo, hi, d, n) {
                Err(Error::Input(InputError::InvalidValue { key: k, .. })) => assert_eq!(k, key),
                other => panic!("{key}: {other:?}"),
            }
        }
        assert!(check_interior_speeds(MAX_INTERIOR_SPEEDS).is_ok());
        assert!(check_interior_speeds(0).is_err());
    }

    #[test]
    fn mean_power_is_the_same_bits_in_parallel() {
        use rayon::prelude::*;
        let search = search();
        let road = RideLimitRoad::new(&"iso8608:class=D".parse().unwrap(), 3, search.distance).unwrap();
        let vehicle = Vehicle::bmp1();
        let v = 20.0 / 3.6;
        let serial = search.mean_power(&vehicle, &road, v).unwrap();
        let parallel = search
            .mean_power_with(&vehicle, &road, v, |profiles, power| {
                profiles.par_iter().map(power).collect()
            })
            .unwrap();
        assert_eq!(serial.to_bits(), parallel.to_bits());
        let powers: Vec<f64> = road
            .realisations
            .iter()
            .map(|p| search.absorbed_power(&vehicle, p, v).unwrap())
            .collect();
        assert!(road.realisations.iter().all(TrackPair::is_same));
        assert_eq!(serial.to_bits(), RideLimit::mean(&powers).to_bits());
        // One effective ground per realisation, read again at another speed: the same
        // bits as runs that filter the road afresh.
        assert_eq!(road.grounds.len(), 3);
        let w = 27.0 / 3.6;
        let again = search.mean_power(&vehicle, &road, w).unwrap();
        assert_eq!(road.grounds.len(), 3);
        let fresh: Vec<f64> = road
            .realisations
            .iter()
            .map(|p| search.absorbed_power(&vehicle, p, w).unwrap())
            .collect();
        assert_eq!(again.to_bits(), RideLimit::mean(&fresh).to_bits());
    }

    /// On identical tracks the whole vehicle's absorbed power is the half model's: with a
    /// fixed step bit for bit (each side of the whole vehicle steps as the half model), so
    /// the search finds the same speed; with error control within the half model's own
    /// scatter at that tolerance. A two-track spec of one road twice is that road.
    #[test]
    fn whole_vehicle_on_identical_tracks_has_the_half_models_limit() {
        let limit = |solver: crate::solver::SolverSettings, vehicle: &Vehicle, spec: &str| {
            let search = RideLimit::new(6.0, 10.0 / 3.6, 60.0 / 3.6, 30.0, solver, INTERIOR_SPEEDS).unwrap();
            let road = RideLimitRoad::new(&spec.parse().unwrap(), 2, search.distance).unwrap();
            let limit = search.search(|v| search.mean_power(vehicle, &road, v)).unwrap();
            (limit, road)
        };
        let (single, twice) = ("iso8608:class=E", "left=iso8608:class=E;right=iso8608:class=E");
        let rk4 = crate::solver::SolverSettings::rk4(5e-4);
        let (half, half_road) = limit(rk4, &Vehicle::bmp1(), single);
        let (whole, whole_road) = limit(rk4, &Vehicle::bmp1_full(), twice);
        assert!(whole_road.realisations.iter().all(TrackPair::is_same));
        assert_eq!(whole_road.roughness_sides, None);
        assert_eq!(whole_road.roughness.to_bits(), half_road.roughness.to_bits());
        assert_eq!(half.kind, LimitKind::Power, "{half:?}");
        assert_eq!(
            whole.speed.to_bits(),
            half.speed.to_bits(),
            "{whole:?} vs {half:?}"
        );
        assert_eq!(whole.evaluations, half.evaluations);

        // The half model's own scatter at this tolerance: its limit at rtol 1e-10, and at
        // rtols 10 % either side of 1e-9. A limit found by error control moves by its own
        // size under any change of the step sequence (an atol 1 ulp away moved it by
        // 1.9e-5 km/h), so the whole vehicle's, whose error norm takes other steps, is held
        // to that scatter, not to one sample of it.
        let dopri5 = |rtol: f64| crate::solver::SolverSettings::dopri5(rtol, 1e-2 * rtol);
        let (half, _) = limit(dopri5(1e-9), &Vehicle::bmp1(), single);
        let (whole, _) = limit(dopri5(1e-9), &Vehicle::bmp1_full(), single);
        let own_error = [1e-10, 0.9e-9, 1.1e-9]
            .map(|rtol| (limit(dopri5(rtol), &Vehicle::bmp1(), single).0.speed - half.speed).abs())
            .into_iter()
            .fold(0.0, f64::max);
        let error = (whole.speed - half.speed).abs();
        eprintln!(
            "ride limit {:.6} km/h: whole vehicle {:.3e} km/h off, the half model's scatter {:.3e}",
            half.speed * 3.6,
            error * 3.6,
            own_error * 3.6
        );
        assert!(
            error <= 2.0 * own_error + 1e-9 * half.speed,
            "{error} vs {own_error} m/s"
        );
    }

    /// A road whose tracks differ: each track's roughness and their mean; the whole
    /// vehicle rolls on it; a half model refuses it.
    #[test]
    fn tracks_that_differ_are_the_whole_vehicles() {
        let search = search();
        let spec: RoadSpec = "iso8608:class=C,coherence=isotropic,width=2.54".parse().unwrap();
        let road = RideLimitRoad::new(&spec, 2, search.distance).unwrap();
        assert_eq!(
            road.label,
            "iso8608:class=C,seed=1-2,dx=0.02,coherence=isotropic,width=2.54"
        );
        // Tracks of their own seeds: each track's seeds as run.
        let own: RoadSpec = "left=iso8608:class=C,seed=4;right=iso8608:class=D,seed=9"
            .parse()
            .unwrap();
        let label = RideLimitRoad::new(&own, 3, 10.0).unwrap().label;
        assert!(
            label.contains("seed=1-3") && label.contains("seed=6-8"),
            "{label}"
        );
        let [left, right] = road.roughness_sides.unwrap();
        assert_eq!(road.roughness, (left + right) / 2.0);
        // The left track is the single-profile road of each seed.
        let single = RideLimitRoad::new(&"iso8608:class=C".parse().unwrap(), 2, search.distance).unwrap();
        assert_eq!(left.to_bits(), single.roughness.to_bits());
        assert!(
            (right / left - 1.0).abs() < 0.5 && right != left,
            "{left} {right}"
        );
        let row = RideLimitRow::new(
            &road,
            &SpeedLimit {
                speed: 5.0,
                kind: LimitKind::Power,
                power_at_speed: 6.0,
                evaluations: 1,
                exponent: None,
                speed_error: None,
            },
        );
        assert_eq!(
            (row.roughness_rms_left_m, row.roughness_rms_right_m),
            (Some(left), Some(right))
        );

        let v = 20.0 / 3.6;
        let s = search
            .run(&Vehicle::bmp1_full(), &road.realisations[0], v)
            .unwrap();
        assert!(s.roll.unwrap().roll.rms > 1e-4);
        assert!(search.mean_power(&Vehicle::bmp1_full(), &road, v).unwrap() > 0.0);
        let refused = |e: Error| assert_eq!(e.key(), Some("road"), "{e}");
        refused(search.mean_power(&Vehicle::bmp1(), &road, v).unwrap_err());
        refused(search.warnings_at(&Vehicle::bmp1(), &road, v).unwrap_err());
        refused(
            search
                .run(&Vehicle::bmp1(), &road.realisations[0], v)
                .unwrap_err(),
        );
        refused(road.check_vehicle(&Vehicle::bmp1()).unwrap_err());
        // A two-track spec is refused even where its tracks happen to agree.
        let flat = RideLimitRoad::new(&"left=flat;right=flat".parse().unwrap(), 1, search.distance).unwrap();
        refused(flat.check_vehicle(&Vehicle::bmp1()).unwrap_err());
        assert!(flat.check_vehicle(&Vehicle::bmp1_full()).is_ok());
    }

    #[test]
    fn row_names_carry_their_units() {
        let search = search();
        let random = RideLimitRoad::new(&"iso8608:class=C".parse().unwrap(), 2, search.distance).unwrap();
        let limit = SpeedLimit {
            speed: 10.0,
            kind: LimitKind::Power,
            power_at_speed: 6.0,
            evaluations: 9,
            exponent: Some(2.5),
            speed_error: Some(0.5),
        };
        let row = RideLimitRow::new(&random, &limit);
        assert_eq!(row.seeds_used, Some(vec![1, 2]));
        assert_eq!(
            (row.speed_kmh, row.speed_error_kmh),
            (10.0 * 3.6, Some(0.5 * 3.6))
        );
        assert_eq!((row.realisations, row.evaluations), (2, 9));
        assert_eq!(row.road, random.label);
        let text = toml::to_string(&row).unwrap();
        let keys: Vec<&str> = text.lines().filter_map(|l| l.split(" = ").next()).collect();
        assert_eq!(
            keys,
            [
                "road",
                "seeds_used",
                "speed_kmh",
                "limited_by",
                "absorbed_power_w",
                "roughness_rms_m",
                "realisations",
                "evaluations",
                "speed_error_kmh",
                "exponent",
                "roughness_nrmm_m",
                "roughness_nrmm_in"
            ]
        );
        // A single-profile road has one roughness, no side's: TOML leaves the Nones out.
        assert_eq!(
            (row.roughness_rms_left_m, row.roughness_rms_right_m),
            (None, None)
        );
        // NRMM's roughness of a random road: the mean over the realisations, as the raw
        // one, and a fraction of it (ISO 8608's band reaches 100 m waves).
        let nrmm: Vec<f64> = random
            .realisations
            .iter()
            .map(|p| crate::roughness::nrmm_roughness(&p.left, search.distance))
            .collect();
        assert_eq!(row.roughness_nrmm_m, (nrmm[0] + nrmm[1]) / 2.0);
        assert!((row.roughness_nrmm_in * 0.0254 - row.roughness_nrmm_m).abs() < 1e-15);
        assert!(row.roughness_nrmm_m > 0.0 && row.roughness_nrmm_m < 0.5 * row.roughness_rms_m);
        let sine = RideLimitRoad::new(
            &"sine:amplitude=0.02,wavelength=6".parse().unwrap(),
            3,
            search.distance,
        )
        .unwrap();
        let row = RideLimitRow::new(
            &sine,
            &SpeedLimit {
                exponent: None,
                speed_error: None,
                ..limit
            },
        );
        assert_eq!(
            (row.seeds_used, row.speed_error_kmh, row.exponent),
            (None, None, None)
        );
        assert_eq!(row.realisations, 1);
    }
}
