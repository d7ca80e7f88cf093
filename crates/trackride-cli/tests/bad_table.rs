//! Every subcommand against a table of bad inputs: exit status 2, one line starting
//! `error: ` that names what was wrong, no panic, and nothing new left in the folder
//! (no output, no staging folder). The fixtures are files a careless or hostile user
//! might point the tool at.

use std::path::{Path, PathBuf};

use crate::{scratch, stderr, trackride};

/// A rig record of the repository (3 Hz, 30 mm).
fn rig() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/damper-rig/rig_3hz_30mm.csv")
        .display()
        .to_string()
}

/// Writes the fixtures the table refers to into `dir`.
fn fixtures(dir: &Path) {
    let w = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
    std::fs::create_dir(dir.join("notes")).unwrap();
    w("notes/mine.txt", b"not trackride's");
    std::fs::create_dir(dir.join("real")).unwrap();
    std::os::unix::fs::symlink("real", dir.join("link")).unwrap();
    w("real.csv", b"x,z\n0,0\n");
    std::os::unix::fs::symlink("real.csv", dir.join("link.csv")).unwrap();
    w("file.txt", b"a file");
    w("nocol.csv", b"t,x\n0,1\n0.01,2\n");
    w("uneven.csv", b"t,acc\n0,1\n0.01,2\n0.05,3\n");
    w("one.csv", b"t,acc\n0,1\n");
    w("text.csv", b"t,acc\n0,1\n0.01,abc\n");
    w("nan.csv", b"t,acc\n0,1\n0.01,NaN\n");
    w("empty.csv", b"");
    w("decreasing.csv", b"t,acc\n0,1\n-0.01,2\n-0.02,3\n");
    w("road_nan.csv", b"x,z\n0,0\n1,nan\n");
    w("road_noz.csv", b"x,y\n0,0\n1,0\n");
    w("road_back.csv", b"x,z\n0,0\n1,0\n0.5,0\n");
    w("road_ragged.csv", b"x,z\n0,0\n1,0,7\n");
    w("bad_syntax.toml", b"[hull\nmass = 5000\n");
    w("latin1.toml", b"name = \"BMP-1 \xe9\"\n");
    w("rig_noforce.csv", b"t,displacement\n0,0\n0.01,0.001\n");
    w("rig_nan.csv", b"t,displacement,force\n0,0,0\n0.01,inf,1\n");
    w("rig_short.csv", b"t,displacement,force\n0,0,0\n0.01,0.001,1\n");
}

/// One bad invocation: a name, the arguments, what the message must name.
struct Case {
    name: &'static str,
    args: Vec<String>,
    needles: Vec<&'static str>,
}

fn case(name: &'static str, args: &[&str], needles: &[&'static str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        needles: needles.to_vec(),
    }
}

