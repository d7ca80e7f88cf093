//! The fmi2 C API called as a host calls it: bad use is fmi2Error with a message
//! through the logger, never a crash; a saved state rolls back bit for bit.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::Mutex;

use trackride_fmu::ffi::*;
use trackride_fmu::Interface;

/// Messages logged, with their status.
static LOG: Mutex<Vec<(c_int, String)>> = Mutex::new(Vec::new());

/// C hosts define the logger variadic; a Rust test cannot (C-variadic definitions are
/// unstable), and the FMU passes no variadic arguments, so on the System V ABIs this
/// five-argument function reads exactly what is passed.
extern "C" fn record(
    _env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _cat: *const c_char,
    msg: *const c_char,
) {
    let text = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .replace("%%", "%");
    LOG.lock().unwrap().push((status, text));
}

fn callbacks() -> fmi2CallbackFunctions {
    type Plain = extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);
    fmi2CallbackFunctions {
        logger: Some(unsafe { std::mem::transmute::<Plain, fmi2CallbackLogger>(record as Plain) }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

/// Serialises the tests (one log) and returns the messages logged by `f`.
fn logged(f: impl FnOnce()) -> Vec<(c_int, String)> {
    static SERIAL: Mutex<()> = Mutex::new(());
    let _g = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    LOG.lock().unwrap().clear();
    f();
    std::mem::take(&mut *LOG.lock().unwrap())
}

struct Fmu {
    resources: CString,
    guid: CString,
    iface: Interface,
}

fn fmu(name: &str) -> Fmu {
    let dir = std::env::temp_dir().join(format!("trackride-fmu-c-api-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(VEHICLE_RESOURCE), trackride::vehicle::BMP1_TOML).unwrap();
    let iface = Interface::new(trackride::vehicle::BMP1_TOML).unwrap();
    // A space in the path, escaped in the URI as hosts write it.
    let uri = format!("file://{}", dir.display()).replace(' ', "%20");
    Fmu {
        resources: CString::new(uri).unwrap(),
        guid: CString::new(iface.guid.clone()).unwrap(),
        iface,
    }
}

fn instantiate(f: &Fmu, cb: &fmi2CallbackFunctions) -> fmi2Component {
    unsafe { fmi2Instantiate(c"i".as_ptr(), 1, f.guid.as_ptr(), f.resources.as_ptr(), cb, 0, 0) }
}

fn vr(f: &Fmu, name: &str) -> u32 {
    f.iface.vr_of(name).unwrap()
}

fn expect_error(log: &[(c_int, String)], status: c_int, words: &str) {
    assert_eq!(status, FMI2_ERROR, "{log:?}");
    assert!(
        log.iter().any(|(s, m)| *s == FMI2_ERROR && m.contains(words)),
        "no error mentioning {words:?} in {log:?}"
    );
}

#[test]
fn instantiating_without_resources_or_with_another_guid_fails_with_a_message() {
    let f = fmu("inst");
    let cb = callbacks();
    let log = logged(|| {
        let c = unsafe { fmi2Instantiate(c"i".as_ptr(), 1, f.guid.as_ptr(), std::ptr::null(), &cb, 0, 0) };
        assert!(c.is_null());
    });
    assert!(log[0].1.contains("fmuResourceLocation is missing"), "{log:?}");
    let log = logged(|| {
        let c =
            unsafe { fmi2Instantiate(c"i".as_ptr(), 1, c"{x}".as_ptr(), f.resources.as_ptr(), &cb, 0, 0) };
        assert!(c.is_null());
    });
    assert!(log[0].1.contains("do not belong together"), "{log:?}");
    let log = logged(|| {
        let c =
            unsafe { fmi2Instantiate(c"i".as_ptr(), 0, f.guid.as_ptr(), f.resources.as_ptr(), &cb, 0, 0) };
        assert!(c.is_null());
    });
    assert!(log[0].1.contains("co-simulation only"), "{log:?}");
    let log = logged(|| {
        let c = instantiate(&f, &cb);
        assert!(!c.is_null());
        unsafe { fmi2FreeInstance(c) };
    });
    assert!(log.is_empty(), "{log:?}");
    // Null components are refused, not dereferenced.
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 0.01, 0) },
        FMI2_ERROR
    );
}

#[test]
fn bad_use_is_an_error_with_a_message() {
    let f = fmu("bad");
    let cb = callbacks();
    let c = instantiate(&f, &cb);
    let mass = vr(&f, "hull.mass");
    let speed = vr(&f, "speed");
    unsafe {
        let mut s = 0;
        let log = logged(|| s = fmi2SetReal(c, [99_999].as_ptr(), 1, [1.0].as_ptr()));
        expect_error(&log, s, "unknown value reference 99999");
        let log = logged(|| {
            let mut out = [0.0];
            s = fmi2GetReal(c, [99_999].as_ptr(), 1, out.as_mut_ptr())
        });
        expect_error(&log, s, "unknown value reference 99999");
        let log = logged(|| s = fmi2SetReal(c, [speed].as_ptr(), 1, [f64::NAN].as_ptr()));
        expect_error(&log, s, "speed = NaN: must be a finite number");
        let log = logged(|| s = fmi2SetReal(c, [speed].as_ptr(), 1, [-1.0].as_ptr()));
        expect_error(&log, s, "must be >= 0");
        let spec = vr(&f, "road.spec");
        let bad = c"sine:amplitude=oops";
        let log = logged(|| s = fmi2SetString(c, [spec].as_ptr(), 1, [bad.as_ptr()].as_ptr()));
        expect_error(&log, s, "road.spec");
        // An invalid vehicle parameter is refused when the model is built.
        assert_eq!(fmi2SetReal(c, [mass].as_ptr(), 1, [-5.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        let log = logged(|| s = fmi2ExitInitializationMode(c));
        expect_error(&log, s, "hull.mass");
        assert_eq!(fmi2SetReal(c, [mass].as_ptr(), 1, [5000.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let log = logged(|| s = fmi2SetReal(c, [mass].as_ptr(), 1, [6000.0].as_ptr()));
        expect_error(&log, s, "parameter hull.mass is fixed");
        let log = logged(|| s = fmi2DoStep(c, 0.0, -0.01, 0));
        expect_error(&log, s, "communicationStepSize -0.01 s: must be > 0");
        let log = logged(|| s = fmi2DoStep(c, 1.0, 0.01, 0));
        expect_error(&log, s, "is not the FMU's time 0 s");
        let log =
            logged(|| s = fmi2SetRealInputDerivatives(c, [speed].as_ptr(), 1, [1].as_ptr(), [0.5].as_ptr()));
        expect_error(&log, s, "the speed is held");
        let road = vr(&f, "road_height_1");
        let log =
            logged(|| s = fmi2SetRealInputDerivatives(c, [road].as_ptr(), 1, [2].as_ptr(), [0.5].as_ptr()));
        expect_error(&log, s, "only order 1");
        let log = logged(|| s = fmi2SetReal(c, [vr(&f, "z_hull")].as_ptr(), 1, [0.0].as_ptr()));
        expect_error(&log, s, "is an output");
        // None of it broke the instance.
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 0), FMI2_OK);
        fmi2FreeInstance(c);
        // The master's tolerance is the integrator's, and checked as such.
        let c = instantiate(&f, &cb);
        assert_eq!(fmi2SetupExperiment(c, 1, 0.5, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        let log = logged(|| s = fmi2ExitInitializationMode(c));
        expect_error(&log, s, "tolerance) = 0.5");
        fmi2FreeInstance(c);
    }
}

#[test]
fn extreme_parameters_are_an_error_at_initialisation_not_an_abort() {
    let f = fmu("extreme");
    let cb = callbacks();
    // 1e20 asked for 3 GB of radial springs and aborted the host; 1e17 ran for minutes.
    for (key, value, words) in [
        ("road_wheels.tire_stiffness", 1e20, "road_wheels.tire_stiffness"),
        ("road_wheels.tire_stiffness", 1e17, "road_wheels.tire_stiffness"),
        ("road_wheels.tire_stiffness", 1e11, "road_wheels.tire_stiffness"),
        ("road_wheels.tire_stiffness", 1e-300, "road_wheels.tire_stiffness"),
        ("road_wheels.mass", 1e-3, "road_wheels.mass"),
        ("hull.pitch_inertia", 1e300, "hull.pitch_inertia"),
        ("torsion_bar.shear_modulus", 1e30, "torsion_bar.shear_modulus"),
        ("track.tension", 1e7, "track.tension"),
    ] {
        let c = instantiate(&f, &cb);
        unsafe {
            assert_eq!(
                fmi2SetReal(c, [vr(&f, key)].as_ptr(), 1, [value].as_ptr()),
                FMI2_OK
            );
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            let mut s = 0;
            let log = logged(|| s = fmi2ExitInitializationMode(c));
            expect_error(&log, s, words);
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn a_saved_state_rolls_back_bit_for_bit() {
    let f = fmu("state");
    let cb = callbacks();
    let c = instantiate(&f, &cb);
    let outs = [vr(&f, "z_hull"), vr(&f, "pitch"), vr(&f, "a_w_seat"), vr(&f, "x")];
    let road = vr(&f, "road_height_1");
    let run = |from: usize, steps: usize| -> Vec<[f64; 4]> {
        (from..from + steps)
            .map(|k| unsafe {
                let t = k as f64 * 0.01;
                // A bump under the front wheel, set as an input at each step.
                let z = 0.05 * (t * 3.0).sin().max(0.0);
                assert_eq!(fmi2SetReal(c, [road].as_ptr(), 1, [z].as_ptr()), FMI2_OK);
                assert_eq!(fmi2DoStep(c, t, 0.01, 0), FMI2_OK);
                let mut v = [0.0; 4];
                assert_eq!(fmi2GetReal(c, outs.as_ptr(), 4, v.as_mut_ptr()), FMI2_OK);
                v
            })
            .collect()
    };
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 2.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        run(0, 50);
        let mut saved: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut saved), FMI2_OK);
        let first = run(50, 50);
        assert!(first.iter().any(|v| v[0].abs() > 1e-4), "the bump moves the hull");
        assert_eq!(fmi2SetFMUstate(c, saved), FMI2_OK);
        let again = run(50, 50);
        let bits = |r: &[[f64; 4]]| r.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&first), bits(&again));
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(c, 2, &mut t), FMI2_OK);
        assert!((t - 1.0).abs() < 1e-12, "{t}");
        assert_eq!(fmi2FreeFMUstate(c, &mut saved), FMI2_OK);
        assert!(saved.is_null());
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        // After a reset parameters may be set again.
        let mass = vr(&f, "hull.mass");
        assert_eq!(fmi2SetReal(c, [mass].as_ptr(), 1, [5000.0].as_ptr()), FMI2_OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn an_unknown_solver_fails_initialisation_with_the_librarys_message() {
    let f = fmu("solver");
    let cb = callbacks();
    let solver = vr(&f, "solver");
    // The library's words, so that the test follows its list of methods.
    let library = trackride::solver::SolverSettings::named("euler", 1e-6, 1e-8, 5e-4)
        .unwrap_err()
        .to_string();
    unsafe {
        let c = instantiate(&f, &cb);
        let mut name = [std::ptr::null::<c_char>()];
        assert_eq!(fmi2GetString(c, [solver].as_ptr(), 1, name.as_mut_ptr()), FMI2_OK);
        let default = trackride::solver::SolverSettings::default().method.name();
        assert_eq!(CStr::from_ptr(name[0]).to_str().unwrap(), default);
        let bad = c"euler";
        assert_eq!(
            fmi2SetString(c, [solver].as_ptr(), 1, [bad.as_ptr()].as_ptr()),
            FMI2_OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        let mut s = 0;
        let log = logged(|| s = fmi2ExitInitializationMode(c));
        expect_error(&log, s, &library);
        // A known name set in initialisation mode mends it.
        let good = c"dop853";
        assert_eq!(
            fmi2SetString(c, [solver].as_ptr(), 1, [good.as_ptr()].as_ptr()),
            FMI2_OK
        );
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 0), FMI2_OK);
        let log = logged(|| s = fmi2SetString(c, [solver].as_ptr(), 1, [good.as_ptr()].as_ptr()));
        expect_error(&log, s, "parameter solver is fixed");
        fmi2FreeInstance(c);
    }
}
