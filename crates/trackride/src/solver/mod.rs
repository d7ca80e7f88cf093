//! Time integration of the vehicle's equations of motion.
//!
//! # Why an in-house integrator
//!
//! The ride model needs, all at once:
//!
//! * no heap allocation per step: every work buffer is allocated once, when the
//!   [`Integrator`] or [`Stepper`] is built or first sized, so long runs and
//!   parameter sweeps pay nothing per step but arithmetic and right-hand-side
//!   calls;
//! * exact stops at known breakpoint times (road discontinuities such as steps
//!   and kerbs), where a step that straddled the jump would waste many rejected
//!   steps and still smear the jump over the order conditions;
//! * output at exactly the requested sample times, t0 + k·dt_out, taken from a
//!   dense output so that sampling never shortens a step;
//! * a stepping interface for co-simulation (an FMI co-simulation FMU's
//!   `doStep`), which continues its step-size controller from one
//!   communication step to the next and whose state is a plain clone;
//! * later, event location on the same dense output.
//!
//! No available crate gives all of these cleanly, so this module implements
//! well-known methods in a few hundred lines each:
//!
//! * [`Method::Dopri5`]: the adaptive Dormand–Prince 5(4) pair exactly as in
//!   Hairer's `dopri5.f` (Hairer, Nørsett & Wanner, *Solving Ordinary
//!   Differential Equations I*, 2nd ed., 1993, §II.4–II.6): the same
//!   coefficients, the RMS error norm with sc_i = atol + rtol·max(|y_i|, |y1_i|),
//!   the step-size controller (safety 0.9, factor limits 0.2 and 10, Lund
//!   stabilisation with β = 0.04, no growth right after a rejection), the
//!   initial step guess `hinit`, first-same-as-last reuse of the last stage and
//!   Shampine's fifth-order-continuous dense output `contd5`.
//! * [`Method::Tsit5`], [`Method::Dop853`] and [`Method::Vern6`]: Tsitouras 5(4), Hairer's
//!   DOP853 and Verner's 6(5) pair with their dense outputs, on the same step loop
//!   (`adaptive.rs`, behind the `Pair` trait of `pair.rs`).
//! * [`Method::Rk4`]: the classical fixed-step Runge–Kutta method, as a simple,
//!   predictable reference and for models with rough inputs where error control
//!   would only fight the roughness.
//!
//! # Breakpoints and the side of a discontinuity
//!
//! A step never crosses a breakpoint tb: it ends exactly on tb and the
//! integration restarts there. So that the right-hand side sees each side of the
//! jump whatever comparison it uses (`t < tb` or `t <= tb`), the stages of the
//! step that ends on tb are evaluated at the largest float below tb, and the
//! restart evaluates f at the smallest float above tb. The one-ulp time shift is
//! far below any physical effect.
//!
//! # Layout
//!
//! [`Stepper`] (`stepper.rs`) advances an integration from one end time to the
//! next; [`Integrator`] (`integrator.rs`) runs a whole one with output on sample
//! grids (`samples.rs`), in one call of a `Stepper`. The methods are in
//! `dopri5.rs` and `rk4.rs`, the Dormand–Prince coefficients in `tableau.rs`, its
//! step-size controller in `controller.rs`, the interpolants in `dense.rs`.

mod adaptive;
mod controller;
mod dense;
mod dopri5;
mod integrator;
mod kinks;
mod pair;
mod rk4;
mod samples;
mod stepper;
mod tableau;
#[cfg(test)]
mod testing;

pub use crate::error::SolverError;
pub use dense::Step;
pub use integrator::Integrator;
pub use samples::OnGrids;
pub use stepper::Stepper;

use crate::error::{Error, Result};

