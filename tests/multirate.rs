//! Multi-rate input: gyroscope/accelerometer and magnetometer at different times and rates, read
//! from a CSV with empty cells through an `[input.csv]` mapping, run through GyInt and MAGYQ.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

mod common;

use std::io::Write;
use std::path::Path;

use common::sim::{Motion, Sim};
use magyq::eval::FilterConfig;
use magyq::eval::run_filter;
use magyq::filters::FilterError;
use magyq::geometry::{Quat, angle_between};
use magyq::io::{Record, SyncPolicy, open_input_with};
use magyq::sensors::ImuSample;

const MAPPING: &str = r#"
[input.csv]
time = { column = "t_ns", unit = "ns" }
gyro = { columns = ["gx", "gy", "gz"] }
acc = { columns = ["ax", "ay", "az"] }
mag = { columns = ["mx", "my", "mz"], unit = "uT" }
"#;

/// A wobbling device with a gyro bias; 100 Hz samples with their true attitude.
fn simulation() -> Vec<(ImuSample, Quat)> {
    let mut sim = Sim::new();
    sim.duration_s = 60.0;
    sim.motion = Motion::Wobble { rest_s: 5.0, amplitude_rad_s: 0.5 };
    sim.gyro_bias_b = nalgebra::Vector3::new(0.01, -0.02, 0.005);
    sim.run()
}

/// From `split_s` on, the magnetometer goes to its own rows, 3 ms after every 4th IMU row
/// (25 Hz); before, every row has all three sensors.
fn write_csv(path: &Path, data: &[(ImuSample, Quat)], split_s: f64) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "# simulated multi-rate log\nt_ns,gx,gy,gz,ax,ay,az,mx,my,mz")?;
    let v = |x: Option<nalgebra::Vector3<f64>>| match x {
        Some(x) => format!("{},{},{}", x.x, x.y, x.z),
        None => ",,".to_owned(),
    };
    for (k, (s, _)) in data.iter().enumerate() {
        if s.t_s() < split_s {
            writeln!(f, "{},{},{},{}", s.t_ns, v(s.gyro_b), v(s.acc_b), v(s.mag_b_ut))?;
            continue;
        }
        writeln!(f, "{},{},{},,,", s.t_ns, v(s.gyro_b), v(s.acc_b))?;
        if k % 4 == 0 {
            writeln!(f, "{},,,,,,,{}", s.t_ns + 3_000_000, v(s.mag_b_ut))?;
        }
    }
    f.flush()
}

fn config(name: &str, sync: SyncPolicy) -> FilterConfig {
    magyq::link_all_parts();
    let text = std::fs::read_to_string(common::config(name)).unwrap_or_else(|e| panic!("{e}"));
    let mut cfg = FilterConfig::from_toml_str(&format!("{text}\n{MAPPING}"), name)
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(input) = cfg.input.as_mut() {
        input.sync = sync;
    }
    cfg
}

/// Estimates (time, q) of `config` on `path`, or the filter's error.
fn run(cfg: &FilterConfig, path: &Path) -> Result<Vec<(i64, Option<Quat>)>, FilterError> {
    let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
    let spec = cfg.input.clone().unwrap_or_default();
    let source = open_input_with(path, &spec).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    let r = run_filter(filter.as_mut(), source, |rec: &Record, est, _| {
        out.push((rec.sample.t_ns, est.q_nav_from_body));
        Ok(())
    });
    match r {
        Ok(_) => Ok(out),
        Err(magyq::eval::RunError::Filter { source, .. }) => Err(source),
        Err(e) => panic!("{e}"),
    }
}

/// The estimate at each IMU time stamp, and its error against the truth, degrees.
fn at_imu_times(est: &[(i64, Option<Quat>)], data: &[(ImuSample, Quat)]) -> Vec<(Quat, f64)> {
    let by_time: std::collections::HashMap<i64, Quat> =
        est.iter().filter_map(|(t, q)| Some((*t, (*q)?))).collect();
    data.iter()
        .filter_map(|(s, truth)| {
            by_time.get(&s.t_ns).map(|q| (*q, angle_between(q, truth).to_degrees()))
        })
        .collect()
}

