//! Reading ROS 2 MCAP: the Python-written fixture, multi-rate merging, JSON channels, stamps.

mod common;

use common::{Bag, TestResult, repo};
use magyq_io::{
    BroadReader, InputSpec, McapReader, Record, StampSource, SyncPolicy, Topics, open_input,
    open_input_with,
};

const FIXTURE: &str = "tests/data/mcap/broad01_20s_ros2.mcap";
const BASE_NS: i64 = 1_700_000_000_000_000_000;

#[test]
fn python_written_ros2_bag_matches_the_csv_slice() -> TestResult {
    let src = open_input(&repo(FIXTURE))?;
    assert!(
        src.describe().contains("imu: /imu/data") && src.describe().contains("mag: /imu/mag"),
        "{}",
        src.describe()
    );
    let from_mcap: Vec<Record> = src.collect::<Result<_, _>>()?;
    let csv = BroadReader::open(repo("tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz"))?;
    let from_csv: Vec<Record> = csv
        .take_while(|r| r.as_ref().map_or(true, |r| r.sample.t_ns < 20_000_000_000))
        .collect::<Result<_, _>>()?;
    assert_eq!(from_mcap.len(), 5715);
    assert_eq!(from_mcap.len(), from_csv.len());
    for (m, c) in from_mcap.iter().zip(&from_csv) {
        assert_eq!(m.index, c.index);
        assert_eq!(m.sample.t_ns, c.sample.t_ns + BASE_NS, "row {}", c.index);
        assert_eq!(m.sample.gyro_b, c.sample.gyro_b, "row {}", c.index);
        assert_eq!(m.sample.acc_b, c.sample.acc_b, "row {}", c.index);
        let (mm, cm) = (m.sample.mag_b_ut.ok_or("mag")?, c.sample.mag_b_ut.ok_or("mag")?);
        assert!((mm - cm).norm() <= 1e-12 * cm.norm(), "row {}: µT → T → µT", c.index);
        assert!(m.truth.is_none());
    }
    Ok(())
}

#[test]
fn log_time_stamps_and_explicit_topics_read_the_same() -> TestResult {
    let spec = InputSpec {
        topics: Topics { imu: Some("/imu/data".into()), mag: Some("/imu/mag".into()) },
        stamp: StampSource::LogTime,
        ..InputSpec::default()
    };
    let a: Vec<Record> = open_input_with(&repo(FIXTURE), &spec)?.collect::<Result<_, _>>()?;
    let b: Vec<Record> = open_input(&repo(FIXTURE))?.collect::<Result<_, _>>()?;
    assert_eq!(a, b);
    Ok(())
}

#[test]
fn streams_from_a_non_seekable_source() -> TestResult {
    struct Pipe(std::fs::File);
    impl std::io::Read for Pipe {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = buf.len().min(777); // small, odd reads
            self.0.read(&mut buf[..n])
        }
    }
    let file = std::fs::File::open(repo(FIXTURE))?;
    let r = McapReader::from_reader("pipe.mcap", Pipe(file), &InputSpec::default())?;
    let rows: Vec<Record> = r.collect::<Result<_, _>>()?;
    let direct: Vec<Record> = open_input(&repo(FIXTURE))?.collect::<Result<_, _>>()?;
    assert_eq!(rows, direct);
    Ok(())
}

/// 100 Hz IMU, 25 Hz magnetometer 3 ms after every 4th IMU stamp, the mag messages logged
/// 20 ms late (after later IMU messages): a merged, re-ordered, multi-rate stream.
fn multirate_bag(path: &std::path::Path) -> usize {
    let mut bag = Bag::create(path).ros2();
    let mut written = 0;
    let mut pending_mag = Vec::new();
    for i in 0..400i64 {
        let t = 1_000_000_000 + i * 10_000_000;
        bag.imu(t, [0.01 * i as f64, 0.0, 0.0], [0.0, 0.0, 9.81]);
        if i % 4 == 0 {
            pending_mag.push(t + 3_000_000);
        }
        pending_mag.retain(|&tm| {
            if tm + 20_000_000 <= t {
                bag.mag(tm, [20e-6, 0.0, 40e-6]);
                written += 1;
                false
            } else {
                true
            }
        });
    }
    bag.finish();
    written
}