/// A first-order ODE system y' = f(t, y) of fixed dimension.
///
/// Time t is in seconds; the units of the states are the system's own.
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes f(t, y) into dydt (len = dim). Must not allocate.
    ///
    /// `t` \[s\]; `dydt` in state units per second.
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);
    /// Name of state i for error messages (default `y[i]`).
    fn state_name(&self, i: usize) -> String {
        format!("y[{i}]")
    }
    /// How smooth f is in t between the breakpoints the integration stops at, which
    /// [`Method::Auto`] chooses its pair by (default [`Smoothness::Rough`], the choice
    /// that is never badly wrong).
    fn smoothness(&self) -> Smoothness {
        Smoothness::Rough
    }
    /// How many kink coordinates the system has: functions of (t, y) at whose knots f
    /// stays continuous but its slope jumps (a damper table's knots, a spring's stops).
    /// The adaptive pairs end a step where a coordinate meets a knot, as on a breakpoint,
    /// so that no step spans a kink. Default 0.
    fn kink_coordinates(&self) -> usize {
        0
    }
    /// Writes the kink coordinates at t \[s\], y into `c` (len = `kink_coordinates()`),
    /// each in its own units.
    fn kink_values(&self, _t: f64, _y: &[f64], _c: &mut [f64]) {}
    /// Writes the kink coordinates' rates at t \[s\], y with y' = `dydt` into `c`, in their
    /// units per second. The default holds for coordinates linear in y with no term of
    /// their own in t (a velocity difference, a deflection): their rates are the
    /// coordinates of `dydt`.
    fn kink_rates(&self, t: f64, _y: &[f64], dydt: &[f64], c: &mut [f64]) {
        self.kink_values(t, dydt, c);
    }
    /// The knots of kink coordinate j, increasing, in the coordinate's units.
    fn kink_knots(&self, _j: usize) -> &[f64] {
        &[]
    }
}

/// How smooth a system's forcing is between the breakpoints of its integration: high
/// orders pay only on smooth forcing, because every kink or jump of a derivative that a
/// step crosses cuts that step (a rejection of 12 evaluations for DOP853, of 6 for a
/// 5(4) pair). Ordered from the roughest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Smoothness {
    /// Kinks too dense to stop at: a road linear between grid or file points (under a
    /// point contact), or a spline or envelope fitted to such a road.
    Rough,
    /// A C² cubic spline through a smooth road (the radial tyre's effective ground of an
    /// analytic road): its third derivative jumps, by little, at every node.
    Spline,
    /// Analytic between the breakpoints: sine, flat and obstacle roads under point
    /// contact.
    Analytic,
}

/// Which integrator and its settings.
///
/// The adaptive methods control the error per component with
/// sc_i = atol + rtol·max(|y_i|, |y_new_i|), Hairer's RMS norm and step-size controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The adaptive pair that needs the fewest right-hand-side evaluations for the
    /// tolerance, by [`Method::resolved`]'s rule.
    Auto {
        /// Relative tolerance [-], in (0, 0.1].
        rtol: f64,
        /// Absolute tolerance, in state units, > 0.
        atol: f64,
    },
    /// Adaptive Dormand–Prince 5(4), as Hairer's `dopri5.f`.
    Dopri5 {
        /// Relative tolerance [-], in (0, 0.1].
        rtol: f64,
        /// Absolute tolerance, in state units, > 0.
        atol: f64,
    },
    /// Adaptive Tsitouras 5(4) (Tsit5) with its fourth-order interpolant, on the
    /// controller of `dopri5.f`.
    Tsit5 {
        /// Relative tolerance [-], in (0, 0.1].
        rtol: f64,
        /// Absolute tolerance, in state units, > 0.
        atol: f64,
    },
    /// Adaptive Dormand–Prince 8(5,3), as Hairer's `dop853.f`, with its seventh-order
    /// dense output.
    Dop853 {
        /// Relative tolerance [-], in (0, 0.1].
        rtol: f64,
        /// Absolute tolerance, in state units, > 0.
        atol: f64,
    },
    /// Adaptive Verner 6(5), the "most efficient" pair of Verner (2010) as OrdinaryDiffEq.jl's
    /// `Vern6`, with its sixth-order dense output, on the controller of `dopri5.f` with the
    /// exponent for its fifth-order error estimate.
    Vern6 {
        /// Relative tolerance [-], in (0, 0.1].
        rtol: f64,
        /// Absolute tolerance, in state units, > 0.
        atol: f64,
    },
    /// Classical fixed-step Runge–Kutta 4 with step dt \[s\].
    Rk4 {
        /// Step \[s\], > 0.
        dt: f64,
    },
}

