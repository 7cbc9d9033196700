//! Every shipped EKF config, driven with random finite inputs (rates up to sensor saturation,
//! random time steps within and beyond `[time_gaps] max_s`, sensor dropouts), keeps its
//! invariants after every step: P symmetric and positive definite, quaternions unit, state
//! finite, and no step fails.
//!
//! - ``*_keeps_its_invariants`: a property test (proptest, deterministic seed),
//!   [`CASES`] cases × [`STEPS`] steps per config; a failure prints the case to replay.
//! - `soak_*`: one long streamed input with the same checks after every step, 5·10⁴ steps in the
//!   test command and 10⁷ in release through `tools/soak.sh` (`MAGYQ_SOAK_STEPS`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use std::path::PathBuf;

use magyq::ekf::{BlockKind, Ekf};
use magyq::eval::FilterConfig;
use magyq::filters::{Estimate, Filter};
use magyq::sensors::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestError, TestRng, TestRunner};

/// Property-test cases per config.
const CASES: u32 = 32;
/// Steps per case.
const STEPS: usize = 2000;

/// Sensor saturation: gyroscope rad/s, accelerometer m/s², magnetometer µT.
const GYRO_MAX: f64 = 35.0;
const ACC_MAX: f64 = 160.0;
const MAG_MAX: f64 = 1000.0;

/// Largest relative asymmetry |P_ij − P_ji| / √(P_ii P_jj) accepted.
const SYM_TOL: f64 = 1e-9;
/// Largest |‖q‖ − 1| accepted.
const UNIT_TOL: f64 = 1e-9;

// ---------------------------------------------------------------------------------------------
// the shipped EKF configs

struct Shipped {
    file: String,
    text: String,
    max_gap_s: f64,
}

/// The `configs/*.toml` whose built filter runs on the EKF engine.
fn shipped_ekf_configs() -> Vec<Shipped> {
    magyq::link_all_parts();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("configs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for path in paths {
        let (cfg, filter) = FilterConfig::load_and_build(&path).expect("shipped config builds");
        if filter.ekf().is_some() {
            out.push(Shipped {
                file: path.file_name().expect("name").to_string_lossy().into_owned(),
                text: std::fs::read_to_string(&path).expect("read"),
                max_gap_s: cfg.time_gaps.max_s,
            });
        }
    }
    out
}

fn build(shipped: &Shipped) -> Box<dyn Filter> {
    let cfg = FilterConfig::from_toml_str(&shipped.text, &shipped.file).expect("parses");
    cfg.build().expect("builds")
}

// ---------------------------------------------------------------------------------------------
// a streamed, seeded input

/// How hostile one generated input is.
#[derive(Debug, Clone, Copy)]
struct Params {
    seed: u64,
    /// Nominal sampling rate, Hz.
    rate_hz: f64,
    /// Probability that a sample lacks the gyroscope, accelerometer, magnetometer reading.
    p_drop: [f64; 3],
    /// Probability that a new segment is random values up to saturation (else calm or moving).
    p_hostile: f64,
    /// Probability per step of a gap shorter than the configured limit.
    p_gap: f64,
    /// Probability per step of a gap longer than the configured limit.
    p_long_gap: f64,
    /// Probability per step of an irregular step (1 ns up to twice the nominal period).
    p_jitter: f64,
}

fn params() -> impl Strategy<Value = Params> {
    (
        any::<u64>(),
        prop_oneof![Just(100.0), Just(285.714_285_7), 20.0..1000.0f64],
        [0.0..0.6f64, 0.0..0.6f64, 0.0..0.6f64],
        0.0..0.6f64,
        0.0..0.02f64,
        0.0..0.002f64,
        0.0..0.2f64,
    )
        .prop_map(|(seed, rate_hz, p_drop, p_hostile, p_gap, p_long_gap, p_jitter)| Params {
            seed,
            rate_hz,
            p_drop,
            p_hostile,
            p_gap,
            p_long_gap,
            p_jitter,
        })
}

/// splitmix64: small, seeded, good enough for test inputs.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn normal(&mut self) -> f64 {
        // Box–Muller
        let u = self.unit().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * self.unit()).cos()
    }
    fn vec(&mut self, max: f64) -> Vector3<f64> {
        Vector3::new(self.range(-max, max), self.range(-max, max), self.range(-max, max))
    }
}

