//! Initialisation from the first static period (paper §4.2).

use magyq_spec::{KeyPath, SpecError, positive};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::init_window::{Means, Readings, RecentReadings};
use crate::rest::RestMemory;
use crate::{ImuSample, RestDetector, RestSpec};

/// What to do when no static period is found within `timeout_s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeoutPolicy {
    /// Stop the run with an error naming the sample.
    #[default]
    Error,
    /// Initialise from the current sample alone (each sensor's latest reading, for multi-rate
    /// input); the run summary reports it.
    UseCurrentSample,
}

/// Spec of the static-period initialisation (`[filter.init]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitSpec {
    /// Rest detector that finds the static period.
    pub rest: RestSpec,
    /// Give up looking for a static period after this long, s. Default 30.
    pub timeout_s: f64,
    /// What to do then: `"error"` (default) or `"use_current_sample"`.
    pub on_timeout: TimeoutPolicy,
}

impl Default for InitSpec {
    fn default() -> Self {
        Self { rest: RestSpec::default(), timeout_s: 30.0, on_timeout: TimeoutPolicy::Error }
    }
}

impl InitSpec {
    /// Validates and builds the initializer.
    pub fn build(&self, path: &KeyPath) -> Result<StaticInitializer, SpecError> {
        positive(path, "timeout_s", self.timeout_s)?;
        let rest = self.rest.build_rest(&path.key("rest"))?;
        Ok(StaticInitializer {
            recent: RecentReadings::new(rest.window_samples()),
            rest,
            timeout_s: self.timeout_s,
            on_timeout: self.on_timeout,
            t_first_s: None,
            t_last_s: None,
            last_mag_b_ut: None,
            rejected: [0; 2],
        })
    }
}

/// Mean readings of the static window the filter initialises from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticWindow {
    /// Mean specific force ȳ_a, body frame, m/s².
    pub acc_mean_b: Vector3<f64>,
    /// Mean magnetic field ȳ_m, body frame, µT (None without magnetometer samples).
    pub mag_mean_b_ut: Option<Vector3<f64>>,
    /// Mean angular rate ȳ_g, body frame, rad/s: a gyro bias estimate when truly static.
    pub gyro_mean_b: Vector3<f64>,
    /// Samples averaged.
    pub n_samples: usize,
    /// Length of the window, s.
    pub duration_s: f64,
    /// False when the timeout policy forced initialisation from a single sample.
    pub from_rest: bool,
}

/// Why initialisation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InitError {
    /// No static period within the timeout.
    #[error(
        "no static period found in the first {timeout_s} s (up to sample {index}); \
         loosen [filter.init.rest] or set on_timeout = \"use_current_sample\""
    )]
    Timeout {
        /// The timeout, s.
        timeout_s: f64,
        /// Index of the sample where it expired.
        index: u64,
    },
}

/// Kind of the [`StaticInitializer`]'s saved memory.
const INIT_KIND: &str = "static_init";

/// The memory of a [`StaticInitializer`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitMemory {
    rest: RestMemory,
    t_first_s: Option<f64>,
    t_last_s: Option<f64>,
    recent: RecentReadings,
    last_mag_b_ut: Option<Vector3<f64>>,
    rejected: [u64; 2],
}

/// Watches samples until the first static period and returns its means (paper §4.2).
#[derive(Debug, Clone)]
pub struct StaticInitializer {
    rest: RestDetector,
    timeout_s: f64,
    on_timeout: TimeoutPolicy,
    t_first_s: Option<f64>,
    t_last_s: Option<f64>,
    /// The readings since the gyroscope became quiet (the newest ones, as many as the rest
    /// window holds).
    recent: RecentReadings,
    /// Latest finite magnetometer reading (µT), for [`TimeoutPolicy::UseCurrentSample`].
    last_mag_b_ut: Option<Vector3<f64>>,
    /// Accelerometer and magnetometer readings the returned window left out.
    rejected: [u64; 2],
}

