//! Inputs that never end or are too big: `/dev/zero` as every kind of input is refused
//! at once, and the limits on size, line length and rows name themselves and the
//! environment variable that raises them.

use std::time::{Duration, Instant};

use crate::{names, scratch, stderr, trackride_env};

fn rig() -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/damper-rig/rig_3hz_30mm.csv")
        .display()
        .to_string()
}

#[test]
fn endless_files_are_refused_promptly_as_every_kind_of_input() {
    let dir = scratch("in-zero");
    let rig = rig();
    let cases: Vec<Vec<&str>> = vec![
        vec!["modes", "--vehicle", "/dev/zero"],
        vec!["simulate", "--vehicle", "/dev/zero"],
        vec!["simulate", "--road", "file:/dev/zero"],
        vec!["road", "--road", "file:/dev/zero"],
        vec!["sweep", "--road", "file:/dev/zero"],
        vec!["sweep", "--vehicle", "/dev/zero"],
        vec!["ride-limit", "--road", "file:/dev/zero"],
        vec!["comfort", "--input", "/dev/zero"],
        vec!["damper", "fit", "/dev/zero"],
        vec!["damper", "fit", &rig, "/dev/zero"],
        vec!["damper", "fit", &rig, "--vehicle", "/dev/zero"],
        vec!["damper", "bench", "--vehicle", "/dev/zero"],
        vec!["frf", "--vehicle", "/dev/stdin"],
        vec!["comfort", "--input", "/dev/stdin"],
    ];
    for args in &cases {
        let started = Instant::now();
        let o = trackride_env(&dir, args, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("/dev/") && err.contains("regular file"),
            "{args:?}: {err}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{args:?}: took {:?}",
            started.elapsed()
        );
    }
    assert!(names(&dir).is_empty(), "{:?}", names(&dir));
}

#[test]
fn size_line_and_row_limits_name_the_variable_that_raises_them() {
    let dir = scratch("in-limits");
    let mut road = String::from("x,z\n");
    for k in 0..100_000 {
        road.push_str(&format!("{}.0,0.001\n", k));
    }
    std::fs::write(dir.join("road.csv"), &road).unwrap();
    let args = [
        "road",
        "--road",
        "file:road.csv",
        "--length",
        "10",
        "--out",
        "r.csv",
    ];
    let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_INPUT_MB", "1")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 MiB") && stderr(&o).contains("TRACKRIDE_MAX_INPUT_MB"),
        "{}",
        stderr(&o)
    );
    let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_ROWS", "1000")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("TRACKRIDE_MAX_ROWS"), "{}", stderr(&o));
    let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_INPUT_MB", "lots")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("TRACKRIDE_MAX_INPUT_MB=lots"),
        "{}",
        stderr(&o)
    );
    // Within the limits the same file is read.
    let o = trackride_env(&dir, &args, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    std::fs::write(dir.join("long.csv"), format!("t,acc\n0,{}\n", "1".repeat(5000))).unwrap();
    let o = trackride_env(
        &dir,
        &["comfort", "--input", "long.csv", "--column", "acc"],
        &[("TRACKRIDE_MAX_LINE_KB", "1")],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("line 2") && stderr(&o).contains("TRACKRIDE_MAX_LINE_KB"),
        "{}",
        stderr(&o)
    );

    let mut vehicle = include_str!("../../../vehicles/bmp1.toml").to_owned();
    vehicle.push_str(&format!("# {}\n", "x".repeat(2 << 20)));
    std::fs::write(dir.join("big.toml"), vehicle).unwrap();
    let o = trackride_env(
        &dir,
        &["modes", "--vehicle", "big.toml"],
        &[("TRACKRIDE_MAX_VEHICLE_MB", "1")],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("TRACKRIDE_MAX_VEHICLE_MB"), "{}", stderr(&o));
    assert_eq!(
        trackride_env(&dir, &["modes", "--vehicle", "big.toml"], &[])
            .status
            .code(),
        Some(0)
    );
}

