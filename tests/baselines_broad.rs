//! The EKF baselines (MARG quaternion EKF, MEKF, Euler-angle DCM EKF) and QUEST on the real BROAD
//! fixtures, scored with the BROAD metric against stated bounds; and the Euler EKF through gimbal
//! lock on simulated data.

mod common;

use common::sim::{Motion, Sim};
use common::{BROAD_FIXTURES, score_config_on_fixture};
use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::geometry::{Quat, angle_between, convert_q_nav_from_body, euler_zyx_from_quat};

/// Upper bounds on the total RMSE per fixture (01, 15, 29, 33), degrees. Measured (release and
/// debug alike): mekf 3.20 / 2.02 / 4.13 / 1.83, marg_ekf 3.47 / 1.79 / 3.39 / 2.13,
/// euler_dcm 3.22 / 1.55 / 2.60–3.63 / 2.58, quest 2.30 / 2.48 / 11.93 / 1.73; the bounds leave
/// ~15 % for platform differences, not for behaviour changes. Trial 29 passes pitch 89° at
/// 49.4 s, where the Euler EKF amplifies rounding (paper §2.1.1): algebraically identical
/// changes of the update kernel (batch vs scalar rows, the order of two partial sums) moved it
/// between 2.60° and 3.63°, so its bound covers that range.
const BOUNDS_DEG: [(&str, [f64; 4]); 5] = [
    ("mekf.toml", [3.7, 2.35, 4.75, 2.1]),
    ("marg_ekf.toml", [4.0, 2.1, 3.9, 2.45]),
    ("euler_dcm.toml", [3.7, 1.8, 4.2, 3.0]),
    ("quest.toml", [2.65, 2.85, 13.7, 2.0]),
    ("mekf_robust.toml", [BOUND_ROBUST[0], BOUND_ROBUST[1], BOUND_ROBUST[2], BOUND_ROBUST[3]]),
];

/// Bounds for `mekf_robust` (01, 15, 29, 33), degrees, from its measured 1.27 / 1.62 / 2.45 /
/// 1.52 plus ~15 % (before the heading consider direction of its tilt update and the slower
/// heading gain: 1.37 / 2.05 / 2.04 / 1.45; trial 29's stationary magnet now costs 0.4° more).
const BOUND_ROBUST: [f64; 4] = [1.5, 1.9, 2.8, 1.75];

#[test]
fn baselines_score_within_bounds_on_every_fixture() {
    for (config, bounds) in BOUNDS_DEG {
        for (trial, bound) in BROAD_FIXTURES.iter().zip(bounds) {
            let s = score_config_on_fixture(config, trial);
            println!(
                "{config} {trial}: total {:.2} heading {:.2} inclination {:.2}",
                s.total_rmse_deg, s.heading_rmse_deg, s.inclination_rmse_deg
            );
            assert!(s.total_rmse_deg < bound, "{config} {trial}: {} ≥ {bound}", s.total_rmse_deg);
            assert_eq!(s.n_missing_estimate, 0, "{config} {trial}: initialised in the rest phase");
            assert!(s.n_scored > 20_000, "{config} {trial}");
        }
    }
}

fn build(toml: &str) -> Box<dyn Filter> {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_toml_str(toml, "test").unwrap_or_else(|e| panic!("{e}"));
    cfg.build().unwrap_or_else(|e| panic!("{e}"))
}

/// A shipped config for the simulator: its gyro reading at k is held over [t_k, t_{k+1}], i.e.
/// the zero-order hold of the previous reading (`gyro_sample = "previous"`).
fn sim_config(name: &str) -> String {
    let text = std::fs::read_to_string(common::config(name)).unwrap_or_else(|e| panic!("{e}"));
    let out = text.replace("gyro_sample = \"current\"", "gyro_sample = \"previous\"");
    assert_ne!(out, text, "{name} sets gyro_sample");
    out
}

