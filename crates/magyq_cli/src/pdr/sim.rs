//! PDR on a simulated scenario (truth known): the samples and true path, Eq 47 calibrated to
//! a walk's known speed, a run with a given heading config, and the track's errors.

use std::path::Path;

use anyhow::anyhow;
use magyq_eval::compare::ConfigEntry;
use magyq_io::{InputSpec, Record};
use magyq_pdr::{
    CalibrationWalk, FreeParams, HeadingSpec, Known, PdrConfig, PdrStep, StepLengthParams,
    TrackSpec, calibrate,
};
use magyq_sim::Scenario;

use super::run::{Loaded, run_records};
use crate::CliError;

/// A simulated walk: its readings and what was true.
pub(crate) struct SimWalk {
    /// Name in messages.
    pub name: String,
    /// The readings (no truth attached).
    pub records: Vec<Record>,
    /// Device (north, east) per sample, m (magnetic north, as the filters' headings); never
    /// empty.
    pub truth: Vec<(f64, f64)>,
    /// Steps of the walker.
    pub true_steps: usize,
    /// Ground distance the walker walked, m (∫ speed dt).
    pub walked_m: f64,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Nominal walking speed, m/s.
    pub speed_m_s: f64,
}

/// Simulates `sc` into memory; a scenario without samples is an error.
pub(crate) fn sim_walk(sc: &Scenario) -> Result<SimWalk, CliError> {
    let (mut records, mut truth, mut true_steps) = (Vec::new(), Vec::new(), 0usize);
    for s in sc.samples() {
        true_steps += usize::from(s.truth.step);
        truth.push((s.truth.position_m[0], s.truth.position_m[1]));
        records.push(Record { index: s.index, sample: s.sample, truth: None });
    }
    let dt = 1.0 / sc.spec.rate_hz;
    let walked_m =
        (0..records.len()).map(|k| sc.trajectory.at(k as f64 * dt).walker_speed_m_s * dt).sum();
    if records.is_empty() {
        return Err(CliError::config(anyhow!("scenario {}: no samples", sc.spec.name)));
    }
    Ok(SimWalk {
        name: sc.spec.name.clone(),
        records,
        truth,
        true_steps,
        walked_m,
        rate_hz: sc.spec.rate_hz,
        speed_m_s: sc.spec.gait.speed_m_s,
    })
}

/// A PDR config with the default detector, `step_length` and the track starting at `start`.
pub(crate) fn pdr_config(
    name: &str,
    step_length: StepLengthParams,
    start: (f64, f64),
) -> PdrConfig {
    PdrConfig {
        name: name.to_owned(),
        description: String::new(),
        detector: Default::default(),
        step_length,
        heading: HeadingSpec::default(),
        track: TrackSpec { north_m: start.0, east_m: start.1 },
    }
}

/// PDR over `walk` with the heading of `filter` (none: steps and lengths only).
pub(crate) fn run_heading(
    cfg: PdrConfig,
    filter: Option<&ConfigEntry>,
    walk: &SimWalk,
) -> Result<Vec<PdrStep>, CliError> {
    let filter = match filter {
        Some(c) => Some((
            c.name.clone(),
            c.config.build().map_err(|e| CliError::config(anyhow!("{}: {e}", c.source)))?,
        )),
        None => None,
    };
    let mut loaded = Loaded { cfg, filter, spec: InputSpec::default() };
    let input = Path::new(&walk.name);
    let run = run_records(&mut loaded, input, walk.records.iter().cloned().map(Ok), "simulated")?;
    Ok(run.steps)
}

/// {a, b} of Eq 47 (c = 0) fitted to the detected steps of `walk` at its nominal speed.
pub(crate) fn calibrate_on(walk: &SimWalk) -> Result<StepLengthParams, CliError> {
    let base = StepLengthParams { c: 0.0, ..StepLengthParams::default() };
    let steps = run_heading(pdr_config("steps", base, (0.0, 0.0)), None, walk)?;
    let cal = CalibrationWalk {
        height_m: base.height_m,
        freqs_hz: steps.iter().map(|s| s.freq_hz).collect(),
        known: Known::Speed(walk.speed_m_s),
    };
    calibrate(&[cal], base, FreeParams { a: true, b: true, c: false })
        .map(|c| c.params)
        .map_err(|e| CliError::run(anyhow!("{}: Eq 47 calibration: {e}", walk.name)))
}

/// How a track compares with the truth.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub(crate) struct TrackScore {
    pub steps: usize,
    pub distance_m: f64,
    /// Mean distance to the true position at the steps' times, m.
    pub mean_error_m: f64,
    /// Distance of the last step's position to the walk's final position, m.
    pub final_error_m: f64,
}

pub(crate) fn score(walk: &SimWalk, steps: &[PdrStep]) -> TrackScore {
    let at = |t: f64| {
        walk.truth[((t * walk.rate_hz).round().max(0.0) as usize).min(walk.truth.len() - 1)]
    };
    let errs: Vec<f64> = steps
        .iter()
        .filter(|s| s.north_m.is_finite())
        .map(|s| {
            let (n, e) = at(s.t_s);
            (s.north_m - n).hypot(s.east_m - e)
        })
        .collect();
    let last = walk.truth[walk.truth.len() - 1];
    TrackScore {
        steps: steps.len(),
        distance_m: steps.iter().map(|s| s.length_m).sum(),
        mean_error_m: if errs.is_empty() {
            f64::NAN
        } else {
            errs.iter().sum::<f64>() / errs.len() as f64
        },
        final_error_m: steps
            .last()
            .map_or(f64::NAN, |s| (s.north_m - last.0).hypot(s.east_m - last.1)),
    }
}
