//! `--solver` on every command that integrates: a name the library does not know is
//! refused in one line naming the flag, a method by name runs and is recorded beside the
//! method asked for, and the figures of two methods agree within what their tolerance
//! allows.

use std::path::Path;

use serde_json::Value;
use trackride::solver::SolverSettings;
use trackride::study::ShockLimit;
use trackride::{RoadProfile, RoadSpec, RunConfig, Simulation, Vehicle};

use crate::{scratch, stderr, stdout, trackride};

/// Each command that integrates, with arguments that keep its work small.
const COMMANDS: [(&str, &[&str]); 4] = [
    (
        "simulate",
        &["--road", "flat", "--duration", "0.5s", "--no-plots"],
    ),
    (
        "sweep",
        &["--road", "flat", "--speeds", "10km/h", "--duration", "0.5s"],
    ),
    (
        "ride-limit",
        &["--road", "iso8608:class=D", "--seeds", "1", "--distance", "100m"],
    ),
    ("shock-limit", &["--heights", "0.2m"]),
];

/// Runs `command` with its small arguments and `extra` in `dir`, output into `out`.
fn run(dir: &Path, command: &str, extra: &[&str]) -> std::process::Output {
    let small = COMMANDS.iter().find(|(c, _)| *c == command).unwrap().1;
    let mut args = vec![command];
    args.extend_from_slice(small);
    args.extend_from_slice(extra);
    args.extend(["--out", "out", "--json"]);
    trackride(dir, &args)
}

