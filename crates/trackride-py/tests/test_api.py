"""The Python API: vehicles, roads, results and their errors. Bad input raises
ValueError with the library's message and never takes the interpreter down."""

import copy
import pickle
import subprocess
import sys

import numpy as np
import pytest

import trackride as tr


def test_vehicle_keys_read_back_and_edit():
    v = tr.Vehicle.bmp1()
    assert v.name == "BMP-1" and v.wheel_count == 6
    assert v.get("shock_absorber.ratio") == 1.0
    assert v.get("road_wheels.x") == [1.6, 0.9, 0.2, -0.5, -1.2, -1.9]
    assert v.get("shock_absorber.wheels") == [1, 6]
    v.set("shock_absorber.ratio", 0.8)
    assert v.get("shock_absorber.ratio") == 0.8
    v.set("shock_absorber.wheels", np.array([1, 2, 5, 6]))
    assert v.get("shock_absorber.wheels") == [1, 2, 5, 6]
    v.set_all({"shock_absorber.model": "linear", "shock_absorber.coefficient": 9000.0})
    assert v.get("shock_absorber.model") == "linear"
    assert v.get("shock_absorber.coefficient") == 9000.0
    assert v != tr.Vehicle.bmp1()


def test_vehicle_from_toml_text_path_and_overrides(tmp_path):
    path = tmp_path / "v.toml"
    path.write_text(tr.BMP1_SEED_TOML)
    for source in (str(path), path, tr.BMP1_SEED_TOML):
        assert tr.Vehicle.from_toml(source) == tr.Vehicle.bmp1_seed()
    v = tr.Vehicle.from_toml(path, ["shock_absorber.ratio=0.7"])
    assert v.get("shock_absorber.ratio") == 0.7
    assert tr.Vehicle.bmp1().with_overrides(["hull.mass=5000"]).get("hull.mass") == 5000.0


def test_vehicles_pickle_and_copy_bit_for_bit():
    v = tr.Vehicle.bmp1()
    v.set("torsion_bar.diameter", 0.0381234567891234)
    for w in (pickle.loads(pickle.dumps(v)), copy.deepcopy(v), v.copy(), tr.Vehicle.from_toml(v.to_toml())):
        assert w == v
        assert w.get("torsion_bar.diameter") == 0.0381234567891234
    w = pickle.loads(pickle.dumps(v))
    assert (w.source, w.overrides) == ("bmp1", ["torsion_bar.diameter=0.0381234567891234"])


@pytest.mark.parametrize(
    "key, value, words",
    [
        ("shock_absorber.ratoi", 1.0, "did you mean `shock_absorber.ratio`"),
        ("shock_absorber.ratio", -1.0, "shock_absorber.ratio = -1"),
        ("shock_absorber.ratio", float("nan"), "finite"),
        ("shock_absorber.ratio", "soft", "shock_absorber.ratio"),
        ("hull.mass", True, "expected a number"),
        ("hull.mass", {"a": 1}, "expected a number"),
        ("road_wheels.x", [1.0, 2.0], "road_wheels.x"),
        ("road_wheels.x", [1.0, float("nan")], "road_wheels.x"),
        ("shock_absorber.coefficient", 9000.0, "coefficient"),
    ],
)
def test_bad_vehicle_edits_raise_value_error_and_change_nothing(key, value, words):
    v = tr.Vehicle.bmp1()
    with pytest.raises(ValueError, match=None) as e:
        v.set(key, value)
    assert words in str(e.value)
    assert v == tr.Vehicle.bmp1()


def test_bad_vehicle_files_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="TOML syntax"):
        tr.Vehicle.from_toml("name = \n[hull")
    with pytest.raises(ValueError, match="hull.mass"):
        tr.Vehicle.from_toml(tr.BMP1_TOML.replace("mass = 5500.0", "mass = -5.0"))
    with pytest.raises(ValueError):
        tr.Vehicle.from_toml(tr.BMP1_TOML, ["nonsense"])
    with pytest.raises(ValueError):
        tr.Vehicle.from_toml(42)


