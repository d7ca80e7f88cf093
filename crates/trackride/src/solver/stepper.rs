//! The stepping interface: start once, then advance to one end time after another,
//! with the step-size controller carried from call to call.
//!
//! [`Stepper`] is what a co-simulation master drives (an FMI co-simulation FMU's
//! `doStep(t, h)`), and what [`Integrator`](super::Integrator) runs a whole
//! integration with, in a single [`Stepper::advance_to`] call.

use super::adaptive::{Buffers, Flow, Watch};
use super::controller::Controller;
use super::dense::{DenseWork, Hermite, PairDense};
use super::dopri5::Stages;
use super::kinks::Kinks;
use super::pair::{stage_order, Dop853, Dopri5, Pair, PairKind, Tsit5, Vern6};
use super::rk4::Rk4Grid;
use super::{Breakpoints, Method, OdeSystem, SolverSettings, SolverStats, Step, Tolerances};
use crate::error::{Error, Result};
use crate::solver::SolverError;
use std::ops::ControlFlow;

/// The last accepted step, which ends at the stepper's time.
#[derive(Debug, Clone, Copy)]
pub(super) struct LastStep {
    /// Its start \[s\].
    pub start: f64,
    /// Its size as integrated \[s\] (what the interpolants are scaled with).
    pub h: f64,
    /// The latest time its stages were evaluated at \[s\]: its end, or just left of a
    /// breakpoint there.
    pub full: f64,
}

