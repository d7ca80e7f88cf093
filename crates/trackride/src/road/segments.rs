//! A profile cut into the pieces a contact model integrates over exactly.

use super::*;

/// One stretch of a profile between two ground coordinates, in the form a contact model
/// integrates over exactly (see [`RoadProfile::segments`]). X \[m\] forward, z \[m\] up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Segment {
    /// z = z_from + slope·(X − from) over [from, to].
    Line {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// Height at `from` \[m\].
        z_from: f64,
        /// dz/dX [m/m].
        slope: f64,
    },
    /// A half-round's circle z = sqrt(radius² − (X − centre)²) over
    /// [from, to] ⊂ [centre − radius, centre + radius].
    Circle {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// Ground coordinate of the circle's centre, on the ground \[m\].
        centre: f64,
        /// Its radius \[m\].
        radius: f64,
    },
    /// A smooth stretch over [from, to], read pointwise with
    /// [`RoadProfile::height_and_slope`].
    Curve {
        /// Start \[m\].
        from: f64,
        /// End \[m\].
        to: f64,
        /// The length of its features \[m\]: a sine's wavelength, a bump's length, a
        /// tabulated profile's node spacing, an arc's radius.
        feature: f64,
    },
}
impl RoadProfile {
    /// The profile over [lo, hi] \[m\] as consecutive [`Segment`]s in increasing X: the
    /// straight pieces of grid, file, step, ramp and level stretches, a half-round's
    /// circle, and the smooth rest (sine, half-sine bump, tabulated cubic) as curves. Their
    /// heights are those of [`RoadProfile::height`] (to rounding). Nothing for lo ≥ hi or a
    /// NaN bound.
    pub(crate) fn segments<F: FnMut(Segment)>(&self, lo: f64, hi: f64, mut visit: F) {
        if lo >= hi || lo.is_nan() || hi.is_nan() {
            return;
        }
        fn level<F: FnMut(Segment)>(visit: &mut F, from: f64, to: f64, z: f64) {
            if from < to {
                visit(Segment::Line {
                    from,
                    to,
                    z_from: z,
                    slope: 0.0,
                });
            }
        }
        match &self.shape {
            Shape::Flat => level(&mut visit, lo, hi, 0.0),
            Shape::Sine { wavenumber, .. } => {
                level(&mut visit, lo, hi.min(0.0), 0.0);
                let from = lo.max(0.0);
                if from < hi {
                    visit(Segment::Curve {
                        from,
                        to: hi,
                        feature: TAU / wavenumber,
                    });
                }
            }
            Shape::Step { height, at } => {
                level(&mut visit, lo, hi.min(*at), 0.0);
                level(&mut visit, lo.max(*at), hi, *height);
            }
            Shape::Ramp { height, length, at } => {
                let end = at + length;
                level(&mut visit, lo, hi.min(*at), 0.0);
                let (from, to) = (lo.max(*at), hi.min(end));
                if from < to {
                    let slope = height / length;
                    visit(Segment::Line {
                        from,
                        to,
                        z_from: slope * (from - at),
                        slope,
                    });
                }
                level(&mut visit, lo.max(end), hi, *height);
            }
            Shape::Bump { length, at, .. } => {
                let end = at + length;
                level(&mut visit, lo, hi.min(*at), 0.0);
                let (from, to) = (lo.max(*at), hi.min(end));
                if from < to {
                    visit(Segment::Curve {
                        from,
                        to,
                        feature: *length,
                    });
                }
                level(&mut visit, lo.max(end), hi, 0.0);
            }
            Shape::Bumps(row) => {
                let mut x = lo;
                for (at, end) in row.spans(lo, hi) {
                    let (from, to) = (at.max(x), end.min(hi));
                    if from < to {
                        level(&mut visit, x, from, 0.0);
                        visit(Segment::Curve {
                            from,
                            to,
                            feature: row.length,
                        });
                        x = to;
                    }
                }
                level(&mut visit, x, hi, 0.0);
            }
            Shape::Arcs(arcs) if arcs.depth == 0.0 => {
                // Obstacles do not overlap (spacing ≥ 2H): level ground between circles.
                let (w, last) = (arcs.half_width, arcs.count as f64 - 1.0);
                let first = ((lo - arcs.first - w) / arcs.spacing).ceil().clamp(0.0, last);
                let mut x = lo;
                let mut k = first;
                while k <= last {
                    let c = arcs.first + k * arcs.spacing;
                    if c - w >= hi {
                        break;
                    }
                    let (from, to) = ((c - w).max(x), (c + w).min(hi));
                    if from < to {
                        level(&mut visit, x, from, 0.0);
                        visit(Segment::Circle {
                            from,
                            to,
                            centre: c,
                            radius: arcs.radius,
                        });
                        x = to;
                    }
                    k += 1.0;
                }
                level(&mut visit, x, hi, 0.0);
            }
            Shape::Arcs(arcs) => visit(Segment::Curve {
                from: lo,
                to: hi,
                feature: arcs.radius - arcs.depth,
            }),
            Shape::Hermite(table) => visit(Segment::Curve {
                from: lo,
                to: hi,
                feature: table.grid().1,
            }),
            Shape::Grid {
                x0,
                dx,
                z,
                before,
                after,
                ..
            } => {
                let last = z.len() - 1;
                let end = x0 + last as f64 * dx;
                level(&mut visit, lo, hi.min(*x0), *before);
                let start = lo.max(*x0);
                if start < hi.min(end) {
                    let mut i = (((start - x0) / dx).floor().max(0.0) as usize).min(last - 1);
                    while i < last {
                        let (xa, xb) = (x0 + i as f64 * dx, x0 + (i + 1) as f64 * dx);
                        let (from, to) = (start.max(xa), hi.min(xb));
                        if from >= hi {
                            break;
                        }
                        if from < to {
                            let slope = (z[i + 1] - z[i]) / dx;
                            visit(Segment::Line {
                                from,
                                to,
                                z_from: z[i] + slope * (from - xa),
                                slope,
                            });
                        }
                        i += 1;
                    }
                }
                level(&mut visit, lo.max(end), hi, *after);
            }
            Shape::Points { x: xs, z } => {
                let last = xs.len() - 1;
                level(&mut visit, lo, hi.min(xs[0]), z[0]);
                let start = lo.max(xs[0]);
                if start < hi.min(xs[last]) {
                    let mut i = xs.partition_point(|&v| v <= start).clamp(1, last) - 1;
                    while i < last && xs[i] < hi {
                        let (from, to) = (start.max(xs[i]), hi.min(xs[i + 1]));
                        if from < to {
                            let slope = (z[i + 1] - z[i]) / (xs[i + 1] - xs[i]);
                            visit(Segment::Line {
                                from,
                                to,
                                z_from: z[i] + slope * (from - xs[i]),
                                slope,
                            });
                        }
                        i += 1;
                    }
                }
                level(&mut visit, lo.max(xs[last]), hi, z[last]);
            }
        }
    }
}