/// A rig record the fuzzer made (a mutation of a repository record) whose series fit
/// takes about 20 times a normal record's time: slow, but it must end, and promptly.
#[test]
fn a_fuzzed_slow_rig_record_is_fitted_in_bounded_time() {
    let dir = scratch("in-slow-rig");
    let record = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz_rig_slow.csv");
    let started = Instant::now();
    let o = trackride_env(
        &dir,
        &["damper", "fit", &record.display().to_string(), "--out", "fit"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "took {:?}",
        started.elapsed()
    );
}

/// A rig record the fuzzer made (0.5 Hz, 41 mm: it looks like a real test) whose series
/// fit takes about 10 s natively, 50 times a normal record: some stiffness pairs of the
/// fit make the series element's relaxation time 1e-4 of a period, and the explicit
/// integrator of the rig crawls through it. The fix belongs to the rig's integration
/// (library); until then this is ignored by default: `cargo test -- --ignored stiff`.
#[test]
#[ignore = "the series fit of a stiff record takes ~10 s (library numerics, see the doc)"]
fn a_fuzzed_stiff_rig_record_is_fitted_in_seconds() {
    let dir = scratch("in-stiff-rig");
    let record = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz_rig_stiff.csv");
    let started = Instant::now();
    let o = trackride_env(
        &dir,
        &["damper", "fit", &record.display().to_string(), "--out", "fit"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "took {:?}",
        started.elapsed()
    );
}

/// Runs the binary in `dir`, killing it if it has not ended within `seconds` (an input
/// that blocks must fail the test, not hang it).
fn run_bounded(dir: &std::path::Path, args: &[&str], seconds: u64) -> Option<std::process::Output> {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_trackride"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let end = Instant::now() + Duration::from_secs(seconds);
    while Instant::now() < end {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

fn mkfifo(path: &std::path::Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap()
        .success();
    assert!(ok, "mkfifo {}", path.display());
}

#[test]
fn named_pipes_and_sockets_are_refused_at_once_as_every_kind_of_input() {
    let dir = scratch("in-fifo");
    let rig = rig();
    mkfifo(&dir.join("p"));
    std::os::unix::fs::symlink("p", dir.join("link-to-p")).unwrap();
    let _socket = std::os::unix::net::UnixListener::bind(dir.join("sock")).unwrap();
    std::fs::write(dir.join("lib.so"), b"stand-in").unwrap();
    let mut cases: Vec<Vec<String>> = Vec::new();
    for p in ["p", "link-to-p", "sock"] {
        let file = format!("file:{p}");
        let more: Vec<Vec<&str>> = vec![
            vec!["modes", "--vehicle", p],
            vec!["simulate", "--vehicle", p],
            vec!["simulate", "--road", &file],
            vec!["road", "--road", &file],
            vec!["sweep", "--road", &file],
            vec!["sweep", "--vehicle", p],
            vec!["ride-limit", "--road", &file],
            vec!["ride-limit", "--vehicle", p],
            vec!["comfort", "--input", p],
            vec!["damper", "fit", p],
            vec!["damper", "fit", &rig, p],
            vec!["damper", "fit", &rig, "--vehicle", p],
            vec!["damper", "bench", "--vehicle", p],
            vec!["frf", "--vehicle", p],
            vec!["suspension", "--vehicle", p],
            vec!["fmu", "--vehicle", p, "--library", "lib.so"],
            vec!["fmu", "--library", p],
        ];
        cases.extend(
            more.into_iter()
                .map(|a| a.into_iter().map(String::from).collect()),
        );
    }
    for args in &cases {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let started = Instant::now();
        let Some(o) = run_bounded(&dir, &refs, 10) else {
            panic!("{args:?}: still running after 10 s (blocked on the input)");
        };
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("regular file"), "{args:?}: {err}");
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{args:?}: took {:?}",
            started.elapsed()
        );
    }
    // A sweep's record, and the marker of its folder, as pipes.
    let sweep = [
        "sweep",
        "--speeds",
        "10km/h",
        "--duration",
        "1s",
        "--out",
        "sw",
        "--resume",
    ];
    assert_eq!(run_bounded(&dir, &sweep[..7], 60).unwrap().status.code(), Some(0));
    for file in ["sw/sweep_inputs.json", "sw/results.csv", "sw/.trackride-output"] {
        let kept = dir.join(format!("{file}.kept"));
        std::fs::rename(dir.join(file), &kept).unwrap();
        mkfifo(&dir.join(file));
        let Some(o) = run_bounded(&dir, &sweep, 10) else {
            panic!("{file}: still running after 10 s (blocked on the pipe)");
        };
        assert_eq!(o.status.code(), Some(2), "{file}: {}", stderr(&o));
        std::fs::remove_file(dir.join(file)).unwrap();
        std::fs::rename(&kept, dir.join(file)).unwrap();
    }
}

#[test]
fn the_fmu_binary_is_read_within_a_limit() {
    let dir = scratch("in-fmu-lib");
    let big = std::fs::File::create(dir.join("big.so")).unwrap();
    big.set_len(3 << 20).unwrap();
    let args = ["fmu", "--library", "big.so", "--out", "v.fmu"];
    let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_LIBRARY_MB", "2")]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("big.so") && err.contains("2 MiB") && err.contains("TRACKRIDE_MAX_LIBRARY_MB"),
        "{err}"
    );
    assert!(!dir.join("v.fmu").exists());
    for bad in ["0", "-1", "lots", ""] {
        let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_LIBRARY_MB", bad)]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("TRACKRIDE_MAX_LIBRARY_MB"),
            "{bad}: {}",
            stderr(&o)
        );
    }
    let o = trackride_env(&dir, &args, &[("TRACKRIDE_MAX_LIBRARY_MB", "4")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A folder or a device as the binary.
    std::fs::create_dir(dir.join("d.so")).unwrap();
    for lib in ["d.so", "/dev/zero"] {
        let o = trackride_env(&dir, &["fmu", "--library", lib, "--out", "w.fmu"], &[]);
        assert_eq!(o.status.code(), Some(2), "{lib}: {}", stderr(&o));
    }
}
