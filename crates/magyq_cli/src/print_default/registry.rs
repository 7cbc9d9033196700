//! The registry of parts TOML can name: one entry per spec type, with its default value.
//!
//! typetag has no public list of registered kinds, so this list is kept by hand; a test
//! enumerates the kinds each spec trait accepts (from the deserializer's "expected one of"
//! message) and fails when one is missing here.

use magyq_filters::{EkfSpec, FilterSpec, GyIntSpec, MadgwickSpec, MahonySpec, QuestSpec};
use magyq_measurement::{
    AguSpec, HeadingMagneticSpec, InertialGravitySpec, MaruSpec, MeasurementModelSpec,
    QsfAccelerationSpec, QsfMagneticSpec, ZeroRateSpec,
};
use magyq_process::{
    EulerKinematicsSpec, GyroQuaternionSpec, ProcessModelSpec, QuaternionKinematicsSpec,
    RotationErrorKinematicsSpec,
};
use magyq_sensors::{
    AccelerationFieldSpec, DetectorSpec, EarthGravitySpec, EarthMagneticSpec, MagneticFieldSpec,
    RestSpec,
};

/// Which spec trait a part implements (and where it goes in a config).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    /// `FilterSpec`: `[filter]`.
    Filter,
    /// `ProcessModelSpec`: `[filter.process]` of an `ekf`.
    ProcessModel,
    /// `MeasurementModelSpec`: a `[[filter.updates]]` entry of an `ekf`.
    MeasurementModel,
    /// `DetectorSpec`: `[filter.detectors.mag]` / `[filter.detectors.acc]`.
    Detector,
}

impl Category {
    /// Every category, in listing order.
    pub const ALL: [Category; 4] =
        [Category::Filter, Category::ProcessModel, Category::MeasurementModel, Category::Detector];

    /// Plural heading of the listing.
    pub fn title(self) -> &'static str {
        match self {
            Category::Filter => "filters ([filter] kind)",
            Category::ProcessModel => "process models ([filter.process] kind of an ekf)",
            Category::MeasurementModel => "measurement models ([[filter.updates]] kind of an ekf)",
            Category::Detector => "detectors ([filter.detectors.mag|acc] kind)",
        }
    }
}

/// The default spec of a part, as the trait object TOML deserializes into.
pub enum DefaultSpec {
    /// A filter.
    Filter(Box<dyn FilterSpec>),
    /// A process model.
    Process(Box<dyn ProcessModelSpec>),
    /// A measurement model.
    Measurement(Box<dyn MeasurementModelSpec>),
    /// A detector.
    Detector(Box<dyn DetectorSpec>),
}

/// One registered part.
pub struct Part {
    /// Its `kind` in TOML.
    pub kind: &'static str,
    /// Its trait.
    pub category: Category,
    /// The Rust type holding its fields and their documentation.
    pub type_name: fn() -> &'static str,
    /// One line: what it is.
    pub summary: &'static str,
    /// Config table the part goes in (`filter.updates` is an array of tables).
    pub slot: &'static str,
    /// The default value (`Default::default()` of the type).
    pub default: fn() -> DefaultSpec,
}

fn ekf_default() -> DefaultSpec {
    DefaultSpec::Filter(Box::new(EkfSpec {
        init: Default::default(),
        process: Box::new(GyroQuaternionSpec::default()),
        detectors: Default::default(),
        updates: Vec::new(),
        stack_updates: false,
        defer_covariance: false,
    }))
}

macro_rules! part {
    ($kind:literal, $cat:ident, $variant:ident, $ty:ty, $slot:literal, $summary:literal) => {
        Part {
            kind: $kind,
            category: Category::$cat,
            type_name: std::any::type_name::<$ty>,
            summary: $summary,
            slot: $slot,
            default: || DefaultSpec::$variant(Box::new(<$ty>::default())),
        }
    };
}

