#!/usr/bin/env python3
"""VQF beside magyq: run the `vqf` package on recordings, write estimate CSVs magyq can score.

For every recording this runs VQF (Laidig & Seel, Information Fusion 2023) with its default
parameters in 9D, **online**: ``VQF(gyrTs, accTs, magTs).updateBatch(gyr, acc, mag)``, which is the
same causal sample-by-sample filter a real-time user gets, only looped in compiled code (not
``offlineVQF``, which looks ahead). It writes one file per recording in magyq's estimate CSV
contract (the format of ``magyq run --output x.csv``)::

    # magyq 0.1.0; filter=vqf_2.1.2_defaults; frame=ned; producer=tools/peers/vqf_estimates.py; ...
    t_s,qw,qx,qy,qz,bias_x_rad_s,bias_y_rad_s,bias_z_rad_s,rest_detected,mag_dist_detected

named ``<recording stem>.csv`` (the stem as magyq names recordings: the file name without
``.gz``, ``.csv``), plus ``peer.json`` with VQF's time per sample (updateBatch wall time / N) and
what was done to each recording. ``magyq compare --reference-dir OUT`` and ``magyq eval
--reference-dir OUT`` score these files with the same metric as magyq's filters.

Frames: VQF's 9D quaternion maps sensor coordinates to an East-North-Up frame whose north is the
magnetometer's (magnetic) north. magyq's navigation frame is NED; the script writes
``q_ned_from_body = q_ned_from_enu ⊗ q_enu_from_body`` with
``q_ned_from_enu = (0, 1/√2, 1/√2, 0)`` (the conversion magyq_geometry uses), sign flipped to
w ≥ 0. No declination is applied: the BROAD truth is magnetic-north ENU already, and magyq's
tyrex reader turns the true-north reference to magnetic north (D = +1.47°), so a magnetic-north
estimate is what both compare against.

Inputs (files, folders of ``*.csv``/``*.csv.gz``, or a dataset folder with ``csv/`` or
``merged_100hz/``), recognised by their header as magyq's readers do:

- BROAD (``gyr_*``, ``acc_*``, ``mag_*``, ``opt_q*``, ``movement``): SI units, µT;
- tyrex merged 100 Hz (``ref_valid`` …): ``gyr_*``/``acc_*``/``mag_*``; for iOS trials the static
  calibration gyro bias of ``calibration_gyro_bias.json`` is subtracted, as ``magyq eval
  --dataset tyrex`` does (``--raw-gyro`` skips it);
- magyq-sim (``gyro_x_rad_s`` …, what ``magyq simulate`` writes);
- x-io Fusion sample (``Time (s)``, ``Gyroscope X (deg/s)`` …, g, µT);
- any other CSV with ``t_s`` and ``gyr_x..z`` (rad/s), ``acc_x..z`` (m/s²), optionally
  ``mag_x..z`` (µT) columns.

VQF needs one sampling time per sensor: it is the median of the time steps rounded to 6
significant digits (all streams of these layouts share one grid). A non-finite reading is
replaced by the previous finite reading of that sensor (zero-order hold; before the first finite
one, the first finite one), and counted in ``peer.json``; a recording whose gyroscope or
accelerometer never has a finite reading is an error, one without any finite magnetometer
reading is run in 6D (``quat6D``) and says so.

Needs Python 3 with ``numpy`` and ``vqf`` only. Not a dependency of the Rust code.
"""

from __future__ import annotations

import argparse
import gzip
import io
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CONTRACT_VERSION = "0.1.0"
PRODUCER = "tools/peers/vqf_estimates.py"
PEER_JSON = "peer.json"
G = 9.80665
EXTRA_COLUMNS = [
    "bias_x_rad_s",
    "bias_y_rad_s",
    "bias_z_rad_s",
    "rest_detected",
    "mag_dist_detected",
]
# q_ned_from_enu: π about (N+E)/√2 (its own inverse up to sign)
_S = math.sqrt(0.5)
Q_NED_FROM_ENU = np.array([0.0, _S, _S, 0.0])


class PeerError(Exception):
    """A recording could not be read or run; the message names the file (and line)."""


@dataclass
class Recording:
    """The sensor streams of one recording, in SI units (rad/s, m/s², µT)."""

    path: Path
    stem: str
    layout: str
    t_s: np.ndarray
    gyr: np.ndarray
    acc: np.ndarray
    mag: np.ndarray | None
    comment: str = ""
    notes: list[str] = field(default_factory=list)


