//! `--reference-dir` on `magyq compare` and `magyq eval`: a folder of estimate CSVs scored as one
//! more column, with the same metric as the configs; and `tools/peers/vqf_estimates.py` feeding it.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

use std::path::{Path, PathBuf};
use std::process::Command as StdCommand;

use assert_cmd::Command;
use serde_json::Value;

const TRIAL_01: &str = "tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz";
const STEM_01: &str = "01_undisturbed_slow_rotation_A";
const TRIAL_15: &str = "tests/data/broad/15_undisturbed_fast_translation_A.csv.gz";

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Runs and checks the exit code; on failure, one `error: ` line on stderr. Returns stderr.
fn code(cmd: &mut Command, expected: i32) -> String {
    let out = cmd.output().expect("runs");
    let (o, e) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr).into_owned());
    assert_eq!(out.status.code(), Some(expected), "stdout:\n{o}\nstderr:\n{e}");
    if expected != 0 {
        assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
        assert!(e.starts_with("error: "), "{e}");
        assert!(!e.contains("panicked"), "{e}");
    }
    e
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `magyq compare --quiet` of madgwick on trial 01 with the reference folder `dir`.
fn compare_madgwick(dir: &Path) -> Command {
    let mut cmd = magyq();
    cmd.args(["compare", "--quiet", "--configs"]).arg(repo("configs/madgwick.toml"));
    cmd.arg("--input").arg(repo(TRIAL_01)).arg("--reference-dir").arg(dir);
    cmd
}

/// `magyq run` of madgwick on trial 01 into `<dir>/<stem>.csv`, the filter renamed to `name`
/// (a reference column may not share a config's name).
fn reference_from_run(dir: &Path, name: &str) -> PathBuf {
    std::fs::create_dir_all(dir).expect("mkdir");
    let csv = dir.join(format!("{STEM_01}.csv"));
    code(
        magyq()
            .args(["run", "--quiet", "--config"])
            .arg(repo("configs/madgwick.toml"))
            .arg("--input")
            .arg(repo(TRIAL_01))
            .arg("--output")
            .arg(&csv),
        0,
    );
    let text = std::fs::read_to_string(&csv).expect("read");
    let (first, rest) = text.split_once('\n').expect("two lines");
    assert!(first.contains("; filter=madgwick;"), "{first}");
    let first = first.replace("; filter=madgwick;", &format!("; filter={name};"));
    std::fs::write(&csv, format!("{first}\n{rest}")).expect("write");
    csv
}

/// `magyq compare --json` of madgwick on `inputs` with the reference folders; (exit code
/// checked, JSON).
fn compare(tmp: &Path, inputs: &[&str], refs: &[&Path], expected: i32) -> (Value, String) {
    let json = tmp.join("compare.json");
    let mut cmd = magyq();
    cmd.args(["compare", "--quiet", "--tyrex-metric", "--configs"])
        .arg(repo("configs/madgwick.toml"))
        .arg("--input");
    for i in inputs {
        cmd.arg(repo(i));
    }
    for r in refs {
        cmd.arg("--reference-dir").arg(r);
    }
    let err = code(cmd.arg("--json").arg(&json), expected);
    (read_json(&json), err)
}

