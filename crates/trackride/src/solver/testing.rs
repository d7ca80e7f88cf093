//! What the solver's tests share: an allocation counter, model systems with
//! closed-form solutions, and helpers for whole runs.

use super::{Breakpoints, Integrator, Method, OdeSystem, SolverSettings, SolverStats};
use crate::error::Result;
use crate::math::PortableMath;
use std::cell::Cell;
use std::f64::consts::PI;
use std::ops::ControlFlow;

// ---- Allocation counting, per thread so that parallel tests do not interfere.
struct Counting;
thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, s: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.realloc(p, l, s) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
/// Allocations made by this thread so far.
pub(super) fn allocations() -> u64 {
    ALLOCS.with(|c| c.get())
}

// ---- Models with closed-form solutions, and breakpoints.

/// x'' = −ω²x as (x, v); x(0) = 1, v(0) = 0 → x = cos ωt, v = −ω sin ωt.
pub(super) struct Oscillator {
    pub(super) w: f64,
}
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = -self.w * self.w * y[0];
    }
}
pub(super) const W: f64 = 2.0 * PI * 1.3;
pub(super) fn osc_error(t: f64, y: &[f64]) -> f64 {
    let (s, c) = (W * t).psin_cos();
    (y[0] - c).abs().max((y[1] / W + s).abs())
}

/// y' = y·cos t, y(0) = 1 → y = exp(sin t). Non-autonomous: wrong nodes c_i show.
pub(super) struct ExpSin;
impl OdeSystem for ExpSin {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[0] * t.pcos();
    }
}

/// y' = y(1 − y), y(0) = 0.1 → y = 1 / (1 + 9 e^{−t}). Nonlinear.
pub(super) struct Logistic;
impl OdeSystem for Logistic {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[0] * (1.0 - y[0]);
    }
}
pub(super) fn logistic(t: f64) -> f64 {
    1.0 / (1.0 + 9.0 * (-t).pexp())
}

/// y' = 0 before tb, 1 after; `inclusive` puts tb itself on the left side.
pub(super) struct Jump {
    pub(super) tb: f64,
    pub(super) inclusive: bool,
}
impl OdeSystem for Jump {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, _y: &[f64], d: &mut [f64]) {
        let after = if self.inclusive { t > self.tb } else { t >= self.tb };
        d[0] = if after { 1.0 } else { 0.0 };
    }
}

/// y' = y², y(0) = 1 → y = 1/(1 − t), blows up at t = 1.
pub(super) struct Blowup;
impl OdeSystem for Blowup {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = 0.0;
        d[1] = y[1] * y[1];
    }
    fn state_name(&self, i: usize) -> String {
        ["calm", "z_blow"][i].to_string()
    }
}

/// A right-hand side that turns NaN for t > 0.5, like a sqrt of a negative number.
pub(super) struct NanAfterHalf;
impl OdeSystem for NanAfterHalf {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, _y: &[f64], d: &mut [f64]) {
        d[0] = if t > 0.5 { f64::NAN } else { 1.0 };
    }
    fn state_name(&self, _i: usize) -> String {
        "theta_hull".to_string()
    }
}

// ---- Whole runs.

pub(super) type Trace = Vec<(f64, Vec<f64>)>;

/// A run sampled every dt_out: the samples, the counters and the final state.
pub(super) fn run<S: OdeSystem>(
    settings: SolverSettings,
    sys: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_out: f64,
    bps: &[f64],
) -> Result<(Trace, SolverStats, Vec<f64>)> {
    let mut it = Integrator::new(settings, sys.dim());
    let mut trace = Vec::new();
    let stats = it.integrate(sys, t0..=t_end, y0, dt_out, bps, |t, y| {
        trace.push((t, y.to_vec()));
        ControlFlow::Continue(())
    })?;
    assert_eq!(it.time(), t_end);
    Ok((trace, stats, it.state().to_vec()))
}

/// Every adaptive pair at a tight tolerance, and one fixed-step setting.
pub(super) fn methods() -> [SolverSettings; 5] {
    [
        SolverSettings::dopri5(1e-9, 1e-12),
        SolverSettings::tsit5(1e-9, 1e-12),
        SolverSettings::dop853(1e-9, 1e-12),
        SolverSettings::vern6(1e-9, 1e-12),
        SolverSettings::rk4(1e-3),
    ]
}

/// The right-hand-side calls of an adaptive run with no restart and no dense output of
/// DOP853 or Vern6: f(y0) and the initial-step probe, then six per attempt for the
/// fifth-order pairs and eight for Vern6 (the last stage is the next first), eleven per
/// attempt and one per accepted step for DOP853 (whose last stage is evaluated only for
/// an accepted step).
pub(super) fn pair_calls(method: Method, s: SolverStats) -> u64 {
    let attempts = s.accepted_steps + s.rejected_steps;
    match method.resolved() {
        Method::Dop853 { .. } => 2 + 11 * attempts + s.accepted_steps,
        Method::Vern6 { .. } => 2 + 8 * attempts,
        _ => 2 + 6 * attempts,
    }
}

pub(super) fn sci(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.2e}")).collect::<Vec<_>>().join(" ")
}

/// Observed orders log2(e(n)/e(2n)) must all be within 0.3 of `expected`.
pub(super) fn check_order(name: &str, steps: &[usize], error: impl Fn(usize) -> f64, expected: f64) {
    let errs: Vec<f64> = steps.iter().map(|&n| error(n).abs()).collect();
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).plog2()).collect();
    eprintln!("{name}: errors {} orders {orders:.3?}", sci(&errs));
    for p in &orders {
        assert!((p - expected).abs() < 0.3, "{name}: order {p}");
    }
}

/// y' = max(0, t − tb): f is continuous, its slope jumps at tb.
pub(super) struct Kink {
    pub(super) tb: f64,
}
impl OdeSystem for Kink {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, _y: &[f64], d: &mut [f64]) {
        d[0] = (t - self.tb).max(0.0);
    }
}

/// A sorted list of breakpoints that all say whether f jumps there.
pub(super) struct Marked {
    pub(super) times: Vec<f64>,
    pub(super) jumps: bool,
}
impl Breakpoints for Marked {
    fn next_after(&self, t: f64) -> Option<f64> {
        self.times.next_after(t)
    }
    fn jumps_at(&self, _t: f64) -> bool {
        self.jumps
    }
}
