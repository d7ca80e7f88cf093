//! The whole-run interface: integrate from t0 to t_end, sampling on fixed grids,
//! as one call of a [`Stepper`].

use super::samples::Samples;
use super::{Breakpoints, OdeSystem, OnGrids, SolverSettings, SolverStats, Stepper};
use crate::error::{Error, Result};
use std::ops::{ControlFlow, RangeInclusive};
/// Reusable integrator: owns all work buffers, sized on first use / by new(dim).
///
/// Re-use one `Integrator` for many runs of the same model: after the first run
/// no call allocates.
#[derive(Debug, Clone)]
pub struct Integrator {
    stepper: Stepper,
    /// The sample handed to the observer.
    out: Vec<f64>,
}

impl Integrator {
    /// An integrator with `settings` and buffers for `dim` states.
    ///
    /// The settings are checked by [`Integrator::integrate`], which reports them
    /// as a typed error, not here.
    pub fn new(settings: SolverSettings, dim: usize) -> Self {
        Integrator {
            stepper: Stepper::new(settings, dim),
            out: vec![0.0; dim],
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &SolverSettings {
        self.stepper.settings()
    }

    /// Integrates from (t0, y0) over `t0..=t_end` (times in s).
    ///
    /// # Output
    /// Calls `observer(t, y)` at t0 and at every t_k = t0 + k·dt_out ≤ t_end +
    /// 1e-9·dt_out, with t_k computed as `t0 + k as f64 * dt_out` (never
    /// accumulated, so the times are exact multiples and the last one is t_end
    /// itself when the span is a multiple of dt_out). Between step ends, y comes
    /// from the dense output: Dopri5's `contd5`, each other pair's own interpolant
    /// (see `dense.rs`); for Rk4 the cubic Hermite
    /// interpolant from the end-point values and derivatives, which RK4 has at no
    /// extra cost since f(y_{n+1}) is the next step's k1. A sample on a step's
    /// end gets that step's state itself. The polynomial is only evaluated at
    /// sample times, and `y` is a buffer owned by the integrator. Returning
    /// `ControlFlow::Break(())` stops the run early with `Ok`.
    ///
    /// # Breakpoints
    /// Sorted times in (t0, t_end) where f is discontinuous. The integrator never
    /// steps across one: it ends a step exactly on it and restarts (re-evaluates
    /// f there, resets the controller's error history, keeps the last step size
    /// as a guess); see the module doc for which side of the jump f is asked
    /// for. RK4 shortens its step to land on the breakpoint, then continues on
    /// its own grid t0 + n·dt. Breakpoints outside (t0, t_end) are ignored, so a
    /// model may pass all of its discontinuities.
    ///
    /// # Errors
    /// * [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for invalid settings, a non-finite t0, t_end <
    ///   t0, dt_out ≤ 0, `y0.len() != sys.dim()`, or unsorted or non-finite
    ///   breakpoints (keys `solver.*`).
    /// * [`SolverError::NonFiniteState`](crate::solver::SolverError::NonFiniteState) if a state is not finite after a step (or in
    ///   y0). Dopri5 first rejects a step whose error estimate is not finite and
    ///   shrinks it; when that drives the step below the minimum, the failure
    ///   is reported as non-finite at the last good time, as a shorter step was
    ///   no cure.
    /// * [`SolverError::StepSizeTooSmall`](crate::solver::SolverError::StepSizeTooSmall) when the Dopri5 step falls below
    ///   10·uround·max(|t|, t_end − t0) with uround = 2.3e-16: Hairer's test
    ///   0.1·|h| ≤ uround·|t|, floored by the span so that it also works near
    ///   t = 0. It names the component with the largest scaled error.
    /// * [`SolverError::TooManySteps`](crate::solver::SolverError::TooManySteps) past `max_steps` attempted steps.
    ///
    /// The final state at t_end is left in [`Integrator::state`]; after a Break
    /// it holds the state at the end of the last accepted step, at
    /// [`Integrator::time`].
    pub fn integrate<S: OdeSystem, F: FnMut(f64, &[f64]) -> ControlFlow<()>>(
        &mut self,
        sys: &S,
        span: RangeInclusive<f64>,
        y0: &[f64],
        dt_out: f64,
        breakpoints: &[f64],
        observer: F,
    ) -> Result<SolverStats> {
        if let Some(b) = breakpoints.iter().find(|b| !b.is_finite()) {
            return Err(Error::invalid("solver.breakpoints", b, "finite times in s"));
        }
        if let Some(w) = breakpoints.windows(2).find(|w| w[1] < w[0]) {
            return Err(Error::invalid(
                "solver.breakpoints",
                format!("{} before {}", w[0], w[1]),
                "times sorted in increasing order",
            ));
        }
        self.integrate_with(sys, span, y0, dt_out, breakpoints, observer)
    }

    /// As [`Integrator::integrate`], with the breakpoints given by a [`Breakpoints`]
    /// source that must return finite, increasing times.
    pub fn integrate_with<S: OdeSystem, B: Breakpoints + ?Sized, F: FnMut(f64, &[f64]) -> ControlFlow<()>>(
        &mut self,
        sys: &S,
        span: RangeInclusive<f64>,
        y0: &[f64],
        dt_out: f64,
        bps: &B,
        mut observer: F,
    ) -> Result<SolverStats> {
        self.integrate_on_grids(sys, span, y0, &[dt_out], bps, |t, y, _| observer(t, y))
    }

    /// As [`Integrator::integrate_with`], sampling on one or two grids at once (`dts`, of
    /// length 1 or 2: intervals \[s\]), for example output rows and internal statistics
    /// at different rates. Samples come in time order; one that lies on both grids (within
    /// 1e-9 of the finer interval) is delivered once, and `observer` learns which grids
    /// it is on. t0 is on both. Sampling never changes the steps taken.
    pub fn integrate_on_grids<
        S: OdeSystem,
        B: Breakpoints + ?Sized,
        F: FnMut(f64, &[f64], OnGrids) -> ControlFlow<()>,
    >(
        &mut self,
        sys: &S,
        span: RangeInclusive<f64>,
        y0: &[f64],
        dts: &[f64],
        bps: &B,
        mut observer: F,
    ) -> Result<SolverStats> {
        let (t0, t_end) = span.into_inner();
        if dts.is_empty() || dts.len() > 2 {
            return Err(Error::invalid(
                "solver.dt_out",
                format!("{} intervals", dts.len()),
                "one or two sample intervals",
            ));
        }
        super::check_start(self.settings(), sys, t0, y0)?;
        if !(t_end.is_finite() && t_end >= t0) {
            return Err(Error::invalid(
                "solver.t_end",
                t_end,
                format!("a finite end time ≥ t0 = {t0} s"),
            ));
        }
        if let Some(&dt_out) = dts.iter().find(|dt| !(dt.is_finite() && **dt > 0.0)) {
            return Err(Error::invalid(
                "solver.dt_out",
                dt_out,
                "a finite output interval > 0 s",
            ));
        }
        let n = sys.dim();
        let mut samples = Samples::new(t0, t_end, dts)?;
        self.stepper.start(sys, t0, y0)?;
        self.out.resize(n, 0.0);
        let everywhere = OnGrids {
            first: true,
            second: dts.len() == 2,
        };
        if observer(t0, self.stepper.state(), everywhere).is_break() || t_end == t0 {
            return Ok(self.stepper.stats());
        }
        let out = &mut self.out;
        self.stepper
            .advance_to(sys, t_end, &Before { bps, t_end }, |step| {
                samples.emit(step, out, &mut observer)
            })?;
        Ok(self.stepper.stats())
    }

    /// State at [`Integrator::time`]: after a complete run, the state at t_end.
    pub fn state(&self) -> &[f64] {
        self.stepper.state()
    }

    /// Time \[s\] of [`Integrator::state`].
    pub fn time(&self) -> f64 {
        self.stepper.time()
    }
}

/// The breakpoints before `t_end` \[s\]: an integration ignores one at its end,
/// where there is nothing to restart.
struct Before<'a, B: ?Sized> {
    bps: &'a B,
    t_end: f64,
}

impl<B: Breakpoints + ?Sized> Breakpoints for Before<'_, B> {
    fn next_after(&self, t: f64) -> Option<f64> {
        self.bps.next_after(t).filter(|&b| b < self.t_end)
    }

