//! The effective grounds of a study's runs, computed once per road and tyre.
//!
//! A sweep runs every variant and speed over the same terrain, a ride-limit search every
//! speed over the same realisations: the radial contact's effective ground (DESIGN §1.5,
//! [`effective_ground`]) depends on neither the speed nor the suspension, only on the road,
//! the tyre (radius, loaded arc, stiffness, damping, calibration load) and the grid, so
//! one computation serves all of those runs.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, PoisonError};

use crate::contact::{effective_ground, RadialContact};
use crate::error::Result;
use crate::road::RoadProfile;

/// Grounds kept by one [`GroundCache`]: a sweep holds one per (road, track, tyre), and
/// the oldest is dropped beyond this many, so that a long-lived cache stays bounded
/// (a ground is a few hundred kB per km of road).
pub const GROUND_CACHE_CAPACITY: usize = 64;

/// Everything [`effective_ground`] reads, compared exactly (the contact's and the
/// grid's floats by their bits, the road with `==`, which takes −0.0 for 0.0: roads
/// that differ only in a zero's sign share a ground), so that a hit returns the very
/// ground a fresh computation would give.
#[derive(Debug)]
struct GroundKey {
    contact: RadialContact,
    /// x_start, x_end, dx \[m\] as bits.
    grid: [u64; 3],
    road: RoadProfile,
}

impl GroundKey {
    fn matches(&self, contact: &RadialContact, grid: [u64; 3], road: &RoadProfile) -> bool {
        self.grid == grid && self.contact.same_bits(contact) && self.road == *road
    }
}

/// A computed ground, shared by the runs that read it.
type Ground = Arc<RoadProfile>;

/// A bounded, thread-safe store of effective grounds that the runs of a study share:
/// give the same cache to every run (e.g. [`Simulation::on_tracks_in`](crate::Simulation::on_tracks_in))
/// and each (road, tyre, grid) is filtered once. Results are bit-identical to runs
/// without a cache: an entry is only reused for exactly equal inputs.
///
/// Cloning gives a handle to the same store. Runs on several threads may compute one
/// ground twice when they miss it at the same moment (the lock is not held while
/// computing); both give the same bits and one is kept.
#[derive(Debug, Clone, Default)]
pub struct GroundCache {
    entries: Arc<Mutex<VecDeque<(GroundKey, Ground)>>>,
}

impl GroundCache {
    /// An empty cache.
    pub fn new() -> GroundCache {
        GroundCache::default()
    }

    /// Grounds held now (at most [`GROUND_CACHE_CAPACITY`]).
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// True if no ground is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, VecDeque<(GroundKey, Ground)>> {
        // A panic elsewhere leaves only whole entries behind: the store stays usable.
        self.entries.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The effective ground of `contact` on `road` over [x_start, x_end] \[m\] at spacing
    /// `dx` \[m\], complete: from the cache, else computed and kept.
    pub(crate) fn effective_ground(
        &self,
        contact: &RadialContact,
        road: &RoadProfile,
        x_start: f64,
        x_end: f64,
        dx: f64,
    ) -> Result<Ground> {
        let grid = [x_start.to_bits(), x_end.to_bits(), dx.to_bits()];
        let found = self
            .lock()
            .iter()
            .find(|(k, _)| k.matches(contact, grid, road))
            .map(|(_, g)| g.clone());
        if let Some(ground) = found {
            return Ok(ground);
        }
        let ground: Ground = Arc::new(effective_ground(contact, road, x_start, x_end, dx)?);
        let mut entries = self.lock();
        if let Some((_, g)) = entries.iter().find(|(k, _)| k.matches(contact, grid, road)) {
            return Ok(g.clone());
        }
        if entries.len() >= GROUND_CACHE_CAPACITY {
            entries.pop_front();
        }
        entries.push_back((
            GroundKey {
                contact: contact.clone(),
                grid,
                road: road.clone(),
            },
            ground.clone(),
        ));
        Ok(ground)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(static_load: f64) -> RadialContact {
        RadialContact::calibrated(0.38, 0.6, 1.5e6, 2.0e3, static_load).unwrap()
    }

    fn road(text: &str) -> RoadProfile {
        RoadProfile::from_spec(&text.parse().unwrap(), 20.0).unwrap()
    }

    /// Bits of a ground's heights and slopes on a fine grid across its cells.
    fn bits(ground: &RoadProfile) -> Vec<(u64, u64)> {
        (0..=2000)
            .map(|j| {
                let (z, s) = ground.height_and_slope(-1.0 + j as f64 * 0.0101);
                (z.to_bits(), s.to_bits())
            })
            .collect()
    }

    #[test]
    fn a_hit_is_the_fresh_ground_to_the_bit_and_other_inputs_miss() {
        let cache = GroundCache::new();
        let (c, r) = (contact(10_000.0), road("random:seed=3"));
        let fresh = effective_ground(&c, &r, -1.0, 21.0, 0.038).unwrap();
        let first = cache.effective_ground(&c, &r, -1.0, 21.0, 0.038).unwrap();
        let again = cache.clone().effective_ground(&c, &r, -1.0, 21.0, 0.038).unwrap();
        assert!(Arc::ptr_eq(&first, &again), "the clone shares the store");
        assert_eq!(*first, fresh);
        assert_eq!(bits(&first), bits(&fresh));
        assert_eq!(cache.len(), 1);
        // Another load, grid, range or road is another ground.
        let other = cache
            .effective_ground(&contact(11_000.0), &r, -1.0, 21.0, 0.038)
            .unwrap();
        assert_ne!(*other, *first);
        cache.effective_ground(&c, &r, -1.0, 21.0, 0.04).unwrap();
        cache.effective_ground(&c, &r, -1.5, 21.0, 0.038).unwrap();
        let seed = cache
            .effective_ground(&c, &road("random:seed=4"), -1.0, 21.0, 0.038)
            .unwrap();
        assert_ne!(*seed, *first);
        assert_eq!(cache.len(), 5);
        // −0.0 and 0.0 are one number to `==` but not one input.
        let (plus, minus) = (
            RadialContact::calibrated(0.38, 0.6, 1.5e6, 0.0, 10_000.0).unwrap(),
            RadialContact::calibrated(0.38, 0.6, 1.5e6, -0.0, 10_000.0).unwrap(),
        );
        assert!(plus == minus && !plus.same_bits(&minus) && plus.same_bits(&plus.clone()));
    }

    #[test]
    fn the_cache_is_bounded_and_keeps_the_newest() {
        let cache = GroundCache::new();
        let (c, r) = (contact(10_000.0), road("sine:amplitude=0.05,wavelength=3"));
        let end = |k: usize| 2.0 + k as f64 * 0.01;
        let kept: Vec<Ground> = (0..GROUND_CACHE_CAPACITY + 3)
            .map(|k| cache.effective_ground(&c, &r, -1.0, end(k), 0.038).unwrap())
            .collect();
        assert_eq!(cache.len(), GROUND_CACHE_CAPACITY);
        // The newest are held (the same allocation comes back), the three oldest dropped.
        let newest = cache
            .effective_ground(&c, &r, -1.0, end(kept.len() - 1), 0.038)
            .unwrap();
        assert!(Arc::ptr_eq(&newest, &kept[kept.len() - 1]));
        let oldest = cache.effective_ground(&c, &r, -1.0, end(0), 0.038).unwrap();
        assert!(!Arc::ptr_eq(&oldest, &kept[0]));
        assert_eq!(*oldest, *kept[0]);
        assert_eq!(cache.len(), GROUND_CACHE_CAPACITY);
    }
}
