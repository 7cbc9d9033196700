//! Helpers shared by the measurement models: state block lookup at build time, reading blocks
//! from x, the attitude Jacobian for either attitude parameterization, and common spec checks.

use magyq_ekf::{Block, BlockKind, EkfError, MatWriter, StateLayout};
use magyq_geometry::{EulerZyx, Quat, h1, h2, h3, quat_from_euler_zyx, skew};
use magyq_sensors::{FieldState, SinceReading};
use magyq_spec::{KeyPath, SpecError, gate, positive};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};

/// The state block names (one module for every crate, `magyq_sensors::blocks`).
pub use magyq_sensors::blocks;

/// How the attitude block's error state is defined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttitudeParam {
    /// Additive quaternion error q = q̂ + δq (Eq 27), 4 error columns; H uses h1 (Eq 37).
    Quaternion,
    /// Multiplicative error q = q̂ ⊗ (1, δθ/2), 3 error columns; H uses −h2(q̂)\[x\]×.
    RotationError,
    /// ZYX Euler angles e = (φ, θ, ψ) with e = ê + δe (paper §2.1.1), 3 error columns;
    /// q = q(e) and H uses h1(q(ê), x)·∂q/∂e (chain rule).
    EulerZyx,
}

/// Where the attitude block sits and how its error is defined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AttitudeSlot {
    /// Offset of q̂ (4 components, scalar first) in x, or of (φ, θ, ψ) for `EulerZyx`.
    pub x_offset: usize,
    /// First error-state column.
    pub dx_offset: usize,
    /// Error parameterization.
    pub param: AttitudeParam,
}

impl AttitudeSlot {
    /// The attitude q̂ read from x (for `EulerZyx`: q(ê), unit).
    #[inline]
    pub fn quat(&self, x: &[f64]) -> Quat {
        match self.param {
            AttitudeParam::EulerZyx => quat_from_euler_zyx(&euler_at(x, self.x_offset)),
            AttitudeParam::Quaternion | AttitudeParam::RotationError => quat_at(x, self.x_offset),
        }
    }

    /// Writes ∂(h2(q) v)/∂(attitude error) into `h` at (row0, dx_offset): h1(q̂, v) (Eq 38)
    /// for the additive quaternion error, −h2(q̂)\[v\]× for the rotation error, and
    /// h1(q(ê), v)·∂q/∂e for Euler angles. `x` is the state `q` was read from.
    #[inline]
    pub fn write_jacobian(
        &self,
        h: &mut MatWriter<'_>,
        row0: usize,
        x: &[f64],
        q: &Quat,
        v: &Vector3<f64>,
    ) {
        match self.param {
            AttitudeParam::Quaternion => h.set_block(row0, self.dx_offset, &h1(q, v)),
            AttitudeParam::RotationError => {
                h.set_block(row0, self.dx_offset, &rotation_error_jacobian(q, v));
            }
            AttitudeParam::EulerZyx => {
                let e = euler_at(x, self.x_offset);
                h.set_block(row0, self.dx_offset, &euler_attitude_jacobian(&e, v));
            }
        }
    }
}

impl AttitudeSlot {
    /// Number of error-state columns of the attitude block (4 additive, 3 otherwise).
    #[inline]
    pub fn columns(&self) -> usize {
        match self.param {
            AttitudeParam::Quaternion => 4,
            AttitudeParam::RotationError | AttitudeParam::EulerZyx => 3,
        }
    }

