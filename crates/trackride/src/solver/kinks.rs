//! Steps that end on the state-dependent kinks of f ([`OdeSystem::kink_coordinates`]):
//! a damper table's knots, a spring's stops. A step that spans a kink integrates a
//! slope that jumps inside it, which no Runge–Kutta pair's order conditions allow for:
//! its error estimate rejects it, often several times, and the step it finally keeps
//! is short and less accurate than the tolerance promises. An attempt that crosses a
//! knot is therefore cut back to end where the coordinate meets the knot, located on
//! the cubic Hermite interpolant between the attempt's ends (f is continuous across a
//! kink, so the next step starts from there with the slope of either side): before its
//! error is judged at tight tolerances, only when its error rejects it at loose ones
//! (`adaptive.rs`, `KINK_CUTS_UNJUDGED_FROM`).

use super::OdeSystem;

/// Share of a step [-] within which a crossing counts as on the step's end, where a
/// cut aimed (the Hermite location is not exact). Small, because the error estimate
/// hardly sees a kink near the end: on the seed's model over the 30 mm sine with DOP853
/// at rtol 1e-8, a share of 0.02 left an error of 1.4e-8 of range, 1e-3 left 3.5e-9 and
/// 1e-5 left 1.3e-10, for 110 k, 112 k and 116 k evaluations.
const AT_THE_END: f64 = 1e-5;

/// Share of the step the controller wanted [-] within which a coordinate's crossing
/// counts as on the step's start: the knot the last cut ended on, which the landing may have fallen just short
/// of. One further in is cut to, since a kink just after the start makes the error
/// estimate reject the step again and again as it shrinks.
const AT_THE_START: f64 = 1e-6;

/// The kink coordinates' segments at the step's start and at the attempt's end, and
/// the scratch buffers of the location.
#[derive(Debug, Clone, Default)]
pub(super) struct Kinks {
    /// Per coordinate, the knots that bound its value at the step's start: lower ≤ c <
    /// upper (infinite beyond the end knots).
    bounds: Vec<(f64, f64)>,
    /// Whether `bounds` and `values_start` are those of the stepper's present state.
    known: bool,
    /// Whether `rates_start` is.
    rates_known: bool,
    /// Whether the last attempt ended past a knot of some coordinate.
    ended_past: bool,
    /// The coordinates at the attempt's end.
    values: Vec<f64>,
    /// The coordinates at the step's start.
    values_start: Vec<f64>,
    /// The coordinates on the interpolant.
    probe: Vec<f64>,
    /// The coordinates' rates at the step's start [their units per second].
    rates_start: Vec<f64>,
    /// Per coordinate, the knot the last attempt may cross and the share of the step by
    /// which it is past it on the interpolant (1: at the end).
    suspect: Vec<Option<(f64, f64)>>,
    state: Vec<f64>,
    f_end: Vec<f64>,
    /// Whether the last attempt's location evaluated `f_end` = f(t_full, y1) itself, so
    /// that a pair which evaluates that slope only on acceptance can take it.
    evaluated_end: bool,
}

/// The knots that bound c: the largest ≤ c and the smallest > c, infinite where there
/// is none (NaN lies below every knot).
#[inline]
fn bounds(knots: &[f64], c: f64) -> (f64, f64) {
    let s = knots.partition_point(|&k| k <= c);
    (
        s.checked_sub(1).map_or(f64::NEG_INFINITY, |i| knots[i]),
        knots.get(s).copied().unwrap_or(f64::INFINITY),
    )
}

impl Kinks {
    /// Buffers for `coordinates` kink coordinates of a system of `dim` states.
    pub fn resize(&mut self, coordinates: usize, dim: usize) {
        self.bounds.resize(coordinates, (0.0, 0.0));
        self.values.resize(coordinates, 0.0);
        self.values_start.resize(coordinates, 0.0);
        self.probe.resize(coordinates, 0.0);
        self.rates_start.resize(coordinates, 0.0);
        self.suspect.resize(coordinates, None);
        let scratch = if coordinates > 0 { dim } else { 0 };
        self.state.resize(scratch, 0.0);
        self.f_end.resize(scratch, 0.0);
        self.known = false;
        self.ended_past = false;
        self.evaluated_end = false;
    }

