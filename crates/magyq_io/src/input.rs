//! [`open_input`]: one entry point for every supported input layout.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use magyq_sensors::SensorSet;

#[cfg(feature = "mcap")]
use crate::bag::{BagReader, SQLITE_MAGIC, sqlite_bag_error};
use crate::broad::{BroadReader, looks_like_broad};
use crate::calibration::Calibrated;
use crate::csv_map::MappedCsvReader;
use crate::error::IoError;
use crate::input_spec::InputSpec;
use crate::layouts::{self, Builtin};
use crate::lines::LineSource;
#[cfg(feature = "mcap")]
use crate::mcap_in::{MCAP_MAGIC, McapReader};
use crate::preamble::read_preamble;
use crate::record::Record;
use crate::score_mask::ScoreMask;
use crate::stats::ReaderStats;
use crate::sync::apply_sync;

/// A stream of records from some input, with a description and running counters.
pub trait RecordSource: Iterator<Item = Result<Record, IoError>> + Send {
    /// One line saying what is being read (layout, file, rate).
    fn describe(&self) -> String;
    /// Counts of rows delivered so far and of missing readings.
    fn stats(&self) -> ReaderStats;
    /// The sensors the input's mapping delivers (columns present, topics mapped and with
    /// messages), for a filter to check its needs before the run; `None` when the source
    /// cannot tell before it is read (an MCAP stream).
    fn sensors(&self) -> Option<SensorSet>;
    /// Nominal sampling rate stated by the source, Hz, if it states one.
    fn nominal_rate_hz(&self) -> Option<f64> {
        None
    }

    /// Which samples with truth the metrics count (summaries name it).
    fn score_mask(&self) -> ScoreMask {
        ScoreMask::AllWithTruth
    }
}

impl RecordSource for BroadReader {
    fn describe(&self) -> String {
        let name = match self.trial_name() {
            Some(t) => format!("trial {t}, "),
            None => String::new(),
        };
        format!(
            "BROAD CSV {} ({name}{} Hz, truth in ENU)",
            self.path().display(),
            self.sampling_rate_hz()
        )
    }

    fn stats(&self) -> ReaderStats {
        BroadReader::stats(self)
    }

    fn sensors(&self) -> Option<SensorSet> {
        Some(SensorSet::ALL)
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        Some(self.sampling_rate_hz())
    }

    fn score_mask(&self) -> ScoreMask {
        ScoreMask::BroadMovement
    }
}

impl RecordSource for MappedCsvReader {
    fn describe(&self) -> String {
        format!("{} {}", self.layout(), self.path().display())
    }

    fn stats(&self) -> ReaderStats {
        MappedCsvReader::stats(self)
    }

    fn sensors(&self) -> Option<SensorSet> {
        Some(MappedCsvReader::sensors(self))
    }

    fn score_mask(&self) -> ScoreMask {
        MappedCsvReader::score_mask(self).clone()
    }
}

#[cfg(feature = "mcap")]
impl RecordSource for BagReader {
    fn describe(&self) -> String {
        let [imu, mag] = self.topics();
        let t = |t: Option<&str>| t.unwrap_or("(not found yet)").to_owned();
        format!(
            "ROS 2 bag {} ({} MCAP files; imu: {}, mag: {})",
            self.path().display(),
            self.files().len(),
            t(imu),
            t(mag)
        )
    }

    fn stats(&self) -> ReaderStats {
        BagReader::stats(self)
    }

    fn sensors(&self) -> Option<SensorSet> {
        BagReader::sensors(self)
    }
}

#[cfg(feature = "mcap")]
impl RecordSource for McapReader {
    fn describe(&self) -> String {
        let [imu, mag] = self.topics();
        let t = |t: Option<&str>| t.unwrap_or("(not found yet)").to_owned();
        format!("MCAP {} (imu: {}, mag: {})", self.path().display(), t(imu), t(mag))
    }

    fn stats(&self) -> ReaderStats {
        McapReader::stats(self)
    }

    fn sensors(&self) -> Option<SensorSet> {
        McapReader::sensors(self)
    }
}

/// Opens `path` with the default [`InputSpec`] (layout sniffing, MCAP topics found by schema).
pub fn open_input(path: &Path) -> Result<Box<dyn RecordSource>, IoError> {
    open_input_with(path, &InputSpec::default())
}

/// Opens `path` and returns a reader for its layout.
///
/// - MCAP (the magic bytes, whatever the name): [`McapReader`] with `spec`'s topics and stamps.
/// - A folder: a ROS 2 bag, its MCAP files in order as one recording ([`BagReader`]).
/// - An sqlite3 bag (`.db3`, or a folder of them): an error saying how to convert it.
/// - CSV (plain, or gzip when the name ends in `.gz`): `spec.csv` when set; otherwise the layout
///   is recognised from the header line: BROAD, tyrex merged CSV, x-io Fusion sample. An
///   unrecognised header is [`IoError::UnknownLayout`].
///
/// `spec.calibration` corrects every reading last ([`Calibrated`]). `spec.sync` applies before: `"imu"` wraps the reader in [`crate::ImuSynced`], `"nearest"` in
/// [`crate::NearestSynced`]; `"auto"` and `"exact"` read the first samples ahead (see
/// [`crate::SyncPolicy`]).
pub fn open_input_with(path: &Path, spec: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    spec.validate().map_err(IoError::InputSpec)?;
    let (source, mcap) = open_layout(path, spec)?;
    let synced = apply_sync(source, spec.sync, mcap, path)?;
    if spec.calibration.is_empty() {
        return Ok(synced);
    }
    Ok(Box::new(Calibrated::new(synced, &spec.calibration)))
}

