use nalgebra::{Rotation3, Vector3};

use super::*;
use crate::test_rng::Rng;

const FIELD_UT: f64 = 50.0;

/// A symmetric soft-iron distortion: scales 1.2, 0.85, 1.05 along axes turned 10° from the
/// sensor's, and the hard iron.
fn distortion() -> (Matrix3<f64>, Vector3<f64>) {
    let q = Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(1.0, 1.0, 0.5)),
        10f64.to_radians(),
    );
    let d = q.matrix()
        * Matrix3::from_diagonal(&Vector3::new(1.2, 0.85, 1.05))
        * q.matrix().transpose();
    (d, Vector3::new(45.0, -30.0, 50.0))
}

fn distort(m_true: &Vector3<f64>, rng: &mut Rng, noise_ut: f64) -> Vector3<f64> {
    let (d, h) = distortion();
    d * m_true + h + noise_ut * Vector3::new(rng.normal(), rng.normal(), rng.normal())
}

fn full_sphere(n: usize, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let m = FIELD_UT * rng.direction();
            distort(&m, &mut rng, 0.3)
        })
        .collect()
}

/// Heading of a level body, NED: ψ = atan2(−m_y, m_x).
fn heading(m: &Vector3<f64>) -> f64 {
    (-m.y).atan2(m.x)
}

