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
//! prescribed.
//!
//! On level ground the integral has the closed form F(s) = 2·k·(R·sin θ_c − (R − s)·θ_c),
//! cos θ_c = 1 − s/R, for a sinkage s: it grows as s^{3/2} for small s, because the patch
//! widens. k is calibrated so that the mean static wheel load gives the point spring's
//! sinkage W/k_t, and c so that the damping about that static patch is c_t.
//!
//! # Two evaluations
//! [`RadialContact`] integrates the springs over the terrain at every call
//! (`contact = "radial-exact"`). A run's right-hand side is evaluated some 10⁵ times, and
//! the arc needs a dozen terrain lookups per wheel, so the default `contact = "radial"`
//! does the integral once per road instead ([`effective_ground`]): at each point of a fine
//! grid along the road it finds the wheel height at which the springs carry the mean
//! static load, and the height of the level ground that would give that same height
//! (its *effective ground*, with its slope from the same integral). During the run, the
//! wheel meets that effective ground through the closed-form level-ground characteristic
//! ([`LevelGround`]). The two agree exactly on level ground and at the static load on any
//! terrain; in between the patch is taken to deepen as on level ground (the
//! effective-road-plane idea of tyre enveloping models). The damper's coefficient grows
//! with the patch (c·2θ_c), so it vanishes at touchdown and the force has no jump.
//!
//! # Discretisation
//! Springs sit every Δθ (a quarter of the static contact half-angle, so at least eight
//! intervals span the static patch) and the integral is the trapezoid rule with the
//! contact edge located inside its interval by linear interpolation of h: the force is
//! then continuous with a continuous derivative as springs enter and leave contact, and
//! on level ground it is within about (Δθ/θ_c)²/4 of the closed form (exact at the
//! calibration point). Only the springs that can touch are evaluated: the terrain's
//! upper bound over the arc (a [`crate::road::RoadCeiling`]) limits the angle that can
//! be in contact.

use crate::error::{Error, Result};
use crate::road::RoadProfile;

/// Intervals of the static contact half-angle per spring spacing.
const SPRINGS_PER_STATIC_HALF_PATCH: f64 = 4.0;

/// Newton's last step \[m\] when it finds the effective ground's height: the height's
/// resolution, so an effective ground within it of zero is level ground at zero.
pub(crate) const EFFECTIVE_GROUND_TOLERANCE: f64 = 1e-10;

/// Most springs on each side of the arc's lowest point. The count grows as the static
/// patch narrows (a stiffer tyre); past this bound the tyre is stiffer than any rubber
/// or track pad (about 3e9 N/m for a 10 kN load on a 0.4 m wheel with a 60° arc), and
/// the memory and the time of a contact evaluation would grow without bound.
pub const MAX_SPRINGS_PER_SIDE: usize = 1024;

/// The radial-spring contact of one road wheel (all wheels share it).
#[derive(Debug, Clone, PartialEq)]
pub struct RadialContact {
    /// Contact circle radius R \[m\].
    radius: f64,
    /// Spring spacing Δθ \[rad\].
    spacing: f64,
    /// Springs at θ_j = j·Δθ for j = −half..=half.
    half: usize,
    /// Abscissa of each spring ahead of the wheel centre, R·sin θ_j \[m\], index j + half.
    offset: Vec<f64>,
    /// Height of each spring's end above the circle's lowest point, R·(1 − cos θ_j) \[m\].
    lift: Vec<f64>,
    /// Vertical stiffness per unit angle k [N/m per rad].
    stiffness: f64,
    /// Damping per unit angle c [N·s/m per rad].
    damping: f64,
    /// Level-ground sinkage under the calibration load \[m\].
    static_sinkage: f64,
}

/// Terrain under one wheel, as the contact sees it.
pub trait ContactTerrain {
    /// Height \[m, up\] and vertical rate dz/dt [m/s] of the terrain at `u` \[m\] ahead of
    /// the wheel centre.
    fn at(&self, u: f64) -> (f64, f64);
    /// An upper bound of the terrain height under the whole arc \[m\].
    fn ceiling(&self) -> f64;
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
}

