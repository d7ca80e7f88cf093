//! What the tool writes: standard output closed or full, output folders replaced whole
//! (never a symlink, a device or a folder it did not make), concurrent runs, and the
//! clean-up after SIGINT and SIGTERM.

use std::fs;
use std::process::Stdio;

use crate::{names, scratch, signal, spawn, stderr, trackride, wait_for};

const SHORT: [&str; 6] = ["simulate", "--duration", "2s", "--road", "sine", "--no-plots"];

fn short(out: &str, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = SHORT.iter().map(|s| s.to_string()).collect();
    a.extend(["--out".to_string(), out.to_string()]);
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn run(dir: &std::path::Path, args: &[String]) -> std::process::Output {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    trackride(dir, &refs)
}

#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    let dir = scratch("out-pipe");
    for args in [
        vec!["modes"],
        vec!["sweep", "--help"],
        vec!["suspension", "--out", "s"],
        vec!["simulate", "--duration", "1s", "--json", "--out", "sim"],
    ] {
        // A pipe whose reader is gone before the tool starts.
        let (reader, writer) = rustix::pipe::pipe().unwrap();
        drop(reader);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_trackride"))
            .args(&args)
            .current_dir(&dir)
            .stdout(Stdio::from(writer))
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: no message: {err}");
    }
    // The results were complete before the summary was printed.
    assert!(dir.join("sim/summary.json").is_file() && dir.join("s/suspension.csv").is_file());
}