impl StaticInitializer {
    /// Pushes sample `index`; returns the window once a static period is found.
    ///
    /// The means are taken over the samples since the gyroscope became quiet, which include
    /// the rest window; each sensor over the samples that have its reading. A reading whose
    /// norm fails the rest detector's Eq 34 test against the period's reference norm (a
    /// dropped or saturated sample, a magnetic spike) is left out and counted
    /// ([`Self::rejected`]): the detector's window cannot contain it, the samples before it
    /// can.
    pub fn push(&mut self, index: u64, s: &ImuSample) -> Result<Option<StaticWindow>, InitError> {
        let t = s.t_s();
        let t_first = *self.t_first_s.get_or_insert(t);
        self.t_last_s = Some(t);
        let at_rest = self.rest.push_sample(s);
        // each sensor is averaged over its own readings (multi-rate input); a missing reading
        // is skipped, a non-finite one restarts the window
        let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
        if let Some(m) = s.mag_b_ut.filter(finite) {
            self.last_mag_b_ut = Some(m);
        }
        if [s.gyro_b, s.acc_b, s.mag_b_ut].iter().flatten().any(|v| !finite(v)) {
            self.recent.clear();
        } else {
            self.recent.push(Readings { t_s: t, acc: s.acc_b, gyro: s.gyro_b, mag: s.mag_b_ut });
        }
        if at_rest {
            let rest = &self.rest;
            let m = self.recent.means(|a| rest.accepts_acc(a), |b| rest.accepts_mag(b));
            if m.n_acc > 0 {
                self.rejected = [m.rejected_acc as u64, m.rejected_mag as u64];
                return Ok(Some(window(&m, t, true)));
            }
        }
        if s.gyro_b.is_some() && !self.rest_gyro_quiet(s) {
            self.recent.clear();
        }
        if t - t_first >= self.timeout_s {
            return match self.on_timeout {
                TimeoutPolicy::Error => {
                    Err(InitError::Timeout { timeout_s: self.timeout_s, index })
                }
                TimeoutPolicy::UseCurrentSample => Ok(s.acc_b.map(|a| {
                    let m = Means {
                        t0_s: t,
                        acc: a,
                        n_acc: 1,
                        mag: self.last_mag_b_ut,
                        ..Means::default()
                    };
                    window(&m, t, false)
                })),
            };
        }
        Ok(None)
    }

    /// The memory of the search (rest detector, window, times, counts), to resume it exactly.
    pub fn part_state(&self) -> Result<PartState, StateError> {
        let m = InitMemory {
            rest: self.rest.memory(),
            t_first_s: self.t_first_s,
            t_last_s: self.t_last_s,
            recent: self.recent.clone(),
            last_mag_b_ut: self.last_mag_b_ut,
            rejected: self.rejected,
        };
        PartState::new(INIT_KIND, 1, &m)
    }

    /// Takes the memory [`Self::part_state`] saved; `slot` names it in errors.
    pub fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: InitMemory = magyq_state::load(slot, state, INIT_KIND, 1)?;
        let invalid = |r: String| StateError::invalid(slot, r);
        self.rest.restore_memory(&m.rest).map_err(invalid)?;
        self.recent.restore_from(&m.recent).map_err(invalid)?;
        self.t_first_s = m.t_first_s;
        self.t_last_s = m.t_last_s;
        self.last_mag_b_ut = m.last_mag_b_ut;
        self.rejected = m.rejected;
        Ok(())
    }

    /// Readings the returned window left out as outliers: `[accelerometer, magnetometer]`
    /// (zero before a window is returned).
    pub fn rejected(&self) -> [u64; 2] {
        self.rejected
    }

    /// [`Self::rejected`] as summary counters.
    pub fn counters(&self) -> [(String, u64); 2] {
        [
            ("init.rejected_acc".to_owned(), self.rejected[0]),
            ("init.rejected_mag".to_owned(), self.rejected[1]),
        ]
    }

    /// Why no window was returned so far (for a run that ended before initialisation).
    pub fn not_found_reason(&self) -> String {
        let (Some(t0), Some(t1)) = (self.t_first_s, self.t_last_s) else {
            return "the input delivered no samples".to_owned();
        };
        let policy = match self.on_timeout {
            TimeoutPolicy::Error => "error",
            TimeoutPolicy::UseCurrentSample => "use_current_sample",
        };
        format!(
            "no static period (gyroscope below {} rad/s and quasi-static accelerometer and \
             magnetometer norms for {} s) in the {:.2} s of input, which ended before the \
             timeout_s = {} s timeout (on_timeout = \"{policy}\")",
            self.rest.max_gyro_rad_s(),
            self.rest.window_s(),
            t1 - t0,
            self.timeout_s
        )
    }

    fn rest_gyro_quiet(&self, s: &ImuSample) -> bool {
        s.gyro_b.is_some_and(|g| g.norm() < self.rest_max_gyro())
    }

    fn rest_max_gyro(&self) -> f64 {
        self.rest.max_gyro_rad_s()
    }
}

