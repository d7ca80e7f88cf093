//! The entry points that the fuzz targets (`fuzz/`) and the bounded property pass
//! (`fuzz_inputs.rs`) feed with arbitrary bytes: each is the code the binary runs on
//! one kind of input. None may panic, hang or allocate without bound; what they accept
//! must satisfy the checks below. Included with `#[path]` beside `input.rs`.

use trackride::identify::{analyse, GasForceOption, MeasuredRecord};
use trackride::{comfort_metrics, Weighting};
use trackride::{HalfVehicleModel, RoadProfile, RoadSpec, Vehicle};

use super::input::{self, Limits};

/// Small limits: the fuzzers look for wrong answers, not for big inputs.
const LIMITS: Limits = Limits {
    bytes: 1 << 20,
    line: 1 << 16,
    rows: 20_000,
};

/// A vehicle TOML, then after a NUL byte up to eight `--set` overrides, one a line.
pub fn vehicle_toml(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let (toml, sets) = text.split_once('\0').unwrap_or((&text, ""));
    let sets: Vec<String> = sets.lines().take(8).map(String::from).collect();
    let Ok(vehicle) = Vehicle::from_toml(toml, &sets) else {
        return;
    };
    // What the library accepted, it writes back in a form it accepts again.
    if let Err(e) = Vehicle::from_toml(&vehicle.to_toml(), &[]) {
        panic!("an accepted vehicle does not read back: {e}");
    }
    let flat = RoadProfile::from_spec(&RoadSpec::Flat, 10.0).expect("a flat road");
    if let Ok(model) = HalfVehicleModel::new(&vehicle, flat, 5.0) {
        let _ = model.static_equilibrium();
    }
}

/// Grid steps below this make the road spec pass slow, not more searching.
const MIN_FUZZ_DX: f64 = 1e-4;

/// A length byte (the profile covers 1 to 65 m), then a road spec.
pub fn road_spec(data: &[u8]) {
    let Some((&length, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    let Ok(spec) = text.parse::<RoadSpec>() else {
        return;
    };
    let shown = spec.to_string();
    let again: RoadSpec = match shown.parse() {
        Ok(s) => s,
        Err(e) => panic!("`{shown}`, the display of an accepted spec, does not parse: {e}"),
    };
    assert_eq!(again.to_string(), shown, "display is canonical");
    match spec {
        RoadSpec::File { .. } => return,
        RoadSpec::Random { dx, .. } | RoadSpec::Iso8608 { dx, .. } if dx < MIN_FUZZ_DX => return,
        _ => {}
    }
    let length = 1.0 + f64::from(length) / 4.0;
    if let Ok(profile) = RoadProfile::from_spec(&spec, length) {
        for k in 0..=64 {
            let x = -1.0 + (length + 2.0) * f64::from(k) / 64.0;
            let z = profile.height(x);
            assert!(z.is_finite(), "{shown}: height {z} at x = {x}");
        }
    }
}

/// A road file (`x,z`).
pub fn road_file(data: &[u8]) {
    let Ok((x, z)) = input::road_columns(data, "fuzz.csv", &LIMITS) else {
        return;
    };
    assert_eq!(x.len(), z.len());
    if let Ok(profile) = RoadProfile::from_points(&x, &z) {
        let (lo, hi) = z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
        let x0 = x.first().copied().unwrap_or(0.0);
        let x1 = x.last().copied().unwrap_or(0.0);
        for k in 0..=32 {
            let at = x0 - 1.0 + (x1 - x0 + 2.0) * f64::from(k) / 32.0;
            let h = profile.height(at);
            // Linear interpolation with end values held stays within the data.
            assert!(
                h.is_finite() && h >= lo - 1e-9 * lo.abs().max(1.0) && h <= hi + 1e-9 * hi.abs().max(1.0),
                "height {h} at {at} outside [{lo}, {hi}]"
            );
        }
    }
}

/// An acceleration record (`t,acc`), as `trackride comfort --column acc` reads it.
pub fn comfort_record(data: &[u8]) {
    let Ok((t, acc)) = input::comfort_columns(data, "fuzz.csv", "acc", &LIMITS) else {
        return;
    };
    let Ok(dt) = input::uniform_interval(&t, "fuzz.csv") else {
        return;
    };
    for w in [Weighting::Wk, Weighting::We] {
        if let Ok(m) = comfort_metrics(&acc, dt, w) {
            let _ = (m.a_w, m.vdv, m.absorbed_power);
        }
    }
}

/// A damper rig record (`t,displacement,force`, unit suffixes allowed).
pub fn rig_record(data: &[u8]) {
    let Ok(([t, displacement, force], _)) = input::rig_columns(data, "fuzz.csv", &LIMITS) else {
        return;
    };
    let record = MeasuredRecord {
        name: "fuzz".into(),
        t,
        displacement,
        force,
    };
    for gas in [GasForceOption::Auto, GasForceOption::Known(-250.0)] {
        if let Ok(an) = analyse(&record, gas) {
            let _ = trackride::identify::fit(std::slice::from_ref(&an), an.frequency);
        }
    }
}
