//! `--input-map FILE` and `--topics imu=/x,mag=/y` on `run`, `compare` and `eval`: one
//! recording against configs without edited copies. `--topics` over `--input-map` over the
//! config's own `[input]`; bad flags are usage errors naming the flag.
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr};
use common::json_mcap::{JsonMcap, REST_IMU, rest_mag};

/// 3 s at rest, 100 Hz, on two IMU topics (`/left/imu`, `/right/imu`) and one magnetometer:
/// the default mapping cannot choose the IMU.
fn two_imus(path: &Path) {
    let mut w = JsonMcap::create(path);
    let left = w.channel("/left/imu", "sensor_msgs/msg/Imu");
    let right = w.channel("/right/imu", "sensor_msgs/msg/Imu");
    let mag = w.channel("/mag", "sensor_msgs/msg/MagneticField");
    for k in 0..300u32 {
        let t = 1_000_000_000 + u64::from(k) * 10_000_000;
        let (i, m) = (REST_IMU, rest_mag(k));
        w.message(left, k, t, i);
        w.message(right, k, t, i);
        w.message(mag, k, t, &m);
    }
    w.finish();
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// gyint.toml with `extra` appended.
fn config(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let base = std::fs::read_to_string(common::config("gyint.toml")).expect("gyint.toml");
    write(dir, name, &format!("{base}\n{extra}\n"))
}

fn magyq(args: &[&str]) -> Command {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(args);
    cmd
}

fn run(cfg: &Path, input: &Path, out: &Path, flags: &[&str]) -> Command {
    let mut cmd = magyq(&["run", "--quiet", "--config"]);
    cmd.arg(cfg).arg("--input").arg(input).arg("--output").arg(out).args(flags);
    cmd
}

#[test]
fn run_takes_topics_from_the_flags_in_order_of_precedence() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let bag = d.join("two.mcap");
    two_imus(&bag);
    let out = d.join("out.csv");
    let plain = config(d, "plain.toml", "");
    // without a mapping the IMU topic is ambiguous
    let err = stderr(&code(&mut run(&plain, &bag, &out, &[]), 1));
    assert!(err.contains("/left/imu") && err.contains("/right/imu"), "{err}");
    code(&mut run(&plain, &bag, &out, &["--topics", "imu=/left/imu"]), 0);
    code(&mut run(&plain, &bag, &out, &["--topics", "imu=/right/imu,mag=/mag"]), 0);

    // --input-map over the config's [input], --topics over --input-map
    let wrong = config(d, "wrong.toml", "[input]\ntopics = { imu = \"/nope\" }");
    code(&mut run(&wrong, &bag, &out, &[]), 1);
    let map = write(d, "map.toml", "[input]\ntopics = { imu = \"/right/imu\" }\n");
    let map_flag = ["--input-map", map.to_str().expect("utf-8")];
    code(&mut run(&wrong, &bag, &out, &map_flag), 0);
    let bad_map = write(d, "bad_map.toml", "[input]\ntopics = { imu = \"/nope\" }\n");
    let mut flags = vec!["--input-map", bad_map.to_str().expect("utf-8")];
    let err = stderr(&code(&mut run(&plain, &bag, &out, &flags), 1));
    assert!(err.contains("/nope"), "the map is used: {err}");
    flags.extend(["--topics", "imu=/left/imu"]);
    code(&mut run(&plain, &bag, &out, &flags), 0);
}

#[test]
fn bad_flags_are_usage_errors_naming_the_flag() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let bag = d.join("two.mcap");
    two_imus(&bag);
    let (cfg, out) = (config(d, "c.toml", ""), d.join("out.csv"));
    let cases: [(&[&str], &str); 6] = [
        (&["--topics", "gyro=/g"], "--topics \"gyro=/g\": unknown role \"gyro\" (roles: imu, mag)"),
        (&["--topics", "imu"], "--topics \"imu\": \"imu\" is not ROLE=TOPIC"),
        (&["--topics", "imu=/a,imu=/b"], "role \"imu\" is given twice"),
        (&["--input-map", "no/such/map.toml"], "--input-map no/such/map.toml: cannot read"),
        (&["--input-map", "SELF/typo.toml"], "line 2: unknown field `topic`"),
        (&["--input-map", "SELF/neg.toml"], "input.reorder_window_s"),
    ];
    write(d, "typo.toml", "[input]\ntopic = { imu = \"/x\" }\n");
    write(d, "neg.toml", "[input]\nreorder_window_s = -1.0\n");
    for (flags, expected) in cases {
        let flags: Vec<String> =
            flags.iter().map(|f| f.replace("SELF", &d.display().to_string())).collect();
        let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
        let err = stderr(&code(&mut run(&cfg, &bag, &out, &flags), 2));
        assert!(err.contains(expected), "{flags:?}: {err}");
        if flags[0] == "--input-map" {
            assert!(err.contains("--input-map"), "{err}");
        }
    }
    // an output that is the map file is refused
    let map_csv = write(d, "map.csv", "[input]\n");
    let flags = ["--input-map", map_csv.to_str().expect("utf-8")];
    let err = stderr(&code(&mut run(&cfg, &bag, &map_csv, &flags), 2));
    assert!(err.contains("is the input"), "{err}");
}

#[test]
fn compare_and_eval_take_the_mapping_too() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let bag = d.join("two.mcap");
    two_imus(&bag);
    let cfg = config(d, "c.toml", "");
    let compare = |flags: &[&str]| {
        let mut cmd = magyq(&["compare", "--quiet", "--configs"]);
        cmd.arg(&cfg).arg("--input").arg(&bag).args(flags);
        cmd
    };
    code(&mut compare(&[]), 1);
    code(&mut compare(&["--topics", "imu=/left/imu"]), 0);
    let map = write(d, "map.toml", "[input]\ntopics = { imu = \"/right/imu\" }\n");
    code(&mut compare(&["--input-map", map.to_str().expect("utf-8")]), 0);
    let err = stderr(&code(&mut compare(&["--topics", "acc=/a"]), 2));
    assert!(err.contains("--topics"), "{err}");

    // eval on the BROAD fixtures: a map whose CSV columns do not fit makes every run fail
    let eval = |flags: &[&str]| {
        let mut cmd = magyq(&["eval", "--quiet", "--dataset", "broad", "--trials", "01_"]);
        cmd.arg("--path").arg(common::data("broad")).arg("--configs").arg(&cfg);
        cmd.arg("--out").arg(d.join("eval")).args(flags);
        cmd
    };
    code(&mut eval(&[]), 0);
    let csv_map = write(
        d,
        "csv_map.toml",
        "[input.csv]\ntime = { column = \"no_such_column\", unit = \"s\" }\n\
         gyro = { columns = [\"gx\", \"gy\", \"gz\"] }\n",
    );
    let err = stderr(&code(&mut eval(&["--input-map", csv_map.to_str().expect("utf-8")]), 1));
    assert!(err.contains("no_such_column"), "{err}");
    let err = stderr(&code(&mut eval(&["--topics", "imu"]), 2));
    assert!(err.contains("--topics"), "{err}");
}
