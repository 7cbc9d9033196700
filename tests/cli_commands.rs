//! The `magyq` commands end to end: demo, compare, eval, print-default, and their error paths.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr, stdout};
use magyq::io::mcap_in::inventory;
use magyq::io::mcap_out::{TRUTH_TF_TOPIC, TRUTH_TOPIC};
use serde_json::Value;

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

const TRIAL_01: &str = "tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz";
const TRIAL_15: &str = "tests/data/broad/15_undisturbed_fast_translation_A.csv.gz";

/// What the demo's sink keeps at `rate_hz`: every sample at least 1/rate after the last kept.
fn decimated(trial: &str, rate_hz: f64) -> Vec<magyq::io::Record> {
    let min_dt_ns = (1e9 / rate_hz).round() as i64;
    let mut last: Option<i64> = None;
    let src = magyq::io::open_input(&repo(trial)).unwrap_or_else(|e| panic!("{e}"));
    let mut kept = Vec::new();
    for r in src {
        let r = r.unwrap_or_else(|e| panic!("{e}"));
        if last.is_none_or(|l| r.sample.t_ns - l >= min_dt_ns) {
            last = Some(r.sample.t_ns);
            kept.push(r);
        }
    }
    kept
}

#[test]
fn demo_runs_the_shipped_configs_and_writes_table_plots_and_estimates() {
    let cwd = tempfile::tempdir().expect("tempdir");
    let out = code(
        magyq().current_dir(cwd.path()).env("MAGYQ_DATA", repo("tests/data/broad")).args([
            "demo",
            "--only",
            "gyint",
            "--only",
            "madgwick",
            "--estimate-rate-hz",
            "5",
        ]),
        0,
    );
    let text = stdout(&out);
    assert!(text.contains("| recording | madgwick | gyint |"), "{text}");
    assert!(text.contains("| 33_disturbed_attached_magnet_2cm |"), "{text}");
    assert!(text.contains("4 from") && text.contains("1 simulated"), "{text}");
    assert!(text.contains("**mean (5)**") && text.contains("ns/sample"), "{text}");
    assert!(text.contains("wrote to magyq-demo/"), "{text}");
    assert!(text.contains("estimates/<recording>.mcap"), "{text}");
    let dir = cwd.path().join("magyq-demo");
    for f in [
        "comparison.md",
        "comparison.json",
        "heading_error_01_undisturbed_slow_rotation_A.svg",
        "heading_error_sim_handheld_walk.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // the PDR part (Figs 11–13): the heading configs of the run (here only GyInt) on the same
    // steps of the simulated walk, beside the truth
    let md = std::fs::read_to_string(dir.join("comparison.md")).expect("comparison.md");
    let pdr_part = &md[md.find("## PDR on the simulated walk").expect("PDR part")..];
    let pdr_row = pdr_part.lines().find(|l| l.starts_with("| gyint | ")).expect("PDR row");
    let cells: Vec<&str> = pdr_row.split('|').map(str::trim).collect();
    let steps: Vec<f64> =
        cells[2].replace(['(', ')'], "").split(' ').map(|v| v.parse().expect("steps")).collect();
    assert!((steps[0] - steps[1]).abs() <= 0.01 * steps[1], "{pdr_row}");
    let final_m: f64 = cells[5].parse().expect("final error");
    assert!(final_m.is_finite() && final_m < 20.0, "{pdr_row}");
    let pdr_svg = std::fs::read_to_string(dir.join("pdr_sim_walk.svg")).expect("PDR plot");
    assert!(pdr_svg.contains(">truth<") && pdr_svg.contains(">gyint<"), "legend");
    assert!(!pdr_svg.contains(">magyq<"), "MAGYQ was not in --only");
    let svg =
        std::fs::read_to_string(dir.join("heading_error_15_undisturbed_fast_translation_A.svg"))
            .expect("plot written");
    assert!(svg.contains("Heading error") && svg.contains("time (s)") && svg.contains("gyint"));
    let json = read_json(&dir.join("comparison.json"));
    assert_eq!(json["configs"].as_array().map(Vec::len), Some(2));
    let recordings = json["recordings"].as_array().expect("recordings");
    assert_eq!(recordings.len(), 5);

    // the simulated walk: a table row scored against its truth (every sample scored)
    let sim = recordings.iter().find(|r| r["name"] == "sim_handheld_walk").expect("sim row");
    assert!(sim["description"].as_str().is_some_and(|d| d.contains("magyq_sim")), "{sim}");
    let row = text.lines().find(|l| l.starts_with("| sim_handheld_walk |")).expect("sim row");
    assert!(!row.contains("error") && row.matches(" / ").count() == 4, "{row}");
    for run in sim["runs"].as_array().expect("runs") {
        let broad = &run["stats"]["broad"];
        let n = broad["n_scored"].as_u64().expect("scored");
        let rows = run["stats"]["rows"].as_u64().expect("rows");
        let init = run["stats"]["initialised_at"].as_u64().expect("initialised");
        assert_eq!(n, rows - init, "{}: every sample after the start is scored", run["config"]);
        let total = broad["total_rmse_deg"].as_f64().expect("score");
        assert!(total > 0.0 && total < 10.0, "{}: {total}", run["config"]);
    }

    // one MCAP per recording, every filter under its own prefix, the reference once
    assert!(!dir.join("estimates/29_disturbed_stationary_magnet_B").exists(), "no per-run files");
    let trial = "tests/data/broad/29_disturbed_stationary_magnet_B.csv.gz";
    let mcap = dir.join("estimates/29_disturbed_stationary_magnet_B.mcap");
    let inv = inventory(&mcap).unwrap_or_else(|e| panic!("{}: {e}", mcap.display()));
    let kept = decimated(trial, 5.0);
    let rec = &recordings[2];
    assert_eq!(rec["name"], "29_disturbed_stationary_magnet_B");
    let count = |topic: &str| inv.channel(topic).map(|c| c.messages);
    for run in rec["runs"].as_array().expect("runs") {
        let name = run["config"].as_str().expect("name");
        let init = run["stats"]["initialised_at"].as_u64().expect("initialised");
        let estimates = kept.iter().filter(|r| r.index >= init).count() as u64;
        assert_eq!(count(&format!("/magyq/{name}/diagnostics")), Some(kept.len() as u64), "{name}");
        assert_eq!(count(&format!("/magyq/{name}/pose")), Some(estimates), "{name}");
        assert_eq!(count(&format!("/magyq/{name}/tf")), Some(estimates), "{name}");
        let meta = inv.metadata(&format!("magyq.summary.{name}")).expect("summary");
        assert_eq!(meta["complete"], "true", "{name}");
        let config = &inv.metadata(&format!("magyq.config.{name}")).expect("config")["toml"];
        assert!(config.contains(&format!("name = \"{name}\"")), "{config}");
    }
    let with_truth =
        kept.iter().filter(|r| r.truth.is_some_and(|t| t.q_nav_from_body.is_some())).count();
    assert_eq!(count(TRUTH_TOPIC), Some(with_truth as u64), "the reference once, not per filter");
    assert_eq!(count(TRUTH_TF_TOPIC), Some(with_truth as u64));
    assert_eq!(inv.channels.len(), 2 * 3 + 2, "two filters × 3 channels + the reference");
    assert_eq!(inv.metadata("magyq").map(|m| m["layout"].as_str()), Some("per_filter"));
    let tf = inv.channel("/magyq/gyint/tf").and_then(|c| c.first_message.as_deref()).expect("tf");
    let tf: Value = serde_json::from_slice(tf).expect("json");
    assert_eq!(tf["child_frame_id"], "body_gyint");
    let sim_mcap = inventory(dir.join("estimates/sim_handheld_walk.mcap")).expect("sim MCAP");
    let sim_diag = sim_mcap.channel("/magyq/madgwick/diagnostics").map(|c| c.messages);
    assert_eq!(sim_mcap.channel(TRUTH_TOPIC).map(|c| c.messages), sim_diag, "truth everywhere");
}

#[test]
fn demo_csv_estimates_are_per_run_and_no_sim_leaves_the_walk_out() {
    let cwd = tempfile::tempdir().expect("tempdir");
    let data = cwd.path().join("data");
    std::fs::create_dir(&data).expect("mkdir");
    std::fs::copy(repo(TRIAL_15), data.join("a.csv.gz")).expect("copy");
    let out = code(
        magyq().current_dir(cwd.path()).arg("demo").arg("--data").arg(&data).args([
            "--only",
            "gyint",
            "--no-sim",
            "--estimates",
            "csv",
        ]),
        0,
    );
    let text = stdout(&out);
    assert!(!text.contains("sim_handheld_walk") && text.contains("1 recording: 1 from"), "{text}");
    let csv = cwd.path().join("magyq-demo/estimates/a/gyint.csv");
    let table = magyq::io::read_estimate_csv(&csv).unwrap_or_else(|e| panic!("{e}"));
    assert!(table.rows.len() > 100, "{} rows", table.rows.len());
    assert!(!cwd.path().join("magyq-demo/estimates/a.mcap").exists());
}

#[test]
fn demo_without_data_says_where_it_looked() {
    let cwd = tempfile::tempdir().expect("tempdir");
    let out = code(magyq().current_dir(cwd.path()).env_remove("MAGYQ_DATA").arg("demo"), 2);
    let err = stderr(&out);
    assert!(err.contains("tests/data/broad") && err.contains("MAGYQ_DATA"), "{err}");
    code(magyq().current_dir(cwd.path()).env("MAGYQ_DATA", "/no/such/dir").arg("demo"), 2);
    code(
        magyq()
            .current_dir(cwd.path())
            .env("MAGYQ_DATA", repo("tests/data/broad"))
            .args(["demo", "--only", "nope"]),
        2,
    );
}

#[test]
fn compare_prints_the_table_and_writes_json_that_matches_a_direct_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let json_path = dir.path().join("c.json");
    let out = code(
        magyq()
            .arg("compare")
            .arg("--configs")
            .arg(repo("configs/gyint.toml"))
            .arg(repo("configs/madgwick.toml"))
            .arg("--input")
            .arg(repo(TRIAL_01))
            .arg(repo(TRIAL_15))
            .arg("--json")
            .arg(&json_path),
        0,
    );
    let text = stdout(&out);
    assert!(text.contains("| recording | gyint | madgwick |"), "{text}");
    assert!(text.contains("| 01_undisturbed_slow_rotation_A | "), "{text}");
    assert!(text.contains(
        "| config | total RMSE ° | heading RMSE ° | inclination RMSE ° | ns/sample | runs |"
    ));
    let json = read_json(&json_path);
    let run = &json["recordings"][1]["runs"][0];
    assert_eq!(run["config"], "gyint");
    let total = run["stats"]["broad"]["total_rmse_deg"].as_f64().expect("score");
    let direct = common::score_config_on_fixture("gyint.toml", "15_undisturbed_fast_translation_A");
    assert!((total - direct.total_rmse_deg).abs() < 1e-9, "{total} vs {direct:?}");
    assert!(run["stats"]["ns_per_sample"].as_f64().is_some_and(|ns| ns > 0.0));
    assert_eq!(json["means"][0]["n_runs"], 2);
    let cell = format!(
        "{:.2} / {:.2} / {:.2}",
        direct.total_rmse_deg, direct.heading_rmse_deg, direct.inclination_rmse_deg
    );
    assert!(text.contains(&cell), "{cell} in\n{text}");
}

