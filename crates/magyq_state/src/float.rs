//! Serde of an `f64` that may be NaN or ±∞ (JSON numbers cannot hold them): finite values as
//! numbers, the others as the strings `"NaN"`, `"inf"`, `"-inf"` (a NaN other than
//! `f64::NAN` as `"NaN:"` and its 16 hex digits, so every bit comes back). Use with
//! `#[serde(with = "magyq_state::float")]`; [`option`] does the same for `Option<f64>`.

use serde::de::Error;
use serde::{Deserialize, Deserializer, Serializer};

/// Serialises `v`.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    match *v {
        v if v.is_finite() => s.serialize_f64(v),
        v if v.is_nan() && v.to_bits() == f64::NAN.to_bits() => s.serialize_str("NaN"),
        v if v.is_nan() => s.serialize_str(&format!("NaN:{:016x}", v.to_bits())),
        v if v > 0.0 => s.serialize_str("inf"),
        _ => s.serialize_str("-inf"),
    }
}

/// Deserialises a value written by [`serialize`].
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let text = match serde_json::Value::deserialize(d)? {
        serde_json::Value::Number(n) => {
            return n.as_f64().ok_or_else(|| D::Error::custom("number out of range"));
        }
        serde_json::Value::String(t) => t,
        other => return Err(D::Error::custom(format!("expected a number, found {other}"))),
    };
    match text.as_str() {
        "NaN" => Ok(f64::NAN),
        "inf" => Ok(f64::INFINITY),
        "-inf" => Ok(f64::NEG_INFINITY),
        t => nan_with_bits(t).ok_or_else(|| {
            D::Error::custom(format!("expected a number or \"NaN\"/\"inf\"/\"-inf\", found {t:?}"))
        }),
    }
}

/// The NaN of a `"NaN:<16 hex digits>"` text.
fn nan_with_bits(text: &str) -> Option<f64> {
    let bits = u64::from_str_radix(text.strip_prefix("NaN:")?, 16).ok()?;
    Some(f64::from_bits(bits)).filter(|v| v.is_nan())
}

/// The same for `Option<f64>` (`null` is `None`).
pub mod option {
    use serde::{Deserialize, Deserializer, Serializer};

    #[derive(serde::Serialize, serde::Deserialize)]
    struct Wrap(#[serde(with = "super")] f64);

    /// Serialises `v`.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => super::serialize(v, s),
            None => s.serialize_none(),
        }
    }

    /// Deserialises a value written by [`serialize`].
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Option::<Wrap>::deserialize(d)?.map(|w| w.0))
    }
}

/// The same for `Vec<f64>` (diagnostics, which hold NaN where a value is not defined).
pub mod vec {
    use serde::ser::SerializeSeq;
    use serde::{Deserialize, Deserializer, Serializer};

    #[derive(serde::Deserialize)]
    struct Wrap(#[serde(with = "super")] f64);

    struct One(f64);

    impl serde::Serialize for One {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            super::serialize(&self.0, s)
        }
    }

    /// Serialises `v`.
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(v.len()))?;
        for &x in v {
            seq.serialize_element(&One(x))?;
        }
        seq.end()
    }

    /// Deserialises a value written by [`serialize`].
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Wrap>::deserialize(d)?.into_iter().map(|w| w.0).collect())
    }
}
