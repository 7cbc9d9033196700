//! "The field is the Earth's" detectors (`kind = "earth_magnetic"`, `kind = "earth_gravity"`).
//!
//! They turn the quasi-static field updates of paper §6.1 (Eqs 35–37) into the classic vector
//! updates of a MARG EKF: every epoch is "in period" with the Earth vector as reference
//! (`earth_reference = true`), so the QSF-acceleration update is the gravity vector update and
//! the QSF-magnetic update the geomagnetic vector update. The only rejection is an optional
//! norm test, |‖y‖ − ‖Earth vector‖| ≤ `max_norm_deviation` (the norm is rotation invariant,
//! paper §5); the χ² gate of the update does the rest.

use magyq_geometry::{Frame, Quat};
use magyq_spec::{KeyPath, SpecError, non_negative};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::detector::{Detector, DetectorInput, DetectorSpec};
use crate::field_detector::{EarthReference, FieldKind};
use crate::{FieldState, StaticWindow};

macro_rules! earth_spec {
    ($(#[$doc:meta])* $name:ident, $kind:literal, $field:expr, $unit:literal, tol = $tol:expr,
     tol_doc = $tol_doc:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            /// Source of the Earth vector: `"learned"` (default: at initialisation, from the
            /// static window and the TRIAD attitude) or `{ fixed = [x, y, z] }` (nav frame).
            /// `"none"` is rejected: this detector has no other reference.
            pub earth_reference: EarthReference,
            #[doc = concat!("Largest accepted |‖y‖ − ‖Earth vector‖|, ", $unit,
                "; a larger deviation puts the epoch outside (no update). 0 disables the test. ",
                "Default ", $tol_doc, ".")]
            pub max_norm_deviation: f64,
        }

        impl Default for $name {
            fn default() -> Self {
                Self { earth_reference: EarthReference::Learned, max_norm_deviation: $tol }
            }
        }

        impl $name {
            /// Validates the spec and builds the concrete detector.
            pub fn build_detector(&self, path: &KeyPath) -> Result<EarthDetector, SpecError> {
                EarthDetector::new($field, self.earth_reference, self.max_norm_deviation, path)
            }
        }

        impl magyq_spec::Kind for $name {
            const KIND: &'static str = $kind;
        }

        #[typetag::serde(name = $kind)]
        impl DetectorSpec for $name {
            fn build(&self, path: &KeyPath) -> Result<Box<dyn Detector>, SpecError> {
                Ok(Box::new(self.build_detector(path)?))
            }
        }
    };
}

earth_spec!(
    /// Spec of `kind = "earth_magnetic"`: every magnetometer reading is the geomagnetic field
    /// m^n (reference of Eq 35), unless its norm is off by more than `max_norm_deviation`.
    EarthMagneticSpec, "earth_magnetic", FieldKind::Magnetic, "µT", tol = 0.0,
    tol_doc = "0 (no test)"
);

magyq_spec::inventory::submit!(crate::detector_part::<EarthMagneticSpec>(
    crate::DetectorSlot::Mag,
    "every reading is the geomagnetic field unless its norm is off"
));

earth_spec!(
    /// Spec of `kind = "earth_gravity"`: every specific force y_a − b̂_a is gravity f^n
    /// (reference of Eq 36), unless its norm is off by more than `max_norm_deviation`.
    EarthGravitySpec, "earth_gravity", FieldKind::Acceleration, "m/s²", tol = 0.5,
    tol_doc = "0.5 m/s² (≈ 5 σ of a MEMS accelerometer norm at rest, math §7)"
);

magyq_spec::inventory::submit!(crate::detector_part::<EarthGravitySpec>(
    crate::DetectorSlot::Acc,
    "every specific force is gravity unless its norm is off"
));

/// Detector built from an [`EarthMagneticSpec`] or [`EarthGravitySpec`].
///
/// In period at every epoch whose reading passes the norm test, with the Earth vector as the
/// reference; outside while the Earth vector is unknown (learned ones: until initialisation).
/// A sample without the sensor's reading is no evidence: the previous decision is repeated,
/// with `in_period_prev = false`. No allocation after construction.
#[derive(Debug, Clone)]
pub struct EarthDetector {
    field: FieldKind,
    source: EarthReference,
    max_norm_deviation: f64,
    earth: Option<Vector3<f64>>,
    last_in: bool,
    period_id: u64,
}

