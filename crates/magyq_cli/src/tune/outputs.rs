//! The files of `magyq tune`: report.md, report.json and tuned.toml.

use std::path::PathBuf;

use magyq_tune::report::tune_markdown;
use magyq_tune::{SearchSpec, TuneReport};

use super::{TuneArgs, dataset_name};
use crate::CliError;
use crate::eval::Dataset;
use crate::json_out::{is_stdout, write_json};

fn write_text(path: &std::path::Path, text: &str) -> Result<(), CliError> {
    magyq_eval::write_atomic(path, text.as_bytes()).map_err(CliError::run)
}

/// Comment lines on top of tuned.toml.
fn header(args: &TuneArgs, spec: &SearchSpec, r: &TuneReport) -> Vec<String> {
    let mut h = vec![
        format!("Tuned by `magyq tune --search {}` from {}", args.search.display(), spec.base_file),
        format!(
            "(seed {}, in-sample values: tuned on all {} recordings).",
            r.seed,
            r.recordings.len()
        ),
    ];
    for p in &r.parameters {
        h.push(format!("  {} = {:.6e} (base {:.6e})", p.key, p.tuned, p.base));
    }
    h.push(format!(
        "Objective (deg): base {:.3}, in-sample {:.3}{}.",
        r.base.objective,
        r.in_sample.score.objective,
        r.cv.as_ref().map_or(String::new(), |c| format!(
            ", {}-fold CV {:.3} (the number to quote)",
            c.k, c.score.objective
        ))
    ));
    h
}

pub(crate) fn write(
    args: &TuneArgs,
    spec: &SearchSpec,
    datasets: &[(Dataset, PathBuf)],
    report: &TuneReport,
) -> Result<(), CliError> {
    let out = &args.out;
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::run(anyhow::anyhow!("{}: cannot create: {e}", out.display())))?;
    let tables = tune_markdown(report);
    let mut md = format!(
        "# magyq tune — {}\n\nSpec `{}`, base config `{}`, seed {}{}.\n\nDatasets: {}.\n\n",
        spec.base_name,
        args.search.display(),
        spec.base_file,
        report.seed,
        report.cv.as_ref().map_or(String::new(), |c| format!(", {}-fold CV by recording", c.k)),
        datasets
            .iter()
            .map(|(d, p)| format!("{} (`{}`)", dataset_name(*d), p.display()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    md.push_str(&tables);
    let md_path = out.join("report.md");
    write_text(&md_path, &md)?;

    let tuned = spec
        .tuned_file(&report.in_sample.values, &header(args, spec, report))
        .map_err(|e| CliError::run(anyhow::anyhow!("tuned.toml: {e}")))?;
    let toml_path = out.join("tuned.toml");
    write_text(&toml_path, &tuned)?;

    #[derive(serde::Serialize)]
    struct Json<'a> {
        spec: String,
        base_config: &'a str,
        datasets: Vec<(String, String)>,
        tuned_config: String,
        #[serde(flatten)]
        report: &'a TuneReport,
    }
    let json = Json {
        spec: args.search.display().to_string(),
        base_config: &spec.base_file,
        datasets: datasets
            .iter()
            .map(|(d, p)| (dataset_name(*d).to_owned(), p.display().to_string()))
            .collect(),
        tuned_config: toml_path.display().to_string(),
        report,
    };
    let json_path = out.join("report.json");
    write_json(&json_path, &json)?;
    if let Some(t) = &args.json {
        write_json(t, &json)?;
    }
    if !args.quiet && !is_stdout(args.json.as_deref()) {
        println!("{tables}");
        println!(
            "wrote {} (tables), {} (JSON), {} (the in-sample tuned config)",
            md_path.display(),
            json_path.display(),
            toml_path.display()
        );
    }
    if report.failed_runs > 0 && !args.quiet {
        eprintln!(
            "warning: {} runs failed during the search and were scored {} deg (first: {})",
            report.failed_runs,
            spec.failure_penalty_deg,
            report.failures.first().map_or("", String::as_str)
        );
    }
    Ok(())
}