#[test]
fn compare_json_to_stdout_is_pure_json_and_a_folder_is_an_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::copy(repo(TRIAL_15), dir.path().join("a.csv.gz")).expect("copy");
    std::fs::write(dir.path().join("notes.txt"), "not a recording").expect("write");
    let out = code(
        magyq()
            .args(["compare", "--quiet", "--json", "-", "--configs"])
            .arg(repo("configs/gyint.toml"))
            .arg("--input")
            .arg(dir.path()),
        0,
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["recordings"][0]["name"], "a");
    assert!(
        json["recordings"][0]["runs"][0]["stats"]["broad"]["n_scored"]
            .as_u64()
            .is_some_and(|n| n > 1000)
    );
}

#[test]
fn compare_error_paths_have_exit_codes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gyint = repo("configs/gyint.toml");
    // a recording that does not exist: run error
    code(
        magyq().arg("compare").arg("--configs").arg(&gyint).args(["--input", "no/such.csv.gz"]),
        1,
    );
    // a bad config: config error naming the key
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\n[filter]\nkind = \"gyint\"\nbias_from_static_windw = true\n",
    )
    .expect("write");
    let out = code(
        magyq().arg("compare").arg("--configs").arg(&bad).arg("--input").arg(repo(TRIAL_15)),
        2,
    );
    assert!(stderr(&out).contains("bias_from_static_windw"));
    // two configs with one name
    let out = code(
        magyq()
            .arg("compare")
            .arg("--configs")
            .arg(&gyint)
            .arg(&gyint)
            .arg("--input")
            .arg(repo(TRIAL_15)),
        2,
    );
    assert!(stderr(&out).contains("names must be unique"), "{}", stderr(&out));
    // a corrupt recording among good ones: the table is printed, then exit 1 naming file and line
    let broken = dir.path().join("broken.csv");
    std::fs::copy(repo("crates/magyq_io/tests/data/broad_bad_number_row7.csv"), &broken)
        .expect("copy");
    let out = code(
        magyq()
            .arg("compare")
            .arg("--configs")
            .arg(&gyint)
            .arg("--input")
            .arg(repo(TRIAL_15))
            .arg(&broken),
        1,
    );
    assert!(stdout(&out).contains("| broken | error |"), "{}", stdout(&out));
    assert!(stderr(&out).contains("broken.csv:9"), "{}", stderr(&out));
    // usage errors
    code(magyq().args(["compare", "--configs", "x.toml"]), 2);
}

