//! Steps visible in a reference trajectory: synthetic device paths with a known cadence.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::TAU;

use magyq_pdr::{ReferenceStepParams, reference_steps};

/// A walker on a 3 m circle (the tyrex room's loops) for 100 s at `v` m/s, standing 10 s before
/// and after; the device bounces once per step and sways once per stride (`stride_weight`).
fn walk(step_hz: f64, v: f64, stride_weight: f64, step_weight: f64) -> (f64, Vec<[f64; 3]>, f64) {
    let dt = 0.01;
    let mut pos = Vec::new();
    let mut s: f64 = 0.0;
    let mut phase: f64 = 0.0;
    for k in 0..12_000 {
        let t = k as f64 * dt;
        let walking = (10.0..110.0).contains(&t);
        let v = if walking { v } else { 0.0 };
        s += v * dt;
        if walking {
            phase += TAU * step_hz * dt;
        }
        let ang = s / 3.0;
        let (r, z) = (3.0 + 0.03 * stride_weight * (phase / 2.0).sin(), 1.2);
        let bounce = 0.02 * step_weight * phase.cos() + 0.05 * stride_weight * (phase / 2.0).cos();
        pos.push([r * ang.cos(), r * ang.sin(), z + bounce]);
    }
    (dt, pos, step_hz * 100.0)
}

#[test]
fn counts_the_steps_of_step_and_stride_periodic_devices() {
    let p = ReferenceStepParams::default();
    // texting (step-periodic bounce), pocket / swinging (mostly stride-periodic), both; slow
    // and fast walkers, speeds up to 25 % off the walk ratio's
    for (f, v, stride, step) in [
        (1.8, 1.3, 0.0, 1.0),
        (1.5, 0.9, 1.0, 0.2),
        (2.1, 1.7, 1.0, 1.0),
        (1.3, 0.6, 0.5, 1.0),
        (1.1, 0.35, 0.0, 1.0),
        (1.1, 0.6, 1.0, 0.0),
        (2.8, 2.4, 1.0, 1.0),
    ] {
        let (dt, pos, truth) = walk(f, v, stride, step);
        let r = reference_steps(dt, &pos, &p);
        let err = (r.steps - truth) / truth;
        assert!(err.abs() < 0.05, "f={f} v={v} stride={stride}: {} vs {truth}", r.steps);
        assert!((r.walking_s - 100.0).abs() <= 8.0, "{}", r.walking_s);
        assert!((r.path_m - 100.0 * v).abs() < 0.1 * 100.0 * v, "{}", r.path_m);
        assert!((r.median_cadence_hz - f).abs() < 0.05 * f, "{}", r.median_cadence_hz);
    }
}

#[test]
fn standing_still_has_no_steps() {
    let pos = vec![[1.0, 2.0, 1.2]; 3000];
    let r = reference_steps(0.01, &pos, &ReferenceStepParams::default());
    assert_eq!(r.steps, 0.0);
    assert!(r.median_cadence_hz.is_nan());
    let short = reference_steps(0.01, &pos[..10], &ReferenceStepParams::default());
    assert_eq!(short.steps, 0.0);
}