    /// ∂(h2(q) v)/∂(attitude error) as a 3 × 4 matrix, the last column zero when the block
    /// has 3 error columns (the matrix [`Self::write_jacobian`] writes).
    #[inline]
    pub fn jacobian(&self, x: &[f64], q: &Quat, v: &Vector3<f64>) -> Matrix3x4<f64> {
        let mut j = Matrix3x4::zeros();
        match self.param {
            AttitudeParam::Quaternion => j = h1(q, v),
            AttitudeParam::RotationError => {
                j.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation_error_jacobian(q, v));
            }
            AttitudeParam::EulerZyx => {
                let e = euler_at(x, self.x_offset);
                j.fixed_view_mut::<3, 3>(0, 0).copy_from(&euler_attitude_jacobian(&e, v));
            }
        }
        j
    }

    /// The attitude error of a rotation of the estimate by a small angle about the navigation
    /// frame's vertical axis z (q = q_z(δψ) ⊗ q̂), per radian: the error-state direction that
    /// changes heading only (zero-padded to 4 for 3 error columns).
    ///
    /// Additive quaternion: ½ (0, e_z) ⊗ q̂; rotation error: q̂⁻¹ e_z q̂ (body-frame axis);
    /// ZYX Euler angles: (0, 0, 1).
    #[inline]
    pub fn yaw_direction(&self, q: &Quat) -> Vector4<f64> {
        match self.param {
            AttitudeParam::Quaternion => {
                magyq_geometry::quat_mul(&Quat::new(0.0, 0.0, 0.0, 0.5), q)
            }
            AttitudeParam::RotationError => {
                let u = h2(q).transpose() * Vector3::z();
                Vector4::new(u[0], u[1], u[2], 0.0)
            }
            AttitudeParam::EulerZyx => Vector4::new(0.0, 0.0, 1.0, 0.0),
        }
    }

    /// Writes a 1-row Jacobian (the first [`Self::columns`] entries of `row`) into `h` at
    /// (row0, dx_offset).
    #[inline]
    pub fn write_row(&self, h: &mut MatWriter<'_>, row0: usize, row: &Vector4<f64>) {
        match self.columns() {
            4 => h.set_block(row0, self.dx_offset, &row.transpose()),
            _ => h.set_block(row0, self.dx_offset, &row.fixed_rows::<3>(0).transpose()),
        }
    }
}

/// Which epoch a stateful model saw last: a model that keeps filters across epochs restarts
/// them when an epoch was skipped (the pipeline re-initialised, or did not call it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EpochSequence {
    last_index: Option<u64>,
}

impl EpochSequence {
    /// Records epoch `index`; true when it directly follows the previous one.
    #[inline]
    pub fn follows(&mut self, index: u64) -> bool {
        let consecutive = self.last_index.is_some_and(|i| i + 1 == index);
        self.last_index = Some(index);
        consecutive
    }
}

/// ZYX Euler angles (roll, pitch, yaw) at `offset` of x.
fn euler_at(x: &[f64], offset: usize) -> EulerZyx {
    EulerZyx { roll_rad: x[offset], pitch_rad: x[offset + 1], yaw_rad: x[offset + 2] }
}

/// ∂q/∂(φ, θ, ψ) (4 × 3) of q(e) = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ) (math §10.1), from the half-angle
/// products of `quat_from_euler_zyx`: each column differentiates one half angle (factor ½).
pub fn euler_zyx_quat_jacobian(e: &EulerZyx) -> Matrix4x3<f64> {
    let (sr, cr) = (0.5 * e.roll_rad).sin_cos();
    let (sp, cp) = (0.5 * e.pitch_rad).sin_cos();
    let (sy, cy) = (0.5 * e.yaw_rad).sin_cos();
    // q = (cr cp cy + sr sp sy, sr cp cy − cr sp sy, cr sp cy + sr cp sy, cr cp sy − sr sp cy)
    let d_roll = Vector4::new(
        -sr * cp * cy + cr * sp * sy,
        cr * cp * cy + sr * sp * sy,
        -sr * sp * cy + cr * cp * sy,
        -sr * cp * sy - cr * sp * cy,
    );
    let d_pitch = Vector4::new(
        -cr * sp * cy + sr * cp * sy,
        -sr * sp * cy - cr * cp * sy,
        cr * cp * cy - sr * sp * sy,
        -cr * sp * sy - sr * cp * cy,
    );
    let d_yaw = Vector4::new(
        -cr * cp * sy + sr * sp * cy,
        -sr * cp * sy - cr * sp * cy,
        -cr * sp * sy + sr * cp * cy,
        cr * cp * cy + sr * sp * sy,
    );
    Matrix4x3::from_columns(&[d_roll, d_pitch, d_yaw]) * 0.5
}

