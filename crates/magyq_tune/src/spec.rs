//! The search spec: which keys of a base config to tune, in which bounds, on which datasets.
//!
//! ```toml
//! base = "../mekf.toml"            # the config to tune, relative to this file
//! [[parameters]]
//! key = "filter.updates[1].sigma_ut"
//! bounds = [0.3, 30.0]             # in the key's unit
//! log = true                       # default: true when lo > 0 and hi/lo >= 10
//! [datasets.broad]
//! weight = 1.0                     # objective = Σ weight · dataset objective
//! [optimiser]
//! max_evaluations = 60
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use magyq_eval::compare::ConfigEntry;
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::TuneError;
use crate::keypath::{ConfigDoc, ConfigPath, KeyError, Tunable};
use crate::optimise::Settings;
use crate::space::Range;

/// The datasets a spec may weight.
pub const DATASETS: [&str; 2] = ["broad", "tyrex"];

/// Default score of a failed run, degrees (the largest possible attitude error).
pub const FAILURE_PENALTY_DEG: f64 = 180.0;

/// `[datasets.<name>]`: the weight of a dataset and, optionally, its folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetEntry {
    /// Weight of the dataset's objective in the sum (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// The dataset folder, relative to the spec file (the command line's `--path` wins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// `[sensitivity]`: random perturbations of the tuned values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensitivitySettings {
    /// Number of seeded draws (0 = no sensitivity report).
    pub draws: usize,
    /// Every tuned value is multiplied by U(1 − spread, 1 + spread) in each draw.
    pub spread: f64,
}

