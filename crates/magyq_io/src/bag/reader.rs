//! [`BagReader`]: the MCAP files of a bag folder, one after the other, as one recording.

use std::path::{Path, PathBuf};

use magyq_sensors::SensorSet;

use super::folder::bag_files;
use crate::error::IoError;
use crate::input_spec::InputSpec;
use crate::mcap_in::McapReader;
use crate::record::Record;
use crate::stats::ReaderStats;

/// Streams the MCAP files of a ROS 2 bag folder in order ([`bag_files`]) as one recording:
/// sample indices run on across files, and each file must start after the previous one ended.
/// Every file's topic mapping is checked at [`Self::open`]; one file is open at a time.
pub struct BagReader {
    folder: PathBuf,
    files: Vec<PathBuf>,
    spec: InputSpec,
    /// Index in `files` of the file being read.
    at: usize,
    current: Option<McapReader>,
    /// Counters of the files already read.
    finished: ReaderStats,
    sensors: Option<SensorSet>,
    rows: u64,
    last_t_ns: Option<i64>,
    done: bool,
}

impl BagReader {
    /// Lists the folder's files and opens each (topic checks), keeping the first open.
    pub fn open(folder: &Path, spec: &InputSpec) -> Result<Self, IoError> {
        let files = bag_files(folder)?;
        let mut first = None;
        for f in &files {
            let r = McapReader::open(f, spec)?;
            first.get_or_insert(r);
        }
        let sensors = first.as_ref().and_then(McapReader::sensors);
        Ok(Self {
            folder: folder.to_path_buf(),
            files,
            spec: spec.clone(),
            at: 0,
            current: first,
            finished: ReaderStats::default(),
            sensors,
            rows: 0,
            last_t_ns: None,
            done: false,
        })
    }

    /// The bag folder.
    pub fn path(&self) -> &Path {
        &self.folder
    }

    /// The MCAP files read, in order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// The sensors the mapped topics deliver (as the first file's channels state).
    pub fn sensors(&self) -> Option<SensorSet> {
        self.sensors
    }

    /// Counters over every file so far.
    pub fn stats(&self) -> ReaderStats {
        let mut s = self.finished;
        if let Some(r) = &self.current {
            s.add(&r.stats());
        }
        s
    }

    /// The topics of the file being read.
    pub fn topics(&self) -> [Option<&str>; 2] {
        self.current.as_ref().map_or([None, None], McapReader::topics)
    }

    fn next_record(&mut self) -> Result<Option<Record>, IoError> {
        loop {
            let Some(reader) = self.current.as_mut() else {
                self.at += 1;
                let Some(f) = self.files.get(self.at) else { return Ok(None) };
                self.current = Some(McapReader::open(f, &self.spec)?);
                continue;
            };
            let Some(mut record) = reader.next().transpose()? else {
                self.finished.add(&reader.stats());
                self.current = None;
                continue;
            };
            let t = record.sample.t_ns;
            if let Some(prev) = self.last_t_ns
                && t <= prev
            {
                return Err(IoError::Bag {
                    path: self.files[self.at].clone(),
                    reason: format!(
                        "sample at t = {} s is not after the previous file's last sample at \
                         t = {} s: the bag's files overlap in time or are out of order",
                        t as f64 * 1e-9,
                        prev as f64 * 1e-9
                    ),
                });
            }
            self.last_t_ns = Some(t);
            record.index = self.rows;
            self.rows += 1;
            return Ok(Some(record));
        }
    }
}

impl Iterator for BagReader {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let r = self.next_record().transpose();
        if !matches!(r, Some(Ok(_))) {
            self.done = true;
        }
        r
    }
}