#[derive(Debug, Clone, Copy)]
enum Segment {
    /// At rest: constant attitude, sensor noise only (lets the filters initialise and the
    /// rest/quasi-static detectors fire).
    Rest,
    /// Turning at a constant rate (up to saturation), consistent accelerometer and
    /// magnetometer readings plus noise and occasional spikes.
    Turn(Vector3<f64>),
    /// Independent random readings up to saturation.
    Hostile,
    /// Every component at ± its saturation value.
    Saturated,
}

/// An endless stream of samples, generated one at a time (no allocation per sample).
struct InputStream {
    p: Params,
    rng: Rng,
    period_ns: i64,
    max_gap_ns: i64,
    t_ns: i64,
    q: UnitQuaternion<f64>,
    segment: Segment,
    left: usize,
    /// Samples of guaranteed rest still to come (at the start and after a long gap), so that
    /// every filter can (re)initialise.
    rest_left: usize,
    rest_len: usize,
}

/// Gravity as specific force in NED (+1 g up at rest), m/s², and a magnetic field, µT.
const F_NAV: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);
const M_NAV: Vector3<f64> = Vector3::new(20.0, 1.5, 44.0);

impl InputStream {
    fn new(p: Params, max_gap_s: f64) -> Self {
        let period_ns = (1e9 / p.rate_hz).round() as i64;
        let rest_len = (1.5 * p.rate_hz).ceil() as usize;
        let mut rng = Rng(p.seed);
        let q = UnitQuaternion::from_scaled_axis(rng.vec(3.0));
        Self {
            p,
            rng,
            period_ns,
            max_gap_ns: (max_gap_s * 1e9).round() as i64,
            t_ns: 1_000_000_000,
            q,
            segment: Segment::Rest,
            left: 0,
            rest_left: rest_len,
            rest_len,
        }
    }

    fn next_segment(&mut self) {
        let r = &mut self.rng;
        self.left = 1 + (r.unit() * 3.0 * self.p.rate_hz) as usize;
        self.segment = if r.chance(self.p.p_hostile) {
            if r.chance(0.3) { Segment::Saturated } else { Segment::Hostile }
        } else if r.chance(0.3) {
            Segment::Rest
        } else {
            // mostly moderate rates, sometimes up to saturation
            let max = if r.chance(0.2) { GYRO_MAX } else { 3.0 };
            Segment::Turn(r.vec(max))
        };
    }

    fn step_time(&mut self) {
        let (p, r) = (self.p, &mut self.rng);
        let calm = self.rest_left > 0;
        let dt = if !calm && r.chance(p.p_long_gap) {
            // beyond the limit: the filter restarts (a new rest period follows)
            self.rest_left = self.rest_len;
            self.max_gap_ns + 1 + (r.unit() * 100.0 * self.max_gap_ns as f64) as i64
        } else if !calm && r.chance(p.p_gap) {
            // within the limit (up to exactly the limit)
            self.period_ns + (r.unit() * (self.max_gap_ns - self.period_ns) as f64) as i64
        } else if !calm && r.chance(p.p_jitter) {
            if r.chance(0.1) { 1 } else { 1 + (r.unit() * 2.0 * self.period_ns as f64) as i64 }
        } else {
            self.period_ns
        };
        self.t_ns += dt.max(1);
    }
}

impl Iterator for InputStream {
    type Item = ImuSample;

