"""Filter.state() / set_state(): a streaming filter resumed from its saved state continues bit
for bit, for every preset; a state of another preset or a corrupted one is a ConfigError."""

import pickle

import numpy as np
import pytest

import magyq

from conftest import same_bits

# samples stepped in all: the first SPLIT before the state is taken
N = 3000
SPLIT = 1800


def rows(trial, i):
    """The readings of sample i, None for a sensor absent there (NaN row)."""
    def row(a):
        if a is None:
            return None
        r = a[i]
        return None if np.isnan(r).any() else r
    return dict(t_ns=int(trial.t_ns[i]), gyr=row(trial.gyr), acc=row(trial.acc), mag=row(trial.mag))


def steps(f, trial, lo, hi):
    out = []
    for i in range(lo, hi):
        r = rows(trial, i)
        q = f.step(None, r["gyr"], r["acc"], r["mag"], t_ns=r["t_ns"])
        d = f.diagnostics()
        out.append((np.full(4, np.nan) if q is None else q, np.array(list(d.values()))))
    return out


def same_run(a, b):
    return len(a) == len(b) and all(same_bits(x[0], y[0]) and same_bits(x[1], y[1]) for x, y in zip(a, b))


@pytest.mark.parametrize("name", magyq.presets())
def test_a_resumed_filter_continues_bit_for_bit(trial, name):
    whole = magyq.Filter(name)
    want = steps(whole, trial, 0, N)
    first = magyq.Filter(name)
    steps(first, trial, 0, SPLIT)
    saved = pickle.loads(pickle.dumps(first.state()))
    resumed = magyq.Filter(name)
    resumed.set_state(saved)
    assert same_run(steps(resumed, trial, SPLIT, N), want[SPLIT:]), name
    again = magyq.Filter(name)
    again.set_state(saved.encode())
    assert same_run(steps(again, trial, SPLIT, N), want[SPLIT:]), name
    assert resumed.state() == whole.state()


def test_a_state_of_another_preset_or_a_corrupted_one_is_a_config_error(trial):
    a, b = magyq.Filter("mekf"), magyq.Filter("magyq")
    steps(a, trial, 0, 500)
    steps(b, trial, 0, 500)
    before = b.state()
    with pytest.raises(magyq.ConfigError):
        b.set_state(a.state())
    for bad in (before[: len(before) // 2], "", "{}", before.replace('"format":1', '"format":7')):
        with pytest.raises(magyq.ConfigError):
            b.set_state(bad)
    with pytest.raises(TypeError):
        b.set_state(12)
    assert b.state() == before
