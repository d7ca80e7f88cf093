//! Dense output: the state anywhere inside an accepted step, from what the step
//! computed anyway, so that output never shortens a step.
//!
//! * Dormand–Prince: Shampine's fifth-order-continuous interpolant, Hairer's
//!   `contd5`. Its five coefficients per state are computed only for steps that
//!   something is sampled in.
//! * Tsitouras 5(4): its free fourth-order interpolant, a weighted sum of the seven
//!   stages with weights polynomial in the fraction of the step.
//! * DOP853: Hairer's seventh-order `contd8`, whose eight coefficients per state need
//!   three more evaluations of f, made only for steps that something is sampled in.
//! * Verner 6(5): its sixth-order interpolant, a weighted sum of the nine stages and
//!   three more, made only for steps that something is sampled in, as the seven
//!   coefficients of a polynomial in the fraction of the step.
//! * RK4: the cubic Hermite interpolant from the end-point values and slopes,
//!   which RK4 has at no extra cost since f(y_{n+1}) is the next step's k1.

use super::dopri5::Slopes;
use super::pair::{combine, weighted_sum, Ks, PairKind};
use super::tableau::{DOP853_A, DOP853_C, DOP853_D, SHAMPINE, TSIT5_R, VERN6_A, VERN6_C, VERN6_R};
use super::OdeSystem;

/// The buffers of the dense output of a pair's step: the interpolant's coefficients, and
/// the three extra stages of DOP853 or Vern6 with their input.
#[derive(Debug, Clone)]
pub(super) struct DenseWork {
    /// Coefficients per state: Dormand–Prince uses five, Vern6 seven, DOP853 eight.
    pub cont: [Vec<f64>; 8],
    /// DOP853's stages 14…16, or Vern6's 10…12.
    pub k: [Vec<f64>; 3],
    /// The input of those stages.
    pub y: Vec<f64>,
    /// Whether `cont` holds the coefficients of the last accepted step.
    pub filled: bool,
}

impl DenseWork {
    /// Buffers for `dim` states.
    pub fn new(dim: usize) -> Self {
        DenseWork {
            cont: std::array::from_fn(|_| vec![0.0; dim]),
            k: std::array::from_fn(|_| vec![0.0; dim]),
            y: vec![0.0; dim],
            filled: false,
        }
    }

    /// Resizes every buffer to `dim` states.
    pub fn resize(&mut self, dim: usize) {
        for v in self.cont.iter_mut().chain(&mut self.k) {
            v.resize(dim, 0.0);
        }
        self.y.resize(dim, 0.0);
        self.filled = false;
    }
}

/// The dense output of an accepted step of a pair over h \[s\] from (t, y0) to y1, with
/// its slopes in stage order and what the extra stages of DOP853 and Vern6 need: the
/// system, and the counter of its evaluations.
pub(super) struct PairDense<'a> {
    pub kind: PairKind,
    pub h: f64,
    /// Start of the step \[s\].
    pub t: f64,
    /// The latest time f may be evaluated at \[s\] (just left of a breakpoint at the end).
    pub t_full: f64,
    pub y0: &'a [f64],
    pub y1: &'a [f64],
    pub k: Ks<'a>,
    pub work: &'a mut DenseWork,
    pub sys: &'a dyn OdeSystem,
    pub evals: &'a mut u64,
}

impl std::fmt::Debug for PairDense<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PairDense")
            .field("kind", &self.kind)
            .field("h", &self.h)
            .field("t", &self.t)
            .finish_non_exhaustive()
    }
}

