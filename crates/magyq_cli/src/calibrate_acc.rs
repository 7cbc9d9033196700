//! `magyq calibrate acc`: accelerometer offset and scale from static segments in six or more
//! orientations (`magyq_calib::six_position`), printed as `[input.calibration.acc]`.

use std::path::PathBuf;

use magyq_calib::six_position::{self, AccReading, StaticOptions};

use crate::calibrate_input::{self, Sensor};
use crate::outputs::Outputs;
use crate::{CliError, InputMapArgs};

/// `magyq calibrate acc` arguments.
#[derive(Debug, clap::Args)]
pub struct CalibrateAccArgs {
    /// A recording held still in six or more orientations, each axis once up and once down
    /// (any input `magyq run` reads).
    #[arg(long)]
    pub input: PathBuf,
    /// Local gravity g, m/s².
    #[arg(long, default_value_t = six_position::STANDARD_GRAVITY_M_S2, value_name = "G")]
    pub gravity_m_s2: f64,
    /// Largest standard deviation of any accelerometer axis in a still window (0.5 s), m/s².
    #[arg(long, default_value_t = 0.1)]
    pub max_acc_std_m_s2: f64,
    /// The fit report as JSON (`-` for stdout, then without the TOML).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// `--input-map FILE` and `--topics`, as `magyq run` takes them.
    #[command(flatten)]
    pub map: InputMapArgs,
}

pub(crate) fn run(args: &CalibrateAccArgs) -> Result<(), CliError> {
    for (flag, v) in
        [("--gravity-m-s2", args.gravity_m_s2), ("--max-acc-std-m-s2", args.max_acc_std_m_s2)]
    {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::config(anyhow::anyhow!("{flag} must be positive, got {v}")));
        }
    }
    let to_stdout = crate::json_out::is_stdout(args.json.as_deref());
    let mut outputs = Outputs::new(to_stdout);
    crate::json_out::declare(&mut outputs, args.json.as_deref())?;
    outputs.prepare(std::iter::once(args.input.clone()).chain(args.map.input_map.clone()))?;
    let (source, note) = calibrate_input::open(&args.input, &args.map, Sensor::Acc)?;
    let (mut readings, mut skipped) = (Vec::new(), 0usize);
    for r in source {
        let s = r.map_err(CliError::run)?.sample;
        let Some(a) = s.acc_b else { continue };
        let gyro = s.gyro_b.filter(|w| w.iter().all(|c| c.is_finite()));
        if a.iter().all(|c| c.is_finite()) {
            readings.push(AccReading { t_s: s.t_s(), acc_m_s2: a, gyro_rad_s: gyro });
        } else {
            skipped += 1;
        }
    }
    let name = args.input.display().to_string();
    let fail =
        |e: magyq_calib::CalibError| CliError::run(anyhow::anyhow!("{name}: accelerometer: {e}"));
    if readings.len() < 100 {
        return Err(fail(magyq_calib::CalibError::TooFewSamples {
            sensor: "accelerometer",
            found: readings.len(),
            needed: 100,
        }));
    }
    let opts =
        StaticOptions { max_acc_std_m_s2: args.max_acc_std_m_s2, ..StaticOptions::default() };
    let segments = six_position::static_segments(&readings, &opts);
    let fit = six_position::fit_six_position(&segments, args.gravity_m_s2).map_err(fail)?;
    #[derive(serde::Serialize)]
    struct Report<'a> {
        input: &'a str,
        method: &'static str,
        readings: usize,
        skipped_non_finite: usize,
        #[serde(flatten)]
        fit: &'a six_position::AccFit,
        segments: &'a [six_position::StaticSegment],
    }
    let report = Report {
        input: &name,
        method: six_position::METHOD,
        readings: readings.len(),
        skipped_non_finite: skipped,
        fit: &fit,
        segments: &segments,
    };
    if calibrate_input::publish(outputs, args.json.as_deref(), &report, note)? {
        return Ok(());
    }
    let (o, s) = (fit.offset_m_s2, fit.scale);
    println!(
        "# accelerometer offset and scale of {name}: {}\n\
         # {} readings, {skipped} non-finite skipped; {} static segments in {} orientations\n\
         # g = {} m/s²; residual RMS of ‖diag(s) (a − o)‖ − g: {:.4} m/s² ({} iterations)\n\
         [input.calibration.acc]\n\
         offset_m_s2 = [{:.6}, {:.6}, {:.6}]\n\
         scale = [{:.6}, {:.6}, {:.6}]",
        six_position::METHOD,
        readings.len(),
        fit.segments_used,
        fit.orientations,
        fit.gravity_m_s2,
        fit.residual_rms_m_s2,
        fit.iterations,
        o.x,
        o.y,
        o.z,
        s.x,
        s.y,
        s.z
    );
    Ok(())
}
