//! `trackride fmu`: a missing binary and an output through a symlink are bad input (exit
//! 2, one line naming what and how to fix it); otherwise a zip of the three entries.

use crate::{scratch, stderr, stdout, trackride};

#[test]
fn a_missing_binary_is_bad_input_that_says_how_to_build_it() {
    let dir = scratch("fmu-missing");
    let o = trackride(&dir, &["fmu", "--library", "nowhere/libtrackride_fmu.so"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("nowhere/libtrackride_fmu.so") && e.contains("cargo build --release"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(!dir.join("bmp1.fmu").exists());
}

#[test]
fn the_fmu_holds_the_description_the_binary_and_the_vehicle_and_never_follows_a_symlink() {
    let dir = scratch("fmu-zip");
    // Any file stands for the binary: the archive is what is checked here (the FMU's
    // own checks run its real binary under FMPy).
    std::fs::write(dir.join("lib.so"), b"\x7fELF stand-in").unwrap();
    let o = trackride(&dir, &["fmu", "--library", "lib.so", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(summary["fmi_version"], "2.0");
    assert_eq!(summary["inputs"], 9, "speed, 6 road heights, 2 damper commands");
    let zip = std::fs::read(dir.join("bmp1.fmu")).unwrap();
    assert_eq!(&zip[..4], b"PK\x03\x04");
    let text = String::from_utf8_lossy(&zip);
    for name in [
        "modelDescription.xml",
        "binaries/linux64/trackride.so",
        "resources/vehicle.toml",
    ] {
        // Each name appears in its local header and in the central directory.
        assert_eq!(text.matches(name).count(), 2, "{name}");
    }
    std::os::unix::fs::symlink("elsewhere.fmu", dir.join("link.fmu")).unwrap();
    let o = trackride(&dir, &["fmu", "--library", "lib.so", "--out", "link.fmu"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    assert!(!dir.join("elsewhere.fmu").exists());
    // A vehicle file that is not valid names it.
    std::fs::write(dir.join("bad.toml"), "name = 'x'\n[hull]\nmass = -1\n").unwrap();
    let o = trackride(&dir, &["fmu", "--vehicle", "bad.toml", "--library", "lib.so"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.toml"), "{}", stderr(&o));
}