/// Every registered part.
pub static PARTS: &[Part] = &[
    Part {
        kind: "ekf",
        category: Category::Filter,
        type_name: std::any::type_name::<EkfSpec>,
        summary: "EKF assembled from a process model, detectors and measurement updates (shown: gyro_quaternion process, no updates)",
        slot: "filter",
        default: ekf_default,
    },
    part!(
        "gyint",
        Filter,
        Filter,
        GyIntSpec,
        "filter",
        "gyroscope integration with a nominal bias, TRIAD start (paper §8.2.1)"
    ),
    part!(
        "madgwick",
        Filter,
        Filter,
        MadgwickSpec,
        "filter",
        "Madgwick gradient-descent MARG filter (β)"
    ),
    part!(
        "mahony",
        Filter,
        Filter,
        MahonySpec,
        "filter",
        "Mahony nonlinear complementary filter (Kp, Ki)"
    ),
    part!(
        "quest",
        Filter,
        Filter,
        QuestSpec,
        "filter",
        "gyro integration reset to the QUEST attitude in Earth-field periods (paper §8.2.1)"
    ),
    part!(
        "gyro_quaternion",
        ProcessModel,
        Process,
        GyroQuaternionSpec,
        "filter.process",
        "MAGYQ gyroscope quaternion model: [q, b_qω, b_a] (Eqs 19–32)"
    ),
    part!(
        "quaternion_kinematics",
        ProcessModel,
        Process,
        QuaternionKinematicsSpec,
        "filter.process",
        "additive quaternion kinematics with gyro rate bias (MARG EKF)"
    ),
    part!(
        "rotation_error_kinematics",
        ProcessModel,
        Process,
        RotationErrorKinematicsSpec,
        "filter.process",
        "multiplicative error-state (3-D attitude error) with rate bias"
    ),
    part!(
        "euler_kinematics",
        ProcessModel,
        Process,
        EulerKinematicsSpec,
        "filter.process",
        "roll/pitch/yaw Euler-rate kinematics with rate bias (DCM EKF)"
    ),
    part!(
        "maru",
        MeasurementModel,
        Measurement,
        MaruSpec,
        "filter.updates",
        "magnetic angular rate update (Eqs 39–43)"
    ),
    part!(
        "agu",
        MeasurementModel,
        Measurement,
        AguSpec,
        "filter.updates",
        "acceleration gradient update (Eqs 44–46)"
    ),
    part!(
        "qsf_magnetic",
        MeasurementModel,
        Measurement,
        QsfMagneticSpec,
        "filter.updates",
        "quasi-static magnetic field update (Eqs 35, 37–38)"
    ),
    part!(
        "qsf_acceleration",
        MeasurementModel,
        Measurement,
        QsfAccelerationSpec,
        "filter.updates",
        "quasi-static acceleration field update (Eqs 36–38)"
    ),
    part!(
        "inertial_gravity",
        MeasurementModel,
        Measurement,
        InertialGravitySpec,
        "filter.updates",
        "gravity direction from the accelerometer low-passed in a strapdown frame (Eqs 36–37)"
    ),
    part!(
        "heading_magnetic",
        MeasurementModel,
        Measurement,
        HeadingMagneticSpec,
        "filter.updates",
        "heading-only magnetometer update with norm/dip disturbance rejection"
    ),
    part!(
        "zero_rate",
        MeasurementModel,
        Measurement,
        ZeroRateSpec,
        "filter.updates",
        "rest detection and the zero-rate gyro bias update"
    ),
    part!(
        "magnetic_field",
        Detector,
        Detector,
        MagneticFieldSpec,
        "filter.detectors.mag",
        "quasi-static magnetic field detector (Eqs 33–34 on ‖y_m‖)"
    ),
    part!(
        "acceleration_field",
        Detector,
        Detector,
        AccelerationFieldSpec,
        "filter.detectors.acc",
        "quasi-static acceleration field detector (Eqs 33–34 on ‖y_a − b̂_a‖)"
    ),
    part!(
        "earth_magnetic",
        Detector,
        Detector,
        EarthMagneticSpec,
        "filter.detectors.mag",
        "every reading is the geomagnetic field unless its norm is off"
    ),
    part!(
        "earth_gravity",
        Detector,
        Detector,
        EarthGravitySpec,
        "filter.detectors.acc",
        "every specific force is gravity unless its norm is off"
    ),
    part!(
        "rest",
        Detector,
        Detector,
        RestSpec,
        "filter.detectors.acc",
        "rest detector: quiet gyro and steady field norms (static periods)"
    ),
];
