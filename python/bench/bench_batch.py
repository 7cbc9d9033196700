"""Per-sample overhead of the batch call over the Rust filter's own time, with VQF beside it.

    python3 python/bench/bench_batch.py [--preset mekf_robust] [--trial PATH] [--repeat 5]

`Filter.run` times the filter's steps itself (`Result.filter_ns`, as `magyq run` reports
them); the overhead is what the call adds around them: converting the arrays, building the
filter from its config, the per-step clock reads, allocating and filling the output arrays.
VQF 2.1.2's `updateBatch` (PyPI `vqf`, if installed) runs on the same arrays in the same
process for reference. Build the wheel with the release profile (`pip install ./python`) for
meaningful numbers. Prints one line per measurement and a JSON summary.
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

import magyq

REPO = Path(__file__).resolve().parents[2]
DEFAULT_TRIAL = REPO / "tests" / "data" / "broad" / "29_disturbed_stationary_magnet_B.csv.gz"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="mekf_robust")
    ap.add_argument("--trial", type=Path, default=DEFAULT_TRIAL)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    rec = magyq.read(args.trial)
    n = len(rec)
    f = magyq.Filter(args.preset)
    runs = []
    for _ in range(args.repeat):
        t0 = time.perf_counter_ns()
        res = f.run(rec.t_s, rec.gyr, rec.acc, rec.mag)
        wall = time.perf_counter_ns() - t0
        runs.append((wall, res.filter_ns))
    wall, inside = min(runs, key=lambda r: r[0])
    overhead = (wall - inside) / inside
    print(f"{args.preset}: {n} samples, call {wall / n:.0f} ns/sample, filter {inside / n:.0f} "
          f"ns/sample, overhead {100 * overhead:.1f} %")
    summary = {
        "preset": args.preset,
        "trial": args.trial.name,
        "samples": n,
        "call_ns_per_sample": wall / n,
        "filter_ns_per_sample": inside / n,
        "overhead_fraction": overhead,
    }
    try:
        from vqf import VQF
    except ImportError:
        print("vqf not installed (pip install vqf): no reference")
    else:
        ts = float(np.median(np.diff(rec.t_s)))
        gyr = np.ascontiguousarray(rec.gyr)
        acc = np.ascontiguousarray(rec.acc)
        mag = np.ascontiguousarray(rec.mag)
        best = None
        for _ in range(args.repeat):
            v = VQF(ts)
            t0 = time.perf_counter_ns()
            v.updateBatch(gyr, acc, mag)
            dt = time.perf_counter_ns() - t0
            best = dt if best is None else min(best, dt)
        print(f"VQF updateBatch: {best / n:.0f} ns/sample")
        summary["vqf_update_batch_ns_per_sample"] = best / n
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
