//! A PDR track as Foxglove messages (JSON, frame `ned`): the walker's position after each step
//! as `foxglove.PoseInFrame` on [`TRACK_POSITION_TOPIC`] (orientation: the walking heading
//! about down), the heading filter's attitude at that position on [`TRACK_ATTITUDE_TOPIC`], and
//! the whole track once at its end as `foxglove.PosesInFrame` on [`TRACK_TOPIC`] (the 3D panel
//! draws it as a line).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use magyq_geometry::Quat;
use mcap::records::{MessageHeader, Metadata};
use serde_json::json;

use super::file::{Mcap, POSE_SCHEMA, meta, open_temporary};
use crate::error::IoError;
use crate::publish::Staged;

/// Position after each step (`foxglove.PoseInFrame`).
pub const TRACK_POSITION_TOPIC: &str = "/magyq/pdr/position";
/// The heading filter's attitude at the current track position (`foxglove.PoseInFrame`).
pub const TRACK_ATTITUDE_TOPIC: &str = "/magyq/pdr/attitude";
/// The whole track (`foxglove.PosesInFrame`), one message at the last step.
pub const TRACK_TOPIC: &str = "/magyq/pdr/track";
const POSES_SCHEMA: &str = include_str!("schemas/PosesInFrame.json");

/// Writes a PDR track to a temporary file beside the target; published by
/// [`Self::finish_staged`]. Times are the recording's seconds (must be ≥ 0).
pub struct TrackMcapWriter {
    path: PathBuf,
    mcap: Mcap,
    channels: [u16; 3],
    track: Vec<serde_json::Value>,
    last_ns: u64,
    sequence: u32,
}

fn time(t_ns: u64) -> serde_json::Value {
    json!({ "sec": t_ns / 1_000_000_000, "nsec": t_ns % 1_000_000_000 })
}

fn pose(north: f64, east: f64, q: &Quat) -> serde_json::Value {
    json!({
        "position": { "x": north, "y": east, "z": 0.0 },
        "orientation": { "x": q[1], "y": q[2], "z": q[3], "w": q[0] },
    })
}

impl TrackMcapWriter {
    /// Creates the file's schemas, channels and `magyq.pdr` metadata (`config` = PDR config name).
    pub fn create(path: impl AsRef<Path>, version: &str, config: &str) -> Result<Self, IoError> {
        let path = path.as_ref().to_path_buf();
        let err = |e: mcap::McapError| IoError::Write {
            path: path.clone(),
            source: std::io::Error::other(e),
        };
        let mut w = open_temporary(&path, version, None)?;
        let none = BTreeMap::new();
        let pose_schema = w
            .add_schema("foxglove.PoseInFrame", "jsonschema", POSE_SCHEMA.as_bytes())
            .map_err(err)?;
        let poses_schema = w
            .add_schema("foxglove.PosesInFrame", "jsonschema", POSES_SCHEMA.as_bytes())
            .map_err(err)?;
        let channels = [
            w.add_channel(pose_schema, TRACK_POSITION_TOPIC, "json", &none).map_err(err)?,
            w.add_channel(pose_schema, TRACK_ATTITUDE_TOPIC, "json", &none).map_err(err)?,
            w.add_channel(poses_schema, TRACK_TOPIC, "json", &none).map_err(err)?,
        ];
        let metadata = meta(&[("magyq", version), ("config", config), ("frame", "ned")]);
        w.write_metadata(&Metadata { name: "magyq.pdr".into(), metadata }).map_err(err)?;
        Ok(Self { path, mcap: w, channels, track: Vec::new(), last_ns: 0, sequence: 0 })
    }