    fn jumps_at(&self, t: f64) -> bool {
        self.bps.jumps_at(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::testing::*;
    use crate::solver::SolverError;

    #[test]
    fn breakpoint_is_hit_exactly_by_both_methods_and_both_conventions() {
        for inclusive in [false, true] {
            let sys = Jump { tb: 0.37, inclusive };
            for settings in [
                SolverSettings::dopri5(1e-6, 1e-8),
                SolverSettings::vern6(1e-6, 1e-8),
                SolverSettings::default(),
                SolverSettings::rk4(0.1),
                SolverSettings::rk4(0.05),
                SolverSettings::rk4(0.37),
            ] {
                let (trace, stats, yend) = run(settings, &sys, 0.0, &[0.0], 1.0, 0.01, &[0.37]).unwrap();
                assert!(
                    (yend[0] - 0.63).abs() < 1e-12,
                    "{settings:?} {inclusive}: {}",
                    yend[0]
                );
                assert_eq!(trace.len(), 101);
                for (k, (t, y)) in trace.iter().enumerate() {
                    assert_eq!(*t, k as f64 * 0.01);
                    let exact = (t - 0.37).max(0.0);
                    assert!(
                        (y[0] - exact).abs() < 1e-12,
                        "{settings:?} t {t}: {} vs {exact}",
                        y[0]
                    );
                }
                assert_eq!(stats.rejected_steps, 0, "{settings:?}");
            }
        }
    }
    #[test]
    fn blowup_is_reported_near_t_1_with_the_state_name() {
        let sys = Blowup;
        for settings in [
            SolverSettings::dopri5(1e-6, 1e-8),
            SolverSettings::dopri5(1e-10, 1e-12),
            SolverSettings::dopri5(1e-3, 1e-3),
        ] {
            let err = run(settings, &sys, 0.0, &[0.0, 1.0], 2.0, 0.1, &[]).unwrap_err();
            eprintln!("dopri5 blow-up: {err}");
            match err {
                Error::Solver(SolverError::NonFiniteState { time, state })
                | Error::Solver(SolverError::StepSizeTooSmall { time, state, .. }) => {
                    assert!((time - 1.0).abs() < 1e-3, "{time}");
                    assert_eq!(state, "z_blow");
                }
                e => panic!("{e:?}"),
            }
        }
        let err = run(SolverSettings::rk4(0.01), &sys, 0.0, &[0.0, 1.0], 2.0, 0.1, &[]).unwrap_err();
        eprintln!("rk4 blow-up: {err}");
        match err {
            Error::Solver(SolverError::NonFiniteState { time, state }) => {
                assert!((time - 1.0).abs() < 0.1, "{time}");
                assert_eq!(state, "z_blow");
            }
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn nan_from_the_model_is_reported_as_non_finite() {
        let err = run(
            SolverSettings::default(),
            &NanAfterHalf,
            0.0,
            &[0.0],
            1.0,
            0.1,
            &[],
        )
        .unwrap_err();
        eprintln!("dopri5 NaN: {err}");
        match err {
            Error::Solver(SolverError::NonFiniteState { time, state }) => {
                assert!((time - 0.5).abs() < 1e-9, "{time}");
                assert_eq!(state, "theta_hull");
            }
            e => panic!("{e:?}"),
        }
        let err = run(
            SolverSettings::rk4(0.03),
            &NanAfterHalf,
            0.0,
            &[0.0],
            1.0,
            0.1,
            &[],
        )
        .unwrap_err();
        match err {
            Error::Solver(SolverError::NonFiniteState { time, state }) => {
                assert!((0.5..0.5 + 0.03 + 1e-12).contains(&time), "{time}");
                assert_eq!(state, "theta_hull");
            }
            e => panic!("{e:?}"),
        }
        // A non-finite initial state is caught before any step.
        let err = run(
            SolverSettings::default(),
            &Logistic,
            0.0,
            &[f64::NAN],
            1.0,
            0.1,
            &[],
        )
        .unwrap_err();
        assert_eq!(
            err,
            Error::Solver(SolverError::NonFiniteState {
                time: 0.0,
                state: "y[0]".into()
            })
        );
    }

    #[test]
    fn break_stops_early() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut it = Integrator::new(settings, 2);
            let mut calls = 0;
            let stats = it
                .integrate(&sys, 0.0..=100.0, &[1.0, 0.0], 0.01, &[], |t, _| {
                    calls += 1;
                    if t >= 0.5 {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                })
                .unwrap();
            assert_eq!(calls, 51);
            assert!(it.time() >= 0.5 && it.time() < 0.6, "{}", it.time());
            assert!(osc_error(it.time(), it.state()) < 1e-7);
            assert!(stats.accepted_steps < 1000, "{stats:?}");
        }
        // Break at t0: no step at all.
        let mut it = Integrator::new(SolverSettings::default(), 2);
        let stats = it
            .integrate(&sys, 0.0..=1.0, &[1.0, 0.0], 0.1, &[], |_, _| {
                ControlFlow::Break(())
            })
            .unwrap();
        assert_eq!(stats, SolverStats::default());
    }

    #[test]
    fn step_budget_is_enforced() {
        let sys = Oscillator { w: W };
        for method in methods() {
            let settings = SolverSettings {
                max_steps: 5,
                ..method
            };
            let err = run(settings, &sys, 0.0, &[1.0, 0.0], 10.0, 1.0, &[]).unwrap_err();
            assert!(
                matches!(err, Error::Solver(SolverError::TooManySteps { max_steps: 5, time }) if time > 0.0 && time < 10.0),
                "{err:?}"
            );
        }
    }
    #[test]
    fn no_allocation_per_step_and_reuse_gives_identical_results() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut it = Integrator::new(settings, 2);
            let mut counts = Vec::new();
            let mut finals = Vec::new();
            for t_end in [1.0, 30.0, 1.0] {
                let mut last = 0.0;
                let before = allocations();
                let stats = it
                    .integrate(&sys, 0.0..=t_end, &[1.0, 0.0], 0.01, &[0.123, 0.5], |_, y| {
                        last = y[0];
                        ControlFlow::Continue(())
                    })
                    .unwrap();
                counts.push((allocations() - before, stats.accepted_steps));
                finals.push((last, it.state()[0]));
            }
            assert_eq!(
                counts.iter().map(|c| c.0).collect::<Vec<_>>(),
                [0, 0, 0],
                "{settings:?} {counts:?}"
            );
            assert!(counts[1].1 > 10 * counts[0].1);
            assert_eq!(finals[0], finals[2]);
        }
        // An integrator sized for another dimension resizes once, then works.
        let mut it = Integrator::new(SolverSettings::default(), 7);
        it.integrate(&sys, 0.0..=1.0, &[1.0, 0.0], 1.0, &[], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert!(osc_error(1.0, it.state()) < 1e-5);
        let before = allocations();
        it.integrate(&sys, 0.0..=1.0, &[1.0, 0.0], 1.0, &[], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(allocations() - before, 0);
    }
}
