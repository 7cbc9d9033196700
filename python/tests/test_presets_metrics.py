"""The embedded presets are the repository's configs; the metric functions; read() of MCAP."""

import re

import numpy as np
import pytest

import magyq

from conftest import REPO


def test_presets_are_every_config_file_with_its_current_text():
    files = sorted(REPO.glob("configs/*.toml")) + sorted(REPO.glob("configs/tyrex/*.toml"))
    names = [str(p.relative_to(REPO / "configs").with_suffix("")) for p in files]
    assert sorted(magyq.presets()) == sorted(names)
    for name, path in zip(names, files):
        assert magyq.preset_toml(name) == path.read_text(), name
        f = magyq.Filter(name)
        assert f.source == f"embedded:configs/{name}.toml"
        assert f.frame in ("ned", "enu")


def test_preset_order_is_the_shipped_list():
    text = (REPO / "crates" / "magyq_eval" / "src" / "shipped.rs").read_text()
    # the path of each (path, text) entry: `("configs/…"`, `&[("configs/…"` or a wrapped `"configs/…",`
    shipped = re.findall(r'^\s*(?:&\[)?\(?"(configs/[^"]+\.toml)",', text, flags=re.M)
    stems = [s[len("configs/"):-len(".toml")] for s in shipped]
    assert magyq.presets() == stems


def test_filter_from_a_path_and_from_a_string_equal_the_preset(tmp_path):
    path = REPO / "configs" / "madgwick.toml"
    n = 500
    t = np.arange(n) * 0.01
    g = np.tile([0.0, 0.0, 0.1], (n, 1))
    a = np.tile([0.0, 0.0, -9.81], (n, 1))
    m = np.tile([20.0, 0.0, 40.0], (n, 1))
    ref = magyq.Filter("madgwick").run(t, g, a, m).quat
    for cfg in (path, str(path), path.read_text()):
        assert np.array_equal(magyq.Filter(cfg).run(t, g, a, m).quat, ref, equal_nan=True)


def quat_z(angle):
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


def quat_x(angle):
    return np.array([np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0])


def test_broad_errors_split_heading_and_inclination():
    n = 4
    q_ref = np.tile([1.0, 0, 0, 0], (n, 1))
    q = np.array([quat_z(np.radians(10))] * 2 + [quat_x(np.radians(4))] * 2)
    q[3] = np.nan
    e = magyq.broad_errors(q, q_ref, [1, 1, 1, 1])
    assert e["n_scored"] == 3 and e["n_missing_estimate"] == 1
    assert e["heading_deg"][:2] == pytest.approx([10, 10])
    assert e["inclination_deg"][2] == pytest.approx(4)
    assert e["total_rmse_deg"] == pytest.approx(np.sqrt((100 + 100 + 16) / 3))
    assert np.isnan(e["total_deg"][3])
    masked = magyq.broad_errors(q, q_ref, [False, True, False, False])
    assert masked["n_scored"] == 1 and masked["total_rmse_deg"] == pytest.approx(10)
    # frame conversion: the same rotations stated in NED against an ENU reference
    ned = magyq.broad_errors(q[:3], q_ref[:3], frame="ned", ref_frame="enu")
    assert ned["n_scored"] == 3


def test_tyrex_errors_mean_not_rmse():
    q_ref = np.tile([1.0, 0, 0, 0], (2, 1))
    q = np.array([quat_z(np.radians(2)), quat_z(np.radians(4))])
    e = magyq.tyrex_errors(q, q_ref)
    assert e["mean_angle_deg"] == pytest.approx(3.0)
    assert e["mean_yaw_deg"] == pytest.approx(3.0)
    assert e["mean_pitch_deg"] == pytest.approx(0.0, abs=1e-9)
    assert e["angle_deg"] == pytest.approx([2.0, 4.0])


def test_read_mcap_bag():
    rec = magyq.read(REPO / "tests" / "data" / "mcap" / "broad01_20s_ros2.mcap")
    assert len(rec) > 1000 and rec.gyr.shape == (len(rec), 3)
    assert np.all(np.diff(rec.t_ns) > 0)
    res = magyq.Filter("mekf_robust").run(rec.t_s, rec.gyr, rec.acc, rec.mag)
    assert res.initialised.any()
    assert "MCAP" in rec.describe or "mcap" in rec.describe


def test_read_takes_a_configs_input_table(tmp_path):
    csv = tmp_path / "mine.csv"
    rows = ["time,gx,gy,gz,ax,ay,az"] + [f"{i * 0.01:.2f},0,0,1,0,0,-9.8" for i in range(100)]
    csv.write_text("\n".join(rows) + "\n")
    cfg = ('name = "g"\n[filter]\nkind = "gyint"\n[input.csv]\n'
           'time = { column = "time", unit = "s" }\n'
           'gyro = { columns = ["gx", "gy", "gz"], unit = "deg/s" }\n'
           'acc = { columns = ["ax", "ay", "az"], unit = "m/s^2" }\n')
    rec = magyq.read(csv, magyq.Filter(cfg))
    assert len(rec) == 100
    assert rec.gyr[0, 2] == pytest.approx(np.radians(1.0))
    assert np.isnan(rec.mag).all() and rec.truth is None
    with pytest.raises(magyq.InputError):
        magyq.read(csv)  # no mapping: the layout is not recognised
