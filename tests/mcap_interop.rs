//! Interop: a ROS 2 bag written by an independent tool (Python `mcap` + `mcap-ros2-support`,
//! tests/data/mcap/make_ros2_fixture.py) gives the same GyInt and MAGYQ estimates as the same
//! samples read from the BROAD CSV; our MCAP outputs (one filter from `magyq run`, every filter
//! of a recording from `magyq demo`) read back with our reader and, when Python has `mcap`,
//! with Python's.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

mod common;

use std::process::Command;

use assert_cmd::Command as Cmd;
use magyq::eval::FilterConfig;
use magyq::eval::run_filter;
use magyq::filters::Estimate;
use magyq::io::mcap_in::{McapInventory, inventory};
use magyq::io::mcap_out::{DIAGNOSTICS_TOPIC, POSE_TOPIC, TF_TOPIC, TRUTH_TOPIC};
use magyq::io::{Record, open_input};

const FIXTURE: &str = "mcap/broad01_20s_ros2.mcap";
const TRIAL: &str = "broad/01_undisturbed_slow_rotation_A.csv.gz";
const SLICE_NS: i64 = 20_000_000_000;

fn estimates<I: IntoIterator<Item = Result<Record, magyq::io::IoError>>>(
    config: &str,
    input: I,
) -> (Vec<Estimate>, Option<u64>) {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_file(&common::config(config)).unwrap_or_else(|e| panic!("{e}"));
    let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    let report = run_filter(filter.as_mut(), input, |_, est, _| {
        out.push(*est);
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{config}: {e}"));
    (out, report.summary.initialised_at)
}

#[test]
fn ros2_bag_from_python_gives_the_csv_estimates() {
    let mcap = open_input(&common::data(FIXTURE)).unwrap_or_else(|e| panic!("{e}"));
    let csv = open_input(&common::data(TRIAL)).unwrap_or_else(|e| panic!("{e}"));
    let csv: Vec<Record> = csv
        .take_while(|r| r.as_ref().map_or(true, |r| r.sample.t_ns < SLICE_NS))
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("{e}"));
    let mcap: Vec<Record> = mcap.collect::<Result<_, _>>().unwrap_or_else(|e| panic!("{e}"));
    for config in ["gyint.toml", "magyq.toml"] {
        let (a, init_a) = estimates(config, mcap.iter().copied().map(Ok));
        let (b, init_b) = estimates(config, csv.iter().copied().map(Ok));
        assert_eq!(a.len(), 5715, "{config}");
        assert_eq!(a.len(), b.len(), "{config}");
        assert_eq!(init_a, init_b, "{config}: initialised at the same sample");
        assert!(init_a.is_some_and(|i| i < 1000), "{config}: {init_a:?}");
        let mut worst = 0.0f64;
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            match (x.q_nav_from_body, y.q_nav_from_body) {
                (Some(p), Some(q)) => {
                    let d = (p - q).norm().min((p + q).norm());
                    worst = worst.max(d);
                }
                (None, None) => {}
                other => panic!("{config} sample {i}: {other:?}"),
            }
        }
        println!("{config}: largest quaternion difference MCAP vs CSV {worst:e}");
        // the magnetometer went through tesla and back (1 ulp): the rest is bit-identical input
        assert!(worst < 1e-9, "{config}: largest quaternion difference {worst}");
    }
}

fn python_has_mcap() -> bool {
    Command::new("python3").args(["-c", "import mcap"]).output().is_ok_and(|o| o.status.success())
}

#[test]
fn our_mcap_output_reads_back_here_and_in_python() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("est.mcap");
    // a CSV input with truth, so the truth channel is written too
    let assert = Cmd::cargo_bin("magyq")
        .expect("binary")
        .args(["run", "--config"])
        .arg(common::config("gyint.toml"))
        .arg("--input")
        .arg(common::data(TRIAL))
        .arg("--output")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
    assert!(stdout.contains("MCAP"), "{stdout}");
    let inv = inventory(&out).unwrap_or_else(|e| panic!("{e}"));
    let rows = 56_940u64;
    let diag = inv.channel(DIAGNOSTICS_TOPIC).expect("diagnostics");
    assert_eq!((diag.schema_name.as_str(), diag.messages), ("magyq.Diagnostics", rows));
    let pose = inv.channel(POSE_TOPIC).expect("pose");
    let summary = inv.metadata("magyq.summary").expect("summary");
    let init: u64 = summary["initialised_at"].parse().expect("initialised");
    assert_eq!((pose.schema_name.as_str(), pose.messages), ("foxglove.PoseInFrame", rows - init));
    assert_eq!(
        inv.channel(TF_TOPIC).map(|c| c.schema_name.as_str()),
        Some("foxglove.FrameTransform")
    );
    let truth = inv.channel(TRUTH_TOPIC).expect("truth");
    assert_eq!(truth.messages, rows - 162, "BROAD trial 01 has 162 samples without reference");
    let config = &inv.metadata("magyq.config").expect("config")["toml"];
    assert!(config.contains("kind = \"gyint\""), "{config}");

    if let Some(v) = python_cross_check(&out, &inv) {
        assert!(v["topics"][POSE_TOPIC]["first"]["pose"]["orientation"]["w"].is_number());
    }
}

