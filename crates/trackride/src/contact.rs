//! Wheel/track–terrain contact as a continuous radial spring with an equivalent damper
//! (Davis' radial-spring tyre; Dhir & Sankar use it for the wheel/track–terrain contact
//! of tracked vehicles).
//!
//! The springs are spread uniformly in angle over the lower arc |θ| ≤ θ_max of a circle
//! of radius R (the wheel radius plus the track's thickness) whose lowest point is the
//! wheel's height z_w. The terrain's vertical overlap with the circle at the spring's
//! abscissa u = R·sin θ is h(θ) = z(X + u) − z_w − R·(1 − cos θ); on level ground the
//! radial deflection along the spring is exactly h/cos θ, so the spring's vertical force
//! is its radial force times cos θ = k·h. The wheel's vertical force is therefore
//!
//! F = ∫ max(0, k·h(θ) + c·ḣ(θ)) dθ over the arc where h > 0,
//!
//! with k [N/m per rad] and c [N·s/m per rad] the radial stiffness and damping per unit
//! angle, and ḣ = v·dz/dX − ż_w. Each spring is Kelvin–Voigt and never pulls. The
//! horizontal components (rolling resistance, obstacle drag) are left out: the speed is
//! prescribed. A step's face has no slope (as under the point contact, its jump carries no
//! rate), so the springs it passes take its height without a damping impulse.
//!
//! On level ground the integral has the closed form F(s) = 2·k·(R·sin θ_c − (R − s)·θ_c),
//! cos θ_c = 1 − s/R, for a sinkage s: it grows as s^{3/2} for small s, because the patch
//! widens. k is calibrated so that the mean static wheel load gives the point spring's
//! sinkage W/k_t, and c so that the damping about that static patch is c_t.
//!
//! # Exact integration
//! [`RadialContact`] integrates the springs over the terrain at every call
//! (`contact = "radial-exact"`), exactly: the terrain under the arc comes as pieces
//! ([`Piece`]) and each is integrated in closed form or to round-off.
//! - A straight piece z = z₀ + b·u (grid and file roads, steps, ramps, level ground) with
//!   its constant rate: h(θ) = A + R·√(1 + b²)·cos(θ − φ), tan φ = b, so the springs it
//!   touches form one interval of θ with ends in closed form, the damping threshold of a
//!   falling terrain (k·h + c·ḣ > 0 with ḣ < 0) is a shift of A, and ∫h dθ is elementary.
//!   It is evaluated without cancellation down to touchdown (F ∝ θ_c³), so on level ground
//!   the force is F(s) to round-off.
//! - A half-round's circle: the springs it touches end where the two circles intersect
//!   (closed form), and the integral runs over the obstacle's own angle χ
//!   (u = X_c − H·cos χ), in which the integrand, the circle's unbounded slope near its
//!   feet included, is smooth: Gauss–Legendre, adaptive to round-off.
//! - Any other smooth piece (sine, half-sine bump): the contact edges and the damping's
//!   sign changes are located by sampling and bisection, the integral by adaptive
//!   Gauss–Legendre to a relative 1e-13.
//!
//! # The default: the effective ground
//! A run's right-hand side is evaluated some 10⁵ times, so the default `contact = "radial"`
//! does the integral once per road instead ([`effective_ground`]): at each point of a fine
//! grid along the road it finds the wheel height at which the springs carry the mean
//! static load, and the height of the level ground that would give that same height
//! (its *effective ground*, with its slope from the same integral). During the run, the
//! wheel meets that effective ground through the closed-form level-ground characteristic
//! ([`LevelGround`]). The two agree exactly on level ground and at the static load on any
//! terrain; in between the patch is taken to deepen as on level ground (the
//! effective-road-plane idea of tyre enveloping models). The damper's coefficient grows
//! with the patch (c·2θ_c), so it vanishes at touchdown and the force has no jump.

use crate::error::NumericsError;
use crate::error::{Error, Result};
use crate::math::PortableMath;
use std::sync::Arc;

use crate::road::{hermite_cell, HermiteSource, HermiteTable, RoadProfile, Segment};

/// Newton's last step \[m\] when it finds the effective ground's height: the height's
/// resolution, so an effective ground within it of zero is level ground at zero.
pub(crate) const EFFECTIVE_GROUND_TOLERANCE: f64 = 1e-10;

/// The narrowest static contact patch the radial contact accepts, as a fraction of the
/// arc's half-angle (4/1024: the patch of the former discrete contact's finest spring
/// spacing). A tyre stiff enough to sink less is a rigid wheel, which the point contact
/// models (about 3e9 N/m for a 10 kN load on a 0.4 m wheel with a 60° arc).
const NARROWEST_STATIC_PATCH: f64 = 4.0 / 1024.0;

/// Relative accuracy of the adaptive quadrature over curved pieces.
const QUADRATURE_TOLERANCE: f64 = 1e-13;

/// Deepest bisection of the adaptive quadrature (2^12 panels over one piece at most).
const QUADRATURE_DEPTH: u32 = 12;

/// Most samples per curved piece when its contact edges are located (eight per feature
/// of the curve, at least eight).
const CURVE_SAMPLES: usize = 48;

/// Gauss–Legendre nodes and weights on [−1, 1], 10 points (the positive half; the rule is
/// symmetric).
const GAUSS_10: [(f64, f64); 5] = [
    (0.148_874_338_981_631_22, 0.295_524_224_714_752_87),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_35),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982_04),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_14),
];

/// The radial-spring contact of one road wheel (all wheels share it).
#[derive(Debug, Clone, PartialEq)]
pub struct RadialContact {
    /// Contact circle radius R \[m\].
    radius: f64,
    /// Half-angle of the loaded arc θ_max \[rad\].
    arc: f64,
    /// Horizontal reach of the arc ahead of and behind the centre, R·sin θ_max \[m\].
    reach: f64,
    /// Vertical stiffness per unit angle k [N/m per rad].
    stiffness: f64,
    /// Damping per unit angle c [N·s/m per rad].
    damping: f64,
    /// Level-ground sinkage under the calibration load \[m\].
    static_sinkage: f64,
}

/// One piece of the terrain under a wheel's arc, in the wheel's frame: u \[m\] ahead of
/// the wheel centre, heights z \[m\] up, rates dz/dt [m/s] of the terrain at fixed u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// z = z_from + slope·(u − from) over [from, to], moving up at the constant `rate`.
    Line {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// Height at `from` \[m\].
        z_from: f64,
        /// dz/du [m/m].
        slope: f64,
        /// dz/dt [m/s].
        rate: f64,
    },
    /// A half-round's circle z = sqrt(radius² − (u − centre)²) over [from, to] ⊂
    /// [centre − radius, centre + radius], the terrain travelling backwards at `speed`
    /// (so its rate is speed·dz/du).
    Circle {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// The circle's centre, on the ground \[m\].
        centre: f64,
        /// Its radius H \[m\].
        radius: f64,
        /// Forward speed of the wheel over it [m/s].
        speed: f64,
    },
    /// A smooth piece over [from, to], read pointwise with [`ContactTerrain::at`].
    Curve {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// The length of its features \[m\] (a sine's wavelength): the contact edges are
        /// searched with at least eight samples per feature.
        feature: f64,
    },
}

/// Terrain under one wheel, as the contact sees it.
pub trait ContactTerrain {
    /// Height \[m, up\] and vertical rate dz/dt [m/s] of the terrain at `u` \[m\] ahead of
    /// the wheel centre.
    fn at(&self, u: f64) -> (f64, f64);
    /// An upper bound of the terrain height under the whole arc \[m\].
    fn ceiling(&self) -> f64;
    /// The terrain over [lo, hi] \[m\] ahead of the centre as consecutive pieces in
    /// increasing u (see [`Piece`]).
    fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, visit: F);
}

/// Level terrain at height `.0` \[m\] moving up at `.1` [m/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelTerrain(pub f64, pub f64);

impl ContactTerrain for LevelTerrain {
    #[inline]
    fn at(&self, _u: f64) -> (f64, f64) {
        (self.0, self.1)
    }
    #[inline]
    fn ceiling(&self) -> f64 {
        self.0
    }
    #[inline]
    fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, mut visit: F) {
        visit(Piece::Line {
            from: lo,
            to: hi,
            z_from: self.0,
            slope: 0.0,
            rate: self.1,
        });
    }
}

/// The pieces of `road` around a wheel at ground coordinate `x` \[m\] moving forward at
/// `speed` [m/s], over [lo, hi] \[m\] ahead of it: [`RoadProfile::segments`] in the wheel's
/// frame, with the terrain's rates speed·dz/dX.
#[inline]
pub(crate) fn road_pieces<F: FnMut(Piece)>(
    road: &RoadProfile,
    x: f64,
    speed: f64,
    lo: f64,
    hi: f64,
    mut visit: F,
) {
    road.segments(x + lo, x + hi, |s| {
        visit(match s {
            Segment::Line {
                from,
                to,
                z_from,
                slope,
            } => Piece::Line {
                from: from - x,
                to: to - x,
                z_from,
                slope,
                rate: speed * slope,
            },
            Segment::Circle {
                from,
                to,
                centre,
                radius,
            } => Piece::Circle {
                from: from - x,
                to: to - x,
                centre: centre - x,
                radius,
                speed,
            },
            Segment::Curve { from, to, feature } => Piece::Curve {
                from: from - x,
                to: to - x,
                feature,
            },
        })
    });
}

/// What to integrate over the patch.
#[derive(Debug, Clone, Copy)]
enum Integrand {
    /// The force ∫ max(0, k·h + c·ḣ) dθ over h > 0 \[N\].
    Force { k: f64, c: f64 },
    /// The patch integrals ∫ h dθ, ∫ dθ and ∫ ż_r dθ over h > 0.
    Patch,
    /// ∫ h² dθ over h > 0 \[m²·rad\].
    Energy,
}

/// Integrals over a contact patch: the force \[N\] (with [`Integrand::Force`]), ∫h⁺ dθ
/// \[m·rad\], the contact's measure ∫ dθ \[rad\], the integral of the terrain's rate over
/// it \[m/s·rad\] (of its slope when the rate is read at unit speed) and ∫h⁺² dθ \[m²·rad\].
#[derive(Debug, Clone, Copy, Default)]
struct Patch {
    force: f64,
    elastic: f64,
    measure: f64,
    rate: f64,
    energy: f64,
}

impl Patch {
    /// Adds a piece of the patch: its ∫h⁺ dθ \[m·rad\], its measure \[rad\] and the
    /// terrain's rate over it \[m/s\] (constant on a straight piece).
    #[inline]
    fn add_piece(&mut self, elastic: f64, measure: f64, rate: f64) {
        self.elastic += elastic;
        self.measure += measure;
        self.rate += rate * measure;
    }
}

/// sin w − w without cancellation for small w.
#[inline]
fn sin_minus_arg(w: f64) -> f64 {
    if w.abs() < 0.25 {
        let w2 = w * w;
        // −w³/6·(1 − w²/20·(1 − w²/42·(1 − w²/72·(1 − w²/110)))): the next term is below
        // 1e-16 of the sum for |w| < 0.25.
        -w * w2 / 6.0 * (1.0 - w2 / 20.0 * (1.0 - w2 / 42.0 * (1.0 - w2 / 72.0 * (1.0 - w2 / 110.0))))
    } else {
        w.psin() - w
    }
}

/// 10-point Gauss–Legendre rule of `f` over [a, b].
#[inline]
fn gauss<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> f64 {
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for (x, w) in GAUSS_10 {
        s += w * (f(m - r * x) + f(m + r * x));
    }
    r * s
}

/// Adaptive Gauss–Legendre of `f` over [a, b] given `whole`, its rule over [a, b]: halves
/// until the two halves' sum agrees with the whole within `tol` (absolute).
fn adaptive<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let (left, right) = (gauss(f, a, m), gauss(f, m, b));
    let sum = left + right;
    if depth == 0 || (sum - whole).abs() <= tol || !(m > a && m < b) {
        sum
    } else {
        adaptive(f, a, m, left, 0.5 * tol, depth - 1) + adaptive(f, m, b, right, 0.5 * tol, depth - 1)
    }
}