def recording_stem(path: Path) -> str:
    """The name magyq gives a recording file: its file name without .gz, .csv, .mcap."""
    name = path.name
    for ext in (".gz", ".csv", ".mcap"):
        if name.endswith(ext):
            name = name[: -len(ext)]
    return name


def _open_text(path: Path):
    if path.name.endswith(".gz"):
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8")
    return open(path, encoding="utf-8")


def _read_table(path: Path) -> tuple[list[str], list[str], np.ndarray, list[int]]:
    """Leading '#' comments, the header, the numeric rows and each row's line number."""
    comments: list[str] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    try:
        with _open_text(path) as fh:
            for number, text in enumerate(fh, start=1):
                text = text.rstrip("\r\n")
                stripped = text.strip()
                if header is None:
                    if stripped.startswith("#"):
                        comments.append(stripped[1:].strip())
                        continue
                    if not stripped:
                        continue
                    header = [c.strip() for c in text.split(",")]
                    continue
                if not stripped or stripped.startswith("#"):
                    continue
                fields = text.split(",")
                if len(fields) != len(header):
                    raise PeerError(
                        f"{path}:{number}: {len(fields)} fields, the header has {len(header)}"
                    )
                try:
                    rows.append([float(f) for f in fields])
                except ValueError as e:
                    raise PeerError(f"{path}:{number}: {e}") from None
                lines.append(number)
    except (OSError, EOFError, UnicodeDecodeError, gzip.BadGzipFile) as e:
        raise PeerError(f"{path}: cannot read: {e}") from None
    if header is None:
        raise PeerError(f"{path}: no header line")
    if not rows:
        raise PeerError(f"{path}: no data rows")
    return comments, header, np.asarray(rows, dtype=float), lines


def _columns(path: Path, header: list[str], data: np.ndarray, names, scale=1.0):
    missing = [n for n in names if n not in header]
    if missing:
        raise PeerError(f"{path}: missing column {', '.join(missing)}")
    return np.ascontiguousarray(data[:, [header.index(n) for n in names]] * scale)


def _triad(prefix: str, suffix: str = "") -> list[str]:
    return [f"{prefix}{a}{suffix}" for a in "xyz"]


def read_recording(path: Path) -> Recording:
    """Reads one CSV recording in any layout listed in the module docstring."""
    comments, header, data, lines = _read_table(path)
    if "Time (s)" == header[0] and "Gyroscope X (deg/s)" in header:
        layout = "x-io Fusion CSV"
        t_col = "Time (s)"
        gyr = _columns(path, header, data, [f"Gyroscope {a} (deg/s)" for a in "XYZ"], math.pi / 180)
        acc = _columns(path, header, data, [f"Accelerometer {a} (g)" for a in "XYZ"], G)
        mag_names = [f"Magnetometer {a} (uT)" for a in "XYZ"]
    elif "gyro_x_rad_s" in header:
        layout = "magyq-sim CSV"
        t_col = "t_s"
        gyr = _columns(path, header, data, _triad("gyro_", "_rad_s"))
        acc = _columns(path, header, data, _triad("acc_", "_m_s2"))
        mag_names = _triad("mag_", "_ut")
    else:
        if "ref_valid" in header and "ref_qw" in header:
            layout = "tyrex merged CSV"
        elif "opt_qw" in header and "movement" in header:
            layout = "BROAD CSV"
        else:
            layout = "CSV (t_s, gyr_*, acc_*, mag_* in SI units)"
        t_col = "t_s"
        gyr = _columns(path, header, data, _triad("gyr_"))
        acc = _columns(path, header, data, _triad("acc_"))
        mag_names = _triad("mag_")
    if t_col not in header:
        raise PeerError(f"{path}: missing column {t_col}")
    t_s = data[:, header.index(t_col)].copy()
    bad = np.flatnonzero(~np.isfinite(t_s))
    if bad.size:
        raise PeerError(f"{path}:{lines[bad[0]]}: time {t_s[bad[0]]} is not finite")
    steps = np.diff(t_s)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        raise PeerError(f"{path}:{lines[bad[0] + 1]}: time does not increase")
    mag = _columns(path, header, data, mag_names) if all(n in header for n in mag_names) else None
    return Recording(
        path=path,
        stem=recording_stem(path),
        layout=layout,
        t_s=t_s,
        gyr=gyr,
        acc=acc,
        mag=mag,
        comment=" ".join(comments),
    )