#[test]
fn gyint_propagation_is_exact_with_magnetometer_only_samples() {
    let data = simulation();
    let dir = tempfile::tempdir().expect("tempdir");
    let (single, multi) = (dir.path().join("single.csv"), dir.path().join("multi.csv"));
    write_csv(&single, &data, f64::INFINITY).expect("write");
    write_csv(&multi, &data, 10.0).expect("write");
    let cfg = config("gyint.toml", SyncPolicy::Exact);
    let a = at_imu_times(&run(&cfg, &single).expect("runs"), &data);
    let est_multi = run(&cfg, &multi).expect("runs");
    assert!(est_multi.len() > data.len(), "magnetometer rows are samples of their own");
    let b = at_imu_times(&est_multi, &data);
    assert_eq!(a.len(), b.len());
    // a mag-only sample splits [t_k, t_k+1] in two; the held rate over both halves is the same
    // rotation: no bogus Δt, no extra or missing propagation
    let worst = a.iter().zip(&b).map(|(x, y)| angle_between(&x.0, &y.0)).fold(0.0, f64::max);
    assert!(worst < 1e-10, "largest difference {worst} rad");
}

#[test]
fn exact_multirate_from_the_start_initialises_and_sync_imu_runs() {
    let data = simulation();
    let dir = tempfile::tempdir().expect("tempdir");
    let multi = dir.path().join("multi.csv");
    write_csv(&multi, &data, 0.0).expect("write");
    for name in ["gyint.toml", "magyq.toml"] {
        // exact: every 4th sample has no gyroscope; the static-period search treats a missing
        // reading as no evidence and averages each sensor over its own readings
        let est = run(&config(name, SyncPolicy::Exact), &multi).expect("exact sync runs");
        assert!(est.len() > data.len(), "{name}: magnetometer rows are samples of their own");
        let last = at_imu_times(&est, &data).last().map_or(f64::NAN, |e| e.1);
        assert!(last < 1.0, "{name}: final error {last}° with exact sync");
        println!("{name} sync=exact on 100 Hz IMU + 25 Hz mag: final error {last:.3}°");
        // sync = "imu": the magnetometer rides on the next IMU sample (≤ 7 ms later)
        let est = run(&config(name, SyncPolicy::Imu), &multi).expect("runs");
        assert_eq!(est.len(), data.len(), "{name}: one sample per IMU row");
        let errs = at_imu_times(&est, &data);
        let last = errs.last().map_or(f64::NAN, |e| e.1);
        let bound = if name == "gyint.toml" { 1.0 } else { 0.5 };
        assert!(last < bound, "{name}: final error {last}°");
        println!("{name} sync=imu on 100 Hz IMU + 25 Hz mag: final error {last:.3}°");
    }
}

/// Writes every IMU time stamp with the gyroscope; the accelerometer on every `acc_every`-th
/// row and the magnetometer on every `mag_every`-th (the other cells empty).
fn write_decimated(
    path: &Path,
    data: &[(ImuSample, Quat)],
    acc_every: usize,
    mag_every: usize,
) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "# simulated multi-rate log\nt_ns,gx,gy,gz,ax,ay,az,mx,my,mz")?;
    let v = |x: Option<nalgebra::Vector3<f64>>, keep: bool| match x {
        Some(x) if keep => format!("{},{},{}", x.x, x.y, x.z),
        _ => ",,".to_owned(),
    };
    for (k, (s, _)) in data.iter().enumerate() {
        let (acc, mag) = (v(s.acc_b, k % acc_every == 0), v(s.mag_b_ut, k % mag_every == 0));
        writeln!(f, "{},{},{},{}", s.t_ns, v(s.gyro_b, true), acc, mag)?;
    }
    f.flush()
}

