//! `magyq tune`: search specs, key editing through the real config path, the filter objective
//! on bundled BROAD trials, and the command end to end with `--cv 2` and a resumed state.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use magyq::eval::Recording;
use magyq::eval::compare::{CompareOptions, ConfigEntry, compare};
use magyq::eval::report::Metric;
use magyq::tune::{DatasetRecordings, FilterObjective, Objective, SearchSpec, TuneError};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn spec_with(body: &str) -> Result<SearchSpec, TuneError> {
    magyq::link_all_parts();
    let base = std::fs::read_to_string(repo("configs/mekf.toml")).unwrap();
    SearchSpec::parse(body, "s.toml", |b| {
        assert_eq!(b, "mekf.toml");
        Ok(("mekf.toml".into(), base.clone()))
    })
}

const HEAD: &str = "base = \"mekf.toml\"\n";

/// `magyq tune --search <spec> --dataset broad --path <data>`, more arguments to follow.
fn tune_on(spec: &Path, data: &Path) -> Command {
    let mut cmd = magyq();
    cmd.arg("tune").arg("--search").arg(spec).args(["--dataset", "broad", "--path"]).arg(data);
    cmd
}

/// `magyq compare --configs configs/gyint.toml --input <data>`, more arguments to follow.
fn compare_gyint(data: &Path) -> Command {
    let mut cmd = magyq();
    cmd.arg("compare").arg("--configs").arg(repo("configs/gyint.toml")).arg("--input").arg(data);
    cmd
}

#[test]
fn the_shipped_search_spec_parses_against_its_base() {
    magyq::link_all_parts();
    let spec = SearchSpec::from_file(&repo("configs/search/mekf.toml")).unwrap();
    let keys: Vec<&str> = spec.parameters.iter().map(|p| p.key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "filter.updates[0].sigma_m_s2",
            "filter.updates[1].sigma_ut",
            "filter.process.gyro_noise_rad_s_sqrt_hz"
        ]
    );
    assert_eq!(spec.base_values(), [0.5, 3.0, 5e-4]);
    assert_eq!(spec.parameters[2].array_len, Some(3));
    assert!(spec.parameters.iter().all(|p| p.range.log), "log is the default over decades");
    assert_eq!(spec.datasets["broad"].weight, 1.0);
}

#[test]
fn edited_configs_build_through_the_normal_path_and_keep_comments() {
    let spec = spec_with(&format!(
        "{HEAD}[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.3, 30.0]\n\
         [[parameters]]\nkey = \"filter.process.gyro_noise_rad_s_sqrt_hz\"\nbounds = [1e-5, 1e-2]\n\
         log = false\n"
    ))
    .unwrap();
    assert!(!spec.parameters[1].range.log);
    let text = spec.config_text(&[1.25, 2e-4]).unwrap();
    let entry = ConfigEntry::from_toml(&text, "t").unwrap();
    let v: toml::Value = toml::from_str(&entry.toml).unwrap();
    assert_eq!(v["filter"]["updates"][1]["sigma_ut"].as_float(), Some(1.25));
    assert_eq!(v["filter"]["updates"][0]["sigma_m_s2"].as_float(), Some(0.5), "untouched");
    let noise = v["filter"]["process"]["gyro_noise_rad_s_sqrt_hz"].as_array().unwrap();
    assert!(noise.iter().all(|x| x.as_float() == Some(2e-4)) && noise.len() == 3);
    assert!(text.contains("# µT, σ_m; R = σ_m² I · r_inflation"), "inline comment kept");
    let tuned = spec.tuned_file(&[1.25, 2e-4], &["tuned here".into()]).unwrap();
    assert!(tuned.starts_with("# tuned here\n") && tuned.contains("name = \"mekf_tuned\""));
    assert_eq!(ConfigEntry::from_toml(&tuned, "t").unwrap().name, "mekf_tuned");
}

#[test]
fn spec_errors_name_the_line_and_the_key() {
    let e = |body: &str| spec_with(&format!("{HEAD}{body}")).unwrap_err().to_string();
    let m = e("[[parameters]]\nkey = \"filter.updates[5].sigma_ut\"\nbounds = [0.1, 1.0]\n");
    assert!(
        m.starts_with("s.toml:3: filter.updates[5].sigma_ut: ") && m.contains("has 2 tables"),
        "{m}"
    );
    let m = e("[[parameters]]\nkey = \"filter.updates[1].sigma_uT\"\nbounds = [0.1, 10.0]\n");
    assert!(m.contains("s.toml:3:") && m.contains("key \"sigma_uT\" not found"), "{m}");
    let m = e(
        "[[parameters]]\nkey = \"filter.updates[1].chi2_gate\"\nbounds = [1.0, 100.0]\n\n[[parameters]]\nkey = \"filter.updates[1].kind\"\nbounds = [0.1, 1.0]\n",
    );
    assert!(m.contains("s.toml:7:") && m.contains("is a string"), "{m}");
    let m = e(
        "[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.0, 10.0]\nlog = false\n",
    );
    assert!(m.contains("at the bound 0") && m.contains("filter.updates[1].sigma_ut"), "{m}");
    let m = e("[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.1, 1.0]\n");
    assert!(m.contains("value 3 is outside bounds"), "{m}");
    let m = e("[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbound = [0.1, 10.0]\n");
    assert!(m.starts_with("s.toml:") && m.contains("unknown field `bound`"), "{m}");
    let m = e("[[parameters]]\nkey = \"input.time_scale\"\nbounds = [0.1, 10.0]\n");
    assert!(m.contains("[input] cannot be tuned"), "{m}");
    let m = e(
        "[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.3, 30.0]\n[datasets.vqf]\nweight = 1.0\n",
    );
    assert!(m.contains("unknown dataset"), "{m}");
    let m = e(
        "[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.3, 30.0]\n[optimiser]\nmax_evaluations = 2\n",
    );
    assert!(m.contains("max_evaluations >= 3"), "{m}");
}

