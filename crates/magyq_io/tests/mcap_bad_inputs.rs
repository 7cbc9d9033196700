//! Broken MCAP inputs: each a clear error naming the file and the position, never a panic.

mod common;

use common::{Bag, TestResult, cdr, repo};
use magyq_io::{InputSpec, IoError, Record, StampSource, Topics, open_input, open_input_with};

const FIXTURE: &str = "tests/data/mcap/broad01_20s_ros2.mcap";

fn read_all(path: &std::path::Path, spec: &InputSpec) -> Result<Vec<Record>, IoError> {
    open_input_with(path, spec)?.collect()
}

fn topics(imu: Option<&str>, mag: Option<&str>) -> InputSpec {
    InputSpec {
        topics: Topics { imu: imu.map(Into::into), mag: mag.map(Into::into) },
        ..InputSpec::default()
    }
}

#[test]
fn truncated_files_are_errors_with_the_byte_offset() -> TestResult {
    let bytes = std::fs::read(repo(FIXTURE))?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("cut.mcap");
    let mut cuts: Vec<usize> = (0..bytes.len()).step_by(4099).collect();
    cuts.extend([1, 7, 8, 9, 30, bytes.len() / 2, bytes.len() - 1]);
    for cut in cuts {
        std::fs::write(&path, &bytes[..cut])?;
        let e = read_all(&path, &InputSpec::default())
            .err()
            .unwrap_or_else(|| panic!("cut {cut}: no error"));
        let text = e.to_string();
        assert!(text.contains("cut.mcap"), "cut {cut}: {text}");
        if cut > 8 {
            assert!(
                matches!(e, IoError::McapFormat { .. }) || matches!(e, IoError::McapTopic { .. }),
                "cut {cut}: {e:?}"
            );
        }
        if cut > bytes.len() / 2 {
            assert!(
                matches!(&e, IoError::McapFormat { offset, reason, messages, .. }
                    if *offset as usize == cut && reason.contains("truncated") && *messages > 0),
                "cut {cut}: {e:?}"
            );
        }
    }
    Ok(())
}

#[test]
fn missing_topic_lists_the_channels() -> TestResult {
    let e = read_all(&repo(FIXTURE), &topics(Some("/imu/data"), Some("/magnetometer")))
        .err()
        .ok_or("error")?;
    let text = e.to_string();
    assert!(matches!(e, IoError::McapTopic { .. }), "{e:?}");
    assert!(text.contains("/magnetometer") && text.contains("input.topics.mag"), "{text}");
    assert!(text.contains("/imu/mag (sensor_msgs/msg/MagneticField, cdr)"), "{text}");
    assert!(text.contains("broad01_20s_ros2.mcap"), "{text}");
    Ok(())
}

#[test]
fn missing_topic_without_summary_is_found_at_the_end() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("nosummary.mcap");
    let opts = mcap::WriteOptions::new()
        .emit_summary_records(false)
        .emit_summary_offsets(false)
        .emit_statistics(false)
        .emit_chunk_indexes(false)
        .emit_message_indexes(false)
        .emit_metadata_indexes(false)
        .emit_attachment_indexes(false);
    let mut bag = Bag::with_options(&path, opts).ros2();
    bag.imu(1, [0.0; 3], [0.0, 0.0, 9.8]);
    bag.finish();
    let e = read_all(&path, &topics(None, Some("/nope"))).err().ok_or("error")?;
    assert!(matches!(&e, IoError::McapTopic { reason, .. } if reason.contains("/nope")), "{e:?}");
    Ok(())
}

