use nalgebra::{Rotation3, Vector3};

use super::*;
use crate::test_rng::Rng;

const G: f64 = STANDARD_GRAVITY_M_S2;

fn truth() -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(0.25, -0.4, 0.6), Vector3::new(1.02, 0.97, 1.035))
}

/// The raw reading of a sensor with offset o and scale s when `up` (body axes) points up:
/// a = diag(s)⁻¹ g up + o.
fn raw(up: &Vector3<f64>) -> Vector3<f64> {
    let (o, s) = truth();
    (G * up.normalize()).component_div(&s) + o
}

fn six() -> Vec<Vector3<f64>> {
    vec![Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()]
}

/// A record at 100 Hz: per orientation 3 s still then 2 s of rotation to the next, noise
/// 0.02 m/s² and 0.005 rad/s.
fn record(ups: &[Vector3<f64>], seed: u64) -> Vec<AccReading> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    let mut t = 0.0;
    let noise = |rng: &mut Rng, s: f64| s * Vector3::new(rng.normal(), rng.normal(), rng.normal());
    for (k, up) in ups.iter().enumerate() {
        for _ in 0..300 {
            let acc_m_s2 = raw(up) + noise(&mut rng, 0.02);
            out.push(AccReading { t_s: t, acc_m_s2, gyro_rad_s: Some(noise(&mut rng, 0.005)) });
            t += 0.01;
        }
        let next = ups[(k + 1) % ups.len()];
        for i in 0..200 {
            let f = i as f64 / 200.0;
            let moving = up.normalize().lerp(&next.normalize(), f)
                + Vector3::new(0.3, 0.2, 0.1) * (f * 3.0).sin();
            let acc_m_s2 = raw(&moving) + noise(&mut rng, 0.5);
            out.push(AccReading {
                t_s: t,
                acc_m_s2,
                gyro_rad_s: Some(Vector3::new(1.5, -0.5, 0.2)),
            });
            t += 0.01;
        }
    }
    out
}

fn segment(mean: Vector3<f64>) -> StaticSegment {
    StaticSegment { start_s: 0.0, end_s: 1.0, readings: 100, mean_acc_m_s2: mean }
}

#[test]
fn six_exact_orientations_give_the_offset_and_scale() {
    let segs: Vec<_> = six().iter().map(|u| segment(raw(u))).collect();
    let fit = fit_six_position(&segs, G).unwrap();
    let (o, s) = truth();
    assert!((fit.offset_m_s2 - o).norm() < 1e-9, "{:?}", fit.offset_m_s2);
    assert!((fit.scale - s).norm() < 1e-9, "{:?}", fit.scale);
    assert!(fit.residual_rms_m_s2 < 1e-9);
    assert_eq!((fit.segments_used, fit.orientations), (6, 6));
}

#[test]
fn twelve_tilted_orientations_from_a_noisy_record() {
    let mut ups = six();
    for (axis, deg) in
        [(Vector3::x(), 40.0), (Vector3::y(), -35.0), (Vector3::new(1.0, 1.0, 0.0), 70.0)]
    {
        for u in [Vector3::z(), -Vector3::z()] {
            ups.push(
                Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    f64::to_radians(deg),
                ) * u,
            );
        }
    }
    assert_eq!(ups.len(), 12);
    let rec = record(&ups, 3);
    let segs = static_segments(&rec, &StaticOptions::default());
    assert_eq!(segs.len(), 12, "{segs:?}");
    let fit = fit_six_position(&segs, G).unwrap();
    let (o, s) = truth();
    assert!((fit.offset_m_s2 - o).norm() < 3e-3, "{:?}", fit.offset_m_s2);
    assert!((fit.scale - s).norm() < 3e-4, "{:?}", fit.scale);
    assert!(fit.residual_rms_m_s2 < 5e-3, "{}", fit.residual_rms_m_s2);
    assert_eq!(fit.orientations, 12);
}

#[test]
fn static_segments_are_the_still_periods() {
    let rec = record(&six(), 1);
    let segs = static_segments(&rec, &StaticOptions::default());
    assert_eq!(segs.len(), 6);
    for (k, s) in segs.iter().enumerate() {
        // each still period is 3 s starting at 5 s · k (within a window: the windows across its ends are not still)
        assert!((s.start_s - 5.0 * k as f64).abs() < 0.51 && s.end_s - s.start_s > 2.0, "{s:?}");
        assert!((s.mean_acc_m_s2 - raw(&six()[k])).norm() < 0.01);
    }
    // a gyroscope that turns makes nothing static
    let spinning: Vec<_> = rec
        .iter()
        .map(|r| AccReading { gyro_rad_s: Some(Vector3::new(r.t_s.sin(), 0.0, 0.0)), ..*r })
        .collect();
    assert!(static_segments(&spinning, &StaticOptions::default()).len() < 6);
}

#[test]
fn five_orientations_are_refused() {
    let segs: Vec<_> = six()[..5].iter().map(|u| segment(raw(u))).collect();
    let err = fit_six_position(&segs, G).unwrap_err();
    assert_eq!(err, CalibError::TooFewOrientations { found: 5, segments: 5 });
    assert!(err.to_string().contains("each axis pointing up and down"), "{err}");
    // six, but −z never up
    let mut tilted: Vec<_> = six()[..5].iter().map(|u| segment(raw(u))).collect();
    tilted.push(segment(raw(&Vector3::new(1.0, 1.0, 1.0))));
    let err = fit_six_position(&tilted, G).unwrap_err();
    assert_eq!(err, CalibError::MissingAxisDirection { axis: 'z', sign: '−', found: 6 });
}

#[test]
fn bad_gravity_is_refused() {
    let segs: Vec<_> = six().iter().map(|u| segment(raw(u))).collect();
    assert!(matches!(fit_six_position(&segs, 0.0), Err(CalibError::InvalidParameter { .. })));
    assert!(matches!(fit_six_position(&segs, f64::NAN), Err(CalibError::InvalidParameter { .. })));
}
