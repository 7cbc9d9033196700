//! Markdown of a comparison: one row per recording, a mean row, and the mean table.

use std::fmt::Write;

use super::cells::{
    bold, broad_cell, broad_means_cell, deg, header, row, tyrex_cell, tyrex_means_cell,
};
use crate::compare::{CompareReport, ConfigMeans, RunOutcome};
use magyq_io::ScoreMask;

fn cell(o: Option<&RunOutcome>, tyrex: bool) -> String {
    let Some(o) = o else { return "–".to_owned() };
    match (o.ok(), tyrex) {
        (None, _) => "error".to_owned(),
        (Some(s), false) => s.broad.as_ref().map_or_else(|| "no truth".to_owned(), broad_cell),
        (Some(s), true) => s.tyrex.as_ref().map_or_else(|| "no truth".to_owned(), tyrex_cell),
    }
}

fn per_recording(report: &CompareReport, tyrex: bool, means: &[ConfigMeans]) -> String {
    let mut cols = vec!["recording".to_owned()];
    cols.extend(report.configs.iter().map(|c| c.name.clone()));
    let mut s = header(&cols);
    for r in &report.recordings {
        let mut cells = vec![r.name.clone()];
        cells.extend(
            report.configs.iter().map(|c| cell(r.runs.iter().find(|o| o.config == c.name), tyrex)),
        );
        s.push_str(&row(&cells));
    }
    let mut cells = vec![bold(&format!("mean ({})", report.recordings.len()))];
    cells.extend(means.iter().map(|m| {
        let v = if tyrex {
            m.tyrex.as_ref().map(tyrex_means_cell)
        } else {
            m.broad.as_ref().map(broad_means_cell)
        };
        bold(&v.unwrap_or_default())
    }));
    s.push_str(&row(&cells));
    s
}

/// The mean table: one row per config with the BROAD means (and tyrex mean angle if scored),
/// ns/sample and the number of runs.
pub fn means_markdown(means: &[ConfigMeans]) -> String {
    let tyrex = means.iter().any(|m| m.tyrex.is_some());
    let mut cols: Vec<String> = ["config", "total RMSE °", "heading RMSE °", "inclination RMSE °"]
        .map(String::from)
        .to_vec();
    if tyrex {
        cols.push("mean angle °".to_owned());
    }
    cols.extend(["ns/sample", "runs"].map(String::from));
    let mut s = header(&cols);
    for m in means {
        let b = |f: fn(&crate::BroadMeans) -> f64| {
            m.broad.as_ref().map_or_else(|| "–".to_owned(), |b| deg(f(b)))
        };
        let mut cells = vec![
            m.config.clone(),
            b(|b| b.total_rmse_deg),
            b(|b| b.heading_rmse_deg),
            b(|b| b.inclination_rmse_deg),
        ];
        if tyrex {
            cells.push(m.tyrex.as_ref().map_or_else(|| "–".to_owned(), tyrex_means_cell));
        }
        cells.push(if m.ns_per_sample.is_finite() {
            format!("{:.0}", m.ns_per_sample)
        } else {
            "–".to_owned()
        });
        let failed =
            if m.n_failed > 0 { format!(" ({} failed)", m.n_failed) } else { String::new() };
        cells.push(format!("{}{failed}", m.n_runs));
        s.push_str(&row(&cells));
    }
    s
}

/// Which samples the recordings' scores cover, for a table heading: `None` when every readable
/// recording is scored on BROAD's movement mask, ` over <samples>` when they share one mask,
/// else ` over each recording's scored samples: <samples> (a, b); <samples> (c)`.
fn scored_samples(report: &CompareReport) -> Option<String> {
    let mut groups: Vec<(&ScoreMask, Vec<&str>)> = Vec::new();
    for r in &report.recordings {
        let Some(m) = &r.score_mask else { continue };
        match groups.iter_mut().find(|(g, _)| *g == m) {
            Some((_, names)) => names.push(&r.name),
            None => groups.push((m, vec![&r.name])),
        }
    }
    match groups.as_slice() {
        [] => None,
        [(ScoreMask::BroadMovement, _)] => None,
        [(m, _)] => Some(format!(" over {}", m.samples())),
        _ => {
            let parts: Vec<String> = groups
                .iter()
                .map(|(m, names)| format!("{} ({})", m.samples(), names.join(", ")))
                .collect();
            Some(format!(" over each recording's scored samples: {}", parts.join("; ")))
        }
    }
}

/// The comparison as markdown: per-recording table(s) with a mean row, the mean table with
/// ns/sample, and the failed runs.
pub fn compare_markdown(report: &CompareReport) -> String {
    let means = report.means();
    let tyrex = means.iter().any(|m| m.tyrex.is_some());
    let mut s = String::new();
    let scored = scored_samples(report);
    let rmse = match &scored {
        None => "BROAD RMSE per recording, total / heading / inclination (°):".to_owned(),
        Some(over) => {
            format!("RMSE against truth per recording{over}, total / heading / inclination (°):")
        }
    };
    let _ = writeln!(s, "{rmse}\n");
    s.push_str(&per_recording(report, false, &means));
    if tyrex {
        let over = scored.unwrap_or_else(|| " over movement samples".to_owned());
        let _ = writeln!(s, "\ntyrex mean error angle per recording{over} (°):\n");
        s.push_str(&per_recording(report, true, &means));
    }
    let _ = writeln!(s, "\nMean over recordings (filter time only in ns/sample):\n");
    s.push_str(&means_markdown(&means));
    let failures = report.failures();
    if !failures.is_empty() {
        let _ = writeln!(s, "\nFailed runs:\n");
        for (rec, cfg, e) in failures {
            let _ = writeln!(s, "- {rec} × {cfg}: {e}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::RecordingReport;

    fn rec(name: &str, mask: ScoreMask) -> RecordingReport {
        RecordingReport {
            name: name.to_owned(),
            description: String::new(),
            samples: 1,
            scored_samples: mask.samples(),
            score_mask: Some(mask),
            runs: Vec::new(),
        }
    }

    #[test]
    fn mixed_recordings_name_each_mask() {
        let mut report = CompareReport { configs: Vec::new(), recordings: Vec::new() };
        report.recordings.push(rec("b1", ScoreMask::BroadMovement));
        assert_eq!(scored_samples(&report), None);
        report.recordings.push(rec("sim", ScoreMask::AllWithTruth));
        report.recordings.push(rec("b2", ScoreMask::BroadMovement));
        let md = compare_markdown(&report);
        assert!(
            md.starts_with(
                "RMSE against truth per recording over each recording's scored samples: \
                 movement samples (b1, b2); every sample with truth (no movement mask) (sim), \
                 total / heading / inclination (°):"
            ),
            "{md}"
        );
    }
}