fn broad_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir(dir.path().join("csv")).expect("mkdir");
    for t in [TRIAL_15, "tests/data/broad/33_disturbed_attached_magnet_2cm.csv.gz"] {
        let name = Path::new(t).file_name().expect("name");
        std::fs::copy(repo(t), dir.path().join("csv").join(name)).expect("copy");
    }
    let trials = r#"{"groups": [
        {"name": "all_trials", "level": 0, "category": ""},
        {"name": "undisturbed", "level": 1, "category": ""},
        {"name": "translation", "level": 2, "category": "motion"},
        {"name": "disturbed", "level": 1, "category": ""},
        {"name": "attached_magnet", "level": 2, "category": "disturbance"},
        {"name": "office_environment", "level": 2, "category": "disturbance"}],
      "trials": {
        "15_undisturbed_fast_translation_A": {"groups": ["all_trials", "undisturbed", "translation"]},
        "33_disturbed_attached_magnet_2cm": {"groups": ["all_trials", "disturbed", "attached_magnet"]},
        "37_disturbed_office_A": {"groups": ["all_trials", "disturbed", "office_environment"]}}}"#;
    std::fs::write(dir.path().join("trials.json"), trials).expect("write");
    dir
}

#[test]
fn eval_broad_writes_group_means_markdown_json_and_charts() {
    let data = broad_folder();
    let out_dir = data.path().join("report");
    let out = code(
        magyq()
            .args(["eval", "--dataset", "broad", "--path"])
            .arg(data.path())
            .arg("--configs")
            .arg(repo("configs/gyint.toml"))
            .arg(repo("configs/madgwick.toml"))
            .arg("--out")
            .arg(&out_dir),
        0,
    );
    let text = stdout(&out);
    assert!(text.contains("| group | trials | gyint | madgwick |"), "{text}");
    assert!(text.contains("attached_magnet | 1 |"), "{text}");
    assert!(!text.contains("office_environment"), "groups without present trials are dropped");
    let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report.md");
    assert!(md.contains("# magyq eval — BROAD") && md.contains("## Per trial"));
    let json = read_json(&out_dir.join("report.json"));
    let groups = json["groups"].as_array().expect("groups");
    assert_eq!(groups.len(), 5);
    let all = &groups[0];
    assert_eq!(all["name"], "all_trials");
    let mean_all = all["means"][0]["broad"]["total_rmse_deg"].as_f64().expect("mean");
    let a = common::score_config_on_fixture("gyint.toml", "15_undisturbed_fast_translation_A");
    let b = common::score_config_on_fixture("gyint.toml", "33_disturbed_attached_magnet_2cm");
    assert!((mean_all - (a.total_rmse_deg + b.total_rmse_deg) / 2.0).abs() < 1e-9);
    for f in ["groups.svg", "groups/all_trials.svg", "groups/attached_magnet.svg"] {
        let svg = std::fs::read_to_string(out_dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.contains("BROAD") && svg.contains("gyint") && svg.contains("madgwick"), "{f}");
    }
}

