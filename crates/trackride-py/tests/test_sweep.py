"""The sweep runs in parallel in Rust with the GIL released, and gives the same rows
whatever the thread count or the subset of cases run."""

import pickle
import threading
import time

import trackride as tr

KW = dict(
    speeds=[8 / 3.6, 16 / 3.6, 24 / 3.6],
    roads=["iso8608:class=D,seed=5", "random:seed=2"],
    vary={"shock_absorber.ratio": [0.7, 1.0, 1.3]},
    duration=4.0,
)


def test_the_gil_is_released_during_a_sweep():
    counts = []
    stop = threading.Event()

    def count():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 1000 == 0:
                counts.append((time.perf_counter(), n))

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    started = time.perf_counter()
    table = tr.sweep(**KW)
    ended = time.perf_counter()
    stop.set()
    t.join()
    assert len(table) == 18
    during = [n for (when, n) in counts if started < when < ended]
    # The counting thread went on throughout the sweep (a held GIL would freeze it).
    assert ended - started > 0.05
    assert len(during) >= 10, (len(during), ended - started)


def test_threads_and_subsets_give_the_same_rows():
    all_rows = tr.sweep(**KW).text_rows
    assert tr.sweep(**KW, threads=1).text_rows == all_rows
    plan = tr._plan(None, KW["speeds"], KW["roads"], KW["vary"], KW["duration"], 0.01, "auto", 1e-6, 1e-8, 0.0005)
    subset = [17, 3, 9]
    assert plan.run(subset, 2) == [all_rows[i] for i in subset]
    assert [r[0] for r in all_rows] == plan.ids
    # A pickled plan (as sent to a Dask worker) is planned again: the same rows.
    assert pickle.loads(pickle.dumps(plan)).run(subset, 1) == plan.run(subset, 1)


def test_case_order_and_ids_follow_the_cli():
    t = tr.sweep(speeds=[10 / 3.6, 20 / 3.6], roads=["flat"], vary={"shock_absorber.ratio": [0.8, 1.0]}, duration=1.0)
    assert list(t["case_id"]) == [
        "v=10km/h|road=flat|shock_absorber.ratio=0.8",
        "v=20km/h|road=flat|shock_absorber.ratio=0.8",
        "v=10km/h|road=flat|shock_absorber.ratio=1.0",
        "v=20km/h|road=flat|shock_absorber.ratio=1.0",
    ]
    assert list(t["speed_kmh"]) == [10.0, 20.0, 10.0, 20.0]
    df = t.to_pandas()
    assert df.shape == (4, len(t.columns))
