//! `extends = "base.toml"`: a config that states only the keys it changes.
//!
//! The overlay's tables merge into the base's key by key and its values replace the base's.
//! A part table with another `kind` replaces the base's part whole (the old kind's keys would
//! not fit the new one). An array of parts (`[[filter.updates]]`) is replaced by an array, or
//! changed element by element with tables keyed by index (`[filter.updates.2]` changes the
//! third update). The path is relative to the file that names it; a base may extend another
//! (at most [`MAX_DEPTH`] files, cycles refused).

use std::path::{Component, Path, PathBuf};

use toml::{Table, Value};

use crate::config::ConfigError;
use crate::config_locate::{line_col, locate};

/// The longest `extends` chain followed.
pub const MAX_DEPTH: usize = 8;

/// The key that names the base.
pub const EXTENDS: &str = "extends";

/// One file of a chain: how errors name it and its text.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The file (a path, or `embedded:configs/x.toml`).
    pub file: String,
    /// Its TOML text.
    pub text: String,
}

/// Reads the base `reference` named by `from_file`.
pub type Loader<'a> = dyn Fn(&str, &str) -> Result<Source, ConfigError> + 'a;

/// A config with its `extends` chain merged: the merged text, and the files, the config first.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The merged config (TOML, without `extends`).
    pub text: String,
    /// The config, then its base, then the base's base …
    pub sources: Vec<Source>,
}

impl Resolved {
    /// The file and 1-based line and column of the key `path` (`filter.updates[2].sigma`):
    /// in the first file of the chain that writes the key itself; None when none does.
    pub fn place(&self, path: &str) -> Option<(String, (usize, usize))> {
        let dotted = path.replace('[', ".").replace(']', "");
        let last = dotted.rsplit('.').find(|s| !s.is_empty()).unwrap_or_default().to_owned();
        for s in &self.sources {
            for p in [path, dotted.as_str()] {
                if let Some(b) = locate(&s.text, p)
                    && writes_key(&s.text[b..], &last)
                {
                    return Some((s.file.clone(), line_col(&s.text, b)));
                }
            }
        }
        None
    }
}

/// Whether `rest` starts with the key `key` (bare or quoted), or a table header holding it.
fn writes_key(rest: &str, key: &str) -> bool {
    let rest = rest.trim_start_matches(['[', ' ', '"', '\'']);
    rest.starts_with(key) || rest.contains(&format!(".{key}]"))
}

/// The base of a file on disk: `reference` relative to the directory of `from_file`.
pub fn disk_loader(reference: &str, from_file: &str) -> Result<Source, ConfigError> {
    let dir = Path::new(from_file).parent().unwrap_or(Path::new(""));
    let path = dir.join(reference);
    let file = path.display().to_string();
    let text = std::fs::read_to_string(&path)
        .map_err(|e| ConfigError::Read { file: file.clone(), reason: e.to_string() })?;
    Ok(Source { file, text })
}

/// `reference` relative to the directory of `from`, with `.` and `..` removed (for names of
/// embedded files, which no file system resolves).
pub fn join_normalised(from: &str, reference: &str) -> String {
    let mut out = PathBuf::new();
    let dir = Path::new(from).parent().unwrap_or(Path::new(""));
    for c in dir.join(reference).components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out.to_string_lossy().replace('\\', "/")
}

