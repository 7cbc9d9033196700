//! [`SimCsvReader`]: streams the records of a magyq-sim CSV, with the truth.

use std::path::Path;

use magyq_geometry::{Frame, normalize, quat};
use magyq_sensors::ImuSample;
use nalgebra::Vector3;

use super::{SIM_CSV_COLUMNS, SIM_CSV_MARKER, looks_like_sim_csv};
use crate::error::IoError;
use crate::input::RecordSource;
use crate::lines::{Line, LineSource};
use crate::preamble::{Preamble, read_preamble};
use crate::record::{Record, RecordRows, Truth};
use crate::stats::ReaderStats;

const N: usize = SIM_CSV_COLUMNS.len();
/// Longest field text quoted in an error message.
const MAX_QUOTED: usize = 64;

/// The simulator's truth beyond the attitude, for the last record read.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimCsvExtras {
    /// Device position, m (NED, the file's north).
    pub position_m: Vector3<f64>,
    /// Magnetic field at the device, nav frame, µT.
    pub field_nav_ut: Vector3<f64>,
    /// A heel strike since the previous sample.
    pub step: bool,
    /// Scenario phase index.
    pub phase: u32,
}

/// Streaming reader of a magyq-sim CSV (plain or `.gz`).
///
/// Policy: a triad with a non-finite component becomes `None` (counted in [`ReaderStats`]); a
/// truth quaternion that cannot be normalised becomes `None` (counted). A malformed number,
/// wrong field count, time that does not increase, `step` not 0/1 or `phase` not a
/// non-negative integer is an error naming file, line and column; the iterator then ends.
pub struct SimCsvReader {
    src: LineSource,
    rate_hz: Option<f64>,
    scenario: Option<String>,
    values: [f64; N],
    prev_t: Option<(i64, f64)>,
    extras: SimCsvExtras,
    stats: ReaderStats,
    done: bool,
}

impl SimCsvReader {
    /// Opens a magyq-sim CSV and checks its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let mut src = LineSource::open(path.as_ref())?;
        let preamble = read_preamble(&mut src)?;
        Self::from_preamble(src, &preamble)
    }

    /// Continues after an already read preamble (layout sniffing).
    pub(crate) fn from_preamble(src: LineSource, pre: &Preamble) -> Result<Self, IoError> {
        if !looks_like_sim_csv(&pre.header) {
            return Err(IoError::Header {
                path: src.path().to_path_buf(),
                line: pre.header_line,
                reason: format!("expected the magyq-sim columns {}", SIM_CSV_COLUMNS.join(",")),
            });
        }
        let mut rate_hz = None;
        let mut scenario = None;
        for (_, c) in &pre.comments {
            let Some(rest) = c.trim().strip_prefix(SIM_CSV_MARKER) else { continue };
            for item in rest.split(';') {
                match item.trim().split_once('=') {
                    Some(("rate_hz", v)) => {
                        rate_hz = v.trim().parse::<f64>().ok().filter(|r| *r > 0.0)
                    }
                    Some(("scenario", v)) => scenario = Some(v.trim().to_owned()),
                    _ => {}
                }
            }
        }
        Ok(Self {
            src,
            rate_hz,
            scenario,
            values: [f64::NAN; N],
            prev_t: None,
            extras: SimCsvExtras::default(),
            stats: ReaderStats::default(),
            done: false,
        })
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        self.src.path()
    }

    /// Scenario name stated in the comment line.
    pub fn scenario(&self) -> Option<&str> {
        self.scenario.as_deref()
    }

    /// Position, field, step and phase of the last record returned.
    pub fn extras(&self) -> SimCsvExtras {
        self.extras
    }
}

impl RecordRows for SimCsvReader {
    fn ended(&mut self) -> &mut bool {
        &mut self.done
    }

    fn read_record(&mut self) -> Result<Option<Record>, IoError> {
        let Some(Line { path, number: line, text, .. }) = self.src.next_located()? else {
            return Ok(None);
        };
        let got = text.bytes().filter(|b| *b == b',').count() + 1;
        if got != N {
            return Err(IoError::FieldCount { path: path.to_path_buf(), line, expected: N, got });
        }
        let perr = |col: usize, field: &str, reason: &str| IoError::Parse {
            path: path.to_path_buf(),
            line,
            column: SIM_CSV_COLUMNS[col].to_owned(),
            text: field.chars().take(MAX_QUOTED).collect(),
            reason: reason.to_owned(),
        };
        for (i, field) in text.split(',').enumerate() {
            self.values[i] = field.trim().parse::<f64>().map_err(|_| perr(i, field, ""))?;
        }
        let v = &self.values;
        let t_s = v[0];
        if !t_s.is_finite() || t_s.abs() > 9.2e9 {
            return Err(perr(0, &t_s.to_string(), "time must be finite and within ±9.2e9 s"));
        }
        let t_ns = (t_s * 1e9).round() as i64;
        if let Some((prev_ns, prev_s)) = self.prev_t
            && t_ns <= prev_ns
        {
            return Err(IoError::NonMonotonicTime {
                path: path.to_path_buf(),
                line,
                t_prev: prev_s,
                t: t_s,
            });
        }
        let step = match v[20] {
            0.0 => false,
            1.0 => true,
            x => return Err(perr(20, &x.to_string(), "step must be 0 or 1")),
        };
        let phase = v[21];
        if !(phase >= 0.0 && phase.fract() == 0.0 && phase <= f64::from(u32::MAX)) {
            return Err(perr(21, &phase.to_string(), "phase must be a non-negative integer"));
        }
        let triad = |i: usize| {
            let t = Vector3::new(v[i], v[i + 1], v[i + 2]);
            t.iter().all(|c| c.is_finite()).then_some(t)
        };
        let q = quat(v[10], v[11], v[12], v[13]);
        let q = normalize(&q).ok();
        let sample = ImuSample { t_ns, gyro_b: triad(1), acc_b: triad(4), mag_b_ut: triad(7) };
        let truth = Truth { q_nav_from_body: q, frame: Frame::Ned, scored: true };
        let record = Record { index: self.stats.rows, sample, truth: Some(truth) };
        self.extras = SimCsvExtras {
            position_m: Vector3::new(v[14], v[15], v[16]),
            field_nav_ut: Vector3::new(v[17], v[18], v[19]),
            step,
            phase: phase as u32,
        };
        self.prev_t = Some((t_ns, t_s));
        self.stats.count(&record);
        Ok(Some(record))
    }
}

impl Iterator for SimCsvReader {
    type Item = Result<Record, IoError>;

    /// The next record; the stream ends at the end of the file or at its first error.
    fn next(&mut self) -> Option<Self::Item> {
        self.next_record()
    }
}

impl RecordSource for SimCsvReader {
    fn describe(&self) -> String {
        let name = self.scenario.as_deref().map_or_else(String::new, |s| format!("scenario {s}, "));
        let rate = self.rate_hz.map_or_else(|| "rate not stated".to_owned(), |r| format!("{r} Hz"));
        format!("magyq-sim CSV {} ({name}{rate}, truth in NED)", self.path().display())
    }

    fn stats(&self) -> ReaderStats {
        self.stats
    }

    fn sensors(&self) -> Option<magyq_sensors::SensorSet> {
        Some(magyq_sensors::SensorSet::ALL)
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }
}
