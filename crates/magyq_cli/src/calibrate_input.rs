//! The recording `magyq calibrate mag` and `acc` read: `--input` with `--input-map` /
//! `--topics`, the sensor's own `[input.calibration]` table left out so the fit sees raw
//! readings.

use std::path::Path;

use magyq_io::{Calibration, InputSpec, RecordSource};
use serde::Serialize;

use crate::outputs::Outputs;
use crate::{CliError, InputMapArgs};

/// The sensor whose calibration is being fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sensor {
    Mag,
    Acc,
}

impl Sensor {
    fn name(self) -> &'static str {
        match self {
            Sensor::Mag => "mag",
            Sensor::Acc => "acc",
        }
    }

    /// Removes this sensor's table; true when there was one.
    fn strip(self, c: &mut Calibration) -> bool {
        match self {
            Sensor::Mag => c.mag.take().is_some(),
            Sensor::Acc => c.acc.take().is_some(),
        }
    }
}

/// The opened input, and a `#` note when the map's table for `sensor` was left out.
pub(crate) fn open(
    input: &Path,
    map: &InputMapArgs,
    sensor: Sensor,
) -> Result<(Box<dyn RecordSource>, Option<String>), CliError> {
    let mut spec: InputSpec = map.load()?.apply(None).unwrap_or_default();
    let note = sensor.strip(&mut spec.calibration).then(|| {
        format!(
            "# [input.calibration.{0}] of the input map left out: the fit is of the raw readings \
             and replaces it",
            sensor.name()
        )
    });
    let source = magyq_io::open_input_with(input, &spec)
        .map_err(|e| CliError::run(anyhow::anyhow!("{e}")))?;
    Ok((source, note))
}

/// Publishes the JSON `report` (to `--json FILE`, or to stdout for `--json -`) with the other
/// declared outputs, then prints `note`. True when the report went to stdout: the TOML table is
/// then not printed.
pub(crate) fn publish<T: Serialize>(
    mut outputs: Outputs,
    json: Option<&Path>,
    report: &T,
    note: Option<String>,
) -> Result<bool, CliError> {
    let text = crate::json_out::to_text(report)?;
    crate::json_out::stage_or_hold(&mut outputs, json, &text)?;
    outputs.commit()?;
    if crate::json_out::is_stdout(json) {
        crate::json_out::print_if_stdout(json, &text)?;
        return Ok(true);
    }
    if let Some(n) = note {
        println!("{n}");
    }
    Ok(false)
}