/// A small tyrex-layout recording: static, then turning about the vertical, reference given.
fn tyrex_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir(dir.path().join("merged_100hz")).expect("mkdir");
    let mut csv = String::from(
        "# tyrex benchmarks-attitude-smartphones trial Synth_iPhone5_NoDist_AR; device=iPhone5\n\
         t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_qw,ref_qx,ref_qy,ref_qz,ref_valid\n",
    );
    let bias = [0.1, -0.02, 0.018];
    let (mut yaw, dip) = (0.0f64, 60f64.to_radians());
    for k in 0..3000 {
        let t = k as f64 * 0.01;
        let rate = if t < 10.0 { 0.0 } else { 0.3 * (0.5 * t).sin() };
        // body = ENU rotated by yaw about up: field (north, up components) seen in the body
        let (s, c) = yaw.sin_cos();
        let (bn, bu) = (40.0 * dip.cos(), -40.0 * dip.sin());
        // a little deterministic noise: bit-identical readings would count as held samples
        let n = ((k * 7919) % 1000) as f64 / 1000.0 - 0.5;
        let (mx, my) = (bn * s + 0.05 * n, bn * c - 0.05 * n);
        let half = (yaw - 1.47f64.to_radians()) / 2.0; // reference: true north, D = +1.47° east
        csv.push_str(&format!(
            "{t:.2},{},{},{},0,0,9.81,{mx},{my},{bu},{},0,0,{},1\n",
            bias[0],
            bias[1],
            rate + bias[2],
            half.cos(),
            half.sin()
        ));
        yaw += rate * 0.01;
    }
    std::fs::write(dir.path().join("merged_100hz/Synth_iPhone5_NoDist_AR.csv"), csv)
        .expect("write");
    std::fs::write(
        dir.path().join("trials.json"),
        r#"{"Synth_iPhone5_NoDist_AR": {"user": "synth", "device": "iPhone5", "motion": "ar",
            "magnetic_perturbations": false, "manual_bad_intervals_s": [], "calibration_session": "i5d3"}}"#,
    )
    .expect("write");
    std::fs::write(
        dir.path().join("calibration_gyro_bias.json"),
        r#"{"i5d3": {"mean_rad_s": [0.1, -0.02, 0.018]}}"#,
    )
    .expect("write");
    dir
}

