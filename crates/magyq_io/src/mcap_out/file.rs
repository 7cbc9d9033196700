//! The core both MCAP writers share: one output file, its schemas, the reference channels and
//! one stream of channels per filter.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use magyq_geometry::{Frame, Quat, convert_q_nav_from_body, identity};
use mcap::records::{MessageHeader, Metadata};
use tempfile::NamedTempFile;

use super::json;
use crate::error::IoError;
use crate::publish::{Staged, temp_file_for};
use crate::record::Record;

/// Topic of the estimated orientation as `foxglove.PoseInFrame` (single-filter layout).
pub const POSE_TOPIC: &str = "/magyq/pose";
/// Topic of the estimated orientation as `foxglove.FrameTransform` (single-filter layout).
pub const TF_TOPIC: &str = "/magyq/tf";
/// Topic of the per-sample filter diagnostics, `magyq.Diagnostics` (single-filter layout).
pub const DIAGNOSTICS_TOPIC: &str = "/magyq/diagnostics";
/// Topic of the reference attitude as `foxglove.PoseInFrame` (when the input has one).
pub const TRUTH_TOPIC: &str = "/magyq/truth";
/// Topic of the reference attitude as `foxglove.FrameTransform` (nav frame → `body_truth`).
pub const TRUTH_TF_TOPIC: &str = "/magyq/truth_tf";
/// Topic of the fixed transforms between navigation frames (when filters use different ones).
pub const FRAMES_TOPIC: &str = "/magyq/frames";
/// Child frame id of the reference transform.
pub const TRUTH_CHILD_FRAME: &str = "body_truth";
/// Version of the `mcap` crate this writer was built against.
pub const MCAP_CRATE_VERSION: &str = "0.26";

pub(crate) const POSE_SCHEMA: &str = include_str!("schemas/PoseInFrame.json");
const TF_SCHEMA: &str = include_str!("schemas/FrameTransform.json");

/// Topics and child frame id of one filter's channels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FilterTopics {
    /// The estimate as `foxglove.PoseInFrame`.
    pub pose: String,
    /// The estimate as `foxglove.FrameTransform`, nav frame → [`Self::child_frame_id`].
    pub tf: String,
    /// The per-sample diagnostics, `magyq.Diagnostics`.
    pub diagnostics: String,
    /// Child frame id of the transform.
    pub child_frame_id: String,
}

impl FilterTopics {
    /// The single-filter layout: [`POSE_TOPIC`], [`TF_TOPIC`], [`DIAGNOSTICS_TOPIC`], child `body`.
    pub fn single() -> Self {
        Self {
            pose: POSE_TOPIC.to_owned(),
            tf: TF_TOPIC.to_owned(),
            diagnostics: DIAGNOSTICS_TOPIC.to_owned(),
            child_frame_id: "body".to_owned(),
        }
    }

    /// The layout of one filter among several: `/magyq/<key>/pose`, `/magyq/<key>/tf`,
    /// `/magyq/<key>/diagnostics`, child frame `body_<key>`.
    pub fn per_filter(key: &str) -> Self {
        Self {
            pose: format!("/magyq/{key}/pose"),
            tf: format!("/magyq/{key}/tf"),
            diagnostics: format!("/magyq/{key}/diagnostics"),
            child_frame_id: format!("body_{key}"),
        }
    }
}

pub(super) type Mcap = mcap::Writer<BufWriter<NamedTempFile>>;

/// The channels and counters of one filter.
pub(crate) struct Stream {
    /// Filter name as given.
    pub name: String,
    /// Its topics.
    pub topics: FilterTopics,
    frame_id: String,
    pose: u16,
    tf: u16,
    diag: u16,
    keys: Vec<String>,
    sequence: u32,
    /// Estimates written (pose + tf pairs).
    pub estimates: u64,
    /// Samples written (diagnostics messages).
    pub samples: u64,
    /// Set when the filter's run completed.
    pub complete: bool,
}

/// One MCAP output file, written through a temporary file staged by [`Self::finish_staged`];
/// dropped before, the target stays as it was.
pub(crate) struct McapFile {
    path: PathBuf,
    mcap: Option<Mcap>,
    pose_schema: u16,
    tf_schema: u16,
    truth_frame: Frame,
    truth: Option<(u16, u16)>,
    last_truth_index: Option<u64>,
    /// Reference poses written.
    pub truth_samples: u64,
    frames_channel: Option<u16>,
    linked_frames: Vec<Frame>,
    offset_ns: Option<i64>,
    buf: Vec<u8>,
    /// The filters' streams, in the order they were added.
    pub streams: Vec<Stream>,
}

/// A zstd-compressed MCAP writer on a temporary file beside `path`, naming magyq `version` as
/// its library and with `profile` (e.g. "ros2") when given.
pub(super) fn open_temporary(
    path: &Path,
    version: &str,
    profile: Option<&str>,
) -> Result<Mcap, IoError> {
    let tmp = temp_file_for(path)?;
    let mut options = mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd));
    if let Some(p) = profile {
        options = options.profile(p);
    }
    options
        .library(format!("magyq {version} (mcap crate {MCAP_CRATE_VERSION})"))
        .create(BufWriter::new(tmp))
        .map_err(|e| IoError::Write { path: path.to_path_buf(), source: std::io::Error::other(e) })
}