/// ∂(h2(q(e)) x)/∂e (3 × 3) = h1(q(e), x)·∂q/∂e: the QSF attitude Jacobian for ZYX Euler angles.
pub fn euler_attitude_jacobian(e: &EulerZyx, x: &Vector3<f64>) -> Matrix3<f64> {
    h1(&quat_from_euler_zyx(e), x) * euler_zyx_quat_jacobian(e)
}

/// ∂(h2(q̂ ⊗ (1, δθ/2)) x)/∂δθ at δθ = 0: −h2(q̂)\[x\]× (multiplicative attitude error).
pub fn rotation_error_jacobian(q: &Quat, x: &Vector3<f64>) -> Matrix3<f64> {
    -(h2(q) * skew(x))
}

/// Covariance of the gyro-quaternion noise term −h3(q̂_ω, x)·n_qω of the MARU/AGU innovations
/// (math §11 item 6): h3 Σ_qω h3ᵀ with Σ_qω = diag(0, N_i²·Ts/4) (Eq 24).
pub fn gyro_quat_noise_cov(
    q_w: &Quat,
    x: &Vector3<f64>,
    noise_rad_s_sqrt_hz: &[f64; 3],
    dt_s: f64,
) -> Matrix3<f64> {
    let n = noise_rad_s_sqrt_hz;
    let sigma = Vector4::new(
        0.0,
        n[0] * n[0] * dt_s / 4.0,
        n[1] * n[1] * dt_s / 4.0,
        n[2] * n[2] * dt_s / 4.0,
    );
    let j = h3(q_w, x);
    j * Matrix4::from_diagonal(&sigma) * j.transpose()
}

/// Quaternion (4 components) at `offset` of x.
pub(crate) fn quat_at(x: &[f64], offset: usize) -> Quat {
    Quat::from_column_slice(&x[offset..offset + 4])
}

/// 3-vector at `offset` of x.
pub(crate) fn vec3_at(x: &[f64], offset: usize) -> Vector3<f64> {
    Vector3::from_column_slice(&x[offset..offset + 3])
}

fn missing(path: &KeyPath, e: impl std::fmt::Display) -> SpecError {
    SpecError::new(path.clone(), e.to_string())
}

/// The `attitude` block, of kind `Quaternion`, `RotationError` or `Vector` of 3 (ZYX Euler
/// angles); a SpecError at `path` otherwise.
pub fn require_attitude(layout: &StateLayout, path: &KeyPath) -> Result<AttitudeSlot, SpecError> {
    let slot =
        |b: &Block, param| AttitudeSlot { x_offset: b.x_offset, dx_offset: b.dx_offset, param };
    match layout.block(blocks::ATTITUDE) {
        Some(b) if b.kind == BlockKind::Quaternion => Ok(slot(b, AttitudeParam::Quaternion)),
        Some(b) if b.kind == BlockKind::RotationError => Ok(slot(b, AttitudeParam::RotationError)),
        Some(b) if b.kind == BlockKind::Vector && b.x_len == 3 => {
            Ok(slot(b, AttitudeParam::EulerZyx))
        }
        _ => {
            let e = EkfError::MissingBlock {
                name: blocks::ATTITUDE.to_owned(),
                kind: BlockKind::Quaternion,
                available: layout.blocks().iter().map(|b| b.name.clone()).collect(),
            };
            Err(SpecError::new(
                path.clone(),
                format!(
                    "{e}; a RotationError block or a Vector block of 3 ZYX Euler angles is \
                     accepted too"
                ),
            ))
        }
    }
}

