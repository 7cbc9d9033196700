//! What the Madgwick and Mahony filters share: their earth frame, their start, their input policy,
//! and the shell that runs them ([`Complementary`]) around their correction.
//!
//! Both filters are written, as in their papers and reference implementations, in an earth frame
//! **E = north-west-up** (x toward magnetic north, z up; the accelerometer at rest reads +g·z).
//! The state is q_e_from_body; every estimate is re-expressed in the config's frame by a constant
//! left multiplication (`q_nav_from_body = q_nav_from_e ⊗ q_e_from_body`), which leaves both
//! algorithms unchanged (their updates commute with a constant rotation of the earth frame).

use magyq_geometry::{
    Frame, GeometryError, Quat, conj, quat, quat_from_dcm, quat_mul, rotate, triad_ned,
};
use magyq_sensors::{ImuSample, InitSpec, Sensor, SensorNeed, StaticInitializer};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::FilterError;
use crate::state::{FilterState, PartsReader};
use magyq_state::{PartState, StateError};

mod shell;

pub(crate) use shell::ShellSpec;
pub use shell::{Complementary, Correction, NoMemory};

/// How the filter obtains its first attitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitMode {
    /// TRIAD from the first sample with a usable accelerometer (and magnetometer, when it has
    /// one): no wait, as in the BROAD case study, whose filters start at sample 0. Default.
    #[default]
    FirstSample,
    /// The construction of the BROAD example code (`quatFromAccMag`) from the first sample:
    /// columns x = (z × −m) × z, y = z × x, z = a of a matrix R, and the quaternion of R taken
    /// as the state. R holds the axes of a south-east-up frame in body coordinates, so the state
    /// is q_body_from_seu = conj(q_nwu_from_body) ⊗ q_z(180°) — the inverse rotation, not q_e.
    /// The two agree only for a level body with its x axis east or west (q_e² = q_z(180°)); the
    /// BROAD trials start near the ENU-aligned pose, and the start is off by about twice the
    /// body's deviation from it (1–18° on the 20 developer trials), to be converged from. Kept to reproduce the published runs
    /// (it matters for Mahony, whose heading converges slowly); prefer `first_sample`.
    FirstSampleReferenceCode,
    /// TRIAD from the mean readings of the first static period found by the rest detector in
    /// `static_window` (paper §4.2 of MAGYQ): estimates are `None` until then.
    StaticWindow,
}

/// q_nav_from_e: NED = π about north, ENU = +90° about up (BROAD's conversion, README).
pub(crate) fn q_nav_from_e(frame: Frame) -> Quat {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    match frame {
        Frame::Ned => quat(0.0, 1.0, 0.0, 0.0),
        Frame::Enu => quat(s, 0.0, 0.0, s),
    }
}

/// q_e_from_ned: re-expresses TRIAD's NED attitude in E.
fn q_e_from_ned() -> Quat {
    conj(&q_nav_from_e(Frame::Ned))
}

/// Unit vector of `v` when finite and not (numerically) zero.
pub(crate) fn unit(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n.is_finite() && n > 1e-12).then(|| v / n)
}

/// Attitude q_e_from_body with the given body-frame specific force and no heading information:
/// the smallest rotation taking the measured "up" to E's z (yaw left at that of the rotation).
pub(crate) fn tilt_only(acc_b: &Vector3<f64>) -> Option<Quat> {
    let up_b = unit(acc_b)?;
    // rotation taking up_b (body) onto z (earth): axis up_b × z, angle acos(up_b·z)
    let z = Vector3::z();
    let c = up_b.dot(&z);
    let axis = up_b.cross(&z);
    let q = if c < -1.0 + 1e-12 {
        quat(0.0, 1.0, 0.0, 0.0)
    } else {
        // half-angle form: q = (1 + c, axis) / ‖·‖, exact for every angle < π
        quat(1.0 + c, axis[0], axis[1], axis[2])
    };
    magyq_geometry::normalize(&q).ok()
}

