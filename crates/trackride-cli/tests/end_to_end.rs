//! The main job as a user runs it: files, columns, summary, plots, report.

use crate::{scratch, stdout, trackride};

#[test]
fn bare_simulate_writes_the_contract_outputs() {
    let dir = scratch("e2e-default");
    let o = trackride(&dir, &["simulate"]);
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let out = dir.join("trackride-out");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec![
        "t",
        "x",
        "z_hull",
        "pitch",
        "vz_hull",
        "vpitch",
        "acc_hull",
        "acc_pitch",
        "acc_seat",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for i in 1..=6 {
        for c in [
            "road",
            "z_wheel",
            "susp_defl",
            "spring_force",
            "damper_force",
            "tire_force",
        ] {
            expected.push(format!("{c}_{i}"));
        }
    }
    // The complete BMP-1 has a track: its tension follows the contract's columns.
    expected.push("track_tension".into());
    assert_eq!(header, expected);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3001, "30 s at 0.01 s");
    assert_eq!(rows[3000][0], 30.0);
    // Starts at rest in equilibrium: displacements zero, x = v·t.
    assert_eq!(rows[0][2], 0.0);
    assert!((rows[3000][1] - 30.0 * 20.0 / 3.6).abs() < 1e-6);
    // Damper force only on wheels 1 and 6 (column damper_force_i = 9 + 6(i-1) + 4).
    let damper = |i: usize| 9 + 6 * (i - 1) + 4;
    assert!(rows.iter().any(|r| r[damper(1)] != 0.0));
    assert!(rows.iter().all(|r| r[damper(2)] == 0.0));

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["vehicle"], "BMP-1");
    assert_eq!(summary["road"], "random:rho=0.45,sigma=0.01732,seed=1,dx=0.02");
    assert_eq!(summary["seed"], 1);
    assert!((summary["speed_kmh"].as_f64().unwrap() - 20.0).abs() < 1e-9);
    for k in ["z_hull", "pitch", "susp_defl", "tire_force"] {
        assert!(!summary["static"][k].is_null(), "static.{k}");
    }
    let loads: f64 = summary["static"]["tire_force"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!((loads - (5500.0 + 720.0) * 9.81).abs() < 1e-6);
    assert!(summary["z_hull"]["rms"].as_f64().unwrap() > 0.0);
    // The run reports its own speed: simulated seconds over integration wall time.
    let integration = summary["wall_time_s"]["integration"].as_f64().unwrap();
    assert!(integration > 0.0 && summary["wall_time_s"]["output"].as_f64().unwrap() > 0.0);
    let speed = summary["simulated_s_per_wall_s"].as_f64().unwrap();
    assert!(
        (speed * integration / 30.0 - 1.0).abs() < 1e-9,
        "{speed} × {integration}"
    );
    let w = &summary["wheels"][0];
    for k in [
        "peak_travel",
        "bump_stop_fraction",
        "rebound_stop_fraction",
        "lift_off_fraction",
    ] {
        assert!(w[k].is_number(), "wheels[0].{k}");
    }
    // The complete model's damped, enveloping tyres stay on the seed's random road.
    let lift = summary["mean_lift_off_fraction"].as_f64().unwrap();
    assert!(lift < 0.05, "lift-off fraction {lift}");
    assert!(summary["warnings"].is_array());
    for f in [
        "hull_response.svg",
        "seat_acceleration.svg",
        "road.svg",
        "suspension_deflection.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{f}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.matches("<svg").count() >= 4);
    assert!(stdout(&o).contains("lift-off"));
}

#[test]
fn json_flag_prints_the_summary() {
    let dir = scratch("e2e-json");
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--road",
            "sine",
            "--duration",
            "3s",
            "--json",
            "--no-plots",
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["road"], "sine:amplitude=0.1,wavelength=6");
    assert!(v["seed"].is_null());
}