/// The `Vector` block `name` of nominal length `len` → (x_offset, dx_offset).
pub fn require_vector(
    layout: &StateLayout,
    path: &KeyPath,
    name: &str,
    len: usize,
) -> Result<(usize, usize), SpecError> {
    let b = layout.require(name, BlockKind::Vector).map_err(|e| missing(path, e))?;
    if b.x_len != len {
        return Err(SpecError::new(
            path.clone(),
            format!("state block `{name}` has {} components, this update needs {len}", b.x_len),
        ));
    }
    Ok((b.x_offset, b.dx_offset))
}

/// Like [`require_vector`], but `None` when the layout has no block `name` at all.
pub fn optional_vector(
    layout: &StateLayout,
    path: &KeyPath,
    name: &str,
    len: usize,
) -> Result<Option<(usize, usize)>, SpecError> {
    if layout.block(name).is_none() {
        return Ok(None);
    }
    require_vector(layout, path, name, len).map(Some)
}

/// Checks `consider_gain` (β of a partial update, `MeasurementModel::consider_gain`): within
/// [0, 1], a SpecError at `path.consider_gain` otherwise.
pub fn check_consider_gain(path: &KeyPath, gain: f64) -> Result<(), SpecError> {
    if (0.0..=1.0).contains(&gain) {
        Ok(())
    } else {
        Err(SpecError::new(path.key("consider_gain"), format!("must be within [0, 1], got {gain}")))
    }
}

/// The name of the heading direction of the attitude error in `consider` lists: a consider
/// direction, not a block (see `MeasurementModel::consider_direction`).
pub const CONSIDER_HEADING: &str = "heading";

/// The consider-state mask of an update (`consider = ["gyro_bias", …]`): every error-state
/// component of the named blocks (see `MeasurementModel::consider_mask`). A SpecError at
/// `path.consider` for an unknown block, the attitude block, `heading` (only tilt updates take
/// it: [`consider_mask_and_heading`]), or a layout beyond 64 components.
pub fn consider_mask(
    layout: &StateLayout,
    path: &KeyPath,
    names: &[String],
) -> Result<u64, SpecError> {
    if names.iter().any(|n| n == CONSIDER_HEADING) {
        return Err(SpecError::new(
            path.key("consider"),
            "`heading` is a consider direction of tilt updates (inertial_gravity); this update \
             takes state blocks only",
        ));
    }
    consider_mask_and_heading(layout, path, names).map(|(mask, _)| mask)
}

/// [`consider_mask`] for a tilt update, which may also name `heading`: the mask, and whether
/// the heading direction of the attitude error is a consider direction (the update then never
/// changes the heading, only the tilt, as VQF's inclination correction).
pub fn consider_mask_and_heading(
    layout: &StateLayout,
    path: &KeyPath,
    names: &[String],
) -> Result<(u64, bool), SpecError> {
    let key = path.key("consider");
    let mut mask = 0u64;
    let mut heading = false;
    for name in names {
        if name == CONSIDER_HEADING {
            heading = true;
            continue;
        }
        let Some(b) = layout.block(name) else {
            let have: Vec<&str> = layout.blocks().iter().map(|b| b.name.as_str()).collect();
            return Err(SpecError::new(
                key,
                format!("no state block `{name}` (blocks: [{}])", have.join(", ")),
            ));
        };
        if name == blocks::ATTITUDE {
            return Err(SpecError::new(key, "the attitude block cannot be a consider state"));
        }
        if b.dx_offset + b.dx_len > 64 {
            return Err(SpecError::new(key, "consider states need an error state of ≤ 64"));
        }
        for j in b.dx_offset..b.dx_offset + b.dx_len {
            mask |= 1 << j;
        }
    }
    Ok((mask, heading))
}

