//! `--input-map FILE` and `--topics imu=/x,mag=/y`: one recording mapping for every config.
//!
//! Precedence: `--topics` over `--input-map` over the config's own `[input]`. `--input-map`
//! replaces the config's whole `[input]` table; `--topics` sets the topics of the roles it names.

use std::path::{Path, PathBuf};

use magyq_io::{InputSpec, Topics};

use crate::CliError;

/// The flags, flattened into `run`, `compare` and `eval`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct InputMapArgs {
    /// A TOML file holding just an `[input]` table (the schema of a config's `[input]`), used
    /// in place of every config's own `[input]`.
    #[arg(long = "input-map", value_name = "FILE")]
    pub input_map: Option<PathBuf>,
    /// MCAP topics per sensor, `imu=/imu/data,mag=/imu/mag` (roles `imu`, `mag`), over
    /// `--input-map` and the config's `[input] topics`.
    #[arg(long, value_name = "ROLE=TOPIC,…")]
    pub topics: Option<String>,
}

/// What the flags replace in a config's `[input]`.
#[derive(Debug, Clone, Default)]
pub(crate) struct InputOverride {
    map: Option<InputSpec>,
    topics: Topics,
    /// The `--input-map` file (an input: no output may replace it).
    pub(crate) file: Option<PathBuf>,
}

/// The file `--input-map` reads: an `[input]` table and nothing else.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    input: InputSpec,
}

impl InputMapArgs {
    /// Reads and checks both flags; errors (exit 2) name the flag.
    pub(crate) fn load(&self) -> Result<InputOverride, CliError> {
        let map = self.input_map.as_deref().map(read_map).transpose()?;
        let topics = self.topics.as_deref().map(parse_topics).transpose()?.unwrap_or_default();
        Ok(InputOverride { map, topics, file: self.input_map.clone() })
    }
}

impl InputOverride {
    /// The `[input]` a config runs with.
    pub(crate) fn apply(&self, own: Option<InputSpec>) -> Option<InputSpec> {
        let mut spec = self.map.clone().or(own);
        if self.topics.imu.is_none() && self.topics.mag.is_none() {
            return spec;
        }
        let s = spec.get_or_insert_with(InputSpec::default);
        if let Some(t) = &self.topics.imu {
            s.topics.imu = Some(t.clone());
        }
        if let Some(t) = &self.topics.mag {
            s.topics.mag = Some(t.clone());
        }
        spec
    }
}

fn read_map(path: &Path) -> Result<InputSpec, CliError> {
    let name = path.display();
    let fail = |reason: String| CliError::config(anyhow::anyhow!("--input-map {name}: {reason}"));
    let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let file: MapFile = toml::from_str(&text).map_err(|e| {
        let msg = e.message().trim().to_owned();
        let line = e.span().map(|s| {
            1 + text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&b| b == b'\n').count()
        });
        fail(match line {
            Some(l) => format!("line {l}: {msg} (the file holds one [input] table)"),
            None => format!("{msg} (the file holds one [input] table)"),
        })
    })?;
    file.input.validate().map_err(|e| fail(e.to_string()))?;
    Ok(file.input)
}

/// Parses `imu=/x,mag=/y`.
fn parse_topics(text: &str) -> Result<Topics, CliError> {
    let fail = |reason: String| CliError::config(anyhow::anyhow!("--topics {text:?}: {reason}"));
    let mut topics = Topics::default();
    for item in text.split(',') {
        let Some((role, topic)) = item.split_once('=') else {
            return Err(fail(format!(
                "{item:?} is not ROLE=TOPIC (expected imu=/imu/data,mag=/imu/mag)"
            )));
        };
        let (role, topic) = (role.trim(), topic.trim());
        if topic.is_empty() {
            return Err(fail(format!("role {role:?} has an empty topic")));
        }
        let slot = match role {
            "imu" => &mut topics.imu,
            "mag" => &mut topics.mag,
            other => {
                return Err(fail(format!("unknown role {other:?} (roles: imu, mag)")));
            }
        };
        if slot.replace(topic.to_owned()).is_some() {
            return Err(fail(format!("role {role:?} is given twice")));
        }
    }
    Ok(topics)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_topics(text).err().map(|e| e.error.to_string()).unwrap_or_default()
    }

    #[test]
    fn topics_parse_and_errors_name_the_flag() {
        let t = parse_topics("imu=/a, mag = /b").unwrap();
        assert_eq!((t.imu.as_deref(), t.mag.as_deref()), (Some("/a"), Some("/b")));
        assert!(err("gyro=/g").contains("--topics") && err("gyro=/g").contains("unknown role"));
        assert!(err("imu").contains("is not ROLE=TOPIC"));
        assert!(err("imu=").contains("empty topic"));
        assert!(err("imu=/a,imu=/b").contains("twice"));
    }

    #[test]
    fn topics_over_the_map_over_the_config() {
        let own = InputSpec { reorder_window_s: 0.1, ..InputSpec::default() };
        let map = InputSpec { reorder_window_s: 0.2, ..InputSpec::default() };
        let topics = Topics { imu: Some("/x".into()), mag: None };
        let o = InputOverride { map: Some(map), topics, file: None };
        let got = o.apply(Some(own.clone())).unwrap_or_default();
        assert_eq!((got.reorder_window_s, got.topics.imu.as_deref()), (0.2, Some("/x")));
        let none = InputOverride::default();
        assert_eq!(none.apply(Some(own.clone())), Some(own));
        assert_eq!(none.apply(None), None);
    }
}
