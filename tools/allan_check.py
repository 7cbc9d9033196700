#!/usr/bin/env python3
"""Cross-check of ``magyq allan`` against ``allantools`` (PyPI) on the same record.

    python3 tools/allan_check.py RECORDING [--binary target/release/magyq] [--max-tau-s 100]

Runs ``magyq allan --json -`` on RECORDING (a magyq-sim CSV, e.g. from ``magyq simulate``),
reads the same samples with Python, computes ``allantools.oadev`` (overlapping Allan
deviation, ``data_type="freq"``) at the same averaging times τ = m·τ₀ for every axis, and
prints the largest relative difference per sensor. Exits 1 when any exceeds 1e-9.
Needs ``pip install allantools numpy``; not part of the test command.
"""
import argparse
import csv
import gzip
import json
import subprocess
import sys

import allantools
import numpy as np

COLUMNS = {
    "gyro": ("gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"),
    "acc": ("acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"),
    "mag": ("mag_x_ut", "mag_y_ut", "mag_z_ut"),
}


def read_sim_csv(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        first = f.readline()
        if "magyq-sim" not in first:
            sys.exit(f"{path}: not a magyq-sim CSV (first line {first.strip()!r})")
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    data = {s: np.array([[float(r[c]) for c in cols] for r in rows]) for s, cols in COLUMNS.items()}
    return t, data


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording")
    ap.add_argument("--binary", default="target/release/magyq")
    ap.add_argument("--max-tau-s", default="100")
    a = ap.parse_args()
    out = subprocess.run(
        [a.binary, "allan", "--input", a.recording, "--max-tau-s", a.max_tau_s, "--json", "-"],
        check=True, capture_output=True, text=True,
    ).stdout
    report = json.loads(out)
    t, data = read_sim_csv(a.recording)
    tau0 = float(np.median(np.diff(t)))
    worst_all = 0.0
    for axis in report["axes"]:
        sensor, k = axis["sensor"], "xyz".index(axis["axis"])
        y = data[sensor][:, k]
        ms = np.array([p["m"] for p in axis["curve"]])
        taus_out, adev, _, _ = allantools.oadev(y, rate=1.0 / tau0, data_type="freq", taus=ms * tau0)
        ours = {p["m"]: p["adev"] for p in axis["curve"]}
        worst = 0.0
        for tau, dev in zip(taus_out, adev):
            m = int(round(tau / tau0))
            if m in ours:
                worst = max(worst, abs(ours[m] - dev) / dev)
        worst_all = max(worst_all, worst)
        print(f"{sensor} {axis['axis']}: {len(ms)} τ from {ms[0] * tau0:g} to {ms[-1] * tau0:g} s, "
              f"largest relative difference {worst:.2e}")
    print(f"largest relative difference over all axes: {worst_all:.2e}")
    sys.exit(0 if worst_all <= 1e-9 else 1)


if __name__ == "__main__":
    main()
