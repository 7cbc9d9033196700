#!/usr/bin/env python3
"""K-fold cross-validation of a discrete parameter selection (dev script, not used by the tests).

Reproduces how a preset's values were picked -- a small grid over a few keys, scored on the
recordings -- under cross-validation: for each fold the grid point with the best training score is
chosen on the other folds' recordings and scored on the held-out fold. Prints in-sample (chosen on
all recordings), K-fold CV (held-out) and the per-recording table; writes JSON.

    python3 tools/cv_grid.py --base configs/mekf_robust.toml --grid tools/grids/mekf_robust.json \
        --broad ../shared/data/broad --tyrex ../shared/data/tyrex-attitude-smartphones \
        --broad-reference VQF_BROAD --tyrex-reference VQF_TYREX --folds 5 --seed 1 --out cv-out

(VQF_* = folders written by tools/peers/vqf_estimates.py; optional: a column of the same metric)

The grid file is JSON: {"key": [values...], ...}; every key must appear exactly once in the base
config as `key = value`. The objective is the mean BROAD total RMSE divided by --broad-scale plus
the mean tyrex error divided by --tyrex-scale (defaults: VQF 2.1.2's scores on the developer
trials, 2.38 and 10.13, so that both datasets weigh alike). Needs the release binary
(`cargo build --release`).
"""
import argparse, itertools, json, os, random, re, subprocess, sys

def grid_configs(base_text, grid, outdir):
    keys = sorted(grid)
    paths = []
    for i, values in enumerate(itertools.product(*(grid[k] for k in keys))):
        text = re.sub(r'^name = .*$', f'name = "g{i:04d}"', base_text, count=1, flags=re.M)
        for k, v in zip(keys, values):
            text, n = re.subn(rf'^({re.escape(k)}) = [^#\n]*', rf'\g<1> = {v} ', text, flags=re.M)
            if n != 1:
                sys.exit(f"grid key {k}: found {n} times in the base config (need exactly 1)")
        p = os.path.join(outdir, f"g{i:04d}.toml")
        with open(p, "w") as f:
            f.write(text)
        paths.append((f"g{i:04d}", dict(zip(keys, values)), p))
    return paths

# BROAD heading and inclination RMSE per config and recording (printed beside the total)
PARTS = {}

def scores(binary, cmd, configs, path, outdir, key, reference=None):
    """Per config, per recording: the dataset's score; and the reference column's, if any."""
    out = os.path.join(outdir, f"{key}.json")
    args = [binary] + cmd + ["--configs"] + [p for _, _, p in configs] + ["--quiet", "--json", out]
    if reference:
        args += ["--reference-dir", reference]
    subprocess.run(args, check=False)
    with open(out) as f:
        d = json.load(f)
    refs = {c["name"] for c in d["configs"] if c.get("reference")}
    table, ref_table = {}, {}
    for r in d["recordings"]:
        for run in r["runs"]:
            if run["config"] in refs:
                st = run.get("stats")
                v = (st["broad"]["total_rmse_deg"] if key == "broad" else st["tyrex"]["mean_angle_deg"]) if st else float("nan")
                ref_table[r["name"]] = v
                continue
            st = run.get("stats")
            if key == "broad":
                v = st["broad"]["total_rmse_deg"] if st else 90.0
            else:
                v = st["tyrex"]["mean_angle_deg"] if st else 180.0
            table.setdefault(run["config"], {})[r["name"]] = v
            if key == "broad" and st:
                b = st["broad"]
                PARTS.setdefault(run["config"], {})[r["name"]] = (b["heading_rmse_deg"], b["inclination_rmse_deg"])
    return table, ref_table