    fn next(&mut self) -> Option<ImuSample> {
        self.step_time();
        let segment = if self.rest_left > 0 {
            self.rest_left -= 1;
            Segment::Rest
        } else {
            if self.left == 0 {
                self.next_segment();
            }
            self.left -= 1;
            self.segment
        };
        let dt_s = self.period_ns as f64 * 1e-9;
        let r = &mut self.rng;
        let noise = |r: &mut Rng, s: f64| Vector3::new(r.normal(), r.normal(), r.normal()) * s;
        let (gyro, acc, mag) = match segment {
            Segment::Rest => (
                noise(r, 0.002),
                self.q.inverse() * F_NAV + noise(r, 0.02),
                self.q.inverse() * M_NAV + noise(r, 0.2),
            ),
            Segment::Turn(w) => {
                self.q *= UnitQuaternion::from_scaled_axis(w * dt_s);
                let spike = |r: &mut Rng, max: f64| {
                    if r.chance(0.01) { r.vec(max) } else { Vector3::zeros() }
                };
                let acc = self.q.inverse() * F_NAV + noise(r, 0.3) + spike(r, ACC_MAX);
                let mag = self.q.inverse() * M_NAV + noise(r, 1.0) + spike(r, MAG_MAX);
                (w + noise(r, 0.01), acc, mag)
            }
            Segment::Hostile => (r.vec(GYRO_MAX), r.vec(ACC_MAX), r.vec(MAG_MAX)),
            Segment::Saturated => {
                let sat = |r: &mut Rng, max: f64| {
                    Vector3::from_fn(|_, _| if r.chance(0.5) { max } else { -max })
                };
                (sat(r, GYRO_MAX), sat(r, ACC_MAX), sat(r, MAG_MAX))
            }
        };
        let clamp = |v: Vector3<f64>, max: f64| v.map(|c| c.clamp(-max, max));
        let calm = self.rest_left > 0;
        let [dg, da, dm] = self.p.p_drop;
        let keep = |r: &mut Rng, p: f64| calm || !r.chance(p);
        Some(ImuSample {
            t_ns: self.t_ns,
            gyro_b: keep(r, dg).then(|| clamp(gyro, GYRO_MAX)),
            acc_b: keep(r, da).then(|| clamp(acc, ACC_MAX)),
            mag_b_ut: keep(r, dm).then(|| clamp(mag, MAG_MAX)),
        })
    }
}

// ---------------------------------------------------------------------------------------------
// the checks

/// Scratch for the Cholesky factor (no allocation per step).
struct Checker {
    l: Vec<f64>,
}

impl Checker {
    fn new() -> Self {
        Self { l: Vec::new() }
    }

    /// The invariants after one step; `Err` says which one broke.
    fn check(&mut self, filter: &dyn Filter, est: &Estimate) -> Result<(), String> {
        let Some(q) = est.q_nav_from_body else {
            return Ok(()); // not initialised (yet, or again after a long gap): P is not set
        };
        if !q.iter().all(|c| c.is_finite()) || (q.norm() - 1.0).abs() > UNIT_TOL {
            return Err(format!("estimate quaternion {q:?} not unit (‖q‖ = {})", q.norm()));
        }
        let ekf = filter.ekf().ok_or("no EKF engine")?;
        self.check_state(ekf)?;
        check_symmetric(ekf)?;
        self.check_positive_definite(ekf)
    }