#[test]
fn eval_tyrex_scores_the_mean_angle_with_gyro_calibration() {
    let data = tyrex_folder();
    // GyInt waiting for a static period (the shipped file starts without one after 1 s)
    let shipped = std::fs::read_to_string(repo("configs/gyint.toml")).expect("reads");
    let waiting = shipped
        .replace("timeout_s = 1.0", "timeout_s = 30.0")
        .replace("on_timeout = \"use_current_sample\"", "on_timeout = \"error\"");
    assert_ne!(waiting, shipped, "the shipped start keys changed");
    let config = data.path().join("gyint_waiting.toml");
    std::fs::write(&config, waiting).expect("writes");
    let run = |extra: &[&str], expect: i32| {
        let out_dir = data.path().join("out");
        code(
            magyq()
                .args(["eval", "--dataset", "tyrex", "--quiet", "--path"])
                .arg(data.path())
                .arg("--configs")
                .arg(&config)
                .arg("--out")
                .arg(&out_dir)
                .args(extra),
            expect,
        );
        let json = read_json(&out_dir.join("report.json"));
        assert_eq!(json["dataset"], "tyrex smartphones");
        let names: Vec<&str> = json["groups"]
            .as_array()
            .expect("groups")
            .iter()
            .filter_map(|g| g["name"].as_str())
            .collect();
        assert_eq!(names, ["all_trials", "NoDist", "iPhone5", "iPhone5 NoDist", "ar"]);
        let rec = &json["recordings"][0];
        let description = rec["description"].as_str().unwrap_or_default().to_owned();
        let score = rec["runs"][0]["stats"]["tyrex"]["mean_angle_deg"].as_f64();
        let error = rec["runs"][0]["error"].as_str().unwrap_or_default().to_owned();
        (score, description, error)
    };
    let (calibrated, described, _) = run(&[], 0);
    assert!(
        described.contains("gyro bias (0.10000, -0.02000, 0.01800) rad/s subtracted"),
        "{described}"
    );
    let calibrated = calibrated.expect("tyrex score");
    assert!(calibrated < 0.1, "declination applied with the right sign: {calibrated}");
    // the raw iPhone gyro (0.1 rad/s on x) never looks at rest: GyInt does not start, a failed
    // run (exit 1) that says so
    let (raw, described, error) = run(&["--raw-gyro"], 1);
    assert!(!described.contains("subtracted"), "{described}");
    assert!(raw.is_none(), "{raw:?}");
    assert!(error.contains("never initialised") && error.contains("no static period"), "{error}");
}