/// The relative tolerances [-] below which [`Method::Auto`] leaves Tsitouras 5(4) for
/// its tight-tolerance pair, by the forcing's [`Smoothness`]: on rough and analytic
/// forcing below 1e-5, on a spline below 1e-8. From `bench/work_precision.md` (30 s at
/// 20 km/h, atol = rtol/100, right-hand-side evaluations): Tsit5 needs the fewest at
/// rtol ≥ 1e-5 on every model and road (2–20 % fewer than Dormand–Prince 5(4)), and on
/// the complete model over the sine road (its spline ground) down to 1e-8 (18 % fewer).
pub const AUTO_TSIT5_FROM: [(Smoothness, f64); 3] = [
    (Smoothness::Rough, 1e-5),
    (Smoothness::Spline, 1e-8),
    (Smoothness::Analytic, 1e-5),
];

/// Below [`AUTO_TSIT5_FROM`], [`Method::Auto`]'s pair by [`Smoothness`]: on rough forcing
/// Dormand–Prince 5(4) (DOP853 needs 2–3× more evaluations there, its long steps cut at
/// every node of the road), on a spline and on analytic forcing DOP853 (on the seed's
/// model over the sine road 13–66 % fewer than Dormand–Prince at rtol 1e-6…1e-10, its
/// steps ending on the damper table's knots). Where the forcing
/// is rougher than the road promised (wheels lifting off, impacts), DOP853 rejects many
/// of its attempts: Auto then leaves it for Dormand–Prince for the rest of the run
/// ([`SolverStats::auto_fallback_step`]).
pub fn auto_tight(smoothness: Smoothness) -> &'static str {
    match smoothness {
        Smoothness::Rough => "dopri5",
        Smoothness::Spline | Smoothness::Analytic => "dop853",
    }
}

impl Method {
    /// The method that runs on a system whose forcing is as smooth as `smoothness`
    /// ([`OdeSystem::smoothness`]): [`Method::Auto`] becomes Tsitouras 5(4) at rtol ≥
    /// the smoothness's bound in [`AUTO_TSIT5_FROM`] and [`auto_tight`]'s pair below it,
    /// with the same tolerances; every other method is itself.
    pub fn resolved_for(self, smoothness: Smoothness) -> Method {
        match self {
            Method::Auto { rtol, atol } => {
                let from = AUTO_TSIT5_FROM
                    .iter()
                    .find(|(s, _)| *s == smoothness)
                    .map_or(1e-5, |(_, from)| *from);
                let name = if rtol >= from {
                    "tsit5"
                } else {
                    auto_tight(smoothness)
                };
                Method::adaptive(name, rtol, atol).unwrap_or(Method::Dopri5 { rtol, atol })
            }
            m => m,
        }
    }

    /// [`Method::resolved_for`] rough forcing, the default of [`OdeSystem::smoothness`].
    pub fn resolved(self) -> Method {
        self.resolved_for(Smoothness::Rough)
    }

    /// The method's name as the command line and the records spell it: `auto`,
    /// `dopri5`, `tsit5`, `dop853`, `vern6` or `rk4`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto { .. } => "auto",
            Method::Dopri5 { .. } => "dopri5",
            Method::Tsit5 { .. } => "tsit5",
            Method::Dop853 { .. } => "dop853",
            Method::Vern6 { .. } => "vern6",
            Method::Rk4 { .. } => "rk4",
        }
    }

    /// The relative and absolute tolerances of an adaptive method; None for RK4.
    pub fn tolerances(self) -> Option<(f64, f64)> {
        match self {
            Method::Auto { rtol, atol }
            | Method::Dopri5 { rtol, atol }
            | Method::Tsit5 { rtol, atol }
            | Method::Dop853 { rtol, atol }
            | Method::Vern6 { rtol, atol } => Some((rtol, atol)),
            Method::Rk4 { .. } => None,
        }
    }

    /// The adaptive method named `name` (`auto`, `dopri5`, `tsit5`, `dop853` or `vern6`) with the
    /// tolerances rtol [-] and atol [state units]; None for any other name.
    pub fn adaptive(name: &str, rtol: f64, atol: f64) -> Option<Method> {
        Some(match name {
            "auto" => Method::Auto { rtol, atol },
            "dopri5" => Method::Dopri5 { rtol, atol },
            "tsit5" => Method::Tsit5 { rtol, atol },
            "dop853" => Method::Dop853 { rtol, atol },
            "vern6" => Method::Vern6 { rtol, atol },
            _ => return None,
        })
    }
}