/// An integration that advances on request, for co-simulation.
///
/// # Semantics
///
/// * [`Stepper::start`] sets (t0, y0) and a fresh controller: the first step is
///   `initial_step`, or Hairer's `hinit` guess, limited by the first call's span.
/// * [`Stepper::advance_to`] takes the steps the controller wants and ends exactly
///   on `t_end`: the step that would pass it, or stop short of it by less than
///   1 % of the step, is fitted to end on it. It stops exactly on breakpoints too,
///   as [`Integrator::integrate`](super::Integrator::integrate) does, a breakpoint
///   on `t_end` included (its left side is seen by the step ending there, its
///   right side by the next call). Between calls the controller keeps its step
///   size (the step it wanted before the last one was fitted to `t_end`, unless
///   the last step's error allows more), its error history and, for
///   Dormand–Prince, the last stage f(t, y) as the next first stage (FSAL): the
///   next call continues as if the run had not been interrupted, except for the
///   fitted steps.
/// * [`Stepper::restart`] is for when the system changed under the stepper (an
///   input jumped at a communication point): the next call evaluates f again, at
///   the current time with the system it is given, and the controller forgets
///   its error history but keeps its step as a guess, as after a breakpoint
///   where f jumps. It costs one evaluation of f.
/// * A clone is the complete state (buffers, controller, counters): it continues
///   bit for bit like the original.
/// * Nothing allocates after [`Stepper::start`] (which allocates only when the
///   dimension changes); the counters run from the start, the step budget
///   `max_steps` applies to each call.
///
/// # Use as an FMI co-simulation FMU
///
/// ```text
/// doStep(t, h):      if an input changed since the last step { stepper.restart() }
///                    stepper.advance_to(&model_with_its_inputs, t + h, &breakpoints, |_| Continue(()))
/// getFMUState:       a clone of the stepper (with the inputs)
/// setFMUState:       a clone of that saved copy replaces the stepper (rollback)
/// ```
///
/// Calls over communication steps of 1 ms, 10 ms or 100 ms give what one long
/// call gives, within the tolerance but not bit for bit, since each call fits its
/// last step to its end time; Dormand–Prince then takes at least one step per
/// call, RK4 keeps its grid t0 + n·dt and adds a step wherever a call ends off it.
///
/// # Example
///
/// ```
/// use std::ops::ControlFlow;
/// use trackride::solver::{OdeSystem, SolverSettings, Stepper};
///
/// /// y' = −y.
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize {
///         1
///     }
///     fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) {
///         dydt[0] = -y[0];
///     }
/// }
///
/// let mut stepper = Stepper::new(SolverSettings::dopri5(1e-8, 1e-10), 1);
/// stepper.start(&Decay, 0.0, &[1.0]).unwrap();
/// for k in 1..=100 {
///     // Communication points computed, not accumulated, so that each lands exactly.
///     let t = k as f64 * 0.01;
///     stepper.advance_to(&Decay, t, &[][..], |_| ControlFlow::Continue(())).unwrap();
///     assert_eq!(stepper.time(), t);
/// }
/// assert!((stepper.state()[0] - (-1.0f64).exp()).abs() < 1e-8);
/// ```
#[derive(Debug, Clone)]
pub struct Stepper {
    pub(super) settings: SolverSettings,
    /// The method that runs: the settings' own, [`Method::Auto`] resolved by the system's
    /// smoothness at [`Stepper::start`].
    pub(super) method: Method,
    /// [`Method::Auto`]'s watch over DOP853's rejections, while it runs DOP853.
    pub(super) watch: Option<Watch>,
    pub(super) started: bool,
    pub(super) t: f64,
    pub(super) y: Vec<f64>,
    pub(super) stages: Stages,
    /// The dense output's coefficients and extra stages of the last accepted step.
    pub(super) dense: DenseWork,
    pub(super) controller: Controller,
    /// Set by a start: the first step is still to be chosen.
    pub(super) needs_initial_step: bool,
    pub(super) rk4_grid: Rk4Grid,
    /// The time \[s\] at which f must be evaluated into k1 before the next step: after
    /// a start, a restart, or a breakpoint where f jumps.
    pub(super) pending: Option<f64>,
    pub(super) last: Option<LastStep>,
    /// What the stage buffers hold, to diagnose a collapsed Dormand–Prince step.
    pub(super) buffers: Buffers,
    /// The kink coordinates' segments, for steps that end on a kink.
    pub(super) kinks: Kinks,
    pub(super) stats: SolverStats,
}

impl Stepper {
    /// A stepper with `settings` and buffers for `dim` states, to be started with
    /// [`Stepper::start`], which checks the settings.
    pub fn new(settings: SolverSettings, dim: usize) -> Self {
        let v = || vec![0.0; dim];
        Stepper {
            settings,
            method: settings.method.resolved(),
            watch: None,
            started: false,
            t: 0.0,
            y: v(),
            stages: Stages::new(dim),
            dense: DenseWork::new(dim),
            controller: Controller::new(0.0),
            needs_initial_step: true,
            rk4_grid: Rk4Grid { t0: 0.0, next: 1 },
            pending: None,
            last: None,
            buffers: Buffers::Fresh,
            kinks: Kinks::default(),
            stats: SolverStats::default(),
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// The method that runs (or will run, before a start): the settings' method with
    /// [`Method::Auto`] resolved by the started system's [`OdeSystem::smoothness`].
    pub fn method(&self) -> Method {
        self.method
    }

    /// Starts at (t0 \[s\], y0) with a fresh controller and zero counters; f is first
    /// evaluated by the next [`Stepper::advance_to`].
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) for invalid settings, a non-finite t0 or
    /// `y0.len() != sys.dim()`; [`SolverError::NonFiniteState`](crate::solver::SolverError::NonFiniteState) for a non-finite y0.
    pub fn start<S: OdeSystem>(&mut self, sys: &S, t0: f64, y0: &[f64]) -> Result<()> {
        self.started = false;
        super::check_start(&self.settings, sys, t0, y0)?;
        let n = sys.dim();
        if self.y.len() != n {
            self.y.resize(n, 0.0);
            self.stages.resize(n);
            self.dense.resize(n);
        }
        self.kinks.resize(sys.kink_coordinates(), n);
        self.method = self.settings.method.resolved_for(sys.smoothness());
        self.watch = (matches!(self.settings.method, Method::Auto { .. })
            && matches!(self.method, Method::Dop853 { .. }))
        .then(Watch::default);
        self.t = t0;
        self.y.copy_from_slice(y0);
        if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
            return Err(Error::Solver(SolverError::NonFiniteState {
                time: t0,
                state: sys.state_name(i),
            }));
        }
        self.controller = Controller::new(0.0);
        self.needs_initial_step = true;
        self.rk4_grid = Rk4Grid { t0, next: 1 };
        self.pending = Some(t0);
        self.last = None;
        self.buffers = Buffers::Fresh;
        self.stats = SolverStats::default();
        self.started = true;
        Ok(())
    }

    /// Integrates to `t_end` \[s\] ≥ [`Stepper::time`], ending exactly on it, and shows
    /// every accepted step to `observer`, whose `ControlFlow::Break(())` stops the call
    /// after that step with `Ok` (the stepper can go on from there). See [`Stepper`]
    /// for what carries over to the next call. `bps` must return finite,
    /// increasing times; `t_end` = [`Stepper::time`] does nothing.
    ///
    /// # Errors
    /// [`InputError::InvalidValue`](crate::error::InputError::InvalidValue) if the stepper was not started, `sys.dim()` is not
    /// the started dimension, or `t_end` is not finite or before the current time;
    /// otherwise those of [`Integrator::integrate`](super::Integrator::integrate),
    /// the step-size floor being 10·uround·max(|t|, span of this call). After an
    /// error the stepper holds the last accepted step's end and must be started
    /// again.
    pub fn advance_to<S, B, F>(&mut self, sys: &S, t_end: f64, bps: &B, observer: F) -> Result<()>
    where
        S: OdeSystem,
        B: Breakpoints + ?Sized,
        F: FnMut(&mut Step<'_>) -> ControlFlow<()>,
    {
        if !self.started {
            return Err(Error::invalid(
                "solver.start",
                "none",
                "a started stepper (Stepper::start succeeded)",
            ));
        }
        if sys.dim() != self.y.len() {
            return Err(Error::invalid(
                "solver.dim",
                sys.dim(),
                format!("the dimension started with, {}", self.y.len()),
            ));
        }
        if !(t_end.is_finite() && t_end >= self.t) {
            return Err(Error::invalid(
                "solver.t_end",
                t_end,
                format!("a finite end time ≥ the current time {} s", self.t),
            ));
        }
        if t_end == self.t {
            return Ok(());
        }
        // The steps below overwrite the buffers the last step's dense output is made from.
        self.last = None;
        let mut observer = observer;
        let result = loop {
            let flow = match self.method {
                Method::Dopri5 { rtol, atol } | Method::Auto { rtol, atol } => self
                    .advance_pair::<Dopri5, _, _, _>(
                        sys,
                        t_end,
                        Tolerances { rtol, atol },
                        bps,
                        &mut observer,
                    ),
                Method::Tsit5 { rtol, atol } => self.advance_pair::<Tsit5, _, _, _>(
                    sys,
                    t_end,
                    Tolerances { rtol, atol },
                    bps,
                    &mut observer,
                ),
                Method::Dop853 { rtol, atol } => self.advance_pair::<Dop853, _, _, _>(
                    sys,
                    t_end,
                    Tolerances { rtol, atol },
                    bps,
                    &mut observer,
                ),
                Method::Vern6 { rtol, atol } => self.advance_pair::<Vern6, _, _, _>(
                    sys,
                    t_end,
                    Tolerances { rtol, atol },
                    bps,
                    &mut observer,
                ),
                Method::Rk4 { dt } => self
                    .advance_rk4(sys, t_end, dt, bps, &mut observer)
                    .map(|()| Flow::Done),
            };
            match flow {
                Ok(Flow::Fallback) => {
                    // The last slope, f(t, y), in k1 is Dormand–Prince's first stage too;
                    // its controller starts afresh from DOP853's step.
                    if let Some((rtol, atol)) = self.method.tolerances() {
                        self.method = Method::Dopri5 { rtol, atol };
                    }
                    self.watch = None;
                    self.controller.restart();
                    self.stats.auto_fallback_step = Some(self.stats.accepted_steps);
                }
                other => break other.map(|_| ()),
            }
        };
        if result.is_err() {
            self.started = false;
            self.last = None;
        }
        result
    }

    /// Makes the next [`Stepper::advance_to`] evaluate f again, at the current time
    /// with the system it is given, and forget the controller's error history: for
    /// when the system changed under the stepper (an input jumped). Does nothing
    /// to a stepper that was not started, whose first call evaluates f anyway.
    pub fn restart(&mut self) {
        if self.started {
            // A breakpoint where f jumps may have asked for f just right of t already.
            self.pending = Some(self.pending.map_or(self.t, |at| at.max(self.t)));
            self.controller.restart();
        }
    }

    /// Current time \[s\]: t0 after a start, then the end of the last accepted step.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// State at [`Stepper::time`].
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Counters since the start.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Writes the state at `t` \[s\] into `out` (len = the dimension) from the dense
    /// output of the last accepted step, which ends at [`Stepper::time`]; false, and
    /// `out` untouched, if `t` is outside that step or no step was taken since the
    /// start or since the last [`Stepper::advance_to`] began (whose steps reuse the
    /// buffers). The same numbers as [`Step::interpolate`]. `sys` must be the system
    /// the step was taken with: the dense output of DOP853 and of Vern6 evaluates it three
    /// times per step the first time the step is sampled (counted in [`Stepper::stats`]).
    pub fn dense<S: OdeSystem>(&mut self, sys: &S, t: f64, out: &mut [f64]) -> bool {
        let Some(LastStep { start, h, full }) = self.last else {
            return false;
        };
        let end = self.t;
        if !(start <= t && t <= end) {
            return false;
        }
        let Some(s) = super::dense::fraction(start, end, t) else {
            out.copy_from_slice(&self.y);
            return true;
        };
        // The first-same-as-last swaps moved the step's start state into y1 and
        // exchanged its first and last slopes.
        let kind = match self.method {
            Method::Rk4 { .. } => {
                Hermite {
                    h,
                    y0: &self.stages.y1,
                    f0: &self.stages.k[4],
                    y1: &self.y,
                    f1: &self.stages.k[0],
                }
                .eval(s, out);
                return true;
            }
            Method::Tsit5 { .. } => PairKind::Tsit5,
            Method::Dop853 { .. } => PairKind::Dop853,
            Method::Vern6 { .. } => PairKind::Vern6,
            Method::Dopri5 { .. } | Method::Auto { .. } => PairKind::Dopri5,
        };
        let last = match kind {
            PairKind::Dopri5 => Dopri5::LAST,
            PairKind::Tsit5 => Tsit5::LAST,
            PairKind::Dop853 => Dop853::LAST,
            PairKind::Vern6 => Vern6::LAST,
        };
        PairDense {
            kind,
            h,
            t: start,
            t_full: full,
            y0: &self.stages.y1,
            y1: &self.y,
            k: stage_order(&self.stages.k, last, true),
            work: &mut self.dense,
            sys,
            evals: &mut self.stats.rhs_evaluations,
        }
        .eval(s, out);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::InputError;
    use crate::solver::testing::*;
    use std::f64::consts::PI;

    fn go(_: &mut Step<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    #[test]
    fn communication_steps_agree_with_one_long_call() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut long = Stepper::new(settings, 2);
            long.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            long.advance_to(&sys, 10.0, &[][..], go).unwrap();
            assert_eq!(long.time(), 10.0);
            let one = long.stats();
            assert!(osc_error(10.0, long.state()) < 1e-7);
            for dt in [1e-3f64, 1e-2, 1e-1] {
                let calls = (10.0 / dt).round() as u32;
                let mut st = Stepper::new(settings, 2);
                st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
                let mut worst: f64 = 0.0;
                for k in 1..=calls {
                    let t = k as f64 * dt;
                    st.advance_to(&sys, t, &[][..], go).unwrap();
                    assert_eq!(st.time(), t);
                    worst = worst.max(osc_error(t, st.state()));
                }
                let s = st.stats();
                let apart = (0..2)
                    .map(|i| (st.state()[i] - long.state()[i]).abs())
                    .fold(0.0, f64::max);
                eprintln!(
                    "{settings:?}, calls of {dt} s: {s:?} (one call: {one:?}), worst error {worst:.2e}, \
                     {apart:.2e} from one call"
                );
                // Within the tolerance of the closed form, and of the single call.
                assert!(worst < 1e-7, "{worst:e}");
                assert!(apart < 1e-7 * W, "{apart:e}");
                match settings.method {
                    Method::Dopri5 { .. }
                    | Method::Tsit5 { .. }
                    | Method::Dop853 { .. }
                    | Method::Vern6 { .. }
                    | Method::Auto { .. } => {
                        // The last stage is carried over and the controller is not
                        // restarted: no evaluation beyond the start's two and the stages
                        // of each attempt, and no fresh initial steps.
                        assert_eq!(s.rhs_evaluations, pair_calls(settings.method, s));
                        // At most one step more per call than the controller wanted.
                        assert!(s.accepted_steps >= u64::from(calls).min(one.accepted_steps));
                        assert!(s.accepted_steps <= one.accepted_steps + u64::from(calls), "{s:?}");
                        assert!(s.rejected_steps <= one.rejected_steps + 10, "{s:?}");
                    }
                    Method::Rk4 { .. } => {
                        // The communication points are on the RK4 grid: the same steps.
                        assert_eq!(s, one);
                        assert!(apart < 1e-12, "{apart:e}");
                    }
                }
            }
        }
    }

    /// y' = a·(u − y): a first-order lag behind an input u held over each step.
    struct Lag {
        a: f64,
        u: f64,
    }
    impl OdeSystem for Lag {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = self.a * (self.u - y[0]);
        }
    }

    /// Runs the lag over 0..3 s in 10 ms communication steps with u = 0, 1, −0.5
    /// on the three seconds, restarting where u jumps if `restart`; returns the
    /// worst error against the closed form and the counters.
    fn lag_run(restart: bool) -> (f64, SolverStats) {
        let mut sys = Lag { a: 7.0, u: 0.0 };
        let mut st = Stepper::new(SolverSettings::dopri5(1e-9, 1e-12), 1);
        st.start(&sys, 0.0, &[0.3]).unwrap();
        let (mut t_k, mut y_k) = (0.0, 0.3);
        let mut worst: f64 = 0.0;
        for k in 1..=300 {
            let u = [0.0, 1.0, -0.5][(k - 1) / 100];
            if u != sys.u {
                let t = st.time();
                y_k = sys.u + (y_k - sys.u) * (-sys.a * (t - t_k)).exp();
                t_k = t;
                sys.u = u;
                if restart {
                    st.restart();
                }
            }
            let t = k as f64 * 0.01;
            st.advance_to(&sys, t, &[][..], go).unwrap();
            let exact = sys.u + (y_k - sys.u) * (-sys.a * (t - t_k)).exp();
            worst = worst.max((st.state()[0] - exact).abs());
        }
        (worst, st.stats())
    }

    #[test]
    fn restart_after_an_input_jump() {
        let (with, s) = lag_run(true);
        let (without, _) = lag_run(false);
        eprintln!("input jumps: worst error {with:.2e} with restart, {without:.2e} without; {s:?}");
        assert!(with < 1e-8, "{with:e}");
        // Without the restart the first step after a jump starts from the old slope.
        assert!(without > 100.0 * with, "{without:e} vs {with:e}");
        // Each restart costs one evaluation and no initial-step guess.
        assert_eq!(
            s.rhs_evaluations,
            2 + 6 * (s.accepted_steps + s.rejected_steps) + 2
        );
    }

    #[test]
    fn a_breakpoint_on_or_between_communication_points_is_exact() {
        // A restart at every communication point, as for inputs that change at each,
        // must not lose the evaluation on the right of a breakpoint there.
        for (tb, restarts) in [(37.0 * 0.01, false), (0.375, false), (37.0 * 0.01, true)] {
            for inclusive in [false, true] {
                let sys = Jump { tb, inclusive };
                for settings in [SolverSettings::dopri5(1e-6, 1e-8), SolverSettings::rk4(0.003)] {
                    let mut st = Stepper::new(settings, 1);
                    st.start(&sys, 0.0, &[0.0]).unwrap();
                    for k in 1..=100 {
                        let t = k as f64 * 0.01;
                        if restarts {
                            st.restart();
                        }
                        st.advance_to(&sys, t, &[tb][..], go).unwrap();
                        let exact = (t - tb).max(0.0);
                        assert!(
                            (st.state()[0] - exact).abs() < 1e-12,
                            "{settings:?} tb {tb} {inclusive}, t {t}: {} vs {exact}",
                            st.state()[0]
                        );
                    }
                    let s = st.stats();
                    assert_eq!(s.rejected_steps, 0, "{settings:?} tb {tb}");
                    if let (Method::Dopri5 { .. }, false) = (settings.method, restarts) {
                        // One more evaluation, on the right of the breakpoint.
                        assert_eq!(s.rhs_evaluations, 2 + 6 * s.accepted_steps + 1);
                    }
                }
            }
        }
    }

    #[test]
    fn a_clone_continues_bit_for_bit() {
        let sys = Oscillator { w: W };
        let bps = Marked {
            times: vec![0.4, 1.5, 2.25],
            jumps: true,
        };
        let same = |a: &Stepper, b: &Stepper| {
            assert_eq!(a.time().to_bits(), b.time().to_bits());
            let bits = |s: &Stepper| s.state().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
            assert_eq!(a.stats(), b.stats());
        };
        for settings in methods() {
            let mut st = Stepper::new(settings, 2);
            st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            st.advance_to(&sys, 1.234, &bps, go).unwrap();
            let mut copy = st.clone();
            for s in [&mut st, &mut copy] {
                s.advance_to(&sys, 2.0, &bps, go).unwrap();
                s.restart();
            }
            // Saved with a restart pending.
            let saved = st.clone();
            for s in [&mut st, &mut copy] {
                s.advance_to(&sys, 5.0, &bps, go).unwrap();
            }
            same(&st, &copy);
            // Rollback: the saved state redoes the same steps.
            let mut again = saved.clone();
            again.advance_to(&sys, 5.0, &bps, go).unwrap();
            same(&st, &again);
            assert!(osc_error(5.0, st.state()) < 1e-7);
        }
    }

    #[test]
    fn a_break_leaves_a_stepper_that_goes_on_as_if_uninterrupted() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut whole = Stepper::new(settings, 2);
            whole.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            whole.advance_to(&sys, 10.0, &[][..], go).unwrap();
            let mut st = Stepper::new(settings, 2);
            st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            st.advance_to(&sys, 10.0, &[][..], |step| {
                if step.end() >= 3.0 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
            assert!(st.time() >= 3.0 && st.time() < 3.1, "{}", st.time());
            st.advance_to(&sys, 10.0, &[][..], go).unwrap();
            assert_eq!(st.state(), whole.state(), "{settings:?}");
            assert_eq!(st.stats(), whole.stats());
        }
    }

    #[test]
    fn the_observer_sees_each_accepted_step_once_in_order() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut st = Stepper::new(settings, 2);
            st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            for t_end in [0.25, 0.25, 1.0] {
                let (t0, before) = (st.time(), st.stats().accepted_steps);
                let mut ends = vec![t0];
                let mut last_flags = Vec::new();
                st.advance_to(&sys, t_end, &[0.6][..], |step| {
                    assert_eq!(step.start(), *ends.last().unwrap());
                    assert!(step.end() > step.start());
                    assert_eq!(step.state().len(), 2);
                    ends.push(step.end());
                    last_flags.push(step.is_last());
                    ControlFlow::Continue(())
                })
                .unwrap();
                assert_eq!(ends.len() as u64 - 1, st.stats().accepted_steps - before);
                if t_end > t0 {
                    assert_eq!(*ends.last().unwrap(), t_end);
                    assert_eq!(last_flags.iter().filter(|&&l| l).count(), 1);
                    assert!(last_flags.last().unwrap());
                } else {
                    // Advancing to the current time does nothing.
                    assert!(last_flags.is_empty());
                }
            }
        }
    }

    #[test]
    fn dense_output_of_the_last_step() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut st = Stepper::new(settings, 2);
            let mut out = [f64::NAN; 2];
            st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            assert!(!st.dense(&sys, 0.0, &mut out), "no step yet");
            let mut seen = (0.0, 0.0, [0.0; 2]);
            st.advance_to(&sys, 0.5, &[][..], |step| {
                let mid = 0.5 * (step.start() + step.end());
                let mut y = [0.0; 2];
                step.interpolate(mid, &mut y);
                seen = (step.start(), mid, y);
                ControlFlow::Continue(())
            })
            .unwrap();
            let (start, mid, y_mid) = seen;
            // The same numbers as the observer's interpolation, close to the closed form.
            assert!(st.dense(&sys, mid, &mut out));
            assert_eq!(out, y_mid);
            assert!(osc_error(mid, &out) < 1e-7, "{settings:?}");
            assert!(st.dense(&sys, 0.5, &mut out));
            assert_eq!(out, st.state());
            assert!(st.dense(&sys, start, &mut out));
            assert!(osc_error(start, &out) < 1e-7);
            // Outside the last step: nothing.
            out = [f64::NAN; 2];
            assert!(!st.dense(&sys, 0.5 + 1e-9, &mut out));
            assert!(!st.dense(&sys, start - 1e-9, &mut out));
            assert!(out.iter().all(|v| v.is_nan()));
            // A restart leaves the last step's dense output as it was.
            st.restart();
            assert!(st.dense(&sys, mid, &mut out));
            assert_eq!(out, y_mid);
        }
    }

    #[test]
    fn no_allocation_while_stepping() {
        let sys = Oscillator { w: W };
        for settings in methods() {
            let mut st = Stepper::new(settings, 2);
            let mut out = [0.0; 2];
            let before = allocations();
            st.start(&sys, 0.0, &[1.0, 0.0]).unwrap();
            for k in 1..=2000 {
                let t = k as f64 * 1e-3 * PI;
                st.advance_to(&sys, t, &[0.5, 1.0][..], go).unwrap();
                assert!(st.dense(&sys, t, &mut out));
                if k % 100 == 0 {
                    st.restart();
                }
            }
            assert_eq!(allocations() - before, 0, "{settings:?}");
            assert!(osc_error(st.time(), st.state()) < 1e-6);
        }
    }

    #[test]
    fn bad_calls_are_typed_errors() {
        let key = |e: Error| match e {
            Error::Input(InputError::InvalidValue { key, .. }) => key,
            e => panic!("{e:?}"),
        };
        let sys = Oscillator { w: W };
        let mut st = Stepper::new(SolverSettings::default(), 2);
        st.restart();
        let err = st.advance_to(&sys, 1.0, &[][..], go).unwrap_err();
        assert_eq!(key(err), "solver.start");
        let bad = Stepper::new(SolverSettings::rk4(0.0), 2).start(&sys, 0.0, &[1.0, 0.0]);
        assert_eq!(key(bad.unwrap_err()), "solver.dt");
        assert_eq!(
            key(st.start(&sys, f64::NAN, &[1.0, 0.0]).unwrap_err()),
            "solver.t0"
        );
        assert_eq!(key(st.start(&sys, 0.0, &[1.0]).unwrap_err()), "solver.y0");
        assert_eq!(
            st.start(&sys, 0.0, &[1.0, f64::INFINITY]).unwrap_err(),
            Error::Solver(SolverError::NonFiniteState {
                time: 0.0,
                state: "y[1]".into()
            })
        );
        st.start(&sys, 1.0, &[1.0, 0.0]).unwrap();
        for t_end in [0.5, f64::NAN, f64::INFINITY] {
            let err = st.advance_to(&sys, t_end, &[][..], go).unwrap_err();
            assert_eq!(key(err), "solver.t_end", "{t_end}");
        }
        let err = st.advance_to(&Logistic, 2.0, &[][..], go).unwrap_err();
        assert_eq!(key(err), "solver.dim");
        // Advancing to the current time evaluates nothing.
        st.advance_to(&sys, 1.0, &[][..], go).unwrap();
        assert_eq!(st.stats(), SolverStats::default());
        st.advance_to(&sys, 2.0, &[][..], go).unwrap();
        assert_eq!(st.time(), 2.0);
        // A failed step leaves the last good state, and the stepper must start again.
        let mut st = Stepper::new(SolverSettings::rk4(0.01), 2);
        st.start(&Blowup, 0.0, &[0.0, 1.0]).unwrap();
        assert!(matches!(
            st.advance_to(&Blowup, 2.0, &[][..], go),
            Err(Error::Solver(SolverError::NonFiniteState { .. }))
        ));
        assert!(st.time() < 1.1 && st.state().iter().all(|v| v.is_finite()));
        let err = st.advance_to(&Blowup, 2.0, &[][..], go).unwrap_err();
        assert_eq!(key(err), "solver.start");
    }
}