/// TRIAD attitude q_e_from_body from one accelerometer and magnetometer reading.
pub(crate) fn triad_e(acc_b: &Vector3<f64>, mag_b: &Vector3<f64>) -> Result<Quat, GeometryError> {
    Ok(quat_mul(&q_e_from_ned(), &triad_ned(acc_b, mag_b)?))
}

/// The BROAD example code's `quatFromAccMag` (see [`InitMode::FirstSampleReferenceCode`]).
pub(crate) fn reference_code_start(
    acc_b: &Vector3<f64>,
    mag_b: &Vector3<f64>,
) -> Result<Quat, GeometryError> {
    let z = acc_b;
    let x = z.cross(&(-mag_b)).cross(z);
    let y = z.cross(&x);
    let parallel = GeometryError::ParallelVectors { sin_angle: 0.0, min: 1e-12 };
    match [x, y, *z].map(|v| unit(&v)) {
        [Some(x), Some(y), Some(z)] => quat_from_dcm(&Matrix3::from_columns(&[x, y, z])),
        _ => Err(parallel),
    }
}

/// Earth-field reference of the magnetic distortion compensation (Madgwick 2010 report §3.4):
/// h = q ⊗ m ⊗ q* (the measured direction in E), b = (√(h_x² + h_y²), 0, h_z) — the field
/// the estimate implies, with its horizontal part turned onto north. Returns (b_x, b_z).
pub(crate) fn earth_field_reference(q_e: &Quat, mag_unit_b: &Vector3<f64>) -> (f64, f64) {
    let h = rotate(q_e, mag_unit_b);
    ((h[0] * h[0] + h[1] * h[1]).sqrt(), h[2])
}

/// Start of a complementary filter: immediate (first sample) or after a static period.
#[derive(Debug, Clone)]
pub(crate) struct Starter {
    mode: InitMode,
    window: Option<StaticInitializer>,
    use_magnetometer: bool,
    /// Starts whose heading came from no magnetometer (tilt only, yaw arbitrary).
    pub without_magnetometer: u64,
}

impl Starter {
    /// Saves the start's memory: its static window (`init`) and counter (`starter`).
    pub(crate) fn save_into(&self, s: &mut FilterState) -> Result<(), StateError> {
        if let Some(w) = &self.window {
            s.put("init", Some(w.part_state()?));
        }
        s.put("starter", Some(PartState::new("starter", 1, &self.without_magnetometer)?));
        Ok(())
    }

    /// Restores what [`Self::save_into`] saved.
    pub(crate) fn restore_from(&mut self, parts: &mut PartsReader<'_>) -> Result<(), StateError> {
        if let Some(w) = &mut self.window {
            w.restore_part_state("init", parts.take("init"))?;
        }
        self.without_magnetometer =
            magyq_state::load("starter", parts.take("starter"), "starter", 1)?;
        Ok(())
    }

    /// Validates `static_window` (always, so a bad table fails even when unused).
    pub(crate) fn build(
        mode: InitMode,
        static_window: &InitSpec,
        use_magnetometer: bool,
        path: &KeyPath,
    ) -> Result<Self, SpecError> {
        let window = static_window.build(&path.key("static_window"))?;
        Ok(Self {
            mode,
            window: (mode == InitMode::StaticWindow).then_some(window),
            use_magnetometer,
            without_magnetometer: 0,
        })
    }

    /// What the filter needs: gyroscope and accelerometer always, the magnetometer with
    /// `use_magnetometer` (the MARG form; without it the heading is never corrected).
    pub(crate) fn needs(&self) -> Vec<SensorNeed> {
        let mut v = vec![
            SensorNeed { sensor: Sensor::Gyroscope, reason: "to integrate the attitude rate" },
            SensorNeed {
                sensor: Sensor::Accelerometer,
                reason: "for the initial attitude and the gravity correction",
            },
        ];
        if self.use_magnetometer {
            v.push(SensorNeed {
                sensor: Sensor::Magnetometer,
                reason: "for the heading (use_magnetometer = true; set it to false for an \
                         IMU-only run with a free heading)",
            });
        }
        v
    }

