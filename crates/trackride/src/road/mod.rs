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

use crate::math::PortableMath;
mod arcs;
mod bumps;
mod coherence;
mod envelope;
mod generate;
mod hermite;
mod obstacle;
mod segments;
mod spec;
mod track_pair;
mod two_track;
mod wheel_track;

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::error::{short_num, Error, Result};
use crate::solver::Smoothness;

pub(crate) use arcs::Arcs;
use bumps::BumpRow;
pub use coherence::Coherence;
use generate::*;
pub(crate) use hermite::{hermite_cell, Advance, HermiteSource, HermiteTable};
pub use obstacle::{largest_obstacle_height, Obstacle};
pub(crate) use segments::Segment;
pub use spec::{IsoClass, RoadSpec, MAX_OBSTACLES, MAX_ROAD_LENGTH, MAX_TERRAIN_HEIGHT, MAX_TRACK_WIDTH};
pub use track_pair::{Side, TrackPair};
use wheel_track::*;
pub(crate) use wheel_track::{RoadCeiling, TrackPosition, WheelTrack};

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

/// Largest elevation of a measured profile \[m\], above or below its datum.
pub const MAX_ELEVATION: f64 = 1e4;
/// Largest number of grid points a road may allocate (about 512 MiB of f64), so that a
/// typo in the length or dx is refused instead of exhausting memory.
const MAX_GRID_POINTS: usize = 1 << 26;
/// Relative tolerance under which file points count as uniformly spaced.
const UNIFORM_TOLERANCE: f64 = 1e-9;

/// A road height profile z(X) ready for O(1) evaluation.
///
/// X \[m\] forward, z \[m\] up. Built once per run by [`RoadProfile::from_spec`],
/// [`RoadProfile::from_points`] or [`RoadProfile::envelope`], then queried with
/// [`RoadProfile::height`].
#[derive(Debug, Clone, PartialEq)]
pub struct RoadProfile {
    shape: Shape,
    /// Largest X the profile was built for \[m\] (the run's length for a spec, the last
    /// point of a file or tabulated profile).
    length: f64,
}

#[derive(Debug, Clone, PartialEq)]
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
    /// Circular arcs over level ground at 0: z = sqrt(ρ² − (X − c_k)²) − d where that is
    /// ≥ 0 (|X − c_k| ≤ w = sqrt(ρ² − d²)), 0 elsewhere, centres c_k = first + k·spacing
    /// (k < count, spacing ≥ 2w or the arcs overlap and the highest, the nearest centre's,
    /// holds). The half-round obstacle is d = 0, ρ = H; its rigid-disc envelope ρ = H + R,
    /// d = R.
    Arcs(Arcs),
    /// A row of half-sine bumps (one track of a twist course).
    Bumps(BumpRow),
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
    /// Uniform grid of heights and slopes, cubic Hermite in between (C¹): see
    /// [`HermiteTable`]. Shared, and possibly still being filled.
    Hermite(Arc<HermiteTable>),
}

