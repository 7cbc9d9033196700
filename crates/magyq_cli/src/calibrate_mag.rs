//! `magyq calibrate mag`: magnetometer hard and soft iron by an ellipsoid fit
//! (`magyq_calib::ellipsoid`), printed as `[input.calibration.mag]`.

use std::path::PathBuf;

use magyq_calib::ellipsoid::{self, EllipsoidOptions, FieldNormSource};
use nalgebra::Vector3;

use crate::calibrate_input::{self, Sensor};
use crate::outputs::Outputs;
use crate::{CliError, InputMapArgs};

/// `magyq calibrate mag` arguments.
#[derive(Debug, clap::Args)]
pub struct CalibrateMagArgs {
    /// A recording turned through all orientations (any input `magyq run` reads).
    #[arg(long)]
    pub input: PathBuf,
    /// Local field norm F, µT, the calibrated readings are scaled to (default: the mean
    /// radius of the readings about the fitted centre).
    #[arg(long, value_name = "F")]
    pub field_norm_ut: Option<f64>,
    /// Smallest fraction of the 100 direction cells the readings must visit (≥ 3 readings
    /// each); one rotation plane visits under 0.3.
    #[arg(long, default_value_t = 0.3, value_name = "C")]
    pub min_coverage: f64,
    /// The fit report as JSON (`-` for stdout, then without the TOML).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// `--input-map FILE` and `--topics`, as `magyq run` takes them.
    #[command(flatten)]
    pub map: InputMapArgs,
}

pub(crate) fn run(args: &CalibrateMagArgs) -> Result<(), CliError> {
    if let Some(f) = args.field_norm_ut
        && !(f.is_finite() && f > 0.0)
    {
        return Err(CliError::config(anyhow::anyhow!("--field-norm-ut must be positive, got {f}")));
    }
    if !(args.min_coverage.is_finite() && (0.0..=1.0).contains(&args.min_coverage)) {
        return Err(CliError::config(anyhow::anyhow!(
            "--min-coverage must be between 0 and 1, got {}",
            args.min_coverage
        )));
    }
    let to_stdout = crate::json_out::is_stdout(args.json.as_deref());
    let mut outputs = Outputs::new(to_stdout);
    crate::json_out::declare(&mut outputs, args.json.as_deref())?;
    outputs.prepare(std::iter::once(args.input.clone()).chain(args.map.input_map.clone()))?;
    let (source, note) = calibrate_input::open(&args.input, &args.map, Sensor::Mag)?;
    let mut readings: Vec<Vector3<f64>> = Vec::new();
    for r in source {
        let r = r.map_err(CliError::run)?;
        readings.extend(r.sample.mag_b_ut);
    }
    let opts = EllipsoidOptions {
        field_norm_ut: args.field_norm_ut,
        min_coverage: args.min_coverage,
        ..EllipsoidOptions::default()
    };
    let fit = ellipsoid::fit_ellipsoid(&readings, &opts).map_err(|e| {
        CliError::run(anyhow::anyhow!("{}: magnetometer: {e}", args.input.display()))
    })?;
    #[derive(serde::Serialize)]
    struct Report<'a> {
        input: String,
        method: &'static str,
        #[serde(flatten)]
        fit: &'a ellipsoid::EllipsoidFit,
    }
    let report =
        Report { input: args.input.display().to_string(), method: ellipsoid::METHOD, fit: &fit };
    if calibrate_input::publish(outputs, args.json.as_deref(), &report, note)? {
        return Ok(());
    }
    if fit.field_norm_source == FieldNormSource::Given
        && (fit.mean_radius_ut / fit.field_norm_ut - 1.0).abs() > 0.2
    {
        println!(
            "# WARNING: the readings' mean radius about h ({:.1} µT) is more than 20 % from F \
             ({:.1} µT): the ellipsoid is poorly determined (too few orientations?)",
            fit.mean_radius_ut, fit.field_norm_ut
        );
    }
    print!("{}", text(&args.input.display().to_string(), &fit));
    Ok(())
}

/// The `#` report and the TOML table.
fn text(input: &str, fit: &ellipsoid::EllipsoidFit) -> String {
    let c = &fit.coverage;
    let f_from = match fit.field_norm_source {
        FieldNormSource::Given => format!(
            "given; the readings' mean radius about h is {:.3} µT, far from F when the fit is \
             poorly determined",
            fit.mean_radius_ut
        ),
        FieldNormSource::MeanRadius => {
            "mean radius of the readings about h; --field-norm-ut sets it".to_owned()
        }
    };
    let h = fit.offset_ut;
    let row = |i: usize| {
        let r = fit.soft_iron.row(i);
        format!("[{:.6}, {:.6}, {:.6}]", r[0], r[1], r[2])
    };
    format!(
        "# magnetometer hard and soft iron of {input}: {}\n\
         # {} readings used, {} non-finite skipped\n\
         # field norm F = {:.3} µT ({f_from})\n\
         # residual RMS of ‖S (m − h)‖ − F: {:.3} µT\n\
         # coverage: {} of {} direction cells (≥ {} readings each, {:.0} %), largest gap {:.0}°\n\
         # condition number of the scatter matrix: {:.3e}\n\
         # axis scales (eigenvalues of S): {:.4} {:.4} {:.4}\n\
         [input.calibration.mag]\n\
         offset_ut = [{:.6}, {:.6}, {:.6}]\n\
         soft_iron = [{}, {}, {}]\n",
        ellipsoid::METHOD,
        fit.samples_used,
        fit.skipped_non_finite,
        fit.field_norm_ut,
        fit.residual_rms_ut,
        c.visited,
        c.bins,
        c.min_per_bin,
        100.0 * c.fraction,
        c.largest_gap_deg,
        fit.condition_number,
        fit.axis_scales[0],
        fit.axis_scales[1],
        fit.axis_scales[2],
        h.x,
        h.y,
        h.z,
        row(0),
        row(1),
        row(2)
    )
}