    /// `policy` followed by the static window's counters (readings it left out), if any.
    pub(crate) fn counters(&self, mut policy: Vec<(String, u64)>) -> Vec<(String, u64)> {
        if let Some(init) = &self.window {
            policy.extend(init.counters());
        }
        policy
    }

    /// Why the filter has not started yet.
    pub(crate) fn not_started_reason(&self) -> String {
        match &self.window {
            Some(init) => init.not_found_reason(),
            None => "no sample had a usable (finite, non-zero) accelerometer reading for the \
                     initial attitude"
                .to_owned(),
        }
    }

    /// Feeds a sanitised sample; returns q_e_from_body once the filter can start.
    pub(crate) fn push(&mut self, index: u64, s: &ImuSample) -> Result<Option<Quat>, FilterError> {
        let (acc, mag) = match (self.mode, &mut self.window) {
            (InitMode::StaticWindow, Some(init)) => {
                match init.push(index, s).map_err(|e| FilterError::Init(e.to_string()))? {
                    Some(w) => (w.acc_mean_b, w.mag_mean_b_ut),
                    None => return Ok(None),
                }
            }
            _ => match s.acc_b {
                Some(a) if unit(&a).is_some() => (a, s.mag_b_ut),
                _ => return Ok(None),
            },
        };
        let mag = mag.filter(|m| unit(m).is_some());
        let geometry = |e: GeometryError| FilterError::Init(format!("sample {index}: {e}"));
        let q = match mag {
            Some(m) if self.mode == InitMode::FirstSampleReferenceCode => {
                reference_code_start(&acc, &m).map_err(geometry)?
            }
            Some(m) => triad_e(&acc, &m).map_err(geometry)?,
            None if !self.use_magnetometer || self.mode != InitMode::StaticWindow => {
                self.without_magnetometer += 1;
                tilt_only(&acc).ok_or_else(|| {
                    FilterError::Init(format!("sample {index}: accelerometer has no direction"))
                })?
            }
            None => {
                return Err(FilterError::MissingSensor {
                    index,
                    reason: "the static window has no magnetometer reading for the heading"
                        .to_owned(),
                });
            }
        };
        Ok(Some(q))
    }
}

/// The readings one update uses, after the input policy.
#[derive(Debug, Clone, Copy)]
pub struct UpdateInputs {
    /// Angular rate, rad/s (held from the last sample when missing).
    pub gyro_b: Vector3<f64>,
    /// Unit specific force, when usable.
    pub acc_unit_b: Option<Vector3<f64>>,
    /// Unit magnetic field, when usable and the magnetometer is enabled.
    pub mag_unit_b: Option<Vector3<f64>>,
}

/// Input policy and its counters: non-finite readings are dropped, a missing rate is held, a
/// missing accelerometer means a gyro-only step, a missing magnetometer an IMU-only step.
///
/// Unlike the EKF pipeline, a magnetometer triad repeated from the previous sample is used as is:
/// the complementary filters hold no per-sample magnetic state and the reference implementations
/// use every sample's (possibly held) field.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InputPolicy {
    use_magnetometer: bool,
    last_gyro_b: Option<Vector3<f64>>,
    non_finite: [u64; 3],
    gyro_held: u64,
    no_correction: u64,
    imu_update: u64,
}

impl InputPolicy {
    pub(crate) fn new(use_magnetometer: bool) -> Self {
        Self { use_magnetometer, ..Self::default() }
    }

    /// Saves the policy's memory (held rate, counters) as `input_policy`.
    pub(crate) fn save_into(&self, s: &mut FilterState) -> Result<(), StateError> {
        s.put("input_policy", Some(PartState::new("input_policy", 1, self)?));
        Ok(())
    }

    /// Restores what [`Self::save_into`] saved.
    pub(crate) fn restore_from(&mut self, parts: &mut PartsReader<'_>) -> Result<(), StateError> {
        let slot = "input_policy";
        let saved: Self = magyq_state::load(slot, parts.take(slot), slot, 1)?;
        if saved.use_magnetometer != self.use_magnetometer {
            return Err(StateError::invalid(slot, "use_magnetometer differs from the filter's"));
        }
        *self = saved;
        Ok(())
    }

