//! [`ScoreMask`]: which samples with truth an input's metrics count, named for summaries.

use crate::csv_map::CsvMapping;

/// Which samples with truth a run is scored on.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ScoreMask {
    /// BROAD's movement mask: the benchmark's own metric.
    BroadMovement,
    /// Every sample with truth: the recording marks no movement or metric window.
    #[default]
    AllWithTruth,
    /// Samples with truth selected by the input's mapping, in words (`where column ok is 1`).
    Mapped(String),
}

impl ScoreMask {
    /// The mask of a CSV mapping's truth columns (`scored`, `scored_from_s`, `scored_until_s`).
    pub fn of_mapping(m: &CsvMapping) -> Self {
        let Some(t) = &m.truth else { return Self::AllWithTruth };
        let mut parts = Vec::new();
        if let Some(c) = &t.scored {
            parts.push(format!("where column {c} is 1"));
        }
        match (t.scored_from_s, t.scored_until_s) {
            (Some(a), Some(b)) => parts.push(format!("with {a} s ≤ t ≤ {b} s")),
            (Some(a), None) => parts.push(format!("with t ≥ {a} s")),
            (None, Some(b)) => parts.push(format!("with t ≤ {b} s")),
            (None, None) => {}
        }
        if parts.is_empty() { Self::AllWithTruth } else { Self::Mapped(parts.join(" and ")) }
    }

    /// Which samples it covers, in words (`movement samples`, `every sample with truth (no
    /// movement mask)`, `samples with truth where column ok is 1`).
    pub fn samples(&self) -> String {
        match self {
            Self::BroadMovement => "movement samples".to_owned(),
            Self::AllWithTruth => "every sample with truth (no movement mask)".to_owned(),
            Self::Mapped(how) => format!("samples with truth {how}"),
        }
    }

    /// The metric's name with the samples it covers: `BROAD RMSE over 120 movement samples`,
    /// or `RMSE against truth over 120 samples with truth (…)`.
    pub fn describe(&self, n_scored: u64) -> String {
        match self {
            Self::BroadMovement => format!("BROAD RMSE over {n_scored} movement samples"),
            Self::AllWithTruth => format!(
                "RMSE against truth over {n_scored} samples with truth (all samples: this \
                 recording has no movement mask)"
            ),
            Self::Mapped(how) => {
                format!("RMSE against truth over {n_scored} samples with truth {how}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mapping_names_its_mask() {
        let m: CsvMapping = toml::from_str(
            "time = { column = \"t\" }\n\
             truth = { columns = [\"a\", \"b\", \"c\", \"d\"], scored = \"move\", \
             scored_from_s = 5.0 }",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let d = ScoreMask::of_mapping(&m).describe(7);
        assert_eq!(
            d,
            "RMSE against truth over 7 samples with truth where column move is 1 and with t ≥ 5 s"
        );
        assert!(ScoreMask::default().describe(3).contains("no movement mask"));
        assert!(ScoreMask::BroadMovement.describe(3).starts_with("BROAD RMSE over 3 movement"));
    }
}
