//! Helpers shared by the fuzz targets: a scratch file per process, linking every part crate,
//! and a short synthetic sample stream to step built filters with.

use std::path::PathBuf;
use std::sync::OnceLock;

use magyq_io::{Record, RecordSource};
use magyq_sensors::ImuSample;
use nalgebra::Vector3;

/// Forces the crates that register TOML kinds to be linked (typetag registers a kind only if
/// its crate is linked), as the `magyq` facade's `link_all_parts` does.
pub fn link_parts() {
    use std::hint::black_box;
    black_box(std::any::type_name::<magyq_sensors::RestSpec>());
    black_box(std::any::type_name::<magyq_process::GyroQuaternionSpec>());
    black_box(std::any::type_name::<dyn magyq_measurement::MeasurementModelSpec>());
    black_box(std::any::type_name::<magyq_filters::EkfSpec>());
    black_box(std::any::type_name::<magyq_filters::GyIntSpec>());
}

/// A scratch directory of this process (created once, under the system temp dir).
fn scratch_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = if std::path::Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let dir = base.join(format!("magyq-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        dir
    })
}

/// Writes `bytes` to this process's scratch file `name` and returns its path (the readers
/// choose gzip and MCAP handling by the name, as for a user's file).
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("write scratch file");
    path
}

/// Drains at most `limit` records from `source`, checking what every reader promises: the
/// sensor values it delivers are finite and time stamps strictly increase. Errors end it.
pub fn drain(mut source: Box<dyn RecordSource>, limit: usize) {
    let _ = source.describe();
    let _ = source.sensors();
    let _ = source.nominal_rate_hz();
    let _ = source.score_mask();
    let mut prev: Option<i64> = None;
    for _ in 0..limit {
        match source.next() {
            None | Some(Err(_)) => break,
            Some(Ok(Record { sample, .. })) => {
                for v in [sample.gyro_b, sample.acc_b, sample.mag_b_ut].into_iter().flatten() {
                    assert!(v.iter().all(|c| c.is_finite()), "non-finite reading delivered: {v:?}");
                }
                if let Some(p) = prev {
                    assert!(sample.t_ns > p, "time not increasing: {p} then {}", sample.t_ns);
                }
                prev = Some(sample.t_ns);
            }
        }
    }
    let _ = source.stats();
}

/// `n` samples at 100 Hz: 1 s at rest (the filters' static start), then a slow rotation with
/// some readings missing.
pub fn samples(n: usize) -> impl Iterator<Item = ImuSample> {
    (0..n).map(|i| {
        let t = i as f64 * 0.01;
        let moving = t > 1.0;
        let w = if moving { Vector3::new(0.3, -0.2, 0.5) } else { Vector3::zeros() };
        let a = (t - 1.0).max(0.0) * 0.5;
        let acc = Vector3::new(9.81 * a.sin() * 0.2, 0.0, -9.81 * a.cos());
        let mag = Vector3::new(20.0 * a.cos(), 20.0 * a.sin(), 40.0);
        ImuSample {
            t_ns: i as i64 * 10_000_000,
            gyro_b: Some(w),
            acc_b: (i % 7 != 3).then_some(acc),
            mag_b_ut: (i % 5 != 1).then_some(mag),
        }
    })
}
