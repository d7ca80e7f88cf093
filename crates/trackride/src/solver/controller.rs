//! Hairer's step-size controller, shared by the adaptive pairs with the constants of
//! each: for `dopri5.f` (and Tsit5, a pair of the same order) safety factor 0.9, step
//! ratios limited to [0.2, 10], Lund stabilisation with β = 0.04; for `dop853.f` the
//! ratios limited to [0.333, 6] and no stabilisation (β = 0); for Verner's 6(5) pair those
//! of `dopri5.f` with the exponent for its fifth-order error estimate. All allow no
//! growth right after a rejection. And Hairer's initial step guess `hinit`.

use super::dopri5::Stages;
use super::{OdeSystem, Tolerances};
use crate::math::PortableMath;

/// The constants of a controller, as `dopri5.f` and `dop853.f` name them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Control {
    /// Safety factor on the optimal step [-].
    pub safe: f64,
    /// Smallest ratio of new to old step [-].
    pub fac1: f64,
    /// Largest ratio of new to old step [-].
    pub fac2: f64,
    /// Exponent of the last accepted error in the Lund stabilisation [-].
    pub beta: f64,
    /// Exponent of the current error: 1/(q + 1) − 0.75·β for an error estimate of order q.
    pub expo1: f64,
    /// Order of the method in the initial step guess (`iord` of `hinit`).
    pub order: f64,
}

/// `dopri5.f`'s constants.
pub(super) const DOPRI5_CONTROL: Control = Control {
    safe: 0.9,
    fac1: 0.2,
    fac2: 10.0,
    beta: 0.04,
    expo1: 0.2 - 0.04 * 0.75,
    order: 5.0,
};

/// `dop853.f`'s constants: its error norm is of order 8 (`expo1` = 1/8 − 0.2·β).
pub(super) const DOP853_CONTROL: Control = Control {
    safe: 0.9,
    fac1: 0.333,
    fac2: 6.0,
    beta: 0.0,
    expo1: 1.0 / 8.0,
    order: 8.0,
};
/// Verner's 6(5) pair: `dopri5.f`'s controller (safety 0.9, ratios in [0.2, 10], Lund
/// β = 0.04) with the exponent of its rule, 1/(q + 1) − 0.75·β, for the order q = 5 of
/// Verner's error estimate (Dormand–Prince's is 4), and order 6 in `hinit`.
/// OrdinaryDiffEq.jl's PI gains for order 6 (7/60 on the current error, 1/15 on the last)
/// measured worse here: 20 % more evaluations on the oscillator at rtol 1e-4…1e-10, and
/// twice the steps in 10 ms communication steps, where the error of each short landing
/// step, read back through the larger β, held the next steps at half their length.
pub(super) const VERN6_CONTROL: Control = Control {
    safe: 0.9,
    fac1: 0.2,
    fac2: 10.0,
    beta: 0.04,
    expo1: 1.0 / 6.0 - 0.75 * 0.04,
    order: 6.0,
};
/// Error ratio remembered after a restart: dopri5.f's initial `facold`, which
/// makes the Lund term neutral-to-optimistic for the first step.
const FACOLD_RESET: f64 = 1e-4;

/// An attempted step, as the controller needs to know it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Attempt {
    /// The step taken \[s\].
    pub h: f64,
    /// The step the controller asked for \[s\]; h differs when the step was fitted
    /// to land on a breakpoint or the end.
    pub wanted: f64,
    /// Whether the step lands on a breakpoint or the end.
    pub lands: bool,
    /// Largest next step \[s\].
    pub hmax: f64,
}

/// The controller's memory: the next step, the last accepted error and whether
/// the last attempt was rejected.
#[derive(Debug, Clone, Copy)]
pub(super) struct Controller {
    /// The next step to try \[s\].
    pub h: f64,
    /// ln of the last accepted error norm (floored at 1e-4), for the Lund term.
    ln_facold: f64,
    reject: bool,
}

impl Controller {
    /// A controller with no history, about to try the step `h` \[s\].
    pub fn new(h: f64) -> Self {
        Controller {
            h,
            ln_facold: FACOLD_RESET.pln(),
            reject: false,
        }
    }

    /// Forgets the error history, keeping the step as a guess: after f jumped, the
    /// errors of the steps before say nothing about the ones after.
    pub fn restart(&mut self) {
        *self = Controller::new(self.h);
    }

    /// Judges an attempt with the error norm `err` and sets the next step to try;
    /// true if the step is accepted.
    #[inline]
    pub fn judge(&mut self, attempt: Attempt, err: f64, c: &Control) -> bool {
        let Attempt {
            h,
            wanted,
            lands,
            hmax,
        } = attempt;
        // err^EXPO1 / facold^BETA through one ln and one exp: cheaper than two powf,
        // and the controller needs no more than a few digits of it.
        let ln_err = err.pln();
        let fac11 = (c.expo1 * ln_err).pexp();
        let fac =
            ((c.expo1 * ln_err - c.beta * self.ln_facold).pexp() / c.safe).clamp(1.0 / c.fac2, 1.0 / c.fac1);
        if err <= 1.0 {
            self.ln_facold = err.max(1e-4).pln();
            let mut hnew = (h / fac).min(hmax);
            if self.reject {
                hnew = hnew.min(h);
            }
            self.reject = false;
            if lands && h < wanted {
                // The step was cut to land on a target; its error says little about
                // the step the solution allows.
                hnew = hnew.max(wanted.min(hmax));
            }
            self.h = hnew;
            true
        } else {
            self.h = if err.is_finite() {
                h / (1.0 / c.fac1).min(fac11 / c.safe)
            } else {
                // An overflow or NaN in a stage: the estimate is meaningless,
                // so shrink by the largest factor allowed.
                h * c.fac1
            };
            self.reject = true;
            false
        }
    }
}