impl EarthDetector {
    fn new(
        field: FieldKind,
        source: EarthReference,
        max_norm_deviation: f64,
        path: &KeyPath,
    ) -> Result<Self, SpecError> {
        non_negative(path, "max_norm_deviation", max_norm_deviation)?;
        let earth = match source {
            EarthReference::Fixed(v) => {
                let v = Vector3::from(v);
                if !v.iter().all(|c| c.is_finite()) || v.norm() == 0.0 {
                    return Err(SpecError::new(
                        path.key("earth_reference").key("fixed"),
                        "must be a finite, non-zero vector",
                    ));
                }
                Some(v)
            }
            EarthReference::Learned => None,
            EarthReference::None => {
                return Err(SpecError::new(
                    path.key("earth_reference"),
                    "must be \"learned\" or { fixed = [x, y, z] }: this detector always \
                     references the Earth's field",
                ));
            }
        };
        Ok(Self { field, source, max_norm_deviation, earth, last_in: false, period_id: 0 })
    }

    /// The Earth field vector in the nav frame, once known (configured or learned).
    pub fn earth_vector(&self) -> Option<Vector3<f64>> {
        self.earth
    }

    /// Body-frame field vector of this sample (y_m, or y_a − b̂_a), if the sensor delivered.
    fn body_vector(&self, input: &DetectorInput<'_>) -> Option<Vector3<f64>> {
        match self.field {
            FieldKind::Magnetic => input.sample.mag_b_ut,
            FieldKind::Acceleration => input.sample.acc_b.map(|a| a - input.acc_bias_b),
        }
    }

    fn state(&self, in_period: bool, in_period_prev: bool) -> FieldState {
        FieldState {
            in_period,
            in_period_prev,
            reference_nav: if in_period { self.earth } else { None },
            earth_reference: in_period,
            period_id: self.period_id,
        }
    }
}

/// The memory of an [`EarthDetector`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EarthMemory {
    earth: Option<Vector3<f64>>,
    last_in: bool,
    period_id: u64,
}