#[test]
fn unknown_schema_on_a_mapped_topic() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("schema.mcap");
    let mut bag = Bag::create(&path).ros2();
    bag.channel("/imu/odd", "geometry_msgs/msg/Vector3Stamped", "ros2msg", "cdr");
    bag.channel("/imu/proto", common::IMU_SCHEMA, "protobuf", "protobuf");
    bag.imu(1, [0.0; 3], [0.0, 0.0, 9.8]);
    bag.finish();
    for topic in ["/imu/odd", "/imu/proto"] {
        let e = read_all(&path, &topics(Some(topic), None)).err().ok_or("error")?;
        let text = e.to_string();
        assert!(text.contains(topic) && text.contains("expected sensor_msgs/msg/Imu"), "{text}");
    }
    // no mapping and no sensor_msgs channel at all
    let path2 = dir.path().join("none.mcap");
    let mut bag = Bag::create(&path2);
    bag.channel("/chatter", "std_msgs/msg/String", "ros2msg", "cdr");
    bag.finish();
    let e = read_all(&path2, &InputSpec::default()).err().ok_or("error")?;
    assert!(
        e.to_string().contains("no sensor_msgs/msg/Imu or sensor_msgs/msg/MagneticField channel"),
        "{e}"
    );
    Ok(())
}

#[test]
fn undecodable_message_names_topic_and_index() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("msg.mcap");
    let mut bag = Bag::create(&path).ros2();
    bag.imu(1_000, [0.0; 3], [0.0, 0.0, 9.8]);
    let good = cdr(&common::mag(2_000, [1e-5, 0.0, 0.0]));
    bag.write("/imu/mag", 2_000, &good[..good.len() - 20]);
    bag.finish();
    let e = read_all(&path, &InputSpec::default()).err().ok_or("error")?;
    assert!(
        matches!(&e, IoError::McapMessage { topic, index: 1, log_time_ns: 2_000, .. } if topic == "/imu/mag"),
        "{e:?}"
    );
    Ok(())
}

#[test]
fn time_going_back_beyond_the_window() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("back.mcap");
    let mut bag = Bag::create(&path).ros2();
    for i in 0..200i64 {
        bag.imu(10_000_000_000 + i * 10_000_000, [0.0; 3], [0.0, 0.0, 9.8]);
    }
    bag.imu(10_500_000_000, [0.0; 3], [0.0, 0.0, 9.8]); // 1.49 s back
    bag.finish();
    let e = read_all(&path, &InputSpec::default()).err().ok_or("error")?;
    assert!(
        matches!(&e, IoError::McapTimeOrder { topic, index: 200, t_ns: 10_500_000_000, .. } if topic == "/imu/data"),
        "{e:?}"
    );
    assert!(e.to_string().contains("reorder_window_s = 0.5"), "{e}");
    // a window long enough re-orders it (a repeated stamp is a counted duplicate)
    let spec = InputSpec { reorder_window_s: 2.0, ..InputSpec::default() };
    let mut src = open_input_with(&path, &spec)?;
    let rows: Vec<Record> = src.by_ref().collect::<Result<_, _>>()?;
    assert_eq!(rows.len(), 200);
    assert_eq!(src.stats().duplicate_readings, 2, "gyro and acc of the repeated stamp");
    Ok(())
}

#[test]
fn unset_header_stamps_suggest_log_time() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("zero.mcap");
    let mut bag = Bag::create(&path).ros2();
    for i in 0..3u64 {
        bag.write("/imu/data", 1_000 + i, &cdr(&common::imu(0, [0.0; 3], [0.0, 0.0, 9.8])));
    }
    bag.finish();
    let e = read_all(&path, &InputSpec::default()).err().ok_or("error")?;
    assert!(
        matches!(&e, IoError::McapMessage { index: 0, topic, .. } if topic == "/imu/data"),
        "{e:?}"
    );
    assert!(e.to_string().contains("stamp = \"log_time\""), "{e}");
    let spec = InputSpec { stamp: StampSource::LogTime, ..InputSpec::default() };
    let rows = read_all(&path, &spec)?;
    assert_eq!(rows.iter().map(|r| r.sample.t_ns).collect::<Vec<_>>(), [1_000, 1_001, 1_002]);
    Ok(())
}

