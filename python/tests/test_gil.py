"""The GIL is released while a filter runs: 2 threads on 2 recordings take about the time of one."""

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
    # serialised by the GIL this would be ~2x one; released, ~1x (on a shared 2-core machine
    # leave room for the other load)
    assert two <= 1.6 * one, f"2 threads {two:.3f} s vs one run {one:.3f} s"
