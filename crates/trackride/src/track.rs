//! The track's ground run as an elastic belt (a super-element after Dhir & Sankar, 1994
//! and 1995): from the front end (idler or sprocket, fixed to the hull), under every road
//! wheel, to the rear end.
//!
//! The run is the polyline through the two ends and the wheels' lowest points (small
//! angles: horizontal positions are fixed, heights move). Its length is
//! L = Σ_k √(Δx_k² + Δz_k²) and its tension T = max(0, T0 + k_belt·(L − L_static)), with
//! T0 the static tension and L_static the length at static equilibrium. The belt acts on
//! the vehicle through the generalised forces −T·∂L/∂q: on wheel j, between segments
//! j−1 and j (sines s_k = Δz_k/len_k, Δz_k = z_k − z_{k+1}, vertices front to rear),
//! Q_j = T·(s_{j−1} − s_j), so a wheel in a dip is held up and one on a crest pulled down;
//! the ends pull the hull towards the run, Q_front = −T·s_0 and Q_rear = T·s_n at their
//! x. The forces are internal (they sum to zero) and derive from the stored energy
//! V = T0·ΔL + ½·k_belt·ΔL² while taut (constant once slack).
//!
//! The belt is held against every wheel (by the ground under it or by its own tension),
//! so it also pulls down a wheel that is lifted above its neighbours: a simplification of
//! the super-element that keeps the force continuous.

use serde::{Deserialize, Serialize};

use crate::error::{within, Error, Result};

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

