"""Type stubs of the magyq package (the native module magyq._magyq)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
ConfigLike = Union[str, "PathLike[str]"]

class MagyqError(Exception):
    """Base class of every error magyq raises (besides TypeError/ValueError for bad arguments)."""

class ConfigError(MagyqError):
    """A config could not be read, parsed or built; the message is the CLI's."""

    file: str
    """The config's source: a path, ``<string>`` or ``embedded:configs/x.toml``."""
    line: Optional[int]
    """1-based line of the key, when known."""
    key_path: Optional[str]
    """Dotted TOML key the error is at (``filter.process.gyro_noise_rad_s_sqrt_hz``), when known."""

class InputError(MagyqError):
    """A recording could not be opened or read (names the file and line, as the CLI does)."""

class RunError(MagyqError):
    """The filter refused a sample (time not increasing, a needed sensor missing, ...)."""

    index: Optional[int]
    """Index of the sample the filter refused, or None."""

def presets() -> List[str]:
    """Names of the shipped presets: every ``configs/*.toml`` (by file stem) and ``tyrex/magyq``."""

def preset_toml(name: str) -> str:
    """The TOML text of a shipped preset (KeyError for an unknown name)."""

class Result:
    """What :meth:`Filter.run` returns."""

    name: str
    """The config's ``name``."""
    frame: str
    """Navigation frame of ``quat``: ``"ned"`` or ``"enu"``."""
    t_s: npt.NDArray[np.float64]
    """(N,) time stamps, s."""
    t_ns: npt.NDArray[np.int64]
    """(N,) time stamps, ns."""
    quat: npt.NDArray[np.float64]
    """(N, 4) q_nav_from_body, Hamilton, scalar first, in ``frame``; NaN rows before initialisation."""
    initialised: npt.NDArray[np.bool_]
    """(N,) the filter had initialised at this sample."""
    initialised_at: Optional[int]
    """Index of the sample at which the filter initialised, or None."""
    why_not_initialised: Optional[str]
    """Why the filter never initialised (the condition still unmet), or None."""
    diagnostics: Dict[str, npt.NDArray[np.float64]]
    """Per-sample diagnostics, name -> (N,): detector flags, update status, NIS, biases, P diagonal."""
    counters: Dict[str, int]
    """The run's counters (policies applied, updates gated, ...)."""
    score: Optional[Dict[str, float]]
    """BROAD metric against ``truth`` (``total_rmse_deg``, ``heading_rmse_deg``,
    ``inclination_rmse_deg``, ``n_scored``, ...), or None without truth."""
    filter_ns: Optional[int]
    """Wall time spent inside the filter's steps, ns (None after ``run(timing=False)``)."""
    samples: int
    """Samples processed (N)."""
    @property
    def ns_per_sample(self) -> float:
        """Mean time per sample inside the filter, ns."""
    def __len__(self) -> int: ...

class Filter:
    """A filter built from a config.

    ``config`` is the name of a shipped preset (:func:`presets`), a TOML string (any ``str``
    holding a line break or ``=``), or a path to a TOML file (``str`` or ``os.PathLike``).
    A bad config raises :class:`ConfigError` naming the key path, before any run.
    """

    def __init__(self, config: ConfigLike) -> None: ...
    @property
    def name(self) -> str:
        """The config's ``name``."""
    @property
    def frame(self) -> str:
        """Navigation frame of the estimates: ``"ned"`` or ``"enu"``."""
    @property
    def source(self) -> str:
        """Where the config came from, as errors name it."""
    @property
    def toml(self) -> str:
        """The config's TOML text as given."""
    @property
    def diagnostic_names(self) -> List[str]:
        """Names of the per-sample diagnostics (keys of :attr:`Result.diagnostics`)."""
    def run(
        self,
        t_s: Optional[ArrayLike],
        gyr: ArrayLike,
        acc: ArrayLike,
        mag: Optional[ArrayLike] = None,
        *,
        truth: Optional[ArrayLike] = None,
        truth_frame: Optional[str] = None,
        scored: Optional[ArrayLike] = None,
        t_ns: Optional[ArrayLike] = None,
        timing: bool = True,
        diagnostics: Union[bool, Sequence[str], None] = None,
    ) -> Result:
        """Runs the filter, from its config, over whole arrays.

        ``t_s`` (N,) seconds, rounded to the ns (or ``t_ns=`` (N,) int64 nanoseconds, for
        absolute epochs); ``gyr`` (N, 3) rad/s, ``acc`` (N, 3) m/s², ``mag`` (N, 3) µT or None,
        body frame. Any strides and any real dtype are accepted and converted to float64 once.
        A row with a non-finite value means "sensor absent at this sample", as in the CLI.
        ``truth`` (N, 4) q_nav_from_body in ``truth_frame`` (required with it) and ``scored``
        (N,) bool (default all) give :attr:`Result.score` with the BROAD metric.

        ``timing=False`` skips the two clock reads per sample behind :attr:`Result.filter_ns`
        (then None). ``diagnostics`` chooses the columns of :attr:`Result.diagnostics`: True or
        None (all), False (none: the fastest call), or a list of names from
        :attr:`diagnostic_names` (an unknown name raises ValueError). The columns are rows of
        one (d, N) array: contiguous views, no copies.

        The GIL is released while the filter runs: threads scale over recordings. Each call
        starts from the config, so one Filter may serve several threads at once.
        Raises :class:`RunError` when the filter refuses a sample, ValueError/TypeError for
        arrays of the wrong shape or dtype.
        """
    def step(
        self,
        t_s: Optional[float],
        gyr: Optional[ArrayLike],
        acc: Optional[ArrayLike],
        mag: Optional[ArrayLike] = None,
        *,
        t_ns: Optional[int] = None,
    ) -> Optional[npt.NDArray[np.float64]]:
        """Feeds one sample to this object's streaming filter; returns q_nav_from_body (4,)
        after it, or None until the filter has initialised. Readings are (3,) or None (absent).
        """
    def diagnostics(self) -> Dict[str, float]:
        """The diagnostics after the last :meth:`step`."""
    def why_not_initialised(self) -> Optional[str]:
        """Why the streaming filter has not initialised yet, or None once it has."""
    def reset(self) -> None:
        """Starts the streaming filter of :meth:`step` again from the config."""
    def state(self) -> str:
        """The streaming filter's state after the last :meth:`step`, as JSON text (picklable).

        :meth:`set_state` on a filter of the same config resumes from it bit for bit.
        """
    def set_state(self, state: Union[str, bytes]) -> None:
        """Puts the streaming filter in a state :meth:`state` returned.

        A state of another config, or a corrupted one, raises :class:`ConfigError` and leaves
        the streaming filter as it was.
        """

