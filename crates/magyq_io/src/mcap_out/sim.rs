//! [`SimMcapWriter`]: a simulated recording as a ROS 2 bag that [`crate::McapReader`] reads
//! with the default `[input]`: `sensor_msgs/msg/Imu` on [`SIM_IMU_TOPIC`] and
//! `sensor_msgs/msg/MagneticField` on [`SIM_MAG_TOPIC`] (CDR), the truth as
//! `foxglove.PoseInFrame` (JSON, frame `ned`) on [`TRUTH_TOPIC`].
//!
//! ROS reads a zero header stamp as "not set", so every stamp is the sample time plus
//! [`SIM_TIME_OFFSET_NS`] (stated in the `magyq.simulation` metadata).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use nalgebra::Vector3;
use serde::Serialize;

use super::file::{Mcap, POSE_SCHEMA, TRUTH_TOPIC, meta, open_temporary};
use super::json;
use crate::error::IoError;
use crate::mcap_in::ros2::{IMU_MSG_DEFINITION, IMU_SCHEMA, MAG_MSG_DEFINITION, MAG_SCHEMA};
use crate::publish::Staged;
use crate::sim_csv::{SimCsvHeader, SimCsvRow};

/// Topic of the simulated gyroscope and accelerometer.
pub const SIM_IMU_TOPIC: &str = "/imu/data";
/// Topic of the simulated magnetometer.
pub const SIM_MAG_TOPIC: &str = "/imu/mag";
/// Added to every sample time to form the stamps, ns (1 s).
pub const SIM_TIME_OFFSET_NS: i64 = 1_000_000_000;

#[derive(Serialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Serialize)]
struct Header<'a> {
    stamp: Time,
    frame_id: &'a str,
}

#[derive(Serialize)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct Imu<'a> {
    header: Header<'a>,
    orientation: Quaternion,
    orientation_covariance: [f64; 9],
    angular_velocity: Vec3,
    angular_velocity_covariance: [f64; 9],
    linear_acceleration: Vec3,
    linear_acceleration_covariance: [f64; 9],
}

#[derive(Serialize)]
struct MagneticField<'a> {
    header: Header<'a>,
    magnetic_field: Vec3,
    magnetic_field_covariance: [f64; 9],
}

/// A covariance: all zero ("unknown") when the field is given, −1 first when it is not.
fn covariance(given: bool) -> [f64; 9] {
    let mut c = [0.0; 9];
    if !given {
        c[0] = -1.0;
    }
    c
}

fn vec3(v: Option<Vector3<f64>>, scale: f64) -> Vec3 {
    let v = v.map_or(Vector3::zeros(), |v| v * scale);
    Vec3 { x: v[0], y: v[1], z: v[2] }
}

/// Writer of a simulated recording as MCAP, through a temporary file staged at
/// [`Self::finish_staged`]; dropped before, the target stays as it was.
pub struct SimMcapWriter {
    path: PathBuf,
    mcap: Mcap,
    channels: [u16; 3],
    rows: u64,
    last_t_ns: Option<i64>,
    buf: Vec<u8>,
}

impl SimMcapWriter {
    /// Creates the temporary file, the channels and the `magyq.simulation` metadata.
    pub fn create(path: impl AsRef<Path>, header: &SimCsvHeader<'_>) -> Result<Self, IoError> {
        let path = path.as_ref().to_path_buf();
        if !(header.rate_hz.is_finite() && header.rate_hz > 0.0) {
            let reason = "rate_hz must be finite and > 0".to_owned();
            return Err(IoError::InvalidOutput { path, reason });
        }
        let err = |e: mcap::McapError| IoError::Write {
            path: path.clone(),
            source: std::io::Error::other(e),
        };
        let mut w = open_temporary(&path, header.version, Some("ros2"))?;
        let none = BTreeMap::new();
        let imu_schema =
            w.add_schema(IMU_SCHEMA, "ros2msg", IMU_MSG_DEFINITION.as_bytes()).map_err(err)?;
        let mag_schema =
            w.add_schema(MAG_SCHEMA, "ros2msg", MAG_MSG_DEFINITION.as_bytes()).map_err(err)?;
        let pose_schema = w
            .add_schema("foxglove.PoseInFrame", "jsonschema", POSE_SCHEMA.as_bytes())
            .map_err(err)?;
        let channels = [
            w.add_channel(imu_schema, SIM_IMU_TOPIC, "cdr", &none).map_err(err)?,
            w.add_channel(mag_schema, SIM_MAG_TOPIC, "cdr", &none).map_err(err)?,
            w.add_channel(pose_schema, TRUTH_TOPIC, "json", &none).map_err(err)?,
        ];
        let (rate, seed, offset) =
            (header.rate_hz.to_string(), header.seed.to_string(), SIM_TIME_OFFSET_NS.to_string());
        let metadata = meta(&[
            ("magyq", header.version),
            ("scenario", header.scenario),
            ("rate_hz", &rate),
            ("seed", &seed),
            ("frame", "ned"),
            ("north", header.north),
            ("time_offset_ns", &offset),
        ]);
        w.write_metadata(&Metadata { name: "magyq.simulation".into(), metadata }).map_err(err)?;
        Ok(Self { path, mcap: w, channels, rows: 0, last_t_ns: None, buf: Vec::new() })
    }