fn cases() -> Vec<Case> {
    let rig = rig();
    let r = rig.as_str();
    vec![
        // simulate: quantities
        case(
            "sim-bare-speed",
            &["simulate", "--speed", "20"],
            &["--speed", "20km/h"],
        ),
        case("sim-neg-speed", &["simulate", "--speed", "-5km/h"], &["> 0"]),
        case("sim-zero-speed", &["simulate", "--speed", "0km/h"], &["> 0"]),
        case(
            "sim-word-speed",
            &["simulate", "--speed", "fastkm/h"],
            &["number"],
        ),
        case(
            "sim-unit-speed",
            &["simulate", "--speed", "20furlongs"],
            &["furlongs"],
        ),
        case(
            "sim-inf-speed",
            &["simulate", "--speed", "1e400km/h"],
            &["finite"],
        ),
        case(
            "sim-zero-duration",
            &["simulate", "--duration", "0s"],
            &["--duration"],
        ),
        case("sim-neg-duration", &["simulate", "--duration", "-1s"], &["> 0"]),
        case(
            "sim-unit-duration",
            &["simulate", "--duration", "30parsecs"],
            &["parsecs"],
        ),
        case(
            "sim-long-duration",
            &["simulate", "--duration", "2e6s"],
            &["duration"],
        ),
        case("sim-zero-dt-out", &["simulate", "--dt-out", "0"], &["--dt-out"]),
        case("sim-long-dt-out", &["simulate", "--dt-out", "100s"], &["dt-out"]),
        case("sim-zero-rtol", &["simulate", "--rtol", "0"], &["--rtol", "> 0"]),
        case("sim-neg-rtol", &["simulate", "--rtol", "-1"], &["--rtol", "> 0"]),
        case(
            "sim-word-rtol",
            &["simulate", "--rtol", "abc"],
            &["--rtol", "abc"],
        ),
        case("sim-zero-atol", &["simulate", "--atol", "0"], &["--atol"]),
        case(
            "sim-zero-dt",
            &["simulate", "--solver", "rk4", "--dt", "0"],
            &["--dt"],
        ),
        case(
            "sim-solver",
            &["simulate", "--solver", "euler"],
            &["euler", "dopri5"],
        ),
        case(
            "sim-unknown-flag",
            &["simulate", "--frobnicate"],
            &["--frobnicate"],
        ),
        case(
            "sim-huge-speed",
            &["simulate", "--speed", "1e300km/h"],
            &["2.77778e299 m/s"],
        ),
        case(
            "sim-noisy-dt-out",
            &[
                "simulate",
                "--dt-out",
                "0.30000000000000004",
                "--duration",
                "0.1s",
            ],
            &["dt-out = 0.3"],
        ),
        // simulate: roads
        case("sim-road-kind", &["simulate", "--road", "nosuch"], &["nosuch"]),
        case(
            "sim-road-key",
            &["simulate", "--road", "sine:amp=1"],
            &["amp", "amplitude"],
        ),
        case(
            "sim-road-sigma",
            &["simulate", "--road", "random:sigma=-1"],
            &["sigma"],
        ),
        case(
            "sim-road-class",
            &["simulate", "--road", "iso8608:class=Z"],
            &["class", "Z"],
        ),
        case(
            "sim-road-missing",
            &["simulate", "--road", "file:missing.csv"],
            &["missing.csv"],
        ),
        case(
            "sim-road-word",
            &["simulate", "--road", "sine:amplitude=abc"],
            &["amplitude", "abc"],
        ),
        case(
            "sim-road-twice",
            &["simulate", "--road", "sine:amplitude=0.1,amplitude=0.2"],
            &["amplitude"],
        ),
        case(
            "sim-road-zero",
            &["simulate", "--road", "file:/dev/zero"],
            &["/dev/zero", "regular file"],
        ),
        case(
            "sim-road-dir",
            &["simulate", "--road", "file:notes"],
            &["notes", "folder"],
        ),
        case(
            "sim-road-nan",
            &["simulate", "--road", "file:road_nan.csv"],
            &["road_nan.csv", "line 3"],
        ),
        case(
            "sim-road-noz",
            &["simulate", "--road", "file:road_noz.csv"],
            &["road_noz.csv", "`z`"],
        ),
        case(
            "sim-road-back",
            &["simulate", "--road", "file:road_back.csv"],
            &["road_back.csv"],
        ),
        case(
            "sim-road-ragged",
            &["simulate", "--road", "file:road_ragged.csv"],
            &["road_ragged.csv"],
        ),
        case(
            "sim-road-empty",
            &["simulate", "--road", "file:empty.csv"],
            &["empty.csv"],
        ),
        // simulate: vehicle and overrides
        case(
            "sim-set-unknown",
            &["simulate", "--set", "hull.mas=5000"],
            &["hull.mas", "hull.mass"],
        ),
        case(
            "sim-set-negative",
            &["simulate", "--set", "hull.mass=-1"],
            &["hull.mass"],
        ),
        case(
            "sim-set-empty-key",
            &["simulate", "--set", "=5"],
            &["--set =5", "key is empty"],
        ),
        case(
            "sim-set-no-value",
            &["simulate", "--set", "hull.mass"],
            &["hull.mass", "section.key=value"],
        ),
        case(
            "sim-set-twice",
            &["simulate", "--set", "hull.mass=5000", "--set", "hull.mass=6000"],
            &["hull.mass", "twice"],
        ),
        case(
            "sim-set-contact",
            &["simulate", "--set", "road_wheels.contact=wheel"],
            &["contact", "wheel"],
        ),
        case(
            "sim-set-wheels",
            &["simulate", "--set", "shock_absorber.wheels=[1,9]"],
            &["shock_absorber.wheels"],
        ),
        case(
            "sim-set-angle",
            &["simulate", "--set", "torsion_bar.assembly_angle=200"],
            &["assembly_angle"],
        ),
        case(
            "sim-set-word",
            &["simulate", "--set", "hull.mass=abc"],
            &["hull.mass"],
        ),
        case(
            "sim-vehicle-missing",
            &["simulate", "--vehicle", "missing.toml"],
            &["missing.toml"],
        ),
        case(
            "sim-vehicle-zero",
            &["simulate", "--vehicle", "/dev/zero"],
            &["/dev/zero", "regular file"],
        ),
        case(
            "sim-vehicle-dir",
            &["simulate", "--vehicle", "notes"],
            &["notes", "folder"],
        ),
        case(
            "sim-vehicle-syntax",
            &["simulate", "--vehicle", "bad_syntax.toml"],
            &["bad_syntax.toml"],
        ),
        case(
            "sim-vehicle-latin1",
            &["simulate", "--vehicle", "latin1.toml"],
            &["latin1.toml", "UTF-8"],
        ),
        // simulate: output
        case(
            "sim-out-symlink",
            &["simulate", "--out", "link"],
            &["link", "symbolic link"],
        ),
        case(
            "sim-out-device",
            &["simulate", "--out", "/dev/null"],
            &["/dev/null", "device"],
        ),
        case(
            "sim-out-file",
            &["simulate", "--out", "file.txt"],
            &["file.txt", "a file"],
        ),
        case(
            "sim-out-foreign",
            &["simulate", "--out", "notes"],
            &["notes", "did not make"],
        ),
        case(
            "sim-out-under-file",
            &["simulate", "--out", "file.txt/out"],
            &["file.txt"],
        ),
        case(
            "sim-disk",
            &[
                "simulate",
                "--road",
                "flat",
                "--duration",
                "1e6s",
                "--dt-out",
                "1e-3",
                "--no-plots",
            ],
            &["timeseries.csv", "free"],
        ),
        // road
        case(
            "road-zero-length",
            &["road", "--length", "0"],
            &["--length", "> 0"],
        ),
        case("road-neg-length", &["road", "--length", "-5"], &["> 0"]),
        case("road-zero-dx", &["road", "--dx", "0"], &["--dx"]),
        case(
            "road-many",
            &["road", "--length", "1e9", "--dx", "0.001"],
            &["5e7"],
        ),
        case("road-kind", &["road", "--road", "bogus"], &["bogus"]),
        case(
            "road-out-device",
            &["road", "--out", "/dev/null"],
            &["/dev/null", "device"],
        ),
        case(
            "road-out-symlink",
            &["road", "--out", "link.csv"],
            &["link.csv", "symbolic link"],
        ),
        case("road-out-dir", &["road", "--out", "notes"], &["notes", "folder"]),
        case("road-out-svg", &["road", "--out", "x.svg"], &["x.svg", ".svg"]),
        case(
            "road-file-missing",
            &["road", "--road", "file:missing.csv"],
            &["missing.csv"],
        ),
        case(
            "road-file-zero",
            &["road", "--road", "file:/dev/zero"],
            &["/dev/zero"],
        ),
        // suspension
        case(
            "susp-vehicle",
            &["suspension", "--vehicle", "missing.toml"],
            &["missing.toml"],
        ),
        case(
            "susp-linear",
            &[
                "suspension",
                "--set",
                "torsion_bar.characteristic=linear",
                "--set",
                "torsion_bar.rate=100000",
            ],
            &["linear"],
        ),
        case(
            "susp-diameter",
            &["suspension", "--set", "torsion_bar.diameter=0"],
            &["torsion_bar.diameter"],
        ),
        case("susp-out", &["suspension", "--out", "/dev/null"], &["/dev/null"]),
        case(
            "susp-set-twice",
            &["suspension", "--set", "hull.mass=1", "--set", "hull.mass=2"],
            &["twice"],
        ),
        // modes
        case("modes-zero", &["modes", "--vehicle", "/dev/zero"], &["/dev/zero"]),
        case(
            "modes-inertia",
            &["modes", "--set", "hull.pitch_inertia=-1"],
            &["hull.pitch_inertia"],
        ),
        case(
            "modes-order",
            &["modes", "--set", "road_wheels.x=[1,2,3]"],
            &["road_wheels.x"],
        ),
        case("modes-no-value", &["modes", "--vehicle"], &["--vehicle"]),
        case("modes-empty-key", &["modes", "--set", "=1"], &["key is empty"]),
        // frf
        case("frf-zero-fmin", &["frf", "--f-min", "0"], &["--f-min"]),
        case(
            "frf-order",
            &["frf", "--f-min", "10", "--f-max", "1"],
            &["--f-max"],
        ),
        case("frf-nan", &["frf", "--f-max", "NaN"], &["--f-max"]),
        case("frf-one-point", &["frf", "--points", "1"], &["--points"]),
        case("frf-many-points", &["frf", "--points", "1000000"], &["--points"]),
        case("frf-neg-points", &["frf", "--points", "-5"], &["--points"]),
        case("frf-bare-speed", &["frf", "--speed", "20"], &["20km/h"]),
        case("frf-word", &["frf", "--f-min", "abc"], &["--f-min", "abc"]),
        case("frf-out", &["frf", "--out", "link"], &["symbolic link"]),
        // comfort
        case(
            "comfort-missing",
            &["comfort", "--input", "missing.csv"],
            &["missing.csv"],
        ),
        case(
            "comfort-zero",
            &["comfort", "--input", "/dev/zero"],
            &["/dev/zero", "regular file"],
        ),
        case(
            "comfort-dir",
            &["comfort", "--input", "notes"],
            &["notes", "folder"],
        ),
        case(
            "comfort-column",
            &["comfort", "--input", "nocol.csv"],
            &["nocol.csv", "acc_seat"],
        ),
        case(
            "comfort-uneven",
            &["comfort", "--input", "uneven.csv", "--column", "acc"],
            &["uneven.csv", "uniformly"],
        ),
        case(
            "comfort-one",
            &["comfort", "--input", "one.csv", "--column", "acc"],
            &["one.csv", "at least 2"],
        ),
        case(
            "comfort-text",
            &["comfort", "--input", "text.csv", "--column", "acc"],
            &["text.csv", "line 3", "abc"],
        ),
        case(
            "comfort-nan",
            &["comfort", "--input", "nan.csv", "--column", "acc"],
            &["nan.csv", "line 3"],
        ),
        case(
            "comfort-empty",
            &["comfort", "--input", "empty.csv"],
            &["empty.csv"],
        ),
        case(
            "comfort-back",
            &["comfort", "--input", "decreasing.csv", "--column", "acc"],
            &["decreasing.csv", "increase"],
        ),
        case(
            "comfort-weighting",
            &["comfort", "--input", "one.csv", "--weighting", "wz"],
            &["wz"],
        ),
        case(
            "comfort-nosuch",
            &["comfort", "--input", "one.csv", "--column", "nosuch"],
            &["nosuch"],
        ),
        // damper bench
        case(
            "bench-neg-freq",
            &["damper", "bench", "--freqs", "-1"],
            &["-1", "> 0"],
        ),
        case("bench-zero-freq", &["damper", "bench", "--freqs", "0"], &["> 0"]),
        case(
            "bench-high-freq",
            &["damper", "bench", "--freqs", "2000"],
            &["1000"],
        ),
        case(
            "bench-dup-freq",
            &["damper", "bench", "--freqs", "1,1"],
            &["--freqs", "twice"],
        ),
        case(
            "bench-close-freq",
            &["damper", "bench", "--freqs", "1,1.0001"],
            &["--freqs", "resolution"],
        ),
        case(
            "bench-dup-amp",
            &["damper", "bench", "--amplitudes", "10,10mm"],
            &["--amplitudes", "twice"],
        ),
        case(
            "bench-neg-amp",
            &["damper", "bench", "--amplitudes", "-5mm"],
            &["> 0"],
        ),
        case(
            "bench-unit-amp",
            &["damper", "bench", "--amplitudes", "10furlongs"],
            &["furlongs"],
        ),
        case(
            "bench-cycles",
            &["damper", "bench", "--cycles", "0"],
            &["--cycles"],
        ),
        case(
            "bench-samples",
            &["damper", "bench", "--samples-per-cycle", "3"],
            &["--samples-per-cycle"],
        ),
        case(
            "bench-word-freq",
            &["damper", "bench", "--freqs", "abc"],
            &["abc"],
        ),
        case(
            "bench-ratio",
            &["damper", "bench", "--set", "shock_absorber.ratio=-1"],
            &["shock_absorber.ratio"],
        ),
        case(
            "bench-out",
            &["damper", "bench", "--out", "notes"],
            &["notes", "did not make"],
        ),
        // damper fit
        case("fit-none", &["damper", "fit"], &["RECORD"]),
        case("fit-missing", &["damper", "fit", "missing.csv"], &["missing.csv"]),
        case(
            "fit-zero",
            &["damper", "fit", "/dev/zero"],
            &["/dev/zero", "regular file"],
        ),
        case(
            "fit-noforce",
            &["damper", "fit", "rig_noforce.csv"],
            &["rig_noforce.csv", "force"],
        ),
        case(
            "fit-nan",
            &["damper", "fit", "rig_nan.csv"],
            &["rig_nan.csv", "line 3"],
        ),
        case(
            "fit-short",
            &["damper", "fit", "rig_short.csv"],
            &["rig_short.csv"],
        ),
        case(
            "fit-gas",
            &["damper", "fit", r, "--gas-force", "abc"],
            &["--gas-force", "abc"],
        ),
        case(
            "fit-model",
            &["damper", "fit", r, "--model", "quadratic"],
            &["--model", "quadratic"],
        ),
        case(
            "fit-frequency",
            &["damper", "fit", r, "--frequency", "2.5"],
            &["--frequency 2.5", "3 Hz"],
        ),
        case(
            "fit-neg-frequency",
            &["damper", "fit", r, "--frequency", "-1"],
            &["--frequency", "> 0"],
        ),
        case(
            "fit-word-frequency",
            &["damper", "fit", r, "--frequency", "abc"],
            &["--frequency", "abc"],
        ),
        case(
            "fit-vehicle",
            &["damper", "fit", r, "--vehicle", "missing.toml"],
            &["missing.toml"],
        ),
        case(
            "fit-out",
            &["damper", "fit", r, "--out", "link"],
            &["symbolic link"],
        ),
        // sweep
        case(
            "sweep-bare",
            &["sweep", "--speeds", "10,20"],
            &["--speeds", "10,20km/h"],
        ),
        case(
            "sweep-dup-speed",
            &["sweep", "--speeds", "10,10km/h"],
            &["10 km/h", "twice"],
        ),
        case("sweep-neg-speed", &["sweep", "--speeds", "-10km/h"], &["> 0"]),
        case(
            "sweep-dup-road",
            &["sweep", "--road", "flat", "--road", "flat"],
            &["flat", "twice"],
        ),
        case(
            "sweep-set-twice",
            &["sweep", "--set", "hull.mass=5000", "--set", "hull.mass=6000"],
            &["hull.mass", "twice"],
        ),
        case(
            "sweep-set-empty-key",
            &["sweep", "--set", "=5"],
            &["key is empty"],
        ),
        case(
            "sweep-vary-empty-key",
            &["sweep", "--vary", "=1,2"],
            &["key is empty"],
        ),
        case(
            "sweep-value",
            &["sweep", "--set", "shock_absorber.ratio=0.8,abc"],
            &["shock_absorber.ratio", "abc"],
        ),
        case(
            "sweep-key",
            &["sweep", "--vary", "shock_absorbr.ratio=1,2"],
            &["shock_absorber.ratio"],
        ),
        case(
            "sweep-bracket",
            &["sweep", "--set", "shock_absorber.wheels=[1,6"],
            &["bracket"],
        ),
        case(
            "sweep-dup-value",
            &["sweep", "--set", "hull.mass=1,1"],
            &["twice"],
        ),
        case(
            "sweep-road-zero",
            &["sweep", "--road", "file:/dev/zero"],
            &["/dev/zero"],
        ),
        case(
            "sweep-vehicle-zero",
            &["sweep", "--vehicle", "/dev/zero"],
            &["/dev/zero"],
        ),
        case("sweep-duration", &["sweep", "--duration", "0s"], &["--duration"]),
        case(
            "sweep-out-device",
            &["sweep", "--out", "/dev/null"],
            &["/dev/null", "device"],
        ),
        case(
            "sweep-out-symlink",
            &["sweep", "--out", "link"],
            &["symbolic link"],
        ),
        case(
            "sweep-out-foreign",
            &["sweep", "--out", "notes"],
            &["did not make"],
        ),
        // ride-limit
        case("limit-power", &["ride-limit", "--power", "0"], &["--power"]),
        case("limit-neg-power", &["ride-limit", "--power", "-6W"], &["--power"]),
        case("limit-seeds", &["ride-limit", "--seeds", "0"], &["--seeds"]),
        case(
            "limit-interior",
            &["ride-limit", "--interior-speeds", "0"],
            &["--interior-speeds"],
        ),
        case(
            "limit-many-seeds",
            &["ride-limit", "--seeds", "5000"],
            &["--seeds"],
        ),
        case(
            "limit-speeds",
            &["ride-limit", "--min-speed", "70km/h"],
            &["--min-speed", "--max-speed"],
        ),
        case(
            "limit-distance",
            &["ride-limit", "--distance", "0m"],
            &["--distance"],
        ),
        case("limit-bare", &["ride-limit", "--max-speed", "20"], &["20km/h"]),
        case(
            "limit-road-zero",
            &["ride-limit", "--road", "file:/dev/zero"],
            &["/dev/zero"],
        ),
        case(
            "limit-vehicle-zero",
            &["ride-limit", "--vehicle", "/dev/zero"],
            &["/dev/zero"],
        ),
        case(
            "limit-road",
            &["ride-limit", "--road", "flat", "--road", "bogus"],
            &["bogus"],
        ),
        case("limit-out", &["ride-limit", "--out", "/dev/null"], &["/dev/null"]),
        // the command itself
        case("no-command", &[], &["Commands", "simulate"]),
        case("unknown-command", &["fly"], &["fly"]),
        case("damper-alone", &["damper"], &["Commands", "bench", "fit"]),
    ]
}

