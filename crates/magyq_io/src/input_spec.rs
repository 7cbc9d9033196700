//! [`InputSpec`]: the optional `[input]` table of a filter config — how a recording maps to sensors.
//!
//! ```toml
//! [input]
//! topics = { imu = "/imu/data", mag = "/imu/mag" }   # MCAP topics per sensor
//! stamp = "header"            # or "log_time"
//! sync = "auto"               # or "exact", "imu", "nearest"
//! reorder_window_s = 0.5
//! mcap_crc = "check"          # or "skip"
//! [input.calibration.gyro]     # sensor corrections (see [`Calibration`])
//! bias_rad_s = [0.001, 0.0, -0.002]
//! [input.csv]                 # any CSV layout (see [`CsvMapping`])
//! time = { column = "t", unit = "s" }
//! gyro = { columns = ["gx", "gy", "gz"], unit = "deg/s" }
//! ```

use magyq_spec::{KeyPath, SpecError, non_negative};
use serde::{Deserialize, Serialize};

use crate::calibration::Calibration;
use crate::csv_map::CsvMapping;

/// Where the sensors of a recording are and how their readings become samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputSpec {
    /// MCAP: the topic of each sensor. Unset topics are found by schema when exactly one channel
    /// has it (`sensor_msgs/msg/Imu`, `sensor_msgs/msg/MagneticField`).
    pub topics: Topics,
    /// MCAP: which time stamp a message gets. Default `"header"`.
    pub stamp: StampSource,
    /// How readings of different sensors become samples. Default `"auto"`.
    pub sync: SyncPolicy,
    /// MCAP: messages may arrive out of time order by up to this much and are re-ordered, s.
    /// Later than that is an error naming the topic and message. Default 0.5.
    pub reorder_window_s: f64,
    /// MCAP: `"check"` (default) fails on a chunk, data or summary CRC that does not match
    /// (naming the chunk); `"skip"` reads a file whose CRCs are wrong. A stored CRC of 0 means
    /// "not computed" and passes.
    pub mcap_crc: McapCrc,
    /// CSV column mapping. When set it is used for every CSV input instead of layout sniffing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<CsvMapping>,
    /// Sensor corrections applied to every sample read ([`Calibration`]). Default none.
    #[serde(skip_serializing_if = "Calibration::is_empty")]
    pub calibration: Calibration,
}

impl Default for InputSpec {
    fn default() -> Self {
        Self {
            topics: Topics::default(),
            stamp: StampSource::Header,
            sync: SyncPolicy::Auto,
            reorder_window_s: 0.5,
            mcap_crc: McapCrc::Check,
            csv: None,
            calibration: Calibration::default(),
        }
    }
}

impl InputSpec {
    /// Checks every value; errors name the key under `input`.
    pub fn validate(&self) -> Result<(), SpecError> {
        let path = KeyPath::new("input");
        non_negative(&path, "reorder_window_s", self.reorder_window_s)?;
        if self.reorder_window_s > 3600.0 {
            return Err(SpecError::new(path.key("reorder_window_s"), "must be at most 3600 s"));
        }
        for (key, topic) in [("imu", &self.topics.imu), ("mag", &self.topics.mag)] {
            if topic.as_deref().is_some_and(|t| t.trim().is_empty()) {
                return Err(SpecError::new(path.key("topics").key(key), "must not be empty"));
            }
        }
        if let Some(csv) = &self.csv {
            csv.validate(&path.key("csv"))?;
        }
        self.calibration.validate(&path.key("calibration"))?;
        Ok(())
    }

    /// The reorder window in ns.
    #[cfg(feature = "mcap")]
    pub(crate) fn reorder_window_ns(&self) -> i64 {
        (self.reorder_window_s * 1e9).round() as i64
    }
}

/// MCAP topics of the sensors (`topics = { imu = "/imu/data", mag = "/imu/mag" }`).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Topics {
    /// `sensor_msgs/msg/Imu` topic: gyroscope (rad/s) and accelerometer (m/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imu: Option<String>,
    /// `sensor_msgs/msg/MagneticField` topic (tesla).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag: Option<String>,
}

/// Which time stamp an MCAP message gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StampSource {
    /// `header.stamp` of the message (the sensor's time; the default).
    #[default]
    Header,
    /// The MCAP log time (when the recorder received it).
    LogTime,
}

/// Whether MCAP CRCs are checked (`[input] mcap_crc`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum McapCrc {
    /// Chunk, data section and summary section CRCs must match (the default).
    #[default]
    Check,
    /// No CRC is checked (a file known to carry wrong CRCs).
    Skip,
}

/// How readings that arrive at different times become samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SyncPolicy {
    /// MCAP (files, bag folders): `"imu"` when a magnetometer reading among the first samples
    /// (up to 2000, or 50 magnetometer readings) has no gyroscope reading at its stamp, else
    /// `"exact"`; the input's description says when it chose `"imu"`. CSV: `"exact"` (each row
    /// as written). The default.
    #[default]
    Auto,
    /// One sample per distinct reading time; readings with the same time stamp share a sample,
    /// the other sensors are `None`. On MCAP input, magnetometer stamps of their own among the
    /// first samples are an error suggesting `"imu"` or `"nearest"`.
    Exact,
    /// One sample per gyroscope reading: a magnetometer reading is attached to the next sample
    /// that has a gyroscope reading (delayed by at most one gyroscope period; counted in
    /// [`crate::ReaderStats::mag_attached_to_imu`]). For filters whose initialisation needs the
    /// gyroscope at every sample.
    Imu,
    /// One sample per gyroscope reading, each magnetometer reading at the gyroscope sample
    /// nearest in time if within half a gyroscope period, else dropped (counted; see
    /// [`crate::NearestSynced`]). For drivers that stamp the magnetometer just after the IMU.
    Nearest,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_toml() {
        let s: InputSpec = toml::from_str(
            "topics = { imu = \"/imu/data\", mag = \"/imu/mag\" }\nstamp = \"log_time\"\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.topics.imu.as_deref(), Some("/imu/data"));
        assert_eq!(s.stamp, StampSource::LogTime);
        assert_eq!(s.sync, SyncPolicy::Auto);
        assert_eq!(s.reorder_window_s, 0.5);
        assert!(s.validate().is_ok());
        let back: InputSpec =
            toml::from_str(&toml::to_string(&s).unwrap_or_default()).unwrap_or_default();
        assert_eq!(back, s);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_rejected() {
        let e = toml::from_str::<InputSpec>("topic = {}\n").err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("topic")));
        let e = toml::from_str::<InputSpec>("topics = { gyro = \"/g\" }\n").err();
        assert!(e.is_some());
        let s = InputSpec { reorder_window_s: -1.0, ..InputSpec::default() };
        assert!(s.validate().is_err_and(|e| e.path.as_str() == "input.reorder_window_s"));
    }
}