/// Attitude errors (deg) after initialisation and the run's counters.
fn errors_and_counters(
    cfg: &FilterConfig,
    path: &Path,
    data: &[(ImuSample, Quat)],
) -> (Vec<f64>, Vec<(String, u64)>) {
    let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
    let spec = cfg.input.clone().unwrap_or_default();
    let source = open_input_with(path, &spec).unwrap_or_else(|e| panic!("{e}"));
    let mut est = Vec::new();
    let report = run_filter(filter.as_mut(), source, |rec: &Record, e, _| {
        est.push((rec.sample.t_ns, e.q_nav_from_body));
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    (at_imu_times(&est, data).into_iter().map(|e| e.1).collect(), report.summary.counters)
}

fn count(counters: &[(String, u64)], suffix: &str) -> u64 {
    counters
        .iter()
        .find(|(k, _)| k.ends_with(suffix))
        .map_or_else(|| panic!("no counter *{suffix} in {counters:?}"), |(_, v)| *v)
}

fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

/// MARU and AGU (Eqs 39–46) across multi-rate gaps: with the magnetometer (and then also the
/// accelerometer) at 1/4 of the gyroscope rate, each reading is compared with the previous one
/// rotated by the gyroscope quaternions chained over the three epochs in between; the updates
/// apply at every reading, and the attitude RMS stays below 2× the full-rate one + 0.01°. A
/// `max_gap_s` below the gap skips them, counted.
#[test]
fn maru_and_agu_bridge_a_quarter_rate_field_sensor() {
    let data = simulation();
    let dir = tempfile::tempdir().expect("tempdir");
    // the simulator's gyro reading k is the rate over [t_k, t_{k+1}] (zero-order hold)
    let text = std::fs::read_to_string(common::config("magyq.toml")).expect("config");
    let (shipped, sim) = ("gyro_sample = \"current\"", "gyro_sample = \"previous\"");
    assert!(text.contains(shipped), "configs/magyq.toml states gyro_sample");
    let text = format!("{}\n{MAPPING}", text.replace(shipped, sim));
    let magyq = |text: &str| {
        let mut cfg =
            FilterConfig::from_toml_str(text, "magyq.toml").unwrap_or_else(|e| panic!("{e}"));
        if let Some(input) = cfg.input.as_mut() {
            input.sync = SyncPolicy::Exact;
        }
        cfg
    };
    let mut rows = Vec::new();
    for (name, acc_every, mag_every) in [("full", 1, 1), ("mag_4", 1, 4), ("acc_mag_4", 4, 4)] {
        let path = dir.path().join(format!("{name}.csv"));
        write_decimated(&path, &data, acc_every, mag_every).expect("write");
        let (err, c) = errors_and_counters(&magyq(&text), &path, &data);
        assert!(err.len() + 100 > data.len(), "{name}: initialised in the first second");
        let tail = &err[1000..]; // after the 5 s rest and initialisation
        let (maru, agu) = (count(&c, ".maru.applied"), count(&c, ".agu.applied"));
        println!(
            "{name}: RMS {:.3}°, final {:.3}°; MARU {maru}, AGU {agu}, bridged mag {} acc {}",
            rms(tail),
            tail[tail.len() - 1],
            count(&c, "multirate.mag.bridged"),
            count(&c, "multirate.acc.bridged"),
        );
        assert_eq!(count(&c, "multirate.mag.too_long") + count(&c, "multirate.acc.too_long"), 0);
        rows.push((name, rms(tail), maru, agu, c));
    }
    let (full, mag4, both4) = (&rows[0], &rows[1], &rows[2]);
    assert_eq!(count(&full.4, "multirate.mag.bridged"), 0, "full rate: one-step gaps only");
    // a quarter of the readings, each bridged over 4 steps; MARU needs the period at both ends
    let bridged = count(&mag4.4, "multirate.mag.bridged");
    assert!(mag4.2 > full.2 / 5 && mag4.2 <= bridged, "MARU {} of {} ({bridged})", mag4.2, full.2);
    assert!(both4.3 > full.3 / 5, "AGU {} of {}", both4.3, full.3);
    assert!(count(&both4.4, "multirate.acc.bridged") >= both4.3);
    // measured: 0.016° at full rate, 0.015° (mag at 1/4), 0.021° (acc and mag at 1/4)
    for r in [mag4, both4] {
        let bound = 2.0 * full.1 + 0.01;
        assert!(r.1 < bound, "{}: RMS {:.3}° vs {:.3}° at full rate", r.0, r.1, full.1);
    }

    // the policy for long gaps: a previous reading older than max_gap_s is not used
    let (old, new) = ("max_gap_s = 0.2", "max_gap_s = 0.02");
    assert!(text.contains(old), "configs/magyq.toml states max_gap_s");
    let cfg = magyq(&text.replacen(old, new, 1));
    let (err, c) = errors_and_counters(&cfg, &dir.path().join("mag_4.csv"), &data);
    assert_eq!(count(&c, ".maru.applied"), 0, "40 ms gaps > max_gap_s = 20 ms");
    let skipped = count(&c, "multirate.mag.too_long");
    assert!(skipped + 10 >= mag4.2, "skipped {skipped}, counted");
    assert!(count(&c, ".agu.applied") > 0, "the accelerometer has no gaps");
    println!("max_gap_s = 0.02: MARU skipped {skipped} times, RMS {:.3}°", rms(&err[1000..]));
}
