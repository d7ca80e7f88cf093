//! The integration loop allocates nothing per step: the heap allocations made by a run
//! do not depend on how long it is.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};

/// Counts the allocations made by the current thread (tests run on several threads);
/// the allocator of this whole test binary.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: as for alloc and dealloc.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|n| n.get())
}

/// Allocations made by `Simulation::run` (not its set-up) and the steps it took: of a
/// second run, the first having solved the effective ground, which grows with the road.
fn run_allocations(road: &str, overrides: &[&str], duration: f64) -> (u64, u64) {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    // "complete" selects the complete BMP-1 (radial contact, tyre damping, track).
    let vehicle = match overrides.first() {
        Some(&"complete") => Vehicle::bmp1().with_overrides(&o[1..]).unwrap(),
        _ => Vehicle::bmp1_seed().with_overrides(&o).unwrap(),
    };
    let config = RunConfig {
        duration,
        ..RunConfig::default()
    };
    let spec: RoadSpec = road.parse().unwrap();
    let profile = RoadProfile::from_spec(&spec, config.road_length()).unwrap();
    let sim = Simulation::new(&vehicle, &profile, config).unwrap();
    sim.run(|_| {}).unwrap();
    let before = allocations();
    let summary = sim.run(|s| assert!(s.t.is_finite())).unwrap();
    let made = allocations() - before;
    (
        made,
        summary.solver.accepted_steps + summary.solver.rejected_steps,
    )
}

#[test]
fn a_run_allocates_the_same_whatever_its_length() {
    for (road, overrides) in [
        ("sine:amplitude=0.02,wavelength=6", &[][..]),
        ("random", &[][..]),
        ("random", &["complete"][..]),
        ("iso8608:class=C", &["road_wheels.contact=envelope"][..]),
        (
            "bump:height=0.08,length=1,at=2",
            &[
                "shock_absorber.model=series",
                "shock_absorber.stiffness_rebound=4e6",
                "shock_absorber.stiffness_compression=1.5e6",
            ][..],
        ),
    ] {
        let (short, short_steps) = run_allocations(road, overrides, 2.0);
        let (long, long_steps) = run_allocations(road, overrides, 20.0);
        eprintln!("{road} {overrides:?}: {short} allocations in {short_steps} steps, {long} in {long_steps}");
        assert!(
            long_steps > 5 * short_steps,
            "{road}: {short_steps} → {long_steps} steps"
        );
        assert_eq!(long, short, "{road} {overrides:?}: allocations grow with the run");
    }
}
