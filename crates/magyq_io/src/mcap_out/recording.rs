//! [`RecordingMcapWriter`]: the estimates of several filters on one recording in one MCAP
//! file, each filter under its own topic prefix, the reference once.

use std::collections::BTreeMap;
use std::path::Path;

use magyq_geometry::{Frame, Quat};

use super::file::{FilterTopics, McapFile, meta};
use super::json;
use crate::error::IoError;
use crate::publish::Staged;
use crate::record::Record;

/// What the file states about the recording.
#[derive(Debug, Clone, Copy)]
pub struct McapRecordingHeader<'a> {
    /// magyq version.
    pub version: &'a str,
    /// Description of the input.
    pub input: &'a str,
    /// Navigation frame the reference is written in (the display frame in Foxglove).
    pub frame: Frame,
}

/// One filter of the file.
#[derive(Debug, Clone, Copy)]
pub struct McapFilterHeader<'a> {
    /// Filter (config) name; its topic key is this name with characters other than
    /// `[A-Za-z0-9_]` turned into `_`, made unique in the file.
    pub filter: &'a str,
    /// Navigation frame of its estimates.
    pub frame: Frame,
    /// `Filter::diagnostic_names`, one per diagnostics value.
    pub diagnostic_names: &'a [String],
    /// The effective config as TOML.
    pub config_toml: Option<&'a str>,
}

/// Handle of one filter in a [`RecordingMcapWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilterId(usize);

/// Writer of an MCAP file with the estimates of several filters on one recording (JSON
/// channels, zstd chunks), through a temporary file renamed onto the target by
/// [`Self::finish`]; dropped without `finish`, the target stays as it was.
///
/// Per filter with topic key `k` ([`FilterTopics::per_filter`]): `/magyq/k/pose`
/// (`foxglove.PoseInFrame`), `/magyq/k/tf` (`foxglove.FrameTransform` nav frame → `body_k`),
/// `/magyq/k/diagnostics` (`magyq.Diagnostics`); once per file: [`super::TRUTH_TOPIC`] /
/// [`super::TRUTH_TF_TOPIC`] (`body_truth`) in the header's frame, and [`super::FRAMES_TOPIC`]
/// when a filter uses another navigation frame. Metadata: `magyq` (input, frame),
/// `magyq.versions`, per filter `magyq.filter.k` (name, frame, topics, diagnostic names),
/// `magyq.config.k` and `magyq.summary.k` (its summary and counts; `complete = false` when the
/// run did not reach [`Self::finish_filter`]), and at the end `magyq.summary` (time offset,
/// reference samples, the filter keys, which completed). Messages of different filters may interleave out of time
/// order (allowed by MCAP; readers order by the index).
pub struct RecordingMcapWriter {
    file: McapFile,
    keys: Vec<String>,
}

impl RecordingMcapWriter {
    /// Creates the temporary file and writes the schemas and the file metadata.
    pub fn create(path: impl AsRef<Path>, h: &McapRecordingHeader<'_>) -> Result<Self, IoError> {
        let mut file = McapFile::create(path.as_ref(), h.version, h.frame)?;
        let frame = h.frame.to_string();
        let run = meta(&[
            ("layout", "per_filter"),
            ("frame", &frame),
            ("input", h.input),
            ("quaternion", "q_nav_from_body, Hamilton; Foxglove fields x, y, z, w"),
        ]);
        file.write_metadata("magyq", run)?;
        Ok(Self { file, keys: Vec::new() })
    }

    /// Adds a filter: its channels and its `magyq.filter.<key>` / `magyq.config.<key>` metadata.
    pub fn add_filter(&mut self, h: &McapFilterHeader<'_>) -> Result<FilterId, IoError> {
        let key = json::unique_key(h.filter, &self.keys);
        let topics = FilterTopics::per_filter(&key);
        let s = self.file.add_stream(h.filter, topics.clone(), h.frame, h.diagnostic_names)?;
        let names = serde_json::to_string(h.diagnostic_names).unwrap_or_default();
        let frame = h.frame.to_string();
        let m = meta(&[
            ("filter", h.filter),
            ("frame", &frame),
            ("pose_topic", &topics.pose),
            ("tf_topic", &topics.tf),
            ("diagnostics_topic", &topics.diagnostics),
            ("child_frame_id", &topics.child_frame_id),
            ("diagnostic_names", &names),
        ]);
        self.file.write_metadata(&format!("magyq.filter.{key}"), m)?;
        if let Some(cfg) = h.config_toml {
            self.file.write_metadata(&format!("magyq.config.{key}"), meta(&[("toml", cfg)]))?;
        }
        self.keys.push(key);
        Ok(FilterId(s))
    }

    /// The topics of filter `id`.
    pub fn topics(&self, id: FilterId) -> Option<&FilterTopics> {
        self.file.streams.get(id.0).map(|s| &s.topics)
    }

    /// Writes one sample of filter `id`: estimate (if any), diagnostics, and the reference if
    /// no filter has written it for this record index yet.
    pub fn write(
        &mut self,
        id: FilterId,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        self.file.write(id.0, record, q, diagnostics)
    }

