//! `magyq pdr`, `magyq pdr calibrate` and `magyq eval --dataset oxford` end to end on the
//! fixtures of tests/data (no ../shared needed).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn oxford() -> PathBuf {
    root().join("tests/data/oxford-step-counter")
}

fn magyq(args: &[&str]) -> ExitCode {
    let mut v = vec!["magyq".to_string()];
    v.extend(args.iter().map(|s| s.to_string()));
    magyq_cli::main_with_args(v)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn eval_oxford_on_the_fixture_walks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let code = magyq(&[
        "eval",
        "--dataset",
        "oxford",
        "--path",
        s(&oxford()),
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let md = std::fs::read_to_string(out.join("oxford.md")).unwrap();
    assert!(md.contains("| user1_hand | 50 |"), "{md}");
    assert!(md.contains("mean absolute error %"), "{md}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("oxford.json")).unwrap()).unwrap();
    let traces = j["traces"].as_array().unwrap();
    assert_eq!(traces.len(), 2);
    for t in traces {
        // 30 s excerpts: the pocket one starts with two long intervals that the missed-step rule
        // fills (+3 of 51; the whole walk is +1 of 337)
        assert!(t["error_pct"].as_f64().unwrap().abs() <= 6.0, "{t}");
        // two users: each one's walk is also counted with parameters chosen on the other
        assert!(t["held_out_detected"].as_u64().is_some(), "{t}");
    }
    assert_eq!(traces[1]["app_steps"], 58);
    assert_eq!(traces[1]["hw_steps"], 58);
    assert!(traces[0]["hw_steps"].is_null());
    assert_eq!(j["folds"].as_array().unwrap().len(), 2);
}

#[test]
fn eval_oxford_refuses_a_missing_folder_and_attitude_options() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope");
    assert_eq!(
        magyq(&["eval", "--dataset", "oxford", "--path", s(&missing), "--quiet"]),
        ExitCode::from(2)
    );
    let out = dir.path().join("o");
    assert_eq!(
        magyq(&[
            "eval",
            "--dataset",
            "oxford",
            "--path",
            s(&oxford()),
            "--cv",
            "3",
            "--out",
            s(&out),
            "--quiet"
        ]),
        ExitCode::from(2)
    );
}

fn trace(name: &str) -> PathBuf {
    std::fs::read_dir(oxford())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_str().unwrap().starts_with(name))
        .unwrap()
}

#[test]
fn pdr_steps_only_on_an_accelerometer_recording() {
    let dir = tempfile::tempdir().unwrap();
    let track = dir.path().join("track.csv");
    let steps = dir.path().join("steps.csv");
    let plot = dir.path().join("track.svg");
    let cfg = root().join("configs/pdr/steps_only.toml");
    let map = oxford().join("input_map.toml");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&trace("user1_hand")),
        "--input-map",
        s(&map),
        "--output",
        s(&track),
        "--steps-output",
        s(&steps),
        "--plot",
        s(&plot),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let text = std::fs::read_to_string(&steps).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "# magyq pdr config=steps_only");
    assert_eq!(lines.next().unwrap(), "t_s,freq_hz,length_m,heading_rad,north_m,east_m");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 50 ground-truth steps in the excerpt
    assert!((48..=52).contains(&rows.len()), "{} steps", rows.len());
    for r in &rows {
        assert_eq!(r.len(), 6);
        let f: f64 = r[1].parse().unwrap();
        let l: f64 = r[2].parse().unwrap();
        // the first step after a turn or pause may see a long interval
        assert!((0.5..3.5).contains(&f) && (0.3..1.2).contains(&l), "{r:?}");
        assert_eq!(&r[3..], ["NaN", "NaN", "NaN"]);
    }
    assert!(std::fs::read_to_string(&track).unwrap().lines().count() >= rows.len() + 2);
    assert!(std::fs::read_to_string(&plot).unwrap().starts_with("<svg"));
}

#[test]
fn pdr_refuses_an_input_without_accelerometer_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("gyro_only.toml");
    std::fs::write(
        &map,
        "[input.csv]\nheader = false\ntime = { column = 0, unit = \"ns\" }\ngyro = { columns = [1, 2, 3], unit = \"rad/s\" }\n",
    )
    .unwrap();
    let track = dir.path().join("track.csv");
    let cfg = root().join("configs/pdr/steps_only.toml");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&trace("user1_hand")),
        "--input-map",
        s(&map),
        "--output",
        s(&track),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::from(1));
    assert!(!track.exists());
}

#[test]
fn pdr_refuses_a_bad_config_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "name = \"x\"\n[detector]\nconfirm_step = 3\n").unwrap();
    let track = dir.path().join("track.csv");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&cfg),
        "--input",
        s(&trace("user1_hand")),
        "--output",
        s(&track),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::from(2));
}