#[test]
fn a_full_stdout_is_one_line_and_exit_1() {
    let dir = scratch("out-full");
    for args in [
        vec!["modes"],
        vec!["--help"],
        short("o", &[]).iter().map(String::as_str).collect::<Vec<_>>(),
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_trackride"))
            .args(&args)
            .current_dir(&dir)
            .stdout(fs::File::create("/dev/full").unwrap())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("standard output") && err.contains("No space left"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn symlinks_and_devices_at_out_are_never_written_through() {
    let dir = scratch("out-links");
    fs::create_dir(dir.join("elsewhere")).unwrap();
    fs::write(dir.join("elsewhere/precious.txt"), "keep").unwrap();
    std::os::unix::fs::symlink("elsewhere", dir.join("out")).unwrap();
    let o = run(&dir, &short("out", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    assert_eq!(names(&dir.join("elsewhere")), ["precious.txt"]);

    fs::write(dir.join("target.csv"), "precious").unwrap();
    std::os::unix::fs::symlink("target.csv", dir.join("road.csv")).unwrap();
    let o = trackride(&dir, &["road", "--out", "road.csv", "--length", "10"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(fs::read_to_string(dir.join("target.csv")).unwrap(), "precious");
    assert!(fs::symlink_metadata(dir.join("road.csv"))
        .unwrap()
        .file_type()
        .is_symlink());

    for device in ["/dev/null", "/dev/full"] {
        let o = trackride(&dir, &["road", "--out", device, "--length", "10"]);
        assert_eq!(o.status.code(), Some(2), "{device}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(device) && stderr(&o).contains("device"),
            "{}",
            stderr(&o)
        );
        let o = run(&dir, &short(device, &[]));
        assert_eq!(o.status.code(), Some(2), "{device}: {}", stderr(&o));
    }
    assert!(!dir.join("road.svg").exists(), "no plot of a refused road");
    assert!(
        names(&dir).iter().all(|n| !n.contains(".tmp-")),
        "{:?}",
        names(&dir)
    );
}

#[test]
fn a_road_replaces_only_a_regular_file_and_writes_its_plot_only_with_it() {
    let dir = scratch("out-road");
    fs::write(dir.join("road.csv"), "old").unwrap();
    let o = trackride(&dir, &["road", "--length", "10"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(fs::read_to_string(dir.join("road.csv"))
        .unwrap()
        .starts_with("x,z\n"));
    // The plot's place is taken by a folder: refused before either file is written.
    fs::create_dir(dir.join("other.svg")).unwrap();
    let o = trackride(&dir, &["road", "--length", "10", "--out", "other.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("other.csv").exists());
    assert_eq!(names(&dir), ["other.svg", "road.csv", "road.svg"]);
}

#[test]
fn foreign_folders_are_refused_and_tool_made_ones_replaced_whole() {
    let dir = scratch("out-whole");
    fs::create_dir(dir.join("mine")).unwrap();
    fs::write(dir.join("mine/thesis.tex"), "years of work").unwrap();
    let o = run(&dir, &short("mine", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("mine") && stderr(&o).contains("did not make"),
        "{}",
        stderr(&o)
    );
    assert_eq!(names(&dir.join("mine")), ["thesis.tex"]);
    // An empty folder is fine.
    fs::create_dir(dir.join("empty")).unwrap();
    assert_eq!(run(&dir, &short("empty", &[])).status.code(), Some(0));

    // A run with plots, then one without: the old plots and report go.
    let plots: Vec<String> = short("out", &[])
        .into_iter()
        .filter(|a| a != "--no-plots")
        .collect();
    assert_eq!(run(&dir, &plots).status.code(), Some(0));
    assert!(dir.join("out/report.html").exists());
    assert_eq!(run(&dir, &short("out", &[])).status.code(), Some(0));
    assert_eq!(
        names(&dir.join("out")),
        [".trackride-output", "summary.json", "timeseries.csv"]
    );
    assert!(
        names(&dir).iter().all(|n| !n.contains(".tmp-")),
        "{:?}",
        names(&dir)
    );
}

#[test]
fn other_commands_folders_inside_the_default_folder_stay() {
    let dir = scratch("out-nested");
    assert_eq!(trackride(&dir, &["suspension"]).status.code(), Some(0));
    let o = trackride(&dir, &["simulate", "--duration", "1s", "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("trackride-out/suspension/suspension.csv").is_file());
    assert!(dir.join("trackride-out/timeseries.csv").is_file());
    assert_eq!(trackride(&dir, &["frf", "--points", "20"]).status.code(), Some(0));
    let o = trackride(&dir, &["simulate", "--duration", "2s", "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("trackride-out/suspension/suspension.csv").is_file());
    assert!(dir.join("trackride-out/frf/frf.csv").is_file());
}

#[test]
fn stale_staging_folders_of_dead_runs_are_removed() {
    let dir = scratch("out-stale");
    // No process has this id (above the kernel's pid_max).
    let stale = dir.join(".out.tmp-4194999");
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join("timeseries.csv"), "half").unwrap();
    assert_eq!(run(&dir, &short("out", &[])).status.code(), Some(0));
    assert!(!stale.exists());
}

/// The speed of a run's summary and of its CSV (x / t of the last row), km/h.
fn speeds(out: &std::path::Path) -> (f64, f64) {
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .take(2)
        .map(|v| v.parse().unwrap())
        .collect();
    (summary["speed_kmh"].as_f64().unwrap(), last[1] / last[0] * 3.6)
}

#[test]
fn concurrent_runs_into_one_folder_end_with_one_whole_result() {
    let dir = scratch("out-concurrent");
    for round in 0..6 {
        // Long enough (tens of ms each) for the two runs to overlap.
        let run = |speed: &str| -> Vec<String> {
            [
                "simulate",
                "--duration",
                "60s",
                "--dt-out",
                "0.002",
                "--road",
                "sine",
                "--no-plots",
                "--out",
                "out",
                "--speed",
                speed,
            ]
            .map(String::from)
            .to_vec()
        };
        let (a, b) = (run("10km/h"), run("40km/h"));
        let ra: Vec<&str> = a.iter().map(String::as_str).collect();
        let rb: Vec<&str> = b.iter().map(String::as_str).collect();
        let (ca, cb) = (spawn(&dir, &ra), spawn(&dir, &rb));
        let (oa, ob) = (ca.wait_with_output().unwrap(), cb.wait_with_output().unwrap());
        for o in [&oa, &ob] {
            assert!(o.status.success(), "round {round}: {}", stderr(o));
        }
        let (summary, csv) = speeds(&dir.join("out"));
        assert!(
            (summary - csv).abs() < 1e-6,
            "round {round}: summary {summary} km/h, csv {csv} km/h"
        );
        assert!(
            names(&dir).iter().all(|n| !n.contains(".tmp-")),
            "{:?}",
            names(&dir)
        );
    }
}

#[test]
fn sigint_and_sigterm_remove_the_staging_folder() {
    let dir = scratch("out-signal");
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let mut child = spawn(
            &dir,
            &[
                "simulate",
                // The seed's vehicle starts at once: the complete one first integrates its
                // radial contact over the whole 556 km road.
                "--vehicle",
                "bmp1-seed",
                "--duration",
                "1e5s",
                "--dt-out",
                "0.1",
                "--road",
                "sine",
                "--no-plots",
                "--out",
                "out",
            ],
        );
        let staging = dir.join(format!(".out.tmp-{}", child.id()));
        assert!(
            wait_for(20.0, || staging.join("timeseries.csv").exists()),
            "the run started"
        );
        signal(&child, sig);
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "{sig}");
        assert!(!staging.exists(), "{sig}: staging folder removed");
        assert!(!dir.join("out").exists(), "{sig}: no result");
    }
}

#[test]
fn concurrent_roads_into_one_file_end_as_one_pair() {
    let dir = scratch("out-roads");
    for round in 0..6 {
        let run = |amplitude: &str| {
            let road = format!("sine:amplitude={amplitude},wavelength=6");
            spawn(
                &dir,
                &["road", "--road", &road, "--length", "2000", "--out", "r.csv"],
            )
        };
        let (a, b) = (run("0.01"), run("0.02"));
        for o in [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()] {
            assert!(o.status.success(), "round {round}: {}", stderr(&o));
        }
        let csv = fs::read_to_string(dir.join("r.csv")).unwrap();
        let svg = fs::read_to_string(dir.join("r.svg")).unwrap();
        let peak: f64 = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let amplitude = if peak > 0.015 { "0.02" } else { "0.01" };
        assert!(
            svg.contains(&format!("amplitude={amplitude}")),
            "round {round}: the plot of the other road"
        );
        assert!(
            names(&dir).iter().all(|n| !n.contains(".tmp-")),
            "{:?}",
            names(&dir)
        );
    }
}

#[test]
fn only_the_marker_makes_a_folder_replaceable_whatever_its_files_are_named() {
    let dir = scratch("out-marker");
    // Folders of a user's whose files are named as trackride names its output: each
    // is refused, and every byte stays.
    let hostile: [&[(&str, &str)]; 8] = [
        &[("logo.svg", "<svg/>")],
        &[("timeseries.csv", "t\n0\n")],
        &[("summary.json", "{}"), ("report.html", "<p>mine</p>")],
        &[("results.csv", "id\n"), ("sweep_inputs.json", "{}")],
        &[("results.3.csv", "id\n")],
        &[("damper_front.toml", "x = 1")],
        &[("frf/notes.txt", "mine")],
        &[("records/run.csv", "mine"), ("peaks.csv", "mine")],
    ];
    for (k, files) in hostile.iter().enumerate() {
        let folder = format!("user{k}");
        for (name, text) in files.iter() {
            let path = dir.join(&folder).join(name);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(&path, text).unwrap();
        }
        for args in [
            vec!["simulate", "--duration", "1s", "--out", &folder],
            vec!["simulate", "--duration", "1s", "--no-plots", "--out", &folder],
            vec!["suspension", "--out", &folder],
            vec!["frf", "--points", "20", "--out", &folder],
            vec![
                "sweep",
                "--speeds",
                "10km/h",
                "--duration",
                "1s",
                "--out",
                &folder,
            ],
        ] {
            let o = trackride(&dir, &args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
            assert!(
                err.contains(&folder) && err.contains("an empty folder") && err.contains("a missing path"),
                "{args:?}: {err}"
            );
            for (name, text) in files.iter() {
                let kept = fs::read_to_string(dir.join(&folder).join(name));
                assert_eq!(kept.ok().as_deref(), Some(*text), "{args:?}: {name}");
            }
            assert!(!dir.join(&folder).join(".trackride-output").exists(), "{args:?}");
        }
    }
    // The example of the report: a folder of icons.
    fs::create_dir(dir.join("icons")).unwrap();
    fs::write(dir.join("icons/logo.svg"), "<svg/>\n").unwrap();
    let o = trackride(&dir, &["simulate", "--duration", "1s", "--out", "icons"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(names(&dir.join("icons")), ["logo.svg"]);

    // A marked folder is replaced; without its marker the same folder is refused.
    assert_eq!(run(&dir, &short("out", &[])).status.code(), Some(0));
    fs::remove_file(dir.join("out/.trackride-output")).unwrap();
    let o = run(&dir, &short("out", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(names(&dir.join("out")), ["summary.json", "timeseries.csv"]);
    // A marker that is not a file is no marker.
    fs::create_dir(dir.join("out/.trackride-output")).unwrap();
    assert_eq!(run(&dir, &short("out", &[])).status.code(), Some(2));
    fs::remove_dir(dir.join("out/.trackride-output")).unwrap();
    std::os::unix::fs::symlink("/etc/hostname", dir.join("out/.trackride-output")).unwrap();
    assert_eq!(run(&dir, &short("out", &[])).status.code(), Some(2));

    // A sweep's folder without its marker is not resumed either.
    let sweep = ["sweep", "--speeds", "10km/h", "--duration", "1s", "--out", "sw"];
    assert_eq!(trackride(&dir, &sweep).status.code(), Some(0));
    fs::remove_file(dir.join("sw/.trackride-output")).unwrap();
    let before = names(&dir.join("sw"));
    let mut resume = sweep.to_vec();
    resume.push("--resume");
    let o = trackride(&dir, &resume);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(names(&dir.join("sw")), before);

    // An empty folder may be used, by every command.
    for args in [
        vec!["simulate", "--duration", "1s", "--no-plots", "--out", "e1"],
        vec!["suspension", "--out", "e2"],
        vec!["sweep", "--speeds", "10km/h", "--duration", "1s", "--out", "e3"],
    ] {
        let out = args[args.len() - 1];
        fs::create_dir(dir.join(out)).unwrap();
        let o = trackride(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(dir.join(out).join(".trackride-output").is_file(), "{args:?}");
    }
}

#[test]
fn every_folder_trackride_makes_carries_its_marker() {
    let dir = scratch("out-every-marker");
    let runs: [&[&str]; 7] = [
        &["suspension"],
        &["frf", "--points", "20"],
        &["damper", "bench", "--freqs", "1", "--amplitudes", "10mm"],
        &["simulate", "--duration", "1s"],
        &[
            "sweep",
            "--speeds",
            "10km/h",
            "--duration",
            "1s",
            "--out",
            "a/b/sw",
        ],
        &["road", "--length", "10", "--out", "c/d/road.csv"],
        &["fmu", "--library", "lib.so", "--out", "e/f/v.fmu"],
    ];
    fs::write(dir.join("lib.so"), b"stand-in").unwrap();
    for args in runs {
        let o = trackride(&dir, args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    }
    for folder in [
        "trackride-out",
        "trackride-out/suspension",
        "trackride-out/frf",
        "trackride-out/damper-bench",
        "a",
        "a/b",
        "a/b/sw",
        "c",
        "c/d",
        "e",
        "e/f",
    ] {
        assert!(
            dir.join(folder).join(".trackride-output").is_file(),
            "{folder}: {:?}",
            names(&dir.join(folder))
        );
    }
    // simulate replaced trackride-out/ and kept the other commands' folders in it.
    assert!(dir.join("trackride-out/suspension/suspension.csv").is_file());
    assert!(dir.join("trackride-out/frf/frf.csv").is_file());
    assert!(dir.join("trackride-out/damper-bench/peaks.csv").is_file());
    let o = trackride(&dir, &["simulate", "--duration", "1s", "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("trackride-out/frf/frf.csv").is_file());
    assert!(!dir.join("trackride-out/report.html").exists());
}

/// A tmpfs of `size` mounted at `dir`, unmounted when dropped.
struct SmallFs(std::path::PathBuf);

impl SmallFs {
    fn mount(dir: &std::path::Path, size: &str) -> Option<SmallFs> {
        fs::create_dir_all(dir).unwrap();
        let o = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .output()
            .ok()?;
        if o.status.success() {
            Some(SmallFs(dir.to_path_buf()))
        } else {
            // Printed for whoever reads the test log: the test then checks nothing.
            let _ = std::io::Write::write_fmt(
                &mut std::io::stderr(),
                format_args!(
                    "skipped: cannot mount a {size} tmpfs at {} ({})\n",
                    dir.display(),
                    String::from_utf8_lossy(&o.stderr).trim()
                ),
            );
            None
        }
    }
}

impl Drop for SmallFs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_run_that_fits_a_small_file_system_is_accepted_and_one_that_does_not_is_refused() {
    let dir = scratch("out-small-fs");
    let Some(_fs) = SmallFs::mount(&dir.join("small"), "1m") else {
        return;
    };
    // About 93 kB of output on 1 MiB: it fits.
    let o = trackride(&dir, &["simulate", "--duration", "1s", "--out", "small/out"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("small/out/report.html").is_file());
    let o = trackride(
        &dir,
        &["simulate", "--duration", "3s", "--no-plots", "--out", "small/b"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = trackride(&dir, &["road", "--length", "100", "--out", "small/road.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = trackride(
        &dir,
        &[
            "sweep",
            "--speeds",
            "10,20km/h",
            "--duration",
            "1s",
            "--out",
            "small/sw",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // 60 s (about 5.6 MB) does not: refused with the figure and the stated margin, and
    // nothing is left behind.
    let before = names(&dir.join("small"));
    let o = trackride(
        &dir,
        &[
            "simulate",
            "--duration",
            "60s",
            "--no-plots",
            "--out",
            "small/big",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("timeseries.csv")
            && err.contains("free")
            && err.contains("5 %")
            && err.contains("64 KiB"),
        "{err}"
    );
    assert_eq!(names(&dir.join("small")), before);
    let o = trackride(
        &dir,
        &[
            "road",
            "--length",
            "20000",
            "--dx",
            "0.001",
            "--out",
            "small/long.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(names(&dir.join("small")), before);
}

#[test]
fn the_wrote_line_names_only_what_was_written() {
    let dir = scratch("out-wrote");
    for (args, written, absent) in [
        (
            vec!["simulate", "--duration", "1s", "--no-plots", "--out", "a"],
            vec!["timeseries.csv", "summary.json"],
            vec!["svg", "report.html"],
        ),
        (
            vec![
                "simulate",
                "--duration",
                "1s",
                "--no-plots",
                "--road",
                "sine",
                "--out",
                "b",
            ],
            vec!["timeseries.csv", "summary.json"],
            vec!["svg", "report.html"],
        ),
        (
            vec!["simulate", "--duration", "1s", "--out", "c"],
            vec![
                "timeseries.csv",
                "summary.json",
                "report.html",
                "hull_response.svg",
            ],
            vec![],
        ),
    ] {
        let o = trackride(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        let out = crate::stdout(&o);
        let wrote = out
            .lines()
            .find(|l| l.starts_with("wrote "))
            .unwrap_or_else(|| panic!("{args:?}: {out}"));
        let folder = dir.join(args[args.len() - 1]);
        for file in written {
            assert!(wrote.contains(file), "{args:?}: {wrote}");
            assert!(folder.join(file).is_file(), "{args:?}: {file}");
        }
        for text in absent {
            assert!(!wrote.contains(text), "{args:?}: {wrote}");
        }
        // Every file named is there.
        let listed = wrote
            .split_once('(')
            .map(|(_, r)| r.trim_end_matches(')'))
            .unwrap_or("");
        for name in listed.split(", ") {
            assert!(folder.join(name).exists(), "{args:?}: {name} listed but absent");
        }
    }
}
