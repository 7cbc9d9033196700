"""Tests of vqf_estimates.py: `python3 -m unittest discover -s tools/peers`.

Skipped as a whole when numpy or vqf cannot be imported. The end-to-end check against magyq's
metric is the Rust test `tests/reference_dir.rs`, which also runs this file.
"""

import json
import math
import sys
import tempfile
import unittest
from pathlib import Path

try:
    import numpy as np
    import vqf  # noqa: F401

    HAVE_VQF = True
except ImportError:
    HAVE_VQF = False

sys.path.insert(0, str(Path(__file__).resolve().parent))


def rotate(q, v):
    """v' = q ⊗ v ⊗ q* for a unit quaternion q (scalar first)."""
    w, x, y, z = q
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ v


HEADER = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z"


def synthetic_csv(path: Path, rows: int = 400, header: str = HEADER):
    """A phone lying flat, x east, y north: gravity up, field north and down (dip 60°)."""
    lines = ["# synthetic", header]
    north, down = 40 * math.cos(math.pi / 3), 40 * math.sin(math.pi / 3)
    for k in range(rows):
        lines.append(f"{k * 0.01:.2f},0,0,0,0,0,9.81,0,{north},{-down}")
    path.write_text("\n".join(lines) + "\n")


@unittest.skipUnless(HAVE_VQF, "numpy and vqf are not installed")
class VqfEstimatesTest(unittest.TestCase):
    def setUp(self):
        import vqf_estimates

        self.m = vqf_estimates
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_enu_to_ned_swaps_axes_like_magyq(self):
        rng = np.random.default_rng(3)
        q = rng.normal(size=(20, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        q_ned = self.m.enu_to_ned(q)
        self.assertTrue(np.all(q_ned[:, 0] >= 0))
        v = np.array([0.3, -1.2, 0.7])
        for a, b in zip(q, q_ned):
            e = rotate(a, v)  # ENU coordinates
            n = rotate(b, v)  # NED coordinates
            np.testing.assert_allclose(n, [e[1], e[0], -e[2]], atol=1e-12)

    def test_hold_non_finite(self):
        x = np.array([[np.nan, 0, 0], [1, 1, 1], [2, np.inf, 2], [3, 3, 3]], dtype=float)
        held, n = self.m.hold_non_finite(x)
        self.assertEqual(n, 2)
        np.testing.assert_array_equal(held, [[1, 1, 1], [1, 1, 1], [1, 1, 1], [3, 3, 3]])
        with self.assertRaises(ValueError):
            self.m.hold_non_finite(np.full((2, 3), np.nan))

    def test_stem_and_sampling_time(self):
        self.assertEqual(self.m.recording_stem(Path("a/01_x.csv.gz")), "01_x")
        t = np.arange(1000) * (7 / 2000)
        t = np.round(t, 6)
        self.assertEqual(self.m.sampling_time(t, Path("x")), 0.0035)

    def test_writes_the_contract_and_peer_json(self):
        csv = self.dir / "flat.csv"
        synthetic_csv(csv)
        out = self.dir / "out"
        self.assertEqual(self.m.main([str(csv), "--out", str(out), "--quiet", "--name", "peer"]), 0)
        lines = (out / "flat.csv").read_text().splitlines()
        self.assertTrue(lines[0].startswith("# magyq 0.1.0; filter=peer; frame=ned; "))
        self.assertEqual(lines[1].split(",")[:5], ["t_s", "qw", "qx", "qy", "qz"])
        self.assertEqual(len(lines), 402)
        last = [float(v) for v in lines[-1].split(",")]
        self.assertAlmostEqual(last[0], 3.99)
        # flat, x east: body = ENU, so q_ned_from_body = q_ned_from_enu = (0, 1/√2, 1/√2, 0)
        np.testing.assert_allclose(last[1:5], [0, math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-3)
        peer = json.loads((out / "peer.json").read_text())
        self.assertEqual(peer["filter"], "peer")
        entry = peer["recordings"]["flat"]
        self.assertEqual(entry["rows"], 400)
        self.assertEqual(entry["sampling_time_s"], 0.01)
        self.assertGreater(entry["ns_per_sample"], 0)

    def test_bad_input_is_an_error_naming_file_and_line(self):
        csv = self.dir / "bad.csv"
        synthetic_csv(csv, rows=5)
        text = csv.read_text().splitlines()
        text[4] = text[4].replace("0.02", "0.00", 1)
        csv.write_text("\n".join(text) + "\n")
        with self.assertRaises(self.m.PeerError) as e:
            self.m.read_recording(csv)
        self.assertIn("bad.csv:5: time does not increase", str(e.exception))
        synthetic_csv(csv, header="t_s,gyr_x,gyr_y,gyr_z,a,b,c,mag_x,mag_y,mag_z")
        with self.assertRaises(self.m.PeerError) as e:
            self.m.read_recording(csv)
        self.assertIn("missing column acc_x", str(e.exception))

    def test_tyrex_ios_bias_policy(self):
        meta = self.m.TyrexMeta(
            trials={"T_iPhone5_x": {"device": "iPhone5", "calibration_session": "i5d3"}},
            calibration={"i5d3": {"mean_rad_s": [0.1, -0.02, 0.018]}},
            calibration_path=Path("cal.json"),
        )
        bias, note = meta.gyro_bias("T_iPhone5_x", None)
        np.testing.assert_array_equal(bias, [0.1, -0.02, 0.018])
        self.assertIn("i5d3", note)
        self.assertIsNone(meta.gyro_bias("T_Nexus5_x", "Nexus5")[0])
        meta.calibration = None
        with self.assertRaises(self.m.PeerError):
            meta.gyro_bias("T_iPhone5_x", None)


if __name__ == "__main__":
    unittest.main()
