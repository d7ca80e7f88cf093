//! Contact filters of a profile: the rigid disc's envelope and the window ceiling that
//! lets a contact patch skip ground it cannot touch.

use super::*;

impl RoadProfile {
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
            Shape::Arcs(arcs) => constant(arcs.radius - arcs.depth),
            Shape::Bumps(row) => constant(row.height.max(0.0)),
            Shape::Points { z, .. } => constant(z.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            // A cubic between nodes overshoots them by at most a quarter of its end slopes'
            // reach.
            Shape::Hermite(table) => {
                let cells = (0..table.len()).map(|i| table.cell(i));
                let top = cells.clone().fold(table.after(), |a, c| a.max(c[0]));
                let steep = cells.fold(0.0_f64, |a, c| a.max(c[1].abs()));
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
    /// Half-rounds get their envelope in closed form, not sampled: the disc of radius R
    /// touches an obstacle's circle (radius H, centre X_c on the ground) where the two
    /// circles' centres are R + H apart, so its centre runs on the circle of radius R + H
    /// about X_c: e(X) = sqrt((R + H)² − (X − X_c)²) − R over |X − X_c| ≤ sqrt(H² + 2RH),
    /// 0 (the disc on the ground) beyond. The contact point, on the line of centres, is
    /// always on the upper half of the obstacle's circle (the disc's centre is above the
    /// ground), so the disc never reaches the obstacle's feet; the envelope leaves the
    /// ground with the slope sqrt(H² + 2RH)/R. Of several obstacles the nearest's holds.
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
        if let Shape::Arcs(arcs) = &self.shape {
            if arcs.depth == 0.0 && r > 0.0 {
                let hull = Arcs::new(arcs.radius + r, r, arcs.first, arcs.count, arcs.spacing);
                return RoadProfile {
                    shape: Shape::Arcs(hull),
                    length: x_end.max(self.length),
                };
            }
        }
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
}
