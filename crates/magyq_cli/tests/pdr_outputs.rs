//! `magyq pdr --output track.mcap`, the SVG's reference track, `magyq pdr sim-eval` and
//! `magyq eval --dataset tyrex-pdr`, end to end on the fixtures of tests/data and the shipped
//! scenarios (no ../shared needed).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use magyq_io::mcap_in::inventory;
use magyq_io::mcap_out::{TRACK_ATTITUDE_TOPIC, TRACK_POSITION_TOPIC, TRACK_TOPIC};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn magyq(args: &[&str]) -> ExitCode {
    let mut v = vec!["magyq".to_string()];
    v.extend(args.iter().map(|s| s.to_string()));
    magyq_cli::main_with_args(v)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn tyrex() -> PathBuf {
    root().join("tests/data/tyrex")
}

fn steps_rows(p: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn pdr_track_mcap_reads_back_with_positions_attitude_and_track() {
    let dir = tempfile::tempdir().unwrap();
    let (track, steps) = (dir.path().join("track.mcap"), dir.path().join("steps.csv"));
    let cfg = root().join("configs/pdr/mekf_robust.toml");
    let input = root().join("tests/data/broad/15_undisturbed_fast_translation_A.csv.gz");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&input),
        "--output",
        s(&track),
        "--steps-output",
        s(&steps),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let rows = steps_rows(&steps);
    assert!(rows.len() > 10, "{} steps", rows.len());
    let inv = inventory(&track).unwrap();
    let count = |t: &str| inv.channel(t).map(|c| c.messages);
    assert_eq!(count(TRACK_POSITION_TOPIC), Some(rows.len() as u64));
    assert_eq!(count(TRACK_TOPIC), Some(1));
    let attitude = count(TRACK_ATTITUDE_TOPIC).unwrap();
    assert!(attitude > 100, "{attitude} attitude messages (10 Hz)");
    for t in [TRACK_POSITION_TOPIC, TRACK_ATTITUDE_TOPIC] {
        assert_eq!(inv.channel(t).unwrap().schema_name, "foxglove.PoseInFrame");
    }
    assert_eq!(inv.channel(TRACK_TOPIC).unwrap().schema_name, "foxglove.PosesInFrame");
    let msg: serde_json::Value =
        serde_json::from_slice(inv.channel(TRACK_TOPIC).unwrap().first_message.as_deref().unwrap())
            .unwrap();
    let poses = msg["poses"].as_array().unwrap();
    assert_eq!(poses.len(), rows.len());
    let last = &rows[rows.len() - 1];
    let p = &poses[poses.len() - 1]["position"];
    assert!((p["x"].as_f64().unwrap() - last[4]).abs() < 1e-5, "{p} vs {last:?}");
    assert!((p["y"].as_f64().unwrap() - last[5]).abs() < 1e-5, "{p} vs {last:?}");
    assert_eq!(msg["frame_id"], "ned");
    // a track file of another kind is refused before the run
    let bad = dir.path().join("track.json");
    let code =
        magyq(&["pdr", "--config", s(&cfg), "--input", s(&input), "--output", s(&bad), "--quiet"]);
    assert_eq!(code, ExitCode::from(2));
}

#[test]
fn pdr_plot_draws_the_reference_track_of_a_tyrex_trial() {
    let dir = tempfile::tempdir().unwrap();
    let (track, plot) = (dir.path().join("track.csv"), dir.path().join("track.svg"));
    let cfg = root().join("configs/pdr/mekf_robust.toml");
    let input = tyrex().join("merged_100hz/Thibaud_Nexus5_NoDist_Texting.csv.gz");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&input),
        "--output",
        s(&track),
        "--plot",
        s(&plot),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains(">reference<") && svg.contains(">mekf_robust<"), "legend");
    assert_eq!(svg.matches("<polyline").count(), 2);
    // without a reference (BROAD has none): one track, no legend entry for it
    let broad = root().join("tests/data/broad/15_undisturbed_fast_translation_A.csv.gz");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&broad),
        "--output",
        s(&track),
        "--plot",
        s(&plot),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(!svg.contains(">reference<") && svg.matches("<polyline").count() == 1);
}

