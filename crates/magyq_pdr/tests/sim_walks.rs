//! Simulated walks (magyq_sim, truth known) in the texting pose and with a swinging arm: step
//! count within ±1 %, and the distance within 1 % after calibrating Eq 47 on a different walk of
//! the same walker (issue 17). The heading is not involved (`magyq eval --dataset sim-pdr` has
//! the tracks).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use magyq_pdr::{
    CalibrationWalk, DetectorParams, FreeParams, Known, StepLengthParams, calibrate, detect_steps,
};
use magyq_sim::Scenario;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/scenarios").join(name);
    Scenario::load(&p).unwrap()
}

/// (detected step frequencies, true steps, walked metres).
fn walk(name: &str) -> (Vec<f64>, usize, f64) {
    let sc = scenario(name);
    let mut true_steps = 0;
    let samples: Vec<(f64, [f64; 3])> = sc
        .samples()
        .map(|s| {
            true_steps += usize::from(s.truth.step);
            let a = s.sample.acc_b.unwrap();
            (s.sample.t_ns as f64 * 1e-9, [a[0], a[1], a[2]])
        })
        .collect();
    let dt = 1.0 / sc.spec.rate_hz;
    let walked: f64 =
        (0..sc.sample_count()).map(|k| sc.trajectory.at(k as f64 * dt).walker_speed_m_s * dt).sum();
    let steps = detect_steps(DetectorParams::default(), samples).unwrap();
    (steps.iter().map(|s| s.freq_hz).collect(), true_steps, walked)
}

fn check(calibration: &str, test: &str) {
    let (cal_f, cal_n, _) = walk(calibration);
    let cal_err = (cal_f.len() as f64 - cal_n as f64) / cal_n as f64;
    assert!(cal_err.abs() <= 0.01, "{calibration}: {} steps vs {cal_n}", cal_f.len());
    let start = StepLengthParams { c: 0.0, ..StepLengthParams::default() };
    let walks =
        [CalibrationWalk { height_m: start.height_m, freqs_hz: cal_f, known: Known::Speed(1.3) }];
    let fit = calibrate(&walks, start, FreeParams { a: true, b: true, c: false }).unwrap();
    let (f, n, metres) = walk(test);
    let err = (f.len() as f64 - n as f64) / n as f64;
    assert!(err.abs() <= 0.01, "{test}: {} steps vs {n} true", f.len());
    let d: f64 = f.iter().map(|&f| fit.params.length_m(f)).sum();
    assert!((d - metres).abs() / metres <= 0.01, "{test}: {d:.1} m vs {metres:.1} m walked");
}

#[test]
fn texting_walk_steps_and_calibrated_distance_within_one_percent() {
    check("walk_pdr_calibration.toml", "walk_texting.toml");
}

#[test]
fn swinging_arm_walk_counts_steps_not_arm_periods() {
    check("walk_swinging_calibration.toml", "walk_swinging.toml");
}

/// Without the missed-step rule the swinging arm is counted about once per stride: the test
/// above is about the detector, not about an easy signal.
#[test]
fn swinging_arm_without_the_missed_step_rule_undercounts() {
    let sc = scenario("walk_swinging.toml");
    let mut n = 0;
    let samples: Vec<(f64, [f64; 3])> = sc
        .samples()
        .map(|s| {
            n += usize::from(s.truth.step);
            let a = s.sample.acc_b.unwrap();
            (s.sample.t_ns as f64 * 1e-9, [a[0], a[1], a[2]])
        })
        .collect();
    let p = DetectorParams { max_step_interval_s: 10.0, max_gap_s: 10.0, ..Default::default() };
    let steps = detect_steps(p, samples).unwrap();
    assert!((steps.len() as f64) < 0.9 * n as f64, "{} vs {n}", steps.len());
}