    fn stamp(&self, t_s: f64) -> Result<u64, IoError> {
        let ns = (t_s * 1e9).round();
        if !(ns.is_finite() && (0.0..1.8e19).contains(&ns)) {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!("time {t_s} s cannot be an MCAP time (it must be ≥ 0)"),
            });
        }
        Ok(ns as u64)
    }

    /// The position after a step at `t_s`: (north, east) m, walking heading ψ (rad, about down).
    /// A step without a position (no heading) is skipped.
    pub fn step(
        &mut self,
        t_s: f64,
        north: f64,
        east: f64,
        heading_rad: f64,
    ) -> Result<(), IoError> {
        if !(north.is_finite() && east.is_finite() && heading_rad.is_finite()) {
            return Ok(());
        }
        let t = self.stamp(t_s)?;
        let (s, c) = (0.5 * heading_rad).sin_cos();
        let p = pose(north, east, &Quat::new(c, 0.0, 0.0, s));
        let msg = json!({ "timestamp": time(t), "frame_id": "ned", "pose": p.clone() });
        self.track.push(p);
        self.send(0, t, &msg)
    }

    /// The heading filter's `q_nav_from_body` (NED) at `t_s`, drawn at the track's (north, east).
    pub fn attitude(&mut self, t_s: f64, north: f64, east: f64, q: &Quat) -> Result<(), IoError> {
        if !(north.is_finite() && east.is_finite() && q.iter().all(|v| v.is_finite())) {
            return Ok(());
        }
        let t = self.stamp(t_s)?;
        let msg = json!({ "timestamp": time(t), "frame_id": "ned", "pose": pose(north, east, q) });
        self.send(1, t, &msg)
    }

    fn send(&mut self, k: usize, t: u64, msg: &serde_json::Value) -> Result<(), IoError> {
        let body = serde_json::to_vec(msg)
            .map_err(|e| IoError::Write { path: self.path.clone(), source: e.into() })?;
        let header = MessageHeader {
            channel_id: self.channels[k],
            sequence: self.sequence,
            log_time: t,
            publish_time: t,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.last_ns = self.last_ns.max(t);
        self.mcap.write_to_known_channel(&header, &body).map_err(|e| IoError::Write {
            path: self.path.clone(),
            source: std::io::Error::other(e),
        })
    }

    /// Writes the whole track, finishes and syncs the file.
    pub fn finish_staged(mut self) -> Result<Staged, IoError> {
        let t = self.last_ns;
        let poses = std::mem::take(&mut self.track);
        let msg = json!({ "timestamp": time(t), "frame_id": "ned", "poses": poses });
        self.send(2, t, &msg)?;
        let Self { path, mut mcap, .. } = self;
        let err = |source| IoError::Write { path: path.clone(), source };
        mcap.finish().map_err(|e| err(std::io::Error::other(e)))?;
        let tmp = mcap.into_inner().into_inner().map_err(|e| err(e.into_error()))?;
        Staged::from_temp(tmp, &path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap_in::inventory;

    #[test]
    fn a_track_reads_back_with_its_three_channels() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("t.mcap");
        let mut w = TrackMcapWriter::create(&path, "test", "cfg")?;
        w.attitude(0.5, 0.0, 0.0, &Quat::new(1.0, 0.0, 0.0, 0.0))?;
        w.step(1.0, 0.7, 0.0, 0.0)?;
        w.step(1.5, 0.7, 0.7, std::f64::consts::FRAC_PI_2)?;
        w.step(2.0, f64::NAN, f64::NAN, f64::NAN)?;
        assert!(w.step(-1.0, 0.0, 0.0, 0.0).is_err());
        w.finish_staged()?.publish()?;
        let inv = inventory(&path)?;
        let count = |t: &str| inv.channel(t).map(|c| c.messages);
        assert_eq!(count(TRACK_POSITION_TOPIC), Some(2));
        assert_eq!(count(TRACK_ATTITUDE_TOPIC), Some(1));
        assert_eq!(count(TRACK_TOPIC), Some(1));
        let track: serde_json::Value = serde_json::from_slice(
            inv.channel(TRACK_TOPIC).and_then(|c| c.first_message.as_deref()).ok_or("track")?,
        )?;
        assert_eq!(track["poses"].as_array().map(Vec::len), Some(2));
        assert_eq!(track["poses"][1]["position"]["y"], 0.7);
        assert_eq!(
            inv.metadata("magyq.pdr").and_then(|m| m.get("config")).map(String::as_str),
            Some("cfg")
        );
        Ok(())
    }
}