/// Follows the `extends` chain of `text` (read from `file`) with `load`; None when the config
/// names no base or is not TOML (then its own text is the config, with exact error lines).
pub fn resolve(text: &str, file: &str, load: &Loader<'_>) -> Result<Option<Resolved>, ConfigError> {
    // malformed TOML: the config parser reports it, at its line, as for any config
    let Ok(mut table) = toml::from_str::<Table>(text) else { return Ok(None) };
    if !table.contains_key(EXTENDS) {
        return Ok(None);
    }
    let mut sources = vec![Source { file: file.to_owned(), text: text.to_owned() }];
    let mut layers = Vec::new();
    loop {
        let current = sources.last().map_or(file, |s| s.file.as_str()).to_owned();
        let Some(reference) = table.remove(EXTENDS) else {
            layers.push(table);
            break;
        };
        let Value::String(reference) = reference else {
            return Err(key_error(&current, sources.last(), "must be a file path (a string)"));
        };
        layers.push(table);
        if sources.len() >= MAX_DEPTH {
            return Err(key_error(&current, sources.last(), "chain longer than 8 files"));
        }
        let base = load(&reference, &current)?;
        if sources.iter().any(|s| s.file == base.file) {
            let msg = format!("{} extends itself through {reference}", base.file);
            return Err(key_error(&current, sources.last(), &msg));
        }
        table = parse_table(&base.text, &base.file)?;
        sources.push(base);
    }
    // layers: the config first, the last base last; merge from the bottom up
    let mut merged = layers.pop().unwrap_or_default();
    while let Some(over) = layers.pop() {
        let file = &sources[layers.len()].file;
        merge(&mut merged, over, "", file)?;
    }
    let text = toml::to_string(&merged).map_err(|e| ConfigError::Parse {
        file: file.to_owned(),
        line: 1,
        column: 1,
        message: format!("merged config: {e}"),
    })?;
    Ok(Some(Resolved { text, sources }))
}

/// The text of `text` with its `extends` chain merged (itself when it names no base), read
/// from disk relative to `file`.
pub fn resolve_from_disk(text: &str, file: &str) -> Result<String, ConfigError> {
    Ok(resolve(text, file, &disk_loader)?.map_or_else(|| text.to_owned(), |r| r.text))
}

fn parse_table(text: &str, file: &str) -> Result<Table, ConfigError> {
    toml::from_str::<Table>(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
        ConfigError::Parse {
            file: file.to_owned(),
            line,
            column,
            message: e.message().trim().to_owned(),
        }
    })
}

/// An error at the `extends` key of `source`.
fn key_error(file: &str, source: Option<&Source>, message: &str) -> ConfigError {
    let (line, column) = source
        .and_then(|s| locate(&s.text, EXTENDS).map(|b| line_col(&s.text, b)))
        .unwrap_or((1, 1));
    ConfigError::Parse {
        file: file.to_owned(),
        line,
        column,
        message: format!("{EXTENDS}: {message}"),
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() { key.to_owned() } else { format!("{path}.{key}") }
}

/// Whether the overlay table `over` changes the same part as `base` (no `kind`, or the same).
fn same_kind(base: &Table, over: &Table) -> bool {
    over.get("kind").is_none_or(|k| base.get("kind") == Some(k))
}

/// Merges `over` (from `file`) into `base` at key path `path`.
fn merge(base: &mut Table, over: Table, path: &str, file: &str) -> Result<(), ConfigError> {
    let error = |p: &str, message: String| ConfigError::Parse {
        file: file.to_owned(),
        line: 1,
        column: 1,
        message: format!("{p}: {message}"),
    };
    for (key, value) in over {
        let p = join(path, &key);
        match (base.get_mut(&key), value) {
            (Some(Value::Table(b)), Value::Table(o)) if same_kind(b, &o) => merge(b, o, &p, file)?,
            (Some(Value::Array(items)), Value::Table(o)) => {
                let n = items.len();
                for (index, v) in o {
                    let i: usize = index.parse().map_err(|_| {
                        error(
                            &p,
                            format!("an array is changed by tables keyed by index, not `{index}`"),
                        )
                    })?;
                    let item = items.get_mut(i).ok_or_else(|| {
                        error(&p, format!("index {i}, but the base has {n} elements"))
                    })?;
                    match (item, v) {
                        (Value::Table(b), Value::Table(o)) if same_kind(b, &o) => {
                            merge(b, o, &format!("{p}[{i}]"), file)?
                        }
                        (item, v) => *item = v,
                    }
                }
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
    Ok(())
}
