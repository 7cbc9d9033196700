//! Eq 47 and the least-squares calibration of {a, b, c}.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Rng, Walk, samples};
use magyq_pdr::{
    CalibrationWalk, DetectorParams, FreeParams, Known, StepLengthParams, calibrate, detect_steps,
};

#[test]
fn eq47() {
    let p = StepLengthParams { height_m: 1.8, a: 0.25, b: 0.1, c: 0.05 };
    assert!((p.length_m(2.0) - (1.8 * (0.25 * 2.0 + 0.1) + 0.05)).abs() < 1e-12);
    assert_eq!(p.length_m(f64::NAN), 0.0);
    assert_eq!(StepLengthParams { c: -5.0, ..p }.length_m(2.0), 0.0);
}

fn truth() -> StepLengthParams {
    StepLengthParams { height_m: 1.75, a: 0.23, b: 0.08, c: 0.04 }
}

/// Walkers of different heights at different cadences, each walk's distance from the truth.
fn distance_walks(rng: &mut Rng) -> Vec<CalibrationWalk> {
    let t = truth();
    let mut walks = Vec::new();
    for (h, f) in [(1.6, 1.6), (1.7, 2.0), (1.8, 1.7), (1.9, 2.2), (1.65, 1.9), (1.85, 1.5)] {
        let freqs: Vec<f64> = (0..200).map(|_| f + 0.1 * rng.normal()).collect();
        let d: f64 = freqs.iter().map(|&f| StepLengthParams { height_m: h, ..t }.length_m(f)).sum();
        walks.push(CalibrationWalk { height_m: h, freqs_hz: freqs, known: Known::Distance(d) });
    }
    walks
}

#[test]
fn calibration_recovers_abc_from_distance_walks() {
    let mut rng = Rng::new(11);
    let walks = distance_walks(&mut rng);
    let all = FreeParams { a: true, b: true, c: true };
    let cal = calibrate(&walks, StepLengthParams::default(), all).unwrap();
    let t = truth();
    assert!((cal.params.a - t.a).abs() < 1e-6, "{:?}", cal.params);
    assert!((cal.params.b - t.b).abs() < 1e-6, "{:?}", cal.params);
    assert!((cal.params.c - t.c).abs() < 1e-6, "{:?}", cal.params);
    assert!(cal.rms_residual_m < 1e-6);
}

#[test]
fn calibration_from_speed_walks_of_one_walker_with_c_fixed() {
    // One walker: [h f, h, 1] has collinear b and c columns; fixing c makes a, b identifiable.
    let t = truth();
    let mut walks = Vec::new();
    for (f, v_true) in [(1.5, 0.0), (1.8, 0.0), (2.1, 0.0)] {
        let _ = v_true;
        let s = t.length_m(f);
        walks.push(CalibrationWalk {
            height_m: t.height_m,
            freqs_hz: vec![f; 50],
            known: Known::Speed(s * f),
        });
    }
    let free = FreeParams { a: true, b: true, c: true };
    let e = calibrate(&walks, StepLengthParams::default(), free).unwrap_err().to_string();
    assert!(e.contains("not identifiable"), "{e}");
    let start = StepLengthParams { c: t.c, ..StepLengthParams::default() };
    let cal = calibrate(&walks, start, FreeParams { a: true, b: true, c: false }).unwrap();
    assert!((cal.params.a - t.a).abs() < 1e-9 && (cal.params.b - t.b).abs() < 1e-9, "{cal:?}");
}

#[test]
fn calibration_on_detected_steps_of_synthetic_walks() {
    // Detected steps → frequencies → fitted a (b, c fixed): the distance of a different walk of
    // the same walker within 1 %.
    let t = truth();
    let walk = |f: f64, seed: u64| {
        let w = Walk { steps: 150, freq_hz: (f, f), seed, ..Walk::default() };
        let steps = detect_steps(DetectorParams::default(), samples(&w)).unwrap();
        let true_d = 150.0 * t.length_m(f);
        (steps.iter().map(|s| s.freq_hz).collect::<Vec<_>>(), true_d)
    };
    let mut walks = Vec::new();
    for (f, seed) in [(1.6, 1), (2.1, 2)] {
        let (freqs, d) = walk(f, seed);
        walks.push(CalibrationWalk {
            height_m: t.height_m,
            freqs_hz: freqs,
            known: Known::Distance(d),
        });
    }
    let start = StepLengthParams { b: t.b, c: t.c, ..StepLengthParams::default() };
    let cal = calibrate(&walks, start, FreeParams { a: true, b: false, c: false }).unwrap();
    let (freqs, d) = walk(1.85, 3);
    let est: f64 = freqs.iter().map(|&f| cal.params.length_m(f)).sum();
    assert!(((est - d) / d).abs() < 0.01, "distance {est} vs {d}");
}

#[test]
fn calibration_refuses_bad_walks() {
    let free = FreeParams { a: true, b: false, c: false };
    let w = CalibrationWalk { height_m: 1.7, freqs_hz: vec![], known: Known::Distance(10.0) };
    assert!(calibrate(&[w], StepLengthParams::default(), free).is_err());
    let w = CalibrationWalk { height_m: 1.7, freqs_hz: vec![1.8], known: Known::Distance(-1.0) };
    assert!(calibrate(&[w], StepLengthParams::default(), free).is_err());
    let none = FreeParams { a: false, b: false, c: false };
    let w = CalibrationWalk { height_m: 1.7, freqs_hz: vec![1.8], known: Known::Distance(1.0) };
    assert!(calibrate(&[w], StepLengthParams::default(), none).is_err());
}
