//! Quasi-static field detectors on ‖y_m‖ and ‖y_a − b̂_a‖ (paper §5, Eqs 33–34; math §7),
//! with the Earth-reference "first case" of paper §6.1.

use magyq_geometry::{Frame, Quat, gravity_nav, h2};
use magyq_spec::{KeyPath, SpecError, non_negative, positive};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::detector::{Detector, DetectorInput, DetectorSpec};
use crate::norm_period::{NormPeriod, PeriodEvent, window_capacity};
use crate::{FieldState, StaticWindow};

/// Where the Earth field vector of the "first case" (paper §6.1) comes from.
///
/// TOML: `earth_reference = "learned"` (default), `earth_reference = "none"`, or
/// `earth_reference = { fixed = [0.0, 0.0, -9.81] }` (nav frame, µT or m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EarthReference {
    /// Learned when the filter initialises: magnetic m^n = h2(q̂0)·ȳ_m of the static window;
    /// gravity f^n = the frame's gravity direction with norm ‖ȳ_a‖.
    #[default]
    Learned,
    /// A configured vector in the navigation frame.
    Fixed([f64; 3]),
    /// No Earth reference: every period gives a relative reference only.
    None,
}

/// Which field a [`FieldDetector`] tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// Magnetic field y_m, µT.
    Magnetic,
    /// Specific force y_a − b̂_a, m/s².
    Acceleration,
}

impl FieldKind {
    /// The Earth field in the nav frame learned at initialisation (§4.2): the mean static
    /// magnetometer reading rotated by the initial attitude, or gravity of the mean specific
    /// force's norm; `None` when missing, zero or not finite.
    pub(crate) fn learned_earth_vector(
        self,
        q_nav_from_body: &Quat,
        window: &StaticWindow,
        frame: Frame,
    ) -> Option<Vector3<f64>> {
        match self {
            FieldKind::Magnetic => window.mag_mean_b_ut.map(|m| h2(q_nav_from_body) * m),
            FieldKind::Acceleration => Some(gravity_nav(frame, window.acc_mean_b.norm())),
        }
        .filter(|v| v.iter().all(|c| c.is_finite()) && v.norm() > 0.0)
    }

    fn name(self) -> &'static str {
        match self {
            FieldKind::Magnetic => "magnetic_field",
            FieldKind::Acceleration => "acceleration_field",
        }
    }
}

