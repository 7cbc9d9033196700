#!/usr/bin/env python3
"""Score a filter on tyrex trials whose magnetometer is self-calibrated with ``magyq calibrate
mag`` from the raw ``mag_raw_*`` columns, beside the same filter on the OS-calibrated ``mag_*``.

    python3 tools/mag_selfcal_eval.py --binary target/release/magyq --tyrex DATASET_DIR \\
        --config configs/mekf_robust.toml --work WORK_DIR [--trials TEXT ...]

DATASET_DIR is the tyrex folder (``merged_100hz/``, ``trials.json``,
``calibration_gyro_bias.json``); WORK_DIR receives the maps, fits, estimates and the eval report.
Every input is mapped column by column (``--input-map``), with the iOS gyro bias of
``calibration_gyro_bias.json`` as ``[input.calibration.gyro]`` (what ``magyq eval`` subtracts),
so that only the magnetometer differs between the variants:

- ``os``: the OS-calibrated ``mag_*`` through the same map (sanity check: must equal the
  config's own ``eval`` score);
- ``trial``: ``calibrate mag`` on the trial's own raw readings (``--min-coverage``, default 0),
  F = the mean radius; a refused fit leaves the trial out of that column;
- ``trial_F``: as ``trial`` with ``--field-norm-ut`` = the trial's mean OS field norm;
- ``ar``: one fit per phone and user, on that pair's undisturbed AR trial (``NoDist_AR``; if
  refused, ``NoDist_Phoning``), applied to all trials of the pair: calibrate once, use always.

Then one ``magyq eval --dataset tyrex --configs CONFIG --reference-dir …`` scores the config on
the dataset's own columns and every variant's estimates with the same metric. Printed: per motion
type, NoDist/Dist and all trials, the mean error angle of the config, of each variant, and the
ratio variant / OS-calibrated on the same trials. Runs one magyq process at a time. Python 3
standard library only.
"""
import argparse
import csv
import gzip
import json
import math
import os
import re
import subprocess
import sys

MOTIONS = [("ar", "AR"), ("phoning", "Phoning"), ("texting", "Texting"),
           ("frontpocket", "FrontPocket"), ("backpocket", "BackPocket"),
           ("swinging", "Swinging"), ("runninghand", "RunningHand"),
           ("runningpocket", "RunningPocket")]
VARIANTS = ["os", "trial", "trial_F", "ar"]


def map_text(mag_cols, gyro_bias, mag_cal):
    lines = ["[input.csv]",
             'time = { column = "t_s", unit = "s" }',
             'gyro = { columns = ["gyr_x", "gyr_y", "gyr_z"], unit = "rad/s" }',
             'acc = { columns = ["acc_x", "acc_y", "acc_z"], unit = "m/s2" }',
             'mag = { columns = [%s], unit = "uT" }' % ", ".join('"%s"' % c for c in mag_cols)]
    if gyro_bias is not None:
        lines += ["", "[input.calibration.gyro]",
                  "bias_rad_s = [%s]" % ", ".join(repr(float(b)) for b in gyro_bias)]
    if mag_cal is not None:
        h, s = mag_cal
        lines += ["", "[input.calibration.mag]",
                  "offset_ut = [%s]" % ", ".join(repr(float(v)) for v in h),
                  "soft_iron = [%s]" % ", ".join(
                      "[%s]" % ", ".join(repr(float(v)) for v in row) for row in s)]
    return "\n".join(lines) + "\n"


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def mean_os_norm(path):
    total, n = 0.0, 0
    with gzip.open(path, "rt") as f:
        rows = csv.reader(line for line in f if not line.startswith("#"))
        header = next(rows)
        idx = [header.index(c) for c in ("mag_x", "mag_y", "mag_z")]
        for r in rows:
            v = [float(r[i]) for i in idx]
            if all(math.isfinite(x) for x in v):
                total += math.sqrt(sum(x * x for x in v))
                n += 1
    return total / n


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def fit(binary, rec, map_path, min_cov, field_norm=None):
    cmd = [binary, "calibrate", "mag", "--input", rec, "--input-map", map_path,
           "--min-coverage", str(min_cov), "--json", "-"]
    if field_norm is not None:
        cmd += ["--field-norm-ut", "%.4f" % field_norm]
    out = run(cmd)
    if out.returncode != 0:
        msg = out.stderr.strip().splitlines()
        msg = msg[-1] if msg else "exit %d" % out.returncode
        return None, msg.split("magnetometer: ", 1)[-1]
    return json.loads(out.stdout), None


def fmt(x):
    return "–" if x is None else "%.2f" % x


