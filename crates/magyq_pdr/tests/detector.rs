//! Step detection on synthetic walks with a known number of steps.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Walk, samples, step_times};
use magyq_pdr::{DetectorParams, StepDetector, detect_steps};

fn count(w: &Walk) -> usize {
    detect_steps(DetectorParams::default(), samples(w)).unwrap().len()
}

#[test]
fn counts_every_step_of_a_regular_walk() {
    let w = Walk { steps: 120, ..Walk::default() };
    assert_eq!(count(&w), 120);
}

#[test]
fn step_times_match_the_heel_strikes() {
    let w = Walk { steps: 60, noise: 0.1, ..Walk::default() };
    let steps = detect_steps(DetectorParams::default(), samples(&w)).unwrap();
    let truth = step_times(&w);
    assert_eq!(steps.len(), truth.len());
    // The two low-pass sections delay the peak by a few tens of ms.
    for (s, t) in steps.iter().zip(&truth) {
        assert!((s.t_s - t).abs() < 0.12, "step at {} vs truth {}", s.t_s, t);
    }
}

#[test]
fn step_frequency_follows_a_changing_cadence() {
    let w = Walk { steps: 150, freq_hz: (1.4, 2.2), noise: 0.1, ..Walk::default() };
    let steps = detect_steps(DetectorParams::default(), samples(&w)).unwrap();
    assert_eq!(steps.len(), 150);
    let first: f64 = steps[1..6].iter().map(|s| s.freq_hz).sum::<f64>() / 5.0;
    let last: f64 = steps[144..149].iter().map(|s| s.freq_hz).sum::<f64>() / 5.0;
    assert!((first - 1.41).abs() < 0.08, "first {first}");
    assert!((last - 2.19).abs() < 0.1, "last {last}");
}

#[test]
fn first_step_of_a_bout_gets_a_frequency() {
    let w = Walk { steps: 10, freq_hz: (2.0, 2.0), noise: 0.05, ..Walk::default() };
    let steps = detect_steps(DetectorParams::default(), samples(&w)).unwrap();
    assert_eq!(steps.len(), 10);
    assert!((steps[0].freq_hz - 2.0).abs() < 0.15, "{}", steps[0].freq_hz);
}

#[test]
fn a_secondary_toe_off_peak_is_not_a_step() {
    let w = Walk { steps: 100, secondary: (0.35, 0.6), ..Walk::default() };
    assert_eq!(count(&w), 100);
}

#[test]
fn a_weak_other_leg_is_still_counted() {
    // A back pocket sees one leg's step weaker than the other's. At 0.8 of the amplitude every
    // peak counts; at 0.5 the weak leg's peak stays under the adaptive threshold (0.75 σ above
    // the baseline): the peaks are the strides, and the missed-step rule (an interval over
    // max_step_interval_s holds one step) restores the other leg.
    let w = Walk { steps: 100, alternate: 0.8, ..Walk::default() };
    assert_eq!(count(&w), 100);
    let w = Walk { steps: 100, alternate: 0.5, ..Walk::default() };
    assert!((99..=100).contains(&count(&w)), "{}", count(&w));
    let off = DetectorParams { max_step_interval_s: 1.5, ..DetectorParams::default() };
    assert_eq!(detect_steps(off, samples(&w)).unwrap().len(), 51, "the peaks alone");
}

#[test]
fn a_cadence_below_the_missed_step_rule_is_counted_twice() {
    // The rule's documented limit (docs/pdr.md): a walk slower than 1 / max_step_interval_s
    // (1.1 steps/s) gets a step inside every interval.
    let w = Walk { steps: 60, freq_hz: (1.0, 1.0), ..Walk::default() };
    assert!(count(&w) >= 115, "{}", count(&w));
    let off = DetectorParams { max_step_interval_s: 1.5, ..DetectorParams::default() };
    assert_eq!(detect_steps(off, samples(&w)).unwrap().len(), 60);
}

#[test]
fn slow_and_fast_walks() {
    for f in [1.2, 1.6, 2.0, 2.4] {
        let w = Walk { steps: 80, freq_hz: (f, f), ..Walk::default() };
        assert_eq!(count(&w), 80, "at {f} Hz");
    }
}

#[test]
fn irregular_sampling() {
    let w = Walk { steps: 100, rate_hz: 100.0, jitter: 0.4, seed: 7, ..Walk::default() };
    assert_eq!(count(&w), 100);
    let w = Walk { steps: 100, rate_hz: 50.0, seed: 8, ..Walk::default() };
    assert_eq!(count(&w), 100);
}

#[test]
fn standing_still_is_no_walk() {
    let w = Walk { steps: 0, rest_s: 30.0, noise: 0.2, ..Walk::default() };
    assert_eq!(count(&w), 0);
}

#[test]
fn isolated_bumps_are_not_steps() {
    // Three bumps 3 s apart: fewer than confirm_steps within max_gap_s.
    let mut s = samples(&Walk { steps: 0, rest_s: 12.0, noise: 0.05, ..Walk::default() });
    for (t, a) in &mut s {
        for c in [3.0, 6.0, 9.0] {
            if (*t - c).abs() < 0.1 {
                a[2] += 6.0;
            }
        }
    }
    assert_eq!(detect_steps(DetectorParams::default(), s).unwrap().len(), 0);
}

#[test]
fn two_bouts_with_a_stop_between() {
    let a = samples(&Walk { steps: 40, seed: 3, ..Walk::default() });
    let end = a.last().unwrap().0;
    let b = samples(&Walk { steps: 30, seed: 4, ..Walk::default() });
    let all: Vec<_> =
        a.into_iter().chain(b.into_iter().map(|(t, x)| (t + end + 0.01, x))).collect();
    assert_eq!(detect_steps(DetectorParams::default(), all).unwrap().len(), 70);
}

#[test]
fn bad_samples_are_skipped_and_counted() {
    let mut s = samples(&Walk { steps: 50, ..Walk::default() });
    s[500].1[0] = f64::NAN;
    s[800].1[2] = f64::INFINITY;
    let dup = s[900];
    s.insert(901, dup);
    let mut d = StepDetector::new(DetectorParams::default()).unwrap();
    let mut n = 0;
    for (t, a) in &s {
        n += d.push(*t, *a).len();
    }
    n += d.finish().len();
    assert_eq!(n, 50);
    assert_eq!(d.counts().non_finite, 2);
    assert_eq!(d.counts().out_of_order, 1);
}

#[test]
fn bad_parameters_are_refused_with_their_key() {
    let p = DetectorParams { confirm_steps: 0, ..DetectorParams::default() };
    let e = StepDetector::new(p).unwrap_err().to_string();
    assert!(e.contains("detector.confirm_steps"), "{e}");
    let p = DetectorParams { lowpass_hz: f64::NAN, ..DetectorParams::default() };
    assert!(StepDetector::new(p).unwrap_err().to_string().contains("detector.lowpass_hz"));
}