    /// Messages written for filter `id` so far: estimates and diagnostics.
    pub fn message_counts(&self, id: FilterId) -> Option<(u64, u64)> {
        self.file.streams.get(id.0).map(|s| (s.estimates, s.samples))
    }

    /// Reference poses written so far.
    pub fn truth_samples(&self) -> u64 {
        self.file.truth_samples
    }

    /// Marks filter `id`'s run complete and writes `summary` as `magyq.summary.<key>`.
    pub fn finish_filter(
        &mut self,
        id: FilterId,
        summary: &[(String, String)],
    ) -> Result<(), IoError> {
        let path = self.file.path().to_path_buf();
        let (Some(stream), Some(key)) = (self.file.streams.get_mut(id.0), self.keys.get(id.0))
        else {
            return Err(IoError::InvalidOutput { path, reason: format!("no filter {id:?}") });
        };
        if stream.complete {
            return Err(IoError::InvalidOutput {
                path,
                reason: format!("filter {} finished twice", stream.name),
            });
        }
        stream.complete = true;
        let name = format!("magyq.summary.{key}");
        let m = filter_summary(stream.estimates, stream.samples, true, summary);
        self.file.write_metadata(&name, m)
    }

    /// Writes `magyq.summary` (and `magyq.summary.<key>` with `complete = false` for every
    /// filter not finished), finishes the file and renames it onto the target.
    pub fn finish(self) -> Result<(), IoError> {
        self.finish_staged()?.publish()
    }

    /// As [`Self::finish`], but the returned [`Staged`] output is renamed onto the target only
    /// when published (see [`crate::publish`]).
    pub fn finish_staged(mut self) -> Result<Staged, IoError> {
        let mut complete = Vec::new();
        let mut incomplete = Vec::new();
        let mut pending = Vec::new();
        for (s, key) in self.file.streams.iter().zip(&self.keys) {
            if s.complete {
                complete.push(key.clone());
            } else {
                incomplete.push(key.clone());
                let m = filter_summary(s.estimates, s.samples, false, &[]);
                pending.push((format!("magyq.summary.{key}"), m));
            }
        }
        for (name, m) in pending {
            self.file.write_metadata(&name, m)?;
        }
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_default();
        let offset = self.file.offset_ns().to_string();
        let truth = self.file.truth_samples.to_string();
        let m = meta(&[
            ("time_offset_ns", &offset),
            ("truth_samples", &truth),
            ("filters", &list(&self.keys)),
            ("complete", &list(&complete)),
            ("incomplete", &list(&incomplete)),
        ]);
        self.file.write_metadata("magyq.summary", m)?;
        self.file.finish_staged()
    }
}