    /// Appends one sample (time stamps must increase strictly): an IMU message when the
    /// gyroscope or accelerometer has a reading, a field message when the magnetometer has
    /// one, and the truth pose.
    pub fn write_row(&mut self, row: &SimCsvRow) -> Result<(), IoError> {
        let s = &row.sample;
        let bad = |reason: String| IoError::InvalidOutput { path: self.path.clone(), reason };
        if self.last_t_ns.is_some_and(|t| s.t_ns <= t) {
            return Err(bad(format!("row {}: time {} ns does not increase", self.rows, s.t_ns)));
        }
        let stamp_ns = s.t_ns.checked_add(SIM_TIME_OFFSET_NS).filter(|t| *t > 0);
        let Some(stamp_ns) = stamp_ns else {
            return Err(bad(format!("row {}: time {} ns is out of range", self.rows, s.t_ns)));
        };
        let sec = i32::try_from(stamp_ns.div_euclid(1_000_000_000))
            .map_err(|_| bad(format!("row {}: time {} ns is out of range", self.rows, s.t_ns)))?;
        let nanosec = stamp_ns.rem_euclid(1_000_000_000) as u32;
        let header = || Header { stamp: Time { sec, nanosec }, frame_id: "imu" };
        let log_time = stamp_ns as u64;
        if s.gyro_b.is_some() || s.acc_b.is_some() {
            let imu = Imu {
                header: header(),
                orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 },
                orientation_covariance: covariance(false),
                angular_velocity: vec3(s.gyro_b, 1.0),
                angular_velocity_covariance: covariance(s.gyro_b.is_some()),
                linear_acceleration: vec3(s.acc_b, 1.0),
                linear_acceleration_covariance: covariance(s.acc_b.is_some()),
            };
            self.send_cdr(0, &imu, log_time)?;
        }
        if s.mag_b_ut.is_some() {
            let mag = MagneticField {
                header: header(),
                magnetic_field: vec3(s.mag_b_ut, 1e-6),
                magnetic_field_covariance: covariance(true),
            };
            self.send_cdr(1, &mag, log_time)?;
        }
        json::pose_in_frame(&mut self.buf, log_time, "ned", &row.q_nav_from_body)
            .map_err(|e| self.error(e))?;
        self.send(2, log_time)?;
        self.last_t_ns = Some(s.t_ns);
        self.rows += 1;
        Ok(())
    }

    /// Samples written so far.
    pub fn rows_written(&self) -> u64 {
        self.rows
    }

    /// Finishes and syncs the file; the [`Staged`] output is renamed onto the target when
    /// published.
    pub fn finish_staged(self) -> Result<Staged, IoError> {
        let Self { path, mut mcap, .. } = self;
        let err = |source| IoError::Write { path: path.clone(), source };
        mcap.finish().map_err(|e| err(std::io::Error::other(e)))?;
        let tmp = mcap.into_inner().into_inner().map_err(|e| err(e.into_error()))?;
        Staged::from_temp(tmp, &path)
    }

    fn error(&self, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> IoError {
        IoError::Write { path: self.path.clone(), source: std::io::Error::other(e) }
    }

    fn send_cdr<T: Serialize>(&mut self, k: usize, msg: &T, t: u64) -> Result<(), IoError> {
        self.buf.clear();
        cdr::serialize_into::<_, _, _, cdr::CdrLe>(&mut self.buf, msg, cdr::Infinite)
            .map_err(|e| self.error(e.to_string()))?;
        self.send(k, t)
    }

    fn send(&mut self, k: usize, t: u64) -> Result<(), IoError> {
        let header = MessageHeader {
            channel_id: self.channels[k],
            sequence: self.rows as u32,
            log_time: t,
            publish_time: t,
        };
        let r = self.mcap.write_to_known_channel(&header, &self.buf);
        r.map_err(|e| self.error(e))
    }
}