/// Integrator choice and limits, validated by [`SolverSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Method and its tolerances or step.
    pub method: Method,
    /// Largest step \[s\] (adaptive methods); f64::INFINITY for none.
    pub max_step: f64,
    /// Initial step \[s\], 0 = automatic (Hairer's hinit).
    pub initial_step: f64,
    /// Step budget: attempted steps (accepted + rejected) per integration, or per
    /// [`Stepper::advance_to`] call.
    pub max_steps: u64,
}

impl SolverSettings {
    /// Adaptive Dormand–Prince 5(4) with relative tolerance `rtol` [-] and
    /// absolute tolerance `atol` [state units]; other fields as in [`Default`].
    pub fn dopri5(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Dopri5 { rtol, atol },
            ..Self::default()
        }
    }

    /// The adaptive method chosen for the tolerances (see [`Method::resolved`]) with
    /// relative tolerance `rtol` [-] and absolute tolerance `atol` [state units]; other
    /// fields as in [`Default`].
    pub fn auto(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Auto { rtol, atol },
            ..Self::default()
        }
    }

    /// Adaptive Tsitouras 5(4), tolerances as for [`SolverSettings::dopri5`].
    pub fn tsit5(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Tsit5 { rtol, atol },
            ..Self::default()
        }
    }

    /// Adaptive DOP853, tolerances as for [`SolverSettings::dopri5`].
    pub fn dop853(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Dop853 { rtol, atol },
            ..Self::default()
        }
    }

    /// Adaptive Verner 6(5), tolerances as for [`SolverSettings::dopri5`].
    pub fn vern6(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Vern6 { rtol, atol },
            ..Self::default()
        }
    }

    /// The settings of the method named as the command line spells it ([`Method::name`]:
    /// `auto`, `dopri5`, `tsit5`, `dop853`, `vern6` with `rtol` \[-\] and `atol` \[state units\],
    /// `rk4` with its step `dt` \[s\]), so that every front end reads a name the same way.
    ///
    /// # Errors
    /// [`Error`] naming `solver` for any other name. The values are checked by
    /// [`SolverSettings::validate`].
    pub fn named(name: &str, rtol: f64, atol: f64, dt: f64) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::auto(rtol, atol)),
            "dopri5" => Ok(Self::dopri5(rtol, atol)),
            "tsit5" => Ok(Self::tsit5(rtol, atol)),
            "dop853" => Ok(Self::dop853(rtol, atol)),
            "vern6" => Ok(Self::vern6(rtol, atol)),
            "rk4" => Ok(Self::rk4(dt)),
            _ => Err(Error::invalid(
                "solver",
                name,
                "auto, dopri5, tsit5, dop853, vern6 or rk4",
            )),
        }
    }

    /// Classical Runge–Kutta 4 with fixed step `dt` \[s\]; other fields as in [`Default`].
    pub fn rk4(dt: f64) -> Self {
        SolverSettings {
            method: Method::Rk4 { dt },
            ..Self::default()
        }
    }

    /// Checks every field: rtol in (0, 0.1], atol > 0, dt > 0, all finite;
    /// max_step > 0 (may be infinite), initial_step ≥ 0 and finite, max_steps ≥ 1.
    pub fn validate(&self) -> Result<()> {
        match self.method {
            Method::Auto { rtol, atol }
            | Method::Dopri5 { rtol, atol }
            | Method::Tsit5 { rtol, atol }
            | Method::Dop853 { rtol, atol }
            | Method::Vern6 { rtol, atol } => {
                // Above 0.1 the error estimate no longer bounds anything useful.
                if !(rtol.is_finite() && rtol > 0.0 && rtol <= 0.1) {
                    return Err(Error::invalid(
                        "solver.rtol",
                        rtol,
                        "a finite relative tolerance in (0, 0.1]",
                    ));
                }
                if !(atol.is_finite() && atol > 0.0) {
                    return Err(Error::invalid(
                        "solver.atol",
                        atol,
                        "a finite absolute tolerance > 0",
                    ));
                }
            }
            Method::Rk4 { dt } => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(Error::invalid("solver.dt", dt, "a finite step > 0 s"));
                }
            }
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(Error::invalid(
                "solver.max_step",
                self.max_step,
                "a step > 0 s (inf for no limit)",
            ));
        }
        if !(self.initial_step.is_finite() && self.initial_step >= 0.0) {
            return Err(Error::invalid(
                "solver.initial_step",
                self.initial_step,
                "a finite step ≥ 0 s (0 for automatic)",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::invalid(
                "solver.max_steps",
                self.max_steps,
                "at least 1 step",
            ));
        }
        Ok(())
    }
}

