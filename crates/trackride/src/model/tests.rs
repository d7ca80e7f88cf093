use super::*;
use crate::road::{RoadProfile, RoadSpec};

fn model_of(vehicle: &Vehicle) -> HalfVehicleModel {
    let road = RoadProfile::from_spec(&RoadSpec::Flat, 100.0).unwrap();
    HalfVehicleModel::new(vehicle, road, 20.0 / 3.6).unwrap()
}

fn bmp1_model() -> HalfVehicleModel {
    model_of(&Vehicle::bmp1_seed())
}

#[test]
fn complete_model_rests_in_its_equilibrium_with_the_track_loads() {
    let m = model_of(&Vehicle::bmp1());
    let eq = m.static_equilibrium().unwrap();
    let y = m.rest_state(&eq);
    let mut dy = vec![0.0; m.dim()];
    let mut stations = vec![StationState::default(); 6];
    let load = m.rhs_with_stations(0.0, &y, &mut dy, &mut stations).unwrap();
    let p = m.layout.positions();
    for (j, a) in dy[p..].iter().enumerate() {
        assert!(
            a.abs() < 1e-9 * GRAVITY,
            "state {} acceleration {a}",
            m.layout.name(p + j)
        );
    }
    // At rest the belt holds its static tension and length.
    let belt = m.track_belt().unwrap();
    assert!(
        (load.tension - belt.static_tension()).abs() < 1e-6,
        "{}",
        load.tension
    );
    assert!((load.length - belt.static_length()).abs() < 1e-12);
    // The belt's forces are internal: the tyres carry the whole weight...
    let total: f64 = eq.tire_force.iter().sum();
    let weight = (5500.0 + 6.0 * 120.0) * GRAVITY;
    assert!(((total - weight) / weight).abs() < 1e-9, "{total} vs {weight}");
    // ...and the tension unloads the end wheels, which it lifts towards the raised
    // idler and sprocket, compared with the seed's vehicle.
    let seed = model_of(&Vehicle::bmp1_seed()).static_equilibrium().unwrap();
    assert!(eq.tire_force[0] < seed.tire_force[0] && eq.tire_force[5] < seed.tire_force[5]);
    assert_eq!(stations[2].tire_force, eq.tire_force[2]);
}

#[test]
fn static_equilibrium_balances_forces_and_moments() {
    let m = bmp1_model();
    let eq = m.static_equilibrium().unwrap();
    let y = m.rest_state(&eq);
    let mut dy = vec![0.0; m.dim()];
    m.rhs(0.0, &y, &mut dy);
    let p = m.layout.positions();
    // Relative to the accelerations gravity would cause: forces/g and moments/(g·J).
    for (j, a) in dy[p..].iter().enumerate() {
        assert!(
            a.abs() < 1e-9 * GRAVITY,
            "state {} acceleration {a}",
            m.layout.name(p + j)
        );
    }
    let total: f64 = eq.tire_force.iter().sum();
    let weight = (5500.0 + 6.0 * 120.0) * GRAVITY;
    assert!(((total - weight) / weight).abs() < 1e-9);
    let moment: f64 = eq
        .tire_force
        .iter()
        .zip(m.wheel_x())
        .map(|(f, x)| f * x)
        .sum::<f64>()
        - 120.0 * GRAVITY * m.wheel_x().iter().sum::<f64>();
    assert!(moment.abs() < 1e-9 * weight, "moment {moment}");
    assert!(eq.z_hull < 0.0 && eq.susp_defl.iter().all(|d| *d > 0.0));
}

#[test]
fn state_names_follow_output_columns() {
    let l = StateLayout {
        wheels: 6,
        internal: 2,
    };
    assert_eq!(l.name(0), "z_hull");
    assert_eq!(l.name(1), "pitch");
    assert_eq!(l.name(2), "z_wheel_1");
    assert_eq!(l.name(7), "z_wheel_6");
    assert_eq!(l.name(8), "vz_hull");
    assert_eq!(l.name(15), "vz_wheel_6");
    assert_eq!(l.name(17), "damper_state_2");
    assert_eq!(l.dim(), 18);
}