/// Checks the fields every update has: `chi2_gate` (None or > 0) and `r_inflation` (> 0).
pub(crate) fn check_common(
    path: &KeyPath,
    chi2_gate: Option<f64>,
    r_inflation: f64,
) -> Result<(), SpecError> {
    gate(path, "chi2_gate", chi2_gate)?;
    positive(path, "r_inflation", r_inflation)?;
    Ok(())
}

/// Gyro white-noise density N per axis, rad/s/√Hz: paper Table 2 ARW read as °/s/√Hz (math §4),
/// the same default as the `gyro_quaternion` process model.
pub(crate) fn default_gyro_noise() -> [f64; 3] {
    const DEG: f64 = std::f64::consts::PI / 180.0;
    [0.00413 * DEG, 0.00445 * DEG, 0.00442 * DEG]
}

/// R of MARU/AGU: (2σ² I3 + [h3 Σ_qω h3ᵀ if enabled]) · r_inflation (Eqs 42, 46; math §11 item 6).
pub(crate) fn write_two_epoch_r(
    r: &mut MatWriter<'_>,
    two_sigma_sq: f64,
    gyro_noise: Option<(&Quat, &Vector3<f64>, &[f64; 3], f64)>,
    r_inflation: f64,
) -> Result<(), magyq_ekf::ModelError> {
    let Some((q_w, x, n, dt_s)) = gyro_noise else {
        // R is zeroed by the engine: 2σ² I3 · r_inflation is its diagonal alone
        r.set_diagonal_block(0, &[two_sigma_sq * r_inflation; 3]);
        return Ok(());
    };
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(magyq_ekf::ModelError::new(format!(
            "time step {dt_s} s is not > 0 (gyro noise term of R)"
        )));
    }
    let rm = Matrix3::identity() * two_sigma_sq + gyro_quat_noise_cov(q_w, x, n, dt_s);
    r.set_block(0, 0, &(rm * r_inflation));
    Ok(())
}

/// The inputs of a two-epoch update (MARU, Eqs 40–42; AGU, Eqs 44–46).
pub(crate) struct TwoEpochInputs<'a> {
    /// The reading now, body frame.
    pub y_now: Vector3<f64>,
    /// The previous reading and the propagation since.
    pub since: &'a SinceReading,
    /// The rotation between them, re-linearised at the current b̂_qω.
    pub q_w: Quat,
}

/// [`TwoEpochInputs`] of this epoch, b̂_qω read at `gyro_quat_bias_x` of x; None when the update
/// does not apply:
/// no reading now, no previous one passed, or not one quasi-static period of `state` at both.
///
/// # Errors
/// The re-linearised rotation is zero or not finite (`index` names the sample).
pub(crate) fn two_epoch_inputs<'a>(
    reading: Option<Vector3<f64>>,
    since: Option<&'a SinceReading>,
    state: &FieldState,
    x: &[f64],
    gyro_quat_bias_x: usize,
    index: u64,
) -> Result<Option<TwoEpochInputs<'a>>, magyq_ekf::ModelError> {
    let (Some(y_now), Some(since)) = (reading, since) else { return Ok(None) };
    if !since.same_period(state) || since.rotation.steps() == 0 {
        return Ok(None);
    }
    let q_w = since.rotation.at_bias(&quat_at(x, gyro_quat_bias_x)).map_err(|e| {
        magyq_ekf::ModelError::new(format!("sample {index}: rotation since the last reading: {e}"))
    })?;
    Ok(Some(TwoEpochInputs { y_now, since, q_w }))
}

/// The reference of a quasi-static field update (Eqs 35–36) and the reading now: None when
/// the detector is not in a period, the period's reference is not the Earth's and
/// `only_earth_reference` asks for it, or either is missing.
#[inline]
pub(crate) fn qsf_inputs(
    state: &FieldState,
    only_earth_reference: bool,
    reading: Option<Vector3<f64>>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if !state.in_period || (only_earth_reference && !state.earth_reference) {
        return None;
    }
    Some((state.reference_nav?, reading?))
}