#[test]
fn eval_tyrex_pdr_on_the_fixture_trials() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cfg = root().join("configs/pdr/mekf_robust.toml");
    let code = magyq(&[
        "eval",
        "--dataset",
        "tyrex-pdr",
        "--path",
        s(&tyrex()),
        "--configs",
        s(&cfg),
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let md = std::fs::read_to_string(out.join("tyrex_pdr.md")).unwrap();
    assert!(md.contains("| swinging | 1 |") && md.contains("| texting | 1 |"), "{md}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tyrex_pdr.json")).unwrap())
            .unwrap();
    let trials = j["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 2);
    for t in trials {
        let (r, d) = (t["reference_steps"].as_f64().unwrap(), t["detected"].as_f64().unwrap());
        // 25 s of walking at 1.3–1.9 steps/s; detector and reference within 15 % of each other
        assert!((25.0..60.0).contains(&r), "{t}");
        assert!((d - r).abs() <= 0.15 * r, "{t}");
        // the track stays within a few metres of Qualisys (a 10 m room)
        assert!(t["mean_track_error_m"].as_f64().unwrap() < 4.0, "{t}");
        // the step length was fitted on the other trial (leave one out), not left at the default
        assert_ne!(t["step_length"]["a"].as_f64().unwrap(), 0.2, "{t}");
    }
    // a PDR config without a heading filter cannot make a track; none at all is refused too
    let steps_only = root().join("configs/pdr/steps_only.toml");
    let path = tyrex();
    for args in [vec!["--configs", s(&steps_only)], vec![]] {
        let mut a = vec!["eval", "--dataset", "tyrex-pdr", "--path", s(&path), "--quiet"];
        a.extend(args);
        a.extend(["--out", s(&out)]);
        assert_eq!(magyq(&a), ExitCode::from(2));
    }
}

#[test]
fn sim_eval_scores_every_heading_config_against_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let sc = |n: &str| root().join("configs/scenarios").join(n);
    // no --configs: every shipped attitude config
    let code = magyq(&[
        "pdr",
        "sim-eval",
        "--scenario",
        s(&sc("walk_texting.toml")),
        "--calibration",
        s(&sc("walk_pdr_calibration.toml")),
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sim_pdr.json")).unwrap()).unwrap();
    let (n, walked) = (j["true_steps"].as_f64().unwrap(), j["walked_m"].as_f64().unwrap());
    let rows = j["rows"].as_array().unwrap();
    let mut names: Vec<&str> = rows.iter().map(|r| r["config"].as_str().unwrap()).collect();
    names.sort_unstable();
    let mut shipped: Vec<String> = std::fs::read_dir(root().join("configs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_owned())
        .collect();
    shipped.sort_unstable();
    assert_eq!(names, shipped, "a row for every shipped attitude config");
    for r in rows {
        let sc = &r["score"];
        assert!((sc["steps"].as_f64().unwrap() - n).abs() <= 0.01 * n, "{r}");
        assert!((sc["distance_m"].as_f64().unwrap() - walked).abs() <= 0.01 * walked, "{r}");
    }
    let row = |name: &str| rows.iter().find(|r| r["config"] == name).unwrap();
    let magyq_final = row("magyq")["score"]["final_error_m"].as_f64().unwrap();
    assert!(magyq_final <= 0.02 * walked, "MAGYQ final error {magyq_final} m of {walked} m");
    let md = std::fs::read_to_string(out.join("sim_pdr.md")).unwrap();
    assert!(md.contains("| magyq |") && md.contains("| gyint |"), "{md}");
    let bad = magyq(&["pdr", "sim-eval", "--scenario", "nope.toml", "--calibration", "x.toml"]);
    assert_eq!(bad, ExitCode::from(2));
}
