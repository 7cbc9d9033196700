"""Inputs of any layout and real dtype give the same run; NaN rows are absent readings."""

import numpy as np
import pytest

import magyq

from conftest import same_bits

N = 20000  # the first ~70 s of the trial: start, static period, motion


@pytest.fixture(scope="module")
def arrays(trial):
    return trial.t_s[:N].copy(), trial.gyr[:N].copy(), trial.acc[:N].copy(), trial.mag[:N].copy()


@pytest.fixture(scope="module")
def base(arrays):
    return magyq.Filter("mekf_robust").run(*arrays)


def strided(a):
    """`a` as a non-contiguous view (every other column of a wider buffer), Fortran-ordered."""
    buf = np.full((a.shape[0], 2 * a.shape[1]), np.inf, order="F")
    buf[:, ::2] = a
    view = buf[:, ::2]
    assert not view.flags.c_contiguous
    return view


def test_non_contiguous_inputs_give_the_same_result(arrays, base):
    t, g, a, m = arrays
    t_strided = np.repeat(t, 2)[::2]
    assert not t_strided.flags.c_contiguous or t_strided.strides[0] != 8
    res = magyq.Filter("mekf_robust").run(t_strided, strided(g), strided(a), np.asfortranarray(m))
    assert same_bits(res.quat, base.quat)
    for k in base.diagnostics:
        assert same_bits(res.diagnostics[k], base.diagnostics[k]), k


def test_float32_inputs_are_converted_once(arrays):
    t, g, a, m = arrays
    g32, a32, m32 = g.astype(np.float32), a.astype(np.float32), m.astype(np.float32)
    f = magyq.Filter("mekf_robust")
    res32 = f.run(t, g32, a32, m32)
    res64 = f.run(t, g32.astype(np.float64), a32.astype(np.float64), m32.astype(np.float64))
    assert same_bits(res32.quat, res64.quat)


def test_lists_and_int_arrays_are_accepted():
    f = magyq.Filter("gyint")
    t = [0.0, 0.01, 0.02]
    g = [[0, 0, 1], [0, 0, 1], [0, 0, 1]]
    a = np.array([[0, 0, -10]] * 3, dtype=np.int32)
    m = [[20.0, 0.0, 40.0]] * 3
    res = f.run(t, g, a, m)
    assert res.quat.shape == (3, 4) and res.quat.dtype == np.float64


def test_run_twice_is_identical_and_step_equals_run(arrays, base):
    t, g, a, m = arrays
    f = magyq.Filter("mekf_robust")
    again = f.run(t, g, a, m)
    assert same_bits(again.quat, base.quat)
    n = 3000
    for i in range(n):
        q = f.step(t[i], g[i], a[i], m[i])
        if base.initialised[i]:
            assert same_bits(q, base.quat[i]), i
        else:
            assert q is None
    diag = f.diagnostics()
    assert list(diag) == f.diagnostic_names
    for k, v in diag.items():
        assert same_bits(v, base.diagnostics[k][n - 1]), k
    f.reset()
    assert f.step(t[0], g[0], a[0], m[0]) is None or base.initialised[0]


def test_nan_rows_mean_absent_readings(arrays):
    t, g, a, m = arrays
    m_gaps = m.copy()
    m_gaps[5000::7] = np.nan  # a magnetometer at a lower rate
    m_gaps[6000, 1] = np.inf  # one bad component: the whole reading is absent
    f = magyq.Filter("mekf_robust")
    res = f.run(t, g, a, m_gaps)
    # the same with the readings given one by one, None where absent
    f.reset()
    for i in range(6500):
        mi = None if not np.all(np.isfinite(m_gaps[i])) else m_gaps[i]
        q = f.step(t[i], g[i], a[i], mi)
        if q is not None:
            assert same_bits(q, res.quat[i]), i
    assert not same_bits(res.quat, magyq.Filter("mekf_robust").run(t, g, a, m).quat)


def test_t_ns_and_t_s_agree(trial, arrays):
    t, g, a, m = arrays
    f = magyq.Filter("madgwick")
    r1 = f.run(t, g, a, m)
    r2 = f.run(None, g, a, m, t_ns=trial.t_ns[:N])
    assert same_bits(r1.quat, r2.quat)
    assert np.array_equal(r1.t_ns, trial.t_ns[:N])


def test_result_fields(base):
    assert base.frame in ("ned", "enu")
    assert base.quat.shape == (N, 4)
    assert base.initialised.dtype == np.bool_ and base.initialised.shape == (N,)
    i0 = base.initialised_at
    assert i0 is not None and base.initialised[i0] and not base.initialised[:i0].any()
    assert np.isnan(base.quat[:i0]).all()
    assert np.allclose(np.linalg.norm(base.quat[i0:], axis=1), 1.0)
    assert base.why_not_initialised is None
    assert all(v.shape == (N,) for v in base.diagnostics.values())
    assert isinstance(base.counters, dict) and base.score is None
    assert base.ns_per_sample > 0


def test_never_initialised_is_reported_not_raised(arrays):
    t, g, a, m = arrays
    res = magyq.Filter("magyq").run(t[:50], g[:50], a[:50], m[:50])
    assert not res.initialised.any() and res.initialised_at is None
    assert res.why_not_initialised


def test_untimed_run_and_chosen_diagnostics_change_nothing_else(arrays, base):
    f = magyq.Filter("mekf_robust")
    untimed = f.run(*arrays, timing=False)
    assert untimed.filter_ns is None and np.isnan(untimed.ns_per_sample)
    assert base.filter_ns is not None and base.filter_ns > 0
    assert same_bits(untimed.quat, base.quat)
    assert list(untimed.diagnostics) == f.diagnostic_names == list(base.diagnostics)
    for k in base.diagnostics:
        assert same_bits(untimed.diagnostics[k], base.diagnostics[k]), k
        col = untimed.diagnostics[k]
        assert col.shape == (N,) and col.dtype == np.float64 and col.flags.c_contiguous, k

    names = [f.diagnostic_names[-1], f.diagnostic_names[0]]
    some = f.run(*arrays, diagnostics=names)
    assert list(some.diagnostics) == names
    for k in names:
        assert same_bits(some.diagnostics[k], base.diagnostics[k]), k
    assert same_bits(some.quat, base.quat)

    none = f.run(*arrays, diagnostics=False)
    assert none.diagnostics == {} and same_bits(none.quat, base.quat)
    assert list(f.run(*arrays, diagnostics=True).diagnostics) == f.diagnostic_names


def test_unknown_diagnostic_names_are_refused_before_the_run(arrays):
    f = magyq.Filter("mekf_robust")
    with pytest.raises(ValueError, match='no column "x.nope"; this filter has .*upd.1.heading_magnetic.status'):
        f.run(*arrays, diagnostics=["x.nope"])
    with pytest.raises(TypeError, match="not one string"):
        f.run(*arrays, diagnostics="x.attitude[0]")