#[test]
fn eval_tyrex_defaults_to_the_tyrex_presets() {
    let data = tyrex_folder();
    let out_dir = data.path().join("out");
    code(
        magyq()
            .args(["eval", "--dataset", "tyrex", "--quiet", "--path"])
            .arg(data.path())
            .arg("--out")
            .arg(&out_dir),
        0,
    );
    let json = read_json(&out_dir.join("report.json"));
    let names: Vec<&str> = json["configs"]
        .as_array()
        .expect("configs")
        .iter()
        .filter_map(|c| c["name"].as_str())
        .collect();
    assert_eq!(names.len(), 11, "{names:?}");
    for preset in ["mekf_robust", "magyq_tyrex", "gyint", "marg_ekf", "mekf", "euler_dcm", "quest"]
    {
        assert!(names.contains(&preset), "{preset} in {names:?}");
    }
    assert!(names.contains(&"madgwick") && !names.contains(&"magyq"), "{names:?}");
    let notes = json["notes"].to_string();
    assert!(notes.contains("configs/tyrex/magyq.toml"), "{notes}");
    // given configs are taken as they are
    code(
        magyq()
            .args(["eval", "--dataset", "tyrex", "--quiet", "--path"])
            .arg(data.path())
            .arg("--configs")
            .arg(repo("configs/magyq.toml"))
            .arg("--out")
            .arg(&out_dir),
        0,
    );
    let json = read_json(&out_dir.join("report.json"));
    assert_eq!(json["configs"][0]["name"], "magyq");
}

#[test]
fn eval_error_paths() {
    code(magyq().args(["eval", "--dataset", "broad", "--path", "/no/such/folder"]), 2);
    code(magyq().args(["eval", "--dataset", "euroc", "--path", "."]), 2);
    let data = broad_folder();
    code(
        magyq().args(["eval", "--dataset", "broad", "--trials", "zzz", "--path"]).arg(data.path()),
        2,
    );
    std::fs::write(data.path().join("trials.json"), "{oops").expect("write");
    let out = code(magyq().args(["eval", "--dataset", "broad", "--path"]).arg(data.path()), 1);
    assert!(stderr(&out).contains("trials.json"), "{}", stderr(&out));
}

