#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/ (small files).

Everything is synthesised here or taken from the repository (configs/, the BROAD fixture in
tests/data/broad, CC BY 4.0): no outside data. Run from anywhere: python3 fuzz/make_seeds.py
"""

import gzip
import json
import math
import pathlib
import struct

ROOT = pathlib.Path(__file__).resolve().parent.parent
CORPUS = ROOT / "fuzz" / "corpus"


def put(target, name, data):
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


# ---- config: every shipped filter config and the tyrex presets, plus [input]/[time_gaps] ------
for sub in ["", "tyrex"]:
    for p in sorted((ROOT / "configs" / sub).glob("*.toml")):
        put("config", (sub + "_" if sub else "") + p.name, p.read_bytes())
put("config", "gyint_input.toml", """name = "g"
[filter]
kind = "gyint"
[filter.init.rest]
window_s = 0.2
max_rate_hz = 500.0
[time_gaps]
max_s = 0.5
on_gap = "fail"
[input]
topics = { imu = "/imu/data", mag = "/imu/mag" }
stamp = "log_time"
sync = "imu"
reorder_window_s = 0.2
[input.csv]
delimiter = ";"
header = false
time = { column = 0, unit = "ns" }
acc = { columns = [1, 2, 3], unit = "g" }
""")


# ---- csv: one small file per layout --------------------------------------------------------
def rows(n, cols, f):
    return "".join(",".join(f(i, c) for c in range(cols)) + "\n" for i in range(n))


def num(i, c):
    return "%.6g" % (math.sin(0.3 * i + c) * (10 if c < 10 else 1))


with gzip.open(ROOT / "tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz", "rt") as f:
    broad = "".join(next(f) for _ in range(14))
put("csv", "broad_head.csv", broad)
put("csv", "broad_head.csv.gz", gzip.compress(broad.encode(), mtime=0))
put("csv", "broad_semicolon.csv", "sep=;\n" + broad.replace(",", ";"))

tyrex_cols = ("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,gyr_raw_x,gyr_raw_y,"
              "gyr_raw_z,mag_raw_x,mag_raw_y,mag_raw_z,ref_qw,ref_qx,ref_qy,ref_qz,ref_px,ref_py,"
              "ref_pz,ref_valid,os_qw,os_qx,os_qy,os_qz")
tyrex = ("# tyrex benchmarks-attitude-smartphones trial X_Phone_Dist_AR; device=Phone; user=x; "
         "motion=ar; 100 Hz\n" + tyrex_cols + "\n")
for i in range(10):
    v = [("%.2f" % (i * 0.01))] + [num(i, c) for c in range(1, 16)]
    v += ["1", "0", "0", "0", "0.1", "0.2", "0.3", str(i % 2)] + (["NaN"] * 4 if i % 3 else ["1", "0", "0", "0"])
    tyrex += ",".join(v) + "\n"
put("csv", "tyrex_head.csv", tyrex)

xio = ("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
       "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),"
       "Magnetometer Z (uT)\n")
xio += "".join(",".join(["%.6f" % (i * 0.01)] + [num(i, c) for c in range(1, 10)]) + "\n" for i in range(10))
put("csv", "xio_head.csv", "\ufeff" + xio)

sim_cols = ("t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_ut,"
            "mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,"
            "field_n_ut,field_e_ut,field_d_ut,step,phase")
sim = "# magyq-sim; rate_hz=100; scenario=walk\n" + sim_cols + "\n"
for i in range(10):
    v = ["%.2f" % (i * 0.01)] + [num(i, c) for c in range(1, 10)] + ["1", "0", "0", "0"]
    v += [num(i, c) for c in range(14, 20)] + [str(i % 2), str(i // 4)]
    sim += ",".join(v) + "\n"
put("csv", "sim_head.csv", sim)

mapped = ('sync = "imu"\n[csv]\ndelimiter = ";"\nheader = false\ntime = { column = 0, unit = "ns" }\n'
          'acc = { columns = [1, 2, 3], unit = "g" }\ngyro = { columns = [4, 5, 6], unit = "deg/s" }\n'
          "\0" + "".join("%d;0.01;0.02;1.0;0.1;%s;0.3\n" % (i * 10_000_000, "" if i == 3 else "0.2")
                         for i in range(10)))
put("csv", "mapped_noheader.csv", mapped)
mapped2 = ('[csv]\ncomment = "#"\ntime = { column = "time", unit = "ms" }\n'
           'gyro = { columns = ["gx", "gy", "gz"] }\nmag = { columns = ["mx", "my", "mz"], unit = "gauss" }\n'
           "\0# recorded by hand\ntime,gx,gy,gz,mx,my,mz\n"
           + "".join("%d,0.1,0.2,0.3,0.2,0.0,0.4\n" % (i * 10) for i in range(10)))
put("csv", "mapped_header.csv", mapped2)


# ---- mcap: small files written here (uncompressed; the harness wraps payloads itself) -------
MAGIC = b"\x89MCAP0\r\n"


def s(x):
    b = x.encode()
    return struct.pack("<I", len(b)) + b


def rec(op, body):
    return struct.pack("<BQ", op, len(body)) + body


def cdr_header(t_ns, frame="imu"):
    f = frame.encode() + b"\0"
    b = struct.pack("<iI", t_ns // 10**9, t_ns % 10**9) + struct.pack("<I", len(f)) + f
    return b


def pad8(b):
    # CDR aligns doubles to 8 bytes counted from the end of the 4-byte encapsulation header
    return b + b"\0" * ((-len(b)) % 8)


def cdr_imu(t_ns, w, a):
    b = pad8(cdr_header(t_ns))
    b += struct.pack("<4d", 0, 0, 0, 1) + struct.pack("<9d", -1, *([0] * 8))
    b += struct.pack("<3d", *w) + struct.pack("<9d", *([0] * 9))
    b += struct.pack("<3d", *a) + struct.pack("<9d", *([0] * 9))
    return b"\x00\x01\x00\x00" + b


def cdr_mag(t_ns, m):
    b = pad8(cdr_header(t_ns))
    b += struct.pack("<3d", *m) + struct.pack("<9d", *([0] * 9))
    return b"\x00\x01\x00\x00" + b


def json_imu(t_ns, w, a):
    return json.dumps({"header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": "imu"},
                       "angular_velocity": dict(zip("xyz", w)), "angular_velocity_covariance": [0] * 9,
                       "linear_acceleration": dict(zip("xyz", a)), "linear_acceleration_covariance": [0] * 9,
                       "orientation_covariance": [-1] + [0] * 8}).encode()


def json_mag(t_ns, m):
    return json.dumps({"header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}},
                       "magnetic_field": dict(zip("xyz", m)), "magnetic_field_covariance": [0] * 9}).encode()


def messages(n):
    for i in range(n):
        t = 1_700_000_000_000_000_000 + i * 10_000_000
        w = (0.01 * math.sin(i), 0.02, -0.01)
        a = (0.1, 0.2 * math.cos(i), 9.8)
        m = (20e-6, 1e-6 * i, 40e-6)
        yield i, t, w, a, m


def mcap_file(json_enc, n=8):
    enc, senc = ("json", "jsonschema") if json_enc else ("cdr", "ros2msg")
    out = MAGIC + rec(0x01, s("ros2") + s("magyq-fuzz-seeds"))
    for sid, name in [(1, "sensor_msgs/msg/Imu"), (2, "sensor_msgs/msg/MagneticField")]:
        out += rec(0x03, struct.pack("<H", sid) + s(name) + s(senc) + struct.pack("<I", 0))
    for cid, sid, topic in [(1, 1, "/imu/data"), (2, 2, "/imu/mag")]:
        out += rec(0x04, struct.pack("<HH", cid, sid) + s(topic) + s(enc) + struct.pack("<I", 0))
    for i, t, w, a, m in messages(n):
        imu = json_imu(t, w, a) if json_enc else cdr_imu(t, w, a)
        mag = json_mag(t, m) if json_enc else cdr_mag(t, m)
        out += rec(0x05, struct.pack("<HIQQ", 1, 2 * i, t, t) + imu)
        if i % 3 != 2:
            out += rec(0x05, struct.pack("<HIQQ", 2, 2 * i + 1, t, t) + mag)
    out += rec(0x0F, struct.pack("<I", 0))
    out += rec(0x02, struct.pack("<QQI", 0, 0, 0))
    return out + MAGIC


put("mcap", "raw_cdr.bin", b"\x00" + mcap_file(False))
put("mcap", "raw_json_logtime.bin", b"\x01" + mcap_file(True))
put("mcap", "raw_cdr_topics_imusync.bin", b"\x06" + mcap_file(False))


def wrapped(flags, json_enc, n=8):
    out = bytes([flags])
    for i, t, w, a, m in messages(n):
        imu = json_imu(t, w, a) if json_enc else cdr_imu(t, w, a)
        mag = json_mag(t, m) if json_enc else cdr_mag(t, m)
        for ch, p in [(0, imu), (1, mag)] + ([(2, b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00")] if i == 2 else []):
            out += bytes([ch | (0 if ch else 40)]) + struct.pack("<H", len(p)) + p
    return out


put("mcap", "wrap_cdr_zstd.bin", wrapped(0x80 | 0x10, False))
put("mcap", "wrap_cdr_lz4_logtime.bin", wrapped(0x80 | 0x20 | 0x01, False))
put("mcap", "wrap_json_unchunked.bin", wrapped(0x80 | 0x30 | 0x08, True))
put("mcap", "wrap_json_topics.bin", wrapped(0x80 | 0x08 | 0x04, True))