impl RoadProfile {
    /// Builds the profile of `spec`.
    ///
    /// `length_m` \[m\] is the largest X the run will query (front wheel travel + margin);
    /// grid roads (`random`, `iso8608`) are generated over [0, length_m] and hold their
    /// last value beyond it. It must be finite and ≥ 0; analytic kinds do not use it.
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for a parameter out of range (the spec's fields are public,
    /// so they are checked again here), for a bad `length_m` (key `road.length`), for a grid
    /// larger than 2^26 points, for `file:` (key `road`): the library does no I/O, so
    /// the front end must read the CSV and call [`RoadProfile::from_points`], and for a
    /// two-track spec ([`RoadSpec::is_two_track`], key `road`), which has two profiles:
    /// [`TrackPair::from_spec`] builds them.
    pub fn from_spec(spec: &RoadSpec, length_m: f64) -> Result<RoadProfile> {
        if !(length_m.is_finite() && length_m >= 0.0) {
            return Err(Error::invalid(
                "road.length",
                length_m,
                "a finite number >= 0 (m): the largest X the run queries",
            ));
        }
        spec.check()?;
        if spec.is_two_track() {
            return Err(Error::invalid(
                "road",
                spec,
                "a single-profile road here: a two-track spec (left=…;right=…, side=, twist, coherence) needs both tracks, TrackPair::from_spec",
            ));
        }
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
                RoadSpec::HalfRound {
                    height,
                    at,
                    count,
                    spacing,
                } => Shape::Arcs(Arcs::new(height, 0.0, at + height, count, spacing)),
                RoadSpec::Random {
                    rho, sigma, seed, dx, ..
                } => {
                    let n = grid_points(length_m, dx)?;
                    grid_shape(0.0, dx, ou_grid(rho, sigma, seed, dx, n))
                }
                RoadSpec::Iso8608 { class, seed, dx, .. } => {
                    grid_shape(0.0, dx, iso8608_grid(class, seed, dx, length_m)?)
                }
                RoadSpec::Twist { .. } | RoadSpec::TwoTrack { .. } => {
                    unreachable!("two-track specs are refused above")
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
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) with key `road.file.x` for fewer than 2 points, a non-finite
    /// x or x not strictly increasing, and `road.file.z` for a non-finite z or a length
    /// different from x's.
    pub fn from_points(x: &[f64], z: &[f64]) -> Result<RoadProfile> {
        RoadProfile::from_points_keyed(x, z, "road.file.z")
    }

    /// [`RoadProfile::from_points`], a refused z named `z_key`.
    fn from_points_keyed(x: &[f64], z: &[f64], z_key: &str) -> Result<RoadProfile> {
        if x.len() < 2 {
            return Err(Error::invalid(
                "road.file.x",
                format!("{} point(s)", x.len()),
                "at least 2 points",
            ));
        }
        if z.len() != x.len() {
            return Err(Error::invalid(
                z_key,
                format!("{} value(s)", z.len()),
                format!("as many values as x ({})", x.len()),
            ));
        }
        if let Some(bad) = x.iter().find(|v| v.is_nan() || v.abs() > spec::MAX_ROAD_LENGTH) {
            return Err(Error::invalid(
                "road.file.x",
                bad,
                format!("numbers from -{0:e} to {0:e} (m)", spec::MAX_ROAD_LENGTH),
            ));
        }
        // A terrain's elevation, not only its roughness: the vehicle starts on it wherever
        // it lies, so only a height beyond any on Earth is refused.
        if let Some(bad) = z.iter().find(|v| v.is_nan() || v.abs() > MAX_ELEVATION) {
            return Err(Error::invalid(
                z_key,
                bad,
                format!("numbers from -{MAX_ELEVATION:e} to {MAX_ELEVATION:e} (m)"),
            ));
        }
        if let Some(i) = x.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "road.file.x",
                format!(
                    "{} at point {} after {}",
                    short_num(x[i + 1]),
                    i + 1,
                    short_num(x[i])
                ),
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

    /// Largest ground coordinate X \[m\] the profile was built to cover: the length asked of
    /// [`RoadProfile::from_spec`], the last point of a file or tabulated profile. Beyond
    /// it a profile holds its last value (analytic ones go on).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// True for the discrete obstacles (step, ramp, half-sine bump, half-rounds): a few
    /// analytic pieces with edges, kinks or unbounded slopes, over which a contact model
    /// integrates the terrain itself rather than a pre-filtered version of it.
    pub fn is_obstacle_course(&self) -> bool {
        matches!(
            self.shape,
            Shape::Step { .. } | Shape::Ramp { .. } | Shape::Bump { .. } | Shape::Arcs(_) | Shape::Bumps(_)
        )
    }

    /// The profile's discrete obstacle, if it is one of the obstacle kinds
    /// ([`RoadProfile::is_obstacle_course`]): its shape and height.
    pub fn obstacle(&self) -> Option<Obstacle> {
        match &self.shape {
            Shape::Step { height, .. } | Shape::Ramp { height, .. } | Shape::Bump { height, .. } => {
                Some(Obstacle::Rise(height.abs()))
            }
            Shape::Arcs(arcs) if arcs.depth == 0.0 => Some(Obstacle::HalfRound(arcs.radius)),
            Shape::Bumps(row) => Some(Obstacle::Rise(row.height.abs())),
            _ => None,
        }
    }

    /// How smooth z(X) is between its [`RoadProfile::breakpoints`]: analytic for the
    /// built-in analytic kinds, a spline for a Hermite profile (C¹, C² as
    /// the radial tyre's effective ground makes it), rough for grid and file roads, linear
    /// between points.
    pub fn smoothness(&self) -> Smoothness {
        match self.shape {
            Shape::Grid { .. } | Shape::Points { .. } => Smoothness::Rough,
            Shape::Hermite(_) => Smoothness::Spline,
            Shape::Flat
            | Shape::Sine { .. }
            | Shape::Step { .. }
            | Shape::Ramp { .. }
            | Shape::Bump { .. }
            | Shape::Arcs(_)
            | Shape::Bumps(_) => Smoothness::Analytic,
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
                    amplitude * phase.psin()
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
                    height * (PI * (x - at) / length).psin()
                } else {
                    0.0
                }
            }
            Shape::Arcs(arcs) => arcs.height_and_slope(x).0,
            Shape::Bumps(row) => row.height_and_slope(x).0,
            Shape::Grid {
                x0,
                inv_dx,
                z,
                before,
                after,
                ..
            } => grid_height(*x0, *inv_dx, z, (*before, *after), x),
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
            Shape::Hermite(table) => table.at(x).0,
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
                    let (s, c) = phase.psin_cos();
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
                    let (s, c) = (PI * (x - at) / length).psin_cos();
                    (height * s, height * PI / length * c)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::Arcs(arcs) => arcs.height_and_slope(x),
            Shape::Bumps(row) => row.height_and_slope(x),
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
                    // Through u32 for speed, as in `height`.
                    let i = t as u32 as usize;
                    if i >= last {
                        (*after, 0.0)
                    } else {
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
            Shape::Hermite(table) => table.at(x),
        }
    }

    /// Height \[m, up\] and the road rate per unit forward speed [m/m] that a point tyre's
    /// damper reads at `x` \[m\]: the slope dz/dX of [`RoadProfile::height_and_slope`],
    /// except on a half-round's circle, where it is sin α = (X_c − X)/H (tan α = dz/dX),
    /// the rate at which the surface approaches the contact point along its normal. The
    /// two agree to second order in the slope; the circle's slope is infinite at its feet,
    /// where sin α stays bounded (±1: a vertical face met at the speed).
    #[inline]
    pub(crate) fn height_and_damper_slope(&self, x: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Arcs(arcs) if arcs.depth == 0.0 => {
                let u = x - arcs.nearest_centre(x);
                if u.abs() < arcs.half_width {
                    (arcs.rise(u), -u / arcs.radius)
                } else {
                    (0.0, 0.0)
                }
            }
            _ => self.height_and_slope(x),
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
            Shape::Hermite(table) => {
                let (x0, dx) = table.grid();
                Some((x0, x0 + table.len() as f64 * dx))
            }
            Shape::Points { x, .. } => Some((x[0], x[x.len() - 1])),
            _ => None,
        }
    }

    /// X positions \[m\] where the height or its slope jumps, in increasing order, so an
    /// integrator can stop there instead of stepping over them: sine `[0]`, step `[at]`,
    /// ramp and bump `[at, at + length]`, half-rounds each obstacle's two feet (and the
    /// envelope of half-rounds where it leaves the ground, or where two obstacles' arcs
    /// meet), flat and grid or file roads none (their kinks are at every node and too
    /// dense to stop at).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self.shape {
            Shape::Sine { .. } => vec![0.0],
            Shape::Step { at, .. } => vec![at],
            Shape::Ramp { length, at, .. } | Shape::Bump { length, at, .. } => {
                vec![at, at + length]
            }
            Shape::Arcs(arcs) => arcs.breakpoints(),
            Shape::Bumps(row) => row.breakpoints(),
            Shape::Flat | Shape::Grid { .. } | Shape::Points { .. } | Shape::Hermite(_) => vec![],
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

    #[cfg(test)]
    fn grid_values(&self) -> &[f64] {
        match &self.shape {
            Shape::Grid { z, .. } => z,
            _ => panic!("not a grid profile"),
        }
    }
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

/// Height \[m, up\] at ground coordinate `x` \[m\] of a grid road of nodes `z` \[m\] from
/// `x0` \[m\], 1/spacing `inv_dx` \[1/m\]: linear between the nodes, `before` and `after`
/// (heights \[m\]) outside them and for NaN (`before`). [`RoadProfile::height`]'s, and
/// [`TrackPosition::height`]'s, which inlines it under every wheel.
#[inline(always)]
fn grid_height(x0: f64, inv_dx: f64, z: &[f64], (before, after): (f64, f64), x: f64) -> f64 {
    let t = (x - x0) * inv_dx;
    let last = z.len() - 1;
    if t >= 0.0 {
        // The node at or below t, through u32: x86-64 converts f64 to a 32-bit integer in
        // one instruction but to usize (and usize to f64, as a test of t against `last`
        // would) through a branchy sequence (a tenth of a smooth-road run's instructions).
        // The cast saturates, so t past the end gives i ≥ last too; no grid is near 2^32
        // nodes (32 GiB).
        let i = t as u32 as usize;
        if i >= last {
            after
        } else {
            let f = t - i as f64;
            z[i] + f * (z[i + 1] - z[i])
        }
    } else {
        before
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_two_track;