    /// Whether the system has kinks to watch.
    #[inline]
    pub fn watched(&self) -> bool {
        !self.bounds.is_empty()
    }

    /// The stepper's state changed other than by an accepted step (a start, a restart).
    pub fn forget(&mut self) {
        self.known = false;
        self.evaluated_end = false;
    }

    /// f(t_full, y1) of the last attempt, if its location evaluated it (see
    /// [`Kinks::locate`]).
    pub fn end_slope(&self) -> Option<&[f64]> {
        self.evaluated_end.then_some(&self.f_end[..])
    }

    /// Whether the last attempt ended past a knot of some coordinate (in another
    /// segment than its start): a step cut to a kink that ends short of it did not.
    pub fn crossed(&self) -> bool {
        self.ended_past
    }

    /// Takes the last attempt's end as the new start: that attempt was accepted.
    #[inline]
    pub fn accept(&mut self) {
        if self.ended_past {
            self.known = false;
        } else {
            // The same segments; the new start's slope is not known before the pair has
            // evaluated it.
            std::mem::swap(&mut self.values_start, &mut self.values);
            self.rates_known = false;
        }
    }

    /// Whether an attempt of h \[s\] from (t, y) with slope `f0` = f(t, y) to `y1` may
    /// cross a knot: a coordinate ends in another segment than it started in, or the
    /// parabola through its start, its start's rate and its end turns past a knot inside
    /// the step (a coordinate whose ends lie in one segment may still cross a knot and come
    /// back). Cheap; [`Kinks::locate`] then finds where, for this attempt only.
    pub fn suspects<S: OdeSystem>(
        &mut self,
        sys: &S,
        (t, h): (f64, f64),
        y: &[f64],
        f0: &[f64],
        y1: &[f64],
    ) -> bool {
        if !self.known {
            sys.kink_values(t, y, &mut self.values_start);
            for (j, b) in self.bounds.iter_mut().enumerate() {
                *b = bounds(sys.kink_knots(j), self.values_start[j]);
            }
            self.known = true;
            self.rates_known = false;
        }
        if !self.rates_known {
            sys.kink_rates(t, y, f0, &mut self.rates_start);
            self.rates_known = true;
        }
        self.evaluated_end = false;
        sys.kink_values(t + h, y1, &mut self.values);
        let (mut flagged, mut past) = (false, false);
        for j in 0..self.bounds.len() {
            let ((lower, upper), c0, c1) = (self.bounds[j], self.values_start[j], self.values[j]);
            self.suspect[j] = if c1 >= upper {
                past = true;
                Some((upper, 1.0))
            } else if c1 < lower {
                past = true;
                Some((lower, 1.0))
            } else {
                // The parabola's slope at the start and at the end differ in sign: it
                // turns inside the step.
                let slope = self.rates_start[j] * h;
                let chord = c1 - c0;
                if slope * (2.0 * chord - slope) < 0.0 {
                    let curve = chord - slope;
                    let turn = -slope / (2.0 * curve);
                    let peak = c0 + turn * (slope + curve * turn);
                    if peak >= upper {
                        Some((upper, turn))
                    } else if peak < lower {
                        Some((lower, turn))
                    } else {
                        None
                    }
                } else {
                    None
                }
            };
            flagged |= self.suspect[j].is_some();
        }
        self.ended_past = past;
        flagged
    }

