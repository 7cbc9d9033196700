"""Per-sample overhead of the batch call over the Rust filter's own time, with VQF beside it.

    python3 python/bench/bench_batch.py [--preset mekf_robust] [--trial PATH] [--repeat 7]

The Rust filter time is `Result.filter_ns` of a timed run: the time inside the filter's steps,
as `magyq run` reports it. The call's cost is the wall time of `Filter.run` around it with
`timing=False` (no clock reads per sample), so the overhead is what the call adds: converting
the arrays, building the filter from its config, collecting the estimates and diagnostics,
handing them to numpy. Measured with all diagnostics (the default) and with none. The runs
alternate (timed, untimed, no diagnostics) so that a load change hits all three alike; each
figure is the minimum over `--repeat` rounds. VQF 2.1.2's `updateBatch` (PyPI `vqf`, if
installed) runs on the same arrays in the same process for reference. Build the wheel with the
release profile (`pip install ./python`) for meaningful numbers. Prints one line per
measurement and a JSON summary.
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
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    rec = magyq.read(args.trial)
    n = len(rec)
    f = magyq.Filter(args.preset)
    inside, wall, wall_bare = [], [], []
    for _ in range(args.repeat):
        inside.append(f.run(rec.t_s, rec.gyr, rec.acc, rec.mag).filter_ns)
        t0 = time.perf_counter_ns()
        f.run(rec.t_s, rec.gyr, rec.acc, rec.mag, timing=False)
        wall.append(time.perf_counter_ns() - t0)
        t0 = time.perf_counter_ns()
        f.run(rec.t_s, rec.gyr, rec.acc, rec.mag, timing=False, diagnostics=False)
        wall_bare.append(time.perf_counter_ns() - t0)
    inside, wall, wall_bare = min(inside), min(wall), min(wall_bare)
    overhead = (wall - inside) / inside
    overhead_bare = (wall_bare - inside) / inside
    d = len(f.diagnostic_names)
    print(f"{args.preset}: {n} samples; filter {inside / n:.0f} ns/sample; call with {d} "
          f"diagnostics {wall / n:.0f} ns/sample (overhead {100 * overhead:.1f} %); without "
          f"{wall_bare / n:.0f} ns/sample ({100 * overhead_bare:.1f} %)")
    summary = {
        "preset": args.preset,
        "trial": args.trial.name,
        "samples": n,
        "diagnostics": d,
        "filter_ns_per_sample": inside / n,
        "call_ns_per_sample": wall / n,
        "overhead_fraction": overhead,
        "call_no_diagnostics_ns_per_sample": wall_bare / n,
        "overhead_no_diagnostics_fraction": overhead_bare,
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
