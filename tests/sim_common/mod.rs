//! Helpers shared by the simulator reproductions (tests/sim_*.rs and examples/reproduce_paper.rs):
//! load scenarios and configs, run a filter over simulated samples, per-angle error statistics.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::geometry::{Frame, convert_q_nav_from_body, euler_zyx_from_quat};
use magyq::sim::{Scenario, ScenarioSpec, SimSample};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped scenario's spec (configs/scenarios/NAME.toml).
pub fn scenario_spec(name: &str) -> ScenarioSpec {
    let path = root().join("configs/scenarios").join(format!("{name}.toml"));
    ScenarioSpec::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Builds a (possibly edited) spec of configs/scenarios.
pub fn build_scenario(spec: ScenarioSpec) -> Scenario {
    let dir = root().join("configs/scenarios");
    Scenario::build(spec, &dir, "test scenario").unwrap_or_else(|e| panic!("{e}"))
}

/// Text of a shipped filter config, `None` if the file does not exist.
pub fn config_text(name: &str) -> Option<String> {
    std::fs::read_to_string(root().join("configs").join(name)).ok()
}

/// Replaces each `(from, to)` in `text`, panicking when `from` is not there (a config changed).
pub fn edited(text: &str, edits: &[(&str, &str)]) -> String {
    let mut t = text.to_owned();
    for (from, to) in edits {
        assert!(t.contains(from), "config edit: {from:?} not found");
        t = t.replacen(from, to, 1);
    }
    t
}

/// Builds a filter from TOML text.
pub fn build_filter(toml: &str, what: &str) -> Box<dyn Filter> {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_toml_str(toml, what).unwrap_or_else(|e| panic!("{e}"));
    cfg.build().unwrap_or_else(|e| panic!("{what}: {e}"))
}

/// Every top-level configs/*.toml that parses and builds, sorted by file name: (file, filter).
pub fn shipped_filters() -> Vec<(String, Box<dyn Filter>)> {
    magyq::link_all_parts();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("configs"))
        .expect("configs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            FilterConfig::load_and_build(&p).ok().map(|(_, f)| (name, f))
        })
        .collect()
}

/// Euler-angle errors (estimate − truth) in degrees, wrapped to (−180, 180]: roll, pitch, yaw.
pub type AngleErrors = [f64; 3];

/// Runs `filter` over `samples`; per-sample angle errors (`None` before initialisation).
/// A filter error stops the run: the remaining samples are `None` and the error is returned.
pub fn run_errors(
    filter: &mut dyn Filter,
    samples: &[SimSample],
) -> (Vec<Option<AngleErrors>>, Option<String>) {
    let mut out = Vec::with_capacity(samples.len());
    for s in samples {
        match filter.step(&s.sample) {
            Ok(est) => out.push(est.q_nav_from_body.map(|q| {
                let q = convert_q_nav_from_body(&q, filter.frame(), Frame::Ned);
                angle_errors(&q, &s.truth.q_nav_from_body)
            })),
            Err(e) => {
                out.resize(samples.len(), None);
                return (out, Some(e.to_string()));
            }
        }
    }
    (out, None)
}

/// Euler ZYX errors of `q_est` against `q_true`, degrees.
pub fn angle_errors(q_est: &magyq::geometry::Quat, q_true: &magyq::geometry::Quat) -> AngleErrors {
    let (a, b) = (euler_zyx_from_quat(q_est), euler_zyx_from_quat(q_true));
    [
        wrap_deg((a.roll_rad - b.roll_rad).to_degrees()),
        wrap_deg((a.pitch_rad - b.pitch_rad).to_degrees()),
        wrap_deg((a.yaw_rad - b.yaw_rad).to_degrees()),
    ]
}

/// Wraps degrees to (−180, 180].
pub fn wrap_deg(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w <= -180.0 { w + 360.0 } else { w }
}

/// Final, RMS and max |error| of one angle over a sample range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// Error at the last sample, deg.
    pub last: f64,
    /// RMS, deg.
    pub rms: f64,
    /// Largest absolute error, deg.
    pub max: f64,
}

/// Statistics of angle `axis` (0 roll, 1 pitch, 2 yaw) over `errors[range]`; samples without
/// an estimate are skipped. `None` when no sample has one.
pub fn stat(
    errors: &[Option<AngleErrors>],
    range: std::ops::Range<usize>,
    axis: usize,
) -> Option<Stat> {
    let v: Vec<f64> = errors[range].iter().filter_map(|e| e.map(|e| e[axis])).collect();
    let last = *v.last()?;
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Some(Stat { last, rms, max })
}

/// First sample index of scenario phase `phase`.
pub fn phase_start(samples: &[SimSample], phase: usize) -> usize {
    samples.iter().position(|s| s.truth.phase >= phase).unwrap_or(samples.len())
}
