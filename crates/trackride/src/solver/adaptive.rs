//! The adaptive stepping of every embedded pair (see `pair.rs`): the step-size
//! controller, the exact stops at breakpoints and at the end, first-same-as-last
//! reuse, the counters, the dense output handed to the observer and the diagnosis of
//! a collapsed step, written once.

use super::controller;
use super::dense::{Dense, PairDense, Step};
use super::dopri5::Stages;
use super::pair::{stage_order, Pair};
use super::stepper::{LastStep, Stepper};
use super::{next_down, next_up, Breakpoints, OdeSystem, SolverSettings, Tolerances};
use crate::error::{Error, Result};
use crate::solver::SolverError;
use std::ops::ControlFlow;

/// dopri5.f's and dop853.f's unit round-off; a step below 10·UROUND·|t| no longer
/// advances t reliably.
const UROUND: f64 = 2.3e-16;

/// Attempts per window of [`Method::Auto`](super::Method::Auto)'s watch over DOP853.
pub(super) const FALLBACK_WINDOW: u32 = 512;

/// The share of a window's attempts rejected above which [`Method::Auto`](super::Method::Auto)
/// leaves DOP853 for Dormand–Prince 5(4) for the rest of the integration. From
/// `bench/work_precision.md`: where DOP853 needs the fewest evaluations (the seed's model
/// over a 30 mm sine, the complete model over its spline ground) it rejects 3–29 % of its
/// attempts (the seed's model 3–8 % since its steps end on the damper table's knots,
/// whose cuts the watch does not count), where it needs 1.3–3× more than Dormand–Prince
/// (wheels lifting off, rough or obstacle roads) 32–57 %.
pub(super) const FALLBACK_REJECTED_SHARE: f64 = 0.4;

/// The relative tolerance [-] at and below which an attempt that crosses a kink
/// ([`OdeSystem::kink_coordinates`]) is cut back to end on it before its error is
/// judged; above it only when its error rejects it. On the seed's model over the 30 mm
/// sine (`bench/work_precision.md`) a cut costs more than it saves at rtol ≥ 1e-4
/// (Tsit5 28 k evaluations instead of 18.5 k at 1e-3 for a 1.3× smaller error), and
/// saves from 1e-5 down (DOP853 at 1e-9: 157 k instead of 182 k, for an error 2000×
/// smaller).
pub(super) const KINK_CUTS_UNJUDGED_FROM: f64 = 1e-5;

/// [`KINK_CUTS_UNJUDGED_FROM`] on a road of [`Smoothness::Rough`](super::Smoothness::Rough),
/// whose own kinks cut the steps anyway. At rtol 1e-6 cuts before judging doubled the
/// seed's default run (its random road, wheels lifting off: 611 k evaluations against
/// 307 k without kinks, 320 k with rejected attempts cut only) and the complete model's
/// with a linear damper table (346 k, 165 k, 160 k). At 1e-9 that model takes 769 k
/// evaluations with cuts before judging, 656 k without and 868 k without kinks, with
/// peak-bounce errors of 5e-11, 4.5e-10 and 6.6e-10 m. Below this bound every crossing
/// is cut, whatever the error estimate says of it, so that runs that differ only in
/// their error norm (the half model and the whole vehicle on identical tracks) meet the
/// kinks alike.
pub(super) const KINK_CUTS_UNJUDGED_ON_ROUGH_FROM: f64 = 1e-8;

/// [`Method::Auto`](super::Method::Auto)'s count of DOP853's attempts in the current window.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Watch {
    attempts: u32,
    rejected: u32,
}

impl Watch {
    /// Counts one attempt; true when its window closes with too many rejected.
    fn count(&mut self, rejected: bool) -> bool {
        self.attempts += 1;
        self.rejected += u32::from(rejected);
        if self.attempts < FALLBACK_WINDOW {
            return false;
        }
        let rough = f64::from(self.rejected) > FALLBACK_REJECTED_SHARE * f64::from(self.attempts);
        *self = Watch::default();
        rough
    }
}

/// How [`Stepper::advance_pair`] ended without error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Flow {
    /// At the end time, or stopped by the observer.
    Done,
    /// After an accepted step short of the end: the watch found the forcing too rough for
    /// the pair.
    Fallback,
}

