"""The GIL is released while a filter runs: 2 threads on 2 recordings take about the time of one."""

import hashlib
import os
import threading
import time

import pytest

import magyq

from conftest import BROAD


def best_of(k, fn):
    best = float("inf")
    for _ in range(k):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def both_of(fn):
    threads = [threading.Thread(target=fn) for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs 2 cores")
def test_two_threads_take_about_the_time_of_one():
    recs = [magyq.read(BROAD / n) for n in ("01_undisturbed_slow_rotation_A.csv.gz",
                                             "29_disturbed_stationary_magnet_B.csv.gz")]
    f = magyq.Filter("mekf")  # one Filter shared by both threads

    def run(r):
        f.run(r.t_s, r.gyr, r.acc, r.mag)

    one = max(best_of(3, lambda r=r: run(r)) for r in recs)

    def both():
        threads = [threading.Thread(target=run, args=(r,)) for r in recs]
        for th in threads:
            th.start()
        for th in threads:
            th.join()

    two = best_of(3, both)
    if two > 1.6 * one:
        # is there a second free core at all? hashlib releases the GIL on large buffers
        data = os.urandom(1 << 20) * 64
        h_one = best_of(3, lambda: hashlib.sha256(data).digest())
        h_two = best_of(3, lambda: both_of(lambda: hashlib.sha256(data).digest()))
        if h_two > 1.6 * h_one:
            pytest.skip(f"no second free core: a GIL-free control took {h_two / h_one:.2f}x")
    # serialised by the GIL this would be ~2x one; released, ~1x (on a shared 2-core machine
    # leave room for the other load)
    assert two <= 1.6 * one, f"2 threads {two:.3f} s vs one run {one:.3f} s"


def test_python_threads_run_while_a_filter_runs():
    """Independent of free cores: the main thread keeps executing Python during a run."""
    rec = magyq.read(BROAD / "01_undisturbed_slow_rotation_A.csv.gz")
    f = magyq.Filter("mekf")
    done = threading.Event()

    def run():
        f.run(rec.t_s, rec.gyr, rec.acc, rec.mag)
        done.set()

    th = threading.Thread(target=run)
    th.start()
    n = 0
    while not done.is_set():
        n += 1
    th.join()
    # with the GIL held for the run the loop could not advance while it lasts
    assert n > 10_000, n
