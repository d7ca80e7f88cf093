//! The whole vehicle's linear roll mode against closed forms.

use super::*;
use crate::road::{RoadProfile, RoadSpec};
use std::f64::consts::PI;

/// bmp1-full with linear characteristics: a linear spring without stops, point tyres
/// without damping, no track, no dampers.
fn linear_full() -> Vehicle {
    let o: Vec<String> = [
        "torsion_bar.characteristic=linear",
        "torsion_bar.rate=70000",
        "road_wheels.contact=point",
        "road_wheels.tire_damping=0",
        "shock_absorber.wheels=[]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    Vehicle::from_toml(crate::vehicle::BMP1_FULL_TOML, &o)
        .unwrap()
        .without_track()
}

fn flat_pair() -> TrackPair {
    TrackPair::same(RoadProfile::from_spec(&RoadSpec::Flat, 1000.0).unwrap())
}

/// The roll mode of the linear whole vehicle from its eigenvalues, against closed forms.
#[test]
fn the_linear_roll_frequency_is_the_closed_forms() {
    let vehicle = linear_full();
    let model = FullVehicleModel::new(&vehicle, flat_pair(), 5.0).unwrap();
    let eq = model.static_equilibrium().unwrap();
    let y0 = model.rest_state(&eq);
    let dim = model.dim();
    // The Jacobian by central differences: exact to round-off on a linear model.
    let mut a = vec![0.0; dim * dim];
    let (mut plus, mut minus) = (vec![0.0; dim], vec![0.0; dim]);
    for j in 0..dim {
        let mut y = y0.clone();
        y[j] += 1e-6;
        model.rhs(0.0, &y, &mut plus);
        y[j] -= 2e-6;
        model.rhs(0.0, &y, &mut minus);
        for i in 0..dim {
            a[i * dim + j] = (plus[i] - minus[i]) / 2e-6;
        }
    }
    let eigenvalues = crate::linalg::eigenvalues(&a, dim).unwrap();
    let roll_mode = eigenvalues
        .iter()
        .filter(|l| l.im > 0.0)
        .filter_map(|l| {
            let v = crate::linalg::eigenvector(&a, dim, *l)?;
            let hull = v[FullLayout::ROLL].norm() * 1.27;
            let others = v[FullLayout::HULL].norm() + v[FullLayout::PITCH].norm() * 2.0;
            (hull > 1e3 * others && hull > v[3].norm()).then_some(l.im)
        })
        .fold(f64::NAN, f64::min);
    // Per side n stations of spring k_s in series with tyre k_t at ±B/2.
    let whole = vehicle.hull().whole().unwrap();
    let (k_s, k_t, m_w) = (
        70000.0_f64,
        vehicle.road_wheels().tire_stiffness,
        vehicle.road_wheels().mass,
    );
    let (n, b, j_x) = (
        vehicle.wheel_count() as f64,
        whole.track_width,
        whole.roll_inertia,
    );
    let h2 = (b / 2.0) * (b / 2.0);
    let k_eq = k_s * k_t / (k_s + k_t);
    let quasi_static = (2.0 * n * k_eq * h2 / j_x).sqrt();
    // With the wheels' mass: the hull's roll on an equivalent mass J_x/(2·(B/2)²) over
    // n identical stations, a two-degree-of-freedom chain.
    let m_eq = j_x / (2.0 * h2);
    let (a11, a12, a22) = (n * k_s / m_eq, -n * k_s / m_eq, (k_s + k_t) / m_w);
    let a21 = -k_s / m_w;
    let tr = a11 + a22;
    let det = a11 * a22 - a12 * a21;
    let exact = (0.5 * (tr - (tr * tr - 4.0 * det).sqrt())).sqrt();
    eprintln!(
        "roll: eigenvalue {:.6} Hz, two-degree-of-freedom closed form {:.6} Hz, quasi-static formula {:.6} Hz",
        roll_mode / (2.0 * PI),
        exact / (2.0 * PI),
        quasi_static / (2.0 * PI)
    );
    assert!((roll_mode - exact).abs() < 1e-6 * exact, "{roll_mode} vs {exact}");
    assert!((roll_mode - quasi_static).abs() < 0.02 * quasi_static);
}

/// On its own roads at the model's speed, the driven whole vehicle is the run's model:
/// the same sample, bit for bit, with the distance travelled as x.
#[test]
fn the_driven_whole_vehicle_on_its_own_roads_gives_the_runs_sample() {
    use crate::simulation::SampleBuilder;
    let spec: RoadSpec = "left=sine:amplitude=0.02,wavelength=6;right=sine:amplitude=0.03,wavelength=4"
        .parse()
        .unwrap();
    let road = TrackPair::from_spec(&spec, 50.0).unwrap();
    let model = FullVehicleModel::new(&Vehicle::bmp1_full(), road, 5.0).unwrap();
    let eq = model.static_equilibrium().unwrap();
    let mut y = model.rest_state(&eq);
    y[FullLayout::HULL] += 0.01;
    y[FullLayout::ROLL] += 0.002;
    let t = 0.8;
    let own = SampleBuilder::for_full(&model)
        .fill_full(&model, &eq, t, &y)
        .clone();
    y.push(5.0 * t);
    let mut inputs = HeldInputs::new(2 * model.layout.wheels);
    inputs.speed = 5.0;
    let driven = SampleBuilder::for_full(&model)
        .fill_full_driven(&model, &inputs, &eq, t, &y)
        .clone();
    assert_eq!(own, driven);
    let roll = own.roll.unwrap();
    assert!(roll.acc_roll != 0.0 && roll.track_tension_right.is_some());
    assert!(own.wheels[0].road != own.wheels[6].road);
}

/// Level ground raised by h under the left track and lowered by h under the right one
/// shifts each side's stations by ±h: the hull rolls by 2h/B (right side down) and does
/// not bounce; raised under both, it rises by h without rolling.
#[test]
fn level_ground_under_each_side_places_the_hull_through_both_sides() {
    let vehicle = Vehicle::bmp1_full();
    let b = vehicle.hull().whole().unwrap().track_width;
    let n = vehicle.wheel_count();
    let settle = |left: f64, right: f64| {
        let mut model = FullVehicleModel::new(&vehicle, flat_pair(), 5.0).unwrap();
        let mut ground = vec![left; n];
        ground.extend(vec![right; n]);
        model.settle_on(&ground).unwrap()
    };
    let base = settle(0.0, 0.0);
    let h = 0.01;
    let anti = settle(h, -h);
    assert!(
        (anti.roll - base.roll - 2.0 * h / b).abs() < 1e-9 * h / b,
        "{}",
        anti.roll
    );
    assert!(
        (anti.z_hull - base.z_hull).abs() < 1e-9 * h,
        "{}",
        anti.z_hull - base.z_hull
    );
    assert!((anti.pitch - base.pitch).abs() < 1e-9);
    let up = settle(h, h);
    assert_eq!(up.roll, 0.0);
    assert!((up.z_hull - base.z_hull - h).abs() < 1e-9 * h);
    let mut model = FullVehicleModel::new(&vehicle, flat_pair(), 5.0).unwrap();
    assert!(model.settle_on(&[0.0; 6]).is_err());
}

/// Held road heights after a settle on level ground, integrated: the same heights under
/// both sides never roll the hull (both sides' forces are the same doubles), heights of
/// opposite sign on the linear vehicle never bounce it, and each wheel first feels its
/// tyre's step k_t·h_i (point contact) on its side only.
#[test]
fn held_heights_under_both_sides_roll_the_hull_only_when_they_differ() {
    use crate::solver::{SolverSettings, Stepper};
    // A wave along the wheels, the same shape under both sides.
    let shape: Vec<f64> = (0..6).map(|i| (1.0 + i as f64).sin()).collect();
    let run = |vehicle: &Vehicle, heights: [f64; 2]| {
        let mut model = FullVehicleModel::new(vehicle, flat_pair(), 5.0).unwrap();
        let n = model.layout.wheels;
        let eq = model.settle_on(&vec![0.0; 2 * n]).unwrap();
        let mut inputs = HeldInputs::new(2 * n);
        let mut y0 = model.rest_state(&eq);
        y0.push(0.0);
        let mut at_rest = vec![0.0; y0.len()];
        DrivenFullModel::new(
            &model,
            &HeldInputs {
                road: Some(vec![0.0; 2 * n]),
                ..inputs.clone()
            },
        )
        .rhs(0.0, &y0, &mut at_rest);
        let mut road = shape.iter().map(|s| heights[0] * s).collect::<Vec<_>>();
        road.extend(shape.iter().map(|s| heights[1] * s));
        inputs.road = Some(road);
        let sys = DrivenFullModel::new(&model, &inputs);
        let mut dydt = vec![0.0; y0.len()];
        sys.rhs(0.0, &y0, &mut dydt);
        let l = model.layout;
        let wheel_kick: Vec<f64> = Side::BOTH
            .iter()
            .flat_map(|&side| (0..n).map(move |i| l.velocity(l.wheel(side, i))))
            .map(|j| dydt[j] - at_rest[j])
            .collect();
        let mut stepper = Stepper::new(SolverSettings::dopri5(1e-9, 1e-12), y0.len());
        stepper.start(&sys, 0.0, &y0).unwrap();
        let (mut bounce, mut roll) = (0.0_f64, 0.0_f64);
        let none: &[f64] = &[];
        let mut y = vec![0.0; y0.len()];
        stepper
            .advance_to(&sys, 1.0, none, |step| {
                for k in 1..=10 {
                    let t = step.start() + (step.end() - step.start()) * k as f64 / 10.0;
                    step.interpolate(t, &mut y);
                    bounce = bounce.max((y[FullLayout::HULL] - eq.z_hull).abs());
                    roll = roll.max((y[FullLayout::ROLL] - eq.roll).abs());
                }
                std::ops::ControlFlow::Continue(())
            })
            .unwrap();
        (bounce, roll, wheel_kick)
    };
    // Well within the tyres' static compression: no wheel leaves the ground.
    let h = 0.002;
    let (bounce, roll, _) = run(&Vehicle::bmp1_full(), [h, h]);
    assert_eq!(roll, 0.0);
    assert!(bounce > 1e-3 * h, "{bounce}");
    let linear = linear_full();
    let (bounce, roll, kick) = run(&linear, [h, -h]);
    eprintln!("antiphase on the linear vehicle: roll {roll:e} rad, bounce {bounce:e} m");
    assert!(roll > 1e-3 * h, "{roll}");
    assert!(bounce < 1e-12, "{bounce}");
    let w = linear.road_wheels();
    for (i, s) in shape.iter().enumerate() {
        let expected = w.tire_stiffness * h * s / w.mass;
        assert!(
            (kick[i] - expected).abs() < 1e-9 * expected.abs(),
            "l{}: {}",
            i + 1,
            kick[i]
        );
        assert!(
            (kick[6 + i] + expected).abs() < 1e-9 * expected.abs(),
            "r{}: {}",
            i + 1,
            kick[6 + i]
        );
    }
}

/// At rest on its own roads the whole vehicle is at rest on level ground at the heights
/// under its wheels: the statics do not feel the road's rate under the moving vehicle
/// (tyre damping), as the half model's do not, also when the sides rest at different
/// pitches and Newton's method on the whole vehicle finds the common one.
#[test]
fn the_statics_on_its_own_roads_are_those_on_the_heights_under_its_wheels() {
    use crate::simulation::SampleBuilder;
    let spec: RoadSpec = "left=sine:amplitude=0.02,wavelength=6;right=flat"
        .parse()
        .unwrap();
    let road = TrackPair::from_spec(&spec, 50.0).unwrap();
    let vehicle = Vehicle::bmp1_full();
    assert!(vehicle.road_wheels().tire_damping > 0.0);
    let model = FullVehicleModel::new(&vehicle, road, 5.0).unwrap();
    let own = model.static_equilibrium().unwrap();
    assert!(own.sides[0].pitch != own.sides[1].pitch || own.roll != 0.0);
    let sample = SampleBuilder::for_full(&model)
        .fill_full(&model, &own, 0.0, &model.rest_state(&own))
        .clone();
    let ground: Vec<f64> = sample.wheels.iter().map(|w| w.road).collect();
    assert!(ground[0] > 1e-4 && ground[6] == 0.0, "{ground:?}");
    let mut level = FullVehicleModel::new(&vehicle, flat_pair(), 5.0).unwrap();
    let on = level.settle_on(&ground).unwrap();
    for (a, b, what) in [
        (own.z_hull, on.z_hull, "z_hull"),
        (own.pitch, on.pitch, "pitch"),
        (own.roll, on.roll, "roll"),
        (own.sides[0].z_wheel[0], on.sides[0].z_wheel[0], "z_wheel_l1"),
        (
            own.sides[0].tire_force[0],
            on.sides[0].tire_force[0],
            "tire_force_l1",
        ),
    ] {
        assert!(
            (a - b).abs() < 1e-9 * (1.0 + a.abs()),
            "{what}: {a} on the road, {b} on level ground"
        );
    }
}

/// The whole vehicle's kink coordinates are each side's, left first, on the hull's line
/// above that side (rolled).
#[test]
fn the_whole_vehicles_kinks_are_each_sides() {
    let vehicle = Vehicle::bmp1_full()
        .with_overrides(&["shock_absorber.interpolation=linear".to_string()])
        .unwrap();
    let road = TrackPair::from_spec(&"sine:amplitude=0.02,wavelength=6".parse().unwrap(), 50.0).unwrap();
    let model = FullVehicleModel::new(&vehicle, road, 5.0).unwrap();
    let eq = model.static_equilibrium().unwrap();
    let mut y = model.rest_state(&eq);
    let (n, p) = (model.layout.wheels, model.layout.positions());
    y[FullLayout::ROLL] += 0.01;
    for (k, v) in y[p..2 * p].iter_mut().enumerate() {
        *v = 0.07 * (k as f64 % 5.0 - 2.0);
    }
    let mut c = vec![0.0; model.kink_coordinates()];
    model.kink_values(0.3, &y, &mut c);
    let mut dy = vec![0.0; model.dim()];
    let mut stations = vec![StationState::default(); 2 * n];
    model.rhs_with_stations(0.3, &y, &mut dy, &mut stations);
    let split = model.sides[0].side_kink_count();
    assert_eq!(c.len(), 2 * split);
    super::super::tests::check_kinks(&model.sides[0], &c[..split], &stations[..n]);
    super::super::tests::check_kinks(&model.sides[1], &c[split..], &stations[n..]);
    assert_ne!(c[..split], c[split..], "the roll moves the sides apart");
}
