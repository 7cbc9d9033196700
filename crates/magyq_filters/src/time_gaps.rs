//! Time gaps: a step between two time stamps longer than `[time_gaps] max_s` is not
//! propagated; the filter restarts from scratch (default) or the run stops, by policy.

use magyq_geometry::Frame;
use magyq_sensors::{ImuSample, SensorNeed};
use magyq_spec::{KeyPath, SpecError, positive};
use serde::{Deserialize, Serialize};

use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::Diagnostics;
use crate::state::FilterState;
use crate::{Estimate, Filter, FilterError, RunSummary};
use magyq_state::{PartState, StateError};

/// What a gap longer than [`TimeGapSpec::max_s`] does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GapPolicy {
    /// Start the filter afresh at the sample after the gap, as at the start of the recording
    /// (a new static window, a new P₀); counted as `time_gaps.reinitialised`.
    #[default]
    Reinitialise,
    /// Stop the run with an error naming the sample and its time.
    Fail,
}

/// `[time_gaps]` of a config: how long a step between consecutive samples may be.
///
/// Not to be confused with `[filter.detectors] max_gap_s`, which bounds how old a previous
/// magnetometer/accelerometer reading MARU/AGU may compare with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeGapSpec {
    /// Longest step Δt between consecutive time stamps that is propagated, s (> 0). Over a
    /// longer step the attitude is unknown: integrating the gyroscope across it jumps the
    /// estimate while P barely grows. Default 1.
    pub max_s: f64,
    /// `"reinitialise"` (default) or `"fail"`.
    pub on_gap: GapPolicy,
}

impl Default for TimeGapSpec {
    fn default() -> Self {
        Self { max_s: 1.0, on_gap: GapPolicy::Reinitialise }
    }
}

impl TimeGapSpec {
    /// Wraps `filter` (built from `spec`) so that gaps follow this policy. With
    /// `reinitialise`, a copy of `spec` is kept to build the filter afresh after a gap.
    pub fn guard(
        &self,
        filter: Box<dyn Filter>,
        spec: &dyn FilterSpec,
        ctx: &BuildContext,
    ) -> Result<Box<dyn Filter>, SpecError> {
        let path = KeyPath::new("time_gaps");
        positive(&path, "max_s", self.max_s)?;
        if self.max_s > 1e9 {
            return Err(SpecError::new(path.key("max_s"), "must be at most 1e9 s"));
        }
        let rebuild = match self.on_gap {
            GapPolicy::Fail => None,
            GapPolicy::Reinitialise => Some(copy_spec(spec)?),
        };
        let m = GapMemory {
            max_ns: (self.max_s * 1e9).round() as i64,
            reinitialise: rebuild.is_some(),
            prev_t_ns: None,
            samples: 0,
            offset: 0,
            first_initialised_at: None,
            earlier: Vec::new(),
            gaps: 0,
            waiting_after_gap: false,
            without_estimate: 0,
        };
        Ok(Box::new(GapGuard { inner: filter, rebuild, ctx: ctx.clone(), max_s: self.max_s, m }))
    }
}

/// A second copy of a spec (through its serialized form: specs are data).
fn copy_spec(spec: &dyn FilterSpec) -> Result<Box<dyn FilterSpec>, SpecError> {
    let fail = |e: String| {
        SpecError::new(
            KeyPath::new("filter"),
            format!(
                "cannot keep a copy to re-initialise after a time gap ({e}); set \
                 time_gaps.on_gap = \"fail\""
            ),
        )
    };
    let value = toml::Value::try_from(spec).map_err(|e| fail(e.to_string()))?;
    Box::<dyn FilterSpec>::deserialize(value).map_err(|e| fail(e.to_string()))
}

/// A filter under a [`TimeGapSpec`]: forwards every sample, and restarts or stops at a gap.
struct GapGuard {
    inner: Box<dyn Filter>,
    rebuild: Option<Box<dyn FilterSpec>>,
    ctx: BuildContext,
    max_s: f64,
    /// Everything it keeps from one sample to the next (its saved state).
    m: GapMemory,
}

/// Slot and kind of the guard's memory in a state.
const GAPS: &str = "time_gaps";

/// The memory of a [`GapGuard`], with its limit and policy (checked on restore).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GapMemory {
    max_ns: i64,
    reinitialise: bool,
    prev_t_ns: Option<i64>,
    /// Samples seen.
    samples: u64,
    /// Samples seen before the current filter instance.
    offset: u64,
    first_initialised_at: Option<u64>,
    /// Counters of the instances replaced at gaps, summed by name.
    earlier: Vec<(String, u64)>,
    gaps: u64,
    waiting_after_gap: bool,
    without_estimate: u64,
}