#[test]
fn multirate_messages_are_merged_in_time_order() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("multi.mcap");
    let written = multirate_bag(&path);
    // the reader itself merges by exact stamps (`open_input` now applies sync = "auto")
    let mut src = McapReader::open(&path, &InputSpec::default())?;
    let rows: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    let n_mag = rows.iter().filter(|r| r.sample.mag_b_ut.is_some()).count();
    assert_eq!(rows.iter().filter(|r| r.sample.gyro_b.is_some()).count(), 400);
    assert_eq!(n_mag, written);
    assert!(written > 95);
    assert_eq!(rows.len(), 400 + n_mag);
    assert!(rows.windows(2).all(|w| w[0].sample.t_ns < w[1].sample.t_ns), "strictly increasing");
    let mag_only =
        rows.iter().filter(|r| r.sample.mag_b_ut.is_some() && r.sample.gyro_b.is_none()).count();
    assert_eq!(mag_only, n_mag, "mag at its own time stamps");
    let m = rows.iter().find_map(|r| r.sample.mag_b_ut).ok_or("mag")?;
    assert!((m - nalgebra::Vector3::new(20.0, 0.0, 40.0)).norm() < 1e-9, "tesla → µT");
    let stats = src.stats();
    assert_eq!(
        (stats.rows, stats.missing_gyro, stats.messages),
        (rows.len() as u64, n_mag as u64, 400 + n_mag as u64)
    );

    // sync = "imu": one sample per IMU message, the mag reading rides on the next one
    let spec = InputSpec { sync: SyncPolicy::Imu, ..InputSpec::default() };
    let mut src = open_input_with(&path, &spec)?;
    let synced: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    assert_eq!(synced.len(), 400);
    assert!(synced.iter().all(|r| r.sample.gyro_b.is_some()));
    assert_eq!(synced.iter().filter(|r| r.sample.mag_b_ut.is_some()).count(), n_mag);
    assert!(synced.iter().enumerate().all(|(i, r)| r.index == i as u64));
    let s = src.stats();
    assert_eq!((s.rows, s.mag_attached_to_imu, s.missing_gyro), (400, n_mag as u64, 0));
    // attached to the next IMU stamp: 10 ms grid, mag at +3 ms → shifted by 7 ms
    let first = synced.iter().find(|r| r.sample.mag_b_ut.is_some()).ok_or("mag")?;
    assert_eq!(first.sample.t_ns, 1_010_000_000);

    // the default, sync = "auto", sees the magnetometer's own stamps and chooses "imu"
    let mut src = open_input(&path)?;
    let auto: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    assert_eq!(auto, synced);
    assert_eq!(src.stats(), s);
    let text = src.describe();
    assert!(text.contains("[sync = \"auto\" chose \"imu\": "), "{text}");
    // an explicit sync = "exact" is refused with the policies that fit
    let spec = InputSpec { sync: SyncPolicy::Exact, ..InputSpec::default() };
    let err = open_input_with(&path, &spec).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("multi.mcap") && err.contains("sync = \"exact\""), "{err}");
    assert!(err.contains("sync = \"imu\"") && err.contains("\"nearest\""), "{err}");
    Ok(())
}

#[test]
fn json_channels_and_flagged_fields() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("json.mcap");
    let mut bag = Bag::create(&path);
    bag.channel("/imu", common::IMU_SCHEMA, "jsonschema", "json");
    bag.channel("/mag", "", "", "json");
    bag.write("/imu", 5, br#"{"header":{"stamp":{"sec":1,"nanosec":0},"frame_id":"x"},"angular_velocity":{"x":0.1,"y":0.2,"z":0.3},"linear_acceleration":{"x":0,"y":0,"z":9.8},"linear_acceleration_covariance":[-1,0,0,0,0,0,0,0,0]}"#);
    bag.write(
        "/mag",
        6,
        br#"{"header":{"stamp":{"sec":1,"nanosec":0}},"magnetic_field":{"x":2e-5,"y":0,"z":4e-5}}"#,
    );
    bag.finish();
    let spec = InputSpec {
        topics: Topics { imu: None, mag: Some("/mag".into()) },
        ..InputSpec::default()
    };
    let mut src = open_input_with(&path, &spec)?;
    let rows: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    assert_eq!(rows.len(), 1, "same stamp: one sample");
    let s = rows[0].sample;
    assert_eq!(s.t_ns, 1_000_000_000);
    assert_eq!(s.gyro_b, Some(nalgebra::Vector3::new(0.1, 0.2, 0.3)));
    assert_eq!(s.acc_b, None, "covariance[0] = -1: not provided");
    assert!((s.mag_b_ut.ok_or("mag")? - nalgebra::Vector3::new(20.0, 0.0, 40.0)).norm() < 1e-9);
    assert_eq!(src.stats().flagged_unavailable, 1);
    Ok(())
}

#[test]
fn other_topics_are_skipped_and_counted() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("other.mcap");
    let mut bag = Bag::create(&path).ros2();
    bag.channel("/chatter", "std_msgs/msg/String", "ros2msg", "cdr");
    for i in 0..10 {
        let t = 1_000_000_000 + i * 1_000_000;
        bag.imu(t, [0.0; 3], [0.0, 0.0, 9.8]);
        bag.write("/chatter", t as u64, b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00");
    }
    bag.finish();
    let mut src = open_input(&path)?;
    let rows: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    assert_eq!(rows.len(), 10);
    assert_eq!(src.stats().skipped_messages, 10);
    Ok(())
}