impl PairDense<'_> {
    /// The state at the fraction s ∈ [0, 1) of the step.
    pub fn eval(&mut self, s: f64, out: &mut [f64]) {
        match self.kind {
            PairKind::Dopri5 => {
                if !self.work.filled {
                    Contd5 {
                        h: self.h,
                        y0: self.y0,
                        y1: self.y1,
                        k: Slopes::of(&self.k),
                    }
                    .fill(&mut self.work.cont);
                    self.work.filled = true;
                }
                Contd5::eval_filled(&self.work.cont, s, out);
            }
            PairKind::Tsit5 => {
                let b: [f64; 7] = std::array::from_fn(|j| {
                    let [r1, r2, r3, r4] = TSIT5_R[j];
                    s * (r1 + s * (r2 + s * (r3 + s * r4)))
                });
                combine(out, self.y0, self.h, &b, &self.k[..7]);
            }
            PairKind::Dop853 => {
                if !self.work.filled {
                    self.fill_dop853();
                    self.work.filled = true;
                }
                let n = out.len();
                let [c0, c1, c2, c3, c4, c5, c6, c7] = &self.work.cont;
                let s1 = 1.0 - s;
                for i in 0..n {
                    let conrh = c4[i] + s * (c5[i] + s1 * (c6[i] + s * c7[i]));
                    out[i] = c0[i] + s * (c1[i] + s1 * (c2[i] + s * (c3[i] + s1 * conrh)));
                }
            }
            PairKind::Vern6 => {
                if !self.work.filled {
                    self.fill_vern6();
                    self.work.filled = true;
                }
                let n = out.len();
                let [c0, c1, c2, c3, c4, c5, c6, _] = &self.work.cont;
                for i in 0..n {
                    let p = c4[i] + s * (c5[i] + s * c6[i]);
                    out[i] = c0[i] + s * (c1[i] + s * (c2[i] + s * (c3[i] + s * p)));
                }
            }
        }
    }

    /// Vern6's dense output of the step: stages 10…12, then y0 and the six coefficients
    /// h·Σ_i R\[p\]\[i\]·k_i of θ^(p+1), so that each sample costs one polynomial per state.
    fn fill_vern6(&mut self) {
        let n = self.y0.len();
        let (h, t, t_full, y0) = (self.h, self.t, self.t_full, self.y0);
        let k = &self.k;
        let DenseWork {
            cont,
            k: extra,
            y: input,
            ..
        } = &mut *self.work;
        let mut ks: [&[f64]; 12] = [&[]; 12];
        ks[..9].copy_from_slice(&k[..9]);
        extra_stages(
            self.sys,
            (t, h, t_full),
            y0,
            (&VERN6_A, &VERN6_C),
            &mut ks,
            input,
            extra,
        );
        *self.evals += 3;
        let [c0, rest @ .., _] = cont;
        c0[..n].copy_from_slice(&y0[..n]);
        // Σ_i R[p][i]·k_i as k1·Σ_i R[p][i] + Σ_(i>1) R[p][i]·(k_i − k1), with Σ_i R[p][i] = 1
        // for θ¹ and 0 for the higher powers (Σ_i b_i(θ) = θ): the round-off of weights up
        // to 1e5 then multiplies the slopes' differences within the step, not the slopes,
        // and a constant slope is interpolated exactly.
        let k1 = &ks[0][..n];
        for (p, (c, r)) in rest.iter_mut().zip(&VERN6_R).enumerate() {
            let c = &mut c[..n];
            let base = if p == 0 { 1.0 } else { 0.0 };
            for j in 0..n {
                c[j] = base * k1[j];
            }
            for (&ri, ki) in r.iter().zip(&ks).skip(1) {
                if ri == 0.0 {
                    continue;
                }
                let ki = &ki[..n];
                for j in 0..n {
                    c[j] += ri * (ki[j] - k1[j]);
                }
            }
            for v in c.iter_mut() {
                *v *= h;
            }
        }
    }

    /// dop853.f's dense output of the step: stages 14…16, then the eight coefficients.
    fn fill_dop853(&mut self) {
        let n = self.y0.len();
        let (h, t, t_full, y0, y1) = (self.h, self.t, self.t_full, self.y0, self.y1);
        let k = &self.k;
        let DenseWork {
            cont,
            k: extra,
            y: input,
            ..
        } = &mut *self.work;
        let mut ks: [&[f64]; 16] = [&[]; 16];
        ks[..13].copy_from_slice(k);
        extra_stages(
            self.sys,
            (t, h, t_full),
            y0,
            (&DOP853_A, &DOP853_C),
            &mut ks,
            input,
            extra,
        );
        *self.evals += 3;
        let [c0, c1, c2, c3, rest @ ..] = cont;
        let (k1, k13) = (&k[0][..n], &k[12][..n]);
        for i in 0..n {
            let ydiff = y1[i] - y0[i];
            let bspl = h * k1[i] - ydiff;
            c0[i] = y0[i];
            c1[i] = ydiff;
            c2[i] = bspl;
            c3[i] = ydiff - h * k13[i] - bspl;
        }
        for (c, d) in rest.iter_mut().zip(&DOP853_D) {
            let c = &mut c[..n];
            weighted_sum(c, d, &ks);
            for v in c.iter_mut() {
                *v *= h;
            }
        }
    }
}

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

    /// Writes the coefficients of every component into the first five of `cont`.
    pub fn fill(&self, cont: &mut [Vec<f64>; 8]) {
        let [c0, c1, c2, c3, c4, ..] = cont;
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
    pub fn eval_filled(cont: &[Vec<f64>; 8], s: f64, out: &mut [f64]) {
        let n = out.len();
        let [c0, c1, c2, c3, c4, ..] = cont;
        let (c0, c1, c2, c3, c4) = (&c0[..n], &c1[..n], &c2[..n], &c3[..n], &c4[..n]);
        let s1 = 1.0 - s;
        for i in 0..n {
            out[i] = c0[i] + s * (c1[i] + s1 * (c2[i] + s * (c3[i] + s1 * c4[i])));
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
// It lives on the stack for one observer call per step: boxing the large variant would
// allocate at every step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub(super) enum Dense<'a> {
    /// An adaptive pair, whose coefficients are made on the first sample.
    Pair(PairDense<'a>),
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
            Dense::Pair(p) => p.eval(s, out),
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

/// The last three stages of a dense output's tableau (rows `a`, nodes `c`, as long as
/// `ks`), which only the interpolant uses: each from the step's start `y0` and the
/// stages before it, evaluated at most at `t_full` (just left of a breakpoint), written
/// into `extra` and put in `ks` after the step's own stages, which `ks` holds already.
fn extra_stages<'k>(
    sys: &dyn OdeSystem,
    (t, h, t_full): (f64, f64, f64),
    y0: &[f64],
    (a, c): (&[&[f64]], &[f64]),
    ks: &mut [&'k [f64]],
    input: &mut [f64],
    extra: &'k mut [Vec<f64>; 3],
) {
    let first = ks.len() - extra.len();
    for (j, e) in extra.iter_mut().enumerate() {
        let s = first + j;
        combine(input, y0, h, a[s], &ks[..s]);
        sys.rhs((t + c[s] * h).min(t_full), input, e);
        let e: &'k Vec<f64> = e;
        ks[s] = e;
    }
}
