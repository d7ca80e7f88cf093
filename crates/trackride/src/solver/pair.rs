//! What the adaptive stepping needs to know of an embedded Runge–Kutta pair: its
//! stages, its error norm, its step-size controller's constants and which stage is the
//! next step's first. One step loop (`adaptive.rs`) runs every pair, so that the
//! controller, the breakpoint stops, the dense-output sampling, the counters and the
//! errors are the same for all.
//!
//! * [`Dopri5`]: Dormand–Prince 5(4), the stages of `dopri5.rs`.
//! * [`Tsit5`]: Tsitouras 5(4), 7 stages with first-same-as-last, its error estimate on
//!   the same norm and controller as Dormand–Prince, and its free fourth-order
//!   interpolant.
//! * [`Dop853`]: Hairer's DOP853 as in `dop853.f`: 12 stages, the slope at the solution
//!   evaluated only for an accepted step, the error norm that combines the fifth- and
//!   third-order estimators, the controller of `dop853.f` and the seventh-order dense
//!   output, whose three extra stages are evaluated only for a step that is sampled.
//! * [`Vern6`]: Verner's "most efficient" 6(5) pair: 9 stages with first-same-as-last,
//!   its fifth-order embedded estimate on Hairer's RMS norm and `dopri5.f`'s controller
//!   with the exponent for that order, and the sixth-order dense output,
//!   whose three extra stages are evaluated only for a step that is sampled.

use super::controller::{Control, DOP853_CONTROL, DOPRI5_CONTROL, VERN6_CONTROL};
use super::dopri5::{StageTimes, Stages};
use super::tableau::{
    DOP853_A, DOP853_BHH, DOP853_C, DOP853_E5, DOPRI5, TSIT5_A, TSIT5_C, TSIT5_E, VERN6_A, VERN6_C, VERN6_E,
};
use super::{OdeSystem, Tolerances};

/// Stage buffers of the largest pair (DOP853: 12 stages and the slope at the solution).
pub(super) const NK: usize = 13;

/// The slopes of a step in stage order (k1 first), whatever buffers hold them.
pub(super) type Ks<'a> = [&'a [f64]; NK];

/// The pairs, for what differs between them outside the step loop (the dense output).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PairKind {
    Dopri5,
    Tsit5,
    Dop853,
    Vern6,
}

/// An embedded explicit Runge–Kutta pair whose last stage, f at the solution, is the
/// next step's first.
pub(super) trait Pair {
    /// Which pair, for the dense output.
    const KIND: PairKind;
    /// The index in [`Stages::k`] of the slope f(t + h, y1) once the step is accepted.
    const LAST: usize;
    /// The step-size controller's constants.
    const CONTROL: Control;
    /// Whether [`Pair::stages`] evaluates f(t_full, y1) itself, into `k[LAST]` (first
    /// same as last, before the step is judged), or only [`Pair::accept`] does.
    const END_SLOPE_IN_STAGES: bool;

    /// The stages of a step of h \[s\] from (t, y) \[s, states\] that the error estimate
    /// needs, with k1 = f(t, y) in `k[0]`, none evaluated later than `t_full` (the step's
    /// end, or just left of a breakpoint it lands on); leaves the solution in y1.
    /// Returns the number of right-hand-side calls.
    fn stages<S: OdeSystem>(sys: &S, y: &[f64], h: f64, t: f64, t_full: f64, st: &mut Stages) -> u64;

    /// Hairer's error norm of the step y → `st.y1` just computed by [`Pair::stages`]:
    /// ≤ 1 accepts it.
    fn error_norm(h: f64, y: &[f64], st: &Stages, tol: Tolerances) -> f64;

    /// Component i of the error estimate of a step of h \[s\] with slopes `k`, to name the
    /// state that makes a step collapse.
    fn error(h: f64, k: &Ks<'_>, i: usize) -> f64;

    /// Makes `k[LAST]` = f(t_full, y1) for an accepted step, if [`Pair::stages`] did
    /// not: from `evaluated`, that slope if something else evaluated it for this
    /// attempt (the kink location), else by a call. Returns the number of
    /// right-hand-side calls.
    fn accept<S: OdeSystem>(_sys: &S, _t_full: f64, _st: &mut Stages, _evaluated: Option<&[f64]>) -> u64 {
        0
    }

    /// f(t_full, y1) of the attempt [`Pair::stages`] just made, if it evaluated that
    /// slope among its stages ([`Pair::END_SLOPE_IN_STAGES`]).
    fn end_slope(st: &Stages) -> Option<&[f64]> {
        Self::END_SLOPE_IN_STAGES.then(|| &st.k[Self::LAST][..])
    }
}

/// The slopes in stage order from buffers whose k1 and k[last] the first-same-as-last
/// swap exchanged (`swapped`), or not.
#[inline]
pub(super) fn stage_order(k: &[Vec<f64>; NK], last: usize, swapped: bool) -> Ks<'_> {
    let mut ks: Ks<'_> = std::array::from_fn(|j| &k[j][..]);
    if swapped {
        ks.swap(0, last);
    }
    ks
}

