//! Tabulated C¹ profiles: heights and slopes on a grid, cubic Hermite in between (the
//! effective ground of radial contact), in a table that can be read while it is filled.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, TryLockError};

use super::*;

/// What fills a [`HermiteTable`] whose cells are not all known when it is built: the
/// radial contact's effective ground, solved stretch by stretch along X.
pub(crate) trait HermiteSource: Send {
    /// Works out the next cells in X and hands them to [`HermiteTable::publish`].
    ///
    /// # Errors
    /// The source's, after which it is not called again.
    fn advance(&mut self, table: &HermiteTable) -> Result<()>;

    /// Publishes at least the first `cells` cells (all that are left if there are fewer),
    /// working on up to `threads` threads.
    ///
    /// # Errors
    /// As [`HermiteSource::advance`].
    fn fill(&mut self, table: &HermiteTable, cells: usize, threads: usize) -> Result<()>;
}

/// A uniform grid X_i = x0 + i·dx with heights and slopes, cubic Hermite in between (C¹),
/// stored per cell as the cubic's coefficients in the cell's coordinate u ∈ [0, 1]
/// (z + u·(m + u·(a2 + u·a3)), m the slope times dx) so that a lookup is one Horner sum;
/// the end heights hold outside, with zero slope.
///
/// The cells may be published in increasing X while the table is read (a run integrates
/// over the first metres of its effective ground while the rest is solved): a reader
/// that reaches a cell not yet published works it out itself from the table's
/// [`HermiteSource`], or waits while another thread does. Every cell is written once,
/// so what a reader sees does not depend on who filled the table, or when.
pub(crate) struct HermiteTable {
    x0: f64,
    dx: f64,
    /// 1/dx [1/m]: the hot path multiplies instead of dividing.
    inv_dx: f64,
    /// The cells' coefficients as bits, each written once before `ready` passes it.
    cells: Box<[[AtomicU64; 4]]>,
    /// Cells published, from the first: a reader loads it with `Acquire`, the publisher
    /// stores it with `Release` after the cells, so a reader below it sees them written.
    ready: AtomicUsize,
    /// The first and last heights \[m\] as bits: the height before and after the grid,
    /// published with the first and the last cell.
    before: AtomicU64,
    after: AtomicU64,
    /// What fills the rest: `None` once every cell is published, or after a failure.
    source: Mutex<Option<Box<dyn HermiteSource>>>,
    /// Why the source stopped before the last cell.
    failure: OnceLock<Error>,
}

/// What [`HermiteTable::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Advance {
    /// Published the next stretch of cells.
    Advanced,
    /// Nothing: another thread is filling the table now.
    Busy,
    /// Nothing: every cell is published, or the source failed.
    Settled,
}

/// The cubic of one cell from its end heights `z0`, `z1` \[m\] and slopes `s0`, `s1` [m/m]
/// over spacing `dx` \[m\].
pub(crate) fn hermite_cell(z0: f64, z1: f64, s0: f64, s1: f64, dx: f64) -> [f64; 4] {
    let (m0, m1) = (s0 * dx, s1 * dx);
    [z0, m0, 3.0 * (z1 - z0) - 2.0 * m0 - m1, 2.0 * (z0 - z1) + m0 + m1]
}

impl HermiteTable {
    /// A table of `cells` cells from `x0` at spacing `dx` \[m\], none of them published:
    /// `source` publishes them.
    pub(crate) fn filled_by(x0: f64, dx: f64, cells: usize, source: Box<dyn HermiteSource>) -> HermiteTable {
        HermiteTable::empty(x0, dx, cells, Some(source))
    }

    fn empty(x0: f64, dx: f64, cells: usize, source: Option<Box<dyn HermiteSource>>) -> HermiteTable {
        HermiteTable {
            x0,
            dx,
            inv_dx: 1.0 / dx,
            cells: (0..cells).map(|_| Default::default()).collect(),
            ready: AtomicUsize::new(0),
            before: AtomicU64::new(f64::NAN.to_bits()),
            after: AtomicU64::new(f64::NAN.to_bits()),
            source: Mutex::new(source),
            failure: OnceLock::new(),
        }
    }