impl RadialContact {
    /// The contact calibrated against a point spring: under `static_load` \[N\] its sinkage
    /// on level ground equals static_load / `tire_stiffness` [N/m], and its damping
    /// about that static patch is `tire_damping` [N·s/m].
    ///
    /// `radius` \[m\] is the contact circle's (wheel plus track thickness), `arc` \[rad\] the
    /// half-angle of the loaded lower arc.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] with key `road_wheels.contact_arc` when the static contact
    /// patch would reach beyond the arc (the arc would carry the static load at its very
    /// edge), and with key `road_wheels.radius` when the static sinkage is not below the
    /// radius.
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
        let static_angle = (1.0 - sinkage / radius).acos();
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
        let springs = (arc / (static_angle / SPRINGS_PER_STATIC_HALF_PATCH)).ceil();
        if springs.is_nan() || springs > MAX_SPRINGS_PER_SIDE as f64 {
            // The stiffest tyre whose static patch still spans four spacings of the
            // densest arc: its sinkage gives cos θ_c = 1 − s/R.
            let narrowest = SPRINGS_PER_STATIC_HALF_PATCH * arc / MAX_SPRINGS_PER_SIDE as f64;
            let stiffest = static_load / (radius * (1.0 - narrowest.cos()));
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
        let half = springs as usize;
        let spacing = arc / half as f64;
        let angles = (0..=2 * half).map(|j| (j as f64 - half as f64) * spacing);
        let offset = angles.clone().map(|a| radius * a.sin()).collect();
        let lift = angles.map(|a| radius * (1.0 - a.cos())).collect();
        let mut contact = RadialContact {
            radius,
            spacing,
            half,
            offset,
            lift,
            stiffness: 1.0,
            damping: 0.0,
            static_sinkage: sinkage,
        };
        let level = LevelTerrain(0.0, 0.0);
        let unit_force = contact.force(-sinkage, 0.0, &level);
        contact.stiffness = static_load / unit_force;
        contact.damping = tire_damping / contact.contact_measure(-sinkage, &level);
        Ok(contact)
    }

    #[cfg(test)]
    /// Contact circle radius \[m\].
    pub fn radius(&self) -> f64 {
        self.radius
    }

    #[cfg(test)]
    /// Spring spacing Δθ \[rad\].
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    #[cfg(test)]
    /// Half-angle of the loaded arc \[rad\].
    pub fn arc(&self) -> f64 {
        self.half as f64 * self.spacing
    }

    /// The largest vertical stiffness [N/m] and damping [N·s/m] the contact can reach,
    /// with the whole arc in contact (on level ground, dF/ds = 2·k·θ_c).
    pub fn largest_rates(&self) -> (f64, f64) {
        let arc = self.half as f64 * self.spacing;
        (2.0 * self.stiffness * arc, 2.0 * self.damping * arc)
    }

    /// Largest horizontal reach of the arc ahead of and behind the centre \[m\].
    pub fn reach(&self) -> f64 {
        self.offset[2 * self.half]
    }

    #[cfg(test)]
    /// Vertical stiffness per unit angle k [N/m per rad].
    pub fn stiffness_per_rad(&self) -> f64 {
        self.stiffness
    }

    #[cfg(test)]
    /// The same contact with another spring spacing \[rad\] (rounded so the arc's end is a
    /// spring) and the same k and c per unit angle: for convergence checks.
    pub fn with_spacing(&self, spacing: f64) -> RadialContact {
        let arc = self.arc();
        let half = (arc / spacing).ceil().max(1.0) as usize;
        let spacing = arc / half as f64;
        let angles = (0..=2 * half).map(|j| (j as f64 - half as f64) * spacing);
        RadialContact {
            radius: self.radius,
            spacing,
            half,
            offset: angles.clone().map(|a| self.radius * a.sin()).collect(),
            lift: angles.map(|a| self.radius * (1.0 - a.cos())).collect(),
            stiffness: self.stiffness,
            damping: self.damping,
            static_sinkage: self.static_sinkage,
        }
    }