/// What the stage buffers hold when the step size collapses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Buffers {
    /// A rejected attempt with this step: y, y1 and the slopes as computed.
    Rejected(f64),
    /// An accepted step with this step, after the FSAL swaps (y ↔ y1, k1 ↔ k[last]).
    Accepted(f64),
    /// Only y and f(y) in k1 (start, or restart at a breakpoint).
    Fresh,
}

/// The error for a step that fell below `min_step` \[s\] at t \[s\], naming the
/// component with the largest scaled error of the last attempt; with no attempt
/// to go by, the component with the largest scaled rate |f_i|/sc_i.
fn too_small<P: Pair, S: OdeSystem>(
    sys: &S,
    t: f64,
    min_step: f64,
    buffers: Buffers,
    y: &[f64],
    stages: &Stages,
    tol: Tolerances,
) -> Error {
    let (h, y, y1, k) = match buffers {
        Buffers::Rejected(h) => (h, y, &stages.y1[..], stage_order(&stages.k, P::LAST, false)),
        Buffers::Accepted(h) => (h, &stages.y1[..], y, stage_order(&stages.k, P::LAST, true)),
        Buffers::Fresh => {
            let k1 = &stages.k[0];
            let scaled = |i: usize| (k1[i] / (tol.atol + tol.rtol * y[i].abs())).abs();
            let worst = (0..y.len()).max_by(|&a, &b| scaled(a).total_cmp(&scaled(b)));
            return Error::Solver(SolverError::StepSizeTooSmall {
                time: t,
                min_step,
                state: sys.state_name(worst.unwrap_or(0)),
            });
        }
    };
    let mut worst = (0usize, f64::NEG_INFINITY);
    for i in 0..y.len() {
        let r = (P::error(h, &k, i) / tol.scale(y[i], y1[i])).abs();
        if !y1[i].is_finite() || r.is_nan() {
            // A shorter step did not cure it: the model itself produced the non-finite value.
            return Error::Solver(SolverError::NonFiniteState {
                time: t,
                state: sys.state_name(i),
            });
        }
        if r > worst.1 {
            worst = (i, r);
        }
    }
    Error::Solver(SolverError::StepSizeTooSmall {
        time: t,
        min_step,
        state: sys.state_name(worst.0),
    })
}

