"""The FMU against FMPy's validator, against `trackride simulate` of the same case, a
closed-form static offset, and itself at other communication steps.

Run by `.ci/run` (pytest, in target/ci-venv) after `cargo build --release --workspace`.
TRACKRIDE_BIN names the trackride executable (default target/release/trackride).
"""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[3]
BIN = Path(os.environ.get("TRACKRIDE_BIN", ROOT / "target" / "release" / "trackride"))
HERE = Path(__file__).resolve().parent

SINE = "sine:amplitude=0.02,wavelength=6"  # the seed's sine road at 20 mm
SPEED = 20 / 3.6  # m/s
TIGHT = {"solver.rtol": 1e-10, "solver.atol": 1e-12}


def trackride(*args, cwd):
    return subprocess.run([str(BIN), *args], cwd=cwd, check=True, capture_output=True, text=True)


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu")


@pytest.fixture(scope="session")
def bmp1_fmu(work):
    trackride("fmu", "--vehicle", "bmp1", "--out", "bmp1.fmu", cwd=work)
    return str(work / "bmp1.fmu")


def simulate_csv(work, name, duration, dt_out, road=SINE, solver=()):
    out = work / name
    trackride(
        "simulate", "--road", road, "--speed", "20km/h", "--duration", f"{duration}s",
        "--dt-out", str(dt_out), "--rtol", "1e-10", "--atol", "1e-12", "--no-plots",
        *solver, "--out", str(out), cwd=work,
    )
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


def deviation(fmu_result, reference, names=("z_hull", "pitch")):
    """Largest |FMU − reference| of each column over its range (peak-to-peak)."""
    out = {}
    for n in names:
        ref = reference[n]
        assert len(fmu_result[n]) == len(ref)
        out[n] = float(np.max(np.abs(fmu_result[n] - ref)) / (ref.max() - ref.min()))
    return out


def test_fmpy_validation_finds_no_problems(bmp1_fmu):
    assert validate_fmu(bmp1_fmu) == []


def test_road_heights_as_inputs_agree_with_simulate(work, bmp1_fmu):
    # The simulation's road under each wheel (its road_i columns, after the radial
    # contact's filter) is fed to road_height_i as a table that FMPy interpolates
    # linearly and hands over with its slope (set_input_derivatives): the FMU sees the
    # piecewise-linear interpolant of the samples. Its error against the sine is
    # (ωh)²/12 of the amplitude on average, 1.8e-7 at h = 0.25 ms and ω = 2π·v/6 m.
    h, duration = 0.00025, 4.0
    ref = simulate_csv(work, "sim-inputs", duration, h)
    n = 6
    names = [f"road_height_{i}" for i in range(1, n + 1)]
    # Every input in the table: FMPy 0.3's buffer of input derivatives holds 9 values,
    # and this FMU has 9 inputs (speed, 6 road heights, 2 damper commands).
    commands = ["damper_command_1", "damper_command_6"]
    dtype = [("time", np.float64)] + [(k, np.float64) for k in names + commands + ["speed"]]
    signals = np.zeros(len(ref["t"]), dtype=dtype)
    # A node asked for exactly is taken as the end of the segment before it (its slope
    # too): the table runs a nanosecond early so that each step gets the slope of the
    # segment it spans.
    signals["time"] = ref["t"] - 1e-9
    for i, k in enumerate(names, start=1):
        signals[k] = ref[f"road_{i}"]
    signals["speed"] = SPEED
    res = simulate_fmu(
        bmp1_fmu, stop_time=duration, output_interval=h, input=signals,
        set_input_derivatives=True, start_values=TIGHT, output=["z_hull", "pitch"],
    )
    assert np.allclose(res["time"], ref["t"], atol=1e-9)
    dev = deviation(res, ref)
    print("road inputs: deviation / range", dev)
    assert dev["z_hull"] < 1e-6 and dev["pitch"] < 1e-6, dev


def test_internal_road_agrees_with_simulate(work, bmp1_fmu):
    duration, h = 6.0, 0.01
    ref = simulate_csv(work, "sim-internal", duration, h)
    res = simulate_fmu(
        bmp1_fmu, stop_time=duration, output_interval=h,
        start_values={**TIGHT, "road.spec": SINE},
        output=["z_hull", "pitch", "acc_seat", "susp_defl_1", "tire_force_6"],
    )
    dev = deviation(res, ref, ("z_hull", "pitch", "acc_seat", "susp_defl_1", "tire_force_6"))
    print("internal road: deviation / range", dev)
    assert all(d < 1e-6 for d in dev.values()), dev


@pytest.mark.parametrize(
    "solver, bound",
    [
        # The adaptive pair at the tight tolerances, as the default's agreement above.
        ({"solver": "dop853"}, 1e-6),
        # RK4 on the same 0.5 ms grid from t = 0: the FMU's communication points (every
        # 20th step) fall on it, so both take the same steps and agree to round-off
        # (measured 1e-12 of the range).
        ({"solver": "rk4", "solver.dt": 0.0005}, 1e-9),
    ],
    ids=["dop853", "rk4"],
)
def test_the_solver_parameter_agrees_with_simulate_by_the_same_method(work, bmp1_fmu, solver, bound):
    duration, h = 6.0, 0.01
    flags = ["--solver", solver["solver"]]
    if "solver.dt" in solver:
        flags += ["--dt", str(solver["solver.dt"])]
    ref = simulate_csv(work, f"sim-{solver['solver']}", duration, h, solver=flags)
    res = simulate_fmu(
        bmp1_fmu, stop_time=duration, output_interval=h,
        start_values={**TIGHT, "road.spec": SINE, **solver},
        output=["z_hull", "pitch", "acc_seat"],
    )
    dev = deviation(res, ref, ("z_hull", "pitch", "acc_seat"))
    print(f"{solver}: deviation / range", dev)
    assert all(d < bound for d in dev.values()), dev