/// out = Σ a_j·k_j over the non-zero a_j (all n = out.len() states), summed in stage
/// order as Hairer's codes do, in passes over the states that the compiler vectorises;
/// false, and `out` untouched, if every a_j is zero.
#[inline]
pub(super) fn weighted_sum<K: AsRef<[f64]>>(out: &mut [f64], a: &[f64], k: &[K]) -> bool {
    let n = out.len();
    let mut first = true;
    for (&aj, kj) in a.iter().zip(k) {
        if aj == 0.0 {
            continue;
        }
        let kj = &kj.as_ref()[..n];
        if first {
            for i in 0..n {
                out[i] = aj * kj[i];
            }
            first = false;
        } else {
            for i in 0..n {
                out[i] += aj * kj[i];
            }
        }
    }
    !first
}

/// y1 = y + h·Σ a_j·k_j: the input of a stage.
#[inline]
pub(super) fn combine<K: AsRef<[f64]>>(y1: &mut [f64], y: &[f64], h: f64, a: &[f64], k: &[K]) {
    let n = y.len();
    let y1 = &mut y1[..n];
    if !weighted_sum(y1, a, k) {
        y1.copy_from_slice(y);
        return;
    }
    for i in 0..n {
        y1[i] = y[i] + h * y1[i];
    }
}

/// The time \[s\] of a stage at the node c [-] of a step of h from t, no later than `t_full`.
#[inline(always)]
fn stage_time(t: f64, c: f64, h: f64, t_full: f64) -> f64 {
    if c == 1.0 {
        t_full
    } else {
        (t + c * h).min(t_full)
    }
}

/// The RMS over the states of e_i/sc_i, sc_i = atol + rtol·max(|y_i|, |y1_i|).
#[inline]
fn rms(y: &[f64], y1: &[f64], tol: Tolerances, e: impl Fn(usize) -> f64) -> f64 {
    let n = y.len();
    if n == 0 {
        return 0.0;
    }
    let y1 = &y1[..n];
    let mut sum = 0.0;
    for i in 0..n {
        let r = e(i) / tol.scale(y[i], y1[i]);
        sum += r * r;
    }
    (sum / n as f64).sqrt()
}

/// Dormand–Prince 5(4), as in `dopri5.f`.
pub(super) struct Dopri5;

impl Pair for Dopri5 {
    const KIND: PairKind = PairKind::Dopri5;
    const LAST: usize = 6;
    const CONTROL: Control = DOPRI5_CONTROL;
    const END_SLOPE_IN_STAGES: bool = true;

    #[inline]
    fn stages<S: OdeSystem>(sys: &S, y: &[f64], h: f64, t: f64, t_full: f64, st: &mut Stages) -> u64 {
        st.dopri5(sys, y, h, &StageTimes::capped(t, h, t_full));
        sys.rhs(t_full, &st.y1, &mut st.k[6]);
        6
    }

    #[inline]
    fn error_norm(h: f64, y: &[f64], st: &Stages, tol: Tolerances) -> f64 {
        super::dopri5::error_norm(h, y, &st.y1, st.slopes(), tol)
    }

    fn error(h: f64, k: &Ks<'_>, i: usize) -> f64 {
        let [e1, e3, e4, e5, e6, e7] = DOPRI5.e;
        h * (e1 * k[0][i] + e3 * k[2][i] + e4 * k[3][i] + e5 * k[4][i] + e6 * k[5][i] + e7 * k[6][i])
    }
}

/// Tsitouras 5(4).
pub(super) struct Tsit5;

impl Pair for Tsit5 {
    const KIND: PairKind = PairKind::Tsit5;
    const LAST: usize = 6;
    // A pair of the same orders as Dormand–Prince: the same controller.
    const CONTROL: Control = DOPRI5_CONTROL;
    const END_SLOPE_IN_STAGES: bool = true;

    #[inline]
    fn stages<S: OdeSystem>(sys: &S, y: &[f64], h: f64, t: f64, t_full: f64, st: &mut Stages) -> u64 {
        for j in 1..7 {
            let (done, rest) = st.k.split_at_mut(j);
            combine(&mut st.y1, y, h, TSIT5_A[j], done);
            sys.rhs(stage_time(t, TSIT5_C[j - 1], h, t_full), &st.y1, &mut rest[0]);
        }
        6
    }

    #[inline]
    fn error_norm(h: f64, y: &[f64], st: &Stages, tol: Tolerances) -> f64 {
        let n = y.len();
        let k: [&[f64]; 7] = std::array::from_fn(|j| &st.k[j][..n]);
        rms(y, &st.y1, tol, |i| {
            let mut e = 0.0;
            for j in 0..7 {
                e += TSIT5_E[j] * k[j][i];
            }
            h * e
        })
    }

    fn error(h: f64, k: &Ks<'_>, i: usize) -> f64 {
        h * (0..7).map(|j| TSIT5_E[j] * k[j][i]).sum::<f64>()
    }
}

/// Hairer's DOP853.
pub(super) struct Dop853;