#[test]
fn hard_and_soft_iron_are_recovered_and_the_heading_is_restored() {
    for seed in [1, 2, 3] {
        let fit = fit_ellipsoid(
            &full_sphere(3000, seed),
            &EllipsoidOptions { field_norm_ut: Some(FIELD_UT), ..EllipsoidOptions::default() },
        )
        .unwrap();
        let (d, h) = distortion();
        assert!((fit.offset_ut - h).norm() < 0.5, "seed {seed}: offset {:?}", fit.offset_ut);
        assert!(
            (fit.soft_iron * d - Matrix3::identity()).norm() < 0.01,
            "S D = {}",
            fit.soft_iron * d
        );
        assert!(fit.residual_rms_ut < 0.5 && fit.residual_rms_ut > 0.1, "{}", fit.residual_rms_ut);
        assert!(fit.coverage.fraction > 0.95 && fit.condition_number.is_finite());
        assert_eq!((fit.samples_used, fit.field_norm_source), (3000, FieldNormSource::Given));
        let (lo, hi) = (fit.axis_scales[0], fit.axis_scales[2]);
        assert!(
            (lo - 1.0 / 1.2).abs() < 0.01 && (hi - 1.0 / 0.85).abs() < 0.01,
            "{:?}",
            fit.axis_scales
        );
        // a flat turn in a field of 60° inclination, distorted without noise
        let f_ned =
            FIELD_UT * Vector3::new(60f64.to_radians().cos(), 0.0, 60f64.to_radians().sin());
        let mut rng = Rng::new(99);
        let (mut sq, mut sq_raw, n) = (0.0, 0.0, 360);
        for k in 0..n {
            let psi = (k as f64).to_radians() - std::f64::consts::PI;
            let m_b = Rotation3::from_axis_angle(&Vector3::z_axis(), psi).inverse() * f_ned;
            let raw = distort(&m_b, &mut rng, 0.0);
            let wrap = |e: f64| {
                (e + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            sq += wrap(heading(&fit.apply(&raw)) - psi).powi(2);
            sq_raw += wrap(heading(&raw) - psi).powi(2);
        }
        let rms_deg = (sq / n as f64).sqrt().to_degrees();
        eprintln!("seed {seed}: heading RMS {rms_deg:.3}° after calibration");
        assert!(rms_deg <= 0.3, "seed {seed}: heading RMS {rms_deg}°");
        assert!((sq_raw / n as f64).sqrt().to_degrees() > 10.0, "the distortion matters");
    }
}

#[test]
fn without_a_field_norm_the_mean_radius_is_used() {
    let fit = fit_ellipsoid(&full_sphere(2000, 7), &EllipsoidOptions::default()).unwrap();
    assert_eq!(fit.field_norm_source, FieldNormSource::MeanRadius);
    // the mean radius of the distorted readings, near 50 µT times the mean scale
    assert!((fit.field_norm_ut - FIELD_UT).abs() < 5.0, "{}", fit.field_norm_ut);
    let norms: Vec<f64> = full_sphere(200, 8).iter().map(|m| fit.apply(m).norm()).collect();
    assert!(norms.iter().all(|n| (n - fit.field_norm_ut).abs() < 1.5));
}

#[test]
fn non_finite_readings_are_skipped_and_counted() {
    let mut pts = full_sphere(500, 4);
    pts.push(Vector3::new(f64::NAN, 0.0, 0.0));
    pts.push(Vector3::new(0.0, f64::INFINITY, 0.0));
    let fit = fit_ellipsoid(&pts, &EllipsoidOptions::default()).unwrap();
    assert_eq!((fit.samples_used, fit.skipped_non_finite), (500, 2));
}

#[test]
fn a_single_plane_rotation_is_refused_for_its_coverage() {
    let mut rng = Rng::new(5);
    let f_ned = FIELD_UT * Vector3::new(60f64.to_radians().cos(), 0.0, 60f64.to_radians().sin());
    let pts: Vec<_> = (0..2000)
        .map(|k| {
            let psi = k as f64 * 0.01;
            let m_b = Rotation3::from_axis_angle(&Vector3::z_axis(), psi).inverse() * f_ned;
            distort(&m_b, &mut rng, 0.3)
        })
        .collect();
    let err = fit_ellipsoid(&pts, &EllipsoidOptions::default()).unwrap_err();
    let CalibError::InsufficientCoverage { coverage, threshold, .. } = err.clone() else {
        panic!("{err}")
    };
    assert!(coverage < 0.3 && threshold == 0.3, "{err}");
    let text = err.to_string();
    assert!(text.contains("rotate the device") && text.contains("30 %"), "{text}");
}

#[test]
fn too_few_readings_are_refused() {
    let err = fit_ellipsoid(&full_sphere(49, 6), &EllipsoidOptions::default()).unwrap_err();
    assert_eq!(err, CalibError::TooFewSamples { sensor: "magnetometer", found: 49, needed: 50 });
    let mut nan = full_sphere(50, 6);
    nan[0] = Vector3::repeat(f64::NAN);
    assert!(matches!(
        fit_ellipsoid(&nan, &EllipsoidOptions::default()),
        Err(CalibError::TooFewSamples { found: 49, .. })
    ));
}

#[test]
fn degenerate_readings_are_refused_without_panicking() {
    let mut rng = Rng::new(11);
    let opts = EllipsoidOptions { min_coverage: 0.0, ..EllipsoidOptions::default() };
    // a plane (a filled disc)
    let disc: Vec<_> =
        (0..500).map(|_| Vector3::new(40.0 * rng.normal(), 40.0 * rng.normal(), 3.0)).collect();
    assert!(
        matches!(fit_ellipsoid(&disc, &opts), Err(CalibError::NotEllipsoid { .. })),
        "{:?}",
        fit_ellipsoid(&disc, &opts)
    );
    // a line, and a constant reading
    let line: Vec<_> =
        (0..500).map(|k| Vector3::new(k as f64, 2.0 * k as f64, -(k as f64))).collect();
    assert!(matches!(fit_ellipsoid(&line, &opts), Err(CalibError::NotEllipsoid { .. })));
    let same = vec![Vector3::new(1.0, 2.0, 3.0); 100];
    assert!(matches!(fit_ellipsoid(&same, &opts), Err(CalibError::NotEllipsoid { .. })));
    // a hyperboloid of one sheet x² + y² − z² = 50²
    let hyper: Vec<_> = (0..2000)
        .map(|_| {
            let (t, u) = (rng.uniform() * std::f64::consts::TAU, 2.0 * rng.normal());
            50.0 * Vector3::new(u.cosh() * t.cos(), u.cosh() * t.sin(), u.sinh())
        })
        .collect();
    assert!(
        matches!(fit_ellipsoid(&hyper, &opts), Err(CalibError::NotEllipsoid { .. })),
        "{:?}",
        fit_ellipsoid(&hyper, &opts).map(|f| f.axis_scales)
    );
    // with the default threshold a plane is refused for its coverage first
    assert!(matches!(
        fit_ellipsoid(&disc, &EllipsoidOptions::default()),
        Err(CalibError::InsufficientCoverage { .. })
    ));
}

#[test]
fn options_out_of_range_are_refused() {
    let pts = full_sphere(100, 1);
    for opts in [
        EllipsoidOptions { min_coverage: 1.5, ..EllipsoidOptions::default() },
        EllipsoidOptions { min_coverage: f64::NAN, ..EllipsoidOptions::default() },
        EllipsoidOptions { field_norm_ut: Some(-3.0), ..EllipsoidOptions::default() },
    ] {
        assert!(matches!(fit_ellipsoid(&pts, &opts), Err(CalibError::InvalidParameter { .. })));
    }
}