def test_roads_heights_and_points():
    sine = tr.Road("sine:amplitude=0.1,wavelength=6")
    assert sine.spec == "sine:amplitude=0.1,wavelength=6"
    x = np.array([-1.0, 1.5, 3.0, 4.5])
    # DESIGN §1.3: z = A·sin(2πX/λ), flat before X = 0.
    assert np.allclose(sine.height(x), [0.0, 0.1, 0.0, -0.1], atol=1e-15)
    road = tr.Road.from_points(np.array([0.0, 10.0, 20.0]), np.array([0.0, 0.1, 0.0]))
    assert np.allclose(road.height(np.array([-5.0, 5.0, 15.0, 30.0])), [0.0, 0.05, 0.05, 0.0])
    assert road.spec == "file:points"
    for r in (sine, road, tr.Road("iso8608:class=C,seed=3")):
        assert pickle.loads(pickle.dumps(r)) == r
    assert tr.Road("random").with_seed(7).spec.startswith("random:rho=0.45,sigma=0.01732,seed=7")
    assert tr.Road("random").is_stochastic and not sine.is_stochastic


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: tr.Road("bogus"), "one of flat, sine"),
        (lambda: tr.Road("sine:amplitude=x"), "road.sine.amplitude"),
        (lambda: tr.Road("sine:wavelength=0.01"), "wavelength"),
        (lambda: tr.Road("iso8608:class=Z"), "class"),
        (lambda: tr.Road("file:/nonexistent/road.csv"), "cannot read"),
        (lambda: tr.Road.from_points(np.array([0.0, np.nan]), np.array([0.0, 1.0])), "x[1] = NaN"),
        (lambda: tr.Road.from_points(np.array([0.0, 1.0]), np.array([0.0, np.inf])), "z[1]"),
        (lambda: tr.Road.from_points(np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])), "x has 2 points and z 3"),
        (lambda: tr.Road.from_points(np.array([1.0, 0.0]), np.array([0.0, 1.0])), "road.file.x"),
        (lambda: tr.Road.from_points(np.array([0.0]), np.array([0.0])), "at least 2 points"),
    ],
)
def test_bad_roads_raise_value_error(make, words):
    with pytest.raises(ValueError) as e:
        make()
    assert words in str(e.value)


def test_simulate_columns_summary_and_pandas():
    r = tr.simulate(tr.Vehicle.bmp1(), "bump:height=0.05", speed=5.0, duration=3.0, dt_out=0.02)
    assert len(r) == 151
    assert r.columns[:9] == ["t", "x", "z_hull", "pitch", "vz_hull", "vpitch", "acc_hull", "acc_pitch", "acc_seat"]
    assert r.columns[-1] == "track_tension"
    assert r["t"].dtype == np.float64 and r["t"].flags["C_CONTIGUOUS"]
    # x is the distance travelled v·t; the run starts at rest in equilibrium.
    assert np.allclose(r["x"], 5.0 * r["t"], rtol=1e-12)
    assert r["z_hull"][0] == 0.0
    assert r.summary["samples"] == 151 and r.summary["speed_m_s"] == 5.0
    assert r.comfort["a_w"] > 0
    df = r.to_pandas()
    assert list(df.columns) == r.columns and len(df) == 151


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"speed": -1.0}, "speed"),
        ({"speed": float("nan")}, "speed"),
        ({"speed": "fast"}, "speed"),
        ({"duration": 0.0}, "duration"),
        ({"dt_out": 5.0, "duration": 1.0}, "dt_out"),
        ({"solver": "euler"}, "dopri5"),
        ({"rtol": -1.0}, "rtol"),
        ({"road": 3}, "road"),
        ({"vehicle": "bmp1"}, "vehicle"),
    ],
)
def test_bad_run_settings_raise_value_error(kwargs, words):
    with pytest.raises(ValueError) as e:
        tr.simulate(**{"duration": 1.0, **kwargs})
    assert words in str(e.value)


def test_integrate_timed_gives_the_runs_samples_and_refuses_bad_settings():
    # The integration alone (the benchmarks' timing) samples the states that simulate
    # samples, to the bit, with no more right-hand sides than the run and its statistics.
    v, road = tr.Vehicle.bmp1_seed(), tr.Road("sine:amplitude=0.03,wavelength=6")
    run = tr.simulate(v, road, duration=2.0, solver="dopri5", rtol=1e-7, atol=1e-9)
    times, t, z, pitch, rhs = tr._trackride._integrate_timed(v, road, 20 / 3.6, 2.0, 0.01, "dopri5", 1e-7, 1e-9, 2)
    assert len(times) == 2 and all(s > 0 for s in times)
    assert np.array_equal(t, np.arange(201) * 0.01)
    assert np.array_equal(z, run["z_hull"]) and np.array_equal(pitch, run["pitch"])
    assert 0 < rhs <= run.summary["solver_stats"]["rhs_evaluations"]
    with pytest.raises(ValueError, match="repeats"):
        tr._trackride._integrate_timed(v, road, 20 / 3.6, 2.0, 0.01, "dopri5", 1e-7, 1e-9, 0)
    with pytest.raises(ValueError, match="solver"):
        tr._trackride._integrate_timed(v, road, 20 / 3.6, 2.0, 0.01, "euler", 1e-7, 1e-9, 1)