def mean(xs):
    return sum(xs) / len(xs) if xs else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", required=True)
    ap.add_argument("--tyrex", required=True, help="dataset folder")
    ap.add_argument("--config", required=True, help="filter config (TOML)")
    ap.add_argument("--work", required=True, help="output folder")
    ap.add_argument("--min-coverage", default="0")
    ap.add_argument("--trials", action="append", default=[],
                    help="only trials whose name contains this text (repeatable)")
    args = ap.parse_args()

    work = os.path.abspath(args.work)
    for sub in ["maps", "fits", "configs"] + ["est_" + v for v in VARIANTS]:
        os.makedirs(os.path.join(work, sub), exist_ok=True)
    with open(os.path.join(args.tyrex, "trials.json")) as f:
        trials = json.load(f)
    with open(os.path.join(args.tyrex, "calibration_gyro_bias.json")) as f:
        sessions = json.load(f)
    merged = os.path.join(args.tyrex, "merged_100hz")
    names = sorted(n for n in trials if os.path.exists(os.path.join(merged, n + ".csv.gz")))
    if args.trials:
        names = [n for n in names if any(t in n for t in args.trials)]
    rec = {n: os.path.join(merged, n + ".csv.gz") for n in names}

    def gyro_bias(n):
        t = trials[n]
        if t["device"].startswith("iPhone") and t.get("calibration_session"):
            return sessions[t["calibration_session"]]["mean_rad_s"]
        return None

    # Config copies named by variant (the estimate header's filter= names the eval column).
    with open(args.config) as f:
        cfg_text = f.read()
    base_name = re.search(r'^name\s*=\s*"([^"]*)"', cfg_text, re.M).group(1)
    cfgs = {}
    for v in VARIANTS:
        cfgs[v] = os.path.join(work, "configs", "%s.toml" % v)
        write(cfgs[v], re.sub(r'^name\s*=\s*"[^"]*"', 'name = "selfcal_%s"' % v, cfg_text,
                              count=1, flags=re.M))

    raw = ["mag_raw_x", "mag_raw_y", "mag_raw_z"]
    fit_map = os.path.join(work, "maps", "fit_raw.toml")
    write(fit_map, map_text(raw, None, None))

    # Fits.
    fits = {"trial": {}, "trial_F": {}, "ar": {}}
    refused = {"trial": {}, "trial_F": {}, "ar": {}}
    info = {}
    for n in names:
        f_os = mean_os_norm(rec[n])
        j, err = fit(args.binary, rec[n], fit_map, args.min_coverage)
        jf, errf = fit(args.binary, rec[n], fit_map, args.min_coverage, f_os)
        info[n] = {"os_norm_ut": f_os}
        for v, jj, ee in (("trial", j, err), ("trial_F", jf, errf)):
            if jj is None:
                refused[v][n] = ee
            else:
                fits[v][n] = jj
                info[n][v] = {k: jj[k] for k in ("offset_ut", "soft_iron", "field_norm_ut",
                                                 "residual_rms_ut", "coverage")}
    pairs = sorted({(n.split("_")[0], trials[n]["device"]) for n in names})
    pair_fit = {}
    for user, dev in pairs:
        for motion in ("AR", "Phoning"):
            src = "%s_%s_NoDist_%s" % (user, dev, motion)
            path = os.path.join(merged, src + ".csv.gz")
            if not os.path.exists(path):
                continue
            j, err = fit(args.binary, path, fit_map, args.min_coverage)
            if j is not None:
                pair_fit[(user, dev)] = (src, j)
                break
            refused["ar"][src] = err
    for n in names:
        key = (n.split("_")[0], trials[n]["device"])
        if key in pair_fit:
            fits["ar"][n] = pair_fit[key][1]
    with open(os.path.join(work, "fits", "fits.json"), "w") as f:
        json.dump({"per_trial": info, "refused": refused,
                   "per_pair": {"%s_%s" % k: {"source": s, "offset_ut": j["offset_ut"],
                                              "soft_iron": j["soft_iron"],
                                              "field_norm_ut": j["field_norm_ut"],
                                              "residual_rms_ut": j["residual_rms_ut"],
                                              "coverage": j["coverage"]["fraction"]}
                                for k, (s, j) in pair_fit.items()}}, f, indent=1)

    # Runs, one at a time.
    failed_runs = []
    for v in VARIANTS:
        for n in names:
            if v == "os":
                text = map_text(["mag_x", "mag_y", "mag_z"], gyro_bias(n), None)
            elif n in fits[v]:
                j = fits[v][n]
                text = map_text(raw, gyro_bias(n), (j["offset_ut"], j["soft_iron"]))
            else:
                continue
            mp = os.path.join(work, "maps", "%s__%s.toml" % (v, n))
            write(mp, text)
            out = run([args.binary, "run", "--config", cfgs[v], "--input", rec[n],
                       "--input-map", mp, "--output",
                       os.path.join(work, "est_" + v, n + ".csv"), "--quiet"])
            if out.returncode != 0:
                failed_runs.append((v, n, out.stderr.strip()[-300:]))

    # One eval: the config on the dataset's own columns, every variant as a reference column.
    report = os.path.join(work, "eval.json")
    cmd = [args.binary, "eval", "--dataset", "tyrex", "--path", args.tyrex,
           "--configs", args.config, "--out", os.path.join(work, "eval"), "--json", report,
           "--quiet"]
    for t in args.trials:
        cmd += ["--trials", t]
    for v in VARIANTS:
        cmd += ["--reference-dir", os.path.join(work, "est_" + v)]
    run(cmd)  # exit 1 when a variant lacks a trial (refused fit): that is expected
    with open(report) as f:
        ev = json.load(f)
    score = {}  # (column, trial) -> mean angle
    for r in ev["recordings"]:
        for rr in r["runs"]:
            t = (rr.get("stats") or {}).get("tyrex")
            if t and t.get("mean_angle_deg") is not None:
                score[(rr["config"], r["name"])] = t["mean_angle_deg"]
    cols = [base_name] + ["selfcal_" + v for v in VARIANTS]

    groups = [(label, [n for n in names if trials[n]["motion"] == m]) for m, label in MOTIONS]
    groups += [("NoDist", [n for n in names if not trials[n]["magnetic_perturbations"]]),
               ("Dist", [n for n in names if trials[n]["magnetic_perturbations"]]),
               ("all", names)]
    for dev in sorted({trials[n]["device"] for n in names}):
        for pert, flag in (("NoDist", False), ("Dist", True)):
            groups.append(("%s %s" % (dev, pert), [n for n in names if trials[n]["device"] == dev
                                                   and trials[n]["magnetic_perturbations"] == flag]))

    print("config %s; mean error angle (°), tyrex metric; ratio = self-calibrated / "
          "OS-calibrated on the same trials\n" % base_name)
    print("| group | OS-calibrated (n) | OS via map | trial fit (n) | ratio | trial fit, F = OS norm | "
          "ratio | AR fit per phone+user (n) | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for label, members in groups:
        os_all = [score[(base_name, n)] for n in members if (base_name, n) in score]
        row = ["%s | %s (%d)" % (label, fmt(mean(os_all)), len(os_all))]
        mapped = [score[("selfcal_os", n)] for n in members if ("selfcal_os", n) in score]
        row.append(fmt(mean(mapped)))
        for v in ("trial", "trial_F", "ar"):
            c = "selfcal_" + v
            both = [n for n in members if (c, n) in score and (base_name, n) in score]
            s = mean([score[(c, n)] for n in both])
            o = mean([score[(base_name, n)] for n in both])
            ratio = None if s is None or not o else s / o
            n_txt = " (%d)" % len(both) if v != "trial_F" else ""
            row.append("%s%s | %s" % (fmt(s), n_txt, fmt(ratio)))
        print("| " + " | ".join(row) + " |")

    diff = [abs(score[("selfcal_os", n)] - score[(base_name, n)]) for n in names
            if ("selfcal_os", n) in score and (base_name, n) in score]
    print("\nsanity check (OS columns through the map vs eval's own reader): %d trials, "
          "largest |difference| %.3g°" % (len(diff), max(diff) if diff else float("nan")))
    print("\nper phone+user fits (source trial, F µT, residual µT, coverage):")
    for (user, dev), (src, j) in sorted(pair_fit.items()):
        print("  %s_%s: %s, F %.1f, residual %.2f, coverage %.0f %%" % (
            user, dev, src, j["field_norm_ut"], j["residual_rms_ut"],
            100 * j["coverage"]["fraction"]))
    for v in ("trial", "ar"):
        if refused[v]:
            print("\nrefused fits (%s): %d" % (v, len(refused[v])))
            for n, e in sorted(refused[v].items()):
                print("  %s: %s" % (n, e))
    if failed_runs:
        print("\nfailed runs:")
        for v, n, e in failed_runs:
            print("  %s %s: %s" % (v, n, e))
    with open(os.path.join(work, "scores.json"), "w") as f:
        json.dump({"%s|%s" % k: s for k, s in score.items()}, f, indent=0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