fn fixtures(names: &[&str]) -> Vec<Recording> {
    names.iter().map(|n| Recording::file(common::data(&format!("broad/{n}.csv.gz")))).collect()
}

#[test]
fn the_filter_objective_scores_like_compare_and_penalises_failures() {
    let spec = spec_with(&format!(
        "{HEAD}failure_penalty_deg = 99.0\n[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\nbounds = [0.3, 30.0]\n"
    ))
    .unwrap();
    let names = ["33_disturbed_attached_magnet_2cm", "01_undisturbed_slow_rotation_A"];
    let data = vec![DatasetRecordings {
        name: "broad".into(),
        metric: Metric::Broad,
        recordings: fixtures(&names),
    }];
    let obj = FilterObjective::load(&spec, &data).unwrap();
    assert_eq!(obj.recordings().len(), 2);
    let scores = obj.evaluate(&[3.0], &[1, 0]).unwrap();
    let entry = ConfigEntry::from_file(&repo("configs/mekf.toml")).unwrap();
    let report = compare(&[entry], &fixtures(&names), &CompareOptions::default());
    for (s, rec) in scores.iter().zip([1, 0]) {
        let b = report.recordings[rec].runs[0].stats.as_ref().unwrap().broad.unwrap();
        assert_eq!(s.score.to_bits(), b.total_rmse_deg.to_bits(), "same numbers as compare");
        assert!(s.error.is_none());
    }
    // a value the filter rejects is a penalised, counted failure, not an error
    let bad = obj.evaluate(&[-1.0], &[0]).unwrap();
    assert_eq!(bad[0].score, 99.0);
    assert!(bad[0].error.as_deref().unwrap().contains("sigma_ut"), "{:?}", bad[0].error);
}

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

/// A folder with two bundled BROAD trials (no trials.json) and a one-key search spec.
fn tune_setup(dir: &Path) -> (PathBuf, PathBuf) {
    let data = dir.join("broad");
    std::fs::create_dir_all(&data).unwrap();
    for n in ["29_disturbed_stationary_magnet_B", "33_disturbed_attached_magnet_2cm"] {
        let f = format!("{n}.csv.gz");
        std::fs::copy(common::data(&format!("broad/{f}")), data.join(&f)).unwrap();
    }
    std::fs::copy(repo("configs/mekf.toml"), dir.join("mekf.toml")).unwrap();
    let spec = dir.join("search.toml");
    std::fs::write(
        &spec,
        "base = \"mekf.toml\"\n[[parameters]]\nkey = \"filter.updates[1].sigma_ut\"\n\
         bounds = [0.3, 30.0]\n[optimiser]\nmax_evaluations = 4\ninitial_step = 0.3\n\
         [sensitivity]\ndraws = 2\n",
    )
    .unwrap();
    (spec, data)
}