def hold_non_finite(x: np.ndarray) -> tuple[np.ndarray, int]:
    """Zero-order hold over rows with a non-finite component; returns (array, rows replaced).

    Rows before the first finite one take the first finite one. Raises ValueError when no row is
    finite.
    """
    ok = np.all(np.isfinite(x), axis=1)
    n_bad = int((~ok).sum())
    if n_bad == 0:
        return x, 0
    if not ok.any():
        raise ValueError("no finite reading")
    idx = np.where(ok, np.arange(len(x)), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(ok))
    idx[:first] = first
    return np.ascontiguousarray(x[idx]), n_bad


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product, scalar first; a is (4,) or (N, 4), b is (N, 4)."""
    a = np.broadcast_to(a, b.shape)
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


def enu_to_ned(q_enu_from_body: np.ndarray) -> np.ndarray:
    """q_ned_from_body = q_ned_from_enu ⊗ q_enu_from_body, flipped to w ≥ 0."""
    q = quat_mul(Q_NED_FROM_ENU, q_enu_from_body)
    q[q[:, 0] < 0] *= -1.0
    return q


def _fmt(v: float) -> str:
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def contract_csv(name: str, t_s, q_ned, extras, comment_items: list[str]) -> str:
    """The estimate CSV contract text (two header lines, one row per sample)."""
    comment = f"# magyq {CONTRACT_VERSION}; filter={name}; frame=ned"
    for item in comment_items:
        comment += f"; {item}"
    out = [comment, ",".join(["t_s", "qw", "qx", "qy", "qz", *EXTRA_COLUMNS])]
    for i in range(len(t_s)):
        vals = [t_s[i], *q_ned[i], *extras[i]]
        out.append(",".join(_fmt(float(v)) for v in vals))
    return "\n".join(out) + "\n"


def sampling_time(t_s: np.ndarray, path: Path) -> float:
    """One sampling time for VQF: the median time step rounded to 6 significant digits.

    The rounding removes the print precision of the time stamps (BROAD's 285.714 Hz grid gives
    exactly 0.0035 s, tyrex's 100 Hz grid exactly 0.01 s); VQF's results on some trials change
    visibly with a sampling time that is off by 1e-14 s.
    """
    if len(t_s) < 2:
        raise PeerError(f"{path}: fewer than two samples, no sampling time")
    median = float(np.median(np.diff(t_s)))
    return float(f"{median:.6g}")


@dataclass
class TyrexMeta:
    """trials.json and calibration_gyro_bias.json of a tyrex dataset folder."""

    trials: dict
    calibration: dict | None
    calibration_path: Path | None

    def gyro_bias(self, stem: str, device_hint: str | None) -> tuple[np.ndarray | None, str]:
        """The bias to subtract for trial `stem` (iOS only) and a note saying what was done."""
        t = self.trials.get(stem)
        device = t.get("device") if t else device_hint
        if device is None or not str(device).startswith("iPhone"):
            return None, "gyro as recorded (not iOS)"
        if t is None or not t.get("calibration_session"):
            raise PeerError(
                f"{stem}: iOS trial without a calibration_session in trials.json (give "
                "--trials-json, or --raw-gyro to run on the raw gyro)"
            )
        if self.calibration is None:
            raise PeerError(
                f"{stem}: iOS trial but no calibration_gyro_bias.json (give --calibration, "
                "or --raw-gyro to run on the raw gyro)"
            )
        key = t["calibration_session"]
        session = self.calibration.get(key)
        if session is None or "mean_rad_s" not in session:
            raise PeerError(
                f"{self.calibration_path}: no session {key!r} (calibration of {stem})"
            )
        bias = np.asarray(session["mean_rad_s"], dtype=float)
        if bias.shape != (3,) or not np.all(np.isfinite(bias)):
            raise PeerError(
                f"{self.calibration_path}: session {key!r}: mean_rad_s is not 3 numbers"
            )
        return bias, f"gyro bias of calibration session {key} subtracted"


def _load_json(path: Path):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, json.JSONDecodeError) as e:
        raise PeerError(f"{path}: {e}") from None


def _device_from_comment(comment: str) -> str | None:
    for item in comment.split(";"):
        key, _, value = item.strip().partition("=")
        if key == "device" and value:
            return value.strip()
    return None


def collect_inputs(inputs: list[Path]) -> tuple[list[Path], list[Path]]:
    """Recording files (each folder sorted by name) and the dataset folders seen."""
    files: list[Path] = []
    roots: list[Path] = []
    for p in inputs:
        if p.is_dir():
            for sub in ("csv", "merged_100hz"):
                if (p / sub).is_dir():
                    roots.append(p)
                    p = p / sub
                    break
            else:
                roots.extend([p, p.parent])
            found = sorted(
                f
                for f in p.iterdir()
                if f.is_file() and f.name.lower().endswith((".csv", ".csv.gz"))
            )
            if not found:
                raise PeerError(f"{p}: no *.csv or *.csv.gz recordings in this folder")
            files.extend(found)
        elif p.is_file():
            files.append(p)
            roots.append(p.parent.parent if p.parent.name in ("csv", "merged_100hz") else p.parent)
        else:
            raise PeerError(f"{p}: no such file or folder")
    stems = {}
    for f in files:
        s = recording_stem(f)
        if s in stems:
            raise PeerError(f"{f} and {stems[s]} both give the recording name {s!r}")
        stems[s] = f
    return files, roots


def tyrex_meta(roots: list[Path], args) -> TyrexMeta:
    trials_path = args.trials_json
    cal_path = args.calibration
    for r in roots:
        if trials_path is None and (r / "trials.json").is_file():
            trials_path = r / "trials.json"
        if cal_path is None and (r / "calibration_gyro_bias.json").is_file():
            cal_path = r / "calibration_gyro_bias.json"
    trials = _load_json(trials_path) if trials_path else {}
    if not isinstance(trials, dict):
        raise PeerError(f"{trials_path}: expected an object keyed by trial name")
    cal = _load_json(cal_path) if (cal_path and not args.raw_gyro) else None
    return TyrexMeta(trials=trials, calibration=cal, calibration_path=cal_path)


def run_vqf(rec: Recording, vqf_cls) -> tuple[dict, int, dict]:
    """Runs VQF online (updateBatch) on one recording: outputs, wall ns, non-finite counts."""
    held = {}
    arrays = {}
    for name in ("gyr", "acc", "mag"):
        x = getattr(rec, name)
        if x is None:
            continue
        try:
            arrays[name], held[name] = hold_non_finite(x)
        except ValueError:
            if name == "mag":
                rec.notes.append("magnetometer never finite: 6D (quat6D)")
                held[name] = len(x)
                continue
            raise PeerError(f"{rec.path}: {name} has no finite reading") from None
    ts = sampling_time(rec.t_s, rec.path)
    vqf = vqf_cls(ts, ts, ts)
    gyr, acc, mag = arrays["gyr"], arrays["acc"], arrays.get("mag")
    t0 = time.perf_counter_ns()
    out = vqf.updateBatch(gyr, acc, mag) if mag is not None else vqf.updateBatch(gyr, acc)
    wall_ns = time.perf_counter_ns() - t0
    out["_ts"] = ts
    out["_9d"] = mag is not None
    return out, wall_ns, held


def process(rec: Recording, args, meta: TyrexMeta, vqf_cls) -> dict:
    bias_note = "gyro as recorded"
    bias = None
    if rec.layout == "tyrex merged CSV":
        if args.raw_gyro:
            bias_note = "raw gyro (--raw-gyro)"
        else:
            bias, bias_note = meta.gyro_bias(rec.stem, _device_from_comment(rec.comment))
    if bias is not None:
        rec.gyr = np.ascontiguousarray(rec.gyr - bias)
    out, wall_ns, held = run_vqf(rec, vqf_cls)
    n = len(rec.t_s)
    q_enu = out["quat9D"] if out["_9d"] else out["quat6D"]
    q_ned = enu_to_ned(np.asarray(q_enu, dtype=float))
    extras = np.column_stack(
        [
            np.asarray(out["bias"], dtype=float),
            np.asarray(out["restDetected"], dtype=float),
            np.asarray(out.get("magDistDetected", np.zeros(n)), dtype=float),
        ]
    )
    mode = "online updateBatch, default parameters, " + ("9D quat9D" if out["_9d"] else "6D quat6D")
    items = [
        f"producer={PRODUCER}",
        f"vqf={args.vqf_version} {mode}",
        f"input={rec.layout} {rec.path.name}",
        f"gyro={bias_note}",
    ]
    # the comment line is split on ';' and ends at the line break
    items = [i.replace(";", ",").replace("\n", " ").replace("\r", " ") for i in items]
    text = contract_csv(args.name, rec.t_s, q_ned, extras, items)
    target = args.out / f"{rec.stem}.csv"
    _write_atomic(target, text)
    entry = {
        "file": target.name,
        "input": str(rec.path),
        "layout": rec.layout,
        "rows": n,
        "sampling_time_s": out["_ts"],
        "update_batch_ns": wall_ns,
        "ns_per_sample": wall_ns / n,
        "quaternion": "quat9D" if out["_9d"] else "quat6D",
        "gyro": bias_note,
        "gyro_bias_subtracted_rad_s": None if bias is None else [float(b) for b in bias],
        "non_finite_held": held,
    }
    if rec.notes:
        entry["notes"] = rec.notes
    return entry


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description="Run VQF (default parameters, online updateBatch) on recordings and write "
        "magyq estimate CSVs (<recording stem>.csv) plus peer.json into --out.",
    )
    ap.add_argument(
        "inputs", nargs="+", type=Path, help="recording files, folders, or dataset folders"
    )
    ap.add_argument("--out", type=Path, required=True, help="output folder (created)")
    ap.add_argument(
        "--name", default=None, help="filter name in the CSVs (default vqf_<version>_defaults)"
    )
    ap.add_argument(
        "--raw-gyro", action="store_true", help="tyrex: do not subtract the iOS gyro calibration"
    )
    ap.add_argument(
        "--calibration",
        type=Path,
        default=None,
        help="tyrex calibration_gyro_bias.json (default: the one in the dataset folder)",
    )
    ap.add_argument(
        "--trials-json",
        type=Path,
        default=None,
        help="tyrex trials.json (default: the one in the dataset folder)",
    )
    ap.add_argument("--quiet", action="store_true", help="print nothing but errors")
    args = ap.parse_args(argv)
    try:
        from importlib.metadata import version

        import vqf  # optional dependency: imported here so --help works without it
    except ImportError as e:
        print(f"error: cannot import vqf ({e}); `pip install vqf numpy`", file=sys.stderr)
        return 2
    args.vqf_version = version("vqf")
    if args.name is None:
        args.name = f"vqf_{args.vqf_version}_defaults"
    if not args.name or any(c in args.name for c in ";,\n\r") or args.name.strip() != args.name:
        print(
            f"error: --name {args.name!r}: no ';', ',', line breaks or surrounding spaces",
            file=sys.stderr,
        )
        return 2
    try:
        files, roots = collect_inputs(args.inputs)
        meta = tyrex_meta(roots, args)
        peer_path = args.out / PEER_JSON
        peer = {}
        if peer_path.is_file():
            old = _load_json(peer_path)
            if isinstance(old, dict) and old.get("filter") == args.name:
                peer = old
        recordings = peer.get("recordings", {}) if isinstance(peer.get("recordings"), dict) else {}
        for k, f in enumerate(files, start=1):
            rec = read_recording(f)
            entry = process(rec, args, meta, vqf.VQF)
            recordings[rec.stem] = entry
            if not args.quiet:
                print(
                    f"[{k}/{len(files)}] {rec.stem}: {entry['rows']} rows, "
                    f"{entry['ns_per_sample']:.0f} ns/sample, {entry['gyro']}",
                    file=sys.stderr,
                )
        summary = {
            "filter": args.name,
            "producer": PRODUCER,
            "vqf_version": args.vqf_version,
            "numpy_version": np.__version__,
            "python_version": sys.version.split()[0],
            "mode": "online: VQF(gyrTs, accTs, magTs), default parameters, updateBatch, quat9D",
            "frame": "ned (q_ned_from_body; VQF's magnetic-north ENU turned by q_ned_from_enu)",
            "ns_per_sample": "updateBatch wall time / rows (perf_counter_ns), per recording",
            "recordings": dict(sorted(recordings.items())),
        }
        _write_atomic(peer_path, json.dumps(summary, indent=1) + "\n")
    except PeerError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"wrote {len(files)} estimate CSVs and {peer_path} ({args.name})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
