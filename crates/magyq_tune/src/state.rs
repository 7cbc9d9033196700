//! The resumable state file (`--state FILE`): every evaluated point with its per-recording
//! scores, per subset (all recordings, a fold's training set, a held-out fold).
//!
//! Values and scores are stored with their exact bit patterns (hex), so a replayed evaluation
//! returns the very same numbers and the deterministic optimiser retraces the same path: a
//! resumed run gives the result of an uninterrupted one. The file is rewritten atomically after
//! every new evaluation and carries a digest of what it belongs to (spec, base config, seed,
//! folds, recordings); a file with another digest is refused.

use std::collections::HashMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::TuneError;

const FORMAT: &str = "magyq-tune-state 1";

/// One recording's score at a point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredScore {
    /// Score (degrees; the failure penalty for a failed run).
    pub score: f64,
    /// `score`'s bits, hex.
    pub bits: String,
    /// Why the run failed, when it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// One evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredEval {
    /// Which recordings were scored (`all`, `train 2`, `held-out 2`).
    pub subset: String,
    /// The parameter values.
    pub values: Vec<f64>,
    /// Their bits, hex.
    pub bits: Vec<String>,
    /// Per recording of the subset, in subset order.
    pub scores: Vec<StoredScore>,
    /// Wall time of the evaluation, s.
    pub seconds: f64,
}

#[derive(Serialize, Deserialize)]
struct File {
    format: String,
    digest: String,
    evaluations: Vec<StoredEval>,
}

/// Hex of an f64's bits.
pub fn hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn unhex(s: &str) -> Option<f64> {
    u64::from_str_radix(s, 16).ok().map(f64::from_bits)
}