fn without_timing(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn tune_end_to_end_with_two_fold_cv_and_a_resumed_state() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, data) = tune_setup(dir.path());
    let (out, state) = (dir.path().join("out"), dir.path().join("state.json"));
    let args = |out: &Path| {
        let mut c = magyq();
        c.arg("tune").arg("--search").arg(&spec).args(["--dataset", "broad", "--path"]);
        c.arg(&data)
            .args(["--cv", "2", "--seed", "3", "--state"])
            .arg(&state)
            .arg("--out")
            .arg(out);
        c
    };
    let first = args(&out).assert().success();
    let stdout = String::from_utf8_lossy(&first.get_output().stdout).to_string();
    assert!(stdout.contains("2-fold CV") && stdout.contains("base config (untuned)"), "{stdout}");
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let a = read(&out.join("report.json"));
    let recs = a["recordings"].as_array().unwrap();
    assert_eq!(recs.len(), 2);
    let mut folds: Vec<u64> = recs.iter().map(|r| r["fold"].as_u64().unwrap()).collect();
    folds.sort_unstable();
    assert_eq!(folds, [1, 2], "every recording in one fold");
    assert!(recs.iter().all(|r| r["held_out"].as_f64().is_some()));
    assert_eq!(a["cv"]["k"], 2);
    assert!(a["timing"]["evaluated"].as_u64().unwrap() > 0);
    let tuned = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    magyq::link_all_parts();
    let entry = ConfigEntry::from_toml(&tuned, "tuned.toml").unwrap();
    assert_eq!(entry.name, "mekf_tuned");
    let v: toml::Value = toml::from_str(&tuned).unwrap();
    let sigma = v["filter"]["updates"][1]["sigma_ut"].as_float().unwrap();
    assert_eq!(sigma, a["parameters"][0]["tuned"].as_f64().unwrap());

    // the same run again replays every evaluation from the state file: same report
    let out2 = dir.path().join("out2");
    args(&out2).arg("--quiet").assert().success().stdout("");
    let b = read(&out2.join("report.json"));
    assert_eq!(b["timing"]["evaluated"], 0);
    assert_eq!(b["timing"]["replayed"], a["timing"]["evaluated"]);
    let strip = |v: serde_json::Value| {
        let mut v = without_timing(v);
        v.as_object_mut().unwrap().remove("tuned_config");
        v
    };
    assert_eq!(strip(a), strip(b));

    // another seed is another run: the state file refuses it
    let e = tune_on(&spec, &data)
        .args(["--cv", "2", "--seed", "4", "--quiet", "--state"])
        .arg(&state)
        .arg("--out")
        .arg(dir.path().join("out3"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("belongs to another run"), "{err}");
}

#[test]
fn three_tune_shards_merged_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, data) = tune_setup(dir.path());
    let base = || {
        let mut c = magyq();
        c.arg("tune").arg("--search").arg(&spec).args(["--dataset", "broad", "--path"]);
        c.arg(&data).args(["--cv", "2", "--seed", "3", "--quiet"]);
        c
    };
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let whole = dir.path().join("whole");
    base().arg("--out").arg(&whole).assert().success();
    let mut parts = Vec::new();
    for i in 0..3 {
        let part = dir.path().join(format!("part{i}.json"));
        let out = dir.path().join(format!("shard{i}"));
        base()
            .args(["--shard", &format!("{i}/3"), "--state"])
            .arg(&part)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        assert!(part.exists() && !out.exists(), "a shard writes its state only");
        parts.push(part);
    }
    let merged = dir.path().join("merged");
    base().arg("--merge-states").args(&parts).arg("--out").arg(&merged).assert().success();
    let (a, b) = (read(&whole.join("report.json")), read(&merged.join("report.json")));
    assert_eq!(b["timing"]["evaluated"], 0, "the merge evaluates nothing");
    let strip = |v: serde_json::Value| {
        let mut v = without_timing(v);
        v.as_object_mut().unwrap().remove("tuned_config");
        v
    };
    assert_eq!(strip(a), strip(b));
    assert_eq!(
        std::fs::read_to_string(whole.join("tuned.toml")).unwrap(),
        std::fs::read_to_string(merged.join("tuned.toml")).unwrap()
    );
    // without one shard the merge fails and says why
    let e = base()
        .arg("--merge-states")
        .args(&parts[..2])
        .arg("--out")
        .arg(dir.path().join("partial"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("shard"), "{err}");
    // a shard needs a state file to write to
    base().args(["--shard", "0/3"]).assert().code(2);
}

#[test]
fn cv_with_more_folds_than_recordings_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, data) = tune_setup(dir.path());
    let e = tune_on(&spec, &data)
        .args(["--cv", "3", "--quiet", "--out"])
        .arg(dir.path().join("o"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("--cv 3: only 2 recordings"), "{err}");
    let e = compare_gyint(&data).args(["--cv", "3"]).assert().code(2);
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("only 2 recordings"), "{err}");
}

#[test]
fn compare_cv_lists_the_folds_and_says_nothing_was_fitted() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = tune_setup(dir.path());
    let json = dir.path().join("c.json");
    let ok = compare_gyint(&data)
        .args(["--cv", "2", "--seed", "1", "--json"])
        .arg(&json)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&ok.get_output().stdout).to_string();
    assert!(stdout.contains("no parameters fitted: CV = in-sample"), "{stdout}");
    assert!(stdout.contains("| held-out mean (CV) |"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["cv"]["k"], 2);
    assert_eq!(v["cv"]["held_out"][0]["mean"], v["cv"]["in_sample"][0]["mean"]);

    // eval: the same table into cv.md (and cv.json) of its --out
    let out = dir.path().join("eval");
    magyq()
        .args(["eval", "--dataset", "broad", "--quiet", "--path"])
        .arg(&data)
        .arg("--configs")
        .arg(repo("configs/gyint.toml"))
        .args(["--cv", "2", "--out"])
        .arg(&out)
        .assert()
        .success();
    let md = std::fs::read_to_string(out.join("cv.md")).unwrap();
    assert!(
        md.contains("2-fold CV by recording (seed 0)") && md.contains("CV = in-sample"),
        "{md}"
    );
    assert!(out.join("cv.json").is_file());
}
