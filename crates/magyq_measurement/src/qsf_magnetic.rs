//! Magnetic quasi-static field (QSF) update (paper §6.1, Eqs 35, 37, 38).

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::{Quat, h1, h2};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, positive};
use nalgebra::{Matrix3, Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{
    AttitudeSlot, check_common, qsf_inputs, require_attitude, rotation_error_jacobian,
};
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// Innovation of a QSF update: `v_ref − h2(q̂) v_b` (Eqs 35, 36).
pub fn qsf_residual(q: &Quat, v_b: &Vector3<f64>, v_ref: &Vector3<f64>) -> Vector3<f64> {
    v_ref - h2(q) * v_b
}

/// Eq 35 and Eq 37 (additive quaternion error): y = m_ref − h2(q̂) y_m, H_attitude = h1(q̂, y_m).
pub fn qsf_magnetic_innovation(
    q: &Quat,
    y_m: &Vector3<f64>,
    m_ref: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3x4<f64>) {
    (qsf_residual(q, y_m, m_ref), h1(q, y_m))
}

/// Eq 35 with a multiplicative attitude error δθ: y as above, H_attitude = −h2(q̂)\[y_m\]×.
pub fn qsf_magnetic_innovation_rotation_error(
    q: &Quat,
    y_m: &Vector3<f64>,
    m_ref: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    (qsf_residual(q, y_m, m_ref), rotation_error_jacobian(q, y_m))
}

/// Spec of `kind = "qsf_magnetic"`: the magnetic QSF update of Eqs 35 and 37.
///
/// Applies while the magnetic detector is inside a period that has a reference vector and the
/// sample has a magnetometer reading. Works with a `Quaternion` (paper) or `RotationError`
/// attitude block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QsfMagneticSpec {
    /// Magnetometer white-noise std σ_m (Eq 11), µT; R = σ_m² I3 · r_inflation (Eq 37). Default 1.0.
    pub sigma_ut: f64,
    /// Use only Earth references ("first case", paper §6.1); false also uses the relative
    /// reference of a disturbed but quasi-static field. Default false.
    pub only_earth_reference: bool,
    /// Chi-square gate on the NIS (3 dof; e.g. 16.27 at 99.9 %, math §11 item 8). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R (math §8: inflate, the reference is only quasi-constant). Default 1.0, > 0.
    pub r_inflation: f64,
}

impl Default for QsfMagneticSpec {
    fn default() -> Self {
        Self { sigma_ut: 1.0, only_earth_reference: false, chi2_gate: None, r_inflation: 1.0 }
    }
}

impl QsfMagneticSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(
        &self,
        path: &KeyPath,
        layout: &StateLayout,
    ) -> Result<QsfMagnetic, SpecError> {
        positive(path, "sigma_ut", self.sigma_ut)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        let attitude = require_attitude(layout, path)?;
        Ok(QsfMagnetic {
            attitude,
            r_diag: self.sigma_ut * self.sigma_ut * self.r_inflation,
            only_earth_reference: self.only_earth_reference,
            chi2_gate: self.chi2_gate,
        })
    }
}

impl magyq_spec::Kind for QsfMagneticSpec {
    const KIND: &'static str = "qsf_magnetic";
}

magyq_spec::inventory::submit!(crate::measurement_part::<QsfMagneticSpec>(
    "quasi-static magnetic field update (Eqs 35, 37–38)"
));

#[typetag::serde(name = "qsf_magnetic")]
impl MeasurementModelSpec for QsfMagneticSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The magnetic QSF update built from a [`QsfMagneticSpec`].
#[derive(Debug, Clone)]
pub struct QsfMagnetic {
    attitude: AttitudeSlot,
    r_diag: f64,
    only_earth_reference: bool,
    chi2_gate: Option<f64>,
}

impl MeasurementModel<Epoch> for QsfMagnetic {
    fn name(&self) -> &str {
        "qsf_magnetic"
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
        let inputs = qsf_inputs(&ctx.mag, self.only_earth_reference, ctx.sample.mag_b_ut);
        let Some((m_ref, y_m)) = inputs else { return Ok(false) };
        let q = self.attitude.quat(x);
        y.copy_from_slice(qsf_residual(&q, &y_m, &m_ref).as_slice());
        self.attitude.write_jacobian(h, 0, x, &q, &y_m);
        // R = σ² I3 · r_inflation; R is zeroed by the engine, so only its diagonal is written
        r.set_diagonal_block(0, &[self.r_diag; 3]);
        Ok(true)
    }
}
