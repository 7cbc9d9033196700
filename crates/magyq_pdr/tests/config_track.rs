//! The PDR config file, the track and the misalignment estimate.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::f64::consts::PI;
use std::path::Path;

use common::{Walk, samples};
use magyq_pdr::{Misalignment, Pdr, PdrConfig, Track};

const CFG: &str = r#"
name = "test"
[detector]
threshold_sd = 0.75
[step_length]
height_m = 1.8
a = 0.2
b = 0.05
c = 0.0
[heading]
misalignment = false
[track]
north_m = 10.0
east_m = -5.0
"#;

#[test]
fn config_parses_and_refuses_unknown_keys() {
    let c = PdrConfig::from_toml(CFG, Path::new("t.toml")).unwrap();
    assert_eq!(c.step_length.height_m, 1.8);
    let bad = CFG.replace("threshold_sd", "treshold_sd");
    let e = PdrConfig::from_toml(&bad, Path::new("t.toml")).unwrap_err().to_string();
    assert!(e.contains("treshold_sd"), "{e}");
    let bad = CFG.replace("height_m = 1.8", "height_m = 180.0");
    let e = PdrConfig::from_toml(&bad, Path::new("t.toml")).unwrap_err().to_string();
    assert!(e.contains("step_length.height_m"), "{e}");
}

#[test]
fn shipped_pdr_configs_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/pdr");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let c = PdrConfig::load(&p).unwrap();
            if let Some(f) = &c.heading.filter {
                assert!(f.is_file(), "{}: heading.filter {} missing", p.display(), f.display());
            }
            n += 1;
        }
    }
    assert!(n >= 1);
}

#[test]
fn track_integrates_steps() {
    let mut t = Track::new(1.0, 2.0);
    t.step(0.7, 0.0);
    t.step(0.7, PI / 2.0);
    assert!((t.north_m - 1.7).abs() < 1e-12 && (t.east_m - 2.7).abs() < 1e-12);
    assert!((t.distance_m - 1.4).abs() < 1e-12);
    t.step(1.0, f64::NAN);
    assert!((t.north_m - 1.7).abs() < 1e-12 && (t.distance_m - 2.4).abs() < 1e-12);
}

/// Quaternion of a pure yaw ψ.
fn yaw_q(psi: f64) -> [f64; 4] {
    [(psi / 2.0).cos(), 0.0, 0.0, (psi / 2.0).sin()]
}

#[test]
fn pdr_walks_east_with_the_heading_of_the_attitude() {
    let cfg = PdrConfig::from_toml(CFG, Path::new("t.toml")).unwrap();
    let mut pdr = Pdr::new(&cfg).unwrap();
    let s = samples(&Walk { steps: 40, ..Walk::default() });
    let mut rows = Vec::new();
    for (t, a) in &s {
        rows.extend_from_slice(pdr.push(*t, *a, Some(yaw_q(PI / 2.0))));
    }
    rows.extend_from_slice(pdr.finish());
    assert_eq!(rows.len(), 40);
    let d: f64 = rows.iter().map(|r| r.length_m).sum();
    let last = rows.last().unwrap();
    assert!((last.north_m - 10.0).abs() < 1e-9, "{last:?}");
    assert!((last.east_m - (-5.0 + d)).abs() < 1e-9, "{last:?}");
    assert!((last.heading_rad - PI / 2.0).abs() < 1e-9);
}

#[test]
fn without_attitude_heading_and_position_are_nan() {
    let cfg = PdrConfig::from_toml(CFG, Path::new("t.toml")).unwrap();
    let mut pdr = Pdr::new(&cfg).unwrap();
    let mut rows = Vec::new();
    for (t, a) in samples(&Walk { steps: 20, ..Walk::default() }) {
        rows.extend_from_slice(pdr.push(t, a, None));
    }
    rows.extend_from_slice(pdr.finish());
    assert_eq!(rows.len(), 20);
    assert!(rows.iter().all(|r| r.heading_rad.is_nan() && r.north_m.is_nan() && r.length_m > 0.5));
}

#[test]
fn misalignment_from_the_principal_horizontal_direction() {
    // Walking along 40° (north towards east); forward oscillation at the step frequency,
    // smaller lateral sway at half of it. The device points to 10°: α = +30°.
    let walk = 40f64.to_radians();
    let mut m = Misalignment::new(1.2);
    let (f, n) = (1.8, 1000);
    for k in 0..n {
        let t = k as f64 * 0.01;
        let fwd = 1.5 * (2.0 * PI * f * t).sin();
        let lat = 0.6 * (PI * f * t).sin();
        let acc = [fwd * walk.cos() - lat * walk.sin(), fwd * walk.sin() + lat * walk.cos()];
        m.push(t, acc, 10f64.to_radians());
    }
    let alpha = m.alpha();
    assert!((alpha - 30f64.to_radians()).abs() < 3f64.to_radians(), "{}", alpha.to_degrees());
    // The phone pointing 170° while walking the same line: of its two directions, 220° is
    // within ±90°: α = +50°.
    let mut m = Misalignment::new(1.2);
    for k in 0..n {
        let t = k as f64 * 0.01;
        let fwd = 1.5 * (2.0 * PI * f * t).sin();
        let lat = 0.6 * (PI * f * t).sin();
        let acc = [fwd * walk.cos() - lat * walk.sin(), fwd * walk.sin() + lat * walk.cos()];
        m.push(t, acc, 170f64.to_radians());
    }
    let alpha = m.alpha();
    assert!((alpha - 50f64.to_radians()).abs() < 3f64.to_radians(), "{}", alpha.to_degrees());
}