def folds_of(names, k, seed):
    names = sorted(names)
    random.Random(seed).shuffle(names)
    return {n: i % k for i, n in enumerate(names)}

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", required=True)
    ap.add_argument("--grid", required=True)
    ap.add_argument("--broad")
    ap.add_argument("--tyrex")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--tyrex-by-user", action="store_true",
                    help="tyrex folds are its users (leave one user out; --folds is set to the number of users)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--broad-scale", type=float, default=2.38)
    ap.add_argument("--tyrex-scale", type=float, default=10.13)
    ap.add_argument("--broad-reference", help="estimate CSVs of a peer (e.g. VQF) for BROAD: one more column")
    ap.add_argument("--tyrex-reference", help="the same for tyrex")
    ap.add_argument("--binary", default="target/release/magyq")
    ap.add_argument("--out", default="cv-out")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    with open(a.base) as f:
        base_text = f.read()
    with open(a.grid) as f:
        grid = json.load(f)
    configs = grid_configs(base_text, grid, a.out)
    data, refs = {}, {}
    if a.broad:
        data["broad"], refs["broad"] = scores(a.binary, ["eval", "--dataset", "broad", "--path", a.broad, "--out", os.path.join(a.out, "eval_broad")], configs, a.broad, a.out, "broad", a.broad_reference)
    if a.tyrex:
        data["tyrex"], refs["tyrex"] = scores(a.binary, ["eval", "--dataset", "tyrex", "--path", a.tyrex, "--out", os.path.join(a.out, "eval_tyrex")], configs, a.tyrex, a.out, "tyrex", a.tyrex_reference)
    scale = {"broad": a.broad_scale, "tyrex": a.tyrex_scale}
    if a.tyrex_by_user and "tyrex" in data:
        users = sorted({n.split("_")[0] for n in next(iter(data["tyrex"].values()))})
        a.folds = len(users)
    folds = {ds: folds_of(next(iter(t.values())).keys(), a.folds, a.seed) for ds, t in data.items()}
    if a.tyrex_by_user and "tyrex" in data:
        folds["tyrex"] = {n: users.index(n.split("_")[0]) for n in folds["tyrex"]}
        print(f"tyrex folds by user: {dict(enumerate(users))}")

    def objective(cfg, keep):
        total = 0.0
        for ds, t in data.items():
            vals = [v for n, v in t[cfg].items() if keep(ds, n)]
            total += sum(vals) / len(vals) / scale[ds]
        return total

    names = [c for c, _, _ in configs]
    best_all = min(names, key=lambda c: objective(c, lambda ds, n: True))
    held = {ds: {} for ds in data}
    chosen = []
    for k in range(a.folds):
        best = min(names, key=lambda c: objective(c, lambda ds, n: folds[ds][n] != k))
        chosen.append(best)
        for ds, t in data.items():
            for n, v in t[best].items():
                if folds[ds][n] == k:
                    held[ds][n] = v
    params = {c: p for c, p, _ in configs}
    report = {"grid": grid, "folds": folds, "in_sample_choice": params[best_all],
              "fold_choices": [params[c] for c in chosen], "datasets": {}}
    print(f"grid: {len(configs)} points; folds: {a.folds} (seed {a.seed})")
    print(f"in-sample choice: {params[best_all]}")
    for k, c in enumerate(chosen):
        print(f"fold {k} choice: {params[c]}")
    for ds, t in data.items():
        ins = t[best_all]
        mean_in = sum(ins.values()) / len(ins)
        mean_cv = sum(held[ds].values()) / len(held[ds])
        ref = refs[ds]
        line = f"\n{ds}: in-sample {mean_in:.3f}  {a.folds}-fold CV {mean_cv:.3f}  (gap {mean_cv - mean_in:+.3f})"
        if ref:
            line += f"  reference {sum(ref.values()) / len(ref):.3f}"
        if ds == "broad" and PARTS:
            def parts(pick):
                hs = [pick(n)[0] for n in ins]
                ic = [pick(n)[1] for n in ins]
                return f"heading {sum(hs) / len(hs):.3f}, inclination {sum(ic) / len(ic):.3f}"
            line += f"\n  in-sample {parts(lambda n: PARTS[best_all][n])}"
            line += f"\n  CV        {parts(lambda n: PARTS[chosen[folds[ds][n]]][n])}"
        print(line)
        head = "| recording | fold | in-sample | CV (held out) |" + (" reference |" if ref else "")
        print(head + "\n|---|---:|---:|---:|" + ("---:|" if ref else ""))
        for n in sorted(ins):
            cell = f" {ref[n]:.2f} |" if ref else ""
            print(f"| {n} | {folds[ds][n]} | {ins[n]:.2f} | {held[ds][n]:.2f} |{cell}")
        report["datasets"][ds] = {"in_sample_mean": mean_in, "cv_mean": mean_cv,
                                  "in_sample": ins, "cv": held[ds], "reference": ref}
    with open(os.path.join(a.out, "cv_report.json"), "w") as f:
        json.dump(report, f, indent=1)

if __name__ == "__main__":
    main()