/// ∫ f over [a, b] to [`QUADRATURE_TOLERANCE`] relative (or `floor` absolute).
fn quadrature<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, floor: f64) -> f64 {
    if b <= a || b.is_nan() || a.is_nan() {
        return 0.0;
    }
    let whole = gauss(f, a, b);
    adaptive(
        f,
        a,
        b,
        whole,
        (QUADRATURE_TOLERANCE * whole.abs()).max(floor),
        QUADRATURE_DEPTH,
    )
}

/// A root of `f` in [a, b], where f(a) and f(b) differ in sign (`fa` = f(a)), by the
/// Illinois variant of regula falsi (superlinear, the bracket kept), to round-off.
fn bisect<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, fa: f64) -> f64 {
    let (mut a, mut b, mut fa) = (a, b, fa);
    let mut fb = f(b);
    if (fa > 0.0) == (fb > 0.0) {
        return 0.5 * (a + b);
    }
    let mut side = 0;
    let mut last = a;
    for _ in 0..100 {
        let mut c = (a * fb - b * fa) / (fb - fa);
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        if !(c > lo && c < hi) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if (fc > 0.0) == (fa > 0.0) {
            (a, fa) = (c, fc);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb) = (c, fc);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        let scale = 1e-15 * (1.0 + c.abs());
        if (b - a).abs() <= scale || (c - last).abs() <= scale {
            return c;
        }
        last = c;
    }
    0.5 * (a + b)
}

/// The maximum of `f` on [a, b] by golden sections: (argument, value).
fn golden_max<F: Fn(f64) -> f64>(f: &F, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
        if (b - a).partial_cmp(&(1e-15 * (a.abs() + b.abs()))) != Some(std::cmp::Ordering::Greater) {
            break;
        }
    }
    if fc > fd {
        (c, fc)
    } else {
        (d, fd)
    }
}

/// Up to [`Intervals::CAPACITY`] parameter intervals, kept off the heap: the right-hand
/// side allocates nothing. Beyond the capacity the last interval is widened to cover the
/// next (the integrands are masked, so a gap inside one adds nothing).
#[derive(Debug, Clone, Copy)]
struct Intervals {
    parts: [(f64, f64); Intervals::CAPACITY],
    len: usize,
}

impl Intervals {
    const CAPACITY: usize = 32;

    fn new() -> Intervals {
        Intervals {
            parts: [(0.0, 0.0); Intervals::CAPACITY],
            len: 0,
        }
    }

    fn push(&mut self, part: (f64, f64)) {
        if self.len < Intervals::CAPACITY {
            self.parts[self.len] = part;
            self.len += 1;
        } else {
            self.parts[self.len - 1].1 = part.1;
        }
    }

    fn last(&self) -> Option<&(f64, f64)> {
        self.as_slice().last()
    }

    fn as_slice(&self) -> &[(f64, f64)] {
        &self.parts[..self.len]
    }
}

/// The sub-intervals of [a, b] where `f` > 0, from `samples` + 1 equally spaced samples:
/// sign changes are bisected to the last bit, and a sampled local maximum that is not
/// positive is searched (golden sections) for a positive peak between its neighbours, so
/// that a patch that has only just touched is not missed. Appends to `out`.
fn positive_parts<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, samples: usize, out: &mut Intervals) {
    let n = samples.clamp(2, CURVE_SAMPLES);
    let t = |j: usize| {
        if j == n {
            b
        } else {
            a + (b - a) * j as f64 / n as f64
        }
    };
    let mut values = [0.0; CURVE_SAMPLES + 1];
    for (j, v) in values.iter_mut().enumerate().take(n + 1) {
        *v = f(t(j));
    }
    let mut start: Option<f64> = (values[0] > 0.0).then_some(a);
    for j in 0..n {
        let (fa, fb) = (values[j], values[j + 1]);
        if (fa > 0.0) != (fb > 0.0) {
            let root = bisect(f, t(j), t(j + 1), fa);
            match start.take() {
                Some(s) => out.push((s, root)),
                None => start = Some(root),
            }
        } else if fa <= 0.0 && fb <= 0.0 {
            // A positive lens between two samples that are both outside: look around
            // each sampled local maximum.
            let left = if j > 0 { values[j - 1] } else { f64::NEG_INFINITY };
            if j > 0 && fa >= left && fa >= fb {
                let (lo, hi) = (t(j - 1), t(j + 1));
                let (peak, top) = golden_max(f, lo, hi);
                if top > 0.0 {
                    let enter = bisect(f, peak, lo, top);
                    let leave = bisect(f, peak, hi, top);
                    // Keep the parts in order: the lens lies in (t(j−1), t(j+1)).
                    if let Some(&(_, last_end)) = out.last() {
                        if enter < last_end {
                            continue;
                        }
                    }
                    out.push((enter, leave));
                }
            }
        }
    }
    if let Some(s) = start {
        out.push((s, b));
    }
}

/// One point of a curved piece in its own parameter t: the overlap h \[m\], the Jacobian
/// J = dθ/dt, and the products ḣ·J and ż_r·J (ż_r the terrain's rate), finite even where
/// the terrain's slope is not.
#[derive(Debug, Clone, Copy)]
struct Sample {
    h: f64,
    jacobian: f64,
    overlap_rate_j: f64,
    terrain_rate_j: f64,
}

impl RadialContact {
    /// True if every parameter of `other` has the same bits as this one's: the same
    /// contact to the last bit, as a cache of its results needs (`==` takes 0.0 for −0.0).
    pub(crate) fn same_bits(&self, other: &RadialContact) -> bool {
        let bits = |c: &RadialContact| {
            [c.radius, c.arc, c.reach, c.stiffness, c.damping, c.static_sinkage].map(f64::to_bits)
        };
        bits(self) == bits(other)
    }