    /// The table of heights `z` \[m\] and slopes `slope` [m/m] at X_i = x0 + i·dx, complete.
    fn complete_from(x0: f64, dx: f64, z: &[f64], slope: &[f64]) -> HermiteTable {
        let cells: Vec<[f64; 4]> = (0..z.len() - 1)
            .map(|i| hermite_cell(z[i], z[i + 1], slope[i], slope[i + 1], dx))
            .collect();
        let table = HermiteTable::empty(x0, dx, cells.len(), None);
        table.publish(&cells, Some(z[0]), Some(z[z.len() - 1]));
        table
    }

    /// Number of cells (grid points − 1).
    pub(crate) fn len(&self) -> usize {
        self.cells.len()
    }

    /// Grid origin and spacing \[m\].
    pub(crate) fn grid(&self) -> (f64, f64) {
        (self.x0, self.dx)
    }

    /// Publishes `cells` after those already published, with the first height \[m\] if
    /// they begin the table and the last if they end it. Only the table's source calls it,
    /// from one thread at a time.
    pub(crate) fn publish(&self, cells: &[[f64; 4]], first: Option<f64>, last: Option<f64>) {
        let from = self.ready.load(Ordering::Relaxed);
        for (slot, cell) in self.cells[from..from + cells.len()].iter().zip(cells) {
            for (a, v) in slot.iter().zip(cell) {
                a.store(v.to_bits(), Ordering::Relaxed);
            }
        }
        if let Some(z) = first {
            self.before.store(z.to_bits(), Ordering::Relaxed);
        }
        if let Some(z) = last {
            self.after.store(z.to_bits(), Ordering::Relaxed);
        }
        self.ready.store(from + cells.len(), Ordering::Release);
    }

    /// Cells published so far.
    pub(crate) fn ready(&self) -> usize {
        self.ready.load(Ordering::Acquire)
    }

    /// True once every cell is published.
    pub(crate) fn is_complete(&self) -> bool {
        self.ready() == self.cells.len()
    }

    /// Height \[m\] and slope [m/m] at ground coordinate `x` \[m\]; NaN if the table's
    /// source failed before the cell under `x`.
    #[inline(always)]
    pub(crate) fn at(&self, x: f64) -> (f64, f64) {
        let t = (x - self.x0) * self.inv_dx;
        let n = self.cells.len();
        if t >= 0.0 {
            // Through u32 for speed, as in `RoadProfile::height`: t past the last cell
            // (the cast saturates) gives i ≥ n.
            let i = t as u32 as usize;
            if i >= n {
                (self.after(), 0.0)
            } else {
                if !self.reach(i + 1) {
                    return (f64::NAN, f64::NAN);
                }
                let u = t - i as f64;
                let [z, m, a2, a3] = self.cells[i]
                    .each_ref()
                    .map(|a| f64::from_bits(a.load(Ordering::Relaxed)));
                (
                    z + u * (m + u * (a2 + u * a3)),
                    (m + u * (2.0 * a2 + 3.0 * u * a3)) * self.inv_dx,
                )
            }
        } else {
            (self.before(), 0.0)
        }
    }

    /// Cell `i`'s coefficients (see [`HermiteTable`]), filling the table up to it.
    pub(crate) fn cell(&self, i: usize) -> [f64; 4] {
        if !self.reach(i + 1) {
            return [f64::NAN; 4];
        }
        self.cells[i]
            .each_ref()
            .map(|a| f64::from_bits(a.load(Ordering::Relaxed)))
    }

    /// The height before the grid \[m\], filling its first cell.
    pub(crate) fn before(&self) -> f64 {
        if !self.reach(1) {
            return f64::NAN;
        }
        f64::from_bits(self.before.load(Ordering::Relaxed))
    }

    /// The height after the grid \[m\], filling the table.
    pub(crate) fn after(&self) -> f64 {
        if !self.reach(self.cells.len()) {
            return f64::NAN;
        }
        f64::from_bits(self.after.load(Ordering::Relaxed))
    }

    /// True once at least `cells` cells are published: at once when they are, else after
    /// filling them (or waiting for the thread that is); false if the source failed first.
    #[inline(always)]
    fn reach(&self, cells: usize) -> bool {
        cells <= self.ready.load(Ordering::Acquire) || self.fill_to(cells)
    }

    #[cold]
    #[inline(never)]
    fn fill_to(&self, cells: usize) -> bool {
        while cells > self.ready() {
            match self.advance() {
                Advance::Advanced => {}
                // Another thread is filling: its stretch takes a fraction of a millisecond.
                Advance::Busy => std::thread::yield_now(),
                // Complete, or failed before these cells.
                Advance::Settled => return cells <= self.ready(),
            }
        }
        true
    }

