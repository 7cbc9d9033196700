//! Config keys named by their TOML path (`filter.updates[2].sigma_ut`), read and set in a
//! format-preserving document (comments and layout of the base file are kept).
//!
//! A path is keys joined by `.`, each optionally followed by `[i]` indexes: `[i]` selects the
//! i-th table of an array of tables (`[[filter.updates]]`) or the i-th element of an array.
//! A tuned key must hold a float, or an array of floats: a whole array is set to one value
//! (all elements equal; its elements must be equal in the base), one element with `key[i]`.

use std::fmt;

use toml_edit::{DocumentMut, Item, Table, Value};

/// One step of a [`ConfigPath`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(String),
    /// An index into an array or an array of tables.
    Index(usize),
}

/// A parsed key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigPath {
    text: String,
    segments: Vec<Segment>,
}

/// A key path is malformed, missing from the config, or names a value that cannot be tuned.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct KeyError {
    /// The path as written.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

fn key_err(path: &str, reason: impl Into<String>) -> KeyError {
    KeyError { path: path.to_owned(), reason: reason.into() }
}

impl ConfigPath {
    /// Parses `a.b[2].c`; keys are `[A-Za-z0-9_-]+`.
    pub fn parse(text: &str) -> Result<Self, KeyError> {
        let err = |r: &str| {
            key_err(text, format!("not a key path ({r}); write e.g. filter.updates[2].sigma_ut"))
        };
        let mut segments = Vec::new();
        let mut chars = text.chars().peekable();
        let mut expect_key = true;
        while let Some(&c) = chars.peek() {
            if expect_key {
                let mut key = String::new();
                while let Some(&c) = chars.peek() {
                    if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                        key.push(c);
                        chars.next();
                    } else {
                        break;
                    }
                }
                if key.is_empty() {
                    return Err(err(&format!("expected a key at {c:?}")));
                }
                segments.push(Segment::Key(key));
                expect_key = false;
            } else if c == '.' {
                chars.next();
                expect_key = true;
            } else if c == '[' {
                chars.next();
                let mut digits = String::new();
                while let Some(&d) = chars.peek() {
                    if d.is_ascii_digit() {
                        digits.push(d);
                        chars.next();
                    } else {
                        break;
                    }
                }
                if chars.next() != Some(']') || digits.is_empty() {
                    return Err(err("an index is written [0], [1], …"));
                }
                let i = digits.parse().map_err(|_| err("index too large"))?;
                segments.push(Segment::Index(i));
            } else {
                return Err(err(&format!("unexpected {c:?}")));
            }
        }
        if expect_key {
            return Err(err(if segments.is_empty() { "empty" } else { "ends with '.'" }));
        }
        Ok(Self { text: text.to_owned(), segments })
    }

    /// The path as written.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The first key (`filter`, `input`, `name`, …).
    pub fn root_key(&self) -> &str {
        match self.segments.first() {
            Some(Segment::Key(k)) => k,
            _ => "",
        }
    }
}

impl fmt::Display for ConfigPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// What a tunable key holds in the base config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tunable {
    /// A float.
    Scalar(f64),
    /// An array of `len` floats, all equal to `value`.
    Array {
        /// Number of elements.
        len: usize,
        /// Their common value.
        value: f64,
    },
}

impl Tunable {
    /// The value the tuner starts from.
    pub fn value(&self) -> f64 {
        match *self {
            Tunable::Scalar(v) | Tunable::Array { value: v, .. } => v,
        }
    }
}

/// A config file as an editable, format-preserving TOML document.
#[derive(Debug, Clone)]
pub struct ConfigDoc {
    doc: DocumentMut,
}