fn filter_summary(
    estimates: u64,
    samples: u64,
    complete: bool,
    summary: &[(String, String)],
) -> BTreeMap<String, String> {
    let mut m: BTreeMap<String, String> = summary.iter().cloned().collect();
    m.insert("estimates".into(), estimates.to_string());
    m.insert("samples".into(), samples.to_string());
    m.insert("complete".into(), complete.to_string());
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap_in::inventory;
    use crate::mcap_out::{FRAMES_TOPIC, TRUTH_TF_TOPIC, TRUTH_TOPIC};
    use crate::record::Truth;
    use magyq_geometry::{convert_q_nav_from_body, quat};
    use magyq_sensors::ImuSample;

    type TestResult = Result<(), Box<dyn std::error::Error>>;

    fn record(i: u64) -> Record {
        let truth = Truth {
            q_nav_from_body: (!i.is_multiple_of(4)).then(|| quat(1.0, 0.0, 0.0, 0.0)),
            frame: Frame::Ned,
            scored: true,
        };
        Record {
            index: i,
            sample: ImuSample { t_ns: i as i64 * 10_000_000 - 20_000_000, ..ImuSample::default() },
            truth: Some(truth),
        }
    }

    #[test]
    fn filters_get_their_own_topics_and_the_reference_is_written_once() -> TestResult {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("rec.mcap");
        let h = McapRecordingHeader { version: "0.1.0", input: "trial", frame: Frame::Ned };
        let mut w = RecordingMcapWriter::create(&path, &h)?;
        let names_a = vec!["det.mag".to_owned()];
        let names_b = vec!["x".to_owned(), "y".to_owned()];
        let a = w.add_filter(&McapFilterHeader {
            filter: "magyq",
            frame: Frame::Ned,
            diagnostic_names: &names_a,
            config_toml: Some("name = \"magyq\""),
        })?;
        let b = w.add_filter(&McapFilterHeader {
            filter: "my gyint",
            frame: Frame::Enu,
            diagnostic_names: &names_b,
            config_toml: None,
        })?;
        let c = w.add_filter(&McapFilterHeader {
            filter: "magyq",
            frame: Frame::Ned,
            diagnostic_names: &[],
            config_toml: None,
        })?;
        assert_eq!(w.topics(a).map(|t| t.pose.as_str()), Some("/magyq/magyq/pose"));
        assert_eq!(w.topics(b).map(|t| t.child_frame_id.as_str()), Some("body_my_gyint"));
        assert_eq!(w.topics(c).map(|t| t.tf.as_str()), Some("/magyq/magyq_2/tf"));
        let q = quat(0.5, 0.5, 0.5, 0.5);
        // interleaved like parallel runs: b is ahead of a; c stops after 10 samples
        for i in 0..40 {
            w.write(b, &record(i), (i >= 5).then_some(&q), &[1.0, 2.0])?;
            if i >= 10 {
                w.write(a, &record(i - 10), Some(&q), &[0.5])?;
            }
            if i < 10 {
                w.write(c, &record(i), None, &[])?;
            }
        }
        for i in 30..40 {
            w.write(a, &record(i), Some(&q), &[0.5])?;
        }
        let wrong = w.write(a, &record(41), None, &[]).err();
        assert!(matches!(wrong, Some(IoError::InvalidOutput { .. })), "{wrong:?}");
        assert_eq!(w.message_counts(a), Some((40, 40)));
        assert_eq!(w.message_counts(b), Some((35, 40)));
        assert_eq!(w.truth_samples(), 30, "40 records, every 4th without reference");
        w.finish_filter(a, &[("rows".to_owned(), "40".to_owned())])?;
        w.finish_filter(b, &[])?;
        assert!(w.finish_filter(b, &[]).is_err(), "finished twice");
        w.finish()?;

        let inv = inventory(&path)?;
        let count = |t: &str| inv.channel(t).map(|c| c.messages);
        assert_eq!(count("/magyq/magyq/pose"), Some(40));
        assert_eq!(count("/magyq/magyq/diagnostics"), Some(40));
        assert_eq!(count("/magyq/my_gyint/tf"), Some(35));
        assert_eq!(count("/magyq/magyq_2/diagnostics"), Some(10));
        assert_eq!(count("/magyq/magyq_2/pose"), Some(0));
        assert_eq!((count(TRUTH_TOPIC), count(TRUTH_TF_TOPIC)), (Some(30), Some(30)));
        assert_eq!(count(FRAMES_TOPIC), Some(1), "one link ned → enu");
        assert_eq!(
            inv.channel("/magyq/my_gyint/pose").map(|c| c.schema_name.as_str()),
            Some("foxglove.PoseInFrame")
        );
        // the ENU filter's pose is in its own frame, its transform names its own child
        let tf: serde_json::Value = serde_json::from_slice(
            inv.channel("/magyq/my_gyint/tf")
                .and_then(|c| c.first_message.as_deref())
                .ok_or("tf")?,
        )?;
        assert_eq!(
            (tf["parent_frame_id"].as_str(), tf["child_frame_id"].as_str()),
            (Some("enu"), Some("body_my_gyint"))
        );
        let link: serde_json::Value = serde_json::from_slice(
            inv.channel(FRAMES_TOPIC).and_then(|c| c.first_message.as_deref()).ok_or("link")?,
        )?;
        let expect = convert_q_nav_from_body(&magyq_geometry::identity(), Frame::Enu, Frame::Ned);
        assert_eq!(
            (link["parent_frame_id"].as_str(), link["child_frame_id"].as_str()),
            (Some("ned"), Some("enu"))
        );
        assert!((link["rotation"]["w"].as_f64().ok_or("w")? - expect[0]).abs() < 1e-12);
        // metadata per filter; the unfinished one is marked incomplete
        let md = |n: &str| inv.metadata(n).ok_or(format!("no metadata {n}"));
        assert_eq!(md("magyq.filter.my_gyint")?["filter"], "my gyint");
        assert_eq!(md("magyq.filter.magyq")?["diagnostics_topic"], "/magyq/magyq/diagnostics");
        assert_eq!(md("magyq.config.magyq")?["toml"], "name = \"magyq\"");
        assert_eq!(md("magyq.summary.magyq")?["rows"], "40");
        assert_eq!(md("magyq.summary.magyq")?["complete"], "true");
        assert_eq!(md("magyq.summary.magyq_2")?["complete"], "false");
        let summary = md("magyq.summary")?;
        assert_eq!(summary["time_offset_ns"], "20000000");
        assert_eq!(summary["incomplete"], "[\"magyq_2\"]");
        assert_eq!(summary["truth_samples"], "30");
        Ok(())
    }

    #[test]
    fn a_dropped_writer_leaves_no_file() -> TestResult {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("rec.mcap");
        {
            let h = McapRecordingHeader { version: "0.1.0", input: "trial", frame: Frame::Ned };
            let mut w = RecordingMcapWriter::create(&path, &h)?;
            let a = w.add_filter(&McapFilterHeader {
                filter: "a",
                frame: Frame::Ned,
                diagnostic_names: &[],
                config_toml: None,
            })?;
            w.write(a, &record(0), None, &[])?;
            assert!(w.write(FilterId(7), &record(1), None, &[]).is_err(), "unknown filter");
        }
        assert_eq!(std::fs::read_dir(dir.path())?.count(), 0, "no file, no temporary file");
        Ok(())
    }
}