#[test]
fn pdr_with_a_heading_filter_on_a_broad_recording() {
    // BROAD trial 15 (fast translations by hand): every step row has a heading and a position.
    let dir = tempfile::tempdir().unwrap();
    let track = dir.path().join("track.csv");
    let steps = dir.path().join("steps.csv");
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
    let text = std::fs::read_to_string(&steps).unwrap();
    for l in text.lines().skip(2) {
        let r: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(r.iter().all(|v| v.is_finite()), "{l}");
    }
}

#[test]
fn calibrate_fits_a_from_a_walk_of_known_length() {
    let dir = tempfile::tempdir().unwrap();
    let frag = dir.path().join("fit.toml");
    let cfg = root().join("configs/pdr/steps_only.toml");
    let map = oxford().join("input_map.toml");
    let walk = format!("{}=35.0", s(&trace("user1_hand")));
    let code = magyq(&[
        "pdr",
        "calibrate",
        "--config",
        s(&cfg),
        "--input-map",
        s(&map),
        "--walk",
        &walk,
        "--output",
        s(&frag),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let text = std::fs::read_to_string(&frag).unwrap();
    let v: toml::Table = toml::from_str(&text).unwrap();
    let sl = v["step_length"].as_table().unwrap();
    let (h, a, b, c) = (
        sl["height_m"].as_float().unwrap(),
        sl["a"].as_float().unwrap(),
        sl["b"].as_float().unwrap(),
        sl["c"].as_float().unwrap(),
    );
    assert_eq!((h, b, c), (1.75, 0.05, 0.0));
    // ~50 steps over 35 m: 0.7 m a step, at ~1.7 Hz: a ≈ (0.7/1.75 − 0.05)/1.7 ≈ 0.2
    assert!(a > 0.1 && a < 0.35, "{a}");
    // b and c of one walker cannot both be fitted
    let code = magyq(&[
        "pdr",
        "calibrate",
        "--config",
        s(&cfg),
        "--input-map",
        s(&map),
        "--walk",
        &walk,
        "--fit",
        "b,c",
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::from(1));
}

/// Steps (sum of the `step` column) and walked distance (path of `pos_n_m`, `pos_e_m`) of a
/// magyq-sim CSV.
fn sim_truth(csv: &Path) -> (usize, f64) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (n, e, st) = (col("pos_n_m"), col("pos_e_m"), col("step"));
    let (mut steps, mut dist, mut prev) = (0, 0.0, None::<(f64, f64)>);
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        let p: (f64, f64) = (v[n].parse().unwrap(), v[e].parse().unwrap());
        if let Some(q) = prev {
            dist += ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt();
        }
        prev = Some(p);
        steps += usize::from(v[st] == "1");
    }
    (steps, dist)
}

#[test]
fn simulated_walks_steps_and_calibrated_distance_within_one_percent() {
    // Calibrate {a, b} on one simulated walk of the walk_1500m walker (known speed 1.3 m/s),
    // then count and measure another walk of the same walker (another seed).
    let dir = tempfile::tempdir().unwrap();
    let scenario = root().join("configs/scenarios/walk_pdr_calibration.toml");
    let (cal, test) = (dir.path().join("cal.csv"), dir.path().join("test.csv"));
    let sim = |out: &Path, seed: &str| {
        magyq(&[
            "simulate",
            "--scenario",
            s(&scenario),
            "--output",
            s(out),
            "--seed",
            seed,
            "--quiet",
        ])
    };
    assert_eq!(sim(&cal, "8301"), ExitCode::SUCCESS);
    assert_eq!(sim(&test, "77"), ExitCode::SUCCESS);
    let cfg = root().join("configs/pdr/steps_only.toml");
    let frag = dir.path().join("fit.toml");
    let speed = format!("{}=1.3", s(&cal));
    let code = magyq(&[
        "pdr",
        "calibrate",
        "--config",
        s(&cfg),
        "--speed",
        &speed,
        "--fit",
        "a,b",
        "--output",
        s(&frag),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let base = std::fs::read_to_string(&cfg).unwrap();
    let fit = std::fs::read_to_string(&frag).unwrap();
    let i = base.find("[step_length]").unwrap();
    let calibrated = dir.path().join("calibrated.toml");
    let fit_body = &fit[fit.find("[step_length]").unwrap()..];
    std::fs::write(&calibrated, format!("{}{fit_body}", &base[..i])).unwrap();
    let steps = dir.path().join("steps.csv");
    let track = dir.path().join("track.csv");
    let code = magyq(&[
        "pdr",
        "--config",
        s(&calibrated),
        "--input",
        s(&test),
        "--output",
        s(&track),
        "--steps-output",
        s(&steps),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&steps)
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (true_steps, true_m) = sim_truth(&test);
    let n = rows.len() as f64;
    assert!((n - true_steps as f64).abs() / (true_steps as f64) <= 0.01, "{n} vs {true_steps}");
    let d: f64 = rows.iter().map(|r| r[2]).sum();
    assert!((d - true_m).abs() / true_m <= 0.01, "{d} m vs {true_m} m");
}
