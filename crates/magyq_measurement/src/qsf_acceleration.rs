//! Acceleration quasi-static field (QSF) update (paper §6.1, Eqs 36, 37, 38).

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::{Quat, h1, h2};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, positive};
use nalgebra::{Matrix3, Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{
    AttitudeSlot, blocks, check_common, optional_vector, qsf_inputs, require_attitude,
    rotation_error_jacobian, vec3_at,
};
use crate::qsf_magnetic::qsf_residual;
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// Eqs 36–37 (additive quaternion error), with f = y_a − b̂_a:
/// y = f_ref − h2(q̂) f, H_attitude = h1(q̂, f), H_accel_bias = −h2(q̂).
pub fn qsf_acceleration_innovation(
    q: &Quat,
    y_a: &Vector3<f64>,
    b_a: &Vector3<f64>,
    f_ref: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3x4<f64>, Matrix3<f64>) {
    let f = y_a - b_a;
    (qsf_residual(q, &f, f_ref), h1(q, &f), -h2(q))
}

/// Eq 36 with a multiplicative attitude error δθ: y as above, H_attitude = −h2(q̂)\[f\]×,
/// H_accel_bias = −h2(q̂).
pub fn qsf_acceleration_innovation_rotation_error(
    q: &Quat,
    y_a: &Vector3<f64>,
    b_a: &Vector3<f64>,
    f_ref: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let f = y_a - b_a;
    (qsf_residual(q, &f, f_ref), rotation_error_jacobian(q, &f), -h2(q))
}

/// Spec of `kind = "qsf_acceleration"`: the acceleration QSF update of Eqs 36 and 37.
///
/// Applies while the acceleration detector is inside a period that has a reference vector and
/// the sample has an accelerometer reading. Uses b̂_a from the `accel_bias` block when the
/// layout has one (zero otherwise). Works with a `Quaternion` or `RotationError` attitude block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QsfAccelerationSpec {
    /// Accelerometer white-noise std σ_a (Eq 12), m/s²; R = σ_a² I3 · r_inflation (Eq 37).
    /// Default 0.05.
    pub sigma_m_s2: f64,
    /// Use only Earth (gravity) references ("first case", paper §6.1). Default false.
    pub only_earth_reference: bool,
    /// Chi-square gate on the NIS (3 dof; e.g. 16.27 at 99.9 %, math §11 item 8). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R (math §8). Default 1.0, > 0.
    pub r_inflation: f64,
}

impl Default for QsfAccelerationSpec {
    fn default() -> Self {
        Self { sigma_m_s2: 0.05, only_earth_reference: false, chi2_gate: None, r_inflation: 1.0 }
    }
}

impl QsfAccelerationSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(
        &self,
        path: &KeyPath,
        layout: &StateLayout,
    ) -> Result<QsfAcceleration, SpecError> {
        positive(path, "sigma_m_s2", self.sigma_m_s2)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        let attitude = require_attitude(layout, path)?;
        let accel_bias = optional_vector(layout, path, blocks::ACCEL_BIAS, 3)?;
        Ok(QsfAcceleration {
            attitude,
            accel_bias,
            r_diag: self.sigma_m_s2 * self.sigma_m_s2 * self.r_inflation,
            only_earth_reference: self.only_earth_reference,
            chi2_gate: self.chi2_gate,
        })
    }
}

impl magyq_spec::Kind for QsfAccelerationSpec {
    const KIND: &'static str = "qsf_acceleration";
}

magyq_spec::inventory::submit!(crate::measurement_part::<QsfAccelerationSpec>(
    "quasi-static acceleration field update (Eqs 36–38)"
));

#[typetag::serde(name = "qsf_acceleration")]
impl MeasurementModelSpec for QsfAccelerationSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The acceleration QSF update built from a [`QsfAccelerationSpec`].
#[derive(Debug, Clone)]
pub struct QsfAcceleration {
    attitude: AttitudeSlot,
    /// (x_offset, dx_offset) of `accel_bias`, if the layout has it.
    accel_bias: Option<(usize, usize)>,
    r_diag: f64,
    only_earth_reference: bool,
    chi2_gate: Option<f64>,
}

impl MeasurementModel<Epoch> for QsfAcceleration {
    fn name(&self) -> &str {
        "qsf_acceleration"
    }

    fn dim(&self) -> usize {
        3
    }

    fn chi2_gate(&self) -> Option<f64> {
        self.chi2_gate
    }

    fn measure(
        &mut self,
        ctx: &Epoch,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        let inputs = qsf_inputs(&ctx.acc, self.only_earth_reference, ctx.sample.acc_b);
        let Some((f_ref, y_a)) = inputs else { return Ok(false) };
        let q = self.attitude.quat(x);
        let b_a = self.accel_bias.map_or_else(Vector3::zeros, |(xo, _)| vec3_at(x, xo));
        let f = y_a - b_a;
        // h2(q̂) once for the residual (Eq 36) and the accel-bias columns (Eq 37)
        let rot = h2(&q);
        y.copy_from_slice((f_ref - rot * f).as_slice());
        self.attitude.write_jacobian(h, 0, x, &q, &f);
        if let Some((_, dxo)) = self.accel_bias {
            h.set_block(0, dxo, &(-rot));
        }
        // R = σ² I3 · r_inflation; R is zeroed by the engine, so only its diagonal is written
        r.set_diagonal_block(0, &[self.r_diag; 3]);
        Ok(true)
    }
}
