//! Output on one or two sample grids t0 + k·dt, taken from the dense output of the
//! steps, so that sampling never changes the steps taken.
//!
//! Sample times are computed as `t0 + k as f64 * dt`, never accumulated, so that
//! they are exact multiples and the last one is t_end itself when the span is a
//! multiple of dt.

use super::dense::Step;
use crate::error::{Error, Result};
use std::ops::ControlFlow;

/// Slack, as a fraction of dt_out, that keeps a sample at t_end that rounding put just past it.
const SAMPLE_SLACK: f64 = 1e-9;
/// Fraction of the finer interval within which samples of the two grids are one sample.
const GRID_MERGE: f64 = 1e-9;

/// Sample times t0 + k·dt, k = next..=last, still to be delivered.
#[derive(Debug, Clone, Copy)]
struct Grid {
    t0: f64,
    dt: f64,
    next: u64,
    last: u64,
}

impl Grid {
    fn new(t0: f64, t_end: f64, dt: f64) -> Result<Self> {
        let ratio = (t_end - t0) / dt;
        // Beyond 2^52 consecutive sample times are no longer distinct floats.
        if ratio >= 4.5e15 {
            return Err(Error::invalid(
                "solver.dt_out",
                dt,
                format!(
                    "an output interval giving fewer than 4.5e15 samples over {} s",
                    t_end - t0
                ),
            ));
        }
        let limit = t_end + SAMPLE_SLACK * dt;
        let mut last = (ratio + SAMPLE_SLACK).floor() as u64;
        while last > 0 && t0 + last as f64 * dt > limit {
            last -= 1;
        }
        while t0 + (last + 1) as f64 * dt <= limit {
            last += 1;
        }
        Ok(Grid {
            t0,
            dt,
            next: 1,
            last,
        })
    }

    fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.dt
    }

    /// The next time still to deliver, if any.
    fn upcoming(&self) -> Option<f64> {
        (self.next <= self.last).then(|| self.time(self.next))
    }

    /// True if a sample is due in a step ending at `tb` (all remaining ones on the final step).
    fn due(&self, tb: f64, is_final: bool) -> bool {
        self.next <= self.last && (is_final || self.time(self.next) <= tb)
    }
}

/// Which of the sample grids a delivered sample lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OnGrids {
    /// On the first grid (t0 + k·dt of the first interval).
    pub first: bool,
    /// On the second grid, if there is one.
    pub second: bool,
}

/// The sample times of one or two grids still to be delivered, in time order.
#[derive(Debug)]
pub(super) struct Samples {
    grids: [Grid; 2],
    count: usize,
}

impl Samples {
    /// The grids of intervals `dts` \[s\] (one or two) over [t0, t_end] \[s\], after
    /// the sample at t0, which the caller delivers.
    pub fn new(t0: f64, t_end: f64, dts: &[f64]) -> Result<Self> {
        let first = Grid::new(t0, t_end, dts[0])?;
        let (second, count) = match dts.get(1) {
            Some(&dt) => (Grid::new(t0, t_end, dt)?, 2),
            None => (first, 1),
        };
        Ok(Samples {
            grids: [first, second],
            count,
        })
    }

    /// True if a sample is due in a step ending at `tb` (all remaining ones on the final step).
    fn due(&self, tb: f64, is_final: bool) -> bool {
        self.grids[..self.count].iter().any(|g| g.due(tb, is_final))
    }

    /// The next sample's time and grids; advances past it.
    fn take(&mut self) -> (f64, OnGrids) {
        if self.count == 1 {
            let g = &mut self.grids[0];
            let t = g.time(g.next);
            g.next += 1;
            return (
                t,
                OnGrids {
                    first: true,
                    second: false,
                },
            );
        }
        let (a, b) = (self.grids[0].upcoming(), self.grids[1].upcoming());
        let t = match (a, b) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) => a,
            (None, Some(b)) => b,
            (None, None) => f64::NAN,
        };
        let slack = GRID_MERGE * self.grids[0].dt.min(self.grids[1].dt);
        let mut on = OnGrids::default();
        if a.is_some_and(|a| a <= t + slack) {
            on.first = true;
            self.grids[0].next += 1;
        }
        if b.is_some_and(|b| b <= t + slack) {
            on.second = true;
            self.grids[1].next += 1;
        }
        (t, on)
    }

    /// Delivers the samples due in `step` (all that remain if it is the last),
    /// each interpolated into `out`.
    // Inlined so that the steps with nothing due, most of them, cost one comparison.
    #[inline]
    pub fn emit<F: FnMut(f64, &[f64], OnGrids) -> ControlFlow<()>>(
        &mut self,
        step: &mut Step<'_>,
        out: &mut [f64],
        observer: &mut F,
    ) -> ControlFlow<()> {
        let (tb, is_final) = (step.end(), step.is_last());
        while self.due(tb, is_final) {
            let (tk, on) = self.take();
            step.interpolate(tk, out);
            observer(tk, out, on)?;
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use crate::solver::testing::*;
    use crate::solver::{SolverSettings, SolverStats};

    #[test]
    fn output_times_are_exact_multiples_up_to_and_including_t_end() {
        let sys = Oscillator { w: W };
        for settings in [
            SolverSettings::dopri5(1e-6, 1e-8),
            SolverSettings::rk4(1e-3),
            SolverSettings::rk4(0.03),
        ] {
            let (trace, _, yend) = run(settings, &sys, 0.0, &[1.0, 0.0], 30.0, 0.01, &[]).unwrap();
            assert_eq!(trace.len(), 3001, "{settings:?}");
            assert_eq!(trace.last().unwrap().0, 30.0);
            assert_eq!(trace.last().unwrap().1, yend);
            for (k, (t, _)) in trace.iter().enumerate() {
                assert_eq!(*t, 0.0 + k as f64 * 0.01);
            }
        }
        // Offset start, span not a multiple of dt_out: last sample ≤ t_end.
        let (trace, _, _) = run(SolverSettings::default(), &sys, 0.25, &[1.0, 0.0], 1.0, 0.1, &[]).unwrap();
        let ts: Vec<f64> = trace.iter().map(|s| s.0).collect();
        assert_eq!(ts.len(), 8);
        for (k, t) in ts.iter().enumerate() {
            assert_eq!(*t, 0.25 + k as f64 * 0.1);
        }
        // t_end == t0: only the initial sample.
        let (trace, stats, _) =
            run(SolverSettings::default(), &sys, 2.0, &[1.0, 0.0], 2.0, 0.1, &[]).unwrap();
        assert_eq!(trace.len(), 1);
        assert_eq!(stats, SolverStats::default());
    }
}
