//! `magyq calibrate`: sensor corrections from a recording, printed as the `[input.calibration]`
//! TOML every reader applies (`magyq_io::calibration`).

use std::path::PathBuf;

use crate::CliError;

/// `magyq calibrate` arguments.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// The sensor.
    #[command(subcommand)]
    pub what: CalibrateWhat,
}

/// Which sensor to calibrate.
#[derive(Debug, clap::Subcommand)]
pub enum CalibrateWhat {
    /// Gyroscope bias: the mean rate of a recording at rest
    Gyro {
        /// A recording of the sensor at rest (any input `magyq run` reads).
        #[arg(long)]
        input: PathBuf,
        /// Largest standard deviation of the rate on any axis, rad/s, for the recording to
        /// count as at rest.
        #[arg(long, default_value_t = 0.02)]
        max_std_rad_s: f64,
    },
    /// Magnetometer hard and soft iron: an ellipsoid fit of a recording turned through all
    /// orientations
    Mag(crate::calibrate_mag::CalibrateMagArgs),
    /// Accelerometer offset and scale: six or more static orientations, each axis up and down
    Acc(crate::calibrate_acc::CalibrateAccArgs),
}

/// Running mean and variance (Welford) of a 3-vector.
#[derive(Default)]
struct Moments {
    n: u64,
    mean: [f64; 3],
    m2: [f64; 3],
}

impl Moments {
    fn push(&mut self, v: &nalgebra::Vector3<f64>) {
        self.n += 1;
        for k in 0..3 {
            let d = v[k] - self.mean[k];
            self.mean[k] += d / self.n as f64;
            self.m2[k] += d * (v[k] - self.mean[k]);
        }
    }
    fn std(&self) -> [f64; 3] {
        let n = self.n.max(2) as f64 - 1.0;
        self.m2.map(|m| (m / n).sqrt())
    }
}

pub(crate) fn run(args: &CalibrateArgs) -> Result<(), CliError> {
    match &args.what {
        CalibrateWhat::Gyro { input, max_std_rad_s } => gyro(input, *max_std_rad_s),
        CalibrateWhat::Mag(a) => crate::calibrate_mag::run(a),
        CalibrateWhat::Acc(a) => crate::calibrate_acc::run(a),
    }
}

fn gyro(input: &std::path::Path, max_std: f64) -> Result<(), CliError> {
    if !(max_std.is_finite() && max_std > 0.0) {
        return Err(CliError::config(anyhow::anyhow!(
            "--max-std-rad-s must be positive, got {max_std}"
        )));
    }
    let source = magyq_io::open_input(input).map_err(CliError::run)?;
    let (mut m, mut non_finite) = (Moments::default(), 0u64);
    for r in source {
        let r = r.map_err(CliError::run)?;
        match r.sample.gyro_b {
            Some(w) if w.iter().all(|x| x.is_finite()) => m.push(&w),
            Some(_) => non_finite += 1,
            None => {}
        }
    }
    if m.n < 100 {
        return Err(CliError::run(anyhow::anyhow!(
            "{}: {} gyroscope readings; at least 100 are needed for a bias",
            input.display(),
            m.n
        )));
    }
    let std = m.std();
    if let Some(k) = (0..3).find(|&k| std[k] > max_std) {
        return Err(CliError::run(anyhow::anyhow!(
            "{}: not at rest: the {} rate varies by {:.4} rad/s (std), above --max-std-rad-s {max_std}",
            input.display(),
            ['x', 'y', 'z'][k],
            std[k]
        )));
    }
    let n = m.n as f64;
    println!(
        "# gyroscope bias from {} readings of {} ({} non-finite skipped)\n\
         # std per axis {:.3e} {:.3e} {:.3e} rad/s; standard error of the mean {:.1e} rad/s\n\
         [input.calibration.gyro]\nbias_rad_s = [{:.6e}, {:.6e}, {:.6e}]",
        m.n,
        input.display(),
        non_finite,
        std[0],
        std[1],
        std[2],
        std.iter().fold(0.0f64, |a, s| a.max(*s)) / n.sqrt(),
        m.mean[0],
        m.mean[1],
        m.mean[2]
    );
    Ok(())
}
