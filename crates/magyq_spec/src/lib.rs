//! Error and key-path types shared by every magyq TOML spec.
//!
//! A spec is the serde/typetag form of a part (filter, process model, measurement model,
//! detector). Its `build()` validates the values and fails with a [`SpecError`] that names the
//! key path (`filter.updates[1].sigma_ut`) and the reason, so a bad config fails at build time,
//! never mid-run. Every part registers itself in [`part`]'s registry.

#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

use std::fmt;

pub mod part;

pub use inventory;
pub use part::{Category, Kind, Part};

/// A dotted key path into a config (`filter.updates[1].sigma_ut`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct KeyPath(String);

impl KeyPath {
    /// The root path (empty).
    pub fn root() -> Self {
        Self(String::new())
    }

    /// A path from its text form.
    pub fn new(path: impl Into<String>) -> Self {
        Self(path.into())
    }

    /// The child key `self.key`.
    pub fn key(&self, key: &str) -> Self {
        if self.0.is_empty() { Self(key.to_owned()) } else { Self(format!("{}.{key}", self.0)) }
    }

    /// The array element `self[index]`.
    pub fn index(&self, index: usize) -> Self {
        Self(format!("{}[{index}]", self.0))
    }

    /// The path as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() { f.write_str("<root>") } else { f.write_str(&self.0) }
    }
}

/// A spec failed validation or could not be assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct SpecError {
    /// Where in the config the problem is.
    pub path: KeyPath,
    /// What is wrong and what is expected.
    pub reason: String,
}

impl SpecError {
    /// A new error at `path`.
    pub fn new(path: KeyPath, reason: impl Into<String>) -> Self {
        Self { path, reason: reason.into() }
    }
}

/// Checks that `value` at `path.key` is finite and strictly positive.
pub fn positive(path: &KeyPath, key: &str, value: f64) -> Result<f64, SpecError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SpecError::new(
            path.key(key),
            format!("must be a finite number > 0, got {}", compact(value)),
        ))
    }
}

/// Checks that `value` at `path.key` is finite and ≥ 0.
pub fn non_negative(path: &KeyPath, key: &str, value: f64) -> Result<f64, SpecError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SpecError::new(
            path.key(key),
            format!("must be a finite number >= 0, got {}", compact(value)),
        ))
    }
}

/// Checks that `value` at `path.key` is finite.
pub fn finite(path: &KeyPath, key: &str, value: f64) -> Result<f64, SpecError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SpecError::new(
            path.key(key),
            format!("must be a finite number, got {}", compact(value)),
        ))
    }
}

/// Checks that every element of the array `path.key` is finite and > 0.
pub fn positive_each(path: &KeyPath, key: &str, values: &[f64]) -> Result<(), SpecError> {
    each(path, key, values, |v| v > 0.0, "> 0")
}

/// Checks that every element of the array `path.key` is finite.
pub fn finite_each(path: &KeyPath, key: &str, values: &[f64]) -> Result<(), SpecError> {
    each(path, key, values, |_| true, "")
}

/// Checks that every element of the array `path.key` is finite and ≥ 0.
pub fn non_negative_each(path: &KeyPath, key: &str, values: &[f64]) -> Result<(), SpecError> {
    each(path, key, values, |v| v >= 0.0, ">= 0")
}

fn each(
    path: &KeyPath,
    key: &str,
    values: &[f64],
    ok: impl Fn(f64) -> bool,
    what: &str,
) -> Result<(), SpecError> {
    for (i, &v) in values.iter().enumerate() {
        if !(v.is_finite() && ok(v)) {
            return Err(SpecError::new(
                path.key(key).index(i),
                format!(
                    "must be a finite number{}{what}, got {}",
                    if what.is_empty() { "" } else { " " },
                    compact(v)
                ),
            ));
        }
    }
    Ok(())
}

/// A config value as a message shows it: as written for ordinary magnitudes, in exponent form
/// when that would run past 12 characters (`1e300`, not 301 digits).
pub fn compact(value: f64) -> String {
    let plain = value.to_string();
    if plain.len() <= 12 { plain } else { format!("{value:e}") }
}

/// Checks an optional chi-square gate threshold: `None` or finite and > 0.
pub fn gate(path: &KeyPath, key: &str, value: Option<f64>) -> Result<Option<f64>, SpecError> {
    value.map(|v| positive(path, key, v)).transpose()
}

/// 1-based line and column (in characters) of byte `byte` of `text`, for config errors.
pub fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let mut byte = byte.min(text.len());
    while !text.is_char_boundary(byte) {
        byte -= 1;
    }
    let before = text.get(..byte).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_tiny_values_are_shown_in_exponent_form() {
        assert_eq!(compact(0.5), "0.5");
        assert_eq!(compact(2000.0), "2000");
        assert_eq!(compact(1e300), "1e300");
        assert_eq!(compact(-3.2e-20), "-3.2e-20");
        assert_eq!(compact(f64::NAN), "NaN");
        let e = positive(&KeyPath::root(), "rate_hz", -1e300).expect_err("negative");
        assert_eq!(e.reason, "must be a finite number > 0, got -1e300");
    }

    #[test]
    fn key_paths_compose() {
        let p = KeyPath::root().key("filter").key("updates").index(1).key("sigma_ut");
        assert_eq!(p.as_str(), "filter.updates[1].sigma_ut");
        assert_eq!(KeyPath::root().to_string(), "<root>");
    }

    #[test]
    fn checks_name_key_and_reason() {
        let p = KeyPath::new("filter");
        let e = positive(&p, "dt_s", -1.0).unwrap_err();
        assert_eq!(e.path.as_str(), "filter.dt_s");
        assert!(e.to_string().contains("> 0"), "{e}");
        assert!(positive(&p, "x", f64::NAN).is_err());
        assert_eq!(non_negative(&p, "x", 0.0), Ok(0.0));
        assert!(non_negative(&p, "x", -1e-9).is_err());
        assert!(finite(&p, "x", f64::INFINITY).is_err());
        assert_eq!(gate(&p, "g", None), Ok(None));
        assert!(gate(&p, "g", Some(0.0)).is_err());
        let e = positive_each(&p, "v", &[1.0, 0.0]).unwrap_err();
        assert_eq!(e.path.as_str(), "filter.v[1]");
        assert!(non_negative_each(&p, "v", &[1.0, 0.0]).is_ok());
    }
}
