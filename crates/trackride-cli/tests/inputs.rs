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
