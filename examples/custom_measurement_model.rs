//! The plug-in point: a measurement model defined outside the workspace crates, registered with
//! typetag, and named by a TOML config.
//!
//! The model here is a plain tilt update: when the accelerometer norm is close to gravity, it
//! compares the specific force rotated into the nav frame with (0, 0, −g) (NED), like the QSF
//! acceleration update of paper Eq 36 with the Earth reference, but with its own detector-free
//! gate. Run it with
//!
//! ```text
//! cargo run --release --example custom_measurement_model [BROAD .csv.gz]
//! ```

use magyq::ekf::{BlockKind, MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq::geometry::{Quat, h1, h2};
use magyq::measurement::{BoxedMeasurement, MeasurementModelSpec};
use magyq::sensors::Epoch;
use magyq::spec::{KeyPath, SpecError, positive};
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

#[typetag::serde(name = "example_tilt")]
impl MeasurementModelSpec for TiltSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        positive(path, "gravity_m_s2", self.gravity_m_s2)?;
        positive(path, "max_norm_error_m_s2", self.max_norm_error_m_s2)?;
        positive(path, "sigma_m_s2", self.sigma_m_s2)?;
        let att = layout
            .require("attitude", BlockKind::Quaternion)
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

/// A config that names the plugged-in kind.
pub const CONFIG: &str = r#"
name = "gyro_quaternion_with_tilt"
frame = "ned"
[filter]
kind = "ekf"
[filter.process]
kind = "gyro_quaternion"
[[filter.updates]]
kind = "example_tilt"
sigma_m_s2 = 0.5
"#;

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

#[allow(dead_code)]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz"
    );
    let input = std::env::args().nth(1).unwrap_or_else(|| default.to_owned());
    let report = run_on(std::path::Path::new(&input))?;
    if let Some(s) = report.score {
        println!(
            "example_tilt on {input}: {} samples, BROAD RMSE total {:.2}°, heading {:.2}°, inclination {:.2}°",
            s.n_scored, s.total_rmse_deg, s.heading_rmse_deg, s.inclination_rmse_deg
        );
    }
    for (name, n) in report.summary.counters {
        println!("  {name}: {n}");
    }
    Ok(())
}
