//! What every reader delivers: one sample with its optional reference attitude.

use magyq_geometry::{Frame, Quat};
use magyq_sensors::ImuSample;

use crate::error::IoError;

/// Reference attitude of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Reference q_nav_from_body (Hamilton, scalar first) in `frame`; `None` where the reference
    /// is missing (BROAD: motion-capture occlusion, `NaN` in the file).
    pub q_nav_from_body: Option<Quat>,
    /// Navigation frame of `q_nav_from_body`.
    pub frame: Frame,
    /// True when the sample counts for the error metrics (BROAD: `movement == 1`).
    pub scored: bool,
}

/// One input sample, in SI units, with its position in the file and optional truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// 0-based index of the sample in its source.
    pub index: u64,
    /// The sensor readings.
    pub sample: ImuSample,
    /// Reference attitude, `None` when the source has none.
    pub truth: Option<Truth>,
}

/// A reader of records one at a time, whose stream ends at the end of its input or at its first
/// error (the item after an error is `None`).
pub(crate) trait RecordRows {
    /// Reads and converts the next record; `Ok(None)` at the end of the input.
    fn read_record(&mut self) -> Result<Option<Record>, IoError>;
    /// The flag set once the stream has ended.
    fn ended(&mut self) -> &mut bool;

    /// The stream's next item: a record, an error (ending it), or `None` at its end.
    fn next_record(&mut self) -> Option<Result<Record, IoError>> {
        if *self.ended() {
            return None;
        }
        let r = self.read_record().transpose();
        if !matches!(r, Some(Ok(_))) {
            *self.ended() = true;
        }
        r
    }
}
