//! Markdown tables of a [`TuneReport`].

use std::fmt::Write as _;

use crate::protocol::{Score, TuneReport};

fn deg(x: f64) -> String {
    if x.is_finite() { format!("{x:.3}") } else { "–".to_owned() }
}

fn value(x: f64) -> String {
    format!("{x:.4e}")
}

fn cells(s: &Score, datasets: &[String]) -> String {
    let mut out = format!("{} |", deg(s.objective));
    for d in datasets {
        let m = s.datasets.iter().find(|m| &m.dataset == d);
        let _ = write!(out, " {} |", m.map_or("–".to_owned(), |m| deg(m.mean)));
    }
    let _ = write!(out, " {} |", s.failed_runs);
    out
}

/// The summary, parameter, fold and per-recording tables.
pub fn tune_markdown(r: &TuneReport) -> String {
    let names: Vec<String> = r.datasets.iter().map(|d| d.name.clone()).collect();
    let mut md = String::new();
    let weights: Vec<String> =
        r.datasets.iter().map(|d| format!("{} × {}", d.weight, d.name)).collect();
    let _ = writeln!(
        md,
        "Objective = {} (BROAD: mean over trials of the total RMSE; tyrex: mean over trials of the mean error angle; degrees; a failed run scores the penalty). Lower is better.\n",
        weights.join(" + ")
    );
    let _ = write!(md, "| score | objective |");
    for d in &names {
        let _ = write!(md, " {d} |");
    }
    let _ = writeln!(md, " failed runs |");
    let _ = writeln!(md, "|---|---:|{}---:|", "---:|".repeat(names.len()));
    let _ = writeln!(md, "| base config (untuned) | {}", cells(&r.base, &names));
    let _ = writeln!(
        md,
        "| in-sample (tuned on all, scored on all) | {}",
        cells(&r.in_sample.score, &names)
    );
    if let Some(cv) = &r.cv {
        let _ = writeln!(
            md,
            "| {}-fold CV (each recording scored by values tuned without its fold) | {}",
            cv.k,
            cells(&cv.score, &names)
        );
    }
    if let Some(s) = &r.sensitivity {
        let _ = writeln!(
            md,
            "| sensitivity: in-sample values × U({:.2}, {:.2}), {} draws: min / mean / max | {} / {} / {} |{} |",
            1.0 - s.spread,
            1.0 + s.spread,
            s.draws,
            deg(s.min),
            deg(s.mean),
            deg(s.max),
            " |".repeat(names.len())
        );
    }

    let _ = write!(md, "\n| parameter | bounds | scale | base | in-sample |");
    let k = r.cv.as_ref().map_or(0, |c| c.k);
    for f in 1..=k {
        let _ = write!(md, " fold {f} |");
    }
    let _ = writeln!(md, "\n|---|---|---|---:|---:|{}", "---:|".repeat(k));
    for (i, p) in r.parameters.iter().enumerate() {
        let _ = write!(
            md,
            "| `{}` | [{}, {}] | {} | {} | {} |",
            p.key,
            value(p.range.lo),
            value(p.range.hi),
            if p.range.log { "log" } else { "linear" },
            value(p.base),
            value(p.tuned)
        );
        if let Some(cv) = &r.cv {
            for f in &cv.folds {
                let _ = write!(md, " {} |", value(f.tuning.values[i]));
            }
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "\nIn-sample tuning: {} evaluations, stopped: {}.",
        r.in_sample.evaluations,
        r.in_sample.stop.as_str()
    );

    if let Some(cv) = &r.cv {
        let _ = writeln!(
            md,
            "\n| fold | recordings | train objective (tuned) | held-out (tuned) | held-out (base) | evaluations | stopped |"
        );
        let _ = writeln!(md, "|---:|---|---:|---:|---:|---:|---|");
        for f in &cv.folds {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                f.fold,
                f.recordings.join(", "),
                deg(f.tuning.score.objective),
                deg(f.held_out.objective),
                deg(f.base.objective),
                f.tuning.evaluations,
                f.tuning.stop.as_str()
            );
        }
    }

    let _ = writeln!(md, "\n| recording | dataset | fold | base | in-sample | held-out |");
    let _ = writeln!(md, "|---|---|---:|---:|---:|---:|");
    for row in &r.recordings {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            row.name,
            row.dataset,
            row.fold.map_or("–".to_owned(), |f| f.to_string()),
            deg(row.base),
            deg(row.in_sample),
            row.held_out.map_or("–".to_owned(), deg)
        );
    }
    if !r.failures.is_empty() {
        let _ = writeln!(md, "\nFailed runs ({}), first messages:\n", r.failed_runs);
        for f in &r.failures {
            let _ = writeln!(md, "- {f}");
        }
    }
    let t = &r.timing;
    let each = if t.evaluated > 0 {
        format!(" ({:.3} s each, {:.1} s in all)", t.seconds_per_evaluation, t.seconds)
    } else {
        String::new()
    };
    let _ = writeln!(
        md,
        "\nEvaluations: {} computed{each}, {} replayed from the state file.",
        t.evaluated, t.replayed
    );
    md
}
