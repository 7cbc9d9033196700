#!/usr/bin/env python3
"""PDR on the simulated 1.5 km walk (docs/pdr.md): step count, distance and final position error
for every shipped attitude config, with {a, b} of Eq 47 calibrated on a different walk of the
same walker (configs/scenarios/walk_pdr_calibration.toml).

    python3 tools/pdr/sim_walk_table.py --magyq target/release/magyq [--work DIR]

Needs numpy. Writes the simulated CSVs and the PDR outputs into --work (default: a temporary
folder) and prints a markdown table.
"""
import argparse, pathlib, re, subprocess, tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def sh(*args):
    subprocess.run([str(a) for a in args], check=True, capture_output=True, text=True)


def truth(csv):
    # magyq-sim CSV: t_s … pos_n_m (14), pos_e_m (15) … step (20)
    a = np.genfromtxt(csv, delimiter=",", skip_header=2, usecols=(14, 15, 20))
    pos = a[:, :2]
    return int(a[:, 2].sum()), float(np.sum(np.hypot(*np.diff(pos, axis=0).T))), pos[-1] - pos[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--magyq", required=True)
    ap.add_argument("--work")
    args = ap.parse_args()
    work = pathlib.Path(args.work or tempfile.mkdtemp(prefix="magyq-pdr-"))
    work.mkdir(parents=True, exist_ok=True)
    m = args.magyq
    cal, walk = work / "calibration.csv", work / "walk_1500m.csv"
    sh(m, "simulate", "--scenario", ROOT / "configs/scenarios/walk_pdr_calibration.toml", "--output", cal, "--quiet")
    sh(m, "simulate", "--scenario", ROOT / "configs/scenarios/walk_1500m.toml", "--output", walk, "--quiet")
    frag = work / "step_length.toml"
    sh(m, "pdr", "calibrate", "--config", ROOT / "configs/pdr/steps_only.toml",
       "--speed", f"{cal}=1.3", "--fit", "a,b", "--output", frag, "--quiet")
    fit = {k: re.search(rf"^{k} = (.*)$", frag.read_text(), re.M).group(1) for k in "abc"}
    n_true, d_true, end = truth(walk)
    print(f"calibrated on {cal.name}: a = {float(fit['a']):.4f} s, b = {float(fit['b']):.4f}, c = {fit['c']}")
    print(f"walk_1500m truth: {n_true} steps, {d_true:.1f} m\n")
    print("| heading config | steps | step error % | distance m | distance error % | final position error m | % of distance |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    base = (ROOT / "configs/pdr/mekf_robust.toml").read_text()
    for cfg in sorted((ROOT / "configs").glob("*.toml")):
        text = base.replace('filter = "../mekf_robust.toml"', f'filter = "{cfg.as_posix()}"')
        text = text.replace('name = "mekf_robust"', f'name = "{cfg.stem}"')
        for k, v in fit.items():
            text = re.sub(rf"^{k} = .*$", f"{k} = {v}", text, flags=re.M)
        p = work / f"pdr_{cfg.stem}.toml"
        p.write_text(text)
        steps = work / f"steps_{cfg.stem}.csv"
        sh(m, "pdr", "--config", p, "--input", walk, "--output", work / f"track_{cfg.stem}.csv",
           "--steps-output", steps, "--quiet")
        a = np.genfromtxt(steps, delimiter=",", skip_header=2)
        d = a[:, 2].sum()
        err = float(np.hypot(a[-1, 4] - end[0], a[-1, 5] - end[1]))
        print(f"| {cfg.stem} | {len(a)} | {(len(a) - n_true) / n_true * 100:+.2f} | {d:.1f} | "
              f"{(d - d_true) / d_true * 100:+.2f} | {err:.1f} | {err / d_true * 100:.2f} |")


if __name__ == "__main__":
    main()
