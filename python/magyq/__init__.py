"""magyq: attitude and heading estimation with pluggable filters, from Python.

A batch numpy API over the Rust crates of magyq (docs/python.md in the repository):

>>> import magyq
>>> rec = magyq.read("tests/data/broad/29_magnet_stationary.csv.gz")   # doctest: +SKIP
>>> f = magyq.Filter("mekf_robust")                                     # a shipped preset
>>> res = f.run(rec.t_s, rec.gyr, rec.acc, rec.mag)                      # GIL released
>>> res.quat.shape, res.frame                                            # doctest: +SKIP
((N, 4), 'ned')

Quaternions are Hamilton, scalar first, q_nav_from_body in the frame stated beside them.
"""

from ._magyq import (
    ConfigError,
    Filter,
    InputError,
    MagyqError,
    Recording,
    Result,
    RunError,
    __version__,
    broad_errors,
    preset_toml,
    presets,
    read,
    tyrex_errors,
)

__all__ = [
    "ConfigError",
    "Filter",
    "InputError",
    "MagyqError",
    "Recording",
    "Result",
    "RunError",
    "__version__",
    "broad_errors",
    "preset_toml",
    "presets",
    "read",
    "tyrex_errors",
]