    /// Publishes every remaining cell, on up to `threads` threads.
    ///
    /// # Errors
    /// The source's, now or from an earlier fill.
    pub(crate) fn complete(&self, threads: usize) -> Result<()> {
        self.fill(self.cells.len(), threads)
    }

    /// Publishes at least the cells up to ground coordinate `x` \[m\], on up to `threads`
    /// threads.
    ///
    /// # Errors
    /// As [`HermiteTable::fill`].
    pub(crate) fn fill_through(&self, x: f64, threads: usize) -> Result<()> {
        let t = ((x - self.x0) * self.inv_dx).max(0.0);
        self.fill(
            (t.min(self.cells.len() as f64) as usize).saturating_add(1),
            threads,
        )
    }

    /// Publishes at least the first `cells` cells (at most all), on up to `threads`
    /// threads.
    ///
    /// # Errors
    /// The source's, now or from an earlier fill.
    pub(crate) fn fill(&self, cells: usize, threads: usize) -> Result<()> {
        let cells = cells.min(self.cells.len());
        if cells > self.ready() {
            let mut source = self
                .source
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if let Some(s) = source.as_mut() {
                let outcome = s.fill(self, cells, threads);
                self.settle(&mut source, outcome);
            }
        }
        match self.failure.get() {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    /// Works out the next stretch of cells unless another thread is filling the table:
    /// for a thread with time to spare beside the readers.
    pub(crate) fn advance(&self) -> Advance {
        let mut source = match self.source.try_lock() {
            Ok(source) => source,
            Err(TryLockError::WouldBlock) => return Advance::Busy,
            // A source that panicked fills nothing more; the panic is its thread's.
            Err(TryLockError::Poisoned(_)) => return Advance::Settled,
        };
        let Some(s) = source.as_mut() else {
            return Advance::Settled;
        };
        let outcome = s.advance(self);
        self.settle(&mut source, outcome);
        Advance::Advanced
    }

    /// Keeps a source's error, and lets the source go once the table is complete or it
    /// has failed: nothing calls it again.
    fn settle(&self, source: &mut Option<Box<dyn HermiteSource>>, outcome: Result<()>) {
        if let Err(e) = outcome {
            let _ = self.failure.set(e);
        }
        if self.is_complete() || self.failure.get().is_some() {
            *source = None;
        }
    }

    /// Why the table's source stopped before its last cell, if it did.
    pub(crate) fn failure(&self) -> Option<&Error> {
        self.failure.get()
    }
}

impl std::fmt::Debug for HermiteTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HermiteTable")
            .field("x0", &self.x0)
            .field("dx", &self.dx)
            .field("cells", &self.cells.len())
            .field("ready", &self.ready())
            .finish()
    }
}

impl PartialEq for HermiteTable {
    /// Equal grids and equal numbers in every cell and end (filling both tables).
    fn eq(&self, other: &HermiteTable) -> bool {
        if std::ptr::eq(self, other) {
            return true;
        }
        self.x0 == other.x0
            && self.dx == other.dx
            && self.len() == other.len()
            && self.after() == other.after()
            && self.before() == other.before()
            && (0..self.len()).all(|i| self.cell(i) == other.cell(i))
    }
}

impl RoadProfile {
    /// A profile of heights `z` \[m\] and slopes `slope` [m/m] at X_i = x0 + i·dx \[m\],
    /// cubic Hermite in between, so that both height and slope are continuous; the end
    /// heights hold outside. Built by the front of a contact model (the effective ground of
    /// radial contact), not from user input.
    ///
    /// # Panics
    /// If `z` and `slope` differ in length or hold fewer than 2 values, or `dx` is not
    /// finite and > 0: these are the caller's numerics.
    pub fn from_hermite(x0: f64, dx: f64, z: Vec<f64>, slope: Vec<f64>) -> RoadProfile {
        assert!(
            z.len() >= 2 && z.len() == slope.len(),
            "from_hermite: need ≥ 2 heights and as many slopes"
        );
        assert!(
            dx.is_finite() && dx > 0.0,
            "from_hermite: dx = {dx} must be finite and > 0"
        );
        RoadProfile::from_table(Arc::new(HermiteTable::complete_from(x0, dx, &z, &slope)))
    }