impl Default for SensitivitySettings {
    fn default() -> Self {
        Self { draws: 20, spread: 0.2 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    base: Spanned<String>,
    #[serde(default)]
    description: Option<String>,
    parameters: Vec<RawParam>,
    #[serde(default)]
    datasets: BTreeMap<Spanned<String>, DatasetEntry>,
    #[serde(default)]
    optimiser: Settings,
    #[serde(default)]
    sensitivity: SensitivitySettings,
    #[serde(default)]
    failure_penalty_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    key: Spanned<String>,
    bounds: [f64; 2],
    #[serde(default)]
    log: Option<bool>,
}

/// One searched key.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The key path in the base config.
    pub key: ConfigPath,
    /// Bounds and scale.
    pub range: Range,
    /// Its value in the base config (the start of every tuning).
    pub base: f64,
    /// `Some(n)` when the key is an array of n elements, all set to the one value.
    pub array_len: Option<usize>,
    /// Line of its `key = …` in the spec.
    pub line: usize,
}

/// A parsed and checked search spec, with its base config.
#[derive(Debug, Clone)]
pub struct SearchSpec {
    /// The spec file (as named in errors).
    pub file: String,
    /// The spec's text.
    pub text: String,
    /// Optional description.
    pub description: Option<String>,
    /// The base config file.
    pub base_file: String,
    /// The base config's text.
    pub base_text: String,
    /// The base config's `name`.
    pub base_name: String,
    /// The searched keys, in spec order.
    pub parameters: Vec<Parameter>,
    /// Dataset weights and folders by name (`broad`, `tyrex`).
    pub datasets: BTreeMap<String, DatasetEntry>,
    /// Optimiser settings.
    pub optimiser: Settings,
    /// Sensitivity settings.
    pub sensitivity: SensitivitySettings,
    /// Score of a failed run, degrees.
    pub failure_penalty_deg: f64,
    doc: ConfigDoc,
}

fn line_of(text: &str, byte: usize) -> usize {
    text.get(..byte.min(text.len())).map_or(1, |t| t.matches('\n').count() + 1)
}

impl SearchSpec {
    /// Reads a spec file and its base config (`base` is relative to the spec's folder).
    pub fn from_file(path: &Path) -> Result<Self, TuneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| TuneError::File { file: file.clone(), reason: e.to_string() })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, &file, |base| {
            let p = dir.join(base);
            let name = p.display().to_string();
            std::fs::read_to_string(&p)
                .map(|t| (name.clone(), t))
                .map_err(|e| format!("{name}: {e}"))
        })
    }

    /// Parses spec text; `read_base(base)` returns the base config's (file name, text).
    pub fn parse(
        text: &str,
        file: &str,
        read_base: impl FnOnce(&str) -> Result<(String, String), String>,
    ) -> Result<Self, TuneError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| TuneError::Spec {
            file: file.to_owned(),
            line: e.span().map_or(1, |s| line_of(text, s.start)),
            reason: e.message().trim().to_owned(),
        })?;
        let spec_err = |span: std::ops::Range<usize>, reason: String| TuneError::Spec {
            file: file.to_owned(),
            line: line_of(text, span.start),
            reason,
        };
        let (base_file, base_text) = read_base(raw.base.get_ref())
            .map_err(|reason| spec_err(raw.base.span(), format!("base: {reason}")))?;
        let entry = ConfigEntry::from_toml(&base_text, &base_file)?;
        // a base with `extends`: the search edits the merged config
        let base_text = entry.toml.clone();
        let mut doc = ConfigDoc::parse(&base_text)
            .map_err(|reason| TuneError::File { file: base_file.clone(), reason })?;

        if raw.parameters.is_empty() {
            return Err(spec_err(0..0, "no [[parameters]] to tune".into()));
        }
        let mut parameters: Vec<Parameter> = Vec::new();
        for p in &raw.parameters {
            let line = line_of(text, p.key.span().start);
            let key_err = |source: KeyError| TuneError::Key {
                file: file.to_owned(),
                line,
                base: base_file.clone(),
                source,
            };
            let err = |reason: String| TuneError::Spec { file: file.to_owned(), line, reason };
            let key = ConfigPath::parse(p.key.get_ref()).map_err(key_err)?;
            if key.root_key() == "input" {
                return Err(err(format!(
                    "{key}: keys under [input] cannot be tuned (recordings are read once, with the base config's [input])"
                )));
            }
            if parameters.iter().any(|q| q.key == key) {
                return Err(err(format!("{key}: listed twice")));
            }
            let [lo, hi] = p.bounds;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(err(format!("{key}: bounds = [{lo}, {hi}]: need finite lo < hi")));
            }
            let log = p.log.unwrap_or(lo > 0.0 && hi / lo >= 10.0);
            if log && lo <= 0.0 {
                return Err(err(format!("{key}: log = true needs bounds > 0, got lo = {lo}")));
            }
            let tunable = doc.tunable(&key).map_err(key_err)?;
            let base = tunable.value();
            if !(lo..=hi).contains(&base) {
                return Err(err(format!(
                    "{key}: the base config's value {base} is outside bounds [{lo}, {hi}]"
                )));
            }
            let array_len = match tunable {
                Tunable::Array { len, .. } => Some(len),
                Tunable::Scalar(_) => None,
            };
            parameters.push(Parameter { key, range: Range { lo, hi, log }, base, array_len, line });
        }

        let mut datasets = BTreeMap::new();
        for (name, d) in raw.datasets {
            let span = name.span();
            let name = name.into_inner();
            if !DATASETS.contains(&name.as_str()) {
                return Err(spec_err(
                    span,
                    format!("datasets.{name}: unknown dataset, expected one of {DATASETS:?}"),
                ));
            }
            if !(d.weight.is_finite() && d.weight >= 0.0) {
                return Err(spec_err(
                    span,
                    format!("datasets.{name}.weight = {}: must be finite and >= 0", d.weight),
                ));
            }
            datasets.insert(name, d);
        }
        let o = raw.optimiser;
        let n = parameters.len();
        if o.max_evaluations < n + 2 || !(o.initial_step > 0.0 && o.initial_step <= 0.5) {
            return Err(spec_err(
                0..0,
                format!(
                    "[optimiser]: need max_evaluations >= {} (parameters + 2) and 0 < initial_step <= 0.5, got {} and {}",
                    n + 2,
                    o.max_evaluations,
                    o.initial_step
                ),
            ));
        }
        let s = raw.sensitivity;
        if !(0.0..1.0).contains(&s.spread) {
            return Err(spec_err(
                0..0,
                format!("[sensitivity] spread = {}: need 0 <= spread < 1", s.spread),
            ));
        }
        let failure_penalty_deg = match raw.failure_penalty_deg {
            Some(p) if !(p.get_ref().is_finite() && *p.get_ref() > 0.0) => {
                return Err(spec_err(
                    p.span(),
                    format!("failure_penalty_deg = {}: must be finite and > 0", p.get_ref()),
                ));
            }
            Some(p) => p.into_inner(),
            None => FAILURE_PENALTY_DEG,
        };
        let spec = Self {
            file: file.to_owned(),
            text: text.to_owned(),
            description: raw.description,
            base_file,
            base_text,
            base_name: entry.name,
            parameters,
            datasets,
            optimiser: o,
            sensitivity: s,
            failure_penalty_deg,
            doc,
        };
        spec.check_bounds_build()?;
        Ok(spec)
    }

    /// Builds the config with each parameter at each bound (the others at their base), so a
    /// bound the filter rejects fails now, naming the key, not in the middle of a search.
    fn check_bounds_build(&self) -> Result<(), TuneError> {
        let base: Vec<f64> = self.base_values();
        for (i, p) in self.parameters.iter().enumerate() {
            for bound in [p.range.lo, p.range.hi] {
                let mut v = base.clone();
                v[i] = bound;
                let fail = |reason: String| TuneError::Spec {
                    file: self.file.clone(),
                    line: p.line,
                    reason: format!("{}: at the bound {bound}: {reason}", p.key),
                };
                let text = self.config_text(&v).map_err(|e| fail(e.to_string()))?;
                ConfigEntry::from_toml(&text, &self.base_file).map_err(|e| fail(e.to_string()))?;
            }
        }
        Ok(())
    }

    /// The base values of the parameters.
    pub fn base_values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.base).collect()
    }

    /// The base config with `values` substituted (format and comments kept).
    pub fn config_text(&self, values: &[f64]) -> Result<String, KeyError> {
        let mut doc = self.doc.clone();
        for (p, &v) in self.parameters.iter().zip(values) {
            doc.set(&p.key, v)?;
        }
        Ok(doc.to_text())
    }

    /// The tuned config file: `values` substituted, `name` → `<name>_tuned`, `header` lines
    /// as comments on top.
    pub fn tuned_file(&self, values: &[f64], header: &[String]) -> Result<String, KeyError> {
        let mut doc = self.doc.clone();
        for (p, &v) in self.parameters.iter().zip(values) {
            doc.set(&p.key, v)?;
        }
        doc.set_string("name", &format!("{}_tuned", self.base_name))?;
        let mut out: String = header.iter().map(|h| format!("# {h}\n")).collect();
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&doc.to_text());
        Ok(out)
    }

    /// The ranges, in parameter order.
    pub fn ranges(&self) -> Vec<Range> {
        self.parameters.iter().map(|p| p.range).collect()
    }
}