impl Dop853 {
    /// Component i of the third-order estimate, from the eighth-order increment Σ b_j·k_j
    /// that [`Pair::stages`] leaves in `k[12]` until the step is accepted.
    #[inline(always)]
    fn error3(k: &Ks<'_>, i: usize) -> f64 {
        let [b1, b9, b12] = DOP853_BHH;
        k[12][i] - b1 * k[0][i] - b9 * k[8][i] - b12 * k[11][i]
    }

    /// Component i of the fifth-order estimate, divided by h.
    #[inline(always)]
    fn error5(k: &Ks<'_>, i: usize) -> f64 {
        let mut e = 0.0;
        for j in [0, 5, 6, 7, 8, 9, 10, 11] {
            e += DOP853_E5[j] * k[j][i];
        }
        e
    }
}

impl Pair for Dop853 {
    const KIND: PairKind = PairKind::Dop853;
    const LAST: usize = 12;
    const CONTROL: Control = DOP853_CONTROL;
    const END_SLOPE_IN_STAGES: bool = false;

    #[inline]
    fn stages<S: OdeSystem>(sys: &S, y: &[f64], h: f64, t: f64, t_full: f64, st: &mut Stages) -> u64 {
        for j in 1..12 {
            let (done, rest) = st.k.split_at_mut(j);
            combine(&mut st.y1, y, h, DOP853_A[j], done);
            sys.rhs(stage_time(t, DOP853_C[j], h, t_full), &st.y1, &mut rest[0]);
        }
        // The increment Σ b_j·k_j in k13's buffer, as dop853.f keeps it in K4 for the
        // third-order estimate, until f at the solution replaces it.
        let n = y.len();
        let (done, rest) = st.k.split_at_mut(12);
        weighted_sum(&mut rest[0][..n], DOP853_A[12], done);
        let (inc, y1) = (&rest[0][..n], &mut st.y1[..n]);
        for i in 0..n {
            y1[i] = y[i] + h * inc[i];
        }
        11
    }

    fn error_norm(h: f64, y: &[f64], st: &Stages, tol: Tolerances) -> f64 {
        let n = y.len();
        if n == 0 {
            return 0.0;
        }
        let k = stage_order(&st.k, Self::LAST, false);
        let y1 = &st.y1[..n];
        let (mut err5, mut err3) = (0.0, 0.0);
        for i in 0..n {
            let sk = tol.scale(y[i], y1[i]);
            let e3 = Self::error3(&k, i) / sk;
            let e5 = Self::error5(&k, i) / sk;
            err3 += e3 * e3;
            err5 += e5 * e5;
        }
        // dop853.f: the fifth-order estimate, damped where the third-order one says the
        // step is far from its asymptotic regime.
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        h.abs() * err5 * (1.0 / (n as f64 * deno)).sqrt()
    }

    fn error(h: f64, k: &Ks<'_>, i: usize) -> f64 {
        h * Self::error5(k, i)
    }

    #[inline]
    fn accept<S: OdeSystem>(sys: &S, t_full: f64, st: &mut Stages, evaluated: Option<&[f64]>) -> u64 {
        let n = st.y1.len();
        match evaluated {
            Some(f) => {
                st.k[Self::LAST][..n].copy_from_slice(&f[..n]);
                0
            }
            None => {
                sys.rhs(t_full, &st.y1, &mut st.k[Self::LAST]);
                1
            }
        }
    }
}

/// Verner's 6(5) pair, as OrdinaryDiffEq.jl's `Vern6` steps it.
pub(super) struct Vern6;

impl Vern6 {
    /// Component i of the error estimate divided by h: fifth- minus sixth-order solution.
    #[inline(always)]
    fn error_rate(k: &[&[f64]], i: usize) -> f64 {
        let mut e = 0.0;
        // e2 = e3 = 0.
        for j in [0, 3, 4, 5, 6, 7, 8] {
            e += VERN6_E[j] * k[j][i];
        }
        e
    }
}

impl Pair for Vern6 {
    const KIND: PairKind = PairKind::Vern6;
    const LAST: usize = 8;
    const CONTROL: Control = VERN6_CONTROL;
    const END_SLOPE_IN_STAGES: bool = true;

    #[inline]
    fn stages<S: OdeSystem>(sys: &S, y: &[f64], h: f64, t: f64, t_full: f64, st: &mut Stages) -> u64 {
        // Stage 9's input is the sixth-order solution: it stays in y1, and its slope, which
        // the error estimate weighs, is the next step's first.
        for j in 1..9 {
            let (done, rest) = st.k.split_at_mut(j);
            combine(&mut st.y1, y, h, VERN6_A[j], done);
            sys.rhs(stage_time(t, VERN6_C[j], h, t_full), &st.y1, &mut rest[0]);
        }
        8
    }

    #[inline]
    fn error_norm(h: f64, y: &[f64], st: &Stages, tol: Tolerances) -> f64 {
        let n = y.len();
        let k: [&[f64]; 9] = std::array::from_fn(|j| &st.k[j][..n]);
        rms(y, &st.y1, tol, |i| h * Self::error_rate(&k, i))
    }

