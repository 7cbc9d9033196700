"""A parameter sweep fanned out as Ray tasks: (config variant, recording) pairs, one table.

    pip install ./python "ray[default]"
    python3 examples/python/ray_sweep.py --preset madgwick --set filter.beta=0.05,0.1,0.2 \
        --input tests/data/broad/*.csv.gz [--address auto] [--write-configs DIR] [--json FILE]

Each variant is the preset's TOML with the keys of `--set` replaced (one variant per value,
the grid of all `--set` keys); each (variant, recording) pair is one Ray task that reads the
recording with `magyq.read` and runs `magyq.Filter(toml).run` (the GIL is released, so a worker
process may also run threads). The same script runs on a laptop (`ray.init()`, local; `--num-cpus`
caps it) and on a cluster (`--address auto` or `ray://head:10001`); no scheduler of our own.
`--write-configs DIR` writes the variants as TOML files: `magyq compare --configs DIR/*.toml
--input …` scores the same pairs, and its JSON agrees with this script's (python/tests/
test_ray_sweep.py checks it to the last bit). Scores: the BROAD metric (total / heading /
inclination RMSE over movement samples, °), mean over recordings.
"""

import argparse
import itertools
import json
import re
from pathlib import Path

import magyq


def set_key(text, dotted, value):
    """`text` (TOML) with the key at `dotted` (e.g. `filter.beta`) set to the TOML `value`."""
    table, _, key = dotted.rpartition(".")
    lines = text.splitlines(keepends=True)
    current = ""
    for i, line in enumerate(lines):
        header = re.match(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$", line)
        if header:
            current = header.group(1).strip()
            continue
        if current == table and re.match(rf"^\s*{re.escape(key)}\s*=", line):
            lines[i] = f"{key} = {value}\n"
            return "".join(lines)
    raise KeyError(f"{dotted}: no such key in the config (only keys written in it can be set)")


def variants(base_toml, sets):
    """(name, TOML) of every point of the grid of `sets` [(dotted key, [values])]."""
    base_name = re.search(r'^name\s*=\s*"([^"]*)"', base_toml, re.M).group(1)
    keys = [k for k, _ in sets]
    out = []
    for point in itertools.product(*[v for _, v in sets]):
        text = base_toml
        for k, v in zip(keys, point):
            text = set_key(text, k, v)
        suffix = "_".join(f"{k.rpartition('.')[2]}{v}" for k, v in zip(keys, point))
        name = f"{base_name}_{suffix}" if suffix else base_name
        text = re.sub(r'^name\s*=\s*"[^"]*"', f'name = "{name}"', text, count=1, flags=re.M)
        out.append((name, text))
    return out


def run_pair(toml_text, path):
    """One task: the variant on one recording; its BROAD score, as `magyq compare` gives it."""
    rec = magyq.read(path)
    res = magyq.Filter(toml_text).run(rec.t_s, rec.gyr, rec.acc, rec.mag, truth=rec.truth,
                                      truth_frame=rec.truth_frame, scored=rec.scored)
    return {"rows": len(res), "broad": res.score, "ns_per_sample": res.ns_per_sample}


def sweep(grid, inputs, address=None, num_cpus=None):
    """Runs every (variant, recording) pair as a Ray task; {variant: {recording: result}}."""
    import ray

    if not ray.is_initialized():
        ray.init(address=address, num_cpus=num_cpus, include_dashboard=False,
                 log_to_driver=False)
    task = ray.remote(run_pair)
    futures = {(name, Path(p).name): task.remote(text, str(p)) for name, text in grid
               for p in inputs}
    results = dict(zip(futures, ray.get(list(futures.values()))))
    table = {name: {} for name, _ in grid}
    for (name, rec), r in results.items():
        table[name][recording_name(rec)] = r
    return table


def recording_name(file_name):
    """The recording's name as `magyq compare` shows it (the file name without .csv[.gz]/.mcap)."""
    for ext in (".csv.gz", ".csv", ".mcap"):
        if file_name.endswith(ext):
            return file_name[: -len(ext)]
    return file_name


def markdown(table):
    cols = ["config", "total RMSE °", "heading RMSE °", "inclination RMSE °", "recordings"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for name, recs in table.items():
        scores = [r["broad"] for r in recs.values() if r["broad"]]
        mean = lambda k: sum(s[k] for s in scores) / len(scores)
        lines.append(f"| {name} | {mean('total_rmse_deg'):.2f} | {mean('heading_rmse_deg'):.2f} "
                     f"| {mean('inclination_rmse_deg'):.2f} | {len(scores)} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="madgwick", help="a preset name or a TOML file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=V1,V2,...",
                    help="a key of the config (dotted TOML path) and its values; repeatable")
    ap.add_argument("--input", nargs="+", required=True, type=Path)
    ap.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    ap.add_argument("--num-cpus", type=int, default=None)
    ap.add_argument("--write-configs", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()

    base = (magyq.preset_toml(args.preset) if args.preset in magyq.presets()
            else Path(args.preset).read_text())
    sets = []
    for s in args.set:
        key, _, values = s.partition("=")
        sets.append((key.strip(), [v.strip() for v in values.split(",") if v.strip()]))
    grid = variants(base, sets)
    if args.write_configs:
        args.write_configs.mkdir(parents=True, exist_ok=True)
        for name, text in grid:
            (args.write_configs / f"{name}.toml").write_text(text)
    table = sweep(grid, args.input, address=args.address, num_cpus=args.num_cpus)
    print(markdown(table), end="")
    if args.json:
        args.json.write_text(json.dumps(table, indent=2) + "\n")


if __name__ == "__main__":
    main()