    /// Index range of the springs that can touch when the terrain's bound is `depth` \[m\]
    /// above the circle's lowest point, plus one on each side for the edge interpolation.
    #[inline]
    fn active(&self, depth: f64) -> std::ops::RangeInclusive<usize> {
        let x = depth / self.radius;
        let m = if x >= 1.0 {
            self.half
        } else {
            // acos(1 − x) ≤ sqrt(2x)·(1 + x/6) on [0, 1]: an upper bound without acos.
            let angle = (2.0 * x).sqrt() * (1.0 + x / 6.0);
            ((angle / self.spacing) as usize + 1).min(self.half)
        };
        self.half - m..=self.half + m
    }

    /// Vertical contact force \[N\], ≥ 0, on a wheel whose lowest point is at `z_w` \[m\]
    /// moving up at `v_w` [m/s], over `terrain`.
    #[inline]
    pub fn force<T: ContactTerrain>(&self, z_w: f64, v_w: f64, terrain: &T) -> f64 {
        let depth = terrain.ceiling() - z_w;
        if depth.is_nan() || depth <= 0.0 {
            return 0.0;
        }
        let (k, c) = (self.stiffness, self.damping);
        let mut sum = 0.0;
        let mut prev: Option<Spring> = None;
        for j in self.active(depth) {
            let (z, rate) = terrain.at(self.offset[j]);
            let h = z - z_w - self.lift[j];
            let r = rate - v_w;
            let spring = Spring {
                overlap: h,
                rate: r,
                force: (k * h + c * r).max(0.0),
            };
            if let Some(a) = prev {
                sum += interval(&a, &spring, c);
            }
            prev = Some(spring);
        }
        0.5 * self.spacing * sum
    }

    /// Arc \[rad\] in contact (edges interpolated): the factor between c per unit angle
    /// and the damping coefficient of the whole patch.
    fn contact_measure<T: ContactTerrain>(&self, z_w: f64, terrain: &T) -> f64 {
        let depth = terrain.ceiling() - z_w;
        if depth.is_nan() || depth <= 0.0 {
            return 0.0;
        }
        let mut sum = 0.0;
        let mut prev: Option<Spring> = None;
        for j in self.active(depth) {
            let h = terrain.at(self.offset[j]).0 - z_w - self.lift[j];
            // A unit damping density: the integral is the contact's measure.
            let spring = Spring {
                overlap: h,
                rate: 1.0,
                force: 1.0,
            };
            if let Some(a) = prev {
                sum += interval(&a, &spring, 1.0);
            }
            prev = Some(spring);
        }
        0.5 * self.spacing * sum
    }

    /// Patch integrals over `terrain` (whose `at` gives height and slope dz/dX here) for
    /// a wheel at `z_w` \[m\]: the elastic force per unit k \[m·rad\], the contact measure
    /// \[rad\] and the contact-weighted integral of the terrain slope \[rad\], each with the
    /// interpolated edges of [`RadialContact::force`].
    fn patch<T: ContactTerrain>(&self, z_w: f64, terrain: &T) -> Patch {
        let mut sum = Patch::default();
        let depth = terrain.ceiling() - z_w;
        if depth.is_nan() || depth <= 0.0 {
            return sum;
        }
        let mut prev: Option<(f64, f64)> = None;
        for j in self.active(depth) {
            let (z, slope) = terrain.at(self.offset[j]);
            let h = z - z_w - self.lift[j];
            if let Some((ha, sa)) = prev {
                match (ha > 0.0, h > 0.0) {
                    (true, true) => {
                        sum.elastic += ha + h;
                        sum.measure += 2.0;
                        sum.slope += sa + slope;
                    }
                    (false, false) => {}
                    (a_in, _) => {
                        let ((hi, si), (ho, so)) = if a_in {
                            ((ha, sa), (h, slope))
                        } else {
                            ((h, slope), (ha, sa))
                        };
                        let lambda = hi / (hi - ho);
                        sum.elastic += lambda * hi;
                        sum.measure += 2.0 * lambda;
                        sum.slope += lambda * (2.0 * si + lambda * (so - si));
                    }
                }
            }
            prev = Some((h, slope));
        }
        let w = 0.5 * self.spacing;
        Patch {
            elastic: w * sum.elastic,
            measure: w * sum.measure,
            slope: w * sum.slope,
        }
    }