    /// For the attempt that [`Kinks::suspects`] just flagged (its stages evaluated no later
    /// than `t_full`; the controller wanted a step of `wanted`): the fraction of h at which
    /// a coordinate first meets a knot on the attempt's cubic Hermite interpolant, if that
    /// is inside the step (further than [`AT_THE_START`] and [`AT_THE_END`] from its ends),
    /// and the right-hand-side calls made: f(t_full, y1) for the interpolant, unless the
    /// pair's stages gave it (`end_slope`).
    #[allow(clippy::too_many_arguments)]
    pub fn locate<S: OdeSystem>(
        &mut self,
        sys: &S,
        (t, h, t_full, wanted): (f64, f64, f64, f64),
        y: &[f64],
        f0: &[f64],
        y1: &[f64],
        end_slope: Option<&[f64]>,
    ) -> (Option<f64>, u64) {
        let evaluations = match end_slope {
            Some(k) => {
                let n = self.f_end.len();
                self.f_end.copy_from_slice(&k[..n]);
                0
            }
            None => {
                sys.rhs(t_full, y1, &mut self.f_end);
                self.evaluated_end = true;
                1
            }
        };
        let mut first = 1.0f64;
        for j in 0..self.bounds.len() {
            let Some((knot, reach)) = self.suspect[j] else {
                continue;
            };
            let g0 = self.values_start[j] - knot;
            let g_reach = if reach == 1.0 {
                self.values[j] - knot
            } else {
                self.hermite(sys, (t, h), y, f0, y1, reach);
                self.probe[j] - knot
            };
            if (g_reach < 0.0) == (g0 < 0.0) && g_reach != 0.0 {
                // The turning point does not reach the knot after all.
                continue;
            }
            let at = self.root(sys, (t, h), y, f0, y1, j, knot, (g0, reach, g_reach));
            // A knot at the start is the one the last cut ended on, not a crossing; the
            // share is of the step the controller wanted, so that a cut within a cut
            // does not chase the same knot into ever shorter steps.
            if at * h > AT_THE_START * wanted {
                first = first.min(at);
            }
        }
        if first >= 1.0 - AT_THE_END {
            (None, evaluations)
        } else {
            (Some(first), evaluations)
        }
    }