/// Reads `path` with Python's `mcap` (when installed): every topic's schema and message count
/// and the metadata names must equal our reader's; returns Python's JSON.
fn python_cross_check(path: &std::path::Path, inv: &McapInventory) -> Option<serde_json::Value> {
    if !python_has_mcap() {
        println!("NOTICE: python3 cannot import mcap; the Python cross-check is skipped");
        return None;
    }
    let script = common::data("mcap/check_output.py");
    let py = Command::new("python3").arg(&script).arg(path).output().expect("python3 runs");
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let v: serde_json::Value = serde_json::from_slice(&py.stdout).expect("json");
    for c in &inv.channels {
        assert_eq!(v["topics"][&c.topic]["schema"], c.schema_name.as_str(), "{}", c.topic);
        assert_eq!(v["topics"][&c.topic]["count"], c.messages, "{}", c.topic);
    }
    // Python lists topics with messages only
    let with_messages = inv.channels.iter().filter(|c| c.messages > 0).count();
    assert_eq!(v["topics"].as_object().map(|o| o.len()), Some(with_messages));
    let mut names: Vec<&str> = inv.metadata.iter().map(|(n, _)| n.as_str()).collect();
    names.sort_unstable();
    assert_eq!(v["metadata"], serde_json::json!(names));
    Some(v)
}

#[test]
fn the_demo_writes_one_mcap_per_recording_with_every_filter() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = dir.path().join("data");
    std::fs::create_dir(&data).expect("mkdir");
    std::fs::copy(common::data(TRIAL), data.join("trial01.csv.gz")).expect("copy");
    let out = dir.path().join("demo");
    Cmd::cargo_bin("magyq")
        .expect("binary")
        .args(["demo", "--quiet", "--no-sim", "--estimate-rate-hz", "10"])
        .args(["--only", "gyint", "--only", "magyq", "--only", "madgwick"])
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let path = out.join("estimates/trial01.mcap");
    let inv = inventory(&path).unwrap_or_else(|e| panic!("{e}"));
    // what the demo keeps at 10 samples/s: each sample ≥ 100 ms after the last kept one
    let mut last: Option<i64> = None;
    let mut kept = Vec::new();
    for r in open_input(&common::data(TRIAL)).unwrap_or_else(|e| panic!("{e}")) {
        let r = r.unwrap_or_else(|e| panic!("{e}"));
        if last.is_none_or(|l| r.sample.t_ns - l >= 100_000_000) {
            last = Some(r.sample.t_ns);
            kept.push(r);
        }
    }
    let diag_expected = kept.len() as u64;
    let mut diag_counts = Vec::new();
    for name in ["gyint", "magyq", "madgwick"] {
        let ch = |what: &str| {
            let topic = format!("/magyq/{name}/{what}");
            inv.channel(&topic).unwrap_or_else(|| panic!("no channel {topic}")).clone()
        };
        let (pose, tf, diag) = (ch("pose"), ch("tf"), ch("diagnostics"));
        assert_eq!(pose.schema_name, "foxglove.PoseInFrame");
        assert_eq!(tf.schema_name, "foxglove.FrameTransform");
        assert_eq!(diag.schema_name, "magyq.Diagnostics");
        assert_eq!(pose.messages, tf.messages, "{name}");
        assert!(pose.messages > 0 && pose.messages <= diag.messages, "{name}");
        assert_eq!(diag.messages, diag_expected, "{name}");
        diag_counts.push(diag.messages);
        let tf: serde_json::Value =
            serde_json::from_slice(tf.first_message.as_deref().expect("msg")).expect("json");
        assert_eq!(tf["child_frame_id"], format!("body_{name}"));
        assert_eq!(tf["parent_frame_id"], "ned");
        assert_eq!(
            inv.metadata(&format!("magyq.summary.{name}")).expect("summary")["complete"],
            "true"
        );
    }
    assert!(diag_counts.windows(2).all(|w| w[0] == w[1]), "{diag_counts:?}");
    let truth = inv.channel(magyq::io::mcap_out::TRUTH_TOPIC).expect("truth").messages;
    let with_truth = kept.iter().filter(|r| r.truth.is_some_and(|t| t.q_nav_from_body.is_some()));
    assert_eq!(truth, with_truth.count() as u64, "the reference once, not per filter");
    assert_eq!(inv.channels.len(), 3 * 3 + 2);
    python_cross_check(&path, &inv);
}