impl Stepper {
    /// [`Stepper::advance_to`] for the pair P, after its checks.
    pub(super) fn advance_pair<P, S, B, F>(
        &mut self,
        sys: &S,
        t_end: f64,
        tol: Tolerances,
        bps: &B,
        mut observer: F,
    ) -> Result<Flow>
    where
        P: Pair,
        S: OdeSystem,
        B: Breakpoints + ?Sized,
        F: FnMut(&mut Step<'_>) -> ControlFlow<()>,
    {
        let SolverSettings {
            max_step,
            initial_step,
            max_steps,
            ..
        } = self.settings;
        let span = t_end - self.t;
        let hmax = max_step.min(span);
        let Stepper {
            t,
            y,
            stages,
            dense,
            controller,
            needs_initial_step,
            pending,
            last,
            buffers,
            stats,
            watch,
            kinks,
            ..
        } = self;
        // On a rough road the road's own kinks cut the steps short anyway: a model's kink
        // is cut to before judging only at tight tolerances.
        let rough_road = sys.smoothness() == crate::solver::Smoothness::Rough;
        // The step wanted before the last attempt was cut back to end on a kink.
        let mut cut_from: Option<f64> = None;
        let mut rough = false;
        let mut attempts: u64 = 0;
        let mut next_bp = bps.next_after(*t).filter(|&b| b <= t_end);

        loop {
            if let Some(at) = pending.take() {
                sys.rhs(at, y, &mut stages.k[0]);
                stats.rhs_evaluations += 1;
                kinks.forget();
                *buffers = Buffers::Fresh;
                if std::mem::take(needs_initial_step) {
                    controller.h = if initial_step > 0.0 {
                        initial_step.min(hmax)
                    } else {
                        stats.rhs_evaluations += 1;
                        controller::hinit(sys, *t, y, stages, hmax, tol, P::CONTROL.order)
                    };
                }
            }
            let (target, at_bp) = match next_bp {
                Some(b) => (b, true),
                None => (t_end, false),
            };
            if attempts >= max_steps {
                return Err(Error::Solver(SolverError::TooManySteps { time: *t, max_steps }));
            }
            let min_step = 10.0 * UROUND * t.abs().max(span);
            let mut h = controller.h;
            if h < min_step {
                return Err(too_small::<P, S>(sys, *t, min_step, *buffers, y, stages, tol));
            }
            let cut = cut_from.take();
            let wanted = cut.map_or(h, |w| w.max(h));
            // Stretching a step by up to 1 % avoids a sliver step before the target; a
            // step cut to end on a kink is not stretched over it again.
            let stretch = if cut.is_some() { 1.0 } else { 1.01 };
            let lands = *t + stretch * h - target > 0.0;
            if lands {
                h = target - *t;
            }
            // Time at which the stages with c = 1 are evaluated: just left of a
            // breakpoint, so that f is its left-hand limit there.
            let t_full = if !lands {
                *t + h
            } else if at_bp {
                next_down(target).max(*t)
            } else {
                target
            };
            let ends = lands && target == t_end;
            attempts += 1;
            stats.rhs_evaluations += P::stages(sys, y, h, *t, t_full, stages);
            let mut err = f64::NAN;
            if kinks.watched() && kinks.suspects(sys, (*t, h), y, &stages.k[0], &stages.y1) {
                let judged_first = tol.rtol
                    > if rough_road {
                        KINK_CUTS_UNJUDGED_ON_ROUGH_FROM
                    } else {
                        KINK_CUTS_UNJUDGED_FROM
                    };
                if judged_first {
                    err = P::error_norm(h, y, stages, tol);
                }
                // Judged first, an attempt is cut to its kink only when its error rejects it,
                // so one that it accepts is not located: the seed's default run on its random
                // road spends a third less on its kinks (105 → 72 M instructions).
                let cut_to = if !judged_first || err > 1.0 {
                    let (crossing, evaluations) = kinks.locate(
                        sys,
                        (*t, h, t_full, wanted),
                        y,
                        &stages.k[0],
                        &stages.y1,
                        P::end_slope(stages),
                    );
                    stats.rhs_evaluations += evaluations;
                    // A cut below the step floor would end the run: such an attempt is judged.
                    crossing.filter(|&theta| theta * h >= min_step)
                } else {
                    None
                };
                if let Some(theta) = cut_to {
                    controller.h = theta * h;
                    cut_from = Some(wanted);
                    *buffers = Buffers::Rejected(h);
                    stats.kink_stops += 1;
                    continue;
                }
            }
            if err.is_nan() {
                err = P::error_norm(h, y, stages, tol);
            }
            let attempt = controller::Attempt {
                h,
                wanted,
                // A step cut to end on a kink is fitted to it as to a breakpoint when it
                // reached the kink. One that fell short goes on from its own error: the
                // location came from a step too long to place the kink well, and going
                // back to that step would creep towards the kink a short step at a time.
                lands: lands || (cut.is_some() && kinks.crossed()),
                // The step the next call starts with is not limited by this call's span.
                hmax: if ends { max_step } else { hmax },
            };
            let accepted = controller.judge(attempt, err, &P::CONTROL);
            if let Some(w) = watch.as_mut() {
                rough |= w.count(!accepted);
            }
            if !accepted {
                *buffers = Buffers::Rejected(h);
                stats.rejected_steps += 1;
                continue;
            }
            stats.accepted_steps += 1;
            let t_new = if lands { target } else { *t + h };
            if let Some(i) = stages.y1.iter().position(|v| !v.is_finite()) {
                return Err(Error::Solver(SolverError::NonFiniteState {
                    time: t_new,
                    state: sys.state_name(i),
                }));
            }
            stats.rhs_evaluations += P::accept(sys, t_full, stages, kinks.end_slope());
            if kinks.watched() {
                kinks.accept();
            }
            // First same as last: the last stage, f(t_new, y_new), is the next step's first.
            std::mem::swap(y, &mut stages.y1);
            stages.k.swap(0, P::LAST);
            dense.filled = false;
            let start = std::mem::replace(t, t_new);
            *buffers = Buffers::Accepted(h);
            *last = Some(LastStep {
                start,
                h,
                full: t_full,
            });
            if lands && at_bp && bps.jumps_at(t_new) {
                // Restart on the right of the breakpoint with a fresh controller.
                *pending = Some(next_up(t_new));
                controller.restart();
            }
            if lands && !ends {
                next_bp = bps.next_after(t_new).filter(|&b| b <= t_end);
            }
            let mut step = Step {
                start,
                end: t_new,
                last: ends,
                y_end: y,
                dense: Dense::Pair(PairDense {
                    kind: P::KIND,
                    h,
                    t: start,
                    t_full,
                    y0: &stages.y1,
                    y1: y,
                    k: stage_order(&stages.k, P::LAST, true),
                    work: &mut *dense,
                    sys,
                    evals: &mut stats.rhs_evaluations,
                }),
            };
            if observer(&mut step).is_break() || ends {
                return Ok(Flow::Done);
            }
            if rough {
                return Ok(Flow::Fallback);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::PortableMath;
    use crate::solver::testing::*;
    use crate::solver::{Method, Smoothness};

    /// A damped oscillator driven by a square wave of period 2π/w_drive whose jumps are
    /// not breakpoints, claiming the smoothness it is given.
    struct Driven {
        w_drive: f64,
        claims: Smoothness,
    }

    impl OdeSystem for Driven {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
            let drive = if (self.w_drive * t).psin() >= 0.0 {
                1.0
            } else {
                -1.0
            };
            d[0] = y[1];
            d[1] = -40.0 * y[0] - 0.5 * y[1] + drive;
        }
        fn smoothness(&self) -> Smoothness {
            self.claims
        }
    }

    #[test]
    fn auto_keeps_dop853_on_smooth_forcing() {
        let sys = Driven {
            w_drive: 0.0,
            claims: Smoothness::Analytic,
        };
        let solve = |settings| run(settings, &sys, 0.0, &[0.01, 0.0], 20.0, 0.01, &[]).unwrap();
        let (auto, dop853) = (
            solve(SolverSettings::auto(1e-9, 1e-11)),
            solve(SolverSettings::dop853(1e-9, 1e-11)),
        );
        assert_eq!(auto.1.auto_fallback_step, None);
        assert_eq!(auto, dop853);
    }

    #[test]
    fn auto_leaves_dop853_where_it_rejects_too_much() {
        // Jumps every 20 ms that no breakpoint announces: each one crossed cuts a step.
        let sys = Driven {
            w_drive: 50.0 * std::f64::consts::PI,
            claims: Smoothness::Analytic,
        };
        let (rtol, atol) = (1e-9, 1e-11);
        let y0 = [0.01, 0.0];
        let solve = |settings| run(settings, &sys, 0.0, &y0, 20.0, 0.01, &[]).unwrap();
        let auto = solve(SolverSettings::auto(rtol, atol));
        let dop853 = solve(SolverSettings::dop853(rtol, atol));
        let dopri5 = solve(SolverSettings::dopri5(rtol, atol));
        let (a, e, d) = (auto.1, dop853.1, dopri5.1);
        let share = e.rejected_steps as f64 / (e.accepted_steps + e.rejected_steps) as f64;
        assert!(share > FALLBACK_REJECTED_SHARE, "DOP853 rejects {share:.2}");
        let at = a.auto_fallback_step.expect("auto fell back");
        // Within the first windows, and then no dearer than Dormand–Prince by more than
        // those windows' DOP853 attempts cost.
        assert!(at < 4 * u64::from(FALLBACK_WINDOW), "{at}");
        assert!(a.rhs_evaluations < d.rhs_evaluations + 12 * 4 * u64::from(FALLBACK_WINDOW));
        assert!(a.rhs_evaluations < e.rhs_evaluations);
        // The same solution as either pair, to the tolerance.
        for ((t, ya), (_, yd)) in auto.0.iter().zip(&dopri5.0) {
            assert!(
                (ya[0] - yd[0]).abs() < 1e-6 * 0.01,
                "t {t}: {} vs {}",
                ya[0],
                yd[0]
            );
        }
        // The method that ran last is Dormand–Prince: a second run from the end, on the
        // stepper left as it is, goes on with it.
        let mut stepper = crate::solver::Stepper::new(SolverSettings::auto(rtol, atol), 2);
        stepper.start(&sys, 0.0, &y0).unwrap();
        assert!(matches!(stepper.method(), Method::Dop853 { .. }));
        stepper
            .advance_to(&sys, 20.0, &[] as &[f64], |_| ControlFlow::Continue(()))
            .unwrap();
        assert!(matches!(stepper.method(), Method::Dopri5 { .. }));
        // The same steps (the integrator's sampling adds only DOP853's dense-output stages).
        let s = stepper.stats();
        assert_eq!(
            (s.accepted_steps, s.rejected_steps, s.auto_fallback_step),
            (a.accepted_steps, a.rejected_steps, a.auto_fallback_step)
        );
        assert_eq!(stepper.state(), &auto.2[..]);
    }
}