#[test]
fn rk4_and_dopri5_agree() {
    let dir = scratch("e2e-solvers");
    let run = |args: &[&str]| {
        let mut all = vec![
            "simulate",
            "--road",
            "sine:amplitude=0.02,wavelength=6",
            "--duration",
            "5s",
            "--json",
            "--no-plots",
        ];
        all.extend_from_slice(args);
        let o = trackride(&dir, &all);
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["z_hull"]["rms"].as_f64().unwrap()
    };
    let a = run(&["--rtol", "1e-9", "--atol", "1e-11"]);
    let b = run(&["--solver", "rk4", "--dt", "0.0002"]);
    assert!((a - b).abs() < 1e-4 * a, "{a} vs {b}");
    // Every adaptive method agrees with the others at the same tight tolerance.
    for solver in ["dopri5", "tsit5", "dop853", "vern6", "auto"] {
        let c = run(&["--solver", solver, "--rtol", "1e-9", "--atol", "1e-11"]);
        assert!((a - c).abs() < 1e-6 * a, "{solver}: {a} vs {c}");
    }
}

#[test]
fn summary_records_the_method_that_ran_and_the_one_asked_for() {
    let dir = scratch("e2e-solver-record");
    let record = |args: &[&str]| {
        let mut all = vec![
            "simulate",
            "--road",
            "flat",
            "--duration",
            "0.5s",
            "--json",
            "--no-plots",
        ];
        all.extend_from_slice(args);
        let o = trackride(&dir, &all);
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let s = &v["solver"];
        (
            s["method"].as_str().unwrap().to_string(),
            s["requested"].as_str().unwrap().to_string(),
        )
    };
    // The default is auto, which on the flat road (the radial tyre's spline ground) runs
    // Tsit5 at rtol ≥ 1e-8, so at the default 1e-6 and at 1e-4.
    assert_eq!(record(&[]), ("tsit5".into(), "auto".into()));
    assert_eq!(record(&["--rtol", "1e-4"]), ("tsit5".into(), "auto".into()));
    assert_eq!(
        record(&["--solver", "dop853"]),
        ("dop853".into(), "dop853".into())
    );
    assert_eq!(record(&["--solver", "vern6"]), ("vern6".into(), "vern6".into()));
    let o = trackride(&dir, &["simulate", "--solver", "dop54"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn blow_up_exits_1_naming_time_and_state() {
    let dir = scratch("e2e-blowup");
    // Stable at rest, but a 1e9 N/m bump stop is a mode far beyond RK4's step once a wheel
    // reaches it: the run diverges, and says when and which state.
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--vehicle",
            "bmp1-seed",
            "--road",
            "sine",
            "--solver",
            "rk4",
            "--dt",
            "0.004",
            "--set",
            "torsion_bar.bump_stop_stiffness=1e9",
            "--duration",
            "30s",
        ],
    );
    let err = crate::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("diverged") && err.contains("t = "), "{err}");
    assert!(
        err.contains("wheel") || err.contains("hull") || err.contains("pitch"),
        "{err}"
    );
    assert!(!dir.join("trackride-out").exists());
}

#[test]
fn an_rk4_step_beyond_stability_is_refused_before_the_run() {
    let dir = scratch("e2e-rk4-limit");
    // ω·dt ≈ 7 for the wheel-hop mode: it would diverge; the limit is in the message.
    let o = trackride(
        &dir,
        &["simulate", "--solver", "rk4", "--dt", "0.05", "--duration", "30s"],
    );
    let err = crate::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("dt") && err.contains("at most") && err.contains("unstable"),
        "{err}"
    );
    assert!(!dir.join("trackride-out").exists());
}