impl GapGuard {
    /// Starts a new instance at sample `index` after a gap.
    fn restart(
        &mut self,
        spec_error: impl Fn(SpecError) -> FilterError,
    ) -> Result<(), FilterError> {
        let Some(spec) = &self.rebuild else { return Ok(()) };
        let fresh = spec.build(&self.ctx, &KeyPath::new("filter")).map_err(spec_error)?;
        let old = std::mem::replace(&mut self.inner, fresh).summary();
        let m = &mut self.m;
        if m.first_initialised_at.is_none() {
            m.first_initialised_at = old.initialised_at.map(|i| i + m.offset);
        }
        for (name, v) in old.counters {
            match m.earlier.iter_mut().find(|(n, _)| *n == name) {
                Some((_, total)) => *total += v,
                None => m.earlier.push((name, v)),
            }
        }
        m.offset = m.samples;
        m.gaps += 1;
        m.waiting_after_gap = true;
        Ok(())
    }
}

impl Filter for GapGuard {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn frame(&self) -> Frame {
        self.inner.frame()
    }

    fn step(&mut self, sample: &ImuSample) -> Result<Estimate, FilterError> {
        let index = self.m.samples;
        if let Some(t_prev_ns) = self.m.prev_t_ns
            && sample.t_ns.saturating_sub(t_prev_ns) > self.m.max_ns
        {
            if self.rebuild.is_none() {
                return Err(FilterError::TimeGap {
                    index,
                    t_prev_ns,
                    t_ns: sample.t_ns,
                    max_s: self.max_s,
                });
            }
            self.restart(|e| FilterError::Init(format!("sample {index}: after a time gap: {e}")))?;
        }
        let offset = self.m.offset;
        let est = self.inner.step(sample).map_err(|e| e.with_index_offset(offset))?;
        let m = &mut self.m;
        m.prev_t_ns = Some(sample.t_ns);
        m.samples += 1;
        if m.waiting_after_gap {
            if est.q_nav_from_body.is_some() {
                m.waiting_after_gap = false;
            } else {
                m.without_estimate += 1;
            }
        }
        Ok(est)
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        self.inner.named_diagnostics()
    }

    fn summary(&self) -> RunSummary {
        let mut s = self.inner.summary();
        let m = &self.m;
        s.samples += m.offset;
        let now = s.initialised_at.map(|i| i + m.offset);
        s.initialised_at = m.first_initialised_at.or(now);
        for (name, v) in &mut s.counters {
            if let Some((_, earlier)) = m.earlier.iter().find(|(n, _)| n == name) {
                *v += earlier;
            }
        }
        s.counters.push(("time_gaps.reinitialised".to_owned(), m.gaps));
        s.counters.push(("time_gaps.samples_without_estimate".to_owned(), m.without_estimate));
        s
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        self.inner.required_sensors()
    }

    fn ekf(&self) -> Option<&magyq_ekf::Ekf> {
        self.inner.ekf()
    }

    fn state(&self) -> Result<FilterState, StateError> {
        let mut s = self.inner.state()?;
        if s.parts.contains_key(GAPS) {
            return Err(StateError::invalid(GAPS, "the filter uses this slot itself"));
        }
        s.put(GAPS, Some(PartState::new(GAPS, 1, &self.m)?));
        Ok(s)
    }

    /// The guard's memory is checked first, then the filter's restored (which leaves it as it
    /// was on an error), then the guard's taken.
    fn restore(&mut self, state: &FilterState) -> Result<(), StateError> {
        let mut inner = state.clone();
        let m: GapMemory = magyq_state::load(GAPS, inner.parts.remove(GAPS).as_ref(), GAPS, 1)?;
        if (m.max_ns, m.reinitialise) != (self.m.max_ns, self.m.reinitialise) {
            let reason = "time_gaps max_s or on_gap differs from the filter's config";
            return Err(StateError::invalid(GAPS, reason));
        }
        self.inner.restore(&inner)?;
        self.m = m;
        Ok(())
    }

    fn why_not_initialised(&self) -> Option<String> {
        // estimates before a gap are a result; the uninitialised tail is counted
        if self.m.first_initialised_at.is_some() { None } else { self.inner.why_not_initialised() }
    }
}