    /// The profile of a Hermite table, published or still being filled.
    pub(crate) fn from_table(table: Arc<HermiteTable>) -> RoadProfile {
        let length = table.x0 + table.len() as f64 * table.dx;
        RoadProfile {
            shape: Shape::Hermite(table),
            length,
        }
    }

    /// The table of a tabulated C¹ profile (see [`RoadProfile::from_hermite`]), for a
    /// contact model that reads it directly in its hot loop.
    pub(crate) fn hermite_table(&self) -> Option<Arc<HermiteTable>> {
        match &self.shape {
            Shape::Hermite(table) => Some(table.clone()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Publishes the cells of z = X (slope 1, unit spacing) two at a time, and fails once
    /// `good` cells are out.
    struct Ramp {
        good: usize,
    }

    impl HermiteSource for Ramp {
        fn advance(&mut self, table: &HermiteTable) -> Result<()> {
            let from = table.ready();
            if from >= self.good {
                return Err(Error::invalid(
                    "road",
                    from,
                    "a ramp's first cells (the test's failure)",
                ));
            }
            let to = (from + 2).min(table.len());
            let cells: Vec<[f64; 4]> = (from..to)
                .map(|i| hermite_cell(i as f64, i as f64 + 1.0, 1.0, 1.0, 1.0))
                .collect();
            let n = table.len();
            table.publish(&cells, (from == 0).then_some(0.0), (to == n).then_some(n as f64));
            Ok(())
        }

        fn fill(&mut self, table: &HermiteTable, cells: usize, _: usize) -> Result<()> {
            while table.ready() < cells {
                self.advance(table)?;
            }
            Ok(())
        }
    }

    fn ramp(cells: usize, good: usize) -> HermiteTable {
        HermiteTable::filled_by(0.0, 1.0, cells, Box::new(Ramp { good }))
    }

    #[test]
    fn a_reader_fills_the_table_as_far_as_it_reads() {
        let table = ramp(10, usize::MAX);
        assert_eq!(table.ready(), 0);
        assert_eq!(
            table.at(-3.0),
            (0.0, 0.0),
            "the first height holds before the grid"
        );
        assert_eq!(table.ready(), 2);
        assert_eq!(table.at(4.25), (4.25, 1.0));
        assert_eq!(table.ready(), 6, "only the stretches up to the cell read");
        assert_eq!(table.advance(), Advance::Advanced);
        assert_eq!(table.ready(), 8);
        assert_eq!(table.at(12.0), (10.0, 0.0), "the last height holds after it");
        assert!(table.is_complete());
        assert_eq!(table.advance(), Advance::Settled);
        assert!(table.complete(2).is_ok() && table.failure().is_none());
        assert_eq!(table, ramp(10, usize::MAX));
        assert_ne!(table, ramp(9, usize::MAX));
    }

    #[test]
    fn past_a_failed_source_the_table_reads_nan_and_keeps_the_error() {
        let table = ramp(10, 4);
        assert_eq!(table.at(3.5), (3.5, 1.0), "the cells before the failure");
        let (z, slope) = table.at(6.5);
        assert!(z.is_nan() && slope.is_nan());
        assert!(table.after().is_nan() && table.cell(9).iter().all(|c| c.is_nan()));
        assert_eq!(table.advance(), Advance::Settled);
        let e = table.complete(2).unwrap_err();
        assert!(e.to_string().contains("the test's failure"), "{e}");
        assert_eq!(table.failure(), Some(&e));
        assert_eq!(table.at(1.5), (1.5, 1.0), "what was published stays");
    }

    #[test]
    fn two_threads_reading_one_table_see_the_same_cells() {
        let table = ramp(1000, usize::MAX);
        let read = |from: usize| {
            (from..from + 500)
                .map(|i| table.at(i as f64 + 0.5).0)
                .collect::<Vec<_>>()
        };
        let (a, b) = std::thread::scope(|scope| {
            let a = scope.spawn(|| read(400));
            (a.join().unwrap(), read(100))
        });
        assert!(a.iter().enumerate().all(|(k, z)| *z == 400.5 + k as f64));
        assert!(b.iter().enumerate().all(|(k, z)| *z == 100.5 + k as f64));
        assert_eq!(table.ready(), 900);
    }
}