    /// The contact calibrated against a point spring: under `static_load` \[N\] its sinkage
    /// on level ground equals static_load / `tire_stiffness` [N/m], and its damping
    /// about that static patch is `tire_damping` [N·s/m].
    ///
    /// `radius` \[m\] is the contact circle's (wheel plus track thickness), `arc` \[rad\] the
    /// half-angle of the loaded lower arc.
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) with key `road_wheels.contact_arc` when the static contact
    /// patch would reach beyond the arc (the arc would carry the static load at its very
    /// edge), and with key `road_wheels.tire_stiffness` when the static sinkage is not below
    /// half the radius or the static patch is narrower than 1/256 of the arc.
    pub fn calibrated(
        radius: f64,
        arc: f64,
        tire_stiffness: f64,
        tire_damping: f64,
        static_load: f64,
    ) -> Result<RadialContact> {
        let sinkage = static_load / tire_stiffness;
        if !(sinkage > 0.0 && sinkage < 0.5 * radius) {
            let short = crate::error::short_num;
            return Err(Error::invalid(
                "road_wheels.tire_stiffness",
                short(tire_stiffness),
                format!(
                    "a tyre that carries the mean wheel load of {} N: it sinks {} m, beyond half \
                     the contact radius of {} m",
                    short(static_load),
                    short(sinkage),
                    short(radius)
                ),
            ));
        }
        let static_angle = 2.0 * (0.5 * sinkage / radius).sqrt().pasin();
        if static_angle >= 0.9 * arc {
            return Err(Error::invalid(
                "road_wheels.contact_arc",
                format!("{:.4}", arc.to_degrees()),
                format!(
                    "a half-angle above {:.3} deg: the static contact patch must lie inside the arc",
                    static_angle.to_degrees() / 0.9
                ),
            ));
        }
        if static_angle
            .partial_cmp(&(NARROWEST_STATIC_PATCH * arc))
            .is_none_or(|o| o == std::cmp::Ordering::Less)
        {
            // The stiffest tyre whose static patch is still that wide: its sinkage gives
            // cos θ_c = 1 − s/R.
            let narrowest = NARROWEST_STATIC_PATCH * arc;
            let stiffest = static_load / (radius * (1.0 - narrowest.pcos()));
            let short = crate::error::short_num;
            return Err(Error::invalid(
                "road_wheels.tire_stiffness",
                short(tire_stiffness),
                format!(
                    "at most {} N/m under radial contact for the mean wheel load of {} N: a stiffer \
                     tyre's static patch is too narrow for the radial springs (use contact = \"point\" \
                     for a rigid wheel)",
                    short(stiffest),
                    short(static_load)
                ),
            ));
        }
        let mut contact = RadialContact {
            radius,
            arc,
            reach: radius * arc.psin(),
            stiffness: 1.0,
            damping: 0.0,
            static_sinkage: sinkage,
        };
        let level = contact.integrate(-sinkage, 0.0, &LevelTerrain(0.0, 0.0), Integrand::Patch);
        contact.stiffness = static_load / level.elastic;
        contact.damping = tire_damping / level.measure;
        Ok(contact)
    }

    #[cfg(test)]
    /// Contact circle radius \[m\].
    pub fn radius(&self) -> f64 {
        self.radius
    }

    #[cfg(test)]
    /// Half-angle of the loaded arc \[rad\].
    pub fn arc(&self) -> f64 {
        self.arc
    }

    #[cfg(test)]
    /// Vertical stiffness per unit angle k [N/m per rad].
    pub fn stiffness_per_rad(&self) -> f64 {
        self.stiffness
    }

    #[cfg(test)]
    /// Damping per unit angle c [N·s/m per rad].
    pub fn damping_per_rad(&self) -> f64 {
        self.damping
    }

    /// The largest vertical stiffness [N/m] and damping [N·s/m] the contact can reach,
    /// with the whole arc in contact (on level ground, dF/ds = 2·k·θ_c).
    pub fn largest_rates(&self) -> (f64, f64) {
        (2.0 * self.stiffness * self.arc, 2.0 * self.damping * self.arc)
    }

    /// Largest horizontal reach of the arc ahead of and behind the centre \[m\].
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Vertical contact force \[N\], ≥ 0, on a wheel whose lowest point is at `z_w` \[m\]
    /// moving up at `v_w` [m/s], over `terrain`.
    #[inline]
    pub fn force<T: ContactTerrain>(&self, z_w: f64, v_w: f64, terrain: &T) -> f64 {
        let what = Integrand::Force {
            k: self.stiffness,
            c: self.damping,
        };
        self.integrate(z_w, v_w, terrain, what).force
    }

    /// Elastic energy stored in the springs \[J\]: ½·k·∫ h⁺² dθ, so that −dV/dz_w is the
    /// undamped force.
    pub fn potential_energy<T: ContactTerrain>(&self, z_w: f64, terrain: &T) -> f64 {
        0.5 * self.stiffness * self.integrate(z_w, 0.0, terrain, Integrand::Energy).energy
    }

    /// The patch integrals over `terrain` (whose rates are read as slopes dz/dX: unit
    /// speed) for a wheel at `z_w` \[m\].
    fn patch<T: ContactTerrain>(&self, z_w: f64, terrain: &T) -> Patch {
        self.integrate(z_w, 0.0, terrain, Integrand::Patch)
    }

    /// [`RadialContact::patch`] with the pieces' angles remembered in `memo` from one
    /// call to the next (Newton's iterations at one X integrate over the same pieces).
    fn patch_remembered<T: ContactTerrain>(&self, z_w: f64, terrain: &T, memo: &mut PieceMemo) -> Patch {
        self.integrate_with(z_w, 0.0, terrain, Integrand::Patch, memo)
    }

    /// The integrals of `what` over the springs in contact, piece by piece.
    #[inline]
    fn integrate<T: ContactTerrain>(&self, z_w: f64, v_w: f64, terrain: &T, what: Integrand) -> Patch {
        self.integrate_with(z_w, v_w, terrain, what, &mut FreshAngles)
    }

    /// [`RadialContact::integrate`], the lines' angles from `angles`.
    #[inline]
    fn integrate_with<T: ContactTerrain, A: PieceAngles>(
        &self,
        z_w: f64,
        v_w: f64,
        terrain: &T,
        what: Integrand,
        angles: &mut A,
    ) -> Patch {
        angles.restart();
        let mut sum = Patch::default();
        let depth = terrain.ceiling() - z_w;
        if depth.is_nan() || depth <= 0.0 {
            return sum;
        }
        // Only where the arc is below the terrain's bound can a spring touch:
        // R − sqrt(R² − u²) < depth.
        let r = self.radius;
        let window = if depth < r {
            (depth * (2.0 * r - depth)).sqrt().min(self.reach)
        } else {
            self.reach
        };
        terrain.pieces(-window, window, |piece| match piece {
            Piece::Line {
                from,
                to,
                z_from,
                slope,
                rate,
            } => self.line(
                from,
                to,
                z_from - slope * from,
                slope,
                rate,
                z_w,
                v_w,
                what,
                &mut sum,
                angles,
            ),
            Piece::Circle {
                from,
                to,
                centre,
                radius,
                speed,
            } => self.circle(from, to, centre, radius, speed, z_w, v_w, what, &mut sum),
            Piece::Curve { from, to, feature } => {
                self.curve(from, to, feature, terrain, z_w, v_w, what, &mut sum)
            }
        });
        sum
    }

    /// The angle θ = asin(u/R) of the spring at abscissa `u` \[m\], clamped to the arc.
    #[inline]
    fn angle(&self, u: f64) -> f64 {
        (u / self.radius)
            .clamp(-1.0, 1.0)
            .pasin()
            .clamp(-self.arc, self.arc)
    }

    /// A straight piece z = z0 + b·u over [from, to] \[m\] (z0 \[m\] its height at u = 0)
    /// rising at `rate` [m/s], in closed form. With ψ = θ − φ (tan φ = b) and
    /// ρ = R·√(1 + b²), h − τ = ρ·(cos ψ − cos β) where 1 − cos β = D/ρ and D the largest
    /// overlap above the threshold τ, so the patch is |ψ| < β and its integral
    /// ρ·∫(cos ψ − cos β) dψ = 2ρ·(cos m·(sin w − w) + w·2·sin((β − m)/2)·sin((β + m)/2))
    /// over ψ ∈ [m − w, m + w]: no cancellation, however small the patch.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn line(
        &self,
        from: f64,
        to: f64,
        z0: f64,
        b: f64,
        rate: f64,
        z_w: f64,
        v_w: f64,
        what: Integrand,
        sum: &mut Patch,
        angles: &mut impl PieceAngles,
    ) {
        let piece = angles.next_piece();
        let r = self.radius;
        let q = rate - v_w;
        // A falling overlap's damping lowers the density: the springs push only where
        // k·h + c·ḣ > 0, that is h > τ.
        let (tau, push) = match what {
            Integrand::Force { k, c } => {
                let cq = c * q;
                if cq < 0.0 {
                    (-cq / k, 0.0)
                } else {
                    (0.0, cq)
                }
            }
            _ => (0.0, 0.0),
        };
        let root = (1.0 + b * b).sqrt();
        let rho = r * root;
        // D = z0 − z_w − τ − R + ρ, with ρ − R = R·b²/(√(1 + b²) + 1).
        let d = (z0 - z_w - tau) + r * b * b / (root + 1.0);
        if d <= 0.0 || d.is_nan() {
            return;
        }
        let (ta, tb) = angles.ends(self, piece, from, to);
        if tb <= ta || tb.is_nan() || ta.is_nan() {
            return;
        }
        if !matches!(what, Integrand::Energy) {
            // A piece in contact throughout (h − τ well above zero at both ends; h is
            // concave in θ) in the plain form, without the slope's or the patch's edge
            // angle: ∫(h − τ) dθ = (z0 − z_w − τ)·Δθ + ((u_b − u_a) − R·Δθ)
            // + b·(R·cos θ_a − R·cos θ_b), accurate to 1e-12 relative while the overlap
            // exceeds R/1000. Most pieces under a patch are such pieces: in its Newton
            // iterations the default run's effective ground costs a fifth less with it.
            let (ua, ub) = (from.max(-self.reach), to.min(self.reach));
            let (ca, cb) = (((r - ua) * (r + ua)).sqrt(), ((r - ub) * (r + ub)).sqrt());
            let base = z0 - z_w - tau;
            let (ha, hb) = (
                base + b * ua - ua * ua / (r + ca),
                base + b * ub - ub * ub / (r + cb),
            );
            if ha > 1e-3 * r && hb > 1e-3 * r {
                let dt = tb - ta;
                let integral = base * dt + ((ub - ua) - r * dt) + b * (ca - cb);
                match what {
                    Integrand::Force { k, .. } => sum.force += k * integral + push * dt,
                    _ => sum.add_piece(integral, dt, rate),
                }
                return;
            }
        }
        let phi = angles.slope_angle(piece, b);
        let (lo, hi) = (ta - phi, tb - phi);
        let (p1, p2, beta) = if d >= 2.0 * rho {
            (lo, hi, std::f64::consts::PI)
        } else {
            let beta = 2.0 * (0.5 * d / rho).sqrt().pasin();
            (lo.max(-beta), hi.min(beta), beta)
        };
        if p2 <= p1 || p2.is_nan() || p1.is_nan() {
            return;
        }
        let (m, w) = (0.5 * (p1 + p2), 0.5 * (p2 - p1));
        let cos_beta = 1.0 - d / rho;
        // ∫(cos ψ − cos β) dψ over the interval.
        let integral = if d >= 2.0 * rho {
            2.0 * (m.pcos() * w.psin() - w * cos_beta)
        } else {
            let gap = 2.0 * (0.5 * (beta - m)).psin() * (0.5 * (beta + m)).psin();
            (2.0 * (m.pcos() * sin_minus_arg(w) + w * gap)).max(0.0)
        };
        let measure = p2 - p1;
        match what {
            Integrand::Force { k, .. } => sum.force += k * rho * integral + push * measure,
            Integrand::Patch => sum.add_piece(rho * integral, measure, rate),
            Integrand::Energy => {
                // ρ²·∫(cos ψ − cos β)² dψ, the difference of cosines as a product.
                let f = |psi: f64| {
                    let g = if d >= 2.0 * rho {
                        psi.pcos() - cos_beta
                    } else {
                        2.0 * (0.5 * (beta - psi)).psin() * (0.5 * (beta + psi)).psin()
                    };
                    g * g
                };
                sum.energy += rho * rho * quadrature(&f, p1, p2, 0.0);
            }
        }
    }

    /// A half-round's circle of radius `h_c` \[m\] centred on the ground at `centre` \[m\]
    /// over [from, to] \[m\], the wheel at `speed` [m/s] over it. Integrated in the circle's
    /// own angle χ (u = centre − H·cos χ, z = H·sin χ): dθ = H·sin χ/(R·cos θ)·dχ, and the
    /// terrain's rate speed·cot χ times it is smooth at the feet. The contact edges are the
    /// circles' intersections, in closed form.
    #[allow(clippy::too_many_arguments)]
    fn circle(
        &self,
        from: f64,
        to: f64,
        centre: f64,
        h_c: f64,
        speed: f64,
        z_w: f64,
        v_w: f64,
        what: Integrand,
        sum: &mut Patch,
    ) {
        let r = self.radius;
        let chi = |u: f64| ((centre - u) / h_c).clamp(-1.0, 1.0).pacos();
        let (lo, hi) = (chi(from.max(-self.reach)), chi(to.min(self.reach)));
        if hi <= lo || hi.is_nan() || lo.is_nan() {
            return;
        }
        let sample = |t: f64| {
            let (s, c) = t.psin_cos();
            let u = centre - h_c * c;
            // R·cos θ, kept off zero at a 90° arc's very end.
            let rc = ((r - u) * (r + u)).max(1e-300).sqrt();
            let z = h_c * s;
            let jacobian = h_c * s / rc;
            // h = z − z_w − (R − R·cos θ), R − R·cos θ = u²/(R + R·cos θ).
            let h = z - z_w - u * u / (r + rc);
            let terrain_rate_j = speed * h_c * c / rc;
            Sample {
                h,
                jacobian,
                overlap_rate_j: terrain_rate_j - v_w * jacobian,
                terrain_rate_j,
            }
        };
        // The intersections of the wheel's circle (centre (0, z_w + R), radius R) with the
        // obstacle's (centre (centre, 0), radius H) bound the contact.
        let mut cuts = [lo, hi, hi, hi];
        let mut n = 2;
        let zc = z_w + r;
        let dist = centre.phypot(zc);
        if dist < r + h_c && dist > (r - h_c).abs() {
            let a = (r * r - h_c * h_c + dist * dist) / (2.0 * dist);
            let half = ((r - a) * (r + a)).max(0.0).sqrt();
            let (ex, ey) = (centre / dist, -zc / dist);
            for side in [-1.0, 1.0] {
                let (x, y) = (a * ex - side * half * ey, zc + a * ey + side * half * ex);
                // On the obstacle's upper half and the wheel's lower half.
                if y >= -1e-12 * h_c && y <= zc {
                    let t = y.max(0.0).patan2(centre - x);
                    if t > lo && t < hi {
                        cuts[n] = t;
                        n += 1;
                    }
                }
            }
        }
        let cuts = &mut cuts[..n];
        cuts.sort_by(f64::total_cmp);
        let mut parts = Intervals::new();
        for pair in cuts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if b > a && sample(0.5 * (a + b)).h > 0.0 {
                parts.push((a, b));
            }
        }
        self.curved_parts(&sample, parts.as_slice(), what, sum);
    }

    /// Any other smooth piece over [from, to] \[m\], integrated in θ with the contact edges
    /// located by sampling.
    #[allow(clippy::too_many_arguments)]
    fn curve<T: ContactTerrain>(
        &self,
        from: f64,
        to: f64,
        feature: f64,
        terrain: &T,
        z_w: f64,
        v_w: f64,
        what: Integrand,
        sum: &mut Patch,
    ) {
        let r = self.radius;
        let (lo, hi) = (self.angle(from), self.angle(to));
        if hi <= lo || hi.is_nan() || lo.is_nan() {
            return;
        }
        let sample = |t: f64| {
            let (z, rate) = terrain.at(r * t.psin());
            let lift = 2.0 * r * (0.5 * t).psin().powi(2);
            Sample {
                h: z - z_w - lift,
                jacobian: 1.0,
                overlap_rate_j: rate - v_w,
                terrain_rate_j: rate,
            }
        };
        let mut parts = Intervals::new();
        let samples = (8.0 * (to - from) / feature).ceil();
        let samples = if samples.is_nan() {
            CURVE_SAMPLES
        } else {
            samples.clamp(8.0, CURVE_SAMPLES as f64) as usize
        };
        positive_parts(&|t| sample(t).h, lo, hi, samples, &mut parts);
        self.curved_parts(&sample, parts.as_slice(), what, sum);
    }

    /// The integrals over the contact `parts` (parameter intervals where h > 0) of a curved
    /// piece given pointwise by `sample`; the force's density is split where the damping
    /// makes it change sign.
    fn curved_parts<S: Fn(f64) -> Sample>(
        &self,
        sample: &S,
        parts: &[(f64, f64)],
        what: Integrand,
        sum: &mut Patch,
    ) {
        let r = self.radius;
        for &(a, b) in parts {
            match what {
                Integrand::Force { k, c } => {
                    let density = |t: f64| {
                        let p = sample(t);
                        if p.h > 0.0 {
                            k * p.h * p.jacobian + c * p.overlap_rate_j
                        } else {
                            0.0
                        }
                    };
                    let floor = 1e-15 * k * r * r;
                    if c == 0.0 {
                        sum.force += quadrature(&|t| density(t).max(0.0), a, b, floor);
                    } else {
                        let mut pushing = Intervals::new();
                        positive_parts(&density, a, b, 8, &mut pushing);
                        for &(p, q) in pushing.as_slice() {
                            sum.force += quadrature(&|t| density(t).max(0.0), p, q, floor);
                        }
                    }
                }
                Integrand::Patch => {
                    let masked = |t: f64, pick: fn(&Sample) -> f64| {
                        let p = sample(t);
                        if p.h > 0.0 {
                            pick(&p)
                        } else {
                            0.0
                        }
                    };
                    sum.elastic += quadrature(&|t| masked(t, |p| p.h * p.jacobian), a, b, 1e-15 * r * r);
                    sum.measure += quadrature(&|t| masked(t, |p| p.jacobian), a, b, 1e-15);
                    sum.rate += quadrature(&|t| masked(t, |p| p.terrain_rate_j), a, b, 1e-15);
                }
                Integrand::Energy => {
                    let f = |t: f64| {
                        let p = sample(t);
                        p.h.max(0.0).powi(2) * p.jacobian
                    };
                    sum.energy += quadrature(&f, a, b, 1e-15 * r * r * r);
                }
            }
        }
    }
}
/// The radial-spring contact on level ground, in closed form: the characteristic a wheel
/// meets on its effective ground (see the module doc).
///
/// At sinkage s the patch's half-angle is θ_c = acos(1 − s/R) (at most the arc's θ_max),
/// the force F(s) = 2·k·(R·sin θ_c − (R − s)·θ_c) and the damping coefficient
/// C(s) = 2·c·θ_c [N·s/m], with k and c calibrated so that F(W/k_t) = W for the mean
/// static load W and C there is the tyre damping. Tabulated against √s, in which both are
/// smooth down to touchdown, as cubic segments.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelGround {
    radius: f64,
    arc: f64,
    stiffness: f64,
    damping: f64,
    /// Sinkage at which the patch reaches the arc's ends \[m\].
    full_sinkage: f64,
    /// Intervals per unit √s [1/√m].
    inv_step: f64,
    /// Per interval, cubic coefficients in the local coordinate u ∈ [0, 1] of F \[N\] and
    /// C [N·s/m].
    segments: Vec<[f64; 8]>,
    /// Sinkage from which the table in s takes over \[m\]: away from touchdown F and C are
    /// smooth in s itself, and a lookup needs no square root.
    deep: f64,
    /// Intervals per metre of sinkage in the table in s [1/m].
    inv_deep_step: f64,
    /// The same cubic coefficients, on the table in s.
    deep_segments: Vec<[f64; 8]>,
}