impl Default for SolverSettings {
    /// [`Method::Auto`] with rtol 1e-6, atol 1e-8, no step limit, automatic initial
    /// step, a budget of 50 000 000 steps.
    fn default() -> Self {
        SolverSettings {
            method: Method::Auto {
                rtol: 1e-6,
                atol: 1e-8,
            },
            max_step: f64::INFINITY,
            initial_step: 0.0,
            max_steps: 50_000_000,
        }
    }
}

/// Times \[s\] where the right-hand side is discontinuous, asked for one at a time so
/// that a long run's breakpoints (a grid road's node crossings) need not be stored.
pub trait Breakpoints {
    /// The first breakpoint strictly after `t`, if any.
    fn next_after(&self, t: f64) -> Option<f64>;

    /// Whether the right-hand side itself jumps at the breakpoint `t` (a step edge),
    /// rather than only its time derivative (a kink in the road, where the road height is
    /// continuous). After a jump Dormand–Prince evaluates f again on the right and
    /// restarts its step-size controller; after a kink it keeps the last stage (FSAL) and
    /// the controller, which saves an evaluation at every grid-node crossing. The default,
    /// true, is always safe.
    fn jumps_at(&self, _t: f64) -> bool {
        true
    }
}

impl Breakpoints for [f64] {
    /// A sorted list: binary search.
    fn next_after(&self, t: f64) -> Option<f64> {
        self.get(self.partition_point(|&b| b <= t)).copied()
    }
}

/// Counters of one integration, or of a [`Stepper`] since its start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SolverStats {
    /// Steps that were kept.
    pub accepted_steps: u64,
    /// Steps thrown away by the error control (adaptive methods only), including the first.
    pub rejected_steps: u64,
    /// Calls of [`OdeSystem::rhs`].
    pub rhs_evaluations: u64,
    /// The accepted steps after which [`Method::Auto`] left DOP853 for Dormand–Prince
    /// 5(4) because DOP853 rejected too many attempts (the forcing is rougher than its
    /// road promised: wheels lifting off, impacts); `None` if it did not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto_fallback_step: Option<u64>,
    /// Attempts cut back, before their error was judged, to end where a kink coordinate
    /// meets a knot ([`OdeSystem::kink_coordinates`]); counted neither accepted nor rejected.
    pub kink_stops: u64,
}

/// The tolerances of Dormand–Prince: relative [-] and absolute [state units].
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    rtol: f64,
    atol: f64,
}

impl Tolerances {
    /// The error scale sc = atol + rtol·max(|a|, |b|) of a state that went from a to b.
    #[inline(always)]
    fn scale(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }
}

/// The checks every entry point makes of a start: valid settings, a finite `t0` \[s\]
/// and exactly one initial value per state of `sys`.
fn check_start<S: OdeSystem>(settings: &SolverSettings, sys: &S, t0: f64, y0: &[f64]) -> Result<()> {
    settings.validate()?;
    if !t0.is_finite() {
        return Err(Error::invalid("solver.t0", t0, "a finite start time in s"));
    }
    let n = sys.dim();
    if y0.len() != n {
        return Err(Error::invalid(
            "solver.y0",
            format!("{} states", y0.len()),
            format!("exactly {n} states (the system's dimension)"),
        ));
    }
    Ok(())
}