/// The window of means `m`, ending at `t_s`.
fn window(m: &Means, t_s: f64, from_rest: bool) -> StaticWindow {
    StaticWindow {
        acc_mean_b: m.acc,
        mag_mean_b_ut: m.mag,
        gyro_mean_b: m.gyro,
        n_samples: m.n_acc,
        duration_s: t_s - m.t0_s,
        from_rest,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(i: i64, gyro: Vector3<f64>) -> ImuSample {
        ImuSample {
            t_ns: i * 10_000_000,
            gyro_b: Some(gyro),
            acc_b: Some(Vector3::new(0.1, -0.2, 9.8)),
            mag_b_ut: Some(Vector3::new(20.0, 1.0, 40.0)),
        }
    }

    #[test]
    fn averages_the_static_window_after_motion() {
        let mut init = InitSpec::default().build(&KeyPath::root()).unwrap();
        let bias = Vector3::new(0.01, -0.02, 0.005);
        let mut got = None;
        for i in 0..300 {
            let g = if i < 100 { Vector3::new(0.5, 0.0, 0.0) } else { bias };
            if let Some(w) = init.push(i as u64, &s(i, g)).unwrap() {
                got = Some((i, w));
                break;
            }
        }
        let (i, w) = got.expect("static window found");
        assert_eq!(i, 150, "gyro quiet from sample 100, 0.5 s window at 100 Hz");
        assert!((w.gyro_mean_b - bias).norm() < 1e-12);
        assert!((w.acc_mean_b - Vector3::new(0.1, -0.2, 9.8)).norm() < 1e-12);
        assert_eq!(w.n_samples, 51);
        assert!(w.from_rest);
    }

    #[test]
    fn timeout_is_an_error_or_a_reported_fallback() {
        let spec = InitSpec { timeout_s: 1.0, ..InitSpec::default() };
        let mut init = spec.build(&KeyPath::root()).unwrap();
        let moving = Vector3::new(1.0, 0.0, 0.0);
        let err = (0..200).find_map(|i| init.push(i, &s(i as i64, moving)).err());
        assert_eq!(err, Some(InitError::Timeout { timeout_s: 1.0, index: 100 }));

        let spec = InitSpec { on_timeout: TimeoutPolicy::UseCurrentSample, ..spec };
        let mut init = spec.build(&KeyPath::root()).unwrap();
        let w = (0..200).find_map(|i| init.push(i, &s(i as i64, moving)).unwrap()).unwrap();
        assert!(!w.from_rest);
        assert_eq!(w.n_samples, 1);

        // a slower magnetometer: the timeout sample has none, its latest reading is used
        let mut init = spec.build(&KeyPath::root()).unwrap();
        let w = (0..200)
            .find_map(|i| {
                let mut x = s(i as i64, moving);
                x.mag_b_ut = (i % 2 == 1).then(|| Vector3::new(20.0, f64::from(i as u32), 40.0));
                init.push(i, &x).unwrap()
            })
            .unwrap();
        assert_eq!(w.mag_mean_b_ut, Some(Vector3::new(20.0, 99.0, 40.0)), "sample 99's reading");
    }
}