/// Hairer's `hinit`: an explicit Euler probe sized so that h^p·max(‖f‖, ‖f'‖) ≈ 0.01 for
/// a method of order p (`order` [-]). Needs f(t, y) in `stages.k[0]`; uses k2 and y1 as
/// scratch; one rhs call.
pub(super) fn hinit<S: OdeSystem>(
    sys: &S,
    t: f64,
    y: &[f64],
    stages: &mut Stages,
    hmax: f64,
    tol: Tolerances,
    order: f64,
) -> f64 {
    let [f0, f1, ..] = &mut stages.k;
    let (f0, y1): (&[f64], _) = (f0, &mut stages.y1);
    let sk = |v: f64| tol.atol + tol.rtol * v.abs();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for (&yi, &fi) in y.iter().zip(f0) {
        dnf += (fi / sk(yi)).powi(2);
        dny += (yi / sk(yi)).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(hmax);
    for ((y1i, &yi), &fi) in y1.iter_mut().zip(y).zip(f0) {
        *y1i = yi + h * fi;
    }
    sys.rhs(t + h, y1, f1);
    let mut der2 = 0.0;
    for ((&yi, &a), &b) in y.iter().zip(f0).zip(f1.iter()) {
        der2 += ((b - a) / sk(yi)).powi(2);
    }
    der2 = der2.sqrt() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).ppowf(1.0 / order)
    };
    (100.0 * h).min(h1).min(hmax)
}

#[cfg(test)]
mod tests {
    use crate::error::Error;
    use crate::solver::testing::*;
    use crate::solver::SolverError;
    use crate::solver::{SolverSettings, SolverStats};

    #[test]
    fn tiny_initial_step_collapses_with_a_typed_error() {
        let settings = SolverSettings {
            initial_step: 1e-20,
            ..SolverSettings::default()
        };
        let err = run(settings, &Oscillator { w: W }, 0.0, &[1.0, 0.0], 1.0, 1.0, &[]).unwrap_err();
        assert!(
            matches!(
                err,
                Error::Solver(SolverError::StepSizeTooSmall { time: 0.0, .. })
            ),
            "{err:?}"
        );
        // A sensible explicit initial step works like the automatic one.
        let settings = SolverSettings {
            initial_step: 1e-3,
            ..SolverSettings::dopri5(1e-9, 1e-12)
        };
        let (_, _, y) = run(settings, &Oscillator { w: W }, 0.0, &[1.0, 0.0], 1.0, 1.0, &[]).unwrap();
        assert!(osc_error(1.0, &y) < 1e-8);
    }

    #[test]
    fn max_step_is_respected() {
        let sys = Oscillator { w: W };
        let free = run(SolverSettings::default(), &sys, 0.0, &[1.0, 0.0], 10.0, 10.0, &[])
            .unwrap()
            .1;
        let capped = SolverSettings {
            max_step: 1e-3,
            ..SolverSettings::default()
        };
        let capped = run(capped, &sys, 0.0, &[1.0, 0.0], 10.0, 10.0, &[]).unwrap().1;
        assert!(free.accepted_steps < 2_000);
        assert!(capped.accepted_steps >= 10_000, "{capped:?}");
    }
    #[test]
    fn step_sequence_matches_hairers_dopri5() {
        // Figures from Hairer's dopri5.f (run through SciPy's `ode('dopri5')` with
        // beta = 0.04) on this oscillator over 0..10 s; it gave the same final
        // state to the last bit. Pins the controller, hinit and FSAL bookkeeping.
        // (dopri5.f counts rejections only after the first accepted step; there
        // were none before it here.)
        let sys = Oscillator { w: W };
        for (rtol, atol, accepted, rejected, rhs, x_end) in [
            (1e-9, 1e-12, 1735, 49, 10706, 0.9999999927325597),
            (1e-6, 1e-8, 420, 51, 2828, 0.9999927407991438),
            (1e-4, 1e-7, 161, 24, 1112, 0.999356169549202),
        ] {
            let (_, stats, y) = run(
                SolverSettings::dopri5(rtol, atol),
                &sys,
                0.0,
                &[1.0, 0.0],
                10.0,
                10.0,
                &[],
            )
            .unwrap();
            let expected = SolverStats {
                accepted_steps: accepted,
                rejected_steps: rejected,
                rhs_evaluations: rhs,
                auto_fallback_step: None,
                kink_stops: 0,
            };
            assert_eq!(stats, expected, "rtol {rtol:e}");
            assert!((y[0] - x_end).abs() < 1e-14, "rtol {rtol:e}: {}", y[0]);
        }
    }
}