/// Intervals of the level-ground table in √s.
const LEVEL_GROUND_INTERVALS: usize = 256;

/// Intervals of the level-ground table in s, from an eighth of √s's range to its end.
const DEEP_INTERVALS: usize = 2048;

impl LevelGround {
    /// The characteristic of a contact circle of `radius` \[m\] and arc half-angle `arc`
    /// \[rad\], calibrated as [`RadialContact::calibrated`] is.
    ///
    /// # Errors
    /// As [`RadialContact::calibrated`].
    pub fn calibrated(
        radius: f64,
        arc: f64,
        tire_stiffness: f64,
        tire_damping: f64,
        static_load: f64,
    ) -> Result<LevelGround> {
        // The same checks and messages as the discrete contact's.
        RadialContact::calibrated(radius, arc, tire_stiffness, tire_damping, static_load)?;
        let sinkage = static_load / tire_stiffness;
        let angle = (1.0 - sinkage / radius).pacos();
        let stiffness = static_load / (2.0 * (radius * angle.psin() - (radius - sinkage) * angle));
        let damping = tire_damping / (2.0 * angle);
        let full_sinkage = radius * (1.0 - arc.pcos());
        let top = full_sinkage.sqrt();
        let step = top / LEVEL_GROUND_INTERVALS as f64;
        let mut g = LevelGround {
            radius,
            arc,
            stiffness,
            damping,
            full_sinkage,
            inv_step: 1.0 / step,
            segments: Vec::with_capacity(LEVEL_GROUND_INTERVALS),
            deep: (top / 8.0).powi(2),
            inv_deep_step: 0.0,
            deep_segments: Vec::with_capacity(DEEP_INTERVALS),
        };
        // Values and derivatives with respect to σ = √s at the nodes.
        let node = |sigma: f64| -> (f64, f64, f64, f64) {
            let s = sigma * sigma;
            let theta = (1.0 - s / radius).clamp(-1.0, 1.0).pacos();
            let f = 2.0 * stiffness * (radius * theta.psin() - (radius - s) * theta);
            let c = 2.0 * damping * theta;
            let df = 2.0 * stiffness * theta * 2.0 * sigma;
            // dθ/dσ = 2σ/(R·sin θ), whose limit at σ = 0 is √(2/R).
            let dtheta = if sigma > 0.0 {
                2.0 * sigma / (radius * theta.psin())
            } else {
                (2.0 / radius).sqrt()
            };
            (f, df, c, 2.0 * damping * dtheta)
        };
        for i in 0..LEVEL_GROUND_INTERVALS {
            let (a, b) = (node(i as f64 * step), node((i + 1) as f64 * step));
            let cubic = |y0: f64, d0: f64, y1: f64, d1: f64| {
                let (m0, m1) = (d0 * step, d1 * step);
                [y0, m0, 3.0 * (y1 - y0) - 2.0 * m0 - m1, 2.0 * (y0 - y1) + m0 + m1]
            };
            let f = cubic(a.0, a.1, b.0, b.1);
            let c = cubic(a.2, a.3, b.2, b.3);
            g.segments.push([f[0], f[1], f[2], f[3], c[0], c[1], c[2], c[3]]);
        }
        // Derivatives with respect to s: dF/ds = 2kθ, dC/ds = 2c/(R·sin θ).
        let deep_step = (full_sinkage - g.deep) / DEEP_INTERVALS as f64;
        g.inv_deep_step = 1.0 / deep_step;
        let node = |s: f64| -> (f64, f64, f64, f64) {
            let theta = (1.0 - s / radius).clamp(-1.0, 1.0).pacos();
            (
                2.0 * stiffness * (radius * theta.psin() - (radius - s) * theta),
                2.0 * stiffness * theta,
                2.0 * damping * theta,
                2.0 * damping / (radius * theta.psin()),
            )
        };
        for i in 0..DEEP_INTERVALS {
            let (a, b) = (
                node(g.deep + i as f64 * deep_step),
                node(g.deep + (i + 1) as f64 * deep_step),
            );
            let cubic = |y0: f64, d0: f64, y1: f64, d1: f64| {
                let (m0, m1) = (d0 * deep_step, d1 * deep_step);
                [y0, m0, 3.0 * (y1 - y0) - 2.0 * m0 - m1, 2.0 * (y0 - y1) + m0 + m1]
            };
            let f = cubic(a.0, a.1, b.0, b.1);
            let c = cubic(a.2, a.3, b.2, b.3);
            g.deep_segments
                .push([f[0], f[1], f[2], f[3], c[0], c[1], c[2], c[3]]);
        }
        Ok(g)
    }

    /// Elastic force F \[N\] and damping coefficient C [N·s/m] at sinkage `s` \[m\] > 0.
    #[inline]
    pub fn force_and_damping(&self, s: f64) -> (f64, f64) {
        let cubics = |c: &[f64; 8], u: f64| {
            (
                c[0] + u * (c[1] + u * (c[2] + u * c[3])),
                c[4] + u * (c[5] + u * (c[6] + u * c[7])),
            )
        };
        if s >= self.deep && s < self.full_sinkage {
            let t = (s - self.deep) * self.inv_deep_step;
            let i = (t as u32 as usize).min(DEEP_INTERVALS - 1);
            cubics(&self.deep_segments[i], t - i as f64)
        } else if s < self.full_sinkage {
            let t = s.sqrt() * self.inv_step;
            let i = (t as u32 as usize).min(LEVEL_GROUND_INTERVALS - 1);
            cubics(&self.segments[i], t - i as f64)
        } else {
            // The whole arc in contact: the force grows linearly.
            let (r, a) = (self.radius, self.arc);
            (
                2.0 * self.stiffness * (r * a.psin() - (r - s) * a),
                2.0 * self.damping * a,
            )
        }
    }

    /// The largest vertical stiffness [N/m] and damping [N·s/m] the contact can reach,
    /// with the whole arc in contact: 2·k·θ_max and 2·c·θ_max.
    pub fn largest_rates(&self) -> (f64, f64) {
        (2.0 * self.stiffness * self.arc, 2.0 * self.damping * self.arc)
    }

    /// Contact force \[N\], ≥ 0, at compression `p` \[m\] (ground above the wheel's lowest
    /// point) growing at `rate` [m/s]: Kelvin–Voigt, never pulling.
    #[inline]
    pub fn force(&self, p: f64, rate: f64) -> f64 {
        if p > 0.0 {
            let (f, c) = self.force_and_damping(p);
            (f + c * rate).max(0.0)
        } else {
            0.0
        }
    }

    /// Elastic energy stored at compression `p` \[m\] \[J\]: the integral of F, by Gauss–
    /// Legendre quadrature in √s (exact to round-off for the smooth integrand).
    pub fn potential_energy(&self, p: f64) -> f64 {
        if p <= 0.0 {
            return 0.0;
        }
        // ∫₀^p F(s) ds = ∫₀^√p F(σ²)·2σ dσ, split at the table's intervals.
        const NODES: [(f64, f64); 3] = [
            (-0.774_596_669_241_483_4, 5.0 / 9.0),
            (0.0, 8.0 / 9.0),
            (0.774_596_669_241_483_4, 5.0 / 9.0),
        ];
        let top = p.sqrt();
        let pieces = ((top * self.inv_step).ceil() as usize).max(1);
        let h = top / pieces as f64;
        let mut e = 0.0;
        for k in 0..pieces {
            let mid = (k as f64 + 0.5) * h;
            for (x, w) in NODES {
                let sigma = mid + 0.5 * h * x;
                e += 0.5 * h * w * self.force_and_damping(sigma * sigma).0 * 2.0 * sigma;
            }
        }
        e
    }
}

/// The effective ground of `road` for the radial contact `contact` carrying its
/// calibration load: heights and slopes at X = x_start + k·dx (k = 0.. up to x_end),
/// as a C² profile (the cubic spline through them, solved in stretches of 128 points over
/// 32 more either side: the whole spline to rounding), solved on every core. At each X
/// it is w = z* + s0, where z* is the wheel height at which the springs carry
/// `static_load` over the terrain around X, and s0 the level-ground sinkage under that
/// load (`x_start`, `x_end`, `dx` in m); its
/// slope is dz*/dX = −(∂F/∂X)/(∂F/∂z), the contact-weighted mean slope of the terrain
/// under the patch. The springs are integrated exactly, as [`RadialContact::force`] does
/// (grid and file roads linear between their points).
///
/// # Errors
/// [`Error::Numerics`](crate::Error::Numerics) if the load cannot be carried anywhere (it always can: the springs
/// stiffen without bound).
pub fn effective_ground(
    contact: &RadialContact,
    road: &RoadProfile,
    x_start: f64,
    x_end: f64,
    dx: f64,
) -> Result<RoadProfile> {
    let ground = effective_ground_on_demand(contact, road, x_start, x_end, dx);
    if let Some(table) = ground.hermite_table() {
        table.complete(crate::math::cores())?;
    }
    Ok(ground)
}

/// [`effective_ground`] with none of its points solved yet: each stretch is solved when
/// a reader first reaches it, or when a thread with time to spare advances the table
/// (see [`HermiteTable`]). The same profile to the bit, however it is filled. An error
/// of [`effective_ground`] shows as NaN heights from where it arose on, and is the
/// table's [`HermiteTable::failure`].
pub(crate) fn effective_ground_on_demand(
    contact: &RadialContact,
    road: &RoadProfile,
    x_start: f64,
    x_end: f64,
    dx: f64,
) -> RoadProfile {
    if road.is_flat() {
        return road.clone();
    }
    let source = GroundSource::new(contact, road, x_start, x_end, dx);
    let cells = source.n - 1;
    RoadProfile::from_table(Arc::new(HermiteTable::filled_by(
        x_start,
        dx,
        cells,
        Box::new(source),
    )))
}