/// A decimal number in `text` with more than 6 significant digits, if any.
fn long_number(text: &str) -> Option<String> {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|t| t.contains('.') && t.parse::<f64>().is_ok())
        .find(|t| {
            t.chars()
                .filter(char::is_ascii_digit)
                .collect::<String>()
                .trim_start_matches('0')
                .len()
                > 6
        })
        .map(str::to_owned)
}

#[test]
fn the_number_check_sees_float_noise() {
    assert_eq!(
        long_number("t = 5.6000000000000005 s").as_deref(),
        Some("5.6000000000000005")
    );
    assert_eq!(long_number("t = 5.6 s, line 1234567, 0.000123457"), None);
}

fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn every_bad_input_is_refused_with_one_line() {
    let dir = scratch("bad-table");
    fixtures(&dir);
    let before = listing(&dir);
    let cases = cases();
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    let mut failures = Vec::new();
    for c in &cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let o = trackride(&dir, &args);
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        let mut wrong = Vec::new();
        if o.status.code() != Some(2) {
            wrong.push(format!("exit {:?}", o.status.code()));
        }
        if err.contains("panicked") {
            wrong.push("panic".into());
        }
        // A command without its subcommand gets clap's list of them, on one line.
        let usage = c.needles.contains(&"Commands");
        if lines.len() != 1 || !(usage || err.starts_with("error: ")) {
            wrong.push("not one `error: ` line".into());
        }
        for n in &c.needles {
            if !err.contains(n) {
                wrong.push(format!("does not name `{n}`"));
            }
        }
        if let Some(n) = long_number(&err) {
            wrong.push(format!(
                "shows the number {n} with more than 6 significant digits"
            ));
        }
        if listing(&dir) != before {
            wrong.push(format!("left {:?}", listing(&dir)));
        }
        if !wrong.is_empty() {
            failures.push(format!("{}: {}: {err}", c.name, wrong.join(", ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("notes/mine.txt")).unwrap(),
        "not trackride's"
    );
    assert!(
        dir.join("real").read_dir().unwrap().next().is_none(),
        "nothing written through the symlink"
    );
    assert!(cases.len() >= 150, "{} cases", cases.len());
}