#[test]
fn road_command_round_trips_through_file_road() {
    let dir = scratch("e2e-road");
    let o = trackride(
        &dir,
        &[
            "road",
            "--road",
            "bump:height=0.08,length=1.5,at=2",
            "--length",
            "60",
            "--out",
            "bump.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let text = std::fs::read_to_string(dir.join("bump.csv")).unwrap();
    assert!(text.starts_with("x,z\n"));
    assert!(dir.join("bump.svg").exists());
    let json_of = |road: &str| {
        let o = trackride(
            &dir,
            &[
                "simulate",
                "--road",
                road,
                "--duration",
                "8s",
                "--json",
                "--no-plots",
                "--out",
                "o",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["z_hull"]["peak"].as_f64().unwrap()
    };
    let analytic = json_of("bump:height=0.08,length=1.5,at=2");
    let from_file = json_of("file:bump.csv");
    assert!(
        (analytic - from_file).abs() < 0.02 * analytic,
        "{analytic} vs {from_file}"
    );
}

#[test]
fn road_command_writes_both_tracks_of_a_two_track_road() {
    let dir = scratch("e2e-road-two-track");
    let run = |road: &str, out: &str| {
        let o = trackride(
            &dir,
            &[
                "road", "--road", road, "--length", "20", "--dx", "0.5", "--out", out, "--json",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        (std::fs::read_to_string(dir.join(out)).unwrap(), v)
    };
    let (text, v) = run("twist:height=0.1,length=2,spacing=3,count=2,at=1", "twist.csv");
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "x,z_left,z_right");
    // x = 2 m: the middle of the left bump; x = 5 m: the middle of the right one.
    assert_eq!(rows[5], "2,1.000000000e-1,0.000000000e0");
    assert_eq!(rows[11], "5,0.000000000e0,1.000000000e-1");
    assert!((v["left"]["max_m"].as_f64().unwrap() - 0.1).abs() < 1e-12);
    // The file reads back as the same two tracks.
    let (again, _) = run("file:twist.csv", "again.csv");
    assert_eq!(again, text);
    // A single-profile road keeps its one column.
    let (one, _) = run("step", "step.csv");
    assert!(one.starts_with("x,z\n"));
}

#[test]
fn suspension_prints_seed_figures() {
    let dir = scratch("e2e-suspension");
    let o = trackride(&dir, &["suspension", "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!((v["torsional_rate_n_m_per_rad"].as_f64().unwrap() - 8027.7).abs() < 0.1);
    assert!((v["mean_stiffness_n_per_m"].as_f64().unwrap() / 100.0 - 711.0).abs() < 1.0);
    let csv = std::fs::read_to_string(dir.join("trackride-out/suspension/suspension.csv")).unwrap();
    assert!(csv.starts_with("deflection,force,stiffness\n"));
    assert!(dir.join("trackride-out/suspension/suspension.svg").exists());
}

#[test]
fn damper_bench_writes_records_peaks_and_plots() {
    let dir = scratch("e2e-bench");
    let o = trackride(
        &dir,
        &[
            "damper",
            "bench",
            "--vehicle",
            "bmp1-seed",
            "--freqs",
            "1,3",
            "--amplitudes",
            "20,50mm",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let tests = v["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 4);
    // The seed's BMP-1 table (linear between knots) at the peak velocity 2π·3·0.05 =
    // 0.942 m/s: 4200 + (0.942−0.5)/0.5·1600 N.
    let t = &tests[3];
    let v_peak = 2.0 * std::f64::consts::PI * 3.0 * 0.05;
    assert!((t["peak_velocity_rebound"].as_f64().unwrap() - v_peak).abs() < 1e-9);
    let expected = 4200.0 + (v_peak - 0.5) / 0.5 * 1600.0;
    assert!((t["peak_force_rebound"].as_f64().unwrap() - expected).abs() < 1e-6 * expected);
    let out = dir.join("trackride-out/damper-bench");
    let peaks = std::fs::read_to_string(out.join("peaks.csv")).unwrap();
    assert!(peaks.starts_with(
        "frequency,amplitude,peak_velocity_rebound,peak_force_rebound,peak_velocity_compression,peak_force_compression"
    ));
    assert_eq!(peaks.lines().count(), 5);
    let rec = std::fs::read_to_string(out.join("records/bench_3hz_50mm.csv")).unwrap();
    assert!(rec.starts_with("t,displacement,velocity,force\n"));
    for f in [
        "peak_force_velocity.svg",
        "loops_force_velocity_1hz.svg",
        "loops_force_displacement_3hz.svg",
        "time_1hz_20mm.svg",
        "time_1hz_50mm.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn simulation_with_a_series_damper_runs() {
    let dir = scratch("e2e-series");
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--road",
            "sine:amplitude=0.03,wavelength=6",
            "--duration",
            "5s",
            "--json",
            "--no-plots",
            "--vehicle",
            "bmp1-seed",
            "--set",
            "shock_absorber.model=series",
            "--set",
            "shock_absorber.stiffness_rebound=2e6",
            "--set",
            "shock_absorber.stiffness_compression=5e5",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let csv = std::fs::read_to_string(dir.join("trackride-out/timeseries.csv")).unwrap();
    // Damper force of wheel 1 is non-zero and the column layout is unchanged by internal states.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 9 + 6 * 6);
    let col = header.iter().position(|h| *h == "damper_force_1").unwrap();
    assert!(csv
        .lines()
        .skip(1)
        .any(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap().abs() > 10.0));
}

#[test]
fn comfort_of_a_run_file_matches_the_run_summary() {
    let dir = scratch("e2e-comfort");
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--road",
            "sine:amplitude=0.03,wavelength=6",
            "--speed",
            "30km/h",
            "--duration",
            "10s",
            // At the summary's own statistics rate, the file holds the very samples the
            // summary's comfort figures come from.
            "--dt-out",
            "0.002",
            "--json",
            "--no-plots",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let run: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let o = trackride(
        &dir,
        &["comfort", "--input", "trackride-out/timeseries.csv", "--json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let c: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for k in ["a_w", "crest_factor", "mtvv", "vdv", "absorbed_power"] {
        let (a, b) = (run["comfort"][k].as_f64().unwrap(), c[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-12), "{k}: {a} vs {b}");
    }
    assert_eq!(run["comfort"]["comfort"], c["comfort"]);
    assert!(c["a_w"].as_f64().unwrap() > 0.1);
}

/// The repository's synthetic rig records (see data/damper-rig/README.md).
fn rig_records() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/damper-rig");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .map(|p| p.display().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn damper_fit_recovers_the_sample_damper_and_the_vehicle_runs_with_it() {
    let dir = scratch("e2e-fit");
    let records = rig_records();
    assert_eq!(records.len(), 25);
    let mut args = vec![
        "damper",
        "fit",
        "--gas-force",
        "-250",
        "--model",
        "series",
        "--json",
    ];
    args.extend(records.iter().map(String::as_str));
    let o = trackride(&dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // The documented reference damper: 4e6 / 1.5e6 N/m in series with the BMP-1 table.
    let kr = v["series"]["stiffness_rebound"].as_f64().unwrap();
    let kc = v["series"]["stiffness_compression"].as_f64().unwrap();
    assert!((kr / 4.0e6 - 1.0).abs() < 0.05, "k_rebound {kr}");
    assert!((kc / 1.5e6 - 1.0).abs() < 0.05, "k_compression {kc}");
    assert!((v["gas_force"].as_f64().unwrap() + 250.0).abs() < 1e-9);
    assert!(v["records"][0]["columns"]
        .as_str()
        .unwrap()
        .contains("displacement_mm"));
    let out = dir.join("trackride-out/damper-fit");
    let section = std::fs::read_to_string(out.join("damper.toml")).unwrap();
    assert!(section.starts_with("[shock_absorber]") && section.contains("model = \"series\""));
    for f in [
        "fit_peak_force_velocity.svg",
        "fit_force_velocity_5hz.svg",
        "fit_force_displacement_1hz.svg",
        "summary.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--vehicle",
            "trackride-out/damper-fit/vehicle_fitted.toml",
            "--road",
            "sine:amplitude=0.03",
            "--duration",
            "5s",
            "--no-plots",
            "--out",
            "run",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
}

#[test]
fn damper_fit_refuses_bad_records() {
    let dir = scratch("e2e-fit-bad");
    let cases: &[(&str, String, &str)] = &[
        (
            "short.csv",
            "t,displacement,force\n0,0,0\n0.01,0.001,10\n".into(),
            "at least 64 samples",
        ),
        (
            "nan.csv",
            "t,displacement,force\n0,0,0\n0.01,nan,10\n".into(),
            "line 3: displacement",
        ),
        (
            "nocol.csv",
            "t,stroke,force\n0,0,0\n".into(),
            "missing column `displacement`",
        ),
        (
            "flat.csv",
            (0..200).fold("t,displacement,force\n".to_string(), |s, k| {
                s + &format!("{},0.01,{}\n", k as f64 * 0.01, k)
            }),
            "displacement range",
        ),
        (
            "backwards.csv",
            (0..200).fold("t,displacement,force\n".to_string(), |s, k| {
                s + &format!(
                    "{},{},0\n",
                    if k == 100 { 0.5 } else { k as f64 * 0.01 },
                    (k as f64 * 0.3).sin() * 0.01
                )
            }),
            "strictly increasing times",
        ),
        (
            "partcycle.csv",
            (0..200).fold("t,displacement,force\n".to_string(), |s, k| {
                s + &format!(
                    "{},{},0\n",
                    k as f64 * 0.001,
                    (k as f64 * 0.001 * 3.0).sin() * 0.01
                )
            }),
            "whole stroke cycle",
        ),
    ];
    for (file, text, needle) in cases {
        std::fs::write(dir.join(file), text).unwrap();
        let o = trackride(&dir, &["damper", "fit", file, "--out", "o"]);
        let err = crate::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(needle) && err.lines().count() == 1, "{file}: {err}");
        assert!(!dir.join("o").exists());
    }
}

#[test]
fn the_seeds_vehicle_lifts_off_and_says_so() {
    let dir = scratch("e2e-seed");
    let o = trackride(
        &dir,
        &["simulate", "--vehicle", "bmp1-seed", "--no-plots", "--json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
    let summary: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(summary["vehicle"], "BMP-1 (seed)");
    // Point contact on the seed's random road: tyres are off the ground a large share of
    // the time, and the summary warns of it.
    let lift = summary["mean_lift_off_fraction"].as_f64().unwrap();
    assert!(lift > 0.2, "lift-off fraction {lift}");
    let warnings: Vec<&str> = summary["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings.iter().any(|w| w.contains("off the ground")),
        "{warnings:?}"
    );
    assert!(warnings.iter().any(|w| w.contains("bump stop")), "{warnings:?}");
    let csv = std::fs::read_to_string(dir.join("trackride-out/timeseries.csv")).unwrap();
    assert_eq!(csv.lines().next().unwrap().split(',').count(), 9 + 6 * 6);
}

#[test]
fn modes_of_an_overdamped_vehicle_fail_with_a_reason_instead_of_an_empty_table() {
    let dir = scratch("e2e-overdamped");
    let o = trackride(
        &dir,
        &[
            "modes",
            "--vehicle",
            "bmp1-seed",
            "--set",
            "road_wheels.tire_damping=1e7",
            "--set",
            "shock_absorber.model=linear",
            "--set",
            "shock_absorber.coefficient=1e7",
            "--set",
            "shock_absorber.wheels=[1,2,3,4,5,6]",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", crate::stderr(&o));
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    assert!(
        crate::stderr(&o).contains("no oscillatory mode"),
        "{}",
        crate::stderr(&o)
    );
}

/// The whole vehicle: roll and per-side columns, the roll figures in the summary and on
/// the console; the same terrain under both tracks moves it as bmp1.
#[test]
fn simulate_the_whole_vehicle_writes_roll_and_both_sides() {
    let dir = scratch("e2e-full");
    let run = |vehicle: &str, out: &str| {
        let o = trackride(
            &dir,
            &[
                "simulate",
                "--vehicle",
                vehicle,
                "--duration",
                "3s",
                "--no-plots",
                "--out",
                out,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let csv = std::fs::read_to_string(dir.join(out).join("timeseries.csv")).unwrap();
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(out).join("summary.json")).unwrap())
                .unwrap();
        (stdout(&o), csv, summary)
    };
    let (console, csv, summary) = run("bmp1-full", "full");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[9..13], ["roll", "vroll", "acc_roll", "acc_seat_y"]);
    assert_eq!(header[13], "road_l1");
    assert!(header.contains(&"z_wheel_l3") && header.contains(&"tire_force_r6"));
    assert_eq!(
        &header[header.len() - 2..],
        ["track_tension_l", "track_tension_r"]
    );
    assert_eq!(header.len(), 13 + 2 * 6 * 6 + 2);
    let roll = &summary["roll"];
    assert_eq!(roll["roll"]["rms"], 0.0, "identical terrain under both tracks");
    assert!(roll["comfort"]["vibration_total_value"].as_f64().unwrap() > 0.0);
    assert_eq!(roll["sides"][1]["side"], "right");
    assert_eq!(summary["static"]["roll"], 0.0);
    assert_eq!(summary["static"]["tire_force"].as_array().unwrap().len(), 12);
    for needle in ["roll    rms", "seat y  rms", "VTV", "   r6"] {
        assert!(console.contains(needle), "{needle}: {console}");
    }
    // bmp1's columns are the whole vehicle's hull and left side's, to within the
    // integrators' tolerance.
    let (_, half, _) = run("bmp1", "half");
    let last = |csv: &str| -> Vec<f64> {
        csv.lines()
            .last()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let (h, f) = (last(&half), last(&csv));
    for (c, v) in [(2, f[2]), (3, f[3]), (9 + 1, f[13 + 1])] {
        assert!(
            (h[c] - v).abs() < 1e-4 * h[c].abs().max(1e-3),
            "column {c}: {} vs {v}",
            h[c]
        );
    }
}

/// The whole vehicle's modes add the roll mode and roll shares; its frf in phase is
/// bmp1's (each side is bmp1), in antiphase it rolls without bounce or pitch.
#[test]
fn modes_and_frf_of_the_whole_vehicle_show_roll() {
    let dir = scratch("e2e-full-linear");
    let modes = |vehicle: &str| -> serde_json::Value {
        let o = trackride(&dir, &["modes", "--vehicle", vehicle, "--json"]);
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        serde_json::from_str(&stdout(&o)).unwrap()
    };
    let (full, half) = (modes("bmp1-full"), modes("bmp1"));
    let full = full["modes"].as_array().unwrap();
    let rolls: Vec<_> = full.iter().filter(|m| m["label"] == "hull roll").collect();
    assert_eq!(rolls.len(), 1, "{full:?}");
    assert!(rolls[0]["roll_energy_share"].as_f64().unwrap() > 0.9);
    assert_eq!(rolls[0]["shape"].as_array().unwrap().len(), 3 + 2 * 6);
    for m in half["modes"].as_array().unwrap() {
        assert!(m.get("roll_energy_share").is_none(), "{m}");
        let f = m["natural_frequency_hz"].as_f64().unwrap();
        assert!(
            full.iter()
                .any(|o| (o["natural_frequency_hz"].as_f64().unwrap() - f).abs() < 1e-6 * f),
            "{f} Hz"
        );
    }

    let frf = |vehicle: &str, input: &str, out: &str| {
        let o = trackride(
            &dir,
            &[
                "frf",
                "--vehicle",
                vehicle,
                "--input",
                input,
                "--points",
                "30",
                "--out",
                out,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", crate::stderr(&o));
        let text = std::fs::read_to_string(dir.join(out).join("frf.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let column = move |name: &str| -> Vec<f64> {
            let c = header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("{name}"));
            rows.iter().map(|r| r[c]).collect()
        };
        (column, stdout(&o))
    };
    let (same, _) = frf("bmp1-full", "in-phase", "same");
    let (bmp1, _) = frf("bmp1", "in-phase", "bmp1");
    for name in ["bounce_m_per_m", "pitch_rad_per_m", "seat_acc_per_m"] {
        for (a, b) in same(name).iter().zip(bmp1(name)) {
            assert!((a - b).abs() < 1e-9 * b, "{name}: {a} vs {b}");
        }
    }
    assert!(same("roll_rad_per_m").iter().all(|r| *r < 1e-12));
    let (anti, console) = frf("bmp1-full", "antiphase", "anti");
    for (b, r) in anti("bounce_m_per_m").iter().zip(anti("roll_rad_per_m")) {
        assert!(*b < 1e-12 * r, "{b} vs {r}");
    }
    assert!(anti("seat_lat_acc_per_m").iter().all(|a| *a > 0.0));
    assert!(console.contains("hull roll peak"), "{console}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("anti/frf.json")).unwrap()).unwrap();
    assert_eq!(summary["input"], "antiphase");
    assert!(summary["roll_peak"]["rad_per_m"].as_f64().unwrap() > 0.0);
}