/// Where [`RadialContact::line`] gets a piece's angles: the ends' θ = asin(u/R) and the
/// slope's φ = atan(b), pure functions of the piece, so remembering them changes no bit.
trait PieceAngles {
    /// Back to the first piece of a patch.
    fn restart(&mut self);
    /// The number of the piece about to be integrated, counting from the patch's first.
    fn next_piece(&mut self) -> usize;
    /// θ of the piece's ends `from` and `to` \[m\].
    fn ends(&mut self, contact: &RadialContact, piece: usize, from: f64, to: f64) -> (f64, f64);
    /// φ = atan(b) of the piece's slope `b`.
    fn slope_angle(&mut self, piece: usize, b: f64) -> f64;
}

/// Every angle computed afresh: a wheel's force integrates each patch once.
struct FreshAngles;

impl PieceAngles for FreshAngles {
    #[inline]
    fn restart(&mut self) {}
    #[inline]
    fn next_piece(&mut self) -> usize {
        0
    }
    #[inline]
    fn ends(&mut self, contact: &RadialContact, _: usize, from: f64, to: f64) -> (f64, f64) {
        (contact.angle(from), contact.angle(to))
    }
    #[inline]
    fn slope_angle(&mut self, _: usize, b: f64) -> f64 {
        b.patan()
    }
}

/// Pieces a [`PieceMemo`] remembers, more than a patch spans on any grid road the
/// effective ground is built for (a 0.74 m patch over 2 cm cells is 37).
const MEMO_PIECES: usize = 64;

/// The angles of the last patch's pieces, by their number in the patch, each with the
/// bits it was computed from. Newton's iterations at one X integrate over the same
/// pieces, and neighbouring pieces share an end: without it the effective ground spent a
/// third of its instructions on asin and atan of values it had had before.
#[derive(Clone)]
struct PieceMemo {
    /// (from's bits, θ(from), to's bits, θ(to), b's bits, atan b); `u64::MAX`, a NaN's
    /// bits that no piece has, where nothing is remembered.
    pieces: [(u64, f64, u64, f64, u64, f64); MEMO_PIECES],
    next: usize,
}

impl PieceMemo {
    fn new() -> PieceMemo {
        PieceMemo {
            pieces: [(u64::MAX, 0.0, u64::MAX, 0.0, u64::MAX, 0.0); MEMO_PIECES],
            next: 0,
        }
    }
}

impl PieceAngles for PieceMemo {
    #[inline]
    fn restart(&mut self) {
        self.next = 0;
    }
    #[inline]
    fn next_piece(&mut self) -> usize {
        self.next += 1;
        self.next - 1
    }
    #[inline]
    fn ends(&mut self, contact: &RadialContact, piece: usize, from: f64, to: f64) -> (f64, f64) {
        if piece >= MEMO_PIECES {
            return (contact.angle(from), contact.angle(to));
        }
        let (from_bits, to_bits) = (from.to_bits(), to.to_bits());
        let remembered = self.pieces[piece];
        let ta = if remembered.0 == from_bits {
            remembered.1
        } else if piece > 0 && self.pieces[piece - 1].2 == from_bits {
            // The previous piece's end.
            self.pieces[piece - 1].3
        } else {
            contact.angle(from)
        };
        let tb = if remembered.2 == to_bits {
            remembered.3
        } else {
            contact.angle(to)
        };
        let slot = &mut self.pieces[piece];
        (slot.0, slot.1, slot.2, slot.3) = (from_bits, ta, to_bits, tb);
        (ta, tb)
    }
    #[inline]
    fn slope_angle(&mut self, piece: usize, b: f64) -> f64 {
        if piece >= MEMO_PIECES {
            return b.patan();
        }
        let slot = &mut self.pieces[piece];
        if slot.4 != b.to_bits() {
            (slot.4, slot.5) = (b.to_bits(), b.patan());
        }
        slot.5
    }
}

/// Stretch of the effective ground's points solved from one cold start: long enough that
/// the start's extra Newton steps cost little (the default run's ground takes 0.2 % more
/// instructions than in stretches of 512), short enough that a run can begin on its first
/// stretches while the rest are solved, and that threads share the points evenly.
const GROUND_STRETCH_POINTS: usize = 128;

/// Points beyond each end of a stretch over which its cubic spline is solved (clamped to
/// the points' own slopes there): a slope's dependence on a point decays by 0.268 per
/// node (2 − √3, the spline's tridiagonal system), so 32 nodes away it is 5e-19 of it,
/// and the stretches' splines join as the spline through the whole ground would, to
/// rounding, while each stretch's is known as soon as the next stretch is solved.
const SPLINE_MARGIN_POINTS: usize = 32;

/// Heights and slopes of a stretch of an effective ground's points.
type GroundStretch = (Vec<f64>, Vec<f64>);

/// What every point of an effective ground is solved from (see [`effective_ground`]).
struct GroundPoints {
    contact: RadialContact,
    road: RoadProfile,
    ceiling: crate::road::RoadCeiling,
    /// The calibration load the springs carry \[N\].
    static_load: f64,
    x_start: f64,
    dx: f64,
}

/// The effective ground's points solved so far, stretch by stretch in X, and the cells
/// published from them into its [`HermiteTable`].
struct GroundSource {
    points: GroundPoints,
    /// Points in all.
    n: usize,
    /// The solved points' heights \[m\] and the Newton slopes dz*/dX there.
    heights: Vec<f64>,
    newton_slopes: Vec<f64>,
    /// The spline's slopes, of the stretches whose spline is known.
    slopes: Vec<f64>,
}

impl GroundSource {
    /// The effective ground of `contact` on `road` at X = x_start + k·dx up to x_end
    /// (see [`effective_ground`]), none of its points solved.
    fn new(contact: &RadialContact, road: &RoadProfile, x_start: f64, x_end: f64, dx: f64) -> GroundSource {
        let static_load = contact.stiffness
            * contact
                .patch(-contact.static_sinkage, &LevelTerrain(0.0, 0.0))
                .elastic;
        let n = (((x_end - x_start) / dx - 1e-9).ceil().max(1.0) as usize) + 1;
        GroundSource {
            points: GroundPoints {
                contact: contact.clone(),
                road: road.clone(),
                ceiling: road.ceiling(contact.reach()),
                static_load,
                x_start,
                dx,
            },
            n,
            heights: Vec::with_capacity(n),
            newton_slopes: Vec::with_capacity(n),
            slopes: Vec::with_capacity(n),
        }
    }

    /// The spline's slopes of every stretch whose window is solved (the next stretch's
    /// first [`SPLINE_MARGIN_POINTS`], or the last point), then the cells that have both
    /// ends' slopes, published.
    fn publish(&mut self, table: &HermiteTable) {
        let (n, solved) = (self.n, self.heights.len());
        while self.slopes.len() < n {
            let from = self.slopes.len();
            let to = (from + GROUND_STRETCH_POINTS).min(n);
            let window = (
                from.saturating_sub(SPLINE_MARGIN_POINTS),
                (to + SPLINE_MARGIN_POINTS).min(n),
            );
            if window.1 > solved {
                break;
            }
            let mut slopes = self.newton_slopes[window.0..window.1].to_vec();
            spline_slopes(&self.heights[window.0..window.1], &mut slopes, self.points.dx);
            self.slopes
                .extend_from_slice(&slopes[from - window.0..to - window.0]);
        }
        let done = self.slopes.len().saturating_sub(1);
        let from = table.ready();
        if done > from {
            let (z, m, dx) = (&self.heights, &self.slopes, self.points.dx);
            let cells: Vec<[f64; 4]> = (from..done)
                .map(|i| hermite_cell(z[i], z[i + 1], m[i], m[i + 1], dx))
                .collect();
            table.publish(
                &cells,
                (from == 0).then(|| z[0]),
                (done == n - 1).then(|| z[n - 1]),
            );
        }
    }

    /// Appends the next stretch's points.
    fn take(&mut self, (heights, slopes): GroundStretch) {
        self.heights.extend(heights);
        self.newton_slopes.extend(slopes);
    }
}

impl HermiteSource for GroundSource {
    fn advance(&mut self, table: &HermiteTable) -> Result<()> {
        let from = self.heights.len();
        if from < self.n {
            let stretch = self
                .points
                .solve(from..(from + GROUND_STRETCH_POINTS).min(self.n))?;
            self.take(stretch);
        }
        self.publish(table);
        Ok(())
    }