#[test]
fn a_run_csv_as_reference_scores_exactly_as_the_config() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("madgwick_csv");
    reference_from_run(&dir, "madgwick_csv");
    let (json, _) = compare(tmp.path(), &[TRIAL_01], &[&dir], 0);

    let configs = json["configs"].as_array().expect("configs");
    assert_eq!(configs.len(), 2);
    assert_eq!(configs[1]["name"], "madgwick_csv");
    assert_eq!(configs[1]["reference"], true);
    assert!(configs[0].get("reference").is_none(), "a config is not marked");
    assert!(configs[1]["source"].as_str().unwrap().contains("reference folder"));

    let runs = json["recordings"][0]["runs"].as_array().expect("runs");
    let (filter, reference) = (&runs[0]["stats"], &runs[1]["stats"]);
    assert_eq!(runs[1]["config"], "madgwick_csv");
    for key in ["total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"] {
        let (a, b) = (filter["broad"][key].as_f64().unwrap(), reference["broad"][key].as_f64());
        assert_eq!(Some(a), b, "{key}: bit-for-bit");
    }
    for key in ["n_scored", "n_missing_truth", "n_missing_estimate"] {
        assert_eq!(filter["broad"][key], reference["broad"][key], "{key}");
        assert_eq!(filter["tyrex"][key], reference["tyrex"][key], "{key}");
    }
    for key in ["mean_angle_deg", "mean_yaw_deg", "mean_pitch_deg", "mean_roll_deg"] {
        assert_eq!(filter["tyrex"][key].as_f64(), reference["tyrex"][key].as_f64(), "{key}");
    }
    assert_eq!(filter["rows"], reference["rows"]);
    assert_eq!(filter["initialised_at"], reference["initialised_at"]);
    // no peer.json: no time per sample (NaN, null in JSON)
    assert!(reference["ns_per_sample"].is_null(), "{}", reference["ns_per_sample"]);
    let means = json["means"].as_array().expect("means");
    assert_eq!(means[1]["broad"], means[0]["broad"]);
    assert_eq!(means[1]["n_runs"], 1);

    // peer.json's time per sample fills the speed column
    std::fs::write(
        dir.join("peer.json"),
        format!(r#"{{"filter": "madgwick_csv", "recordings": {{"{STEM_01}": {{"ns_per_sample": 123.5, "rows": 1}}}}}}"#),
    )
    .expect("write");
    let (json, _) = compare(tmp.path(), &[TRIAL_01], &[&dir], 0);
    assert_eq!(json["recordings"][0]["runs"][1]["stats"]["ns_per_sample"], 123.5);
    assert_eq!(json["means"][1]["ns_per_sample"], 123.5);

    // the markdown table has the column
    let out = magyq()
        .args(["compare", "--configs"])
        .arg(repo("configs/madgwick.toml"))
        .arg("--input")
        .arg(repo(TRIAL_01))
        .arg("--reference-dir")
        .arg(&dir)
        .output()
        .expect("runs");
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{table}");
    assert!(table.contains("| recording | madgwick | madgwick_csv |"), "{table}");
    assert!(table.contains("| madgwick_csv |"), "{table}");
}

#[test]
fn a_missing_file_is_a_failed_run_naming_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("ref");
    reference_from_run(&dir, "peer");
    let (json, err) = compare(tmp.path(), &[TRIAL_01, TRIAL_15], &[&dir], 1);
    let missing = "15_undisturbed_fast_translation_A.csv: missing: reference peer has no estimate for recording 15_undisturbed_fast_translation_A";
    assert!(err.contains(missing), "{err}");
    assert!(err.contains("1 of 4 runs failed"), "{err}");
    let run = &json["recordings"][1]["runs"][1];
    assert!(run["error"].as_str().unwrap().contains(missing), "{run}");
    // the other recording is still scored, and the mean says how many runs it has
    assert!(json["recordings"][0]["runs"][1]["stats"]["broad"]["total_rmse_deg"].is_f64());
    assert_eq!(json["means"][1]["n_runs"], 1);
    assert_eq!(json["means"][1]["n_failed"], 1);
}

#[test]
fn wrong_rows_times_and_filter_names_are_errors_naming_file_and_line() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("ref");
    let csv = reference_from_run(&dir, "peer");
    let good = std::fs::read_to_string(&csv).expect("read");
    let lines: Vec<&str> = good.lines().collect();
    let path = csv.display().to_string();

    // one row short
    std::fs::write(&csv, lines[..lines.len() - 1].join("\n") + "\n").expect("write");
    let (_, err) = compare(tmp.path(), &[TRIAL_01], &[&dir], 1);
    let want = format!(
        "{path}: 56939 rows, but recording {STEM_01} has 56940 samples (one row per sample)"
    );
    assert!(err.contains(&want), "{err}");

    // a row at another time (line 10 = sample 7)
    let mut shifted: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let (_, tail) = shifted[9].split_once(',').expect("fields");
    shifted[9] = format!("0.5,{tail}");
    std::fs::write(&csv, shifted.join("\n") + "\n").expect("write");
    let (_, err) = compare(tmp.path(), &[TRIAL_01], &[&dir], 1);
    assert!(
        err.contains(&format!("{path}:10: t_s = 0.5 s, but sample 7 of recording {STEM_01}")),
        "{err}"
    );

    // a row that does not parse: the reader's error, with file and line
    let mut broken = lines.iter().map(|l| l.to_string()).collect::<Vec<_>>();
    broken[4] = broken[4].replacen(',', ",x", 1);
    std::fs::write(&csv, broken.join("\n") + "\n").expect("write");
    let (_, err) = compare(tmp.path(), &[TRIAL_01], &[&dir], 1);
    assert!(err.contains(&format!("{path}:5: column qw")), "{err}");

    // another filter's file in the folder
    std::fs::write(&csv, &good).expect("write");
    let other = good.replacen("; filter=peer;", "; filter=somebody_else;", 1);
    std::fs::write(dir.join("000_first.csv"), &other).expect("write");
    code(&mut compare_madgwick(&dir), 1);
    std::fs::remove_file(dir.join("000_first.csv")).expect("rm");
    std::fs::write(dir.join("zzz_last.csv"), &other).expect("write");
    let (json, _) = compare(tmp.path(), &[TRIAL_01], &[&dir], 0);
    assert_eq!(json["configs"][1]["name"], "peer", "named by the first file");
}

