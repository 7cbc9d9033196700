//! The run summary names the metric and the samples it covers: BROAD's wording for BROAD
//! inputs only; a recording without a movement mask says that every sample with truth counts.
#![allow(clippy::expect_used)]

mod common;

use std::path::Path;

use assert_cmd::Command;
use common::cli::{code, stdout};

/// 3 s at rest, 100 Hz, with a constant reference quaternion.
fn rest_with_truth(path: &Path) {
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz\n");
    for k in 0..300 {
        let mx = 20.0 + if k % 2 == 0 { 1e-4 } else { -1e-4 };
        text.push_str(&format!("{:.2},0,0,0,0,0,9.81,{mx},0,40,1,0,0,0\n", f64::from(k) * 0.01));
    }
    std::fs::write(path, text).expect("csv");
}

fn config(dir: &Path, truth_extra: &str) -> std::path::PathBuf {
    let base = std::fs::read_to_string(common::config("gyint.toml")).expect("gyint.toml");
    let text = format!(
        "{base}\n[input.csv]\ntime = {{ column = \"t\", unit = \"s\" }}\n\
         gyro = {{ columns = [\"gx\", \"gy\", \"gz\"], unit = \"rad/s\" }}\n\
         acc = {{ columns = [\"ax\", \"ay\", \"az\"], unit = \"m/s2\" }}\n\
         mag = {{ columns = [\"mx\", \"my\", \"mz\"], unit = \"uT\" }}\n\
         truth = {{ columns = [\"qw\", \"qx\", \"qy\", \"qz\"], frame = \"ned\"{truth_extra} }}\n"
    );
    let path = dir.join(format!("c{}.toml", truth_extra.len()));
    std::fs::write(&path, text).expect("config");
    path
}

fn summary(config: &Path, input: &Path, dir: &Path) -> String {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--config"]).arg(config).arg("--input").arg(input);
    cmd.arg("--output").arg(dir.join("out.csv"));
    stdout(&code(&mut cmd, 0))
}

#[test]
fn a_recording_without_a_movement_mask_is_not_called_broad() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("rest.csv");
    rest_with_truth(&input);
    let text = summary(&config(dir.path(), ""), &input, dir.path());
    assert!(!text.contains("BROAD") && !text.contains("movement samples"), "{text}");
    assert!(
        text.contains(
            "RMSE against truth over 250 samples with truth (all samples: this recording has no \
             movement mask): total"
        ),
        "{text}"
    );
    let text = summary(&config(dir.path(), ", scored_from_s = 2.0"), &input, dir.path());
    assert!(text.contains("RMSE against truth over 100 samples with truth with t ≥ 2 s"), "{text}");
}

fn compare(config: &Path, inputs: &[&Path]) -> String {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["compare", "--configs"]).arg(config).arg("--input").args(inputs);
    stdout(&code(&mut cmd, 0))
}

#[test]
fn the_compare_table_names_the_metric_and_samples_of_non_broad_recordings() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("rest.csv");
    rest_with_truth(&input);
    let text = compare(&config(dir.path(), ""), &[&input]);
    assert!(!text.contains("BROAD"), "{text}");
    assert!(
        text.contains(
            "RMSE against truth per recording over every sample with truth (no movement mask), \
             total / heading / inclination (°):"
        ),
        "{text}"
    );
    let text = compare(&config(dir.path(), ", scored_from_s = 2.0"), &[&input]);
    assert!(text.contains("per recording over samples with truth with t ≥ 2 s, total"), "{text}");
    // BROAD recordings keep BROAD's name
    let broad = common::data("broad/01_undisturbed_slow_rotation_A.csv.gz");
    let text = compare(&common::config("gyint.toml"), &[&broad]);
    assert!(text.contains("BROAD RMSE per recording, total / heading / inclination"), "{text}");
}