impl TrackSpec {
    /// A track whose every value is still to be set (NaN), for building one key by key.
    pub(crate) fn unset() -> TrackSpec {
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
    pub(crate) fn fields(&self) -> [(&'static str, f64); 7] {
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
    pub(crate) fn validate(&self, x: &[f64]) -> Result<()> {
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

/// One end of the ground run: fixed to the hull at `x` forward of the CG \[m\]; its height
/// is z_b + x·φ + `offset` \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
struct BeltEnd {
    x: f64,
    offset: f64,
}

/// Forces of the belt on the vehicle at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BeltLoad {
    /// Tension T \[N\], ≥ 0.
    pub tension: f64,
    /// Current length of the ground run L \[m\].
    pub length: f64,
    /// Vertical force of the two ends on the hull \[N\], up positive.
    pub hull_force: f64,
    /// Their moment about the CG's lateral axis \[N·m\], nose-up positive.
    pub hull_moment: f64,
}

/// The track's ground run of one side.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackBelt {
    tension: f64,
    stiffness: f64,
    front: BeltEnd,
    rear: BeltEnd,
    /// Heights of the ends above the ground at static equilibrium \[m\].
    front_height: f64,
    rear_height: f64,
    static_length: f64,
}

impl TrackBelt {
    /// The belt of `spec`, with the ends at their static heights above level ground; call
    /// [`TrackBelt::fix_to_hull`] with the static equilibrium before integrating.
    pub fn new(spec: &TrackSpec) -> TrackBelt {
        let idler = (spec.idler_x, spec.idler_height);
        let sprocket = (spec.sprocket_x, spec.sprocket_height);
        let (front, rear) = if idler.0 > sprocket.0 {
            (idler, sprocket)
        } else {
            (sprocket, idler)
        };
        TrackBelt {
            tension: spec.tension,
            stiffness: spec.belt_stiffness,
            front: BeltEnd {
                x: front.0,
                offset: front.1,
            },
            rear: BeltEnd {
                x: rear.0,
                offset: rear.1,
            },
            front_height: front.1,
            rear_height: rear.1,
            static_length: f64::NAN,
        }
    }

    /// Static tension T0 \[N\].
    pub fn static_tension(&self) -> f64 {
        self.tension
    }

    /// Positions of the front and rear ends forward of the CG \[m\].
    pub fn end_x(&self) -> (f64, f64) {
        (self.front.x, self.rear.x)
    }

    /// Heights of the front and rear ends above the ground at static equilibrium \[m\].
    pub fn end_heights(&self) -> (f64, f64) {
        (self.front_height, self.rear_height)
    }

    /// Fixes the ends to the hull so that at the static equilibrium (`z_b` \[m\], `phi`
    /// \[rad\], wheel heights `z_wheel` \[m\], wheels at `x` \[m\]) they are at their static
    /// heights, and records the run's length there as L_static.
    ///
    /// `ground` \[m\] is the height of the ground under the front and the rear wheel at
    /// rest: the ends' heights are above it.
    pub fn fix_to_hull(&mut self, z_b: f64, phi: f64, x: &[f64], z_wheel: &[f64], ground: (f64, f64)) {
        let (front, rear) = (self.front_height + ground.0, self.rear_height + ground.1);
        self.front.offset = front - (z_b + self.front.x * phi);
        self.rear.offset = rear - (z_b + self.rear.x * phi);
        let mut q = vec![0.0; x.len()];
        let (length, _, _) = self.forces_between(front, rear, x, z_wheel, self.tension, &mut q[..x.len()]);
        self.static_length = length;
    }

    /// Length of the ground run at static equilibrium \[m\] (NaN before
    /// [`TrackBelt::fix_to_hull`]).
    #[cfg(test)]
    pub fn static_length(&self) -> f64 {
        self.static_length
    }

    /// Tension \[N\] at run length `length` \[m\].
    #[inline]
    pub fn tension_at(&self, length: f64) -> f64 {
        (self.tension + self.stiffness * (length - self.static_length)).max(0.0)
    }

    /// Energy stored in the belt \[J\] at run length `length` \[m\], zero at L_static: the
    /// integral of the tension over the length.
    pub fn stored_energy(&self, length: f64) -> f64 {
        let dl = length - self.static_length;
        if self.stiffness > 0.0 {
            let slack = -self.tension / self.stiffness;
            if dl > slack {
                self.tension * dl + 0.5 * self.stiffness * dl * dl
            } else {
                -0.5 * self.tension * self.tension / self.stiffness
            }
        } else {
            self.tension * dl
        }
    }

    /// Vertical forces \[N, up\] of the belt on each wheel (written to `wheel_force`) and on
    /// the hull, with the ends moving with the hull (`z_b` \[m\], `phi` \[rad\]).
    #[inline]
    pub fn load(&self, z_b: f64, phi: f64, x: &[f64], z_wheel: &[f64], wheel_force: &mut [f64]) -> BeltLoad {
        let z_front = z_b + self.front.x * phi + self.front.offset;
        let z_rear = z_b + self.rear.x * phi + self.rear.offset;
        let (length, q_front, q_rear) =
            self.forces_between(z_front, z_rear, x, z_wheel, f64::NAN, wheel_force);
        let tension = self.tension_at(length);
        BeltLoad {
            tension,
            length,
            hull_force: q_front + q_rear,
            hull_moment: self.front.x * q_front + self.rear.x * q_rear,
        }
    }

    /// The belt's forces on the wheels (written to `wheel_force`) with the ends held at
    /// the heights `z_front`, `z_rear` \[m\]: returns (L, Q_front, Q_rear). The tension is
    /// `tension` \[N\] if it is a number, else the one the length gives.
    #[inline]
    pub fn forces_between(
        &self,
        z_front: f64,
        z_rear: f64,
        x: &[f64],
        z_wheel: &[f64],
        tension: f64,
        wheel_force: &mut [f64],
    ) -> (f64, f64, f64) {
        let n = z_wheel.len();
        let (x, wheel_force) = (&x[..n], &mut wheel_force[..n]);
        // The sine of the segment ending at wheel j waits in wheel_force[j] until the
        // tension is known (no scratch buffer to clear on every evaluation).
        let segment = |xa: f64, za: f64, xb: f64, zb: f64| {
            let (dx, dz) = (xa - xb, za - zb);
            let length = (dx * dx + dz * dz).sqrt();
            (length, dz / length)
        };
        let (mut length, first) = segment(self.front.x, z_front, x[0], z_wheel[0]);
        for k in 1..n {
            let (l, sine) = segment(x[k - 1], z_wheel[k - 1], x[k], z_wheel[k]);
            length += l;
            wheel_force[k] = sine;
        }
        let (l, last) = segment(x[n - 1], z_wheel[n - 1], self.rear.x, z_rear);
        length += l;
        let t = if tension.is_nan() {
            self.tension_at(length)
        } else {
            tension
        };
        let mut before = first;
        for j in 0..n {
            let after = if j + 1 < n { wheel_force[j + 1] } else { last };
            wheel_force[j] = t * (before - after);
            before = after;
        }
        (length, -t * first, t * last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> TrackSpec {
        TrackSpec {
            tension: 6000.0,
            belt_stiffness: 2e6,
            thickness: 0.03,
            idler_x: -2.6,
            idler_height: 0.35,
            sprocket_x: 2.35,
            sprocket_height: 0.40,
        }
    }

    const X: [f64; 4] = [1.5, 0.5, -0.5, -1.5];

    #[test]
    fn forces_on_a_kinked_line_are_the_tension_times_the_segment_sines() {
        let belt = TrackBelt::new(&spec());
        // Wheel 2 in a dip of 30 mm, wheel 3 on a crest of 20 mm.
        let z = [0.0, -0.03, 0.02, 0.0];
        let (zf, zr) = (0.4, 0.35);
        let t = 5000.0;
        let mut q = [0.0; 4];
        let (length, qf, qr) = belt.forces_between(zf, zr, &X, &z, t, &mut q);
        let pts = [
            (2.35, zf),
            (X[0], z[0]),
            (X[1], z[1]),
            (X[2], z[2]),
            (X[3], z[3]),
            (-2.6, zr),
        ];
        let sine = |k: usize| {
            let (dx, dz) = (pts[k].0 - pts[k + 1].0, pts[k].1 - pts[k + 1].1);
            dz / dx.hypot(dz)
        };
        for (j, qj) in q.iter().enumerate() {
            let expected = t * (sine(j) - sine(j + 1));
            assert!((qj - expected).abs() < 1e-9, "wheel {j}: {qj} vs {expected}");
        }
        assert!(q[1] > 0.0, "the wheel in the dip is held up: {}", q[1]);
        assert!(q[2] < 0.0, "the wheel on the crest is pulled down: {}", q[2]);
        assert!((qf + t * sine(0)).abs() < 1e-9 && (qr - t * sine(4)).abs() < 1e-9);
        assert!(qf < 0.0 && qr < 0.0, "the raised ends are pulled down");
        // Internal forces: they sum to zero.
        let total = q.iter().sum::<f64>() + qf + qr;
        assert!(total.abs() < 1e-9, "{total}");
        let expected_length: f64 = (0..5)
            .map(|k| (pts[k].0 - pts[k + 1].0).hypot(pts[k].1 - pts[k + 1].1))
            .sum();
        assert!((length - expected_length).abs() < 1e-12);
    }

    #[test]
    fn forces_are_minus_tension_times_the_length_gradient() {
        let belt = TrackBelt::new(&spec());
        let z = [0.01, -0.02, 0.015, -0.005];
        let t = 4000.0;
        let mut q = [0.0; 4];
        let mut scratch = [0.0; 4];
        belt.forces_between(0.4, 0.35, &X, &z, t, &mut q);
        for j in 0..4 {
            let h = 1e-7;
            let (mut up, mut down) = (z, z);
            up[j] += h;
            down[j] -= h;
            let lu = belt.forces_between(0.4, 0.35, &X, &up, t, &mut scratch).0;
            let ld = belt.forces_between(0.4, 0.35, &X, &down, t, &mut scratch).0;
            let gradient = (lu - ld) / (2.0 * h);
            assert!(
                (q[j] + t * gradient).abs() < 1e-6 * t,
                "wheel {j}: {} vs {}",
                q[j],
                -t * gradient
            );
        }
    }

    #[test]
    fn tension_follows_the_length_and_never_pushes() {
        let mut belt = TrackBelt::new(&spec());
        let z = [-0.007; 4];
        belt.fix_to_hull(-0.13, -0.01, &X, &z, (0.0, 0.0));
        let l0 = belt.static_length();
        assert_eq!(belt.tension_at(l0), 6000.0);
        assert!((belt.tension_at(l0 + 1e-3) - 8000.0).abs() < 1e-6);
        assert_eq!(belt.tension_at(l0 - 0.01), 0.0);
        // Stored energy: its derivative is the tension, constant once slack.
        for dl in [-0.01, -1e-3, 0.0, 2e-3] {
            let h = 1e-8;
            let de = (belt.stored_energy(l0 + dl + h) - belt.stored_energy(l0 + dl - h)) / (2.0 * h);
            assert!((de - belt.tension_at(l0 + dl)).abs() < 1e-3, "{dl}: {de}");
        }
        // With the ends fixed to the hull, the static state gives the static heights back.
        let mut q = [0.0; 4];
        let load = belt.load(-0.13, -0.01, &X, &z, &mut q);
        assert!((load.length - l0).abs() < 1e-12 && (load.tension - 6000.0).abs() < 1e-6);
        assert!(
            load.hull_force < 0.0,
            "the ends pull the hull down: {}",
            load.hull_force
        );
    }
}
