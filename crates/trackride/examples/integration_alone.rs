//! The wall time of the default run's integration alone: the steps of `trackride
//! simulate`'s run (the complete BMP-1, 30 s at 20 km/h on the seed's random road) with
//! its effective ground solved first and without the run's samples, statistics or
//! output. `bench/output_cost.py` runs it between the CLI's runs, so that the process's
//! multiple of its integration is measured in the same state of the machine.
//!
//! `cargo run --release -p trackride --example integration_alone` prints seconds.

use std::hint::black_box;
use std::time::Instant;

use trackride::road::TrackPair;
use trackride::simulation::GroundCache;
use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};

fn main() -> trackride::Result<()> {
    let vehicle = Vehicle::bmp1();
    // The CLI's defaults: 20 km/h, 30 s, the solver's defaults.
    let config = RunConfig {
        speed: 20.0 / 3.6,
        duration: 30.0,
        ..RunConfig::default()
    };
    let spec: RoadSpec = "random".parse()?;
    let road = RoadProfile::from_spec(&spec, config.road_length())?;
    // Through a cache, the whole effective ground is solved as the model is built.
    let sim = Simulation::on_tracks_in(&vehicle, &TrackPair::same(road), config, &GroundCache::new())?;
    let started = Instant::now();
    let stats = sim.integrate_states(|t, y| {
        black_box((t, y));
    })?;
    let seconds = started.elapsed().as_secs_f64();
    black_box(stats);
    println!("{seconds:.9}");
    Ok(())
}