#[test]
fn bad_reference_folders_are_usage_errors() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = |dir: &Path| code(&mut compare_madgwick(dir), 2);
    let err = run(&tmp.path().join("no_such_dir"));
    assert!(err.contains("no_such_dir: not a folder"), "{err}");
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).expect("mkdir");
    assert!(run(&empty).contains("no estimate CSVs"));
    // a column named like a config
    let same = tmp.path().join("same");
    reference_from_run(&same, "madgwick");
    let err = run(&same);
    assert!(err.contains("\"madgwick\"") && err.contains("must be unique"), "{err}");
    // a malformed peer.json
    let peer = tmp.path().join("peer");
    reference_from_run(&peer, "peer");
    std::fs::write(peer.join("peer.json"), "{not json").expect("write");
    assert!(run(&peer).contains("peer.json"));
    std::fs::write(peer.join("peer.json"), r#"{"filter": "other"}"#).expect("write");
    assert!(run(&peer).contains("filter \"other\""));
}

#[test]
fn eval_has_the_reference_column_in_groups_json_and_charts() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("ref");
    reference_from_run(&dir, "madgwick_csv");
    let out = tmp.path().join("eval");
    code(
        magyq()
            .args(["eval", "--dataset", "broad", "--quiet", "--trials", "01_", "--path"])
            .arg(repo("tests/data/broad"))
            .arg("--configs")
            .arg(repo("configs/madgwick.toml"))
            .arg("--reference-dir")
            .arg(&dir)
            .arg("--out")
            .arg(&out),
        0,
    );
    let json = read_json(&out.join("report.json"));
    let group = &json["groups"][0]["means"];
    assert_eq!(group[1]["config"], "madgwick_csv");
    assert_eq!(group[1]["broad"], group[0]["broad"], "same group mean as the config");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(md.contains("| group | trials | madgwick | madgwick_csv |"), "{md}");
    assert!(md.contains("reference column madgwick_csv"), "{md}");
    let svg = std::fs::read_to_string(out.join("groups.svg")).expect("groups.svg");
    assert!(svg.contains("madgwick_csv"), "the chart's legend has the column");
}

fn python_has_vqf() -> bool {
    StdCommand::new("python3")
        .args(["-c", "import numpy, vqf"])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn the_vqf_peer_script_feeds_compare_with_the_published_score() {
    if !python_has_vqf() {
        println!(
            "NOTICE: python3 cannot import numpy and vqf; the VQF peer script test is skipped"
        );
        return;
    }
    let unit = StdCommand::new("python3")
        .args(["-m", "unittest", "discover", "-s"])
        .arg(repo("tools/peers"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("python3 runs");
    assert!(unit.status.success(), "{}", String::from_utf8_lossy(&unit.stderr));
    assert!(String::from_utf8_lossy(&unit.stderr).contains("OK"));

    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("vqf");
    let out = StdCommand::new("python3")
        .arg(repo("tools/peers/vqf_estimates.py"))
        .arg(repo(TRIAL_01))
        .arg("--out")
        .arg(&dir)
        .arg("--quiet")
        .output()
        .expect("python3 runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let peer = read_json(&dir.join("peer.json"));
    let version = peer["vqf_version"].as_str().expect("version").to_owned();
    let entry = &peer["recordings"][STEM_01];
    assert_eq!(entry["rows"], 56940);
    assert_eq!(entry["sampling_time_s"], 0.0035);
    let (json, _) = compare(tmp.path(), &[TRIAL_01], &[&dir], 0);
    assert_eq!(json["configs"][1]["name"], format!("vqf_{version}_defaults"));
    let stats = &json["recordings"][0]["runs"][1]["stats"];
    assert!(stats["ns_per_sample"].as_f64().is_some_and(|ns| ns > 0.0));
    if version == "2.1.2" {
        // shared/data/broad/reference_results/vqf_2.1.2_default_params_ours.json, trial 01
        let want = [1.9857547267341549, 1.8933448172111937, 0.5987358023226936];
        let keys = ["total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"];
        for (key, want) in keys.iter().zip(want) {
            let got = stats["broad"][key].as_f64().expect("score");
            assert!((got - want).abs() < 1e-5, "{key}: {got} vs {want}");
        }
    }
}