enum Node<'a> {
    Item(&'a mut Item),
    Table(&'a mut Table),
    Value(&'a mut Value),
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::InlineTable(_) => "a table",
    }
}

impl ConfigDoc {
    /// Parses TOML text (syntax only; the config is validated when built).
    pub fn parse(text: &str) -> Result<Self, String> {
        text.parse::<DocumentMut>().map(|doc| Self { doc }).map_err(|e| e.to_string())
    }

    fn walk(&mut self, path: &ConfigPath) -> Result<&mut Value, KeyError> {
        let p = path.as_str();
        let mut node = Node::Table(self.doc.as_table_mut());
        let mut here = String::new();
        for seg in &path.segments {
            let missing = |what: &str, here: &str| {
                let at = if here.is_empty() { "the top level".to_owned() } else { here.to_owned() };
                key_err(p, format!("{what} not found under {at} of the base config"))
            };
            node = match (node, seg) {
                (Node::Table(t), Segment::Key(k)) => {
                    Node::Item(t.get_mut(k).ok_or_else(|| missing(&format!("key {k:?}"), &here))?)
                }
                (Node::Item(Item::Table(t)), Segment::Key(k)) => {
                    Node::Item(t.get_mut(k).ok_or_else(|| missing(&format!("key {k:?}"), &here))?)
                }
                (Node::Item(Item::Value(Value::InlineTable(t))), Segment::Key(k))
                | (Node::Value(Value::InlineTable(t)), Segment::Key(k)) => {
                    Node::Value(t.get_mut(k).ok_or_else(|| missing(&format!("key {k:?}"), &here))?)
                }
                (Node::Item(Item::ArrayOfTables(a)), Segment::Index(i)) => {
                    let n = a.len();
                    Node::Table(a.get_mut(*i).ok_or_else(|| {
                        key_err(p, format!("{here} has {n} tables, no [{i}] (indexes start at 0)"))
                    })?)
                }
                (Node::Item(Item::Value(Value::Array(a))), Segment::Index(i))
                | (Node::Value(Value::Array(a)), Segment::Index(i)) => {
                    let n = a.len();
                    Node::Value(a.get_mut(*i).ok_or_else(|| {
                        key_err(
                            p,
                            format!("{here} has {n} elements, no [{i}] (indexes start at 0)"),
                        )
                    })?)
                }
                (n, seg) => {
                    let what = match n {
                        Node::Table(_) | Node::Item(Item::Table(_)) => "a table".to_owned(),
                        Node::Item(Item::ArrayOfTables(_)) => "an array of tables".to_owned(),
                        Node::Item(Item::Value(v)) | Node::Value(v) => type_name(v).to_owned(),
                        Node::Item(Item::None) => "empty".to_owned(),
                    };
                    let step = match seg {
                        Segment::Key(k) => format!("key {k:?}"),
                        Segment::Index(i) => format!("index [{i}]"),
                    };
                    return Err(key_err(p, format!("{here} is {what}: it has no {step}")));
                }
            };
            match seg {
                Segment::Key(k) if here.is_empty() => here.push_str(k),
                Segment::Key(k) => {
                    here.push('.');
                    here.push_str(k);
                }
                Segment::Index(i) => here.push_str(&format!("[{i}]")),
            }
        }
        match node {
            Node::Item(Item::Value(v)) | Node::Value(v) => Ok(v),
            Node::Item(Item::ArrayOfTables(_)) => {
                Err(key_err(p, "is an array of tables, not a number: add an index and a key"))
            }
            _ => Err(key_err(p, "is a table, not a number")),
        }
    }

    /// What `path` holds: a float or an array of equal floats; anything else is an error.
    pub fn tunable(&mut self, path: &ConfigPath) -> Result<Tunable, KeyError> {
        let p = path.as_str().to_owned();
        let v = self.walk(path)?;
        match v {
            Value::Float(f) => Ok(Tunable::Scalar(*f.value())),
            Value::Integer(_) => Err(key_err(
                &p,
                "is an integer; only float keys are tuned (write it as a float, e.g. 2.0, if it is a real quantity)",
            )),
            Value::Array(a) => {
                let mut floats = Vec::new();
                for (i, e) in a.iter().enumerate() {
                    match e {
                        Value::Float(f) => floats.push(*f.value()),
                        other => {
                            return Err(key_err(
                                &p,
                                format!("element [{i}] is {}, not a float", type_name(other)),
                            ));
                        }
                    }
                }
                let Some(&first) = floats.first() else {
                    return Err(key_err(&p, "is an empty array"));
                };
                if floats.iter().any(|&f| f.to_bits() != first.to_bits()) {
                    return Err(key_err(
                        &p,
                        format!(
                            "array elements differ ({floats:?}): a whole array is tuned as one value; tune one element with {p}[i]"
                        ),
                    ));
                }
                Ok(Tunable::Array { len: floats.len(), value: first })
            }
            other => Err(key_err(&p, format!("is {}, not a float", type_name(other)))),
        }
    }

    /// Sets the float (or every element of the float array) at `path`, keeping its comments.
    pub fn set(&mut self, path: &ConfigPath, value: f64) -> Result<(), KeyError> {
        self.tunable(path)?;
        let v = self.walk(path)?;
        match v {
            Value::Array(a) => {
                for e in a.iter_mut() {
                    replace_float(e, value);
                }
            }
            other => replace_float(other, value),
        }
        Ok(())
    }

    /// Sets the top-level string `key` (e.g. `name`), keeping its comments.
    pub fn set_string(&mut self, key: &str, text: &str) -> Result<(), KeyError> {
        match self.doc.get_mut(key) {
            Some(Item::Value(v @ Value::String(_))) => {
                let decor = v.decor().clone();
                *v = Value::from(text);
                *v.decor_mut() = decor;
                Ok(())
            }
            _ => Err(key_err(key, "no top-level string of that name")),
        }
    }

    /// The document as TOML text.
    pub fn to_text(&self) -> String {
        self.doc.to_string()
    }
}

fn replace_float(v: &mut Value, x: f64) {
    let decor = v.decor().clone();
    *v = Value::from(x);
    *v.decor_mut() = decor;
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"# a comment on top
name = "t"
[filter]
kind = "ekf"
count = 3
[filter.process]
noise = [5e-4, 5e-4, 5e-4]   # per axis
mixed = [1.0, 2.0]
table = { a = 1.5 }
[[filter.updates]]
kind = "a"
sigma = 0.5                  # the first
[[filter.updates]]
kind = "b"
sigma = 3.0                  # the second
"#;

    fn p(s: &str) -> ConfigPath {
        ConfigPath::parse(s).unwrap()
    }

    #[test]
    fn paths_parse_keys_and_indexes() {
        assert_eq!(
            p("filter.updates[2].sigma_ut").segments(),
            [
                Segment::Key("filter".into()),
                Segment::Key("updates".into()),
                Segment::Index(2),
                Segment::Key("sigma_ut".into())
            ]
        );
        assert_eq!(p("a.b[0][1]").segments().len(), 4);
        assert_eq!(p("input.x").root_key(), "input");
        for bad in ["", "a.", ".a", "a[", "a[x]", "a..b", "a b", "a[]"] {
            assert!(ConfigPath::parse(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn reads_and_sets_nested_tables_arrays_of_tables_and_elements() {
        let mut d = ConfigDoc::parse(BASE).unwrap();
        assert_eq!(d.tunable(&p("filter.updates[1].sigma")).unwrap(), Tunable::Scalar(3.0));
        assert_eq!(
            d.tunable(&p("filter.process.noise")).unwrap(),
            Tunable::Array { len: 3, value: 5e-4 }
        );
        assert_eq!(d.tunable(&p("filter.process.mixed[1]")).unwrap(), Tunable::Scalar(2.0));
        assert_eq!(d.tunable(&p("filter.process.table.a")).unwrap(), Tunable::Scalar(1.5));
        d.set(&p("filter.updates[1].sigma"), 2.25).unwrap();
        d.set(&p("filter.process.noise"), 1e-3).unwrap();
        d.set(&p("filter.process.mixed[0]"), 7.5).unwrap();
        d.set(&p("filter.process.table.a"), 0.25).unwrap();
        let text = d.to_text();
        let v: toml::Value = toml::from_str(&text).unwrap();
        assert_eq!(v["filter"]["updates"][1]["sigma"].as_float(), Some(2.25));
        assert_eq!(v["filter"]["updates"][0]["sigma"].as_float(), Some(0.5), "other table kept");
        let noise: Vec<f64> = v["filter"]["process"]["noise"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect();
        assert_eq!(noise, [1e-3, 1e-3, 1e-3]);
        assert_eq!(v["filter"]["process"]["mixed"][0].as_float(), Some(7.5));
        assert_eq!(v["filter"]["process"]["mixed"][1].as_float(), Some(2.0));
        assert_eq!(v["filter"]["process"]["table"]["a"].as_float(), Some(0.25));
        assert!(text.contains("# a comment on top") && text.contains("# the second"), "{text}");
        assert!(text.contains("# per axis"), "{text}");
        d.set_string("name", "t_tuned").unwrap();
        assert!(d.to_text().contains("name = \"t_tuned\""));
    }

    #[test]
    fn errors_name_the_path_and_the_reason() {
        let mut d = ConfigDoc::parse(BASE).unwrap();
        let e = |d: &mut ConfigDoc, s: &str| d.tunable(&p(s)).unwrap_err().to_string();
        let m = e(&mut d, "filter.updates[2].sigma");
        assert!(m.starts_with("filter.updates[2].sigma: ") && m.contains("has 2 tables"), "{m}");
        let m = e(&mut d, "filter.proces.noise");
        assert!(m.contains("key \"proces\" not found under filter"), "{m}");
        let m = e(&mut d, "filter.count");
        assert!(m.contains("integer"), "{m}");
        let m = e(&mut d, "filter.kind");
        assert!(m.contains("is a string"), "{m}");
        let m = e(&mut d, "filter.process.mixed");
        assert!(m.contains("elements differ") && m.contains("mixed[i]"), "{m}");
        let m = e(&mut d, "filter.process.noise[3]");
        assert!(m.contains("has 3 elements"), "{m}");
        let m = e(&mut d, "filter.updates");
        assert!(m.contains("array of tables"), "{m}");
        let m = e(&mut d, "filter.updates.sigma");
        assert!(m.contains("no key \"sigma\""), "{m}");
        let m = e(&mut d, "filter.kind[0]");
        assert!(m.contains("filter.kind is a string"), "{m}");
        assert!(d.set(&p("nope"), 1.0).is_err());
    }
}
