"""A magyq preset and VQF on one BROAD trial: heading error over time for both.

    pip install ./python vqf matplotlib
    python3 examples/python/compare_with_vqf.py [--preset mekf_robust] [--trial PATH] [--out heading.png]

Both run on the same arrays read by `magyq.read`; both are scored by `magyq.broad_errors`
against the trial's motion-capture truth (magnetic-north ENU) on its movement samples, as
`magyq compare` scores them. VQF 2.1.2 runs with its defaults, online (`updateBatch`); its 9D
quaternion is already in the truth's ENU frame.
"""

import argparse
from pathlib import Path

import numpy as np

import magyq

REPO = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="mekf_robust")
    ap.add_argument("--trial", type=Path,
                    default=REPO / "tests/data/broad/29_disturbed_stationary_magnet_B.csv.gz")
    ap.add_argument("--out", type=Path, default=Path("heading_error_vs_vqf.png"))
    args = ap.parse_args()

    from vqf import VQF
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec = magyq.read(args.trial)
    res = magyq.Filter(args.preset).run(rec.t_s, rec.gyr, rec.acc, rec.mag)
    ours = magyq.broad_errors(res.quat, rec.truth, rec.scored, frame=res.frame,
                              ref_frame=rec.truth_frame)

    ts = float(np.median(np.diff(rec.t_s)))
    out = VQF(ts).updateBatch(np.ascontiguousarray(rec.gyr), np.ascontiguousarray(rec.acc),
                              np.ascontiguousarray(rec.mag))
    vqf = magyq.broad_errors(out["quat9D"], rec.truth, rec.scored, frame="enu",
                             ref_frame=rec.truth_frame)

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for name, e in ((f"magyq {args.preset}", ours), ("VQF 2.1.2 (defaults)", vqf)):
        label = f"{name}: heading RMSE {e['heading_rmse_deg']:.2f}°"
        ax.plot(rec.t_s, e["heading_deg"], lw=0.8, label=label)
        print(f"{name}: total / heading / inclination RMSE {e['total_rmse_deg']:.2f} / "
              f"{e['heading_rmse_deg']:.2f} / {e['inclination_rmse_deg']:.2f}° over "
              f"{e['n_scored']} movement samples")
    ax.set_xlabel("time, s")
    ax.set_ylabel("heading error, °")
    ax.set_title(f"BROAD {args.trial.name.split('.')[0]} (movement samples)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"plot: {args.out}")


if __name__ == "__main__":
    main()