macro_rules! field_spec {
    ($(#[$doc:meta])* $name:ident, $kind:literal, $field:expr, $unit:literal,
     g1 = $g1:expr, g2 = $g2:expr, tol = $tol:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            /// Length N_first of the window that opens a period (math §7), s. Default 0.5.
            pub window_s: f64,
            #[doc = concat!("γ1 of Eq 33 (RMS deviation of the norm from ξ_ref), ", $unit,
                ". Default ", stringify!($g1), " (≈ 2.5 σ of a MEMS sensor's norm, math §7).")]
            pub gamma1: f64,
            #[doc = concat!("γ2 of Eq 34 (per-sample deviation of the norm from ξ_ref), ", $unit,
                ". Default ", stringify!($g2), " (≈ 5 σ).")]
            pub gamma2: f64,
            /// Highest sample rate the window must hold, Hz (sizes the ring). Default 2000.
            pub max_rate_hz: f64,
            #[doc = concat!("First case (paper §6.1): when |ξ_ref − ‖Earth vector‖| < this, ",
                "the period's reference is the Earth vector; ", $unit, ", 0 disables. Default ",
                stringify!($tol), ".")]
            pub earth_norm_tolerance: f64,
            /// Source of the Earth vector: `"learned"` (default), `"none"` or
            /// `{ fixed = [x, y, z] }` (nav frame).
            pub earth_reference: EarthReference,
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    window_s: 0.5,
                    gamma1: $g1,
                    gamma2: $g2,
                    max_rate_hz: 2000.0,
                    earth_norm_tolerance: $tol,
                    earth_reference: EarthReference::Learned,
                }
            }
        }

        impl $name {
            /// Validates the spec and builds the concrete detector.
            pub fn build_detector(&self, path: &KeyPath) -> Result<FieldDetector, SpecError> {
                let c = Common {
                    window_s: self.window_s,
                    gamma1: self.gamma1,
                    gamma2: self.gamma2,
                    max_rate_hz: self.max_rate_hz,
                    earth_norm_tolerance: self.earth_norm_tolerance,
                    earth_reference: self.earth_reference,
                };
                FieldDetector::new($field, &c, path)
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

field_spec!(
    /// Spec of `kind = "magnetic_field"`: Eqs 33–34 on ‖y_m‖ (µT); the payload and reference
    /// vector is the nav-frame field h2(q̂) y_m (Eq 35).
    MagneticFieldSpec, "magnetic_field", FieldKind::Magnetic, "µT",
    g1 = 2.0, g2 = 5.0, tol = 1.0
);

magyq_spec::inventory::submit!(crate::detector_part::<MagneticFieldSpec>(
    crate::DetectorSlot::Mag,
    "quasi-static magnetic field detector (Eqs 33–34 on ‖y_m‖)"
));

field_spec!(
    /// Spec of `kind = "acceleration_field"`: Eqs 33–34 on ‖y_a − b̂_a‖ (m/s², bias-corrected,
    /// math §7); the payload and reference vector is h2(q̂)(y_a − b̂_a) (Eq 36).
    AccelerationFieldSpec, "acceleration_field", FieldKind::Acceleration, "m/s²",
    g1 = 0.2, g2 = 0.5, tol = 0.1
);

magyq_spec::inventory::submit!(crate::detector_part::<AccelerationFieldSpec>(
    crate::DetectorSlot::Acc,
    "quasi-static acceleration field detector (Eqs 33–34 on ‖y_a − b̂_a‖)"
));

/// The fields both specs share.
struct Common {
    window_s: f64,
    gamma1: f64,
    gamma2: f64,
    max_rate_hz: f64,
    earth_norm_tolerance: f64,
    earth_reference: EarthReference,
}

/// Quasi-static field detector built from a [`MagneticFieldSpec`] or [`AccelerationFieldSpec`].
///
/// Runs [`NormPeriod`] on the field norm with the nav-frame field as payload. When a period
/// opens, its reference is the Earth vector if ξ_ref matches the Earth norm within
/// `earth_norm_tolerance` (then `earth_reference = true`), else the window's mean nav vector.
/// Without an attitude, or without the sensor's reading, the epoch is outside any period
/// (and the window restarts). No allocation after construction.
#[derive(Debug, Clone)]
pub struct FieldDetector {
    field: FieldKind,
    period: NormPeriod,
    tolerance: f64,
    source: EarthReference,
    earth: Option<Vector3<f64>>,
    reference: Option<Vector3<f64>>,
    earth_now: bool,
    period_id: u64,
}

impl FieldDetector {
    fn new(field: FieldKind, c: &Common, path: &KeyPath) -> Result<Self, SpecError> {
        positive(path, "window_s", c.window_s)?;
        positive(path, "gamma1", c.gamma1)?;
        positive(path, "gamma2", c.gamma2)?;
        positive(path, "max_rate_hz", c.max_rate_hz)?;
        non_negative(path, "earth_norm_tolerance", c.earth_norm_tolerance)?;
        let ring = window_capacity(path, c.window_s, c.max_rate_hz)?;
        let earth = match c.earth_reference {
            EarthReference::Fixed(v) => {
                let v = Vector3::from(v);
                let key = path.key("earth_reference").key("fixed");
                if !v.iter().all(|c| c.is_finite()) || v.norm() == 0.0 {
                    return Err(SpecError::new(key, "must be a finite, non-zero vector"));
                }
                Some(v)
            }
            EarthReference::Learned | EarthReference::None => None,
        };
        Ok(Self {
            field,
            period: NormPeriod::new(c.window_s, ring, c.gamma1, c.gamma2),
            tolerance: c.earth_norm_tolerance,
            source: c.earth_reference,
            earth,
            reference: None,
            earth_now: false,
            period_id: 0,
        })
    }

    /// Which field this detector tests.
    pub fn field(&self) -> FieldKind {
        self.field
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

    /// The period's reference at opening: Earth vector (first case) or the mean nav vector.
    fn choose_reference(&mut self) {
        let xi_ref = self.period.reference_norm();
        let earth = self.earth.filter(|e| {
            self.tolerance > 0.0 && xi_ref.is_some_and(|xi| (xi - e.norm()).abs() < self.tolerance)
        });
        self.earth_now = earth.is_some();
        self.reference = earth.or_else(|| self.period.reference_vector());
    }

    fn outside(&mut self) -> FieldState {
        self.period.reset();
        self.reference = None;
        self.earth_now = false;
        self.state(false, false)
    }

    fn state(&self, in_period: bool, in_period_prev: bool) -> FieldState {
        FieldState {
            in_period,
            in_period_prev,
            reference_nav: if in_period { self.reference } else { None },
            earth_reference: in_period && self.earth_now,
            period_id: self.period_id,
        }
    }
}

/// The memory of a [`FieldDetector`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FieldMemory {
    period: NormPeriod,
    earth: Option<Vector3<f64>>,
    reference: Option<Vector3<f64>>,
    earth_now: bool,
    period_id: u64,
}

impl Detector for FieldDetector {
    fn name(&self) -> &str {
        self.field.name()
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = FieldMemory {
            period: self.period.clone(),
            earth: self.earth,
            reference: self.reference,
            earth_now: self.earth_now,
            period_id: self.period_id,
        };
        PartState::new(self.field.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: FieldMemory = magyq_state::load(slot, state, self.field.name(), 1)?;
        self.period.restore_from(&m.period).map_err(|r| StateError::invalid(slot, r))?;
        self.earth = m.earth;
        self.reference = m.reference;
        self.earth_now = m.earth_now;
        self.period_id = m.period_id;
        Ok(())
    }

    fn push(&mut self, input: &DetectorInput<'_>) -> FieldState {
        let Some(q) = input.q_nav_from_body else {
            return self.outside();
        };
        // No reading at this epoch (multi-rate or a held sample): no evidence either way, the
        // period stays as it is, but the next epoch has no previous reading in it.
        let Some(v_b) = self.body_vector(input) else {
            return self.state(self.period.is_open(), false);
        };
        let (t_s, norm) = (input.sample.t_s(), v_b.norm());
        // A sample that extends the open period needs no nav-frame vector (only the window
        // that opens a period averages it): skip h2(q̂) v_b when it is surely finite, i.e. when
        // 3‖q‖²‖v_b‖ is (each of its components is at most that), as the test below requires.
        if (3.0 * q.norm_squared() * norm).is_finite() && self.period.try_extend(t_s, norm) {
            return self.state(true, true);
        }
        let v_n = h2(q) * v_b;
        if !v_n.iter().all(|c| c.is_finite()) {
            return self.outside();
        }
        match self.period.push(t_s, norm, &v_n) {
            PeriodEvent::Opened => {
                self.period_id += 1;
                self.choose_reference();
                self.state(true, false)
            }
            PeriodEvent::Inside => self.state(true, true),
            PeriodEvent::Outside | PeriodEvent::Closed => {
                self.reference = None;
                self.earth_now = false;
                self.state(false, false)
            }
        }
    }

    fn reset(&mut self) {
        self.period.reset();
        self.reference = None;
        self.earth_now = false;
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

    fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Quat {
        quat_from_rotation_vector(&(axis.normalize() * angle))
    }

    const HZ: i64 = 100;

    fn sample(i: i64, mag: Option<Vector3<f64>>, acc: Option<Vector3<f64>>) -> ImuSample {
        ImuSample { t_ns: i * 1_000_000_000 / HZ, gyro_b: None, acc_b: acc, mag_b_ut: mag }
    }

    fn q0() -> Quat {
        axis_angle(&Vector3::new(0.3, -0.2, 1.0), 0.7)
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

    fn mag_detector() -> FieldDetector {
        MagneticFieldSpec::default().build_detector(&KeyPath::root()).unwrap()
    }

    fn push(d: &mut FieldDetector, s: &ImuSample, q: Option<&Quat>) -> FieldState {
        let zero = Vector3::zeros();
        d.push(&DetectorInput { sample: s, q_nav_from_body: q, acc_bias_b: &zero })
    }

    #[test]
    fn non_earth_static_field_gives_the_mean_nav_vector() {
        let mut d = mag_detector();
        let q = q0();
        let earth_n = Vector3::new(20.0, 1.0, 40.0);
        d.on_initialised(&q, &window(Vector3::zeros(), rotate_inv(&q, &earth_n)), Frame::Ned);
        assert!((d.earth_vector().unwrap() - earth_n).norm() < 1e-9);
        // a disturbed, but static field (norm 60 µT ≠ 44.7 µT), small alternating wobble
        let field_n = Vector3::new(0.0, 36.0, 48.0);
        let mut states = Vec::new();
        let mut sum = Vector3::zeros();
        for i in 0..80 {
            let wobble = Vector3::new(0.1, -0.1, 0.05) * if i % 2 == 0 { 1.0 } else { -1.0 };
            let y = rotate_inv(&q, &(field_n + wobble));
            if i <= 50 {
                sum += field_n + wobble;
            }
            states.push(push(&mut d, &sample(i, Some(y), None), Some(&q)));
        }
        let first = states.iter().position(|s| s.in_period);
        assert_eq!(first, Some(50), "0.5 s window at 100 Hz");
        let s = states[50];
        assert!(!s.in_period_prev && !s.earth_reference);
        assert_eq!(s.period_id, 1);
        let mean = sum / 51.0;
        assert!((s.reference_nav.unwrap() - mean).norm() < 1e-9, "{:?} {mean:?}", s.reference_nav);
        let last = states[79];
        assert!(last.in_period && last.in_period_prev && !last.earth_reference);
        assert_eq!(last.reference_nav, s.reference_nav, "reference is fixed for the period");
        assert!(states[..50].iter().all(|s| s.reference_nav.is_none()));
    }

    #[test]
    fn earth_field_static_period_uses_the_learned_vector() {
        let mut d = mag_detector();
        let q = q0();
        let earth_n = Vector3::new(20.0, 1.0, 40.0);
        d.on_initialised(&q, &window(Vector3::zeros(), rotate_inv(&q, &earth_n)), Frame::Ned);
        // the attitude estimate is 2° off: the mean nav vector differs from the Earth vector
        let q_est = magyq_geometry::quat_mul(&q, &axis_angle(&Vector3::x(), 0.035));
        let y = rotate_inv(&q, &earth_n);
        let s = (0..60).map(|i| push(&mut d, &sample(i, Some(y), None), Some(&q_est))).last();
        let s = s.unwrap();
        assert!(s.in_period && s.earth_reference);
        assert_eq!(s.reference_nav, Some(d.earth_vector().unwrap()));
        assert!((s.reference_nav.unwrap() - earth_n).norm() < 1e-9);
    }

    #[test]
    fn fixed_and_disabled_earth_references() {
        let q = q0();
        let earth_n = Vector3::new(20.0, 1.0, 40.0);
        let y = rotate_inv(&q, &earth_n);
        let spec = MagneticFieldSpec {
            earth_reference: EarthReference::Fixed([21.0, 0.0, 40.0]),
            ..MagneticFieldSpec::default()
        };
        let mut d = spec.build_detector(&KeyPath::root()).unwrap();
        let s = (0..60).map(|i| push(&mut d, &sample(i, Some(y), None), Some(&q))).last().unwrap();
        assert!(s.earth_reference);
        assert_eq!(s.reference_nav, Some(Vector3::new(21.0, 0.0, 40.0)));

        let spec = MagneticFieldSpec { earth_reference: EarthReference::None, ..spec };
        let mut d = spec.build_detector(&KeyPath::root()).unwrap();
        d.on_initialised(&q, &window(Vector3::zeros(), y), Frame::Ned);
        assert_eq!(d.earth_vector(), None);
        let s = (0..60).map(|i| push(&mut d, &sample(i, Some(y), None), Some(&q))).last().unwrap();
        assert!(s.in_period && !s.earth_reference);
        assert!((s.reference_nav.unwrap() - earth_n).norm() < 1e-9);
    }

    #[test]
    fn a_norm_jump_closes_the_period() {
        let mut d = mag_detector();
        let q = q0();
        let a = Vector3::new(20.0, 0.0, 40.0);
        let b = Vector3::new(30.0, 0.0, 50.0);
        let mut i = 0;
        let mut run = |d: &mut FieldDetector, v: Vector3<f64>, n: i64| -> Vec<FieldState> {
            let out = (i..i + n).map(|k| push(d, &sample(k, Some(v), None), Some(&q))).collect();
            i += n;
            out
        };
        let s1 = run(&mut d, a, 60);
        assert!(s1[59].in_period && s1[59].in_period_prev);
        assert_eq!(s1[59].period_id, 1);
        let s2 = run(&mut d, b, 60);
        assert!(!s2[0].in_period && !s2[0].in_period_prev && s2[0].reference_nav.is_none());
        let first = s2.iter().position(|s| s.in_period).unwrap();
        assert!(!s2[first].in_period_prev, "first epoch of the next period");
        assert_eq!(s2[first].period_id, 2);
        assert!(s2[first + 1].in_period_prev);
        assert!((s2[first].reference_nav.unwrap() - h2(&q) * b).norm() < 1e-9);
    }

    #[test]
    fn acceleration_detector_uses_the_bias_corrected_norm() {
        let spec = AccelerationFieldSpec::default();
        let bias = Vector3::new(0.3, -0.4, 0.2);
        let g_n = gravity_nav(Frame::Ned, 9.81);
        // the body turns about z: ‖y_a‖ changes by ~0.5 m/s² with the bias, ‖y_a − b‖ does not
        let run = |b_in: Vector3<f64>| -> Vec<FieldState> {
            let mut d = spec.build_detector(&KeyPath::root()).unwrap();
            d.on_initialised(&identity(), &window(-g_n, Vector3::x()), Frame::Ned);
            (0..200)
                .map(|i| {
                    let q = axis_angle(&Vector3::new(1.0, 0.0, 0.0), 0.02 * i as f64);
                    let y = rotate_inv(&q, &g_n) + bias;
                    let s = sample(i, None, Some(y));
                    d.push(&DetectorInput {
                        sample: &s,
                        q_nav_from_body: Some(&q),
                        acc_bias_b: &b_in,
                    })
                })
                .collect()
        };
        let with_bias = run(bias);
        assert!(with_bias[50..].iter().all(|s| s.in_period));
        let s = with_bias[199];
        assert!(s.earth_reference, "‖y_a − b̂_a‖ matches the learned |g|");
        assert!((s.reference_nav.unwrap() - g_n).norm() < 1e-9);
        let without = run(Vector3::zeros());
        assert!(without.iter().filter(|s| s.in_period).count() < 100);
    }

    fn identity() -> Quat {
        magyq_geometry::identity()
    }

    #[test]
    fn no_attitude_is_outside_and_a_missing_sample_keeps_the_period() {
        let mut d = mag_detector();
        let q = q0();
        let y = Vector3::new(20.0, 0.0, 40.0);
        for i in 0..60 {
            assert!(!push(&mut d, &sample(i, Some(y), None), None).in_period);
        }
        for i in 60..120 {
            push(&mut d, &sample(i, Some(y), None), Some(&q));
        }
        assert!(push(&mut d, &sample(120, Some(y), None), Some(&q)).in_period);
        let s = push(&mut d, &sample(121, None, None), Some(&q));
        assert!(s.in_period, "a missing reading is no evidence: the period stays");
        assert!(!s.in_period_prev);
        assert!(s.reference_nav.is_some());
        let s = push(&mut d, &sample(122, Some(y), None), Some(&q));
        assert!(s.in_period && s.in_period_prev);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(!push(&mut d, &sample(123, Some(nan), None), Some(&q)).in_period);
    }

    #[test]
    fn bad_values_are_rejected_with_their_key() {
        let p = KeyPath::new("filter.detectors.mag");
        let e = MagneticFieldSpec { gamma1: 0.0, ..MagneticFieldSpec::default() }
            .build_detector(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.gamma1");
        let e = AccelerationFieldSpec { earth_norm_tolerance: -1.0, ..Default::default() }
            .build_detector(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.earth_norm_tolerance");
        let e = AccelerationFieldSpec {
            earth_reference: EarthReference::Fixed([0.0; 3]),
            ..Default::default()
        }
        .build_detector(&p)
        .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.earth_reference.fixed");
        let e = MagneticFieldSpec { max_rate_hz: 1e12, ..MagneticFieldSpec::default() }
            .build_detector(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.detectors.mag.max_rate_hz");
        for bad in [f64::NAN, f64::INFINITY, -0.5] {
            let spec = MagneticFieldSpec { window_s: bad, ..MagneticFieldSpec::default() };
            assert!(spec.build_detector(&p).is_err());
        }
    }
}