#[test]
fn not_an_mcap_file() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("text.mcap");
    std::fs::write(&path, "t_s,gyr_x\n0,1\n")?;
    let e = read_all(&path, &InputSpec::default()).err().ok_or("error")?;
    assert!(
        matches!(&e, IoError::McapFormat { reason, .. } if reason.contains("not an MCAP file")),
        "{e:?}"
    );
    assert!(open_input(&dir.path().join("absent.mcap")).is_err());
    Ok(())
}

#[test]
fn random_corruption_never_panics() -> TestResult {
    let bytes = std::fs::read(repo(FIXTURE))?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("flip.mcap");
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for _ in 0..60 {
        let mut b = bytes.clone();
        for _ in 0..8 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let i = (state as usize) % b.len();
            b[i] ^= (state >> 32) as u8 | 1;
        }
        std::fs::write(&path, &b)?;
        if let Ok(src) = open_input(&path) {
            for r in src {
                if let Err(e) = r {
                    assert!(e.to_string().contains("flip.mcap"), "{e}");
                    break;
                }
            }
        }
    }
    Ok(())
}

/// A bag whose `/imu` topic is `imu` (schema, message encoding, messages) beside a good
/// magnetometer topic; with or without summary section.
fn bag_with_odd_imu(path: &std::path::Path, imu: Option<(&str, &str, usize)>, summary: bool) {
    let opts = if summary {
        mcap::WriteOptions::new()
    } else {
        mcap::WriteOptions::new()
            .emit_summary_records(false)
            .emit_summary_offsets(false)
            .emit_statistics(false)
    };
    let mut bag = Bag::with_options(path, opts);
    bag.channel("/imu/mag", common::MAG_SCHEMA, "ros2msg", "cdr");
    if let Some((schema, encoding, _)) = imu {
        bag.channel("/imu", schema, "ros2msg", encoding);
    }
    for i in 0..5 {
        let t = 1_000 + i * 10_000_000;
        bag.mag(t, [2e-5, 0.0, 4e-5]);
        if let Some((_, _, n)) = imu
            && (i as usize) < n
        {
            bag.write("/imu", t as u64, &cdr(&common::imu(t, [0.0; 3], [0.0, 0.0, 9.8])));
        }
    }
    bag.finish();
}

#[test]
fn default_mapping_without_a_usable_imu_topic_fails_at_open_listing_the_channels() -> TestResult {
    let dir = tempfile::tempdir()?;
    let cases = [
        (
            "other_schema",
            Some(("geometry_msgs/msg/Vector3Stamped", "cdr", 5)),
            "/imu (geometry_msgs/msg/Vector3Stamped, cdr): 5 messages",
        ),
        (
            "no_messages",
            Some((common::IMU_SCHEMA, "cdr", 0)),
            "/imu (sensor_msgs/msg/Imu, cdr): 0 messages",
        ),
        (
            "unknown_encoding",
            Some((common::IMU_SCHEMA, "protobuf", 5)),
            "/imu (sensor_msgs/msg/Imu, protobuf): 5 messages",
        ),
        ("absent", None, ""),
    ];
    for (name, imu, listed) in cases {
        for summary in [true, false] {
            let path = dir.path().join(format!("{name}_{summary}.mcap"));
            bag_with_odd_imu(&path, imu, summary);
            // the error comes from opening, before any record is read
            let e = open_input_with(&path, &InputSpec::default()).err().ok_or("no error")?;
            let text = e.to_string();
            let case = format!("{name}, summary {summary}: {text}");
            assert!(matches!(e, IoError::McapTopic { .. }), "{case}");
            assert!(text.contains("sensor_msgs/msg/Imu") && text.contains("topics.imu"), "{case}");
            assert!(
                text.contains("/imu/mag (sensor_msgs/msg/MagneticField, cdr): 5 messages"),
                "{case}"
            );
            assert!(text.contains(listed), "{case}");
        }
    }
    Ok(())
}
