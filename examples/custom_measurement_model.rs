//! A measurement model of your own, named by TOML and run by the shipped `magyq` CLI.
//!
//! This one file is all a new part needs: its spec (the TOML keys), its `KIND`, its registration
//! (`#[typetag::serde]` for parsing, `inventory::submit!` for `print-default` and the lists) and
//! the running model. `main` is the shipped CLI's entry point, so this example is `magyq` with
//! one more kind (docs/extending.md):
//!
//! ```text
//! cargo run --release --example custom_measurement_model -- print-default example_tilt
//! cargo run --release --example custom_measurement_model -- run \
//!     --config examples/custom_measurement_model.toml \
//!     --input tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz --output tilt.csv
//! ```
//!
//! The model is a plain tilt update: when the accelerometer norm is close to gravity, it
//! compares the specific force rotated into the nav frame with (0, 0, −g) (NED), like the QSF
//! acceleration update of paper Eq 36 with the Earth reference, but with its own detector-free
//! gate.

use magyq::ekf::{BlockKind, MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq::geometry::{Quat, h1, h2};
use magyq::measurement::{BoxedMeasurement, MeasurementModelSpec, measurement_part};
use magyq::sensors::{Epoch, blocks};
use magyq::spec::{KeyPath, Kind, SpecError, positive};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// TOML: `[[filter.updates]] kind = "example_tilt"`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TiltSpec {
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// Apply only when | ‖y_a‖ − g | is below this, m/s².
    pub max_norm_error_m_s2: f64,
    /// Accelerometer noise std, m/s² (R = σ² I).
    pub sigma_m_s2: f64,
}

impl Default for TiltSpec {
    fn default() -> Self {
        Self { gravity_m_s2: 9.81, max_norm_error_m_s2: 0.2, sigma_m_s2: 0.5 }
    }
}

impl Kind for TiltSpec {
    const KIND: &'static str = "example_tilt";
}

magyq::spec::inventory::submit!(measurement_part::<TiltSpec>(
    "example: tilt from the accelerometer when its norm is close to gravity"
));

#[typetag::serde(name = "example_tilt")]
impl MeasurementModelSpec for TiltSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        positive(path, "gravity_m_s2", self.gravity_m_s2)?;
        positive(path, "max_norm_error_m_s2", self.max_norm_error_m_s2)?;
        positive(path, "sigma_m_s2", self.sigma_m_s2)?;
        let att = layout
            .require(blocks::ATTITUDE, BlockKind::Quaternion)
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        Ok(Box::new(Tilt { spec: self.clone(), x_att: att.x_offset, dx_att: att.dx_offset }))
    }
}

/// The running model.
pub struct Tilt {
    spec: TiltSpec,
    x_att: usize,
    dx_att: usize,
}

impl MeasurementModel<Epoch> for Tilt {
    fn name(&self) -> &str {
        "example_tilt"
    }

    fn dim(&self) -> usize {
        3
    }

    fn measure(
        &mut self,
        ctx: &Epoch,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        let Some(acc_b) = ctx.sample.acc_b else { return Ok(false) };
        if (acc_b.norm() - self.spec.gravity_m_s2).abs() > self.spec.max_norm_error_m_s2 {
            return Ok(false);
        }
        let o = self.x_att;
        let q = Quat::new(x[o], x[o + 1], x[o + 2], x[o + 3]);
        let reference_n = Vector3::new(0.0, 0.0, -self.spec.gravity_m_s2);
        let innovation = reference_n - h2(&q) * acc_b; // δz = f^n − h2(q) y_a
        y.copy_from_slice(innovation.as_slice());
        h.set_block(0, self.dx_att, &h1(&q, &acc_b));
        r.set_identity_block(0, 0, 3, self.spec.sigma_m_s2.powi(2));
        Ok(true)
    }
}

/// A config that names the plugged-in kind (`examples/custom_measurement_model.toml`).
pub const CONFIG: &str = include_str!("custom_measurement_model.toml");

/// Runs [`CONFIG`] on a BROAD recording and returns the report.
pub fn run_on(
    input: &std::path::Path,
) -> Result<magyq::eval::RunReport, Box<dyn std::error::Error>> {
    magyq::link_all_parts();
    let cfg = magyq::eval::FilterConfig::from_toml_str(CONFIG, "CONFIG")?;
    let mut filter = cfg.build()?;
    let source = magyq::io::open_input(input)?;
    Ok(magyq::eval::run_filter(filter.as_mut(), source, |_, _, _| Ok(()))?)
}

/// The shipped CLI with this file's part linked in: `magyq` run with `args` (the first is the
/// program name).
pub fn magyq_cli<I, T>(args: I) -> std::process::ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    magyq::link_all_parts();
    magyq::cli::main_with_args(args)
}

#[allow(dead_code)]
fn main() -> std::process::ExitCode {
    magyq_cli(std::env::args_os())
}
