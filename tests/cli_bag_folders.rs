//! `--input` naming a ROS 2 bag folder: its MCAP files are read in order as one recording
//! (from `metadata.yaml`, or by name); an sqlite3 bag is refused with how to convert it.
#![allow(clippy::expect_used)]

mod common;

use std::path::Path;

use assert_cmd::Command;
use common::cli::{code, stderr};
use common::json_mcap::JsonMcap;

/// A JSON MCAP with IMU and magnetometer messages at rest, 100 Hz, samples `range`.
fn write_bag_file(path: &Path, range: std::ops::Range<u32>) {
    let mut w = JsonMcap::create(path);
    let imu = w.channel("/imu", "sensor_msgs/msg/Imu");
    let mag = w.channel("/imu/mag", "sensor_msgs/msg/MagneticField");
    for k in range {
        let t = 1_000_000_000 + u64::from(k) * 10_000_000;
        w.rest_sample(imu, mag, k, t);
    }
    w.finish();
}

fn run(input: &Path, output: &Path) -> Command {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--quiet", "--config"]).arg(common::config("gyint.toml"));
    cmd.arg("--input").arg(input).arg("--output").arg(output);
    cmd
}

/// The estimate rows as text (NaN before initialisation compares equal to itself).
fn rows(path: &Path) -> Vec<String> {
    let table = magyq::io::read_estimate_csv(path).expect("estimate CSV");
    table.rows.iter().map(|r| format!("{r:?}")).collect()
}

#[test]
fn a_bag_folder_is_read_as_one_recording_in_file_order() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_bag_file(&dir.path().join("whole.mcap"), 0..400);
    let whole = dir.path().join("whole.csv");
    code(&mut run(&dir.path().join("whole.mcap"), &whole), 0);

    // split at 2 s, with a metadata.yaml whose order is not the names' order
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).expect("dir");
    write_bag_file(&bag.join("b_first.mcap"), 0..200);
    write_bag_file(&bag.join("a_second.mcap"), 200..400);
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  \
         relative_file_paths:\n    - b_first.mcap\n    - a_second.mcap\n",
    )
    .expect("metadata");
    let out = dir.path().join("bag.csv");
    code(&mut run(&bag, &out), 0);
    let want = rows(&whole);
    assert_eq!(want.len(), 400);
    assert!(rows(&out) == want, "the folder reads like the whole recording");

    // without metadata.yaml: the .mcap files in name order
    let named = dir.path().join("named");
    std::fs::create_dir(&named).expect("dir");
    write_bag_file(&named.join("run_0.mcap"), 0..200);
    write_bag_file(&named.join("run_1.mcap"), 200..400);
    let out = dir.path().join("named.csv");
    code(&mut run(&named, &out), 0);
    assert!(rows(&out) == want, "name order");

    // name order that is not time order is an error naming the file, not a silent jump
    std::fs::remove_file(bag.join("metadata.yaml")).expect("rm");
    let err = stderr(&code(&mut run(&bag, &dir.path().join("x.csv")), 1));
    assert!(err.contains("b_first.mcap") && err.contains("overlap in time"), "{err}");
}

#[test]
fn an_sqlite3_bag_is_refused_with_how_to_convert_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = dir.path().join("old_bag");
    std::fs::create_dir(&bag).expect("dir");
    let mut db = b"SQLite format 3\0".to_vec();
    db.extend([0xff, 0xfe, 0x00, 0x10]);
    std::fs::write(bag.join("old_bag_0.db3"), &db).expect("db3");
    let out = dir.path().join("o.csv");
    for input in [bag.join("old_bag_0.db3"), bag.clone()] {
        let err = stderr(&code(&mut run(&input, &out), 1));
        assert!(err.contains("sqlite3") && err.contains("ros2 bag convert"), "{err}");
        assert!(err.contains("storage_id: mcap"), "{err}");
        assert!(!err.contains("UTF-8") && !err.contains("os error"), "{err}");
    }
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths:\n  \
         - old_bag_0.db3\n",
    )
    .expect("metadata");
    let err = stderr(&code(&mut run(&bag, &out), 1));
    assert!(err.contains("sqlite3") && err.contains("ros2 bag convert"), "{err}");
    assert!(!out.exists());
}