    fn check_state(&self, ekf: &Ekf) -> Result<(), String> {
        let x = ekf.x();
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!("x[{i}] = {} is not finite", x[i]));
        }
        for b in ekf.layout().blocks() {
            if matches!(b.kind, BlockKind::Quaternion | BlockKind::RotationError) {
                let n = x[b.x_offset..b.x_offset + b.x_len].iter().map(|v| v * v).sum::<f64>();
                if (n.sqrt() - 1.0).abs() > UNIT_TOL {
                    return Err(format!("block {} has norm {}", b.name, n.sqrt()));
                }
            }
        }
        Ok(())
    }

    /// P must be positive definite except along its structural null directions, where it
    /// must be positive semi-definite: an additive quaternion block (MAGYQ, MARG EKF) has no
    /// variance along its own direction q (the norm is fixed by normalisation), and a pinned
    /// state (b_qω[0] in MAGYQ) has a zero row. With u those unit directions, the check is a
    /// Cholesky factorisation of M = Π P Π + s Σ u uᵀ (Π = I − Σ u uᵀ, s = mean variance),
    /// which succeeds iff P is positive definite on the complement of the u, plus
    /// uᵀ P u ≥ −1e-12·s for each u.
    fn check_positive_definite(&mut self, ekf: &Ekf) -> Result<(), String> {
        let n = ekf.layout().dx_dim();
        let p = nalgebra::DMatrix::from_fn(n, n, |i, j| ekf.p(i, j));
        let s = p.trace() / n as f64;
        let mut nulls: Vec<nalgebra::DVector<f64>> = Vec::new();
        for b in ekf.layout().blocks() {
            if b.kind == BlockKind::Quaternion {
                let q = &ekf.x()[b.x_offset..b.x_offset + 4];
                let mut u = nalgebra::DVector::zeros(n);
                u.rows_mut(b.dx_offset, 4).copy_from_slice(q);
                nulls.push(u.normalize());
            }
        }
        for i in 0..n {
            if p.row(i).iter().all(|v| *v == 0.0) {
                let mut u = nalgebra::DVector::zeros(n);
                u[i] = 1.0;
                nulls.push(u);
            }
        }
        let mut proj = nalgebra::DMatrix::identity(n, n);
        for u in &nulls {
            let along = u.dot(&(&p * u));
            if along < -1e-12 * s {
                return Err(format!("P has negative variance {along:e} along {u:?}"));
            }
            proj -= u * u.transpose();
        }
        let mut m = &proj * &p * &proj;
        for u in &nulls {
            m += u * u.transpose() * s;
        }
        self.l.clear();
        self.l.resize(n * n, 0.0);
        let l = &mut self.l;
        for j in 0..n {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            if !(d > 0.0 && d.is_finite()) {
                let eig = p.clone().symmetric_eigen().eigenvalues;
                return Err(format!(
                    "P not positive definite: pivot {j} = {d:e} (P[{j},{j}] = {:e}); \
                     eigenvalues {:e} … {:e}",
                    p[(j, j)],
                    eig.min(),
                    eig.max()
                ));
            }
            let djj = d.sqrt();
            l[j * n + j] = djj;
            for i in j + 1..n {
                let mut v = m[(i, j)];
                for k in 0..j {
                    v -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = v / djj;
            }
        }
        Ok(())
    }
}

fn check_symmetric(ekf: &Ekf) -> Result<(), String> {
    let n = ekf.layout().dx_dim();
    for i in 0..n {
        for j in 0..i {
            let (a, b) = (ekf.p(i, j), ekf.p(j, i));
            let scale = (ekf.p(i, i) * ekf.p(j, j)).abs().sqrt();
            if !a.is_finite() || !b.is_finite() || (a - b).abs() > SYM_TOL * scale {
                return Err(format!("P[{i},{j}] = {a:e} but P[{j},{i}] = {b:e} (scale {scale:e})"));
            }
        }
    }
    Ok(())
}

/// Runs `steps` samples of `input` through `filter`, checking after every step. Returns how
/// many steps had an initialised filter.
fn drive(
    filter: &mut dyn Filter,
    input: impl Iterator<Item = ImuSample>,
    steps: usize,
) -> Result<u64, String> {
    let mut checker = Checker::new();
    let mut initialised = 0;
    for (i, sample) in input.take(steps).enumerate() {
        let est = filter.step(&sample).map_err(|e| format!("step {i} failed: {e}"))?;
        checker.check(filter, &est).map_err(|e| format!("after step {i} ({sample:?}): {e}"))?;
        initialised += u64::from(est.q_nav_from_body.is_some());
    }
    Ok(initialised)
}

// ---------------------------------------------------------------------------------------------
// the tests

/// The shipped EKF configs, each with a test below.
const TESTED: [&str; 5] =
    ["euler_dcm.toml", "magyq.toml", "marg_ekf.toml", "mekf.toml", "mekf_robust.toml"];

#[test]
fn every_shipped_ekf_config_has_an_invariant_test() {
    let names: Vec<String> = shipped_ekf_configs().into_iter().map(|s| s.file).collect();
    assert_eq!(names, TESTED, "add a test below for each shipped EKF config");
}

