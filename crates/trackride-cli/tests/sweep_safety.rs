//! A sweep's results.csv is its progress record: a new sweep keeps the old rows, a
//! refused --resume changes nothing, --resume checks the input files' contents, a
//! second sweep into a running one's folder is refused, failed cases exit 1, and an
//! interrupted sweep says how to carry on.

use std::fs;

use crate::{scratch, signal, spawn, stderr, trackride, wait_for};

const SMALL: [&str; 7] = [
    "sweep",
    "--speeds",
    "10,20km/h",
    "--duration",
    "2s",
    "--out",
    "out",
];

fn small<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = SMALL.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn a_new_sweep_keeps_the_rows_of_the_earlier_one() {
    let dir = scratch("sw-keep");
    assert_eq!(trackride(&dir, &small(&[])).status.code(), Some(0));
    let first = fs::read(dir.join("out/results.csv")).unwrap();
    let o = trackride(&dir, &small(&["--road", "flat"]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("results.1.csv") && stderr(&o).contains("--resume"),
        "{}",
        stderr(&o)
    );
    assert_eq!(fs::read(dir.join("out/results.1.csv")).unwrap(), first);
    assert!(dir.join("out/sweep_inputs.1.json").exists());
    let second = fs::read_to_string(dir.join("out/results.csv")).unwrap();
    assert!(second.contains("road=flat") && !second.contains("road=random"));
    // The next one goes to results.2.csv.
    assert_eq!(trackride(&dir, &small(&[])).status.code(), Some(0));
    assert!(dir.join("out/results.2.csv").exists());
}

#[test]
fn a_refused_resume_changes_nothing() {
    let dir = scratch("sw-refused");
    assert_eq!(trackride(&dir, &small(&[])).status.code(), Some(0));
    let path = dir.join("out/results.csv");
    let mut text = fs::read(&path).unwrap();
    text.extend_from_slice(b"v=30km/h|road=rand"); // a row cut off by an interruption
    fs::write(&path, &text).unwrap();
    let inputs = fs::read(dir.join("out/sweep_inputs.json")).unwrap();
    let mut other = small(&["--resume"]);
    other[4] = "3s";
    let o = trackride(&dir, &other);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("duration_s"), "{}", stderr(&o));
    assert_eq!(fs::read(&path).unwrap(), text, "not truncated");
    assert_eq!(fs::read(dir.join("out/sweep_inputs.json")).unwrap(), inputs);
    // The same settings resume, dropping the unfinished row.
    let o = trackride(&dir, &small(&["--resume"]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(fs::read_to_string(&path).unwrap().ends_with('\n'));
}

#[test]
fn resume_refuses_changed_input_files() {
    let dir = scratch("sw-hash");
    fs::write(dir.join("road.csv"), "x,z\n0,0\n50,0.01\n100,0\n").unwrap();
    fs::write(dir.join("v.toml"), include_str!("../../../vehicles/bmp1.toml")).unwrap();
    let args = small(&["--road", "file:road.csv", "--vehicle", "v.toml"]);
    assert_eq!(trackride(&dir, &args).status.code(), Some(0));
    let mut resume = args.clone();
    resume.push("--resume");
    assert_eq!(
        trackride(&dir, &resume).status.code(),
        Some(0),
        "unchanged files resume"
    );

    fs::write(dir.join("road.csv"), "x,z\n0,0\n50,0.02\n100,0\n").unwrap();
    let o = trackride(&dir, &resume);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("road_files_sha256"), "{}", stderr(&o));
    fs::write(dir.join("road.csv"), "x,z\n0,0\n50,0.01\n100,0\n").unwrap();
    assert_eq!(trackride(&dir, &resume).status.code(), Some(0));

    let text = include_str!("../../../vehicles/bmp1.toml").replace("BMP-1", "BMP-1 (edited)");
    fs::write(dir.join("v.toml"), text).unwrap();
    let o = trackride(&dir, &resume);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("vehicle_sha256"), "{}", stderr(&o));
}