/// Per-sample (attitude error °, true |pitch| °) after initialisation.
fn errors(filter: &mut dyn Filter, data: &[(magyq::sensors::ImuSample, Quat)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(data.len());
    for (s, q_true) in data {
        let est = filter.step(s).unwrap_or_else(|e| panic!("{e}"));
        if let Some(q) = est.q_nav_from_body {
            assert!(q.iter().all(|c| c.is_finite()), "finite estimate at {}", s.t_ns);
            let q = convert_q_nav_from_body(&q, filter.frame(), magyq::geometry::Frame::Ned);
            let pitch = euler_zyx_from_quat(q_true).pitch_rad.abs().to_degrees();
            out.push((angle_between(&q, q_true).to_degrees(), pitch));
        }
    }
    out
}

/// Largest error among samples whose true |pitch| is within `lo..hi` degrees.
fn worst(e: &[(f64, f64)], lo: f64, hi: f64) -> f64 {
    e.iter().filter(|(_, p)| (lo..hi).contains(p)).map(|(e, _)| *e).fold(0.0, f64::max)
}

/// `config` with both vector updates switched off (no epoch passes a 1e-9 norm test).
fn propagation_only(config: &str) -> String {
    let out = config
        .replace("max_norm_deviation = 2.0 ", "max_norm_deviation = 1e-9 ")
        .replace("max_norm_deviation = 0.7 ", "max_norm_deviation = 1e-9 ")
        .replace("max_norm_deviation = 0.5 ", "max_norm_deviation = 1e-9 ");
    assert_eq!(out.matches("max_norm_deviation = 1e-9").count(), 2, "both detectors");
    out
}

/// 120 s of a ZYX Euler-angle sweep whose pitch runs through ±90° every 6.3 s (0.5 rad/s) while
/// roll swings ±0.3 rad and yaw turns at 0.2 rad/s; Earth-like fields, MEMS-like noise.
///
/// Measured: with its gravity and magnetic updates the Euler EKF stays finite and within 0.52°
/// near the lock (MEKF 0.04°), 0.43° elsewhere (MEKF 0.14°); the truth comes within 0.047° of
/// ±90°, inside the 1e-3 cos θ clamp. Propagation alone (no updates, first 20 s), the Euler
/// model reaches 1.17° (it loses accuracy at each passage), the MEKF 0.12° (gyro noise only).
#[test]
fn euler_ekf_through_gimbal_lock() {
    let sim = Sim {
        duration_s: 120.0,
        motion: Motion::EulerSweep {
            rest_s: 5.0,
            roll_amp_rad: 0.3,
            pitch_rate_rad_s: 0.5,
            yaw_rate_rad_s: 0.2,
        },
        ..Sim::new()
    };
    let data = sim.run();
    let pitch = |q: &Quat| euler_zyx_from_quat(q).pitch_rad.abs().to_degrees();
    let closest = data.iter().map(|(_, q)| 90.0 - pitch(q)).fold(90.0, f64::min);
    let near_lock = data.iter().filter(|(_, q)| pitch(q) > 86.0).count();
    println!("truth: {near_lock} samples within 4° of ±90°, closest {closest:.3}°");
    assert!(near_lock > 100 && closest < 0.5, "the truth passes the lock");

    let euler_cfg = sim_config("euler_dcm.toml");
    let mekf_cfg = sim_config("mekf.toml");
    let euler = errors(build(&euler_cfg).as_mut(), &data);
    let mekf = errors(build(&mekf_cfg).as_mut(), &data);
    let (e_far, e_near) = (worst(&euler, 0.0, 60.0), worst(&euler, 85.0, 91.0));
    let (m_far, m_near) = (worst(&mekf, 0.0, 60.0), worst(&mekf, 85.0, 91.0));
    println!("Euler EKF: worst {e_far:.2}° at |pitch| < 60°, {e_near:.2}° within 5° of the lock");
    println!("MEKF:      worst {m_far:.2}° at |pitch| < 60°, {m_near:.2}° within 5° of the lock");
    assert!(euler.len() > 11_000 && mekf.len() == euler.len());
    assert!(m_near < 1.0 && m_far < 1.0, "the multiplicative filter has no singularity");
    assert!(e_near < 2.0 && e_far < 2.0, "the updates keep the Euler EKF on track");
    assert!(e_near > 3.0 * m_near, "but the lock costs the Euler EKF accuracy");

    // propagation only: the first 15 s (two passages of the lock)
    let first = &data[..(20.0 * sim.rate_hz) as usize];
    let euler_p = errors(build(&propagation_only(&euler_cfg)).as_mut(), first);
    let mekf_p = errors(build(&propagation_only(&mekf_cfg)).as_mut(), first);
    let (ep, mp) = (worst(&euler_p, 0.0, 91.0), worst(&mekf_p, 0.0, 91.0));
    println!("propagation only, 20 s: Euler worst {ep:.2}°, MEKF worst {mp:.2}°");
    assert!(ep.is_finite() && mp < 1.0);
}
