//! The demo's estimate files: one MCAP per recording with every filter
//! (`estimates/<recording>.mcap`), or one estimate CSV per run
//! (`estimates/<recording>/<config>.csv`). They are declared before the runs and handed over
//! staged at the end, to be published with the demo's other files; a failed write of any of
//! them fails the demo before anything is published.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use magyq_eval::Recording;
use magyq_eval::compare::{ConfigEntry, RunSink, SinkFactory};
use magyq_filters::{Estimate, Filter};
use magyq_geometry::Frame;
use magyq_io::mcap_out::{FilterId, McapFilterHeader, McapRecordingHeader, RecordingMcapWriter};
use magyq_io::publish::Staged;
use magyq_io::{EstimateSink, IoError, OutputHeader, Record, create_output};

use crate::CliError;
use crate::outputs::Outputs;

/// Format of the estimate files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EstimateFormat {
    /// MCAP for Foxglove: one file per recording, every filter under `/magyq/<config>/…`.
    Mcap,
    /// The estimate CSV contract, one file per run.
    Csv,
    /// No estimate files.
    None,
}

type SharedMcap = Arc<Mutex<RecordingMcapWriter>>;

/// Makes the estimate writers of the demo's runs.
pub(crate) struct EstimateFiles {
    dir: PathBuf,
    format: EstimateFormat,
    min_dt_ns: i64,
    /// Frame of the reference in the MCAP files.
    truth_frame: Frame,
    /// The open MCAP file of each recording.
    mcaps: Mutex<BTreeMap<String, SharedMcap>>,
    /// The finished CSV files and the first write error, shared with the runs' sinks.
    finished: Arc<Mutex<Finished>>,
}

/// What the runs' sinks hand back.
#[derive(Default)]
struct Finished {
    staged: Vec<Staged>,
    /// The first failed write of an estimate file.
    error: Option<String>,
}

impl Finished {
    fn note(shared: &Mutex<Finished>, e: &IoError) {
        if let Ok(mut f) = shared.lock() {
            f.error.get_or_insert_with(|| e.to_string());
        }
    }
}

/// Records a write error of a sink in `shared` and passes it on.
fn noted<T>(shared: &Mutex<Finished>, r: Result<T, IoError>) -> Result<T, IoError> {
    if let Err(e) = &r {
        Finished::note(shared, e);
    }
    r
}

/// Keeps the samples at least `min_dt_ns` after the last kept one.
struct Decimator {
    min_dt_ns: i64,
    last_ns: Option<i64>,
}

impl Decimator {
    fn keep(&mut self, t_ns: i64) -> bool {
        if self.last_ns.is_some_and(|l| t_ns - l < self.min_dt_ns) {
            return false;
        }
        self.last_ns = Some(t_ns);
        true
    }
}

fn poisoned(path: &Path) -> IoError {
    IoError::InvalidOutput {
        path: path.to_path_buf(),
        reason: "another run failed while writing this file".into(),
    }
}

impl EstimateFiles {
    /// The factory, or `None` for [`EstimateFormat::None`]; at most `rate_hz` samples per
    /// second are written (0 = every sample); MCAP references are written in `truth_frame`.
    pub(crate) fn new(
        dir: PathBuf,
        format: EstimateFormat,
        rate_hz: f64,
        truth_frame: Frame,
    ) -> Option<Self> {
        if format == EstimateFormat::None {
            return None;
        }
        let min_dt_ns = if rate_hz > 0.0 { (1e9 / rate_hz).round() as i64 } else { 0 };
        Some(Self {
            dir,
            format,
            min_dt_ns,
            truth_frame,
            mcaps: Mutex::new(BTreeMap::new()),
            finished: Arc::default(),
        })
    }

    /// One line for the demo's summary.
    pub(crate) fn describe(&self, out: &Path) -> String {
        let dir = self.dir.strip_prefix(out).unwrap_or(&self.dir).display().to_string();
        let rate = if self.min_dt_ns > 0 {
            format!(", at most {:.0} samples/s", 1e9 / self.min_dt_ns as f64)
        } else {
            String::new()
        };
        if self.format == EstimateFormat::Mcap {
            format!(
                "{dir}/<recording>.mcap   every filter's estimate (/magyq/<config>/pose, tf, diagnostics) and the reference (/magyq/truth): open in Foxglove{rate}"
            )
        } else {
            format!("{dir}/<recording>/<config>.csv   estimates and diagnostics of every run{rate}")
        }
    }

    fn mcap_path(&self, recording: &str) -> PathBuf {
        self.dir.join(format!("{recording}.mcap"))
    }

    fn csv_path(&self, recording: &str, config: &str) -> PathBuf {
        self.dir.join(recording).join(format!("{config}.csv"))
    }

    /// Creates the folders and declares every estimate file the runs may write.
    pub(crate) fn declare(
        &self,
        outputs: &mut Outputs,
        recordings: &[Recording],
        configs: &[ConfigEntry],
    ) -> Result<(), CliError> {
        Outputs::create_dir(&self.dir)?;
        for r in recordings {
            if self.format == EstimateFormat::Mcap {
                outputs.declare(None, &self.mcap_path(&r.name))?;
                continue;
            }
            Outputs::create_dir(&self.dir.join(&r.name))?;
            for c in configs {
                outputs.declare(None, &self.csv_path(&r.name, &c.name))?;
            }
        }
        Ok(())
    }

