//! `magyq simulate` writes a magyq-sim CSV that `magyq run` reads and scores.
#![allow(clippy::unwrap_used)]

use assert_cmd::Command;

fn scenario(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    let profile =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sensors/adis16488.toml");
    let text = format!(
        "name = \"cli\"\nseed = 3\n[sensors]\nprofile = \"{}\"\n{body}",
        profile.display().to_string().replace('\\', "/")
    );
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// `magyq simulate --quiet` of `scenario` into `output` (must succeed).
fn simulate(scenario: &std::path::Path, output: &std::path::Path) {
    Command::cargo_bin("magyq")
        .unwrap()
        .args(["simulate", "--quiet", "--scenario"])
        .arg(scenario)
        .arg("--output")
        .arg(output)
        .assert()
        .success();
}

/// `magyq simulate` of `scenario` into `output`, refused with exit 2; its stderr.
fn simulate_refused(scenario: &std::path::Path, output: &std::path::Path) -> String {
    let assert = Command::cargo_bin("magyq")
        .unwrap()
        .args(["simulate", "--scenario"])
        .arg(scenario)
        .arg("--output")
        .arg(output)
        .assert()
        .code(2);
    String::from_utf8_lossy(&assert.get_output().stderr).into_owned()
}
/// `magyq run` of configs/gyint.toml on `input` into `est` (must succeed); its stdout.
fn run_gyint(input: &std::path::Path, est: &std::path::Path) -> String {
    let config = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/gyint.toml");
    let assert = Command::cargo_bin("magyq")
        .unwrap()
        .args(["run", "--config"])
        .arg(&config)
        .arg("--input")
        .arg(input)
        .arg("--output")
        .arg(est)
        .assert()
        .success();
    String::from_utf8_lossy(&assert.get_output().stdout).into_owned()
}

#[test]
fn simulate_then_run() {
    let dir = tempfile::tempdir().unwrap();
    let phases = "[[phases]]\nkind = \"table\"\nduration_s = 5.0\n[[phases]]\nkind = \"pick_up\"\n\
                  [[phases]]\nkind = \"walk\"\nwaypoints_m = [[15.0, 0.0], [15.0, 10.0]]\n";
    let sc = scenario(dir.path(), phases);
    let out = dir.path().join("sim.csv.gz");
    let assert = Command::cargo_bin("magyq")
        .unwrap()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("--output")
        .arg(&out)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    assert!(text.contains("samples at 100 Hz") && text.contains("ADIS16488"), "{text}");
    let est = dir.path().join("est.csv");
    let text = run_gyint(&out, &est);
    assert!(text.contains("magyq-sim CSV") && text.contains("RMSE"), "{text}");
    assert!(est.exists());
}

#[test]
fn a_bad_scenario_is_a_config_error_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "[[phases]]\nkind = \"stand\"\nduration_s = -1.0\n");
    let out = dir.path().join("sim.csv");
    let err = simulate_refused(&sc, &out);
    assert!(err.contains("phases[0].duration_s"), "{err}");
    assert!(!out.exists(), "no output on error");
}

#[test]
fn simulate_to_mcap_writes_a_ros2_bag_that_run_reads_with_the_default_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let phases = "[[phases]]\nkind = \"table\"\nduration_s = 3.0\n[[phases]]\nkind = \"pick_up\"\n";
    let sc = scenario(dir.path(), phases);
    let bag = dir.path().join("walk.mcap");
    simulate(&sc, &bag);
    let inv = magyq::io::mcap_in::inventory(&bag).unwrap();
    let imu = inv.channel("/imu/data").unwrap();
    let mag = inv.channel("/imu/mag").unwrap();
    let truth = inv.channel(magyq::io::mcap_out::TRUTH_TOPIC).unwrap();
    assert_eq!(
        (imu.schema_name.as_str(), imu.message_encoding.as_str()),
        ("sensor_msgs/msg/Imu", "cdr")
    );
    assert_eq!(mag.schema_name, "sensor_msgs/msg/MagneticField");
    assert!(imu.messages > 300 && mag.messages == imu.messages && truth.messages == imu.messages);
    // the same samples as the CSV of the same scenario
    let csv = dir.path().join("walk.csv");
    simulate(&sc, &csv);
    let from_bag: Vec<_> =
        magyq::io::open_input(&bag).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    let from_csv: Vec<_> =
        magyq::io::open_input(&csv).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    assert_eq!(from_bag.len(), from_csv.len());
    for (b, c) in from_bag.iter().zip(&from_csv) {
        assert_eq!(b.sample.t_ns, c.sample.t_ns + magyq::io::mcap_out::SIM_TIME_OFFSET_NS);
        for (x, y) in [(b.sample.gyro_b, c.sample.gyro_b), (b.sample.acc_b, c.sample.acc_b)] {
            assert!((x.unwrap() - y.unwrap()).norm() < 1e-12);
        }
        assert!((b.sample.mag_b_ut.unwrap() - c.sample.mag_b_ut.unwrap()).norm() < 1e-9);
    }
    let est = dir.path().join("est.csv");
    let text = run_gyint(&bag, &est);
    assert!(text.contains("imu: /imu/data") && text.contains("initialised at sample"), "{text}");
}

#[test]
fn simulate_refuses_an_extension_it_cannot_write() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "[[phases]]\nkind = \"table\"\nduration_s = 1.0\n");
    for name in ["walk.txt", "walk.mcap.gz", "walk"] {
        let out = dir.path().join(name);
        let err = simulate_refused(&sc, &out);
        assert!(err.contains(name) && err.contains("*.csv") && err.contains("*.mcap"), "{err}");
        assert!(!out.exists(), "no file created");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "only the scenario");
}