    /// The coordinates at θ·h into the step on its cubic Hermite interpolant, into `probe`.
    fn hermite<S: OdeSystem>(
        &mut self,
        sys: &S,
        (t, h): (f64, f64),
        y: &[f64],
        f0: &[f64],
        y1: &[f64],
        m: f64,
    ) {
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * m) * (1.0 - m) * (1.0 - m),
            m * (1.0 - m) * (1.0 - m),
            m * m * (3.0 - 2.0 * m),
            m * m * (m - 1.0),
        );
        for i in 0..y.len() {
            self.state[i] = h00 * y[i] + h01 * y1[i] + h * (h10 * f0[i] + h11 * self.f_end[i]);
        }
        sys.kink_values(t + m * h, &self.state, &mut self.probe);
    }

    /// The fraction θ ∈ [0, b] of the step at which coordinate j meets `knot` on the
    /// cubic Hermite interpolant of the step, by the Illinois variant of regula falsi
    /// from g(0) = g0 and g(b) = gb of opposite signs (or one of them zero).
    #[allow(clippy::too_many_arguments)]
    fn root<S: OdeSystem>(
        &mut self,
        sys: &S,
        (t, h): (f64, f64),
        y: &[f64],
        f0: &[f64],
        y1: &[f64],
        j: usize,
        knot: f64,
        (g0, b, gb): (f64, f64, f64),
    ) -> f64 {
        let (mut a, mut b, mut ga, mut gb) = (0.0, b, g0, gb);
        if ga == 0.0 {
            return 0.0;
        }
        let mut m = b;
        let mut kept = 0i8;
        // The location needs a few digits of θ only: the step that is cut to it ends
        // near its knot at worst, and the next start cuts again if it fell short.
        for _ in 0..50 {
            if gb == 0.0 || b - a <= 1e-7 {
                break;
            }
            m = (a * gb - b * ga) / (gb - ga);
            if !(m > a && m < b) {
                m = 0.5 * (a + b);
            }
            self.hermite(sys, (t, h), y, f0, y1, m);
            let gm = self.probe[j] - knot;
            if gm == 0.0 {
                break;
            }
            if (gm < 0.0) == (ga < 0.0) {
                (a, ga) = (m, gm);
                if kept == 1 {
                    gb *= 0.5;
                }
                kept = 1;
            } else {
                (b, gb) = (m, gm);
                if kept == -1 {
                    ga *= 0.5;
                }
                kept = -1;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::Kinks;
    use crate::solver::testing::run;
    use crate::solver::{OdeSystem, SolverSettings};

    /// x'' = −x below x = K and −x − a·(x − K) above it: a spring that stiffens at K, so
    /// that f is continuous but its slope jumps there. From x = 0, v = 1 the motion
    /// is sin t up to K, a faster harmonic arc above it, and sin again after.
    struct Stiffening {
        knee: f64,
        extra: f64,
        watched: bool,
    }

    impl OdeSystem for Stiffening {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = -y[0] - self.extra * (y[0] - self.knee).max(0.0);
        }
        fn kink_coordinates(&self) -> usize {
            usize::from(self.watched)
        }
        fn kink_values(&self, _t: f64, y: &[f64], c: &mut [f64]) {
            c[0] = y[0];
        }
        fn kink_knots(&self, _j: usize) -> &[f64] {
            std::slice::from_ref(&self.knee)
        }
    }

    impl Stiffening {
        /// The closed-form x(t) for t after the arc above the knee.
        fn after_the_arc(&self, t: f64) -> f64 {
            let (k, a) = (self.knee, self.extra);
            let t1 = k.asin();
            let w = (1.0 + a).sqrt();
            // Above the knee x − x_e = R·cos(w·τ − φ) about x_e = a·K/(1 + a), from x = K
            // with v = cos t1: back at K after τ = 2φ/w, moving down at the same speed.
            let xe = a * k / (1.0 + a);
            let phi = (t1.cos() / w).atan2(k - xe);
            let t2 = t1 + 2.0 * phi / w;
            (t - t2 + std::f64::consts::PI - t1).sin()
        }
    }

    /// The worst error against the closed form over the samples after the arc, and the
    /// counters.
    fn solve(sys: &Stiffening, settings: SolverSettings) -> (f64, crate::solver::SolverStats) {
        let (trace, stats, _) = run(settings, sys, 0.0, &[0.0, 1.0], 4.0, 0.05, &[]).unwrap();
        let worst = trace
            .iter()
            .filter(|(t, _)| *t > 2.5)
            .map(|(t, y)| (y[0] - sys.after_the_arc(*t)).abs())
            .fold(0.0, f64::max);
        (worst, stats)
    }

    #[test]
    fn locating_a_kink_costs_no_evaluation_a_first_same_as_last_pair_made() {
        // The location's interpolant needs f at the attempt's end, which these pairs'
        // last stage is: every call is a stage, as without kinks.
        type Pair = fn(f64, f64) -> SolverSettings;
        let pairs: [(&str, Pair, u64); 3] = [
            ("dopri5", SolverSettings::dopri5, 6),
            ("tsit5", SolverSettings::tsit5, 6),
            ("vern6", SolverSettings::vern6, 8),
        ];
        for (name, settings, per_attempt) in pairs {
            let mut stops = 0;
            for knee in [0.3, 0.5, 0.7, 0.9, 0.995] {
                for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
                    let sys = Stiffening {
                        knee,
                        extra: 3.0,
                        watched: true,
                    };
                    // Sampled at the ends only, where steps land: Vern6's dense output
                    // would add stages of its own between.
                    let (_, s, _) =
                        run(settings(rtol, rtol * 1e-2), &sys, 0.0, &[0.0, 1.0], 4.0, 4.0, &[]).unwrap();
                    let attempts = s.accepted_steps + s.rejected_steps + s.kink_stops;
                    // f(y0) and the initial step's probe, then the stages.
                    assert_eq!(s.rhs_evaluations, 2 + per_attempt * attempts, "{name}: {s:?}");
                    stops += s.kink_stops;
                }
            }
            assert!(stops >= 40, "{name}: {stops} kink stops");
        }
    }

    /// The stepper's two calls for an attempt of h from (t, y) whose stages are `st`.
    fn crossing(
        kinks: &mut Kinks,
        sys: &Stiffening,
        (t, h): (f64, f64),
        y: &[f64],
        st: &crate::solver::dopri5::Stages,
        end_slope: Option<&[f64]>,
    ) -> (Option<f64>, u64) {
        if kinks.suspects(sys, (t, h), y, &st.k[0], &st.y1) {
            kinks.locate(sys, (t, h, t + h, h), y, &st.k[0], &st.y1, end_slope)
        } else {
            (None, 0)
        }
    }

    #[test]
    fn dop853_takes_the_end_slope_its_location_evaluated() {
        use crate::solver::dopri5::Stages;
        use crate::solver::pair::{Dop853, Pair};
        // An attempt from x = 0.29, just below the knee at 0.3, to beyond it.
        let sys = Stiffening {
            knee: 0.3,
            extra: 3.0,
            watched: true,
        };
        let (t, h, y) = (0.0, 0.05, [0.29, 0.95]);
        let mut st = Stages::new(2);
        sys.rhs(t, &y, &mut st.k[0]);
        Dop853::stages(&sys, &y, h, t, t + h, &mut st);
        let mut kinks = Kinks::default();
        kinks.resize(1, 2);
        let (at, calls) = crossing(&mut kinks, &sys, (t, h), &y, &st, None);
        assert!(at.is_some_and(|a| a > 0.0 && a < 1.0), "{at:?}");
        assert_eq!(calls, 1);
        let mut f_end = [0.0; 2];
        sys.rhs(t + h, &st.y1, &mut f_end);
        assert_eq!(kinks.end_slope(), Some(&f_end[..]));
        // The accepted step takes it: no call.
        assert_eq!(Dop853::accept(&sys, t + h, &mut st, kinks.end_slope()), 0);
        assert_eq!(&st.k[12][..2], &f_end[..]);
        // Given the slope, the location calls nothing and keeps none to hand on.
        let (again, calls) = crossing(&mut kinks, &sys, (t, h), &y, &st, Some(&f_end));
        assert_eq!((again, calls), (at, 0));
        assert_eq!(kinks.end_slope(), None);
        // Nor does an attempt that crosses nothing.
        kinks.forget();
        let short = 1e-3;
        Dop853::stages(&sys, &y, short, t, t + short, &mut st);
        let (none, calls) = crossing(&mut kinks, &sys, (t, short), &y, &st, None);
        assert_eq!((none, calls), (None, 0));
        assert_eq!(kinks.end_slope(), None);
    }

    #[test]
    fn steps_end_on_a_kink_and_keep_the_tolerance() {
        // A knee crossed halfway up (two crossings far apart) and one just below the top
        // (an arc of 0.1 s, shorter than DOP853's steps: both ends of such a step lie below
        // the knee, and only the turning point shows the crossing).
        for knee in [0.5, 0.995] {
            for (name, settings) in [
                ("dop853", SolverSettings::dop853(1e-9, 1e-11)),
                ("tsit5", SolverSettings::tsit5(1e-8, 1e-10)),
                ("vern6", SolverSettings::vern6(1e-9, 1e-11)),
            ] {
                let watched = Stiffening {
                    knee,
                    extra: 3.0,
                    watched: true,
                };
                let blind = Stiffening {
                    watched: false,
                    ..watched
                };
                let ((e_w, s_w), (e_b, s_b)) = (solve(&watched, settings), solve(&blind, settings));
                eprintln!("{name} knee {knee}: watched {e_w:.2e} {s_w:?}; blind {e_b:.2e} {s_b:?}");
                assert!(s_w.kink_stops >= 2, "{name} knee {knee}: {s_w:?}");
                assert_eq!(s_b.kink_stops, 0);
                let rtol = settings.method.tolerances().unwrap().0;
                assert!(e_w < 20.0 * rtol, "{name} knee {knee}: error {e_w:.2e}");
                // Steps over the kink are rejected again and again.
                assert!(
                    s_w.rhs_evaluations < s_b.rhs_evaluations && s_w.rejected_steps < s_b.rejected_steps,
                    "{name} knee {knee}: {s_w:?} vs {s_b:?}"
                );
            }
        }
    }
}