fn next_up(x: f64) -> f64 {
    // f64::next_up needs Rust 1.86; the workspace supports 1.85.
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    if x > 0.0 {
        f64::from_bits(b + 1)
    } else {
        f64::from_bits(b - 1)
    }
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;
    use crate::error::InputError;

    /// (expected key, t0, y0, t_end, dt_out, breakpoints)
    type BadCall<'a> = (&'a str, f64, &'a [f64], f64, f64, &'a [f64]);

    fn key_of(e: Error) -> String {
        match e {
            Error::Input(InputError::InvalidValue { key, .. }) => key,
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn bad_settings_are_rejected_with_their_key() {
        let ok = SolverSettings::default();
        assert_eq!(ok.validate(), Ok(()));
        assert_eq!(SolverSettings::rk4(1e-3).validate(), Ok(()));
        let cases = [
            (SolverSettings::dopri5(0.0, 1e-8), "solver.rtol"),
            (SolverSettings::dopri5(-1e-6, 1e-8), "solver.rtol"),
            (SolverSettings::dopri5(0.2, 1e-8), "solver.rtol"),
            (SolverSettings::dopri5(f64::NAN, 1e-8), "solver.rtol"),
            (SolverSettings::dopri5(1e-6, 0.0), "solver.atol"),
            (SolverSettings::dopri5(1e-6, f64::INFINITY), "solver.atol"),
            (SolverSettings::rk4(0.0), "solver.dt"),
            (SolverSettings::rk4(-1.0), "solver.dt"),
            (SolverSettings::rk4(f64::INFINITY), "solver.dt"),
            (SolverSettings { max_step: 0.0, ..ok }, "solver.max_step"),
            (
                SolverSettings {
                    max_step: f64::NAN,
                    ..ok
                },
                "solver.max_step",
            ),
            (
                SolverSettings {
                    initial_step: -1.0,
                    ..ok
                },
                "solver.initial_step",
            ),
            (SolverSettings { max_steps: 0, ..ok }, "solver.max_steps"),
        ];
        for (s, key) in cases {
            assert_eq!(key_of(s.validate().unwrap_err()), key, "{s:?}");
            // integrate checks them too.
            let err = run(s, &Logistic, 0.0, &[0.1], 1.0, 0.1, &[]).unwrap_err();
            assert_eq!(key_of(err), key);
        }
        assert!(SolverSettings::dopri5(0.1, 1e-8).validate().is_ok());
        let bad_calls: [BadCall; 8] = [
            ("solver.dt_out", 0.0, &[0.1], 1.0, 0.0, &[]),
            ("solver.dt_out", 0.0, &[0.1], 1.0, f64::NAN, &[]),
            ("solver.t_end", 1.0, &[0.1], 0.5, 0.1, &[]),
            ("solver.t_end", 0.0, &[0.1], f64::INFINITY, 0.1, &[]),
            ("solver.t0", f64::NAN, &[0.1], 1.0, 0.1, &[]),
            ("solver.y0", 0.0, &[0.1, 0.2], 1.0, 0.1, &[]),
            ("solver.breakpoints", 0.0, &[0.1], 1.0, 0.1, &[0.5, 0.2]),
            ("solver.breakpoints", 0.0, &[0.1], 1.0, 0.1, &[f64::NAN]),
        ];
        for (key, t0, y0, t_end, dt_out, bps) in bad_calls {
            let err = run(ok, &Logistic, t0, y0, t_end, dt_out, bps).unwrap_err();
            assert_eq!(key_of(err), key);
        }
    }
    #[test]
    fn next_float_helpers() {
        for x in [0.37, -0.37, 1.0, -1.0, 1e300, 5e-324] {
            assert!(next_up(x) > x && next_down(x) < x);
            assert_eq!(next_down(next_up(x)), x);
        }
        assert_eq!(next_up(0.0), 5e-324);
        assert_eq!(next_down(0.0), -5e-324);
        assert_eq!(next_up(-0.0), 5e-324);
    }
}