def test_a_failed_run_raises_simulation_error():
    # A 1 m step throws the seed's hull beyond the model's physical bounds: a failed
    # run (the library's Diverged), not bad input.
    with pytest.raises(tr.SimulationError, match="diverged at t = ") as e:
        tr.simulate(tr.Vehicle.bmp1_seed(), "step:height=1.0", solver="rk4", dt=0.0009, duration=1.0)
    assert isinstance(e.value, RuntimeError) and not isinstance(e.value, ValueError)


def test_nan_arrays_and_wrong_lengths_in_the_analysis_functions():
    with pytest.raises(ValueError, match=r"acc\[1\]"):
        tr.comfort(np.array([0.0, np.nan, 1.0]), 0.01)
    with pytest.raises(ValueError, match="1-D"):
        tr.comfort(np.zeros((3, 3)), 0.01)
    with pytest.raises(ValueError):
        tr.comfort(np.zeros(100), -0.01)
    with pytest.raises(ValueError, match="weighting"):
        tr.comfort(np.zeros(100), 0.01, "Wz")
    with pytest.raises(ValueError, match="frequencies"):
        tr.frf(frequencies=[1.0, np.nan])
    with pytest.raises(ValueError, match="f_min"):
        tr.frf(f_min=10.0, f_max=1.0)
    with pytest.raises(ValueError, match="rig.amplitude"):
        tr.damper_bench(amplitudes=[0.0])
    t = np.linspace(0, 1, 100)
    with pytest.raises(ValueError, match="samples"):
        tr.damper_fit([(t, np.sin(t), np.ones(99))])
    with pytest.raises(ValueError, match="displacement"):
        tr.damper_fit([(t, np.full(100, np.nan), t)])
    with pytest.raises(ValueError, match="at least one record"):
        tr.damper_fit([])
    with pytest.raises(ValueError, match="min_speed"):
        tr.ride_limit(min_speed=10.0, max_speed=5.0)
    with pytest.raises(ValueError, match="from 1 to 20"):
        tr.ride_limit(interior_speeds=21)


def test_bad_sweeps_are_refused_before_any_case_runs():
    for kwargs, words in [
        ({"vary": {"shock_absorber.ratoi": [1.0]}}, "did you mean"),
        ({"vary": {"shock_absorber.ratio": [0.8, -1.0]}}, "shock_absorber.ratio = -1.0"),
        ({"vary": {"shock_absorber.ratio": [0.8, 0.8]}}, "each value once"),
        ({"vary": {"shock_absorber.ratio": 0.8}}, "list of values"),
        ({"speeds": [5.0, 5.0]}, "each speed once"),
        ({"speeds": [-5.0]}, "speed"),
        ({"roads": ["sine", "sine:amplitude=0.1"]}, "each road once"),
        ({"roads": ["nope"]}, "one of flat"),
    ]:
        with pytest.raises(ValueError) as e:
            tr.sweep(**{"speeds": [5.0], "roads": ["flat"], "duration": 1.0, **kwargs})
        assert words in str(e.value), (kwargs, str(e.value))


def test_sweep_failures_go_to_the_status_column():
    v = tr.Vehicle.bmp1_seed()
    t = tr.sweep(v, speeds=[5.0], roads=["step:height=0.2"], vary={"road_wheels.tire_stiffness": [1.5e6, 1e9]},
                 duration=2.0, rtol=1e-14, atol=1e-16)
    assert t["status"][0] == "ok" or "step size" in t["status"][0]
    assert t["status"][1] != "ok" and np.isnan(t["a_w"][1])


def test_bad_input_never_crashes_the_interpreter():
    # Every refusal above in a fresh interpreter: it must exit normally.
    code = (
        "import numpy as np, trackride as tr\n"
        "bad = [lambda: tr.Road.from_points(np.array([0.0, np.nan]), np.array([0.0, 1.0])),\n"
        "       lambda: tr.simulate(speed=float('inf')), lambda: tr.Vehicle.bmp1().set('x', None),\n"
        "       lambda: tr.comfort(np.array([], dtype=float), 0.01), lambda: tr.damper_fit([(1, 2, 3)]),\n"
        "       lambda: tr.Road.from_points(np.array(['a']), np.array([1.0])),\n"
        "       lambda: tr.sweep(speeds=[], roads=['flat'])]\n"
        "n = 0\n"
        "for f in bad:\n"
        "    try: f()\n"
        "    except (ValueError, TypeError): n += 1\n"
        "print(n)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "7"


def test_help_reads_well():
    for f in (tr.simulate, tr.sweep, tr.frf, tr.ride_limit, tr.damper_fit):
        assert "[m/s]" in f.__doc__ or "[Hz]" in f.__doc__ or "[N" in f.__doc__, f.__name__
    assert "spec" in tr.Road.__doc__ and "TOML" in tr.Vehicle.__doc__
    assert tr.Vehicle.set.__doc__ and tr.Road.from_points.__doc__
