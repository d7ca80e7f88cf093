"""The integrator on every function that integrates: `solver`, `rtol`, `atol`, `dt` read
by the library as the CLI's `--solver` reads them, two methods agreeing within what
their tolerance allows, and the same bits as the CLI for the same method."""

import csv
import json
import pickle

import numpy as np
import pytest

import trackride as tr

SINE = "sine:amplitude=0.02,wavelength=6"


def _sweep(**kw):
    return tr.sweep(speeds=[10 / 3.6, 20 / 3.6], roads=[SINE], duration=3.0, **kw)


def _library_message(name):
    """The library's refusal of a solver name, as `simulate` raises it."""
    with pytest.raises(ValueError) as e:
        tr.simulate(duration=0.1, solver=name)
    return str(e.value)


@pytest.mark.parametrize(
    "call",
    [
        lambda s: _sweep(solver=s),
        lambda s: tr.ride_limit(roads=[SINE], seeds=1, distance=40.0, solver=s),
        lambda s: tr.shock_limit(heights=[0.2], solver=s),
        lambda s: tr.SweepPlan(tr.Vehicle.bmp1(), [5.0], [tr.Road("flat")], [], 1.0, 0.01, 1e-6, 1e-8, s),
    ],
    ids=["sweep", "ride_limit", "shock_limit", "SweepPlan"],
)
def test_a_bad_solver_name_raises_the_librarys_error_naming_solver(call):
    message = _library_message("euler")
    assert "solver" in message and "euler" in message
    with pytest.raises(ValueError) as e:
        call("euler")
    assert str(e.value) == message


def test_a_sweep_by_two_methods_agrees_within_their_tolerance():
    # Both pairs hold the local error below rtol·|y| + atol; the figures of a 3 s run on a
    # smooth road stay within a hundred times that (the CLI's test measures 1.2·rtol).
    rtol = 1e-9
    a = _sweep(solver="dopri5", rtol=rtol, atol=1e-11)
    b = _sweep(solver="dop853", rtol=rtol, atol=1e-11)
    assert a.text_rows != b.text_rows  # two integrators ran
    for name in ["z_hull_rms", "pitch_rms", "acc_seat_rms", "a_w", "absorbed_power"]:
        x, y = a[name], b[name]
        assert (x > 0).all(), name
        assert np.all(np.abs(x - y) <= 1e2 * rtol * np.abs(x)), (name, x, y)


def test_ride_and_shock_limits_by_two_methods_agree_within_their_tolerance():
    # The power at a fixed speed moves with the runs' error (about rtol relative); the
    # bisected obstacle-limited speed is resolved to 0.05 km/h whatever the method.
    a = tr.ride_limit(roads=["iso8608:class=D"], seeds=1, distance=100.0, solver="dopri5")
    b = tr.ride_limit(roads=["iso8608:class=D"], seeds=1, distance=100.0, solver="dop853")
    assert a["speed_kmh"][0] == b["speed_kmh"][0]
    p, q = a["absorbed_power_w"][0], b["absorbed_power_w"][0]
    assert p > 0 and abs(p - q) <= 1e2 * 1e-6 * p, (p, q)
    s = tr.shock_limit(heights=[0.2], solver="dopri5")
    t = tr.shock_limit(heights=[0.2], solver="dop853")
    assert abs(s["speed_kmh"][0] - t["speed_kmh"][0]) <= 0.05
    assert abs(s["peak_up_g"][0] - t["peak_up_g"][0]) <= 1e-3 * s["peak_up_g"][0]


def test_the_plan_records_the_method_that_runs_and_keeps_it_when_pickled():
    road = [tr.Road("flat")]
    auto = tr.SweepPlan(tr.Vehicle.bmp1(), [5.0], road, [], 1.0, 0.01, 1e-6, 1e-8)
    assert auto.solver["requested"] == "auto" and auto.solver["rtol"] == 1e-6
    # A plan's cases may ride roads of several kinds, each of which auto resolves by its
    # own smoothness: the plan records auto itself; a method by name records that method.
    assert auto.solver == {"method": "auto", "requested": "auto", "rtol": 1e-6, "atol": 1e-8}
    named = tr.SweepPlan(tr.Vehicle.bmp1(), [5.0], road, [], 1.0, 0.01, 1e-4, 1e-8, "tsit5")
    assert (named.solver["method"], named.solver["requested"]) == ("tsit5", "tsit5")
    rk4 = tr.SweepPlan(tr.Vehicle.bmp1(), [5.0], road, [], 1.0, 0.01, 1e-6, 1e-8, "rk4", 0.0004)
    assert rk4.solver == {"method": "rk4", "dt": 0.0004}
    again = pickle.loads(pickle.dumps(rk4))
    assert again.solver == rk4.solver and again.run() == rk4.run()


def test_sweep_matches_the_cli_for_the_same_solver(run_cli, tmp_path):
    out = tmp_path / "sweep"
    run_cli("sweep", "--speeds", "10,20km/h", "--road", SINE, "--duration", "3s",
            "--solver", "dop853", "--rtol", "1e-7", "--out", str(out))
    with open(out / "results.csv", newline="") as f:
        cli_rows = list(csv.reader(f))
    table = _sweep(solver="dop853", rtol=1e-7)
    assert table.header == cli_rows[0]
    assert sorted(table.text_rows) == sorted(cli_rows[1:])
    summary = json.loads((out / "summary.json").read_text())
    plan = tr.SweepPlan(tr.Vehicle.bmp1(), [10 / 3.6], [tr.Road(SINE)], [], 3.0, 0.01, 1e-7, 1e-8, "dop853")
    assert summary["solver"] == plan.solver


def test_ride_limit_matches_the_cli_for_the_same_solver(run_cli, tmp_path):
    cli = json.loads(run_cli("ride-limit", "--road", "iso8608:class=E", "--seeds", "1", "--distance", "40m",
                             "--solver", "tsit5", "--json", "--out", str(tmp_path / "rl")))
    assert cli["solver"]["method"] == "tsit5"
    t = tr.ride_limit(roads=["iso8608:class=E"], seeds=1, distance=40.0, solver="tsit5")
    for key in ("speed_kmh", "absorbed_power_w", "evaluations", "limited_by"):
        assert t[key][0] == cli["results"][0][key], key


def test_shock_limit_matches_the_cli_for_the_same_solver(run_cli, tmp_path):
    cli = json.loads(run_cli("shock-limit", "--heights", "0.2m", "--solver", "rk4", "--dt", "0.0004",
                             "--json", "--out", str(tmp_path / "sl")))
    assert cli["solver"] == {"method": "rk4", "dt": 0.0004}
    t = tr.shock_limit(heights=[0.2], solver="rk4", dt=0.0004)
    row = cli["results"][0]
    assert t["speed_kmh"][0] == row["limit_speed_kmh"]
    assert t["peak_up_g"][0] == row["at_limit"]["peak_up_g"]
    assert list(t["scan_peak_up_g"][0]) == [p["peak_up_g"] for p in row["scanned"]]
