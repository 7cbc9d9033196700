"""Shared fixtures of the magyq pytest suite: the repository, the CLI binary, the BROAD trials."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
BROAD = REPO / "tests" / "data" / "broad"
# the smallest bundled trial
TRIAL = BROAD / "33_disturbed_attached_magnet_2cm.csv.gz"


def magyq_binary():
    """The `magyq` CLI: $MAGYQ_BIN, else a built one under the target folder, else None."""
    env = os.environ.get("MAGYQ_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "magyq"
        if p.exists():
            return p
    found = shutil.which("magyq")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def cli():
    b = magyq_binary()
    if b is None or not b.exists():
        pytest.skip("no magyq binary: build it (cargo build) or set MAGYQ_BIN")
    return b


def run_cli(cli, *args):
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)


def read_estimate_csv(path):
    """(column names, float64 matrix) of an estimate CSV (comment line, header, rows)."""
    with open(path) as f:
        f.readline()
        names = f.readline().strip().split(",")
        rows = [[float(x) for x in line.split(",")] for line in f if line.strip()]
    return names, np.array(rows, dtype=np.float64).reshape(len(rows), len(names))


def same_bits(a, b):
    """Equal value for value, NaN where NaN, and the same sign of every zero."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
        return False
    finite = ~np.isnan(a)
    return bool(np.array_equal(np.signbit(a[finite]), np.signbit(b[finite])))


@pytest.fixture(scope="session")
def trial():
    import magyq

    return magyq.read(TRIAL)
