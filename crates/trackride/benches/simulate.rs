//! Speed of the core: one right-hand-side evaluation and whole 30 s BMP-1 runs
//! (no file output) on the seed's random road, with point and envelope contact, and on
//! the two roads of `bench/compare.sh`. Run with `cargo bench -p trackride`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use trackride::solver::OdeSystem;
use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};

fn setup(road: &str, overrides: &[&str]) -> Simulation {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let vehicle = Vehicle::bmp1().with_overrides(&o).unwrap();
    let config = RunConfig::default();
    let road = if road == "smooth" {
        smooth_class_b()
    } else {
        let spec: RoadSpec = road.parse().unwrap();
        RoadProfile::from_spec(&spec, config.road_length()).unwrap()
    };
    Simulation::new(&vehicle, &road, config).unwrap()
}

/// The smooth random road of `bench/compare.sh`: ISO 8608 class B (seed 1) sampled every
/// 0.05 m over 200 m, as `trackride road --length 200 --dx 0.05` writes it, through an 11-node (0.5 m) moving average, so no tyre lifts off.
fn smooth_class_b() -> RoadProfile {
    let spec: RoadSpec = "iso8608:class=B,seed=1".parse().unwrap();
    let raw = RoadProfile::from_spec(&spec, 200.05).unwrap();
    let n = 4001;
    let x: Vec<f64> = (0..n).map(|k| k as f64 * 0.05).collect();
    let z_raw: Vec<f64> = x.iter().map(|&xi| raw.height(xi)).collect();
    let z: Vec<f64> = (0..n)
        .map(|j| (0..11).map(|m| z_raw[(j + m).clamp(5, n + 4) - 5]).sum::<f64>() / 11.0)
        .collect();
    RoadProfile::from_points(&x, &z).unwrap()
}

fn rhs(c: &mut Criterion) {
    let sim = setup("random", &[]);
    let m = sim.model();
    let mut y = m.rest_state(sim.equilibrium());
    y[0] += 0.01;
    let mut dy = vec![0.0; m.dim()];
    let mut t = 0.0;
    c.bench_function("rhs_evaluation_bmp1_random", |b| {
        b.iter(|| {
            t += 1e-3;
            if t > 29.0 {
                t = 0.0;
            }
            m.rhs(black_box(t), black_box(&y), &mut dy);
            black_box(&dy);
        })
    });
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("run_30s_bmp1");
    g.sample_size(20);
    for (name, road, o) in [
        ("random_point_default", "random", &[][..]),
        ("random_envelope", "random", &["road_wheels.contact=envelope"][..]),
        ("sine_small", "sine:amplitude=0.02,wavelength=6", &[][..]),
        ("smooth_random_class_b", "smooth", &[][..]),
    ] {
        let sim = setup(road, o);
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    sim.run(|s| {
                        black_box(s);
                    })
                    .unwrap(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rhs, runs);
criterion_main!(benches);
