//! The road under every wheel at once, and the bound on a window of it that lets a
//! contact patch skip what cannot touch.

use super::*;
use crate::math::PortableMath;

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
                    let (s, c) = (wavenumber * d).psin_cos();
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
                p.is_finite().then(|| p.psin_cos())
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
            // Inlined: the call and the shape's dispatch cost as much as the lookup (a
            // fifth of the seed's random-road run went to `height`).
            (
                _,
                Shape::Grid {
                    x0,
                    inv_dx,
                    z,
                    before,
                    after,
                    ..
                },
            ) => grid_height(*x0, *inv_dx, z, (*before, *after), xi),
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

    /// Height \[m, up\] and the road rate per unit speed a point tyre's damper reads under
    /// point `i` ([`RoadProfile::height_and_damper_slope`]): the slope, but on a
    /// half-round's circle the sine of its angle.
    ///
    /// # Panics
    /// If `i` is not below the number of offsets.
    #[inline(always)]
    pub fn height_and_damper_slope(&self, i: usize) -> (f64, f64) {
        match &self.track.profile.shape {
            Shape::Arcs(_) => self
                .track
                .profile
                .height_and_damper_slope(self.x + self.track.offsets[i]),
            _ => self.height_and_slope(i),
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
    pub(super) x0: f64,
    /// 1/dx [1/m]; 0 for a single global bound.
    pub(super) inv_dx: f64,
    /// Bound per grid node (one value for a global bound) \[m\].
    pub(super) max: Arc<[f64]>,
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
pub(super) fn sliding_max(z: &[f64], reach: usize) -> Vec<f64> {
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