/// The property test on one shipped config: [`CASES`] random inputs of [`STEPS`] steps.
fn keeps_its_invariants(file: &str) {
    let shipped = shipped_ekf_configs()
        .into_iter()
        .find(|s| s.file == file)
        .unwrap_or_else(|| panic!("{file} is not a shipped EKF config"));
    let config = Config { cases: CASES, failure_persistence: None, ..Config::default() };
    let rng = TestRng::deterministic_rng(RngAlgorithm::ChaCha);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let initialised = std::cell::Cell::new(0u64);
    let result = runner.run(&params(), |p| {
        let mut filter = build(&shipped);
        let input = InputStream::new(p, shipped.max_gap_s);
        let n = drive(filter.as_mut(), input, STEPS).map_err(TestCaseError::fail)?;
        initialised.set(initialised.get() + n);
        Ok(())
    });
    match result {
        Ok(()) => {}
        Err(TestError::Fail(reason, p)) => panic!("{file}: {reason}\n  input: {p:?}"),
        Err(e) => panic!("{file}: {e}"),
    }
    // the checks ran on an initialised filter for most steps
    let (initialised, total) = (initialised.get(), u64::from(CASES) * STEPS as u64);
    assert!(initialised > total / 2, "{file}: only {initialised}/{total} steps initialised");
}

#[test]
fn magyq_keeps_its_invariants() {
    keeps_its_invariants("magyq.toml");
}

#[test]
fn marg_ekf_keeps_its_invariants() {
    keeps_its_invariants("marg_ekf.toml");
}

#[test]
fn mekf_keeps_its_invariants() {
    keeps_its_invariants("mekf.toml");
}

/// Failed until the Euler-angle process model got a variance ceiling (`max_angle_variance_rad2`,
/// engine `set_variance_ceiling`): saturated rates near gimbal lock with every update rejected
/// grew the angle variances to 10¹² rad², P's condition number passed 1/ε and its Cholesky
/// factorisation failed (docs/fuzzing.md, "EKF invariants").
#[test]
fn euler_dcm_keeps_its_invariants() {
    keeps_its_invariants("euler_dcm.toml");
}

/// Failed until the strapdown low-pass of `inertial_gravity` became an exact state-space step:
/// the biquad with Δt-dependent coefficients carried a long step's jump into the next short
/// ones as a rate, its output reached 10⁶ on a ±200 m/s² input, and the gravity update, whose
/// Jacobian scales with it, collapsed the tilt variance to 1e-17 (docs/fuzzing.md).
#[test]
fn mekf_robust_keeps_its_invariants() {
    keeps_its_invariants("mekf_robust.toml");
}

/// Steps of a soak run in the test command; `MAGYQ_SOAK_STEPS` sets more (`tools/soak.sh`
/// runs 10⁷ in release).
const SOAK_STEPS_DEFAULT: usize = 50_000;

fn soak_steps() -> usize {
    match std::env::var("MAGYQ_SOAK_STEPS") {
        Ok(v) => v.parse().unwrap_or_else(|e| panic!("MAGYQ_SOAK_STEPS={v}: {e}")),
        Err(_) => SOAK_STEPS_DEFAULT,
    }
}

fn soak(file: &str) {
    let shipped = shipped_ekf_configs()
        .into_iter()
        .find(|s| s.file == file)
        .unwrap_or_else(|| panic!("{file} is not a shipped EKF config"));
    let p = Params {
        seed: 0x005e_ed0f_50a4,
        rate_hz: 100.0,
        p_drop: [0.01, 0.05, 0.2],
        p_hostile: 0.2,
        p_gap: 0.001,
        p_long_gap: 0.000_01,
        p_jitter: 0.05,
    };
    let mut filter = build(&shipped);
    let started = std::time::Instant::now();
    let input = InputStream::new(p, shipped.max_gap_s);
    let steps = soak_steps();
    let initialised = drive(filter.as_mut(), input, steps).unwrap_or_else(|e| panic!("{e}"));
    let summary = filter.summary();
    let gaps = summary.counters.iter().find(|(k, _)| k == "time_gaps.reinitialised");
    println!(
        "soak {file}: {steps} steps, {initialised} initialised, checks passed, {:.1} s; \
         {gaps:?}",
        started.elapsed().as_secs_f64()
    );
    assert!(initialised > steps as u64 / 2);
}

#[test]
fn soak_magyq() {
    soak("magyq.toml");
}

#[test]
fn soak_mekf_robust() {
    soak("mekf_robust.toml");
}

#[test]
fn soak_euler_dcm() {
    soak("euler_dcm.toml");
}
