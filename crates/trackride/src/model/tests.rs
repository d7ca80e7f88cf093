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

/// Checks each of a side's kink coordinates against the station it follows, as
/// `side_forces` computed it: a damper's knots are where its force's slope jumps, so
/// the coordinate must be the velocity the damper is read at; a spring's stops are at
/// deflections 0 and full bump.
pub(super) fn check_kinks(side: &HalfVehicleModel, c: &[f64], stations: &[StationState]) {
    assert!(!side.kinks.is_empty());
    for (kink, &c) in side.kinks.iter().zip(c) {
        let s = &stations[kink.station];
        match (kink.coordinate, &side.station_damper[kink.station]) {
            (KinkCoordinate::PistonVelocity, StationDamper::Static(d)) => {
                assert_eq!(d.force(c), s.damper_force, "station {}", kink.station);
                if let Damper::Table { velocity, .. } = d {
                    assert_eq!(&kink.knots, velocity);
                }
            }
            (KinkCoordinate::Deflection, _) => {
                assert_eq!(c, s.deflection, "station {}", kink.station);
                assert_eq!(kink.knots[0], 0.0);
            }
            (coordinate, damper) => panic!("{coordinate:?} at a station with {damper:?}"),
        }
    }
}

#[test]
fn the_kinks_are_where_the_dampers_and_springs_have_them() {
    let m = bmp1_model();
    // The seed: a linear table on wheels 1 and 6 and a torsion bar on every wheel.
    assert_eq!(m.kink_coordinates(), 2 + 6);
    let eq = m.static_equilibrium().unwrap();
    let mut y = m.rest_state(&eq);
    let p = m.layout.positions();
    // Moving, off its rest: piston velocities between the knots and on either side.
    for (k, v) in y[p..2 * p].iter_mut().enumerate() {
        *v = 0.13 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
    }
    y[0] += 0.02;
    y[1] -= 0.01;
    let mut c = vec![0.0; m.kink_coordinates()];
    m.kink_values(0.0, &y, &mut c);
    let mut dy = vec![0.0; m.dim()];
    let mut stations = vec![StationState::default(); 6];
    m.rhs_with_stations(0.0, &y, &mut dy, &mut stations);
    check_kinks(&m, &c, &stations);
    // The coordinates are linear in the state: their rates are those of dy/dt.
    let mut rates = vec![0.0; c.len()];
    m.kink_rates(0.0, &y, &dy, &mut rates);
    let h = 1e-7;
    let y_ahead: Vec<f64> = y.iter().zip(&dy).map(|(a, b)| a + h * b).collect();
    let mut ahead = vec![0.0; c.len()];
    m.kink_values(h, &y_ahead, &mut ahead);
    for j in 0..c.len() {
        assert!(
            ((ahead[j] - c[j]) / h - rates[j]).abs() <= 1e-6 * rates[j].abs().max(1.0),
            "kink {j}"
        );
    }
    // A monotone cubic table has no kinks; the linear spring no stops.
    let smooth = Vehicle::bmp1_seed()
        .with_overrides(&["shock_absorber.interpolation=pchip".to_string()])
        .unwrap();
    assert_eq!(model_of(&smooth).kink_coordinates(), 6);
}