    /// Elastic energy stored in the springs \[J\]: ½·k·∫ h⁺² dθ with the same interpolation
    /// as the force, so that −dV/dz_w is the undamped force exactly.
    pub fn potential_energy<T: ContactTerrain>(&self, z_w: f64, terrain: &T) -> f64 {
        let depth = terrain.ceiling() - z_w;
        if depth.is_nan() || depth <= 0.0 {
            return 0.0;
        }
        let mut sum = 0.0;
        let mut prev: Option<f64> = None;
        for j in self.active(depth) {
            let h = terrain.at(self.offset[j]).0 - z_w - self.lift[j];
            if let Some(a) = prev {
                sum += match (a > 0.0, h > 0.0) {
                    (true, true) => (a * a + a * h + h * h) / 3.0,
                    (true, false) => a * a * a / (3.0 * (a - h)),
                    (false, true) => h * h * h / (3.0 * (h - a)),
                    (false, false) => 0.0,
                };
            }
            prev = Some(h);
        }
        0.5 * self.stiffness * self.spacing * sum
    }
}

/// Integrals over a contact patch (see [`RadialContact::patch`]).
#[derive(Debug, Clone, Copy, Default)]
struct Patch {
    elastic: f64,
    measure: f64,
    slope: f64,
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
        let angle = (1.0 - sinkage / radius).acos();
        let stiffness = static_load / (2.0 * (radius * angle.sin() - (radius - sinkage) * angle));
        let damping = tire_damping / (2.0 * angle);
        let full_sinkage = radius * (1.0 - arc.cos());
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
            let theta = (1.0 - s / radius).clamp(-1.0, 1.0).acos();
            let f = 2.0 * stiffness * (radius * theta.sin() - (radius - s) * theta);
            let c = 2.0 * damping * theta;
            let df = 2.0 * stiffness * theta * 2.0 * sigma;
            // dθ/dσ = 2σ/(R·sin θ), whose limit at σ = 0 is √(2/R).
            let dtheta = if sigma > 0.0 {
                2.0 * sigma / (radius * theta.sin())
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
            let theta = (1.0 - s / radius).clamp(-1.0, 1.0).acos();
            (
                2.0 * stiffness * (radius * theta.sin() - (radius - s) * theta),
                2.0 * stiffness * theta,
                2.0 * damping * theta,
                2.0 * damping / (radius * theta.sin()),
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
                2.0 * self.stiffness * (r * a.sin() - (r - s) * a),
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
/// as a C¹ profile. At each X it is w = z* + s0, where z* is the wheel height at which the
/// springs carry `static_load` over the terrain around X, and s0 the level-ground
/// sinkage under that load (`x_start`, `x_end`, `dx` in m); its slope is dz*/dX = −(∂F/∂X)/(∂F/∂z), the contact-weighted
/// mean slope of the terrain under the patch. Grid roads are read through their cubic
/// B-spline ([`RoadProfile::smooth_height_and_slope`]).
///
/// # Errors
/// [`Error::Numerics`] if the load cannot be carried anywhere (it always can: the springs
/// stiffen without bound).
pub fn effective_ground(
    contact: &RadialContact,
    road: &RoadProfile,
    x_start: f64,
    x_end: f64,
    dx: f64,
) -> Result<RoadProfile> {
    if road.is_flat() {
        return Ok(road.clone());
    }
    let static_load = contact.stiffness
        * contact
            .patch(-contact.static_sinkage, &LevelTerrain(0.0, 0.0))
            .elastic;
    let ceiling = road.ceiling(contact.reach());
    let n = (((x_end - x_start) / dx - 1e-9).ceil().max(1.0) as usize) + 1;
    let (mut heights, mut slopes) = (Vec::with_capacity(n), Vec::with_capacity(n));
    // The level-ground sinkage under the calibration load (exact by the calibration).
    let sinkage = contact.static_sinkage;
    let mut predicted = f64::NAN;
    for k in 0..n {
        let x = x_start + k as f64 * dx;
        let terrain = SmoothRoad {
            road,
            x,
            ceiling: ceiling.at(x),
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
        for _ in 0..100 {
            let p = contact.patch(z, &terrain);
            let g = contact.stiffness * p.elastic - static_load;
            last = p;
            if g < 0.0 && p.measure == 0.0 {
                z -= sinkage.max(1e-3);
                continue;
            }
            let step = g / (contact.stiffness * p.measure);
            z += step;
            // Newton converges quadratically: once a step is below 1e-10 m the height is
            // within round-off of the root, and the patch need not be integrated again
            // (its slope integral changes far less than its force).
            if step.abs() <= EFFECTIVE_GROUND_TOLERANCE {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(Error::Numerics {
                what: format!("radial contact: no wheel height carries the static load at X = {x:.4} m"),
            });
        }
        let slope = last.slope / last.measure;
        predicted = z + slope * dx;
        heights.push(z + sinkage);
        slopes.push(slope);
    }
    spline_slopes(&heights, &mut slopes, dx);
    Ok(RoadProfile::from_hermite(x_start, dx, heights, slopes))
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

/// A road read through its smooth interpolant around one ground coordinate, for
/// [`RadialContact::patch`]: `at` gives height and slope dz/dX.
struct SmoothRoad<'a> {
    road: &'a RoadProfile,
    x: f64,
    ceiling: f64,
}

impl ContactTerrain for SmoothRoad<'_> {
    #[inline]
    fn at(&self, u: f64) -> (f64, f64) {
        self.road.smooth_height_and_slope(self.x + u)
    }
    #[inline]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
}

/// One spring of the arc at one instant.
#[derive(Debug, Clone, Copy)]
struct Spring {
    /// Vertical overlap h with the terrain \[m\] (positive: in contact).
    overlap: f64,
    /// Its rate ḣ [m/s].
    rate: f64,
    /// Force density max(0, k·h + c·ḣ) [N/rad] (used only in contact).
    force: f64,
}

/// Twice the trapezoid integral over one interval (in units of the interval) of the force
/// density between springs `a` and `b`. Where the overlap changes sign, the contact edge is
/// located by linear interpolation; there the elastic density is zero and the damping
/// density c·ḣ, with ḣ interpolated too, so that the force stays continuous as a spring
/// enters or leaves contact (with c = 0 its derivative does too).
#[inline(always)]
fn interval(a: &Spring, b: &Spring, c: f64) -> f64 {
    let edge = |inside: &Spring, outside: &Spring| {
        let lambda = inside.overlap / (inside.overlap - outside.overlap);
        let rate = inside.rate + lambda * (outside.rate - inside.rate);
        lambda * (inside.force + (c * rate).max(0.0))
    };
    match (a.overlap > 0.0, b.overlap > 0.0) {
        (true, true) => a.force + b.force,
        (true, false) => edge(a, b),
        (false, true) => edge(b, a),
        (false, false) => 0.0,
    }
}

/// The closed-form vertical force \[N\] of a continuous radial spring of stiffness `k`
/// [N/m per rad] and radius `radius` \[m\] pressed `sinkage` \[m\] into level ground:
/// 2·k·(R·sin θ_c − (R − s)·θ_c), cos θ_c = 1 − s/R (0 for s ≤ 0; the whole lower half
/// for s ≥ R is not a contact this model covers, so θ_c is capped at π/2). The check of
/// the tabulated level-ground force, so a test's.
#[cfg(test)]
pub fn level_ground_force(k: f64, radius: f64, sinkage: f64) -> f64 {
    if sinkage <= 0.0 {
        return 0.0;
    }
    let angle = (1.0 - sinkage / radius).clamp(0.0, 1.0).acos();
    2.0 * k * (radius * angle.sin() - (radius - sinkage) * angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bmp1_like() -> RadialContact {
        RadialContact::calibrated(0.40, 60f64.to_radians(), 1.5e6, 3000.0, 10_000.0).unwrap()
    }

    #[test]
    fn calibration_gives_the_point_springs_static_sinkage() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        let f = c.force(-s0, 0.0, &LevelTerrain(0.0, 0.0));
        assert!((f - 10_000.0).abs() < 1e-9 * 10_000.0, "{f}");
        // Level ground moving up is the same as the wheel moving down.
        let g = c.force(0.0, 0.0, &LevelTerrain(s0, 0.0));
        assert!((g - f).abs() < 1e-6, "{g} {f}");
    }

    #[test]
    fn level_ground_force_follows_the_closed_form_integral() {
        let c = bmp1_like();
        let s0 = 10_000.0 / 1.5e6;
        let level = LevelTerrain(0.0, 0.0);
        for factor in [0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0] {
            let s = factor * s0;
            let exact = level_ground_force(c.stiffness_per_rad(), c.radius(), s);
            let discrete = c.force(-s, 0.0, &level);
            // The trapezoid error is about (Δθ/θ_c)²/4 of the force (exact at the
            // calibration point by construction): allow twice that.
            let angle = (1.0 - s / c.radius()).acos();
            let bound = 0.5 * (c.spacing() / angle).powi(2);
            let rel = (discrete - exact).abs() / exact;
            assert!(
                rel < bound,
                "s = {s}: {discrete} vs {exact} ({rel:e} > {bound:e})"
            );
            // Converges as the spacing shrinks, towards the closed form.
            let finer = c.with_spacing(c.spacing() / 20.0);
            let fine = finer.force(-s, 0.0, &level);
            let rel_fine = (fine - exact).abs() / exact;
            let bound_fine = 0.5 * (finer.spacing() / angle).powi(2);
            assert!(
                rel_fine < bound_fine,
                "s = {s}: fine {fine} vs {exact} ({rel_fine:e})"
            );
            assert!(
                rel_fine < 0.01 * rel.max(1e-3),
                "s = {s}: no convergence ({rel_fine:e})"
            );
        }
        // Stiffening: the secant stiffness grows with the sinkage (∝ √s for small s).
        let k1 = c.force(-s0, 0.0, &level) / s0;
        let k4 = c.force(-4.0 * s0, 0.0, &level) / (4.0 * s0);
        assert!((k4 / k1 - 2.0).abs() < 0.05, "{}", k4 / k1);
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
        let full = r * (1.0 - arc.cos());
        for k_s in 1..=400 {
            let s = full * 1.2 * k_s as f64 / 400.0;
            let (f, c) = g.force_and_damping(s);
            let theta = (1.0 - s / r).clamp(-1.0, 1.0).acos().min(arc);
            let exact_f = 2.0 * k * (r * theta.sin() - (r - s) * theta);
            let exact_c = 2.0 * g.damping * theta;
            assert!((f - exact_f).abs() < 1e-8 * w, "s = {s}: F {f} vs {exact_f}");
            assert!((c - exact_c).abs() < 1e-9 * ct, "s = {s}: C {c} vs {exact_c}");
            if s < full {
                assert!((f - level_ground_force(k, r, s)).abs() < 1e-9 * w);
            }
        }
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
    }

    #[test]
    fn potential_energy_is_the_integral_of_the_force() {
        let c = bmp1_like();
        let level = LevelTerrain(0.0, 0.0);
        let (s, ds) = (0.009, 1e-7);
        let dv = (c.potential_energy(-s - ds, &level) - c.potential_energy(-s + ds, &level)) / (2.0 * ds);
        let f = c.force(-s, 0.0, &level);
        assert!((dv - f).abs() < 1e-5 * f, "{dv} {f}");
        assert_eq!(c.potential_energy(0.001, &level), 0.0);
    }

    /// A step of height h at ground coordinate `at` \[m\] under a wheel at X.
    struct Step {
        x: f64,
        at: f64,
        height: f64,
    }
    impl ContactTerrain for Step {
        fn at(&self, u: f64) -> (f64, f64) {
            (if self.x + u >= self.at { self.height } else { 0.0 }, 0.0)
        }
        fn ceiling(&self) -> f64 {
            self.height.max(0.0)
        }
    }

    #[test]
    fn over_a_step_the_force_builds_over_the_contact_arc() {
        let c = bmp1_like();
        let (h, z_w) = (0.05, -10_000.0 / 1.5e6);
        // The circle touches the edge when the edge is sqrt(R² − (R − h + z_w)²) ahead.
        let r = c.radius();
        let first = (r * r - (r - (h - z_w)).powi(2)).sqrt();
        let force_at = |edge_ahead: f64| {
            c.force(
                z_w,
                0.0,
                &Step {
                    x: 0.0,
                    at: edge_ahead,
                    height: h,
                },
            )
        };
        let on_level = force_at(10.0);
        // Far ahead: only the level ground; just beyond first touch: still that.
        assert!((force_at(first + 0.01) - on_level).abs() < 1e-9 * on_level);
        // The force rises monotonically as the edge comes under the wheel, and each
        // increment is a small part of the final one (no jump to the full load).
        let full = force_at(-1.0);
        let level_step = c.force(z_w - h, 0.0, &LevelTerrain(0.0, 0.0));
        assert!((full - level_step).abs() < 1e-9 * full);
        let mut last = on_level;
        let n = 200;
        let mut largest_jump: f64 = 0.0;
        for k in 0..=n {
            let edge = first - (first + 0.02) * k as f64 / n as f64;
            let f = force_at(edge);
            assert!(f >= last - 1e-9, "force fell at edge {edge}: {f} < {last}");
            largest_jump = largest_jump.max(f - last);
            last = f;
        }
        assert!(
            largest_jump < 0.1 * (full - on_level),
            "{largest_jump} of {}",
            full - on_level
        );
        // A point contact would take the whole step at once at edge = 0.
    }

    #[test]
    fn a_short_pothole_is_bridged() {
        let c = bmp1_like();
        let z_w = -10_000.0 / 1.5e6;
        struct Pothole;
        impl ContactTerrain for Pothole {
            fn at(&self, u: f64) -> (f64, f64) {
                (if u.abs() < 0.005 { -0.05 } else { 0.0 }, 0.0)
            }
            fn ceiling(&self) -> f64 {
                0.0
            }
        }
        let level = c.force(z_w, 0.0, &LevelTerrain(0.0, 0.0));
        let over = c.force(z_w, 0.0, &Pothole);
        // A point contact would lose the ground altogether; the arc keeps most of the
        // load (the central spring over the hole takes its two intervals with it).
        assert!(over > 0.5 * level, "{over} of {level}");
    }

    #[test]
    fn a_static_patch_beyond_the_arc_is_refused() {
        let e = RadialContact::calibrated(0.40, 5f64.to_radians(), 1.5e6, 0.0, 10_000.0).unwrap_err();
        assert!(e.to_string().contains("road_wheels.contact_arc"), "{e}");
    }
}
