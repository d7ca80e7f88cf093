//! Dense output: the state anywhere inside an accepted step, from what the step
//! computed anyway, so that output never shortens a step.
//!
//! * Dormand–Prince: Shampine's fifth-order-continuous interpolant, Hairer's
//!   `contd5`. Its five coefficients per state are computed only for steps that
//!   something is sampled in.
//! * RK4: the cubic Hermite interpolant from the end-point values and slopes,
//!   which RK4 has at no extra cost since f(y_{n+1}) is the next step's k1.

use super::dopri5::Slopes;
use super::tableau::SHAMPINE;

/// Shampine's interpolant of a Dormand–Prince step y0 → y1 over h \[s\].
#[derive(Debug, Clone, Copy)]
pub(super) struct Contd5<'a> {
    pub h: f64,
    pub y0: &'a [f64],
    pub y1: &'a [f64],
    pub k: Slopes<'a>,
}

impl Contd5<'_> {
    /// The five `contd5` coefficients of component i.
    #[inline(always)]
    fn coefficients(&self, i: usize) -> [f64; 5] {
        let [d1, d3, d4, d5, d6, d7] = SHAMPINE;
        let Slopes {
            k1,
            k3,
            k4,
            k5,
            k6,
            k7,
        } = self.k;
        let (h, y0) = (self.h, self.y0[i]);
        let ydiff = self.y1[i] - y0;
        let bspl = h * k1[i] - ydiff;
        [
            y0,
            ydiff,
            bspl,
            ydiff - h * k7[i] - bspl,
            h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]),
        ]
    }

    /// Writes the coefficients of every component into `cont`, for many samples in one step.
    pub fn fill(&self, cont: &mut [Vec<f64>; 5]) {
        let [c0, c1, c2, c3, c4] = cont;
        self.fill_slices(c0, c1, c2, c3, c4);
    }

    // The outputs are separate arguments so that the compiler knows they alias
    // nothing and vectorises the loop.
    fn fill_slices(&self, c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], c3: &mut [f64], c4: &mut [f64]) {
        let n = self.y0.len();
        let p = Contd5 {
            y1: &self.y1[..n],
            k: self.k.prefix(n),
            ..*self
        };
        let (c0, c1, c2, c3, c4) = (
            &mut c0[..n],
            &mut c1[..n],
            &mut c2[..n],
            &mut c3[..n],
            &mut c4[..n],
        );
        for i in 0..n {
            [c0[i], c1[i], c2[i], c3[i], c4[i]] = p.coefficients(i);
        }
    }

    /// The state at the fraction s of the step from coefficients made by [`Contd5::fill`].
    pub fn eval_filled(cont: &[Vec<f64>; 5], s: f64, out: &mut [f64]) {
        let n = out.len();
        let [c0, c1, c2, c3, c4] = cont;
        let (c0, c1, c2, c3, c4) = (&c0[..n], &c1[..n], &c2[..n], &c3[..n], &c4[..n]);
        let s1 = 1.0 - s;
        for i in 0..n {
            out[i] = c0[i] + s * (c1[i] + s1 * (c2[i] + s * (c3[i] + s1 * c4[i])));
        }
    }

    /// The state at the fraction s of the step, computing the coefficients on the
    /// way (the same numbers as through [`Contd5::fill`]), for a single sample.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        let s1 = 1.0 - s;
        for (i, o) in out.iter_mut().enumerate() {
            let [c0, c1, c2, c3, c4] = self.coefficients(i);
            *o = c0 + s * (c1 + s1 * (c2 + s * (c3 + s1 * c4)));
        }
    }
}

/// The cubic Hermite interpolant of an RK4 step over h \[s\] from y0 with slope
/// f0 to y1 with slope f1.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hermite<'a> {
    pub h: f64,
    pub y0: &'a [f64],
    pub f0: &'a [f64],
    pub y1: &'a [f64],
    pub f1: &'a [f64],
}

impl Hermite<'_> {
    /// The state at the fraction s of the step.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        let n = out.len();
        let (y0, f0, y1, f1) = (&self.y0[..n], &self.f0[..n], &self.y1[..n], &self.f1[..n]);
        let h = self.h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * h;
        let h01 = 3.0 * s2 - 2.0 * s3;
        let h11 = (s3 - s2) * h;
        for i in 0..n {
            out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
        }
    }
}

/// The interpolant of one step, by method.
#[derive(Debug)]
pub(super) enum Dense<'a> {
    /// Dormand–Prince, with room for its coefficients, made on the first sample.
    Dopri5 {
        poly: Contd5<'a>,
        cont: &'a mut [Vec<f64>; 5],
        filled: bool,
    },
    /// RK4.
    Hermite(Hermite<'a>),
}

/// An accepted step and its dense output, as the observer of
/// [`Stepper::advance_to`](super::Stepper::advance_to) sees it.
#[derive(Debug)]
pub struct Step<'a> {
    pub(super) start: f64,
    pub(super) end: f64,
    pub(super) last: bool,
    pub(super) y_end: &'a [f64],
    pub(super) dense: Dense<'a>,
}

impl Step<'_> {
    /// Time at the start of the step \[s\].
    pub fn start(&self) -> f64 {
        self.start
    }

    /// Time at the end of the step \[s\].
    pub fn end(&self) -> f64 {
        self.end
    }

    /// The state at [`Step::end`].
    pub fn state(&self) -> &[f64] {
        self.y_end
    }

    /// Whether this step ends the call: it lands on the `t_end` of
    /// [`Stepper::advance_to`](super::Stepper::advance_to), the end of the integration.
    pub fn is_last(&self) -> bool {
        self.last
    }

    /// Writes the state at time `t` \[s\] into `out` (len = the dimension): from the
    /// dense output inside the step, the end state itself at or after its end, the
    /// start state before its start.
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        let Some(s) = fraction(self.start, self.end, t) else {
            out.copy_from_slice(self.y_end);
            return;
        };
        match &mut self.dense {
            Dense::Dopri5 { poly, cont, filled } => {
                if !*filled {
                    poly.fill(cont);
                    *filled = true;
                }
                Contd5::eval_filled(cont, s, out);
            }
            Dense::Hermite(p) => p.eval(s, out),
        }
    }
}

/// The fraction s ∈ [0, 1) of the step [start, end] \[s\] at which t lies (0 before
/// it), or None at or after its end, where the end state itself is exact.
#[inline]
pub(super) fn fraction(start: f64, end: f64, t: f64) -> Option<f64> {
    (t < end).then(|| ((t - start) / (end - start)).max(0.0))
}
