"""Every error kind raises a Python exception with the CLI's message; nothing panics."""

import numpy as np
import pytest

import magyq

from conftest import REPO, TRIAL, run_cli

GYINT = 'name = "g"\n[filter]\nkind = "gyint"\n'


def config_error(text):
    with pytest.raises(magyq.ConfigError) as e:
        magyq.Filter(text)
    return e.value


def test_exception_hierarchy():
    for cls in (magyq.ConfigError, magyq.InputError, magyq.RunError):
        assert issubclass(cls, magyq.MagyqError) and issubclass(cls, Exception)


def test_unknown_key_names_its_path_and_line():
    text = magyq.preset_toml("mekf").replace("[filter.process]", "[filter.process]\nbogus = 1", 1)
    e = config_error(text)
    assert e.key_path == "filter.process.bogus"
    assert e.file == "<string>"
    assert text.splitlines()[e.line - 1] == "bogus = 1"
    assert "unknown field `bogus`" in str(e)


def test_out_of_range_value_names_its_path():
    e = config_error(GYINT + "[time_gaps]\nmax_s = -1.0\n")
    assert e.key_path == "time_gaps.max_s" and e.line == 5
    assert str(e) == "<string>:5: time_gaps.max_s: must be a finite number > 0, got -1"


def test_bad_input_table_and_unknown_kind_and_malformed_toml():
    assert config_error(GYINT + "[input]\nreorder_window_s = -1.0\n").key_path == \
        "input.reorder_window_s"
    assert config_error('name = "g"\n[filter]\nkind = "nope"\n').key_path == "filter.kind"
    e = config_error('name = "g"\n[filter\nkind = 1')
    assert e.key_path is None and e.line == 2


def test_missing_file_and_unknown_preset():
    with pytest.raises(magyq.ConfigError, match="No such file"):
        magyq.Filter("no/such/config.toml")
    with pytest.raises(magyq.ConfigError, match="not a preset either"):
        magyq.Filter("no_such_preset")
    with pytest.raises(KeyError):
        magyq.preset_toml("no_such_preset")
    with pytest.raises(TypeError):
        magyq.Filter(42)


def test_config_error_message_is_the_clis(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(magyq.preset_toml("mekf").replace("[filter.process]",
                                                      "[filter.process]\nbogus = 1", 1))
    p = run_cli(cli, "run", "--config", bad, "--input", TRIAL, "--output", tmp_path / "o.csv")
    assert p.returncode == 2
    with pytest.raises(magyq.ConfigError) as e:
        magyq.Filter(bad)
    assert p.stderr.strip() == f"error: {e.value}"
    assert e.value.file == str(bad)


def test_input_error_messages_are_the_clis(cli, tmp_path):
    missing = tmp_path / "missing.csv"
    corrupt = tmp_path / "corrupt.csv"
    corrupt.write_text(
        "# BROAD trial x; sampling_rate_hz=100; t_s = index/sampling_rate\n"
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,opt_qw,opt_qx,opt_qy,opt_qz,"
        "opt_px,opt_py,opt_pz,movement\n"
        "0.0,0,0,0,0,0,9.8,20,0,40,1,0,0,0,0,0,0,0\n"
        "0.01,0,0,zero,0,0,9.8,20,0,40,1,0,0,0,0,0,0,0\n")
    for path in (missing, corrupt):
        p = run_cli(cli, "run", "--config", REPO / "configs" / "gyint.toml", "--input", path,
                    "--output", tmp_path / "o.csv")
        assert p.returncode == 1, p.stderr
        with pytest.raises(magyq.InputError) as e:
            magyq.read(path)
        assert p.stderr.strip() == f"error: {e.value}"
    assert ":4:" in str(e.value) and "gyr_z" in str(e.value), str(e.value)


def test_run_errors_carry_the_sample_index():
    f = magyq.Filter("mekf")
    n = 10
    t = np.arange(n) * 0.01
    t[6] = t[5]
    g, a, m = np.zeros((n, 3)), np.tile([0, 0, -9.8], (n, 1)), np.tile([20, 0, 40.0], (n, 1))
    with pytest.raises(magyq.RunError) as e:
        f.run(t, g, a, m)
    assert e.value.index == 6 and "does not increase" in str(e.value)
    with pytest.raises(magyq.RunError, match="needs the magnetometer"):
        f.run(np.arange(n) * 0.01, g, a)
    f.step(1.0, g[0], a[0], m[0])
    with pytest.raises(magyq.RunError, match="does not increase") as e:
        f.step(0.5, g[0], a[0], m[0])
    assert e.value.index == 1


def test_bad_arrays_raise_value_and_type_errors():
    f = magyq.Filter("gyint")
    t, g = np.arange(4) * 0.01, np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"gyr: shape \[4, 2\], expected \(4, 3\)"):
        f.run(t, np.zeros((4, 2)), g)
    with pytest.raises(ValueError, match="acc: shape"):
        f.run(t, g, np.zeros((3, 3)))
    with pytest.raises(TypeError, match="not a real number type"):
        f.run(t, g.astype(np.complex128), g)
    with pytest.raises(TypeError):
        f.run(t, [["a", "b", "c"]] * 4, g)
    with pytest.raises(ValueError, match="finite"):
        f.run(np.array([0.0, np.nan, 0.02, 0.03]), g, g)
    with pytest.raises(ValueError, match="truth_frame"):
        f.run(t, g, g, truth=np.zeros((4, 4)))
    with pytest.raises(ValueError, match="not a frame"):
        f.run(t, g, g, truth=np.zeros((4, 4)), truth_frame="nwu")
    with pytest.raises(ValueError, match="mask"):
        magyq.broad_errors(np.zeros((4, 4)), np.zeros((4, 4)), np.full(4, 0.5))
    with pytest.raises(TypeError, match="integer"):
        f.run(None, g, g, t_ns=t)