    fn error(h: f64, k: &Ks<'_>, i: usize) -> f64 {
        h * Self::error_rate(k, i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::dense::{DenseWork, PairDense};
    use crate::solver::tableau::VERN6_R;
    use crate::solver::testing::*;
    use crate::solver::{Integrator, Method, Smoothness, SolverSettings, SolverStats};
    use std::ops::ControlFlow;

    /// x'' = μ(1 − x²)x' − x as (x, v): a limit cycle whose fast and slow phases make
    /// the controller reject steps.
    struct VanDerPol {
        mu: f64,
    }
    impl OdeSystem for VanDerPol {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
        }
    }

    /// The pair P with `steps` equal steps from (t0, y0) to t_end \[s\]: the final state.
    fn fixed<P: Pair, S: OdeSystem>(sys: &S, t0: f64, y0: &[f64], t_end: f64, steps: usize) -> Vec<f64> {
        let mut y = y0.to_vec();
        let mut st = Stages::new(y.len());
        let h = (t_end - t0) / steps as f64;
        for s in 0..steps {
            let t = t0 + s as f64 * h;
            sys.rhs(t, &y, &mut st.k[0]);
            P::stages(sys, &y, h, t, t + h, &mut st);
            y.copy_from_slice(&st.y1);
        }
        y
    }

    /// One step of P over h \[s\] from (t0, y0): the dense output at the fractions `s`.
    fn dense_in_one_step<P: Pair, S: OdeSystem>(
        sys: &S,
        t0: f64,
        y0: &[f64],
        h: f64,
        s: &[f64],
    ) -> Vec<Vec<f64>> {
        let n = y0.len();
        let mut st = Stages::new(n);
        let mut work = DenseWork::new(n);
        sys.rhs(t0, y0, &mut st.k[0]);
        P::stages(sys, y0, h, t0, t0 + h, &mut st);
        P::accept(sys, t0 + h, &mut st, None);
        let mut evals = 0;
        let mut d = PairDense {
            kind: P::KIND,
            h,
            t: t0,
            t_full: t0 + h,
            y0,
            y1: &st.y1,
            k: stage_order(&st.k, P::LAST, false),
            work: &mut work,
            sys,
            evals: &mut evals,
        };
        let out = s
            .iter()
            .map(|&s| {
                let mut o = vec![0.0; n];
                d.eval(s, &mut o);
                o
            })
            .collect();
        let extra = if matches!(P::KIND, PairKind::Dop853 | PairKind::Vern6) {
            3
        } else {
            0
        };
        assert_eq!(
            evals,
            extra,
            "{:?}: extra evaluations for several samples",
            P::KIND
        );
        out
    }

    #[test]
    fn fixed_step_tsit5_is_fifth_order_and_dop853_eighth() {
        let exp_sin = |y: Vec<f64>, t: f64| y[0] - t.sin().exp();
        let logi = |y: Vec<f64>, t: f64| y[0] - logistic(t);
        // Tsit5's leading error terms are small by design: the h^6 term shows until
        // fine steps, so long spans keep the errors above round-off there.
        let steps = [128, 256, 512, 1024];
        check_order(
            "tsit5 fixed exp(sin t)",
            &steps,
            |n| exp_sin(fixed::<Tsit5, _>(&ExpSin, 0.0, &[1.0], 20.0, n), 20.0),
            5.0,
        );
        // Eighth order reaches round-off within a few halvings: longer spans, fewer steps.
        let steps = [8, 16, 32];
        check_order(
            "dop853 fixed oscillator",
            &[100, 200, 400],
            |n| {
                osc_error(
                    10.0,
                    &fixed::<Dop853, _>(&Oscillator { w: W }, 0.0, &[1.0, 0.0], 10.0, n),
                )
            },
            8.0,
        );
        check_order(
            "dop853 fixed logistic",
            &steps,
            |n| logi(fixed::<Dop853, _>(&Logistic, 0.0, &[0.1], 16.0, n), 16.0),
            8.0,
        );
        // The shared step routine still gives Dormand–Prince's fifth order.
        check_order(
            "dopri5 through the pair",
            &[16, 32, 64, 128],
            |n| exp_sin(fixed::<Dopri5, _>(&ExpSin, 0.0, &[1.0], 2.0, n), 2.0),
            5.0,
        );
    }

    #[test]
    fn dense_output_error_inside_a_step_has_the_interpolants_order() {
        // One step from the exact state: the interpolant of order q is off by O(h^(q+1))
        // inside the step (the step's own error, O(h^(p+1)) with p > q, is smaller).
        let fractions = [0.2, 0.5, 0.83];
        // (DOP853 reaches round-off within two halvings of ωh = 0.4.)
        for (name, q, steps) in [
            ("tsit5", 4.0, &[64, 128, 256][..]),
            ("dop853", 7.0, &[16, 32][..]),
            ("dopri5", 4.0, &[64, 128, 256][..]),
        ] {
            for &s in &fractions {
                // The oscillator from t0 = 0.3 s, one step of ωh = 6.5/n.
                let err = |n: usize| {
                    let h = 0.8 / n as f64;
                    let t0 = 0.3;
                    let y0 = [(W * t0).cos(), -W * (W * t0).sin()];
                    let sys = Oscillator { w: W };
                    let y = match name {
                        "tsit5" => dense_in_one_step::<Tsit5, _>(&sys, t0, &y0, h, &[s]),
                        "dop853" => dense_in_one_step::<Dop853, _>(&sys, t0, &y0, h, &[s]),
                        _ => dense_in_one_step::<Dopri5, _>(&sys, t0, &y0, h, &[s]),
                    };
                    osc_error(t0 + s * h, &y[0])
                };
                check_order(&format!("{name} dense at s = {s}"), steps, err, q + 1.0);
            }
        }
        // At the ends the interpolants give the step's own values.
        for s in [0.0, 0.999_999_999_999_999] {
            let y = dense_in_one_step::<Dop853, _>(&Logistic, 0.0, &[0.1], 0.5, &[s]);
            let end = fixed::<Dop853, _>(&Logistic, 0.0, &[0.1], 0.5, 1);
            let expect = if s == 0.0 { 0.1 } else { end[0] };
            assert!((y[0][0] - expect).abs() < 1e-14, "s {s}: {} vs {expect}", y[0][0]);
            // Vern6's interpolant weights sum terms up to 1e5 to its step's weights, to
            // within their round-off: 1e-11 of h·|f|.
            let y = dense_in_one_step::<Vern6, _>(&Logistic, 0.0, &[0.1], 0.5, &[s]);
            let end = fixed::<Vern6, _>(&Logistic, 0.0, &[0.1], 0.5, 1);
            let expect = if s == 0.0 { 0.1 } else { end[0] };
            assert!(
                (y[0][0] - expect).abs() < 1e-12,
                "vern6 s {s}: {} vs {expect}",
                y[0][0]
            );
        }
    }

    #[test]
    fn step_sequence_matches_hairers_dop853() {
        // From Hairer's dop853.f through SciPy's `ode('dop853')` (bench/dop853_reference.py).
        // dop853.f counts rejections only after the first accepted step; none came before.
        type Row = (f64, f64, u64, u64, u64, [f64; 2]);
        let oscillator: [Row; 3] = [
            (
                1e-9,
                1e-12,
                2354,
                196,
                0,
                [0.9999999990735775, 4.9006290137043607e-08],
            ),
            (
                1e-6,
                1e-8,
                1022,
                85,
                0,
                [0.9999977045197047, 4.772185787493832e-05],
            ),
            (1e-4, 1e-7, 614, 51, 0, [0.9995780839777024, 0.004065662556052452]),
        ];
        let vdp: [Row; 3] = [
            (
                1e-9,
                1e-12,
                2075,
                159,
                15,
                [-1.158701265817481, 0.4304698092006537],
            ),
            (1e-6, 1e-8, 835, 63, 7, [-1.15870139489771, 0.4304696643862279]),
            (1e-3, 1e-6, 510, 35, 8, [-1.1591950076515738, 0.42998507308124534]),
        ];
        let check = |sys: &dyn Fn(SolverSettings) -> (SolverStats, Vec<f64>), rows: &[Row], name: &str| {
            for &(rtol, atol, rhs, accepted, rejected, y_end) in rows {
                let (stats, y) = sys(SolverSettings::dop853(rtol, atol));
                let expected = SolverStats {
                    accepted_steps: accepted,
                    rejected_steps: rejected,
                    rhs_evaluations: rhs,
                    auto_fallback_step: None,
                    kink_stops: 0,
                };
                assert_eq!(stats, expected, "{name} rtol {rtol:e}");
                for i in 0..2 {
                    let tol = 1e-12 * y_end[i].abs().max(1.0);
                    assert!(
                        (y[i] - y_end[i]).abs() < tol,
                        "{name} rtol {rtol:e}: {y:?} vs {y_end:?}"
                    );
                }
            }
        };
        let osc = |s: SolverSettings| {
            let (_, stats, y) = run(s, &Oscillator { w: W }, 0.0, &[1.0, 0.0], 10.0, 10.0, &[]).unwrap();
            (stats, y)
        };
        let vdp_run = |s: SolverSettings| {
            let (_, stats, y) = run(s, &VanDerPol { mu: 5.0 }, 0.0, &[2.0, 0.0], 10.0, 10.0, &[]).unwrap();
            (stats, y)
        };
        check(&osc, &oscillator, "oscillator");
        // On Van der Pol the sequences agree step for step until t ≈ 3.68 s at rtol 1e-9,
        // where dop853.f shrinks an attempt by its largest factor and trackride by 1.1
        // (an independent evaluation of the formulas in NumPy gives trackride's error norm,
        // 1.03, for that attempt): compare the work and the end state.
        for &(rtol, atol, rhs, accepted, _, y_end) in &vdp {
            let (stats, y) = vdp_run(SolverSettings::dop853(rtol, atol));
            eprintln!("van der pol rtol {rtol:e}: {stats:?} vs dop853.f: {accepted} accepted, {rhs} rhs; {y:?} vs {y_end:?}");
            let ratio = stats.accepted_steps as f64 / accepted as f64;
            assert!((0.75..=1.25).contains(&ratio), "rtol {rtol:e}: {ratio}");
            let ratio = stats.rhs_evaluations as f64 / rhs as f64;
            assert!((0.75..=1.25).contains(&ratio), "rtol {rtol:e}: {ratio}");
            for i in 0..2 {
                assert!(
                    (y[i] - y_end[i]).abs() < 1e3 * rtol,
                    "rtol {rtol:e}: {y:?} vs {y_end:?}"
                );
            }
        }
    }

    #[test]
    fn adaptive_errors_follow_the_tolerance_and_the_order_shows_in_the_work() {
        // Over a tolerance sweep the error falls in proportion to rtol, and the work
        // grows as rtol^(−1/(q+1)) with the order q of the error estimate: DOP853's
        // right-hand-side count grows far more slowly than the fifth-order pairs'.
        let sys = Oscillator { w: W };
        for (settings, q) in [
            (SolverSettings::tsit5 as fn(f64, f64) -> SolverSettings, 4.0),
            (SolverSettings::dopri5, 4.0),
            (SolverSettings::dop853, 7.0),
            (SolverSettings::vern6, 5.0),
        ] {
            let mut rows = Vec::new();
            for k in [5, 7, 9, 11] {
                let rtol = 10f64.powi(-k);
                let (_, stats, y) = run(
                    settings(rtol, rtol * 1e-3),
                    &sys,
                    0.0,
                    &[1.0, 0.0],
                    10.0,
                    10.0,
                    &[],
                )
                .unwrap();
                rows.push((rtol, osc_error(10.0, &y), stats.rhs_evaluations as f64));
            }
            let (first, last) = (rows[0], rows[rows.len() - 1]);
            let decades = (first.0 / last.0).log10();
            let error_slope = (first.1 / last.1).log10() / decades;
            let work_slope = (last.2 / first.2).log10() / decades;
            let name = settings(1e-6, 1e-8).method.name();
            eprintln!("{name}: {rows:.3?}: error slope {error_slope:.3}, work slope {work_slope:.3}");
            assert!((0.7..=1.3).contains(&error_slope), "{name}: {error_slope}");
            assert!(
                (work_slope - 1.0 / (q + 1.0)).abs() < 0.3 / (q + 1.0),
                "{name}: {work_slope}"
            );
        }
    }

    /// y' = t⁶, y(0) = 0 → y = t⁷/7: a quadrature whose error terms beyond the sixth-order
    /// one vanish (f⁽⁷⁾ = 0), so that a step's error is that term alone.
    struct Sextic;
    impl OdeSystem for Sextic {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, _y: &[f64], d: &mut [f64]) {
            d[0] = t.powi(6);
        }
    }