/// The `solver` record of a command's JSON summary.
fn record(dir: &Path, command: &str, extra: &[&str]) -> Value {
    let o = run(dir, command, extra);
    assert_eq!(o.status.code(), Some(0), "{command} {extra:?}: {}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    v["solver"].clone()
}

#[test]
fn an_unknown_solver_is_refused_by_every_command_in_one_line() {
    // The library's own words, so that the test follows its list of methods.
    let library = SolverSettings::named("foo", 1e-6, 1e-8, 5e-4)
        .unwrap_err()
        .to_string();
    for (command, _) in COMMANDS {
        let dir = scratch(&format!("solver-unknown-{command}"));
        let o = run(&dir, command, &["--solver", "foo"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{command}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{command}: {err}");
        assert!(err.starts_with("error: "), "{command}: {err}");
        assert!(
            err.contains(&format!("--{library}")),
            "{command}: {err} (library: {library})"
        );
        assert!(!dir.join("out").exists(), "{command}: output left behind");
    }
}

#[test]
fn a_method_by_name_runs_and_is_recorded_beside_the_one_asked_for() {
    let default = SolverSettings::auto(1e-6, 1e-8).method;
    for (command, _) in COMMANDS {
        let dir = scratch(&format!("solver-record-{command}"));
        let asked = record(&dir, command, &["--solver", "dop853"]);
        assert_eq!(asked["method"], "dop853", "{command}: {asked}");
        assert_eq!(asked["requested"], "dop853", "{command}: {asked}");
        assert_eq!(asked["rtol"], 1e-6, "{command}: {asked}");
        // Without --solver: auto, resolved by the library's rule at the default rtol for
        // the runs' road (the built-in BMP-1's radial tyres on flat ground and on the
        // half-round); over roads that may differ, as auto.
        let auto = record(&dir, command, &[]);
        let config = RunConfig {
            duration: 0.5,
            ..RunConfig::default()
        };
        let expected = match command {
            "simulate" => Simulation::new(
                &Vehicle::bmp1(),
                &"flat"
                    .parse::<RoadSpec>()
                    .map(|s| RoadProfile::from_spec(&s, 10.0).unwrap())
                    .unwrap(),
                config,
            )
            .unwrap()
            .method()
            .name(),
            "shock-limit" => ShockLimit::nrmm(80.0 / 3.6, SolverSettings::auto(1e-6, 1e-8))
                .unwrap()
                .prepare(&Vehicle::bmp1(), 0.2, 10.0)
                .unwrap()
                .method()
                .name(),
            _ => "auto",
        };
        assert_eq!(auto["method"], expected, "{command}: {auto}");
        assert_eq!(auto["requested"], default.name(), "{command}: {auto}");
        // A fixed step records its step and no tolerances.
        let rk4 = record(&dir, command, &["--solver", "rk4", "--dt", "0.0004"]);
        assert_eq!(rk4["method"], "rk4", "{command}: {rk4}");
        assert_eq!(rk4["dt"], 0.0004, "{command}: {rk4}");
        assert!(rk4.get("rtol").is_none(), "{command}: {rk4}");
    }
}

#[test]
fn a_sweep_by_two_methods_agrees_within_their_tolerance() {
    // Both pairs keep the local error below rtol·|y| + atol; over a 3 s run on a smooth
    // road the figures' global error stays within a hundred times that (measured: at
    // most 1.2·rtol, on the absorbed power at 20 km/h).
    let rtol = 1e-9;
    let dir = scratch("solver-sweep-agree");
    let figures = |solver: &str| -> Vec<(String, Vec<f64>)> {
        let o = trackride(
            &dir,
            &[
                "sweep",
                "--road",
                "sine:amplitude=0.02,wavelength=6",
                "--speeds",
                "10,20km/h",
                "--duration",
                "3s",
                "--solver",
                solver,
                "--rtol",
                "1e-9",
                "--atol",
                "1e-11",
                "--out",
                solver,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{solver}: {}", stderr(&o));
        let mut r = csv::Reader::from_path(dir.join(solver).join("results.csv")).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let cols: Vec<usize> = ["z_hull_rms", "pitch_rms", "acc_seat_rms", "a_w", "absorbed_power"]
            .iter()
            .map(|c| header.iter().position(|h| h == c).unwrap())
            .collect();
        let mut rows: Vec<(String, Vec<f64>)> = r
            .records()
            .map(|rec| {
                let rec = rec.unwrap();
                (
                    rec[0].to_owned(),
                    cols.iter().map(|&c| rec[c].parse().unwrap()).collect(),
                )
            })
            .collect();
        rows.sort_by(|a, b| a.0.cmp(&b.0));
        rows
    };
    let a = figures("dopri5");
    let b = figures("dop853");
    assert_eq!(a.len(), 2);
    for ((id, x), (id_b, y)) in a.iter().zip(&b) {
        assert_eq!(id, id_b);
        for (p, q) in x.iter().zip(y) {
            assert!(p.is_finite() && *p > 0.0, "{id}: {x:?}");
            assert!(
                (p - q).abs() <= 1e2 * rtol * p.abs(),
                "{id}: dopri5 {x:?}, dop853 {y:?}"
            );
        }
    }
    // The records differ by the method that ran, not by the figures' columns.
    let summary = |solver: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(solver).join("summary.json")).unwrap())
            .unwrap()
    };
    assert_eq!(summary("dop853")["solver"]["method"], "dop853");
    assert_eq!(summary("dopri5")["solver"]["method"], "dopri5");
}

#[test]
fn a_sweep_resumes_only_with_the_method_that_wrote_it() {
    let dir = scratch("solver-sweep-resume");
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--road",
            "flat",
            "--speeds",
            "10,20km/h",
            "--duration",
            "0.5s",
            "--out",
            "out",
        ];
        args.extend_from_slice(extra);
        trackride(&dir, &args)
    };
    let o = sweep(&["--solver", "tsit5", "--rtol", "1e-4"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let inputs_path = dir.join("out").join("sweep_inputs.json");
    let inputs: Value = serde_json::from_str(&std::fs::read_to_string(&inputs_path).unwrap()).unwrap();
    assert_eq!(inputs["solver"], "tsit5");
    // Another method would mix rows of two integrators: refused, naming the flag.
    let o = sweep(&["--solver", "dopri5", "--rtol", "1e-4", "--resume"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--solver") && err.contains("tsit5") && err.contains("dopri5"),
        "{err}"
    );
    // auto at rtol 1e-4 runs Tsitouras 5(4): the same method, so it resumes.
    assert_eq!(SolverSettings::auto(1e-4, 1e-8).method.resolved().name(), "tsit5");
    let o = sweep(&["--rtol", "1e-4", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // A record from before the method was recorded ran Dormand–Prince 5(4), and
    // resumes under the default (auto at rtol 1e-6), which runs it too.
    let o = sweep(&["--solver", "dopri5"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut old: Value = serde_json::from_str(&std::fs::read_to_string(&inputs_path).unwrap()).unwrap();
    old.as_object_mut().unwrap().remove("solver");
    std::fs::write(&inputs_path, old.to_string()).unwrap();
    let o = sweep(&["--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // A fixed step is recorded, and another step refused.
    let o = sweep(&["--solver", "rk4", "--dt", "0.0004"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sweep(&["--solver", "rk4", "--dt", "0.0002", "--resume"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("dt_s"), "{err}");
}