    fn fill(&mut self, table: &HermiteTable, cells: usize, threads: usize) -> Result<()> {
        // Cell i joins points i and i + 1, whose spline slopes need the points up to the
        // end of the next stretch's margin.
        let last_point = (cells + 1).min(self.n);
        let stretch_end = last_point.div_ceil(GROUND_STRETCH_POINTS) * GROUND_STRETCH_POINTS;
        let needed = (stretch_end + SPLINE_MARGIN_POINTS).min(self.n);
        let stretches: Vec<std::ops::Range<usize>> = (self.heights.len()..needed)
            .step_by(GROUND_STRETCH_POINTS)
            .map(|k| k..(k + GROUND_STRETCH_POINTS).min(self.n))
            .collect();
        let threads = threads.min(stretches.len());
        let ground = &self.points;
        let solved: Vec<Result<GroundStretch>> = if threads > 1 {
            // Thread j solves stretches j, j + threads, …: neighbouring stretches cost about
            // the same, so the threads finish together.
            let mut solved: Vec<Option<Result<GroundStretch>>> = (0..stretches.len()).map(|_| None).collect();
            std::thread::scope(|scope| {
                let workers: Vec<_> = (0..threads)
                    .map(|j| {
                        let stretches = &stretches;
                        scope.spawn(move || {
                            stretches
                                .iter()
                                .enumerate()
                                .skip(j)
                                .step_by(threads)
                                .map(|(i, ks)| (i, ground.solve(ks.clone())))
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                for worker in workers {
                    let done = worker
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                    for (i, stretch) in done {
                        solved[i] = Some(stretch);
                    }
                }
            });
            solved.into_iter().flatten().collect()
        } else {
            stretches.iter().map(|ks| ground.solve(ks.clone())).collect()
        };
        for stretch in solved {
            // The cells before a failed stretch are published, as a reader filling the
            // table in order would have them.
            match stretch {
                Ok(stretch) => self.take(stretch),
                Err(e) => {
                    self.publish(table);
                    return Err(e);
                }
            }
        }
        self.publish(table);
        Ok(())
    }
}

impl GroundPoints {
    /// Heights and slopes of the effective ground at points `ks`, each point's Newton
    /// started from its neighbour's solution, the first from the road's height.
    fn solve(&self, ks: std::ops::Range<usize>) -> Result<GroundStretch> {
        let (mut heights, mut slopes) = (Vec::with_capacity(ks.len()), Vec::with_capacity(ks.len()));
        // The level-ground sinkage under the calibration load (exact by the calibration).
        let sinkage = self.contact.static_sinkage;
        let mut predicted = f64::NAN;
        // Newton's quadratic rate, |next step| ≈ rate·step², as the last point measured it
        // [1/m]: it varies slowly along X.
        let mut rate = f64::NAN;
        let mut memo = PieceMemo::new();
        for k in ks {
            let x = self.x_start + k as f64 * self.dx;
            let terrain = SlopeWindow {
                road: &self.road,
                x,
                ceiling: self.ceiling.at(x),
            };
            // Newton on the convex F(z): from the deep side (F above the load) it climbs to
            // the root without overshooting, from the shallow side it overshoots once. Start
            // from the neighbour's solution carried along its slope.
            let mut z = if predicted.is_finite() {
                predicted
            } else {
                terrain.at(0.0).0 - sinkage
            };
            let mut converged = false;
            let mut last = Patch::default();
            let mut previous_step = f64::NAN;
            for _ in 0..100 {
                let p = self.contact.patch_remembered(z, &terrain, &mut memo);
                let g = self.contact.stiffness * p.elastic - self.static_load;
                last = p;
                if g < 0.0 && p.measure == 0.0 {
                    z -= sinkage.max(1e-3);
                    previous_step = f64::NAN;
                    continue;
                }
                let step = g / (self.contact.stiffness * p.measure);
                z += step;
                // Newton converges quadratically: once a step is below 1e-10 m the height is
                // within round-off of the root. So is it when the next step, by the rate
                // this point's last two steps show (or, after one step, the last point's
                // with a margin of 10), would be below a hundredth of that: the patch need
                // not be integrated again to confirm it (its slope integral, which only
                // carries the start of the next point, changes far less than its force).
                if previous_step.is_finite() && previous_step != 0.0 {
                    rate = (step / (previous_step * previous_step)).abs();
                }
                let next = if previous_step.is_finite() {
                    rate * step * step
                } else {
                    10.0 * rate * step * step
                };
                if step.abs() <= EFFECTIVE_GROUND_TOLERANCE || next <= 0.01 * EFFECTIVE_GROUND_TOLERANCE {
                    converged = true;
                    break;
                }
                previous_step = step;
            }
            if !converged {
                return Err(NumericsError::UncarriedLoad { x }.into());
            }
            let slope = last.rate / last.measure;
            predicted = z + slope * self.dx;
            heights.push(z + sinkage);
            slopes.push(slope);
        }
        Ok((heights, slopes))
    }
}

/// A road around one ground coordinate `x` \[m\], its rates read as slopes (unit speed),
/// for [`RadialContact::patch`] in [`effective_ground`].
struct SlopeWindow<'a> {
    road: &'a RoadProfile,
    x: f64,
    ceiling: f64,
}

impl ContactTerrain for SlopeWindow<'_> {
    #[inline]
    fn at(&self, u: f64) -> (f64, f64) {
        self.road.height_and_slope(self.x + u)
    }
    #[inline]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
    #[inline]
    fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, visit: F) {
        road_pieces(self.road, self.x, 1.0, lo, hi, visit);
    }
}

/// Replaces the interior `slopes` by those of the cubic spline through `heights` (spacing
/// `dx` \[m\]) clamped to the end slopes given: the profile is then C², so the tyre
/// damper's road rate has no kinks at the nodes and the integrator need not stop there.
/// (Thomas algorithm on m_{i−1} + 4·m_i + m_{i+1} = 3·(w_{i+1} − w_{i−1})/dx.)
fn spline_slopes(heights: &[f64], slopes: &mut [f64], dx: f64) {
    let n = heights.len();
    if n < 3 {
        return;
    }
    let mut diag = vec![4.0; n - 2];
    let mut rhs: Vec<f64> = (1..n - 1)
        .map(|i| 3.0 * (heights[i + 1] - heights[i - 1]) / dx)
        .collect();
    rhs[0] -= slopes[0];
    rhs[n - 3] -= slopes[n - 1];
    for i in 1..n - 2 {
        let f = 1.0 / diag[i - 1];
        diag[i] -= f;
        rhs[i] -= f * rhs[i - 1];
    }
    slopes[n - 2] = rhs[n - 3] / diag[n - 3];
    for i in (1..n - 2).rev() {
        slopes[i] = (rhs[i - 1] - slopes[i + 1]) / diag[i - 1];
    }
}

/// The closed-form vertical force \[N\] of a continuous radial spring of stiffness `k`
/// [N/m per rad] and radius `radius` \[m\] pressed `sinkage` \[m\] into level ground:
/// 2·k·(R·sin θ_c − (R − s)·θ_c) = 2·k·R·(sin θ_c − θ_c·cos θ_c), cos θ_c = 1 − s/R (0 for
/// s ≤ 0; θ_c is capped at π/2), by its Taylor series for small θ_c so that it keeps its
/// digits down to touchdown. The reference of the tests.
#[cfg(test)]
pub fn level_ground_force(k: f64, radius: f64, sinkage: f64) -> f64 {
    if sinkage <= 0.0 {
        return 0.0;
    }
    let angle = 2.0 * (0.5 * sinkage / radius).min(0.5).sqrt().pasin();
    let shape = if angle < 0.5 {
        // sin θ − θ·cos θ = Σ_{n≥1} (−1)^{n+1}·2n·θ^{2n+1}/(2n+1)!
        let (mut term, mut sum): (f64, f64) = (angle.powi(3) / 3.0, 0.0);
        let mut n = 1.0;
        while term.abs() > 1e-19 * sum.abs().max(f64::MIN_POSITIVE) {
            sum += term;
            // term_{n+1}/term_n = −θ²·(n+1)/(n·(2n+2)·(2n+3))
            term *= -angle * angle * (n + 1.0) / (n * (2.0 * n + 2.0) * (2.0 * n + 3.0));
            n += 1.0;
        }
        sum
    } else {
        angle.psin() - angle * angle.pcos()
    };
    2.0 * k * radius * shape
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{Advance, RoadSpec};

    fn bmp1_like() -> RadialContact {
        RadialContact::calibrated(0.40, 60f64.to_radians(), 1.5e6, 3000.0, 10_000.0).unwrap()
    }

    /// A road under a wheel at ground coordinate `x`, travelling at `speed`.
    struct OnRoad<'a> {
        road: &'a RoadProfile,
        x: f64,
        speed: f64,
    }

