//! Speed of the core: one right-hand-side evaluation and whole 30 s BMP-1 runs (no file
//! output): the complete BMP-1 (radial contact on its effective ground, tyre damping, the
//! track; the default run, with and without its set-up, which builds the effective
//! ground) and the seed's BMP-1 on the seed's random road, with point and envelope
//! contact, and on the two roads of `bench/compare.sh`. Run with `cargo bench -p trackride`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use trackride::road::TrackPair;
use trackride::solver::OdeSystem;
use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};

/// The vehicle (`complete`: the built-in BMP-1, `seed`: the seed's) with overrides, and
/// the road of the default run's length.
fn inputs(vehicle: &str, road: &str, overrides: &[&str]) -> (Vehicle, RoadProfile, RunConfig) {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let base = match vehicle {
        "complete" => Vehicle::bmp1(),
        _ => Vehicle::bmp1_seed(),
    };
    let vehicle = base.with_overrides(&o).unwrap();
    let config = RunConfig::default();
    let road = if road == "smooth" {
        smooth_class_b()
    } else {
        let spec: RoadSpec = road.parse().unwrap();
        RoadProfile::from_spec(&spec, config.road_length()).unwrap()
    };
    (vehicle, road, config)
}

fn setup(vehicle: &str, road: &str, overrides: &[&str]) -> Simulation {
    let (vehicle, road, config) = inputs(vehicle, road, overrides);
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
    for (name, vehicle, o) in [
        ("rhs_evaluation_bmp1_seed_random", "seed", &[][..]),
        ("rhs_evaluation_bmp1_complete_random", "complete", &[][..]),
        (
            "rhs_evaluation_bmp1_complete_point_random",
            "complete",
            &["road_wheels.contact=point"][..],
        ),
        (
            "rhs_evaluation_bmp1_complete_no_track_random",
            "complete",
            &["track.tension=0", "track.belt_stiffness=0"][..],
        ),
        (
            "rhs_evaluation_bmp1_complete_radial_exact_random",
            "complete",
            &["road_wheels.contact=radial-exact"][..],
        ),
    ] {
        let sim = setup(vehicle, "random", o);
        let m = sim.model();
        let mut y = m.rest_state(sim.equilibrium());
        y[0] += 0.01;
        let mut dy = vec![0.0; m.dim()];
        let mut t = 0.0;
        c.bench_function(name, |b| {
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
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("run_30s_bmp1");
    g.sample_size(20);
    // The default run with its set-up: the effective ground of the radial contact and the
    // static equilibrium are part of what a user waits for.
    let (vehicle, road, config) = inputs("complete", "random", &[]);
    g.bench_function("complete_default_with_setup", |b| {
        b.iter(|| {
            let sim = Simulation::new(&vehicle, &road, config).unwrap();
            black_box(sim.run(|s| {
                black_box(s);
            }))
            .unwrap()
        })
    });
    // As the CLI runs it, with its set-up: the effective ground solved as the run
    // reaches it, beside the samples on the second thread.
    g.bench_function("complete_default_pipelined_with_setup", |b| {
        b.iter(|| {
            let sim = Simulation::new(&vehicle, &road, config).unwrap();
            black_box(sim.run_pipelined(|s| {
                black_box(s);
            }))
            .unwrap()
        })
    });
    // The default run's integration alone, the steps of `complete_default` without its
    // samples: the denominator of what the whole process costs besides its integration.
    let sim = setup("complete", "random", &[]);
    g.bench_function("complete_default_integration_alone", |b| {
        b.iter(|| {
            black_box(sim.integrate_states(|t, y| {
                black_box((t, y));
            }))
            .unwrap()
        })
    });
    // As the CLI runs it: the samples taken on a second thread.
    g.bench_function("complete_default_pipelined", |b| {
        b.iter(|| {
            black_box(sim.run_pipelined(|s| {
                black_box(s);
            }))
            .unwrap()
        })
    });
    for (name, vehicle, road, o) in [
        ("complete_default", "complete", "random", &[][..]),
        (
            "complete_sine_small",
            "complete",
            "sine:amplitude=0.02,wavelength=6",
            &[][..],
        ),
        ("seed_random_point", "seed", "random", &[][..]),
        (
            "seed_random_envelope",
            "seed",
            "random",
            &["road_wheels.contact=envelope"][..],
        ),
        (
            "seed_sine_small",
            "seed",
            "sine:amplitude=0.02,wavelength=6",
            &[][..],
        ),
        ("seed_smooth_random_class_b", "seed", "smooth", &[][..]),
    ] {
        let sim = setup(vehicle, road, o);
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

/// The whole vehicle (`bmp1-full`) against the half model (`bmp1`): one right-hand side
/// and a 30 s run on the seed's random road under both tracks, and on two independent
/// random tracks (seeds 1 and 2). The runs' right-hand-side counts are printed, so that
/// a run's time gives its cost per right-hand side.
fn whole_vehicle(c: &mut Criterion) {
    let config = RunConfig::default();
    let random = |seed: u64| {
        let spec: RoadSpec = format!("random:rho=0.45,sigma=0.01732,seed={seed},dx=0.02")
            .parse()
            .unwrap();
        RoadProfile::from_spec(&spec, config.road_length()).unwrap()
    };
    let same = TrackPair::same(random(1));
    let independent = TrackPair {
        left: random(1),
        right: random(2),
    };
    let half = Simulation::new(&Vehicle::bmp1(), &same.left, config).unwrap();
    let full = Simulation::on_tracks(&Vehicle::bmp1_full(), &same, config).unwrap();
    let full_independent = Simulation::on_tracks(&Vehicle::bmp1_full(), &independent, config).unwrap();
    let mut g = c.benchmark_group("whole_vehicle");
    {
        let m = half.model();
        let mut y = half.rest_state();
        y[0] += 0.01;
        let mut dy = vec![0.0; m.dim()];
        let mut t = 0.0;
        g.bench_function("rhs_bmp1", |b| {
            b.iter(|| {
                t = if t > 29.0 { 0.0 } else { t + 1e-3 };
                m.rhs(black_box(t), black_box(&y), &mut dy);
                black_box(&dy);
            })
        });
    }
    {
        let m = full.full_model().unwrap();
        let mut y = full.rest_state();
        y[0] += 0.01;
        y[2] += 0.002;
        let mut dy = vec![0.0; m.dim()];
        let mut t = 0.0;
        g.bench_function("rhs_bmp1_full", |b| {
            b.iter(|| {
                t = if t > 29.0 { 0.0 } else { t + 1e-3 };
                m.rhs(black_box(t), black_box(&y), &mut dy);
                black_box(&dy);
            })
        });
    }
    g.sample_size(20);
    for (name, sim) in [
        ("run_30s_bmp1", &half),
        ("run_30s_bmp1_full_same_terrain", &full),
        ("run_30s_bmp1_full_independent_tracks", &full_independent),
    ] {
        let rhs = sim.run(|_| {}).unwrap().solver.rhs_evaluations;
        eprintln!("{name}: {rhs} right-hand sides per run");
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

criterion_group!(benches, rhs, runs, whole_vehicle);
criterion_main!(benches);