    /// The sample with non-finite triads replaced by `None` (counted).
    pub(crate) fn sanitize(&mut self, raw: &ImuSample) -> ImuSample {
        let mut s = *raw;
        for (i, v) in [&mut s.gyro_b, &mut s.acc_b, &mut s.mag_b_ut].into_iter().enumerate() {
            if v.is_some_and(|v| !v.iter().all(|c| c.is_finite())) {
                *v = None;
                self.non_finite[i] += 1;
            }
        }
        s
    }

    /// What the update of this (sanitised) sample uses.
    pub(crate) fn inputs(&mut self, s: &ImuSample) -> UpdateInputs {
        let gyro_b = match s.gyro_b {
            Some(g) => {
                self.last_gyro_b = Some(g);
                g
            }
            None => {
                self.gyro_held += 1;
                self.last_gyro_b.unwrap_or_else(Vector3::zeros)
            }
        };
        let acc_unit_b = s.acc_b.as_ref().and_then(unit);
        let mut mag_unit_b = None;
        if acc_unit_b.is_none() {
            self.no_correction += 1;
        } else if self.use_magnetometer {
            mag_unit_b = s.mag_b_ut.as_ref().and_then(unit);
            if mag_unit_b.is_none() {
                self.imu_update += 1;
            }
        }
        UpdateInputs { gyro_b, acc_unit_b, mag_unit_b }
    }

    /// Only records the rate (for holding) while the filter has not started.
    pub(crate) fn remember_gyro(&mut self, s: &ImuSample) {
        if let Some(g) = s.gyro_b {
            self.last_gyro_b = Some(g);
        }
    }

    /// Counters in summary form.
    pub(crate) fn counters(&self, starts_without_mag: u64) -> Vec<(String, u64)> {
        vec![
            ("non_finite_gyro".to_owned(), self.non_finite[0]),
            ("non_finite_acc".to_owned(), self.non_finite[1]),
            ("non_finite_mag".to_owned(), self.non_finite[2]),
            ("gyro_held".to_owned(), self.gyro_held),
            ("no_correction_without_acc".to_owned(), self.no_correction),
            ("imu_update_without_mag".to_owned(), self.imu_update),
            ("init_without_mag".to_owned(), starts_without_mag),
        ]
    }
}

/// q ⊗ (0, ω) / 2: the quaternion rate of a body rate ω (Madgwick report §3.1; Mahony Eq. of q̇).
pub(crate) fn rate_of(q: &Quat, omega_b: &Vector3<f64>) -> Quat {
    quat_mul(q, &quat(0.0, omega_b[0], omega_b[1], omega_b[2])) * 0.5
}

/// Checks a gain: finite and ≥ 0, with the key path.
pub(crate) fn gain(path: &KeyPath, key: &str, v: f64) -> Result<f64, SpecError> {
    magyq_spec::non_negative(path, key, v)
}

/// Synthetic inputs shared by the unit tests of both filters.
#[cfg(test)]
pub(crate) mod testing {
    use magyq_geometry::{
        Frame, Quat, angle_between, conj, quat_from_axis_angle, quat_mul, rotate_inv,
    };
    use magyq_sensors::ImuSample;
    use magyq_spec::KeyPath;
    use nalgebra::Vector3;

    use super::q_nav_from_e;
    use crate::BuildContext;

    /// Sample period of the synthetic runs, ns (100 Hz).
    pub const DT_NS: i64 = 10_000_000;

    /// Earth field in E (north-west-up), µT: 18 north, 45 down.
    pub fn field_e() -> Vector3<f64> {
        Vector3::new(18.0, 0.0, -45.0)
    }

    pub fn ctx(frame: Frame) -> BuildContext {
        BuildContext { name: "test".to_owned(), frame }
    }

    pub fn path() -> KeyPath {
        KeyPath::new("filter")
    }

    /// An arbitrary attitude q_e_from_body.
    pub fn attitude() -> Quat {
        quat_from_axis_angle(&Vector3::new(0.3, -0.5, 0.8), 2.1).unwrap()
    }

