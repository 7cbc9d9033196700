//! Scenario files (`configs/scenarios/*.toml`): the TOML form ([`ScenarioSpec`]) and the built,
//! validated [`Scenario`].
//!
//! ```toml
//! name = "walk_biased_gyro"
//! description = "outdoor walk, exaggerated gyro bias (paper §8.2.2)"
//! seed = 7                  # every random draw derives from it
//! rate_hz = 100.0           # sampling rate of all sensors, Hz
//! gyro_output = "interval_mean"   # or "instantaneous"
//! truth_north = "magnetic"  # or "geographic"
//! [start]
//! position_m = [0.0, 0.0]   # walker on the ground, [north, east], m
//! heading_deg = 0.0
//! [earth]                   # EarthSpec
//! [[magnetic]]              # SourceSpec, any number
//! [gait]                    # GaitSpec
//! [hand]                    # HandSpec (carry = "texting" | "swinging", [hand.swing])
//! [sensors]                 # SensorsSpec (profile file + overrides)
//! [[phases]]                # PhaseSpec, in order
//! ```

mod carry;
mod motion;
mod phase;
mod sensors;

pub use carry::{Carry, SwingSpec};
pub use motion::{GaitSpec, HandSpec};
pub use phase::{Holding, PhaseSpec};
pub use sensors::{ResolveError, SensorModels, SensorsSpec};

use std::path::{Path, PathBuf};

use magyq_spec::{KeyPath, SpecError, finite, finite_each, positive};
use serde::{Deserialize, Serialize};

use crate::error::{SimError, parse_toml, read_text};
use crate::field::{EarthSpec, MagneticEnvironment, SourceSpec};
use crate::trajectory::Trajectory;

/// What the gyroscope reading of sample k is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroOutput {
    /// The mean rate over [t_k, t_k+1]: rotvec(q̄_k ⊗ q_k+1)/Ts. Integrating it with a zero-order
    /// hold (q_k+1 = q_k ⊗ exp(ω_k Ts), what the filters do) reproduces the true attitude exactly.
    #[default]
    IntervalMean,
    /// The instantaneous body rate ω(t_k).
    Instantaneous,
}

/// Which north the truth (attitude, position, field) is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum North {
    /// Magnetic north: the layout rotated by −D about down (what the filters estimate).
    #[default]
    Magnetic,
    /// Geographic north: the layout frame itself.
    Geographic,
}

/// `[start]`: where the walker stands at t = 0.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartSpec {
    /// [north, east] on the floor, m (layout NED). Default [0, 0].
    pub position_m: [f64; 2],
    /// Facing direction, degrees from north towards east. Default 0.
    pub heading_deg: f64,
}

/// A scenario file. Every table has documented defaults; unknown keys are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Name, written into the output.
    pub name: String,
    /// One-line description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Seed of every random draw (sensor errors, hand sway and tremor, source jitter). Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Sampling rate of the three sensors, Hz. Default 100 (the paper's logger).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// What a gyroscope sample is. Default "interval_mean".
    #[serde(default)]
    pub gyro_output: GyroOutput,
    /// North of the written truth. Default "magnetic".
    #[serde(default)]
    pub truth_north: North,
    /// Start position and heading.
    #[serde(default)]
    pub start: StartSpec,
    /// Gravity and the geomagnetic field.
    #[serde(default)]
    pub earth: EarthSpec,
    /// Magnetic perturbations. Default none.
    #[serde(default)]
    pub magnetic: Vec<SourceSpec>,
    /// Walking.
    #[serde(default)]
    pub gait: GaitSpec,
    /// Holding the device.
    #[serde(default)]
    pub hand: HandSpec,
    /// Sensor errors.
    #[serde(default)]
    pub sensors: SensorsSpec,
    /// What happens, in order.
    pub phases: Vec<PhaseSpec>,
}

fn default_seed() -> u64 {
    1
}

fn default_rate() -> f64 {
    100.0
}

/// A validated scenario, ready to simulate.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The spec it was built from.
    pub spec: ScenarioSpec,
    /// The sensor error models in SI.
    pub sensors: SensorModels,
    /// The device's motion.
    pub trajectory: Trajectory,
    /// The magnetic field everywhere.
    pub field: MagneticEnvironment,
}

impl ScenarioSpec {
    /// Parses a scenario from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, SimError> {
        parse_toml(text, file)
    }

    /// Reads and parses a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        Self::from_toml_str(&read_text(path)?, &path.display().to_string())
    }

    fn validate_top(&self) -> Result<(), SpecError> {
        let root = KeyPath::root();
        if self.name.trim().is_empty() {
            return Err(SpecError::new(root.key("name"), "must not be empty"));
        }
        let rate = positive(&root, "rate_hz", self.rate_hz)?;
        if rate > 100_000.0 {
            return Err(SpecError::new(root.key("rate_hz"), "must be at most 100000 Hz"));
        }
        finite_each(&root.key("start"), "position_m", &self.start.position_m)?;
        finite(&root.key("start"), "heading_deg", self.start.heading_deg)?;
        self.earth.validate(&root.key("earth"))?;
        for (i, s) in self.magnetic.iter().enumerate() {
            s.validate(&root.key("magnetic").index(i))?;
        }
        self.gait.validate(&root.key("gait"))?;
        self.hand.validate(&root.key("hand"))
    }
}

impl Scenario {
    /// Reads, parses and builds a scenario file; a profile path is relative to it.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let spec = ScenarioSpec::from_file(path)?;
        let base = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Self::build(spec, &base, &path.display().to_string())
    }

    /// Validates `spec` and builds it; `base_dir` resolves the profile, `file` names errors.
    pub fn build(spec: ScenarioSpec, base_dir: &Path, file: &str) -> Result<Self, SimError> {
        let err = |source| SimError::Spec { file: file.to_owned(), source };
        spec.validate_top().map_err(err)?;
        let sensors =
            spec.sensors.resolve(base_dir, &KeyPath::new("sensors")).map_err(|e| match e {
                ResolveError::Spec(s) => err(s),
                ResolveError::Profile(p) => p,
            })?;
        let trajectory = Trajectory::new(&spec).map_err(err)?;
        let field = MagneticEnvironment::new(&spec.earth, &spec.magnetic, spec.seed);
        Ok(Self { spec, sensors, trajectory, field })
    }

    /// Number of samples: t_k = k / rate for t_k < duration.
    pub fn sample_count(&self) -> usize {
        (self.trajectory.duration_s() * self.spec.rate_hz).ceil() as usize
    }
}