    /// The MCAP file of `recording`, created at its first run.
    fn mcap_for(&self, recording: &str, description: &str) -> Result<SharedMcap, IoError> {
        let path = self.mcap_path(recording);
        let mut files = self.mcaps.lock().map_err(|_| poisoned(&path))?;
        if let Some(f) = files.get(recording) {
            return Ok(Arc::clone(f));
        }
        let header = McapRecordingHeader {
            version: env!("CARGO_PKG_VERSION"),
            input: description,
            frame: self.truth_frame,
        };
        let file = Arc::new(Mutex::new(RecordingMcapWriter::create(&path, &header)?));
        files.insert(recording.to_owned(), Arc::clone(&file));
        Ok(file)
    }

    /// Completes the MCAP files (after every run ended) and returns every estimate file,
    /// staged; fails when any estimate file could not be written.
    pub(crate) fn finish(self) -> Result<Vec<Staged>, CliError> {
        let failed = |e: String| CliError::run(anyhow::anyhow!("estimate files: {e}"));
        let shared = Arc::try_unwrap(self.finished)
            .map_err(|_| failed("still in use after the runs".into()))?
            .into_inner()
            .map_err(|_| failed("a run panicked".into()))?;
        if let Some(e) = shared.error {
            return Err(failed(e));
        }
        let files = self.mcaps.into_inner().map_err(|_| failed("a run panicked".into()))?;
        let mut staged = shared.staged;
        for (recording, file) in files {
            let path = self.dir.join(format!("{recording}.mcap"));
            let fail = |what: &str| CliError::run(anyhow::anyhow!("{}: {what}", path.display()));
            let writer = Arc::try_unwrap(file)
                .map_err(|_| fail("still in use after the runs"))?
                .into_inner()
                .map_err(|_| fail("a run panicked while writing"))?;
            staged.push(writer.finish_staged().map_err(CliError::run)?);
        }
        Ok(staged)
    }
}

/// One run's share of its recording's MCAP file.
struct McapSink {
    file: SharedMcap,
    path: PathBuf,
    id: FilterId,
    decimator: Decimator,
    shared: Arc<Mutex<Finished>>,
}

impl McapSink {
    fn lock(&self) -> Result<MutexGuard<'_, RecordingMcapWriter>, IoError> {
        self.file.lock().map_err(|_| poisoned(&self.path))
    }
}

impl RunSink for McapSink {
    fn push(
        &mut self,
        record: &Record,
        estimate: &Estimate,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        if !self.decimator.keep(record.sample.t_ns) {
            return Ok(());
        }
        let q = estimate.q_nav_from_body.as_ref();
        let r = self.lock().and_then(|mut f| f.write(self.id, record, q, diagnostics));
        noted(&self.shared, r)
    }

    fn finish(self: Box<Self>) -> Result<(), IoError> {
        let r = self.lock().and_then(|mut f| f.finish_filter(self.id, &[]));
        noted(&self.shared, r)
    }
}

/// One run's estimate CSV.
struct CsvSink {
    inner: Box<dyn EstimateSink>,
    decimator: Decimator,
    shared: Arc<Mutex<Finished>>,
}

impl RunSink for CsvSink {
    fn push(
        &mut self,
        record: &Record,
        estimate: &Estimate,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        if !self.decimator.keep(record.sample.t_ns) {
            return Ok(());
        }
        let r = self.inner.write(record, estimate.q_nav_from_body.as_ref(), diagnostics);
        noted(&self.shared, r)
    }

    fn finish(self: Box<Self>) -> Result<(), IoError> {
        let staged = noted(&self.shared, self.inner.finish(&[]))?;
        let mut f = self.shared.lock().map_err(|_| poisoned(staged.target()))?;
        f.staged.push(staged);
        Ok(())
    }
}

impl SinkFactory for EstimateFiles {
    fn sink(
        &self,
        recording: &Recording,
        description: &str,
        config: &ConfigEntry,
        filter: &dyn Filter,
    ) -> Result<Box<dyn RunSink>, IoError> {
        noted(&self.finished, self.make_sink(recording, description, config, filter))
    }
}

impl EstimateFiles {
    fn make_sink(
        &self,
        recording: &Recording,
        description: &str,
        config: &ConfigEntry,
        filter: &dyn Filter,
    ) -> Result<Box<dyn RunSink>, IoError> {
        let decimator = Decimator { min_dt_ns: self.min_dt_ns, last_ns: None };
        let shared = Arc::clone(&self.finished);
        if self.format == EstimateFormat::Mcap {
            let file = self.mcap_for(&recording.name, description)?;
            let path = self.mcap_path(&recording.name);
            let header = McapFilterHeader {
                filter: &config.name,
                frame: filter.frame(),
                diagnostic_names: filter.diagnostic_names(),
                config_toml: Some(&config.toml),
            };
            let id = file.lock().map_err(|_| poisoned(&path))?.add_filter(&header)?;
            return Ok(Box::new(McapSink { file, path, id, decimator, shared }));
        }
        let path = self.csv_path(&recording.name, &config.name);
        let header = OutputHeader {
            version: env!("CARGO_PKG_VERSION"),
            filter: &config.name,
            frame: filter.frame(),
            diagnostic_names: filter.diagnostic_names(),
            config_toml: Some(&config.toml),
            input: description,
        };
        let inner = create_output(&path, &header)?;
        Ok(Box::new(CsvSink { inner, decimator, shared }))
    }
}