impl Detector for EarthDetector {
    fn name(&self) -> &str {
        match self.field {
            FieldKind::Magnetic => "earth_magnetic",
            FieldKind::Acceleration => "earth_gravity",
        }
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = EarthMemory { earth: self.earth, last_in: self.last_in, period_id: self.period_id };
        PartState::new(self.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: EarthMemory = magyq_state::load(slot, state, self.name(), 1)?;
        (self.earth, self.last_in, self.period_id) = (m.earth, m.last_in, m.period_id);
        Ok(())
    }

    fn push(&mut self, input: &DetectorInput<'_>) -> FieldState {
        let Some(earth) = self.earth else {
            self.last_in = false;
            return self.state(false, false);
        };
        let Some(v) = self.body_vector(input) else {
            return self.state(self.last_in, false);
        };
        let norm = v.norm();
        let inside = norm.is_finite()
            && (self.max_norm_deviation == 0.0
                || (norm - earth.norm()).abs() <= self.max_norm_deviation);
        let prev = self.last_in;
        if inside && !prev {
            self.period_id += 1;
        }
        self.last_in = inside;
        self.state(inside, inside && prev)
    }

    fn reset(&mut self) {
        self.last_in = false;
    }

    fn on_initialised(&mut self, q_nav_from_body: &Quat, window: &StaticWindow, frame: Frame) {
        if self.source != EarthReference::Learned {
            return;
        }
        self.earth = self.field.learned_earth_vector(q_nav_from_body, window, frame);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ImuSample;
    use magyq_geometry::{quat_from_rotation_vector, rotate_inv};

    fn q0() -> Quat {
        quat_from_rotation_vector(&Vector3::new(0.2, -0.3, 0.9))
    }

    fn window(acc: Vector3<f64>, mag: Vector3<f64>) -> StaticWindow {
        StaticWindow {
            acc_mean_b: acc,
            mag_mean_b_ut: Some(mag),
            gyro_mean_b: Vector3::zeros(),
            n_samples: 50,
            duration_s: 0.5,
            from_rest: true,
        }
    }

    fn push(
        d: &mut EarthDetector,
        mag: Option<Vector3<f64>>,
        acc: Option<Vector3<f64>>,
    ) -> FieldState {
        let s = ImuSample { t_ns: 0, gyro_b: None, acc_b: acc, mag_b_ut: mag };
        let zero = Vector3::zeros();
        d.push(&DetectorInput { sample: &s, q_nav_from_body: None, acc_bias_b: &zero })
    }

    #[test]
    fn magnetic_learns_the_earth_vector_and_is_always_in_period() {
        let mut d = EarthMagneticSpec::default().build_detector(&KeyPath::root()).unwrap();
        let earth_n = Vector3::new(18.0, 0.5, 42.0);
        let q = q0();
        assert!(!push(&mut d, Some(Vector3::x()), None).in_period, "unknown before init");
        d.on_initialised(&q, &window(Vector3::zeros(), rotate_inv(&q, &earth_n)), Frame::Ned);
        assert!((d.earth_vector().unwrap() - earth_n).norm() < 1e-9);
        // any field, even a strongly disturbed one: no norm test by default
        let s1 = push(&mut d, Some(Vector3::new(100.0, 0.0, 0.0)), None);
        assert!(s1.in_period && !s1.in_period_prev && s1.earth_reference);
        assert!((s1.reference_nav.unwrap() - earth_n).norm() < 1e-9);
        assert_eq!(s1.period_id, 1);
        let s2 = push(&mut d, Some(Vector3::new(1.0, 2.0, 3.0)), None);
        assert!(s2.in_period && s2.in_period_prev);
        assert_eq!(s2.period_id, 1);
        // a missing reading repeats the decision, without a previous reading
        let s3 = push(&mut d, None, None);
        assert!(s3.in_period && !s3.in_period_prev);
        // non-finite readings are outside
        assert!(!push(&mut d, Some(Vector3::new(f64::NAN, 0.0, 0.0)), None).in_period);
    }

    #[test]
    fn gravity_norm_test_rejects_accelerations() {
        let mut d = EarthGravitySpec::default().build_detector(&KeyPath::root()).unwrap();
        d.on_initialised(&q0(), &window(Vector3::new(0.0, 0.0, 9.81), Vector3::x()), Frame::Ned);
        assert_eq!(d.earth_vector(), Some(Vector3::new(0.0, 0.0, -9.81)));
        let a = push(&mut d, None, Some(Vector3::new(0.3, 9.7, 0.2)));
        assert!(a.in_period && a.earth_reference);
        let b = push(&mut d, None, Some(Vector3::new(0.0, 10.4, 0.0)));
        assert!(!b.in_period && !b.earth_reference && b.reference_nav.is_none());
        let c = push(&mut d, None, Some(Vector3::new(0.0, 0.0, -9.9)));
        assert!(c.in_period && !c.in_period_prev);
        assert_eq!(c.period_id, 2, "a new run of in-period epochs");
    }

    #[test]
    fn gravity_uses_the_bias_corrected_norm() {
        let spec = EarthGravitySpec { max_norm_deviation: 0.1, ..Default::default() };
        let mut d = spec.build_detector(&KeyPath::root()).unwrap();
        d.on_initialised(&q0(), &window(Vector3::new(0.0, 0.0, 9.81), Vector3::x()), Frame::Enu);
        assert_eq!(d.earth_vector(), Some(Vector3::new(0.0, 0.0, 9.81)));
        let s = ImuSample { acc_b: Some(Vector3::new(0.0, 0.0, 10.11)), ..ImuSample::default() };
        let bias = Vector3::new(0.0, 0.0, 0.3);
        let st = d.push(&DetectorInput { sample: &s, q_nav_from_body: None, acc_bias_b: &bias });
        assert!(st.in_period);
        let zero = Vector3::zeros();
        let st = d.push(&DetectorInput { sample: &s, q_nav_from_body: None, acc_bias_b: &zero });
        assert!(!st.in_period);
    }

    #[test]
    fn fixed_reference_is_not_overwritten_and_none_is_rejected() {
        let spec = EarthMagneticSpec {
            earth_reference: EarthReference::Fixed([20.0, 0.0, 40.0]),
            max_norm_deviation: 2.0,
        };
        let mut d = spec.build_detector(&KeyPath::root()).unwrap();
        d.on_initialised(&q0(), &window(Vector3::z(), Vector3::x()), Frame::Ned);
        assert_eq!(d.earth_vector(), Some(Vector3::new(20.0, 0.0, 40.0)));
        assert!(push(&mut d, Some(Vector3::new(0.0, 44.0, 0.0)), None).in_period);
        assert!(!push(&mut d, Some(Vector3::new(0.0, 50.0, 0.0)), None).in_period);

        let p = KeyPath::new("filter.detectors.mag");
        let e = EarthMagneticSpec { earth_reference: EarthReference::None, ..Default::default() }
            .build_detector(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.earth_reference");
        let e = EarthGravitySpec { max_norm_deviation: -1.0, ..Default::default() }
            .build_detector(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.max_norm_deviation");
        let e = EarthGravitySpec {
            earth_reference: EarthReference::Fixed([0.0; 3]),
            ..Default::default()
        }
        .build_detector(&p)
        .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.earth_reference.fixed");
    }

    #[test]
    fn documented_defaults() {
        assert_eq!(EarthGravitySpec::default().max_norm_deviation, 0.5);
        assert_eq!(EarthMagneticSpec::default().max_norm_deviation, 0.0);
        assert_eq!(EarthMagneticSpec::default().earth_reference, EarthReference::Learned);
    }
}