    /// y' = 1 + y², y(0) = 0 → y = tan t: nonlinear, every elementary differential present.
    struct Tan;
    impl OdeSystem for Tan {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = 1.0 + y[0] * y[0];
        }
    }

    /// Σ w_i·c_i⁶ − 1/7 for Vern6's nodes: the sixth-order quadrature error constant of
    /// the weights w of its first stages.
    fn sextic_constant(w: &[f64], theta: f64) -> f64 {
        w.iter().zip(VERN6_C).map(|(w, c)| w * c.powi(6)).sum::<f64>() - theta.powi(7) / 7.0
    }

    #[test]
    fn fixed_step_vern6_is_sixth_order() {
        // On y' = t⁶ each step's error is h⁷·(b·c⁶ − 1/7) exactly, wherever it starts: the
        // global error over T is T·h⁶·(b·c⁶ − 1/7), of order 6 with that constant.
        let (span, constant) = (2.0, sextic_constant(VERN6_A[8], 1.0));
        let err = |n: usize| fixed::<Vern6, _>(&Sextic, 0.0, &[0.0], span, n)[0] - span.powi(7) / 7.0;
        // (The lower-order conditions hold to 1e-14 in these digits, which bounds how far
        // the halvings can go.)
        check_order("vern6 fixed t^6", &[1, 2, 4, 8], err, 6.0);
        for n in [1, 2, 4, 8] {
            let h = span / n as f64;
            let expect = span * h.powi(6) * constant;
            assert!(
                (err(n) / expect - 1.0).abs() < 1e-2,
                "n {n}: {} vs {expect:e}",
                err(n)
            );
        }
        // Its sixth-order error constants are small by design (|b·c⁶ − 1/7| = 8.1e-7, the
        // tall tree's 3.7e-7, against 1e-4 and more at seventh order), so on a generic
        // problem the seventh-order terms lead until the errors reach round-off: what
        // shows there is an order between 6 and 7.5, never below 6.
        let orders = |name: &str, steps: &[usize], err: &dyn Fn(usize) -> f64| {
            let e: Vec<f64> = steps.iter().map(|&n| err(n).abs()).collect();
            let p: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
            eprintln!("{name}: errors {} orders {p:.3?}", sci(&e));
            for p in p {
                assert!((5.8..7.6).contains(&p), "{name}: order {p}");
            }
        };
        orders("vern6 fixed exp(sin t)", &[32, 64, 128], &|n| {
            fixed::<Vern6, _>(&ExpSin, 0.0, &[1.0], 10.0, n)[0] - 10f64.sin().exp()
        });
        orders("vern6 fixed tan", &[16, 32, 64], &|n| {
            fixed::<Vern6, _>(&Tan, 0.0, &[0.0], 1.3, n)[0] - 1.3f64.tan()
        });
        orders("vern6 fixed oscillator", &[50, 100, 200], &|n| {
            osc_error(
                10.0,
                &fixed::<Vern6, _>(&Oscillator { w: W }, 0.0, &[1.0, 0.0], 10.0, n),
            )
        });
    }

    #[test]
    fn vern6_dense_output_is_of_order_six() {
        // Inside one step of y' = t⁶ from the exact state, the sixth-order interpolant is
        // off by h⁷·(Σ b_i(θ)·c_i⁶ − θ⁷/7) exactly: local order 7, with that constant.
        for s in [0.2f64, 0.5, 0.83] {
            let bt: Vec<f64> = (0..12)
                .map(|i| (0..6).map(|p| VERN6_R[p][i] * s.powi(p as i32 + 1)).sum())
                .collect();
            let constant = sextic_constant(&bt, s);
            let t0 = 0.3;
            let err = |n: usize| {
                let h = 1.6 / n as f64;
                let y = dense_in_one_step::<Vern6, _>(&Sextic, t0, &[t0.powi(7) / 7.0], h, &[s]);
                (y[0][0] - (t0 + s * h).powi(7) / 7.0, h.powi(7) * constant)
            };
            check_order(
                &format!("vern6 dense t^6 at s = {s}"),
                &[1, 2, 4, 8],
                |n| err(n).0,
                7.0,
            );
            for n in [1, 2, 4] {
                let (e, expect) = err(n);
                assert!(
                    (e / expect - 1.0).abs() < 1e-2,
                    "s {s}, n {n}: {e:e} vs {expect:e}"
                );
            }
            // On tan, at the smaller steps: the error falls by 2^6 or more per halving.
            let tan = |n: usize| {
                let h = 1.0 / n as f64;
                let y = dense_in_one_step::<Vern6, _>(&Tan, t0, &[t0.tan()], h, &[s]);
                (y[0][0] - (t0 + s * h).tan()).abs()
            };
            for n in [4, 8] {
                assert!(
                    tan(2 * n) < tan(n) / 2f64.powf(5.7),
                    "s {s}, n {n}: {} {}",
                    tan(n),
                    tan(2 * n)
                );
            }
        }
    }

    #[test]
    fn vern6_error_estimate_is_of_order_six_locally() {
        // One step from the exact state: the estimate, the fifth-order solution minus the
        // sixth-order one, is the fifth-order local error, O(h^6); and it is that error
        // itself, since the sixth-order solution is closer to the truth by a factor O(h).
        let (t0, y0) = (0.4, [0.4f64.sin().exp()]);
        let step = |n: usize| {
            let h = 1.6 / n as f64;
            let mut st = Stages::new(1);
            ExpSin.rhs(t0, &y0, &mut st.k[0]);
            Vern6::stages(&ExpSin, &y0, h, t0, t0 + h, &mut st);
            let e = Vern6::error(h, &stage_order(&st.k, Vern6::LAST, false), 0);
            let exact = (t0 + h).sin().exp();
            (e, st.y1[0] + e - exact, st.y1[0] - exact)
        };
        check_order("vern6 error estimate", &[8, 16, 32, 64], |n| step(n).0, 6.0);
        for n in [8, 16, 32, 64] {
            let (e, fifth, sixth) = step(n);
            assert!((fifth - e).abs() < 0.2 * e.abs(), "n {n}: {e:e} vs {fifth:e}");
            assert!(sixth.abs() < 0.2 * fifth.abs(), "n {n}: {sixth:e} vs {fifth:e}");
        }
    }

    #[test]
    fn vern6_stops_exactly_at_breakpoints_of_either_kind() {
        // y' = max(0, t − tb): y = (t − tb)²/2 after tb, a polynomial that a sixth-order
        // method integrates exactly once no step straddles the kink.
        let tbs = vec![0.21, 0.37, 0.64];
        for jumps in [true, false] {
            let bps = Marked {
                times: tbs.clone(),
                jumps,
            };
            let sys = Kink { tb: 0.37 };
            for dt_out in [0.01, 1.0] {
                let mut it = Integrator::new(SolverSettings::vern6(1e-6, 1e-8), 1);
                let mut trace = Vec::new();
                let stats = it
                    .integrate_with(&sys, 0.0..=1.0, &[0.0], dt_out, &bps, |t, y| {
                        trace.push((t, y[0]));
                        ControlFlow::Continue(())
                    })
                    .unwrap();
                for (t, y) in &trace {
                    let exact = 0.5 * (t - 0.37_f64).max(0.0).powi(2);
                    // Inside a step, the round-off of the interpolant's weights (sums of
                    // terms up to 1e5): 1e-11 of h·|f|.
                    assert!((y - exact).abs() < 1e-11, "jumps {jumps}, t {t}: {y} vs {exact}");
                }
                // At the end, the step's own solution.
                assert!(
                    (it.state()[0] - 0.5 * 0.63f64.powi(2)).abs() < 1e-14,
                    "{:?}",
                    it.state()
                );
                assert_eq!(trace.len(), (1.0 / dt_out) as usize + 1);
                assert_eq!(stats.rejected_steps, 0, "jumps {jumps}");
                if dt_out == 1.0 {
                    // Nothing sampled inside a step: two calls to start, eight per attempt,
                    // one more per breakpoint only where f may jump.
                    let restarts = if jumps { tbs.len() as u64 } else { 0 };
                    assert_eq!(
                        stats.rhs_evaluations,
                        pair_calls(
                            Method::Vern6 {
                                rtol: 1e-6,
                                atol: 1e-8
                            },
                            stats
                        ) + restarts,
                        "jumps {jumps}"
                    );
                }
            }
        }
    }

    #[test]
    fn vern6_takes_fewer_steps_than_tsit5_on_the_oscillator() {
        // A sixth-order pair needs fewer steps than a fifth-order one for the same
        // tolerance, the more so the tighter it is; per step it costs 8 evaluations
        // against 6, so it needs fewer evaluations only at tight tolerances.
        let sys = Oscillator { w: W };
        let mut step_ratios = Vec::new();
        for k in [4, 6, 8, 10] {
            let rtol = 10f64.powi(-k);
            let go = |s: SolverSettings| {
                let (_, stats, y) = run(s, &sys, 0.0, &[1.0, 0.0], 10.0, 10.0, &[]).unwrap();
                assert_eq!(stats.rhs_evaluations, pair_calls(s.method, stats));
                (stats, osc_error(10.0, &y))
            };
            let (v, ev) = go(SolverSettings::vern6(rtol, rtol * 1e-3));
            let (t, et) = go(SolverSettings::tsit5(rtol, rtol * 1e-3));
            eprintln!("rtol {rtol:e}: vern6 {v:?} error {ev:.2e}; tsit5 {t:?} error {et:.2e}");
            let ratio = v.accepted_steps as f64 / t.accepted_steps as f64;
            step_ratios.push(ratio);
            assert!((0.2..0.9).contains(&ratio), "rtol {rtol:e}: {ratio}");
            // Both meet the tolerance to within the same decades.
            assert!(ev < 1e3 * rtol && et < 1e3 * rtol, "rtol {rtol:e}: {ev:e} {et:e}");
            assert!(v.rejected_steps <= v.accepted_steps / 10 + 3, "{v:?}");
            if rtol <= 1e-6 {
                assert!(v.rhs_evaluations < t.rhs_evaluations, "rtol {rtol:e}");
            }
        }
        // The step ratio falls as the tolerance tightens: (steps ∝ rtol^(−1/6) against
        // rtol^(−1/5)).
        assert!(
            step_ratios.windows(2).all(|w| w[1] < w[0] + 0.02),
            "{step_ratios:?}"
        );
        assert!(step_ratios[3] < step_ratios[0], "{step_ratios:?}");
    }

    /// A system that reports the smoothness it is given.
    struct Reporting(Oscillator, Smoothness);

    impl OdeSystem for Reporting {
        fn dim(&self) -> usize {
            self.0.dim()
        }
        fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
            self.0.rhs(t, y, dydt)
        }
        fn smoothness(&self) -> Smoothness {
            self.1
        }
    }

    #[test]
    fn auto_runs_the_method_its_rule_names() {
        // The rule's bounds, written out: Tsit5 from 1e-5 (rough, analytic) or 1e-8
        // (spline); below, Dormand–Prince on rough forcing, DOP853 on smooth.
        let expect = |s: Smoothness, rtol: f64| match s {
            Smoothness::Rough if rtol >= 1e-5 => "tsit5",
            Smoothness::Rough => "dopri5",
            Smoothness::Spline if rtol >= 1e-8 => "tsit5",
            Smoothness::Analytic if rtol >= 1e-5 => "tsit5",
            _ => "dop853",
        };
        for smoothness in [Smoothness::Rough, Smoothness::Spline, Smoothness::Analytic] {
            for rtol in [1e-2, 1e-3, 1e-5, 0.99e-5, 1e-6, 1e-8, 0.99e-8, 1e-9, 1e-12] {
                let auto = SolverSettings::auto(rtol, rtol * 1e-2);
                let chosen = SolverSettings {
                    method: auto.method.resolved_for(smoothness),
                    ..auto
                };
                assert_eq!(
                    chosen.method.name(),
                    expect(smoothness, rtol),
                    "{smoothness:?} rtol {rtol:e}"
                );
                assert_eq!(chosen.method.tolerances(), auto.method.tolerances());
                // The stepper resolves by the system's own smoothness: the same run.
                let sys = Reporting(Oscillator { w: W }, smoothness);
                let a = run(auto, &sys, 0.0, &[1.0, 0.0], 3.0, 0.01, &[0.5]).unwrap();
                let b = run(chosen, &sys, 0.0, &[1.0, 0.0], 3.0, 0.01, &[0.5]).unwrap();
                assert_eq!(a, b, "{smoothness:?} rtol {rtol:e}");
            }
        }
        // Without a word from the system, the rough rule.
        assert_eq!(
            SolverSettings::auto(1e-9, 1e-11).method.resolved().name(),
            "dopri5"
        );
    }
}