    /// `q ⊗ rotation(axis, angle)`: `q` perturbed about a body axis.
    pub fn perturbed(q: &Quat, axis: Vector3<f64>, angle: f64) -> Quat {
        quat_mul(q, &quat_from_axis_angle(&axis, angle).unwrap())
    }

    /// Error-free readings of a body at rest with attitude `q_e` plus the given rate.
    pub fn sample(i: i64, q_e: &Quat, gyro_b: Vector3<f64>) -> ImuSample {
        ImuSample {
            t_ns: i * DT_NS,
            gyro_b: Some(gyro_b),
            acc_b: Some(rotate_inv(q_e, &Vector3::new(0.0, 0.0, 9.81))),
            mag_b_ut: Some(rotate_inv(q_e, &field_e())),
        }
    }

    /// Estimate in `frame` back in E.
    pub fn to_e(q_nav: &Quat, frame: Frame) -> Quat {
        quat_mul(&conj(&q_nav_from_e(frame)), q_nav)
    }

    /// Angle between an estimate in `frame` and a true q_e, rad.
    pub fn error(q_nav: &Quat, frame: Frame, q_e_true: &Quat) -> f64 {
        angle_between(&to_e(q_nav, frame), q_e_true)
    }

    /// Tilt (inclination) part of the error between two q_e, rad.
    pub fn tilt_error(q_e: &Quat, q_e_true: &Quat) -> f64 {
        let z = Vector3::z();
        let a = rotate_inv(q_e, &z);
        let b = rotate_inv(q_e_true, &z);
        a.cross(&b).norm().atan2(a.dot(&b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_geometry::{angle_between, convert_q_nav_from_body, rotate_inv, triad};

    #[test]
    fn earth_frame_conversions_match_triad() {
        let acc = Vector3::new(0.3, -0.5, 9.7);
        let mag = Vector3::new(12.0, 18.0, -38.0);
        let q_e = triad_e(&acc, &mag).unwrap();
        // gravity along E's z, field in the x–z plane with north positive
        let up = rotate(&q_e, &acc.normalize());
        assert!((up - Vector3::z()).norm() < 1e-12);
        let h = rotate(&q_e, &mag);
        assert!(h[1].abs() < 1e-9 && h[0] > 0.0);
        for frame in [Frame::Ned, Frame::Enu] {
            let q_nav = quat_mul(&q_nav_from_e(frame), &q_e);
            assert!(angle_between(&q_nav, &triad(&acc, &mag, frame).unwrap()) < 1e-12);
        }
        let enu = convert_q_nav_from_body(
            &quat_mul(&q_nav_from_e(Frame::Ned), &q_e),
            Frame::Ned,
            Frame::Enu,
        );
        assert!(angle_between(&enu, &quat_mul(&q_nav_from_e(Frame::Enu), &q_e)) < 1e-12);
    }

    #[test]
    fn reference_code_start_is_the_inverse_rotation_of_a_seu_frame() {
        let acc = Vector3::new(0.3, -0.5, 9.7);
        let mag = Vector3::new(12.0, 18.0, -38.0);
        let q_e = triad_e(&acc, &mag).unwrap();
        let q_z180 = quat(0.0, 0.0, 0.0, 1.0);
        let expected = quat_mul(&conj(&q_e), &q_z180);
        let got = reference_code_start(&acc, &mag).unwrap();
        assert!(angle_between(&got, &expected) < 1e-9);
        // and it is not the TRIAD attitude
        assert!(angle_between(&got, &q_e) > 1e-3);
    }

    #[test]
    fn tilt_only_levels_the_accelerometer() {
        for acc in [Vector3::new(1.0, -2.0, 9.0), Vector3::new(0.0, 0.0, -9.8), Vector3::z()] {
            let q = tilt_only(&acc).unwrap();
            assert!((rotate_inv(&q, &Vector3::z()) - acc.normalize()).norm() < 1e-12);
        }
        assert!(tilt_only(&Vector3::zeros()).is_none());
    }
}
