#!/usr/bin/env python3
"""Fit ``magyq calibrate mag`` to the raw magnetometer of tyrex trials and compare the result
with the OS-calibrated field of the same trials.

    python3 tools/mag_calib_check.py TRIAL.csv.gz [...] [--binary target/release/magyq]
                                     [--min-coverage 0]

Each trial is a tyrex merged CSV (``t_s``, ``mag_x..z`` OS-calibrated, ``mag_raw_x..z`` raw,
µT). The raw columns are mapped with ``--input-map`` and fitted with ``--json -``; then
S (m_raw − h) is compared with ``mag_*`` row by row: RMS of the vector difference, of the
norm difference, and the mean norms. Only the OS's hard iron is expected to match exactly:
an OS may also rescale or filter its calibrated field. Needs numpy; not part of the test
command.
"""
import argparse
import gzip
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

MAP = """[input.csv]
time = { column = "t_s", unit = "s" }
mag = { columns = ["mag_raw_x", "mag_raw_y", "mag_raw_z"], unit = "uT" }
"""


def read_columns(path, names):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        lines = [line for line in f if not line.startswith("#")]
    header = lines[0].strip().split(",")
    idx = [header.index(n) for n in names]
    rows = [line.strip().split(",") for line in lines[1:]]
    return np.array([[float(r[i]) for i in idx] for r in rows])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trials", nargs="+")
    ap.add_argument("--binary", default="target/release/magyq")
    ap.add_argument("--min-coverage", default="0")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        map_path = os.path.join(tmp, "raw_mag.toml")
        with open(map_path, "w") as f:
            f.write(MAP)
        print("| trial | used | coverage % | residual µT | F µT | ‖h‖ µT | RMS ‖Δm‖ µT | RMS Δ‖m‖ µT | mean ‖m_os‖ µT |")
        print("|---|---|---|---|---|---|---|---|---|")
        for trial in args.trials:
            name = os.path.basename(trial).removesuffix(".csv.gz")
            out = subprocess.run(
                [args.binary, "calibrate", "mag", "--input", trial, "--input-map", map_path,
                 "--min-coverage", args.min_coverage, "--json", "-"],
                capture_output=True, text=True)
            if out.returncode != 0:
                print(f"| {name} | refused: {out.stderr.strip()} |||||||")
                continue
            fit = json.loads(out.stdout)
            h = np.array(fit["offset_ut"])
            s = np.array(fit["soft_iron"])  # rows
            data = read_columns(trial, ["mag_raw_x", "mag_raw_y", "mag_raw_z", "mag_x", "mag_y", "mag_z"])
            ok = np.all(np.isfinite(data), axis=1)
            raw, os_cal = data[ok, :3], data[ok, 3:]
            cal = (raw - h) @ s.T
            d = cal - os_cal
            rms_vec = np.sqrt(np.mean(np.sum(d * d, axis=1)))
            rms_norm = np.sqrt(np.mean((np.linalg.norm(cal, axis=1) - np.linalg.norm(os_cal, axis=1)) ** 2))
            print(f"| {name} | {fit['samples_used']} | {100 * fit['coverage']['fraction']:.0f} "
                  f"| {fit['residual_rms_ut']:.2f} | {fit['field_norm_ut']:.1f} | {np.linalg.norm(h):.1f} "
                  f"| {rms_vec:.2f} | {rms_norm:.2f} | {np.mean(np.linalg.norm(os_cal, axis=1)):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