    impl ContactTerrain for OnRoad<'_> {
        fn at(&self, u: f64) -> (f64, f64) {
            let (z, slope) = self.road.height_and_slope(self.x + u);
            (z, self.speed * slope)
        }
        fn ceiling(&self) -> f64 {
            self.road.ceiling(1.0).at(self.x)
        }
        fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, visit: F) {
            road_pieces(self.road, self.x, self.speed, lo, hi, visit);
        }
    }

    fn road(text: &str) -> RoadProfile {
        RoadProfile::from_spec(&text.parse::<RoadSpec>().unwrap(), 50.0).unwrap()
    }

    /// A patch whose pieces' angles come from a `PieceMemo` is the patch computed afresh,
    /// bit for bit: over Newton-like sequences of heights at one X, then at the next X
    /// (the memo's pieces stale), and under every integrand, on a grid road and on one
    /// with a half-round (whose circle is not a line and is not remembered).
    #[test]
    fn remembered_angles_change_no_bit() {
        let c = bmp1_like();
        for text in ["random:seed=3,dx=0.02", "halfround:height=0.1,at=5"] {
            let r = road(text);
            let mut memo = PieceMemo::new();
            let mut compared = 0;
            for k in 0..400 {
                let terrain = OnRoad {
                    road: &r,
                    x: 4.0 + 0.0137 * k as f64,
                    speed: 1.0,
                };
                let top = terrain.ceiling();
                for dz in [0.02, 0.011, 0.0105, 0.01049, 0.3] {
                    for what in [
                        Integrand::Patch,
                        Integrand::Force { k: 1.5e6, c: 3000.0 },
                        Integrand::Energy,
                    ] {
                        let fresh = c.integrate(top - dz, 0.1, &terrain, what);
                        let remembered = c.integrate_with(top - dz, 0.1, &terrain, what, &mut memo);
                        let bits =
                            |p: Patch| [p.force, p.elastic, p.measure, p.rate, p.energy].map(f64::to_bits);
                        assert_eq!(
                            bits(fresh),
                            bits(remembered),
                            "{text} x = {} dz = {dz}",
                            terrain.x
                        );
                        compared += usize::from(fresh.measure > 0.0 || fresh.force > 0.0);
                    }
                }
            }
            assert!(compared > 500, "{text}: {compared}");
        }
    }

    /// The brute force: the trapezoid rule over θ with `n` intervals on each stretch
    /// between the terrain's own features `cuts` (its kinks, edges and feet, where the
    /// integrand jumps or its slope is unbounded), the nodes graded towards each end
    /// (θ = a + (b − a)·(1 − cos πs)/2), of the density max(0, k·h + c·ḣ) where h > 0.
    #[allow(clippy::too_many_arguments)]
    fn brute_force(
        c: &RadialContact,
        profile: &RoadProfile,
        x: f64,
        speed: f64,
        z_w: f64,
        v_w: f64,
        cuts: &[f64],
        n: usize,
    ) -> f64 {
        let (r, arc) = (c.radius(), c.arc());
        let (k, d) = (c.stiffness_per_rad(), c.damping_per_rad());
        let overlap = |t: f64| {
            let u = r * t.psin();
            let (z, slope) = profile.height_and_slope(x + u);
            (z - z_w - r * (1.0 - t.pcos()), slope)
        };
        let density = |t: f64| {
            let (h, slope) = overlap(t);
            if h > 0.0 {
                (k * h + d * (speed * slope - v_w)).max(0.0)
            } else {
                0.0
            }
        };
        let mut angles: Vec<f64> = cuts
            .iter()
            .map(|&xc| ((xc - x) / r).clamp(-1.0, 1.0).pasin())
            .filter(|t| t.abs() < arc)
            .collect();
        angles.push(-arc);
        angles.push(arc);
        angles.sort_by(f64::total_cmp);
        let mut total = 0.0;
        let pi = std::f64::consts::PI;
        for pair in angles.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            // Cells graded towards each end (θ = a + (b − a)·(1 − cos πs)/2), each by its
            // midpoint; a cell where the overlap changes sign is split at the contact edge
            // (bisected), so that the damping's jump there costs no accuracy.
            let node = |j: usize| a + (b - a) * 0.5 * (1.0 - (pi * j as f64 / n as f64).pcos());
            for j in 0..n {
                let (ta, tb) = (node(j), node(j + 1));
                let (ha, hb) = (overlap(ta).0, overlap(tb).0);
                if j > 0 && j + 1 < n && (ha > 0.0) != (hb > 0.0) {
                    let (mut lo, mut hi) = (ta, tb);
                    for _ in 0..60 {
                        let m = 0.5 * (lo + hi);
                        if (overlap(m).0 > 0.0) == (ha > 0.0) {
                            lo = m;
                        } else {
                            hi = m;
                        }
                    }
                    let edge = 0.5 * (lo + hi);
                    total +=
                        density(0.5 * (ta + edge)) * (edge - ta) + density(0.5 * (edge + tb)) * (tb - edge);
                } else {
                    total += density(0.5 * (ta + tb)) * (tb - ta);
                }
            }
        }
        total
    }

    #[test]
    fn calibration_gives_the_point_springs_static_sinkage() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        let f = c.force(-s0, 0.0, &LevelTerrain(0.0, 0.0));
        assert!((f - 10_000.0).abs() < 1e-12 * 10_000.0, "{f}");
        // Level ground moving up is the same as the wheel moving down.
        let g = c.force(0.0, 0.0, &LevelTerrain(s0, 0.0));
        assert!((g - f).abs() < 1e-9, "{g} {f}");
    }

    #[test]
    fn level_ground_force_is_the_closed_form_over_the_whole_sinkage_range() {
        let c = bmp1_like();
        let (k, r, arc) = (c.stiffness_per_rad(), c.radius(), c.arc());
        let level = LevelTerrain(0.0, 0.0);
        let full = r * (1.0 - arc.pcos());
        let mut worst: f64 = 0.0;
        // From a nanometre to beyond the arc's ends (then the whole arc is in contact and
        // F = 2k·(R·sin θ_max − (R − s)·θ_max)).
        for j in 0..=2000 {
            let s = 1e-9 * (1.2 * full / 1e-9).ppowf(j as f64 / 2000.0);
            let exact = if s < full {
                level_ground_force(k, r, s)
            } else {
                2.0 * k * (r * arc.psin() - (r - s) * arc)
            };
            let got = c.force(-s, 0.0, &level);
            let rel = (got - exact).abs() / exact;
            worst = worst.max(rel);
            assert!(rel < 1e-9, "s = {s:e}: {got} vs {exact} ({rel:e})");
            // And at any level: a function of the sinkage alone (the sinkage the wheel
            // height represents there, ground − z_w, exact by Sterbenz's lemma).
            for ground in [0.37, -2.5, 1e3] {
                let z_w = ground - s;
                let f = c.force(z_w, 0.0, &LevelTerrain(ground, 0.0));
                let want = c.force(-(ground - z_w), 0.0, &level);
                assert!(
                    (f - want).abs() <= 1e-12 * want,
                    "s = {s:e} at {ground}: {f} vs {want}"
                );
            }
        }
        eprintln!("level ground: largest relative error against F(s) {worst:.2e}");
        // The damping coefficient is c·2θ_c: the measure of the patch.
        let s0 = 10_000.0 / 1.5e6;
        let p = c.patch(-s0, &level);
        let theta = (1.0 - s0 / r).pacos();
        assert!(
            (p.measure - 2.0 * theta).abs() < 1e-14,
            "{} vs {}",
            p.measure,
            2.0 * theta
        );
        // Stiffening: the secant stiffness grows with the sinkage (∝ √s for small s).
        let k1 = c.force(-s0, 0.0, &level) / s0;
        let k4 = c.force(-4.0 * s0, 0.0, &level) / (4.0 * s0);
        assert!((k4 / k1 - 2.0).abs() < 0.05, "{}", k4 / k1);
    }

    #[test]
    fn on_level_stretches_of_any_road_the_force_is_a_function_of_the_sinkage_alone() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        // A grid road of zero roughness is level, in 0.02 m segments; a step's two levels;
        // a file road's level points; the half-round's ground between obstacles.
        let random = road("random:sigma=0,dx=0.02");
        let step = road("step:height=0.1,at=20");
        let file = RoadProfile::from_points(&[0.0, 0.3, 0.31, 7.0, 40.0], &[0.2; 5]).unwrap();
        let rounds = road("halfround:height=0.1,at=1,count=3,spacing=10");
        for s in [1e-6, 1e-4, 1e-3, s0, 3.0 * s0, 0.05] {
            for (name, profile, ground, xs) in [
                ("random", &random, 0.0, [3.0, 10.011, 27.3456]),
                ("step low", &step, 0.0, [5.0, 12.0, 18.5]),
                ("step high", &step, 0.1, [21.0, 30.0, 45.0]),
                ("file", &file, 0.2, [1.0, 3.25, 20.0]),
                ("between half-rounds", &rounds, 0.0, [5.6, 7.0, 16.0]),
            ] {
                for x in xs {
                    let t = OnRoad {
                        road: profile,
                        x,
                        speed: 5.0,
                    };
                    let z_w = ground - s;
                    let exact = c.force(-(ground - z_w), 0.0, &LevelTerrain(0.0, 0.0));
                    let f = c.force(z_w, 0.0, &t);
                    assert!(
                        (f - exact).abs() <= 1e-12 * exact,
                        "{name} at {x}, s {s}: {f} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn level_ground_table_is_the_closed_form_and_calibrated() {
        let (r, arc, kt, ct, w) = (0.40, 60f64.to_radians(), 1.5e6, 3000.0, 10_000.0);
        let g = LevelGround::calibrated(r, arc, kt, ct, w).unwrap();
        let s0 = w / kt;
        let (f0, c0) = g.force_and_damping(s0);
        assert!((f0 - w).abs() < 1e-6 * w, "{f0}");
        assert!((c0 - ct).abs() < 1e-6 * ct, "{c0}");
        // Both tables and the linear branch beyond the arc against the closed forms.
        let k = g.stiffness;
        let full = r * (1.0 - arc.pcos());
        for k_s in 1..=400 {
            let s = full * 1.2 * k_s as f64 / 400.0;
            let (f, c) = g.force_and_damping(s);
            let theta = (1.0 - s / r).clamp(-1.0, 1.0).pacos().min(arc);
            let exact_f = 2.0 * k * (r * theta.psin() - (r - s) * theta);
            let exact_c = 2.0 * g.damping * theta;
            assert!((f - exact_f).abs() < 1e-8 * w, "s = {s}: F {f} vs {exact_f}");
            assert!((c - exact_c).abs() < 1e-9 * ct, "s = {s}: C {c} vs {exact_c}");
            if s < full {
                assert!((f - level_ground_force(k, r, s)).abs() < 1e-9 * w);
            }
        }
        // The exact contact and the table share k and c.
        let exact = bmp1_like();
        assert!((exact.stiffness_per_rad() - k).abs() < 1e-12 * k);
        assert!((exact.damping_per_rad() - g.damping).abs() < 1e-12 * g.damping);
        // Smooth at touchdown: force and damping vanish with the sinkage, no jump.
        let (f, c) = g.force_and_damping(1e-9);
        assert!(f < 1e-6 && c < 1e-3 * ct, "{f} {c}");
        assert_eq!(g.force(-1e-3, 5.0), 0.0);
        // The stored energy's derivative is the force.
        let h = 1e-7;
        for s in [0.3 * s0, s0, 4.0 * s0] {
            let de = (g.potential_energy(s + h) - g.potential_energy(s - h)) / (2.0 * h);
            let f = g.force_and_damping(s).0;
            assert!((de - f).abs() < 1e-6 * f, "s = {s}: {de} vs {f}");
        }
    }

    #[test]
    fn damping_about_the_static_patch_is_the_tyre_damping() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        let level = LevelTerrain(0.0, 0.0);
        let f0 = c.force(-s0, 0.0, &level);
        let v = 1e-3;
        let fd = c.force(-s0, -v, &level) - f0;
        assert!((fd / v - 3000.0).abs() < 1e-6 * 3000.0, "{}", fd / v);
        // A terrain rising is the same as the wheel falling.
        let fr = c.force(-s0, 0.0, &LevelTerrain(0.0, v)) - f0;
        assert!((fr - fd).abs() < 1e-9, "{fr} {fd}");
        // Never pulls: a fast rebound takes the force to zero, not below.
        assert_eq!(c.force(-s0, 100.0, &level), 0.0);
        // A slow one only lowers it: the springs push where k·h > c·|ḣ|, the central part
        // of the patch, whose force is the closed form at the lowered sinkage plus the
        // damping over it.
        let up = 0.05;
        let tau = c.damping_per_rad() * up / c.stiffness_per_rad();
        let want = level_ground_force(c.stiffness_per_rad(), c.radius(), s0 - tau);
        let got = c.force(-s0, up, &level);
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    }

    #[test]
    fn potential_energy_is_the_integral_of_the_force() {
        let c = bmp1_like();
        let level = LevelTerrain(0.0, 0.0);
        let (s, ds) = (0.009, 1e-7);
        let dv = (c.potential_energy(-s - ds, &level) - c.potential_energy(-s + ds, &level)) / (2.0 * ds);
        let f = c.force(-s, 0.0, &level);
        assert!((dv - f).abs() < 1e-6 * f, "{dv} {f}");
        assert_eq!(c.potential_energy(0.001, &level), 0.0);
        // Over a step's face and a half-round too.
        let undamped = RadialContact::calibrated(0.40, 60f64.to_radians(), 1.5e6, 0.0, 10_000.0).unwrap();
        for (text, x) in [("step:height=0.1,at=1", 0.9), ("halfround:height=0.2,at=1", 1.05)] {
            let profile = road(text);
            let t = OnRoad {
                road: &profile,
                x,
                speed: 0.0,
            };
            let z = 0.02;
            let dv =
                (undamped.potential_energy(z - ds, &t) - undamped.potential_energy(z + ds, &t)) / (2.0 * ds);
            let f = undamped.force(z, 0.0, &t);
            assert!(f > 100.0 && (dv - f).abs() < 1e-6 * f, "{text}: {dv} vs {f}");
        }
    }

    #[test]
    fn over_a_step_the_exact_force_is_the_brute_force_integral() {
        let c = bmp1_like();
        let (h, at) = (0.1, 10.0);
        let profile = road("step:height=0.1,at=10");
        let s0 = 10_000.0 / 1.5e6;
        let r = c.radius();
        let mut worst: f64 = 0.0;
        // Wheel heights from below the lower level to on top of the step, the face ahead
        // of, inside (at several angles) and behind the arc; still, and moving.
        for z_w in [-s0, -0.5 * s0, 0.02, 0.06, h - s0] {
            for face in [0.5, 0.34, 0.3, 0.2, 0.12, 0.05, 0.0, -0.07, -0.2, -0.33, -0.5] {
                for (speed, v_w) in [(0.0, 0.0), (5.56, 0.0), (5.56, 0.4), (5.56, -0.3)] {
                    let x = at - face;
                    let t = OnRoad {
                        road: &profile,
                        x,
                        speed,
                    };
                    let got = c.force(z_w, v_w, &t);
                    let want = brute_force(&c, &profile, x, speed, z_w, v_w, &[at], 100_000);
                    let err = (got - want).abs() / want.max(10_000.0);
                    worst = worst.max(err);
                    // The brute force's own error at 100 000 cells is a few 1e-9.
                    assert!(
                        err <= 1e-8,
                        "z_w {z_w}, face {face} ahead, v {speed}, v_w {v_w}: {got} vs brute force {want}"
                    );
                }
            }
        }
        eprintln!("step: largest relative error against the brute force {worst:.2e}");
        // The force builds continuously as the face comes under the arc: no jump.
        let z_w = -s0;
        let first = (r * r - (r - (h - z_w)).powi(2)).sqrt();
        let (mut last, mut largest_jump) = (0.0_f64, 0.0_f64);
        let on_level = c.force(z_w, 0.0, &LevelTerrain(0.0, 0.0));
        for j in 0..=2000 {
            let face = first + 0.01 - (first + 0.03) * j as f64 / 2000.0;
            let t = OnRoad {
                road: &profile,
                x: at - face,
                speed: 0.0,
            };
            let f = c.force(z_w, 0.0, &t);
            if j == 0 {
                assert!((f - on_level).abs() < 1e-9 * on_level);
            } else {
                assert!(f >= last - 1e-9, "force fell at face {face}: {f} < {last}");
                largest_jump = largest_jump.max(f - last);
            }
            last = f;
        }
        let full = c.force(z_w - h, 0.0, &LevelTerrain(0.0, 0.0));
        assert!(
            largest_jump < 0.01 * (full - on_level),
            "{largest_jump} of {}",
            full - on_level
        );
    }

    #[test]
    fn over_a_halfround_the_exact_force_is_the_brute_force_integral() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        let mut worst: f64 = 0.0;
        for (text, h, at) in [
            ("halfround:height=0.2,at=10", 0.2, 10.0),
            ("halfround:height=0.05,at=10", 0.05, 10.0),
            ("halfround:height=0.4,at=10", 0.4, 10.0),
        ] {
            let profile = road(text);
            let xc = at + h;
            for z_w in [-s0, 0.3 * h, 0.8 * h, h - s0] {
                for centre in [0.6, 0.4, 0.25, 0.1, 0.0, -0.05, -0.2, -0.5] {
                    for (speed, v_w) in [(0.0, 0.0), (5.56, 0.5), (5.56, -0.5)] {
                        let x = xc - centre;
                        let t = OnRoad {
                            road: &profile,
                            x,
                            speed,
                        };
                        let got = c.force(z_w, v_w, &t);
                        let want =
                            brute_force(&c, &profile, x, speed, z_w, v_w, &[at, at + 2.0 * h], 100_000);
                        let err = (got - want).abs() / want.max(10_000.0);
                        // The brute force converges as 1/n where the terrain moves (the
                        // circle's rate is unbounded at its feet), as 1/n² on still ground.
                        let tol = if speed == 0.0 { 1e-8 } else { 3e-6 };
                        if speed == 0.0 {
                            worst = worst.max(err);
                        }
                        assert!(
                            err <= tol,
                            "{text}: z_w {z_w}, centre {centre} ahead, v {speed}, v_w {v_w}: {got} vs {want}"
                        );
                    }
                }
            }
        }
        eprintln!("half-round, still: largest relative error against the brute force {worst:.2e}");
        // Moving, the brute force closes in on the exact force as it refines.
        let profile = road("halfround:height=0.2,at=10");
        let (x, z_w, v_w) = (10.0, -s0, 0.5);
        let t = OnRoad {
            road: &profile,
            x,
            speed: 5.56,
        };
        let got = c.force(z_w, v_w, &t);
        let coarse = (got - brute_force(&c, &profile, x, 5.56, z_w, v_w, &[10.0, 10.4], 25_000)).abs();
        let fine = (got - brute_force(&c, &profile, x, 5.56, z_w, v_w, &[10.0, 10.4], 400_000)).abs();
        assert!(
            fine < coarse / 10.0 && fine < 2e-7 * got,
            "{coarse} → {fine} of {got}"
        );
    }

    #[test]
    fn smooth_terrain_is_integrated_to_round_off() {
        // A sine and a bump, against the brute force: the adaptive quadrature's pieces.
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        for (text, cuts) in [
            ("sine:amplitude=0.03,wavelength=0.5", vec![0.0]),
            ("bump:height=0.08,length=0.6,at=10", vec![10.0, 10.6]),
        ] {
            let profile = road(text);
            for x in [3.05, 3.2, 9.7, 10.1, 10.3, 10.55, 11.0] {
                for z_w in [-s0, 0.01, 0.03] {
                    for (speed, v_w) in [(0.0, 0.0), (5.56, 0.2)] {
                        let t = OnRoad {
                            road: &profile,
                            x,
                            speed,
                        };
                        let got = c.force(z_w, v_w, &t);
                        let want = brute_force(&c, &profile, x, speed, z_w, v_w, &cuts, 100_000);
                        assert!(
                            (got - want).abs() <= 1e-8 * want.max(10_000.0),
                            "{text} at {x}, z_w {z_w}, v {speed}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_short_pothole_is_bridged() {
        let c = bmp1_like();
        let z_w = -10_000.0 / 1.5e6;
        let pothole = RoadProfile::from_points(
            &[0.0, 4.995, 4.9951, 5.0049, 5.005, 10.0],
            &[0.0, 0.0, -0.05, -0.05, 0.0, 0.0],
        )
        .unwrap();
        let t = OnRoad {
            road: &pothole,
            x: 5.0,
            speed: 0.0,
        };
        let level = c.force(z_w, 0.0, &LevelTerrain(0.0, 0.0));
        let over = c.force(z_w, 0.0, &t);
        // A point contact would lose the ground altogether; the arc keeps most of the
        // load: only the springs over the hole's 1 cm let go.
        assert!(over > 0.5 * level && over < level, "{over} of {level}");
    }

    /// A straight terrain z = z0 + b·u rising at `rate`, cut into pieces of `cell` \[m\]
    /// from u = −1 m, so that a patch spans pieces in contact throughout and edge pieces.
    struct CutLine {
        z0: f64,
        b: f64,
        rate: f64,
        cell: f64,
    }

    impl ContactTerrain for CutLine {
        fn at(&self, u: f64) -> (f64, f64) {
            (self.z0 + self.b * u, self.rate)
        }
        fn ceiling(&self) -> f64 {
            self.z0 + self.b.abs()
        }
        fn pieces<F: FnMut(Piece)>(&self, lo: f64, hi: f64, mut visit: F) {
            let mut from = lo;
            let mut cell = ((lo + 1.0) / self.cell).floor() + 1.0;
            while from < hi {
                let to = (cell * self.cell - 1.0).min(hi);
                cell += 1.0;
                if to <= from {
                    continue;
                }
                visit(Piece::Line {
                    from,
                    to,
                    z_from: self.z0 + self.b * from,
                    slope: self.b,
                    rate: self.rate,
                });
                from = to;
            }
        }
    }

    /// The patch integrals that Newton solves the effective ground from, over a sloped
    /// terrain in many pieces (most in contact throughout, which take the plain form,
    /// two at the edges), are the closed form
    /// ∫h dθ = (z0 − z_w − R)·Δθ + R·(sin θ₂ − sin θ₁) − b·R·(cos θ₂ − cos θ₁) over the
    /// contact's ends θ₁, θ₂ (the roots of h, bisected), from shallow to deep, as is the
    /// force.
    #[test]
    fn patch_integrals_over_many_pieces_are_the_closed_form() {
        let c = bmp1_like();
        let (r, arc) = (c.radius(), c.arc());
        for b in [-0.3, -0.05, 0.0, 0.12, 0.4] {
            for depth in [0.002, 0.01, 0.03, 0.08] {
                let terrain = CutLine {
                    z0: 0.0,
                    b,
                    rate: 0.7,
                    cell: 0.02,
                };
                let z_w = -depth;
                let h = |t: f64| terrain.z0 + b * r * t.psin() - z_w - r * (1.0 - t.pcos());
                // h is concave in θ with its top inside the arc for these slopes.
                let top = golden_max(&h, -arc, arc).0;
                let edge = |end: f64| {
                    if h(end) > 0.0 {
                        end
                    } else {
                        bisect(&h, top, end, h(top))
                    }
                };
                let (t1, t2) = (edge(-arc), edge(arc));
                let dt = t2 - t1;
                let elastic = (terrain.z0 - z_w - r) * dt + r * (t2.psin() - t1.psin())
                    - b * r * (t2.pcos() - t1.pcos());
                let p = c.patch(z_w, &terrain);
                let close = |a: f64, e: f64| (a - e).abs() <= 1e-11 * e.abs().max(1e-9);
                assert!(
                    close(p.elastic, elastic),
                    "b {b} depth {depth}: {} vs {elastic}",
                    p.elastic
                );
                assert!(close(p.measure, dt), "b {b} depth {depth}: {} vs {dt}", p.measure);
                assert!(
                    close(p.rate, 0.7 * dt),
                    "b {b} depth {depth}: {} vs {}",
                    p.rate,
                    0.7 * dt
                );
                let k = c.stiffness_per_rad();
                let force = c.force(z_w, 0.7, &terrain);
                assert!(
                    close(force, k * elastic),
                    "b {b} depth {depth}: {force} vs {}",
                    k * elastic
                );
            }
        }
    }

    #[test]
    fn the_effective_ground_carries_the_static_load_exactly() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        for text in [
            "step:height=0.1,at=2",
            "halfround:height=0.2,at=2",
            "random:seed=4",
        ] {
            let profile = road(text);
            let ground = effective_ground(&c, &profile, -1.0, 6.0, 0.04).unwrap();
            for j in 0..=175 {
                let x = -1.0 + j as f64 * 0.04;
                let t = OnRoad {
                    road: &profile,
                    x,
                    speed: 0.0,
                };
                let f = c.force(ground.height(x) - s0, 0.0, &t);
                assert!((f - 10_000.0).abs() < 1e-5 * 10_000.0, "{text} at {x}: {f}");
            }
        }
    }

    /// The effective ground of a random road over 40 m (1000 points, 8 stretches), as a
    /// [`GroundSource`] that has solved it all: its points, Newton slopes and spline.
    fn solved_source() -> GroundSource {
        /// A table's source that has nothing to add: the test's source publishes.
        struct Idle;
        impl HermiteSource for Idle {
            fn advance(&mut self, _: &HermiteTable) -> Result<()> {
                Ok(())
            }
            fn fill(&mut self, _: &HermiteTable, _: usize, _: usize) -> Result<()> {
                Ok(())
            }
        }
        let mut source = GroundSource::new(&bmp1_like(), &road("random:seed=5"), -1.0, 39.0, 0.04);
        let table = HermiteTable::filled_by(-1.0, 0.04, source.n - 1, Box::new(Idle));
        source.fill(&table, source.n - 1, 2).unwrap();
        assert!(table.is_complete() && source.slopes.len() == source.n);
        source
    }

    /// Solved in any order, by any number of threads, on demand or at once, the effective
    /// ground is the same to the bit: its stretches are fixed and each is solved from a
    /// cold start, its splines from fixed windows.
    #[test]
    fn the_ground_is_the_same_bits_however_it_is_filled() {
        let (c, r) = (bmp1_like(), road("random:seed=5"));
        let at_once = effective_ground(&c, &r, -1.0, 39.0, 0.04).unwrap();
        let table = at_once.hermite_table().unwrap();
        assert!(table.is_complete());
        let cells = |t: &HermiteTable| {
            (0..t.len())
                .map(|i| t.cell(i).map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        // Read from its far end first, and from two threads at once.
        let on_demand = effective_ground_on_demand(&c, &r, -1.0, 39.0, 0.04);
        let lazy = on_demand.hermite_table().unwrap();
        assert_eq!(lazy.ready(), 0);
        std::thread::scope(|scope| {
            let far = scope.spawn(|| lazy.at(20.0));
            let near = lazy.at(2.0);
            assert_eq!(near.0.to_bits(), table.at(2.0).0.to_bits());
            assert_eq!(far.join().unwrap().1.to_bits(), table.at(20.0).1.to_bits());
        });
        assert!(!lazy.is_complete(), "it solved more than the readers reached");
        assert_eq!(cells(&lazy), cells(&table));
        // Advanced by a spare thread, one stretch at a time, then on one core.
        let stepped = effective_ground_on_demand(&c, &r, -1.0, 39.0, 0.04)
            .hermite_table()
            .unwrap();
        let mut stretches = 0;
        while stepped.advance() == Advance::Advanced {
            stretches += 1;
        }
        assert_eq!(stretches, 1000usize.div_ceil(GROUND_STRETCH_POINTS));
        assert_eq!(cells(&stepped), cells(&table));
        let one_core = effective_ground_on_demand(&c, &r, -1.0, 39.0, 0.04)
            .hermite_table()
            .unwrap();
        one_core.fill_through(9.0, 1).unwrap();
        let head = one_core.ready();
        assert!(head > 250 && head < 500, "{head} cells for the first 10 m");
        one_core.complete(1).unwrap();
        assert_eq!(cells(&one_core), cells(&table));
        assert_eq!(on_demand, at_once);
    }

    /// The stretches' splines are the spline through the whole ground to rounding, and
    /// join C² as it does: the slopes differ from the whole spline's by rounding alone
    /// (most are its very bits), and the curvature's jump where two stretches meet is
    /// rounding's.
    #[test]
    fn the_stretches_splines_are_the_whole_ground_spline() {
        let s = solved_source();
        let mut whole = s.newton_slopes.clone();
        spline_slopes(&s.heights, &mut whole, s.points.dx);
        let scale = whole.iter().fold(0.0_f64, |a, m| a.max(m.abs()));
        let worst = whole
            .iter()
            .zip(&s.slopes)
            .fold(0.0_f64, |a, (w, m)| a.max((w - m).abs()));
        assert!(worst <= 1e-13 * scale, "{worst} against slopes up to {scale}");
        assert!(
            s.n > 4 * GROUND_STRETCH_POINTS,
            "the windows are the whole spline"
        );
        // Curvature at node i from cell i−1's right end and cell i's left end.
        let dx = s.points.dx;
        let cell = |i: usize| {
            crate::road::hermite_cell(s.heights[i], s.heights[i + 1], s.slopes[i], s.slopes[i + 1], dx)
        };
        let jump = |i: usize| {
            let (l, r) = (cell(i - 1), cell(i));
            ((2.0 * l[2] + 6.0 * l[3]) - 2.0 * r[2]).abs() / (dx * dx)
        };
        let curvature = (0..s.n - 1).fold(0.0_f64, |a, i| a.max(2.0 * cell(i)[2].abs() / (dx * dx)));
        let at_joins = (GROUND_STRETCH_POINTS..s.n - 1)
            .step_by(GROUND_STRETCH_POINTS)
            .fold(0.0_f64, |a, i| a.max(jump(i)));
        assert!(
            at_joins <= 1e-9 * curvature,
            "{at_joins} against curvatures up to {curvature}"
        );
    }

    #[test]
    fn a_static_patch_beyond_the_arc_is_refused() {
        let e = RadialContact::calibrated(0.40, 5f64.to_radians(), 1.5e6, 0.0, 10_000.0).unwrap_err();
        assert!(e.to_string().contains("road_wheels.contact_arc"), "{e}");
        let e = RadialContact::calibrated(0.40, 60f64.to_radians(), 1e10, 0.0, 10_000.0).unwrap_err();
        assert!(e.to_string().contains("road_wheels.tire_stiffness"), "{e}");
    }
}