def test_an_unknown_solver_fails_initialisation_cleanly(bmp1_fmu, capfd):
    # FMPy's own logger prints what the FMU logs (a logger of the test's would outlive
    # the instance that a failed initialisation leaves behind).
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(bmp1_fmu, stop_time=0.1, start_values={"solver": "euler"})
    logged = capfd.readouterr()
    # The library's message, naming the parameter and the value, as an error.
    assert "[ERROR] fmi2ExitInitializationMode: solver = euler: " in logged.out + logged.err, logged


@pytest.mark.parametrize("h", [0.01, 0.1])
def test_a_grid_road_under_point_contact_agrees_with_simulate(work, h):
    # The seed's random road met by point contacts: its slope jumps at every grid node
    # under every wheel, breakpoints the FMU computes from the distance travelled.
    text = (ROOT / "vehicles" / "bmp1.toml").read_text().replace('contact = "radial"', 'contact = "point"')
    (work / "point.toml").write_text(text)
    trackride("fmu", "--vehicle", "point.toml", "--out", "point.fmu", cwd=work)
    road, duration = "random:rho=0.45,sigma=0.01732,seed=1,dx=0.02", 4.0
    out = work / f"sim-point-{h}"
    trackride("simulate", "--vehicle", "point.toml", "--road", road, "--speed", "20km/h",
              "--duration", f"{duration}s", "--dt-out", str(h), "--rtol", "1e-10", "--atol", "1e-12",
              "--no-plots", "--out", str(out), cwd=work)
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    ref = {n: data[:, i] for i, n in enumerate(rows[0])}
    res = simulate_fmu(str(work / "point.fmu"), stop_time=duration, output_interval=h,
                       start_values={**TIGHT, "road.spec": road}, output=["z_hull", "pitch"])
    dev = deviation(res, ref)
    print(f"point contact, random road, h = {h} s: deviation / range", dev)
    assert dev["z_hull"] < 1e-6 and dev["pitch"] < 1e-6, dev


def test_a_constant_damper_command_gives_the_closed_form_static_offset(work):
    # Two damped stations symmetric about the CG on linear springs of rate k: a rebound
    # command F pulls each hull point down and its wheel up by ratio·F, the springs take
    # it, so the hull sinks ratio·F/k and the wheels stay (the tyres carry the weight).
    trackride("fmu", "--vehicle", str(HERE / "two_stations.toml"), "--out", "two.fmu", cwd=work)
    force, k, ratio = 800.0, 2.0e5, 0.8
    res = simulate_fmu(
        str(work / "two.fmu"), stop_time=30.0, output_interval=0.1,
        start_values={**TIGHT, "speed": 0.0, "damper_command_1": force, "damper_command_2": force},
        output=["z_hull", "pitch", "z_wheel_1", "z_wheel_2", "damper_force_1"],
    )
    expected = -ratio * force / k
    last = res[-1]
    print("static offset", last["z_hull"], "closed form", expected)
    assert abs(last["z_hull"] - expected) < 1e-6 * abs(expected)
    assert abs(last["pitch"]) < 1e-9
    assert abs(last["z_wheel_1"]) < 1e-6 * abs(expected)
    # At rest the damper's own force is zero: what is left is the command.
    assert abs(last["damper_force_1"] - force) < 1e-6 * force


def test_communication_steps_of_1_10_and_100_ms_agree(bmp1_fmu):
    # The same run on the internal road at three communication steps, compared every
    # 100 ms. Each call fits its last step to its end, so the results differ by the
    # integration error (rtol 1e-8 here), not by rounding alone.
    tol = {"solver.rtol": 1e-8, "solver.atol": 1e-10}
    results = {}
    for h in (0.001, 0.01, 0.1):
        res = simulate_fmu(
            bmp1_fmu, stop_time=6.0, output_interval=h,
            start_values={**tol, "road.spec": SINE}, output=["z_hull", "pitch", "a_w_seat"],
        )
        every = int(round(0.1 / h))
        results[h] = res[::every]
    base = results[0.001]
    for h in (0.01, 0.1):
        assert np.allclose(results[h]["time"], base["time"])
        dev = deviation(results[h], base, ("z_hull", "pitch"))
        aw = abs(results[h]["a_w_seat"][-1] - base["a_w_seat"][-1]) / base["a_w_seat"][-1]
        print(f"h = {h} s against 1 ms: deviation / range {dev}, a_w {aw:.2e}")
        assert dev["z_hull"] < 1e-6 and dev["pitch"] < 1e-6, (h, dev)
        # The comfort figures sample the dense output on a fixed 500 Hz grid.
        assert aw < 1e-6, (h, aw)


def test_get_and_set_fmu_state_roll_back_bit_for_bit(bmp1_fmu, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(bmp1_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(bmp1_fmu, unzipdir=str(tmp_path / "x"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setString([vr["road.spec"]], [SINE])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, h = 0.0, 0.01
    for _ in range(100):
        fmu.doStep(t, h)
        t += h
    saved = fmu.getFMUstate()
    t_saved = t
    outs = [vr["z_hull"], vr["pitch"], vr["a_w_seat"]]
    first = []
    for _ in range(50):
        fmu.doStep(t, h)
        t += h
        first.append(fmu.getReal(outs))
    fmu.setFMUstate(saved)
    t = t_saved
    again = []
    for _ in range(50):
        fmu.doStep(t, h)
        t += h
        again.append(fmu.getReal(outs))
    fmu.freeFMUstate(saved)
    assert first == again
    fmu.terminate()
    fmu.freeInstance()
