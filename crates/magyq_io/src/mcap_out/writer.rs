//! [`EstimateMcapWriter`]: one filter's estimates, diagnostics and the reference as an MCAP
//! file Foxglove can show.

use std::collections::BTreeMap;
use std::path::Path;

use magyq_geometry::Quat;

use super::file::{FilterTopics, McapFile, meta};
use crate::error::IoError;
use crate::publish::Staged;
use crate::record::Record;

/// What the output states about the run: the header every estimate output takes (the frame is
/// also the Foxglove parent frame id).
pub type McapOutputHeader<'a> = crate::output::OutputHeader<'a>;

/// Writer of the single-filter MCAP output (JSON channels, zstd chunks), through a temporary
/// file renamed onto the target by [`Self::finish`]; dropping it without `finish` leaves the
/// target as it was.
///
/// Channels: [`super::POSE_TOPIC`] and [`super::TF_TOPIC`] (child frame `body`) once the filter
/// has an estimate, [`super::DIAGNOSTICS_TOPIC`] at every sample, [`super::TRUTH_TOPIC`] /
/// [`super::TRUTH_TF_TOPIC`] where the input has a reference (turned into the estimate's
/// frame). Metadata `magyq` (filter, frame, input, diagnostic names), `magyq.versions`,
/// `magyq.config` (the TOML) and, at the end, `magyq.summary`. Times are the samples' stamps; a
/// recording whose first stamp is negative is shifted to start at 0 (the offset is in
/// `magyq.summary`). Several filters in one file: [`super::RecordingMcapWriter`].
pub struct EstimateMcapWriter {
    file: McapFile,
}

impl EstimateMcapWriter {
    /// Creates the temporary file and writes schemas, channels and the run metadata.
    pub fn create(path: impl AsRef<Path>, h: &McapOutputHeader<'_>) -> Result<Self, IoError> {
        let mut file = McapFile::create(path.as_ref(), h.version, h.frame)?;
        file.add_stream(h.filter, FilterTopics::single(), h.frame, h.diagnostic_names)?;
        let names = serde_json::to_string(h.diagnostic_names).unwrap_or_default();
        let frame = h.frame.to_string();
        let run = meta(&[
            ("filter", h.filter),
            ("frame", &frame),
            ("input", h.input),
            ("diagnostic_names", &names),
            ("quaternion", "q_nav_from_body, Hamilton; Foxglove fields x, y, z, w"),
        ]);
        file.write_metadata("magyq", run)?;
        if let Some(cfg) = h.config_toml {
            file.write_metadata("magyq.config", meta(&[("toml", cfg)]))?;
        }
        Ok(Self { file })
    }

    /// Writes the messages of one sample: estimate (if any), diagnostics, truth (if any).
    pub fn write(
        &mut self,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        self.file.write(0, record, q, diagnostics)
    }

    /// Messages written so far: estimates, diagnostics, truth poses.
    pub fn message_counts(&self) -> (u64, u64, u64) {
        let (e, s) = self.file.streams.first().map_or((0, 0), |s| (s.estimates, s.samples));
        (e, s, self.file.truth_samples)
    }

    /// Writes `summary` as metadata `magyq.summary`, finishes the file and renames it onto the
    /// target.
    pub fn finish(self, summary: &[(String, String)]) -> Result<(), IoError> {
        self.finish_staged(summary)?.publish()
    }

    /// Writes `summary` as metadata `magyq.summary` and finishes the file; the returned
    /// [`Staged`] output is renamed onto the target when published (see [`crate::publish`]).
    pub fn finish_staged(mut self, summary: &[(String, String)]) -> Result<Staged, IoError> {
        let (estimates, samples, truth) = self.message_counts();
        let mut m: BTreeMap<String, String> = summary.iter().cloned().collect();
        m.insert("time_offset_ns".into(), self.file.offset_ns().to_string());
        m.insert("estimates".into(), estimates.to_string());
        m.insert("samples".into(), samples.to_string());
        m.insert("truth_samples".into(), truth.to_string());
        self.file.write_metadata("magyq.summary", m)?;
        self.file.finish_staged()
    }
}
