"""examples/python/ray_sweep.py on a local Ray with 2 workers: its table is `magyq compare`'s."""

import importlib.util
import json

import pytest

from conftest import BROAD, REPO, run_cli

ray = pytest.importorskip("ray")


def load_example():
    spec = importlib.util.spec_from_file_location(
        "ray_sweep", REPO / "examples" / "python" / "ray_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_set_key_edits_only_the_named_table():
    sweep = load_example()
    text = 'name = "x"\n[filter]\nbeta = 0.1\n[filter.sub]\nbeta = 7\n'
    assert sweep.set_key(text, "filter.beta", "0.3") == \
        'name = "x"\n[filter]\nbeta = 0.3\n[filter.sub]\nbeta = 7\n'
    assert "beta = 8" in sweep.set_key(text, "filter.sub.beta", "8")
    with pytest.raises(KeyError):
        sweep.set_key(text, "filter.gamma", "1")


def test_local_ray_sweep_equals_magyq_compare(cli, tmp_path):
    sweep = load_example()
    import magyq

    grid = sweep.variants(magyq.preset_toml("madgwick"), [("filter.beta", ["0.05", "0.2"])])
    assert [n for n, _ in grid] == ["madgwick_beta0.05", "madgwick_beta0.2"]
    inputs = [BROAD / "33_disturbed_attached_magnet_2cm.csv.gz",
              BROAD / "15_undisturbed_fast_translation_A.csv.gz"]
    for name, text in grid:
        (tmp_path / f"{name}.toml").write_text(text)
    try:
        table = sweep.sweep(grid, inputs, num_cpus=2)
    finally:
        ray.shutdown()
    out = tmp_path / "compare.json"
    p = run_cli(cli, "compare", "--configs", *sorted(tmp_path.glob("*.toml")), "--input",
                *inputs, "--json", out, "--quiet")
    assert p.returncode == 0, p.stderr
    ref = json.loads(out.read_text())
    n = 0
    for rec in ref["recordings"]:
        for run in rec["runs"]:
            mine = table[run["config"]][rec["name"]]
            assert mine["rows"] == run["stats"]["rows"]
            for k, v in run["stats"]["broad"].items():
                assert mine["broad"][k] == v, (run["config"], rec["name"], k)
            n += 1
    assert n == 4
    md = sweep.markdown(table)
    assert md.count("\n") == 4 and "madgwick_beta0.2" in md