#[test]
fn a_sweep_with_failed_cases_exits_1_with_the_count() {
    let dir = scratch("sw-failed");
    // No step can meet this tolerance: every case fails at t = 0.
    let o = trackride(&dir, &small(&["--rtol", "1e-300", "--atol", "1e-300"]));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("2 of 2 cases failed") && err.contains("results.csv"),
        "{err}"
    );
    assert!(
        dir.join("out/summary.json").exists(),
        "the summary is still written"
    );
}

#[test]
fn a_running_sweep_holds_its_folder_and_an_interrupted_one_says_how_to_resume() {
    let dir = scratch("sw-signal");
    let long = [
        "sweep",
        "--speeds",
        "10,12,14,16,18,20,22,24,26,28km/h",
        "--set",
        "shock_absorber.ratio=0.8,1.0",
        "--duration",
        "300s",
        "--out",
        "out",
    ];
    let mut child = spawn(&dir, &long);
    let results = dir.join("out/results.csv");
    assert!(
        wait_for(30.0, || fs::read_to_string(&results)
            .is_ok_and(|t| t.lines().count() >= 2)),
        "a case is done"
    );

    let o = trackride(&dir, &long);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another trackride run"), "{}", stderr(&o));
    let o = trackride(
        &dir,
        &["simulate", "--duration", "1s", "--no-plots", "--out", "out"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another trackride run"), "{}", stderr(&o));

    signal(&child, "INT");
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted") && err.contains("carry on with:"),
        "{err}"
    );
    let hint = err.split("carry on with: ").nth(1).unwrap().trim();
    assert!(hint.ends_with("--out out --resume"), "{hint}");
    assert!(
        hint.contains("--speeds 10,12,14,16,18,20,22,24,26,28km/h"),
        "{hint}"
    );
    let text = fs::read_to_string(&results).unwrap();
    assert!(text.ends_with('\n'), "no half row");
    let done = text.lines().count() - 1;
    assert!(err.contains(&format!("{done} of 20 cases")), "{err}");
    assert!(fs::read_dir(dir.join("out")).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp-")));
}

#[test]
fn ride_limit_labels_name_the_seeds_it_ran() {
    let dir = scratch("rl-seeds");
    let o = trackride(
        &dir,
        &[
            "ride-limit",
            "--road",
            "iso8608:class=C,seed=5",
            "--seeds",
            "2",
            "--distance",
            "40m",
            "--min-speed",
            "30km/h",
            "--out",
            "rl",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = crate::stdout(&o);
    assert!(out.contains("seed=1-2") && !out.contains("seed=5"), "{out}");
    let csv = fs::read_to_string(dir.join("rl/ride_limit.csv")).unwrap();
    assert!(csv.contains("seed=1-2") && !csv.contains("seed=5"), "{csv}");
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("rl/ride_limit.json")).unwrap()).unwrap();
    assert_eq!(json["results"][0]["seeds_used"], serde_json::json!([1, 2]));
}

#[test]
fn damper_fit_never_moves_the_trend_frequency_in_silence() {
    let dir = scratch("fit-frequency");
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/damper-rig");
    let one_hz: Vec<String> = ["rig_1hz_10mm.csv", "rig_1hz_30mm.csv", "rig_1hz_50mm.csv"]
        .iter()
        .map(|f| data.join(f).display().to_string())
        .collect();
    let mut args: Vec<&str> = vec!["damper", "fit"];
    args.extend(one_hz.iter().map(String::as_str));
    args.extend(["--out", "fit"]);
    // No record at the default 3 Hz: the nearest tested frequency, said so.
    let o = trackride(&dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        crate::stdout(&o).contains("no record at the default 3 Hz"),
        "{}",
        crate::stdout(&o)
    );
    let mut given = args.clone();
    given.extend(["--frequency", "1"]);
    let o = trackride(&dir, &given);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!crate::stdout(&o).contains("note:"), "{}", crate::stdout(&o));
    let mut wrong = args.clone();
    wrong.extend(["--frequency", "3"]);
    let o = trackride(&dir, &wrong);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no record was tested at 3 Hz") && stderr(&o).contains("(1 Hz)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bench_record_names_are_unique() {
    let dir = scratch("bench-names");
    let o = trackride(
        &dir,
        &[
            "damper",
            "bench",
            "--freqs",
            "1,1.5",
            "--amplitudes",
            "10,10.5,11mm",
            "--cycles",
            "1",
            "--samples-per-cycle",
            "32",
            "--out",
            "b",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let records = crate::names(&dir.join("b/records"));
    assert_eq!(records.len(), 6, "{records:?}");
    assert!(
        records.contains(&"bench_1p5hz_10p5mm.csv".to_string()),
        "{records:?}"
    );
}

#[test]
fn a_sweep_into_another_commands_folder_starts_clean() {
    let dir = scratch("sw-over-sim");
    let o = trackride(
        &dir,
        &["simulate", "--duration", "1s", "--no-plots", "--out", "out"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(trackride(&dir, &small(&[])).status.code(), Some(0));
    assert!(!dir.join("out/timeseries.csv").exists());
    assert!(dir.join("out/results.csv").exists());
}

/// Every file and folder under `dir` with its bytes (folders as `/`).
fn snapshot(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut all = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let path = e.unwrap().path();
            let name = path.strip_prefix(dir).unwrap().display().to_string();
            let meta = fs::symlink_metadata(&path).unwrap();
            if meta.is_dir() {
                all.insert(format!("{name}/"), Vec::new());
                todo.push(path);
            } else if meta.is_file() {
                all.insert(name, fs::read(&path).unwrap());
            } else {
                all.insert(format!("{name} ({:?})", meta.file_type()), Vec::new());
            }
        }
    }
    all
}

#[test]
fn a_resume_whose_record_is_missing_unreadable_or_inconsistent_refuses_and_changes_nothing() {
    let dir = scratch("sw-record");
    assert_eq!(trackride(&dir, &small(&[])).status.code(), Some(0));
    let status = std::process::Command::new("cp")
        .args(["-a", "out", "pristine"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(status.success());
    let out = dir.join("out");
    let inputs = out.join("sweep_inputs.json");
    let results = out.join("results.csv");
    let original = fs::read_to_string(&inputs).unwrap();
    let header = fs::read_to_string(&results)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_owned();
    type Edit = Box<dyn Fn()>;
    fn write_edit(p: &std::path::Path, text: impl AsRef<[u8]> + 'static) -> Edit {
        let p = p.to_owned();
        Box::new(move || fs::write(&p, text.as_ref()).unwrap())
    }
    fn remove_edit(p: &std::path::Path) -> Edit {
        let p = p.to_owned();
        Box::new(move || fs::remove_file(&p).unwrap())
    }
    let (i2, r2, o2) = (inputs.clone(), results.clone(), original.clone());
    let cases: Vec<(&str, Edit, &[&str])> = vec![
        ("no inputs record", remove_edit(&i2), &["sweep_inputs.json"]),
        (
            "inputs not JSON",
            write_edit(&i2, "{ not json"),
            &["sweep_inputs.json"],
        ),
        (
            "inputs not an object",
            write_edit(&i2, "[1, 2]\n"),
            &["sweep_inputs.json"],
        ),
        (
            "inputs empty object",
            write_edit(&i2, "{}\n"),
            &["sweep_inputs.json"],
        ),
        ("inputs empty file", write_edit(&i2, ""), &["sweep_inputs.json"]),
        (
            "inputs not UTF-8",
            write_edit(&i2, b"{\"vehicle\": \"\xff\xfe\"}"),
            &["sweep_inputs.json"],
        ),
        (
            "inputs a folder",
            Box::new({
                let p = i2.clone();
                move || {
                    fs::remove_file(&p).unwrap();
                    fs::create_dir(&p).unwrap()
                }
            }),
            &["sweep_inputs.json"],
        ),
        (
            "inputs a dangling symlink",
            Box::new({
                let p = i2.clone();
                move || {
                    fs::remove_file(&p).unwrap();
                    std::os::unix::fs::symlink("gone.json", &p).unwrap()
                }
            }),
            &["sweep_inputs.json"],
        ),
        (
            "inputs one key missing",
            Box::new({
                let (p, o) = (i2.clone(), o2.clone());
                move || {
                    let mut v: serde_json::Value = serde_json::from_str(&o).unwrap();
                    v.as_object_mut().unwrap().remove("rtol");
                    fs::write(&p, v.to_string()).unwrap()
                }
            }),
            &["rtol"],
        ),
        (
            "inputs another duration",
            Box::new({
                let (p, o) = (i2.clone(), o2.clone());
                move || {
                    let mut v: serde_json::Value = serde_json::from_str(&o).unwrap();
                    v["duration_s"] = 3.0.into();
                    fs::write(&p, v.to_string()).unwrap()
                }
            }),
            &["duration_s"],
        ),
        ("no results", remove_edit(&r2), &["results.csv"]),
        ("results empty", write_edit(&r2, ""), &["results.csv"]),
        (
            "results a folder",
            Box::new({
                let p = r2.clone();
                move || {
                    fs::remove_file(&p).unwrap();
                    fs::create_dir(&p).unwrap()
                }
            }),
            &["results.csv"],
        ),
        (
            "results not UTF-8",
            Box::new({
                let (p, h) = (r2.clone(), header.clone());
                move || {
                    let mut bytes = format!("{h}\n").into_bytes();
                    bytes.extend_from_slice(b"\xff,\xfe\n");
                    fs::write(&p, bytes).unwrap()
                }
            }),
            &["results.csv"],
        ),
        (
            "results a short row",
            Box::new({
                let (p, h) = (r2.clone(), header.clone());
                move || fs::write(&p, format!("{h}\nv=10km/h|road=random,10\n")).unwrap()
            }),
            &["results.csv", "fields"],
        ),
        (
            "results another header",
            write_edit(&r2, "id,speed\n"),
            &["results.csv", "header"],
        ),
    ];
    for (name, edit, needles) in &cases {
        fs::remove_dir_all(&out).unwrap();
        let status = std::process::Command::new("cp")
            .args(["-a", "pristine", "out"])
            .current_dir(&dir)
            .status()
            .unwrap();
        assert!(status.success());
        edit();
        let before = snapshot(&out);
        // The report's case: another duration once the record is gone; and the same
        // settings, which must not start over either.
        for args in [small(&["--resume"]), {
            let mut a = small(&["--resume"]);
            a[4] = "3s";
            a
        }] {
            if *name == "inputs another duration" && args[4] == "3s" {
                // The record then says 3 s: a resume with 3 s matches it.
                continue;
            }
            let o = trackride(&dir, &args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
            assert!(!err.contains("panicked"), "{name}: {err}");
            // With another duration too, the first difference found may be the duration.
            if args[4] == "2s" {
                for n in needles.iter() {
                    assert!(err.contains(n), "{name}: should name `{n}`: {err}");
                }
            }
            assert!(snapshot(&out) == before, "{name} {args:?}: the folder changed");
        }
    }
    // A resume into a folder that does not exist creates nothing.
    let o = trackride(
        &dir,
        &[
            "sweep",
            "--speeds",
            "10km/h",
            "--duration",
            "2s",
            "--out",
            "none",
            "--resume",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("none").exists());
    // An empty folder has nothing to resume either, and stays empty.
    fs::create_dir(dir.join("empty")).unwrap();
    let o = trackride(
        &dir,
        &[
            "sweep",
            "--speeds",
            "10km/h",
            "--duration",
            "2s",
            "--out",
            "empty",
            "--resume",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(crate::names(&dir.join("empty")).is_empty());
    // The whole record resumes.
    fs::remove_dir_all(&out).unwrap();
    fs::rename(dir.join("pristine"), &out).unwrap();
    let o = trackride(&dir, &small(&["--resume"]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