#[test]
fn print_default_prints_every_kind_and_each_parses_back() {
    let out = code(magyq().args(["print-default", "--list"]), 0);
    let listing = stdout(&out);
    let kinds: Vec<(String, bool)> = {
        let mut filter = false;
        let mut v = Vec::new();
        for line in listing.lines() {
            if !line.starts_with(' ') {
                filter = line.starts_with("filters");
            } else if let Some(k) = line.split_whitespace().next() {
                v.push((k.to_owned(), filter));
            }
        }
        v
    };
    assert!(kinds.len() >= 10, "{listing}");
    let dir = tempfile::tempdir().expect("tempdir");
    for (kind, is_filter) in &kinds {
        let out = code(magyq().args(["print-default", kind]), 0);
        let text = stdout(&out);
        let value: toml::Value =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{kind}: {e}\n{text}"));
        assert!(text.contains(&format!("kind = \"{kind}\"")), "{text}");
        assert!(text.starts_with('#'), "documented header: {text}");
        if *is_filter {
            let f = dir.path().join(format!("{kind}.toml"));
            std::fs::write(&f, &text).expect("write");
            code(magyq().arg("validate").arg(&f), 0);
            assert_eq!(value["name"].as_str(), Some(kind.as_str()));
        } else {
            assert!(value.get("filter").is_some(), "{kind}: placed under [filter…]");
        }
    }
    for must in
        ["ekf", "gyint", "gyro_quaternion", "maru", "qsf_magnetic", "magnetic_field", "rest"]
    {
        assert!(kinds.iter().any(|(k, _)| k == must), "{must} listed");
    }
    let out = code(magyq().args(["print-default", "marru"]), 2);
    assert!(stderr(&out).contains("maru"), "lists the known kinds");
}

#[test]
fn run_plot_draws_the_timeline_of_a_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plot = dir.path().join("run.svg");
    let out = code(
        magyq()
            .args(["run", "--config"])
            .arg(repo("configs/magyq.toml"))
            .arg("--input")
            .arg(repo(TRIAL_15))
            .arg("--output")
            .arg(dir.path().join("o.csv"))
            .arg("--plot")
            .arg(&plot),
        0,
    );
    assert!(stdout(&out).contains("plot: "), "{}", stdout(&out));
    let svg = std::fs::read_to_string(&plot).expect("plot written");
    for needle in [
        "magyq on ",
        "attitude: estimate vs reference",
        "yaw reference",
        "error against the reference",
        "bias estimate: gyro_quat_bias",
        "detector flags",
        "det.mag.in_period",
        "update 0.maru",
    ] {
        assert!(svg.contains(needle), "{needle} missing from the run plot");
    }
    let out = code(
        magyq()
            .args(["run", "--config"])
            .arg(repo("configs/gyint.toml"))
            .arg("--input")
            .arg(repo(TRIAL_15))
            .arg("--output")
            .arg(dir.path().join("o.csv"))
            .args(["--plot", "run.png"]),
        2,
    );
    assert!(stderr(&out).contains("*.svg"), "{}", stderr(&out));
}

/// Regression: an input that does not exist printed its cause twice ("cannot open: No such file
/// or directory (os error 2): No such file or directory (os error 2)"): the error line holds
/// each cause once.
#[test]
fn an_error_line_names_each_cause_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = magyq()
        .args(["run", "--config"])
        .arg(repo("configs/gyint.toml"))
        .args(["--input", "no/such.csv", "--output"])
        .arg(dir.path().join("o.csv"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(err.contains("no/such.csv: cannot open"), "{err}");
    let os = "(os error 2)";
    assert_eq!(err.matches(os).count(), 1, "the cause once: {err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
}