pub(crate) fn meta(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs.iter().map(|(k, v)| ((*k).to_owned(), (*v).to_owned())).collect()
}

fn finished(path: &Path) -> IoError {
    IoError::InvalidOutput { path: path.to_path_buf(), reason: "writer already finished".into() }
}

impl McapFile {
    /// Creates the temporary file, the Foxglove schemas and the `magyq.versions` metadata;
    /// reference poses are written in `truth_frame`.
    pub fn create(path: &Path, version: &str, truth_frame: Frame) -> Result<Self, IoError> {
        let path = path.to_path_buf();
        let err = |e: mcap::McapError| IoError::Write {
            path: path.clone(),
            source: std::io::Error::other(e),
        };
        let mut w = open_temporary(&path, version, None)?;
        let pose_schema = w
            .add_schema("foxglove.PoseInFrame", "jsonschema", POSE_SCHEMA.as_bytes())
            .map_err(err)?;
        let tf_schema = w
            .add_schema("foxglove.FrameTransform", "jsonschema", TF_SCHEMA.as_bytes())
            .map_err(err)?;
        let versions =
            meta(&[("magyq", version), ("mcap_crate", MCAP_CRATE_VERSION), ("output_format", "1")]);
        w.write_metadata(&Metadata { name: "magyq.versions".into(), metadata: versions })
            .map_err(err)?;
        Ok(Self {
            path,
            mcap: Some(w),
            pose_schema,
            tf_schema,
            truth_frame,
            truth: None,
            last_truth_index: None,
            truth_samples: 0,
            frames_channel: None,
            linked_frames: vec![truth_frame],
            offset_ns: None,
            buf: Vec::with_capacity(4096),
            streams: Vec::new(),
        })
    }

