"""Filter.run equals `magyq run`'s estimate CSV bit for bit, for every shipped preset."""

import numpy as np
import pytest

import magyq

from conftest import REPO, TRIAL, read_estimate_csv, run_cli, same_bits


def preset_file(name):
    return REPO / "configs" / f"{name}.toml"


@pytest.mark.parametrize("name", magyq.presets())
def test_run_equals_cli_csv_bit_for_bit(name, cli, trial, tmp_path):
    out = tmp_path / "est.csv"
    p = run_cli(cli, "run", "--config", preset_file(name), "--input", TRIAL, "--output", out,
                "--quiet")
    assert p.returncode == 0, p.stderr
    names, table = read_estimate_csv(out)
    assert names[:5] == ["t_s", "qw", "qx", "qy", "qz"]
    res = magyq.Filter(name).run(trial.t_s, trial.gyr, trial.acc, trial.mag)
    assert len(res) == table.shape[0] == len(trial)
    # t_s in the CSV is relative to the first stamp, exact to the ns
    assert np.array_equal(np.round(table[:, 0] * 1e9).astype(np.int64), res.t_ns - res.t_ns[0])
    assert same_bits(res.quat, table[:, 1:5]), f"{name}: quaternions differ"
    assert names[5:] == list(res.diagnostics), f"{name}: diagnostic columns"
    for j, col in enumerate(names[5:], start=5):
        assert same_bits(res.diagnostics[col], table[:, j]), f"{name}: {col} differs"


def test_score_equals_broad_errors_of_the_estimates(trial):
    res = magyq.Filter("mekf_robust").run(trial.t_s, trial.gyr, trial.acc, trial.mag,
                                           truth=trial.truth, truth_frame=trial.truth_frame,
                                           scored=trial.scored)
    e = magyq.broad_errors(res.quat, trial.truth, trial.scored, frame=res.frame,
                           ref_frame=trial.truth_frame)
    for k in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "n_scored",
              "n_missing_truth", "n_missing_estimate"):
        assert e[k] == res.score[k], k
    assert 0.0 < res.score["total_rmse_deg"] < 10.0
    rmse = np.sqrt(np.nanmean(e["total_deg"] ** 2))
    assert rmse == pytest.approx(e["total_rmse_deg"], rel=1e-12)


def test_score_is_the_clis_printed_score(cli, trial, tmp_path):
    p = run_cli(cli, "run", "--config", preset_file("mekf"), "--input", TRIAL, "--output",
                tmp_path / "e.csv")
    assert p.returncode == 0, p.stderr
    line = next(l for l in p.stdout.splitlines() if l.startswith("BROAD RMSE"))
    res = magyq.Filter("mekf").run(trial.t_s, trial.gyr, trial.acc, trial.mag, truth=trial.truth,
                                   truth_frame="enu", scored=trial.scored)
    s = res.score
    expected = (f"total {s['total_rmse_deg']:.2f}°, heading {s['heading_rmse_deg']:.2f}°, "
                f"inclination {s['inclination_rmse_deg']:.2f}°")
    assert expected in line, line