class Recording:
    """A recording read into arrays by :func:`read`; NaN rows where a sensor has no reading."""

    path: str
    describe: str
    """What was read (layout, file, rate), as ``magyq run`` prints it."""
    t_s: npt.NDArray[np.float64]
    """(N,) time stamps, s (``t_ns * 1e-9``)."""
    t_ns: npt.NDArray[np.int64]
    """(N,) time stamps, ns."""
    gyr: npt.NDArray[np.float64]
    """(N, 3) gyroscope, rad/s."""
    acc: npt.NDArray[np.float64]
    """(N, 3) accelerometer, m/s²."""
    mag: npt.NDArray[np.float64]
    """(N, 3) magnetometer, µT."""
    truth: Optional[npt.NDArray[np.float64]]
    """(N, 4) reference q_nav_from_body in ``truth_frame`` (NaN rows where missing), or None."""
    truth_frame: Optional[str]
    """Frame of ``truth`` (``"enu"`` for BROAD and tyrex), or None."""
    scored: Optional[npt.NDArray[np.bool_]]
    """(N,) the samples the recording's metric scores (BROAD: movement), or None."""
    score_mask: str
    """Which samples the metric counts, in words."""
    stats: Dict[str, int]
    """The reader's counters (rows, missing readings, policies applied)."""
    def __len__(self) -> int: ...

def read(path: Union[str, "PathLike[str]"], config: Optional[Union[ConfigLike, Filter]] = None) -> Recording:
    """Reads any recording the CLI reads (BROAD, tyrex, magyq-sim, mapped CSV, ROS 2 MCAP or
    bag folder). ``config`` supplies the ``[input]`` table (mapping, sync, calibration).
    Raises :class:`InputError` with the CLI's message."""

def broad_errors(
    q: ArrayLike,
    q_ref: ArrayLike,
    mask: Optional[ArrayLike] = None,
    *,
    frame: str = "enu",
    ref_frame: str = "enu",
) -> Dict[str, Any]:
    """The BROAD metric as the CLI computes it: RMSE of the total, heading and inclination
    error angles over ``mask`` (default all) where both quaternions are finite; ``q`` is turned
    from ``frame`` into ``ref_frame``. Keys: ``total_rmse_deg``, ``heading_rmse_deg``,
    ``inclination_rmse_deg``, ``n_scored``, ``n_missing_truth``, ``n_missing_estimate``, and the
    per-sample ``total_deg``, ``heading_deg``, ``inclination_deg`` (N,) (NaN where not scored)."""

def tyrex_errors(
    q: ArrayLike,
    q_ref: ArrayLike,
    mask: Optional[ArrayLike] = None,
    *,
    frame: str = "enu",
    ref_frame: str = "enu",
) -> Dict[str, Any]:
    """The tyrex metric as the CLI computes it: the mean (not RMSE) error angle and the mean
    yaw/pitch/roll differences over ``mask``. Keys: ``mean_angle_deg``, ``mean_yaw_deg``,
    ``mean_pitch_deg``, ``mean_roll_deg``, ``n_scored``, ``n_missing_truth``,
    ``n_missing_estimate``, and the per-sample ``angle_deg`` (N,)."""