    /// The output path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn error(&self, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> IoError {
        IoError::Write { path: self.path.clone(), source: std::io::Error::other(e) }
    }

    fn writer(&mut self) -> Result<&mut Mcap, IoError> {
        match self.mcap.as_mut() {
            Some(w) => Ok(w),
            None => Err(finished(&self.path)),
        }
    }

    /// Writes a metadata record.
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), IoError> {
        let r = self.writer()?.write_metadata(&Metadata { name: name.to_owned(), metadata });
        r.map_err(|e| self.error(e))
    }

    /// Adds the channels of one filter; returns its stream index. When its frame differs from
    /// the reference frame, a fixed transform between the two goes on [`FRAMES_TOPIC`].
    pub fn add_stream(
        &mut self,
        name: &str,
        topics: FilterTopics,
        frame: Frame,
        diagnostic_names: &[String],
    ) -> Result<usize, IoError> {
        let keys = json::diagnostic_keys(diagnostic_names);
        let diag_schema = json::diagnostics_schema(&keys, diagnostic_names).to_string();
        let (ps, ts) = (self.pose_schema, self.tf_schema);
        let channel_meta = meta(&[("magyq.filter", name)]);
        let w = self.writer()?;
        let ids = (|| {
            let ds = w.add_schema("magyq.Diagnostics", "jsonschema", diag_schema.as_bytes())?;
            Ok::<_, mcap::McapError>((
                w.add_channel(ps, &topics.pose, "json", &channel_meta)?,
                w.add_channel(ts, &topics.tf, "json", &channel_meta)?,
                w.add_channel(ds, &topics.diagnostics, "json", &channel_meta)?,
            ))
        })();
        let (pose, tf, diag) = ids.map_err(|e| self.error(e))?;
        if !self.linked_frames.contains(&frame) {
            self.link_frame(frame)?;
        }
        self.streams.push(Stream {
            name: name.to_owned(),
            topics,
            frame_id: frame.to_string(),
            pose,
            tf,
            diag,
            keys,
            sequence: 0,
            estimates: 0,
            samples: 0,
            complete: false,
        });
        Ok(self.streams.len() - 1)
    }

    /// A fixed `foxglove.FrameTransform` reference frame → `frame` at time 0.
    fn link_frame(&mut self, frame: Frame) -> Result<(), IoError> {
        let channel = match self.frames_channel {
            Some(c) => c,
            None => {
                let ts = self.tf_schema;
                let none = BTreeMap::new();
                let c = self.writer()?.add_channel(ts, FRAMES_TOPIC, "json", &none);
                let c = c.map_err(|e| self.error(e))?;
                self.frames_channel = Some(c);
                c
            }
        };
        // the orientation of `frame`'s axes in the reference frame
        let q = convert_q_nav_from_body(&identity(), frame, self.truth_frame);
        let parent = self.truth_frame.to_string();
        json::frame_transform(&mut self.buf, 0, &parent, &frame.to_string(), &q)
            .map_err(|e| self.error(e))?;
        let seq = self.linked_frames.len() as u32;
        self.send(channel, seq, 0)?;
        self.linked_frames.push(frame);
        Ok(())
    }

    /// The shift added to every stamp (the negated first stamp when it is negative, else 0).
    pub fn offset_ns(&self) -> i64 {
        self.offset_ns.unwrap_or(0)
    }

    /// Writes one sample of stream `s`: estimate (if any), diagnostics, and the reference
    /// unless a stream already wrote it for this record index.
    pub fn write(
        &mut self,
        s: usize,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        let Some(n_keys) = self.streams.get(s).map(|st| st.keys.len()) else {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!("no filter stream {s} in this file"),
            });
        };
        if diagnostics.len() != n_keys {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!(
                    "{}: sample {} has {} diagnostics, the header names {n_keys}",
                    self.streams[s].name,
                    record.index,
                    diagnostics.len(),
                ),
            });
        }
        let t_raw = record.sample.t_ns;
        let offset = *self.offset_ns.get_or_insert(if t_raw < 0 { -t_raw } else { 0 });
        let t_ns =
            u64::try_from(t_raw.saturating_add(offset)).map_err(|_| IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!(
                    "sample {}: time {t_raw} ns precedes the first sample",
                    record.index
                ),
            })?;
        let res = self.write_stream(s, q, diagnostics, t_ns);
        self.streams[s].sequence = self.streams[s].sequence.wrapping_add(1);
        res?;
        self.write_truth(record, t_ns)
    }

    fn write_stream(
        &mut self,
        s: usize,
        q: Option<&Quat>,
        diag: &[f64],
        t_ns: u64,
    ) -> Result<(), IoError> {
        let st = &self.streams[s];
        let (pose, tf, dch, seq) = (st.pose, st.tf, st.diag, st.sequence);
        if let Some(q) = q {
            let st = &self.streams[s];
            json::pose_in_frame(&mut self.buf, t_ns, &st.frame_id, q).map_err(|e| self.error(e))?;
            self.send(pose, seq, t_ns)?;
            let st = &self.streams[s];
            json::frame_transform(&mut self.buf, t_ns, &st.frame_id, &st.topics.child_frame_id, q)
                .map_err(|e| self.error(e))?;
            self.send(tf, seq, t_ns)?;
            self.streams[s].estimates += 1;
        }
        json::diagnostics(&mut self.buf, t_ns, &self.streams[s].keys, diag)
            .map_err(|e| self.error(e))?;
        self.send(dch, seq, t_ns)?;
        self.streams[s].samples += 1;
        Ok(())
    }

    fn write_truth(&mut self, r: &Record, t_ns: u64) -> Result<(), IoError> {
        if self.last_truth_index.is_some_and(|last| r.index <= last) {
            return Ok(());
        }
        let Some((q, from)) = r.truth.and_then(|t| t.q_nav_from_body.map(|q| (q, t.frame))) else {
            return Ok(());
        };
        self.last_truth_index = Some(r.index);
        let q_truth = convert_q_nav_from_body(&q, from, self.truth_frame);
        let (pose, tf) = self.truth_channels()?;
        let frame = self.truth_frame.to_string();
        let seq = self.truth_samples as u32;
        json::pose_in_frame(&mut self.buf, t_ns, &frame, &q_truth).map_err(|e| self.error(e))?;
        self.send(pose, seq, t_ns)?;
        json::frame_transform(&mut self.buf, t_ns, &frame, TRUTH_CHILD_FRAME, &q_truth)
            .map_err(|e| self.error(e))?;
        self.send(tf, seq, t_ns)?;
        self.truth_samples += 1;
        Ok(())
    }

    fn truth_channels(&mut self) -> Result<(u16, u16), IoError> {
        if let Some(c) = self.truth {
            return Ok(c);
        }
        let none = BTreeMap::new();
        let (ps, ts) = (self.pose_schema, self.tf_schema);
        let w = self.writer()?;
        let pose = w.add_channel(ps, TRUTH_TOPIC, "json", &none);
        let tf = w.add_channel(ts, TRUTH_TF_TOPIC, "json", &none);
        let c = (pose.map_err(|e| self.error(e))?, tf.map_err(|e| self.error(e))?);
        self.truth = Some(c);
        Ok(c)
    }

    /// Writes the message in the buffer on `channel`.
    fn send(&mut self, channel: u16, sequence: u32, t_ns: u64) -> Result<(), IoError> {
        let header =
            MessageHeader { channel_id: channel, sequence, log_time: t_ns, publish_time: t_ns };
        let Some(w) = self.mcap.as_mut() else {
            return Err(finished(&self.path));
        };
        let r = w.write_to_known_channel(&header, &self.buf);
        r.map_err(|e| self.error(e))
    }

    /// Finishes the file and syncs it; the [`Staged`] output is renamed onto the target when
    /// published.
    pub fn finish_staged(mut self) -> Result<Staged, IoError> {
        let mut w = self.mcap.take().ok_or_else(|| finished(&self.path))?;
        w.finish().map_err(|e| self.error(e))?;
        let tmp = w
            .into_inner()
            .into_inner()
            .map_err(|e| IoError::Write { path: self.path.clone(), source: e.into_error() })?;
        Staged::from_temp(tmp, &self.path)
    }
}
