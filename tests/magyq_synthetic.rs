//! MAGYQ on simulated data (paper §8.2.1 and a rotating run): stability in a constant field that
//! is not the Earth's, and recovery of a large gyro bias.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::sim::{Motion, Sim};
use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::geometry::{Quat, angle_between, convert_q_nav_from_body};
use nalgebra::Vector3;

fn build(toml: &str) -> Box<dyn Filter> {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_toml_str(toml, "test").unwrap_or_else(|e| panic!("{e}"));
    cfg.build().unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped preset with `gyro_sample = "previous"`: the simulator's reading k is the rate held
/// over [t_k, t_{k+1}] (the paper's zero-order hold, math §10.2), while the preset follows BROAD,
/// whose reading k is the rate over [t_{k−1}, t_k].
fn magyq_config() -> String {
    let text = std::fs::read_to_string(common::config("magyq.toml")).expect("configs/magyq.toml");
    let (shipped, sim) = ("gyro_sample = \"current\"", "gyro_sample = \"previous\"");
    assert!(text.contains(shipped), "configs/magyq.toml states gyro_sample");
    text.replace(shipped, sim)
}

/// Runs the filter; returns per-sample attitude errors (deg, NaN before initialisation) and
/// the last diagnostics.
fn run(
    filter: &mut dyn Filter,
    data: &[(magyq::sensors::ImuSample, Quat)],
) -> (Vec<f64>, Vec<f64>) {
    let mut errors = Vec::with_capacity(data.len());
    for (s, q_true) in data {
        let est = filter.step(s).unwrap_or_else(|e| panic!("{e}"));
        let e = est
            .q_nav_from_body
            .map(|q| convert_q_nav_from_body(&q, filter.frame(), magyq::geometry::Frame::Ned))
            .map_or(f64::NAN, |q| angle_between(&q, q_true).to_degrees());
        errors.push(e);
    }
    (errors, filter.diagnostics().to_vec())
}

fn column(filter: &dyn Filter, diag: &[f64], name: &str) -> f64 {
    let i = filter
        .diagnostic_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("{name}"));
    diag[i]
}

/// Paper §8.2.1: 5000 s static in a constant field whose norm (60.8 µT) is not the Earth's
/// (configured as 48.4 µT), so the magnetic periods use relative references. The gyro has a
/// bias MAGYQ starts without; GyInt uses a mis-set nominal bias (zero).
#[test]
fn static_5000_s_in_a_non_earth_field_magyq_stays_put_gyint_drifts() {
    let sim = Sim {
        rate_hz: 50.0,
        duration_s: 5000.0,
        mag_nav_ut: Vector3::new(10.0, 0.0, 60.0),
        gyro_bias_b: Vector3::new(0.002, -0.001, 0.003),
        ..Sim::new()
    };
    let data = sim.run();
    let cfg = magyq_config()
        .replace("initial_gyro_bias = \"static_window\"", "initial_gyro_bias = \"zero\"")
        .replace(
            "kind = \"magnetic_field\"",
            "kind = \"magnetic_field\"\nearth_reference = { fixed = [20.0, 0.0, 44.0] }",
        );
    let mut magyq = build(&cfg);
    let (err, diag) = run(magyq.as_mut(), &data);
    let after_init = &err[1000..];
    let max = after_init.iter().cloned().fold(0.0, f64::max);
    let rms = (after_init.iter().map(|e| e * e).sum::<f64>() / after_init.len() as f64).sqrt();
    println!("MAGYQ static 5000 s: max {max:.3}°, rms {rms:.3}°, final {:.3}°", err[err.len() - 1]);
    assert!(max < 0.5, "MAGYQ attitude error bound 0.5°: max {max}");
    assert_eq!(column(magyq.as_ref(), &diag, "det.mag.earth_reference"), 0.0, "relative reference");

    let gyint_cfg = std::fs::read_to_string(common::config("gyint.toml"))
        .expect("gyint")
        .replace("bias_from_static_window = true", "bias_from_static_window = false");
    let mut gyint = build(&gyint_cfg);
    let (gerr, _) = run(gyint.as_mut(), &data);
    let max_gyint = gerr[1000..].iter().cloned().fold(0.0, f64::max);
    let at_1000_s = gerr[(1000.0 * sim.rate_hz) as usize];
    println!("GyInt static 5000 s: {at_1000_s:.1}° after 1000 s, max {max_gyint:.1}°");
    // 0.0037 rad/s of uncorrected bias: 213° per 1000 s (the angle wraps at 180°)
    assert!(at_1000_s > 100.0 && max_gyint > 170.0, "GyInt with the mis-set bias drifts");
}

/// A hand-wobble rotation with a gyro bias of order 0.01 rad/s (math §12): MAGYQ, started with
/// a zero bias estimate, recovers each component within 10 %.
#[test]
fn rotating_run_recovers_a_large_gyro_bias() {
    let bias = Vector3::new(0.010, -0.008, 0.012);
    let sim = Sim {
        rate_hz: 100.0,
        duration_s: 300.0,
        gyro_bias_b: bias,
        motion: Motion::Wobble { rest_s: 2.0, amplitude_rad_s: 0.6 },
        ..Sim::new()
    };
    let data = sim.run();
    let cfg = magyq_config()
        .replace("initial_gyro_bias = \"static_window\"", "initial_gyro_bias = \"zero\"")
        .replace("initial_gyro_bias_std_rad_s = 0.0087", "initial_gyro_bias_std_rad_s = 0.02");
    assert!(cfg.contains("initial_gyro_bias_std_rad_s = 0.02"));
    let mut magyq = build(&cfg);
    let (err, diag) = run(magyq.as_mut(), &data);
    let dt = 1.0 / sim.rate_hz;
    let est = Vector3::from_fn(|i, _| {
        2.0 / dt * column(magyq.as_ref(), &diag, &format!("x.gyro_quat_bias[{}]", i + 1))
    });
    println!(
        "bias true {bias:?}, estimated {est:?}; final attitude error {:.3}°",
        err[err.len() - 1]
    );
    for i in 0..3 {
        let rel = ((est[i] - bias[i]) / bias[i]).abs();
        assert!(rel < 0.10, "axis {i}: {} vs {} ({:.1} %)", est[i], bias[i], 100.0 * rel);
    }
    let tail = &err[err.len() - 10_000..];
    assert!(tail.iter().all(|e| *e < 1.0), "attitude within 1° over the last 100 s");

    // the same data with the reading of the wrong end of the interval (`"current"`): a lag of
    // one sample, ‖ω‖·Ts ≈ 0.3° at these rates
    let lagged_cfg = cfg.replace("gyro_sample = \"previous\"", "gyro_sample = \"current\"");
    let (lagged, _) = run(build(&lagged_cfg).as_mut(), &data);
    let rms = |e: &[f64]| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let (r_prev, r_lag) = (rms(tail), rms(&lagged[lagged.len() - 10_000..]));
    println!("last 100 s RMS: gyro_sample previous {r_prev:.3}°, current {r_lag:.3}°");
    assert!(r_lag > 3.0 * r_prev && r_lag < 1.0, "{r_lag} vs {r_prev}");
}
