//! The PDR config file (`configs/pdr/*.toml`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{DetectorParams, PdrError, StepLengthParams};

/// A PDR config: detector, step length (Eq 47), heading source and start of the track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdrConfig {
    /// Config name (written in the outputs).
    pub name: String,
    /// One line on what it is for.
    #[serde(default)]
    pub description: String,
    /// Step detection.
    #[serde(default)]
    pub detector: DetectorParams,
    /// Step length, Eq 47.
    #[serde(default)]
    pub step_length: StepLengthParams,
    /// Where headings come from.
    #[serde(default)]
    pub heading: HeadingSpec,
    /// Start of the track.
    #[serde(default)]
    pub track: TrackSpec,
}

/// `[heading]`: the attitude filter that gives headings, and the misalignment estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadingSpec {
    /// An attitude filter config (any of `configs/*.toml`), relative to this file. None: steps
    /// and lengths only, heading and position NaN.
    pub filter: Option<PathBuf>,
    /// Estimate the device-to-walking-direction misalignment from the principal direction of
    /// the horizontal acceleration (docs/pdr.md). Default false: on the tyrex trials it helps in
    /// the pocket and hurts texting and phoning (docs/pdr.md).
    pub misalignment: bool,
    /// Averaging time of the horizontal acceleration moments, s (several strides). Default 10.
    pub misalignment_tau_s: f64,
    /// A fixed offset added to every heading, rad (a known carrying misalignment). Default 0.
    pub offset_rad: f64,
}

impl Default for HeadingSpec {
    fn default() -> Self {
        Self { filter: None, misalignment: false, misalignment_tau_s: 10.0, offset_rad: 0.0 }
    }
}

/// `[track]`: the initial position (north, east, metres).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackSpec {
    /// Initial north, m.
    pub north_m: f64,
    /// Initial east, m.
    pub east_m: f64,
}

impl PdrConfig {
    /// Parses and checks a config from TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self, PdrError> {
        let cfg: PdrConfig = toml::from_str(text).map_err(|e| PdrError::Config {
            path: origin.to_path_buf(),
            message: e.to_string().replace('\n', " "),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads a config file. A relative `heading.filter` is resolved against the file's folder.
    pub fn load(path: &Path) -> Result<Self, PdrError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| PdrError::Io { path: path.to_path_buf(), source })?;
        let mut cfg = Self::from_toml(&text, path)?;
        if let Some(f) = &cfg.heading.filter
            && f.is_relative()
        {
            let dir = path.parent().unwrap_or_else(|| Path::new(""));
            cfg.heading.filter = Some(dir.join(f));
        }
        Ok(cfg)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), PdrError> {
        self.detector.validate("detector")?;
        self.step_length.validate("step_length")?;
        let h = &self.heading;
        if !(h.misalignment_tau_s.is_finite() && h.misalignment_tau_s > 0.0) {
            return Err(PdrError::Value {
                key: "heading.misalignment_tau_s".into(),
                reason: format!("must be finite and > 0, got {}", h.misalignment_tau_s),
            });
        }
        if !h.offset_rad.is_finite() {
            return Err(PdrError::Value {
                key: "heading.offset_rad".into(),
                reason: "must be finite".into(),
            });
        }
        for (k, v) in [("north_m", self.track.north_m), ("east_m", self.track.east_m)] {
            if !v.is_finite() {
                return Err(PdrError::Value {
                    key: format!("track.{k}"),
                    reason: "must be finite".into(),
                });
            }
        }
        Ok(())
    }
}
