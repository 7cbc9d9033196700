//! [`Recording`]: one input of a comparison, read from a file or handed over in memory.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use magyq_io::{InputSpec, IoError, Record, RecordSource, ScoreMask, open_input_with};
use magyq_sensors::{Sensor, SensorSet};
use nalgebra::Vector3;

use crate::EvalError;

/// Where a recording's records come from.
#[derive(Debug, Clone)]
pub enum RecordingSource {
    /// A file any [`open_input`] layout reads.
    File(PathBuf),
    /// Records already in memory (a simulated walk, a test fixture), with a description.
    Memory {
        /// One line saying what this is.
        description: String,
        /// The records, in time order.
        records: Arc<Vec<Record>>,
    },
}

/// One input of a comparison: a name for tables, its records, and optional corrections.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Row name in tables and key in JSON (a file's stem without `.csv.gz`).
    pub name: String,
    /// Where the records come from.
    pub source: RecordingSource,
    /// A gyroscope bias (rad/s, body frame) subtracted from every gyro reading before the
    /// filters see it (a dataset's calibration, e.g. tyrex iOS trials); `None` for none.
    pub gyro_bias_rad_s: Option<Vector3<f64>>,
}

/// Records of a loaded recording, with its description.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// What was read.
    pub description: String,
    /// The records.
    pub records: Arc<Vec<Record>>,
    /// The sensors the input's mapping delivers (for records in memory: those present);
    /// `None` when the source could not tell.
    pub sensors: Option<SensorSet>,
    /// Which samples with truth the metrics count (every one for records in memory).
    pub score_mask: ScoreMask,
}

impl Recording {
    /// A recording read from `path`, named after the file.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        let path = path.into();
        Self {
            name: recording_name(&path),
            source: RecordingSource::File(path),
            gyro_bias_rad_s: None,
        }
    }

    /// A recording handed over in memory (e.g. from a simulator).
    pub fn memory(
        name: impl Into<String>,
        description: impl Into<String>,
        records: Vec<Record>,
    ) -> Self {
        Self {
            name: name.into(),
            source: RecordingSource::Memory {
                description: description.into(),
                records: Arc::new(records),
            },
            gyro_bias_rad_s: None,
        }
    }

    /// Reads all records with `spec` (a config's `[input]`; files only) and applies the gyro
    /// correction.
    pub fn load(&self, spec: &InputSpec) -> Result<Loaded, IoError> {
        let (description, records, sensors, score_mask) = match &self.source {
            RecordingSource::File(path) => {
                let mut src = open_input_with(path, spec)?;
                let records = src.by_ref().collect::<Result<Vec<Record>, IoError>>()?;
                (src.describe(), Arc::new(records), src.sensors(), src.score_mask())
            }
            RecordingSource::Memory { description, records } => (
                description.clone(),
                Arc::clone(records),
                Some(present_sensors(records)),
                ScoreMask::AllWithTruth,
            ),
        };
        let Some(bias) = self.gyro_bias_rad_s else {
            return Ok(Loaded { description, records, sensors, score_mask });
        };
        let mut corrected = (*records).clone();
        for r in &mut corrected {
            if let Some(g) = r.sample.gyro_b.as_mut() {
                *g -= bias;
            }
        }
        let description = format!(
            "{description}; gyro bias ({:.5}, {:.5}, {:.5}) rad/s subtracted",
            bias[0], bias[1], bias[2]
        );
        Ok(Loaded { description, records: Arc::new(corrected), sensors, score_mask })
    }
}

/// The sensors with a reading in at least one record.
fn present_sensors(records: &[Record]) -> SensorSet {
    records.iter().fold(SensorSet::NONE, |s, r| {
        s.with(Sensor::Gyroscope, r.sample.gyro_b.is_some())
            .with(Sensor::Accelerometer, r.sample.acc_b.is_some())
            .with(Sensor::Magnetometer, r.sample.mag_b_ut.is_some())
    })
}

/// The table name of a recording file: its file name without `.gz`, `.csv`, `.mcap`.
pub fn recording_name(path: &Path) -> String {
    let name = path
        .file_name()
        .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    let mut s = name.as_str();
    for ext in [".gz", ".csv", ".mcap"] {
        if let Some(stripped) = s.strip_suffix(ext) {
            s = stripped;
        }
    }
    s.to_owned()
}

/// True for the file names a recording folder is scanned for.
pub fn is_recording_file(path: &Path) -> bool {
    let name =
        path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    [".csv", ".csv.gz", ".mcap"].iter().any(|e| name.ends_with(e))
}

/// Recordings from files and folders: a file is taken as given, a folder contributes its
/// `*.csv`, `*.csv.gz` and `*.mcap` files (not recursively), each folder sorted by name.
pub fn collect_recordings(inputs: &[PathBuf]) -> Result<Vec<Recording>, EvalError> {
    let mut out = Vec::new();
    for input in inputs {
        let meta = std::fs::metadata(input)
            .map_err(|e| EvalError::Read { path: input.clone(), reason: e.to_string() })?;
        if !meta.is_dir() {
            out.push(Recording::file(input.clone()));
            continue;
        }
        let read =
            |e: std::io::Error| EvalError::Read { path: input.clone(), reason: e.to_string() };
        let mut files = Vec::new();
        for entry in std::fs::read_dir(input).map_err(read)? {
            let path = entry.map_err(read)?.path();
            if path.is_file() && is_recording_file(&path) {
                files.push(path);
            }
        }
        if files.is_empty() {
            return Err(EvalError::Empty(format!(
                "{}: no recordings (*.csv, *.csv.gz, *.mcap) in this folder",
                input.display()
            )));
        }
        files.sort();
        out.extend(files.into_iter().map(Recording::file));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_drop_the_extensions() {
        assert_eq!(recording_name(Path::new("a/01_x.csv.gz")), "01_x");
        assert_eq!(recording_name(Path::new("b.mcap")), "b");
        assert_eq!(recording_name(Path::new("c.csv")), "c");
        assert!(is_recording_file(Path::new("x/A.CSV.GZ")));
        assert!(!is_recording_file(Path::new("trials.json")));
    }
}