impl RecordSource for Box<dyn RecordSource> {
    fn describe(&self) -> String {
        (**self).describe()
    }

    fn stats(&self) -> ReaderStats {
        (**self).stats()
    }

    fn sensors(&self) -> Option<SensorSet> {
        (**self).sensors()
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        (**self).nominal_rate_hz()
    }

    fn score_mask(&self) -> ScoreMask {
        (**self).score_mask()
    }
}

/// The reader of `path`'s layout, and whether it reads MCAP.
fn open_layout(path: &Path, spec: &InputSpec) -> Result<(Box<dyn RecordSource>, bool), IoError> {
    if path.is_dir() {
        return Ok((open_bag(path, spec)?, true));
    }
    let magic = file_magic(path)?;
    let named = |ext: &str| path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if named("mcap") || magic.starts_with(MCAP_MAGIC) {
        return Ok((open_mcap(path, spec)?, true));
    }
    #[cfg(feature = "mcap")]
    if named("db3") || magic.starts_with(SQLITE_MAGIC) {
        return Err(sqlite_bag_error(path));
    }
    Ok((open_csv(path, spec)?, false))
}

/// The first bytes of every MCAP file (also recognised without the `mcap` feature, to refuse
/// the file by name).
#[cfg(not(feature = "mcap"))]
const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

#[cfg(feature = "mcap")]
fn open_bag(path: &Path, spec: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    Ok(Box::new(BagReader::open(path, spec)?))
}

#[cfg(feature = "mcap")]
fn open_mcap(path: &Path, spec: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    Ok(Box::new(McapReader::open(path, spec)?))
}

/// Without the `mcap` feature a bag folder is refused naming it.
#[cfg(not(feature = "mcap"))]
fn open_bag(path: &Path, _: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    Err(IoError::FeatureOff {
        path: path.to_path_buf(),
        what: "a ROS 2 bag folder",
        feature: "mcap",
    })
}

/// Without the `mcap` feature an MCAP file is refused naming it.
#[cfg(not(feature = "mcap"))]
fn open_mcap(path: &Path, _: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    Err(IoError::FeatureOff {
        path: path.to_path_buf(),
        what: "an MCAP recording",
        feature: "mcap",
    })
}

/// The reader of a CSV input: `spec.csv`, or the layout its header shows.
fn open_csv(path: &Path, spec: &InputSpec) -> Result<Box<dyn RecordSource>, IoError> {
    if let Some(mapping) = &spec.csv {
        return Ok(Box::new(MappedCsvReader::open(path, mapping)?));
    }
    let mut src = LineSource::open(path)?;
    let mut preamble = read_preamble(&mut src)?;
    // a `sep=;` line: the header is sniffed with its separator read as a comma
    let separator = src.declared_separator().filter(|&c| c != ',');
    let original_header = preamble.header.clone();
    if let Some(sep) = separator {
        preamble.header = preamble.header.replace(sep, ",");
    }
    let comma_only = |layout: &str| {
        let sep = separator.map(|c| c.escape_default().to_string()).unwrap_or_default();
        IoError::Header {
            path: path.to_path_buf(),
            line: preamble.header_line,
            reason: format!(
                "the file declares `sep={sep}`, but the {layout} layout is read comma-separated \
                 only; save it with ',' as separator or map its columns with [input.csv] \
                 delimiter = \"{sep}\""
            ),
        }
    };
    if crate::sim_csv::looks_like_sim_csv(&preamble.header) {
        if separator.is_some() {
            return Err(comma_only("simulator CSV"));
        }
        return Ok(Box::new(crate::sim_csv::SimCsvReader::from_preamble(src, &preamble)?));
    }
    let header = (preamble.header_line, original_header.as_str());
    match layouts::sniff(&preamble.header) {
        Some(Builtin::Tyrex) => {
            let name = layouts::tyrex::trial_name(&preamble.comments).map_or_else(
                || "tyrex merged CSV".to_owned(),
                |t| format!("tyrex merged CSV (trial {t})"),
            );
            let r = MappedCsvReader::after_header(src, &layouts::tyrex::mapping(), header, &name)?;
            return Ok(Box::new(r));
        }
        Some(Builtin::Xio) => {
            let m = layouts::xio::mapping();
            let r = MappedCsvReader::after_header(src, &m, header, "x-io Fusion CSV")?;
            return Ok(Box::new(r));
        }
        None => {}
    }
    if looks_like_broad(&preamble.header) {
        if separator.is_some() {
            return Err(comma_only("BROAD"));
        }
        return Ok(Box::new(BroadReader::from_preamble(src, &preamble)?));
    }
    let header: String = original_header.chars().take(200).collect();
    Err(IoError::UnknownLayout { path: path.to_path_buf(), header })
}

/// The first 16 bytes of the file (fewer if it is shorter).
fn file_magic(path: &Path) -> Result<Vec<u8>, IoError> {
    let f =
        File::open(path).map_err(|source| IoError::Open { path: path.to_path_buf(), source })?;
    let mut magic = Vec::with_capacity(16);
    f.take(16).read_to_end(&mut magic).map_err(|source| IoError::Read {
        path: path.to_path_buf(),
        line: 0,
        source,
    })?;
    Ok(magic)
}