/// FNV-1a, 64 bit: the digest of what a state file belongs to.
pub fn digest(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// Evaluations of this run: replayed from the file, new ones appended (and saved).
#[derive(Debug)]
pub struct Store {
    path: Option<PathBuf>,
    digest: String,
    evaluations: Vec<StoredEval>,
    index: HashMap<(String, Vec<u64>), usize>,
    /// Merged from shard states: replays only, evaluates nothing.
    sealed: bool,
}

fn key(subset: &str, values: &[f64]) -> (String, Vec<u64>) {
    (subset.to_owned(), values.iter().map(|v| v.to_bits()).collect())
}

impl Store {
    /// A store without a file.
    pub fn in_memory() -> Self {
        Self {
            path: None,
            digest: String::new(),
            evaluations: Vec::new(),
            index: HashMap::new(),
            sealed: false,
        }
    }

    /// Opens (or starts) the state file `path` for a run with `digest`.
    pub fn open(path: PathBuf, digest: &str) -> Result<Self, TuneError> {
        let file = path.display().to_string();
        let mut store =
            Self { path: Some(path.clone()), digest: digest.to_owned(), ..Self::in_memory() };
        if !path.exists() {
            return Ok(store);
        }
        let err = |reason: String| TuneError::State { file: file.clone(), reason };
        let text = std::fs::read_to_string(&path).map_err(|e| err(e.to_string()))?;
        let f: File =
            serde_json::from_str(&text).map_err(|e| err(format!("not a tune state file: {e}")))?;
        if f.format != FORMAT {
            return Err(err(format!("format {:?}, expected {FORMAT:?}", f.format)));
        }
        if f.digest != digest {
            return Err(err(format!(
                "belongs to another run (digest {} ≠ {digest}: spec, base config, seed, --cv or recordings differ); delete it or give another --state",
                f.digest
            )));
        }
        for (i, e) in f.evaluations.into_iter().enumerate() {
            let values: Option<Vec<f64>> = e.bits.iter().map(|b| unhex(b)).collect();
            let scores: Option<Vec<f64>> = e.scores.iter().map(|s| unhex(&s.bits)).collect();
            let (Some(values), Some(scores)) = (values, scores) else {
                return Err(err(format!("evaluation {i}: malformed bits")));
            };
            let mut e = e;
            e.values = values;
            for (s, v) in e.scores.iter_mut().zip(scores) {
                s.score = v;
            }
            store.index.insert(key(&e.subset, &e.values), store.evaluations.len());
            store.evaluations.push(e);
        }
        Ok(store)
    }

    /// The union of the shard states `parts` of one run (each with `digest`), in memory and
    /// sealed: a protocol on it replays every evaluation and refuses to compute one that no
    /// part holds. Two parts holding the same evaluation must agree bit for bit.
    pub fn merge(parts: &[PathBuf], digest: &str) -> Result<Self, TuneError> {
        if parts.is_empty() {
            return Err(TuneError::Data("no shard state to merge".into()));
        }
        let mut out = Self { digest: digest.to_owned(), sealed: true, ..Self::in_memory() };
        for part in parts {
            if !part.exists() {
                return Err(TuneError::State {
                    file: part.display().to_string(),
                    reason: "no such shard state".into(),
                });
            }
            let one = Self::open(part.clone(), digest)?;
            for e in one.evaluations {
                let k = key(&e.subset, &e.values);
                match out.index.get(&k).map(|&i| &out.evaluations[i]) {
                    Some(prev) => {
                        let same = prev.scores.len() == e.scores.len()
                            && prev.scores.iter().zip(&e.scores).all(|(a, b)| a.bits == b.bits);
                        if !same {
                            return Err(TuneError::State {
                                file: part.display().to_string(),
                                reason: format!(
                                    "`{}` at {:?} scores differently in another part",
                                    e.subset, e.values
                                ),
                            });
                        }
                    }
                    None => {
                        out.index.insert(k, out.evaluations.len());
                        out.evaluations.push(e);
                    }
                }
            }
        }
        Ok(out)
    }

    /// True for a store merged from shard states (replay only).
    pub fn is_sealed(&self) -> bool {
        self.sealed
    }

    /// The stored evaluation of `values` on `subset`.
    pub fn lookup(&self, subset: &str, values: &[f64]) -> Option<StoredEval> {
        let i = *self.index.get(&key(subset, values))?;
        self.evaluations.get(i).cloned()
    }

    /// Adds an evaluation and rewrites the file.
    pub fn insert(&mut self, e: StoredEval) -> Result<(), TuneError> {
        self.index.insert(key(&e.subset, &e.values), self.evaluations.len());
        self.evaluations.push(e);
        self.save()
    }

    fn save(&self) -> Result<(), TuneError> {
        let Some(path) = &self.path else { return Ok(()) };
        let f = File {
            format: FORMAT.to_owned(),
            digest: self.digest.clone(),
            evaluations: self.evaluations.clone(),
        };
        let err = |reason: String| TuneError::State { file: path.display().to_string(), reason };
        let text = serde_json::to_string(&f).map_err(|e| err(e.to_string()))?;
        magyq_eval::write_atomic(path, format!("{text}\n").as_bytes())
            .map_err(|e| err(e.to_string()))
    }

    /// Evaluations held (replayable and new).
    pub fn len(&self) -> usize {
        self.evaluations.len()
    }

    /// True when nothing is held.
    pub fn is_empty(&self) -> bool {
        self.evaluations.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip_exactly_and_digests_differ() {
        for x in [0.1, 1.0 / 3.0, 5e-4, f64::MIN_POSITIVE, 180.0] {
            assert_eq!(unhex(&hex(x)).map(f64::to_bits), Some(x.to_bits()));
        }
        assert_ne!(digest(&["ab", "c"]), digest(&["a", "bc"]));
        assert_eq!(digest(&["x"]), digest(&["x"]));
    }

    #[test]
    fn a_saved_store_replays_and_refuses_another_digest() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.json");
        let mut s = Store::open(path.clone(), "d1").unwrap();
        let v = [1.0 / 3.0, 2e-4];
        s.insert(StoredEval {
            subset: "all".into(),
            values: v.to_vec(),
            bits: v.iter().map(|&x| hex(x)).collect(),
            scores: vec![StoredScore { score: 0.1 + 0.2, bits: hex(0.1 + 0.2), error: None }],
            seconds: 0.5,
        })
        .unwrap();
        let r = Store::open(path.clone(), "d1").unwrap();
        assert_eq!(r.len(), 1);
        let e = r.lookup("all", &v).unwrap();
        assert_eq!(e.scores[0].score.to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(r.lookup("train 1", &v).is_none());
        let e = Store::open(path.clone(), "d2").unwrap_err().to_string();
        assert!(e.contains("another run"), "{e}");
        std::fs::write(&path, "{").unwrap();
        assert!(Store::open(path, "d1").is_err());
    }
}
