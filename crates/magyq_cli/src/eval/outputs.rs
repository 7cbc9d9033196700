//! The files of `magyq eval`: report.md, report.json, groups.svg and groups/<group>.svg, declared
//! before the runs and published together after them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use magyq_eval::compare::{CompareReport, ConfigMeans};
use magyq_eval::groups::Group;
use magyq_eval::plot::{BarGroup, grouped_bars, horizontal_bars};
use magyq_eval::report::{Metric, compare_markdown, groups_markdown, means_markdown};

use super::EvalArgs;
use super::dataset::Prepared;
use crate::CliError;
use crate::json_out::{self, is_stdout};
use crate::outputs::Outputs;

/// The groups, or one `all_trials` group when the dataset has no metadata.
fn groups_or_all(prepared: &Prepared, report: &CompareReport) -> Vec<Group> {
    if !prepared.groups.groups.is_empty() {
        return prepared.groups.groups.clone();
    }
    vec![all_trials(report.recordings.iter().map(|r| r.name.clone()).collect())]
}

/// The one group of a dataset without metadata.
fn all_trials(members: Vec<String>) -> Group {
    Group { name: "all_trials".into(), level: 0, category: String::new(), members }
}

/// A file-name-safe version of a group name.
fn slug(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect()
}

fn metric_values(m: &ConfigMeans, metric: Metric) -> Vec<f64> {
    match metric {
        Metric::Broad => m.broad.map_or(vec![f64::NAN; 3], |b| {
            vec![b.total_rmse_deg, b.heading_rmse_deg, b.inclination_rmse_deg]
        }),
        Metric::Tyrex => m.tyrex.map_or(vec![f64::NAN; 4], |t| {
            vec![t.mean_angle_deg, t.mean_yaw_deg, t.mean_pitch_deg, t.mean_roll_deg]
        }),
    }
}

fn metric_labels(metric: Metric) -> (&'static [&'static str], &'static str) {
    match metric {
        Metric::Broad => (&["total", "heading", "inclination"], "RMSE (°)"),
        Metric::Tyrex => (&["angle", "|Δ yaw|", "|Δ pitch|", "|Δ roll|"], "mean error (°)"),
    }
}

fn plot_err(e: magyq_eval::plot::PlotError) -> CliError {
    CliError::run(anyhow::anyhow!("cannot write plot {e}"))
}

/// The chart files: `groups.svg` and `groups/<slug>.svg` per group (a slug shared by two groups
/// once: the first group's chart).
fn chart_paths(out: &Path, groups: &[Group]) -> Vec<PathBuf> {
    let mut paths = vec![out.join("groups.svg")];
    for g in groups {
        let p = out.join("groups").join(format!("{}.svg", slug(&g.name)));
        if !paths.contains(&p) {
            paths.push(p);
        }
    }
    paths
}

/// Creates the output folders and declares every file `write` produces (before the runs).
pub(crate) fn declare(
    args: &EvalArgs,
    prepared: &Prepared,
    outputs: &mut Outputs,
) -> Result<(), CliError> {
    let out = &args.out;
    Outputs::create_dir(&out.join("groups"))?;
    outputs.declare(None, &out.join("report.md"))?;
    outputs.declare(None, &out.join("report.json"))?;
    // the groups as `write` will have them: the dataset's, or one group of every trial
    let groups = if prepared.groups.groups.is_empty() {
        vec![all_trials(Vec::new())]
    } else {
        prepared.groups.groups.clone()
    };
    for p in chart_paths(out, &groups) {
        outputs.declare(None, &p)?;
    }
    json_out::declare(outputs, args.json.as_deref())
}

/// Draws the overview and one chart per group, staged in `outputs`; returns their files.
fn charts(
    out: &Path,
    title: &str,
    metric: Metric,
    report: &CompareReport,
    groups: &[Group],
    outputs: &mut Outputs,
) -> Result<Vec<PathBuf>, CliError> {
    let series: Vec<String> = report.configs.iter().map(|c| c.name.clone()).collect();
    let (labels, unit) = metric_labels(metric);
    let paths = chart_paths(out, groups);
    let mut written = Vec::new();
    let mut overview = Vec::new();
    for g in groups {
        let means = report.means_where(|r| g.members.iter().any(|m| m == r));
        let values: Vec<Vec<f64>> = means.iter().map(|m| metric_values(m, metric)).collect();
        let bars: Vec<BarGroup> = labels
            .iter()
            .enumerate()
            .map(|(k, l)| BarGroup {
                label: (*l).to_owned(),
                values: values.iter().map(|v| v[k]).collect(),
            })
            .collect();
        let path = out.join("groups").join(format!("{}.svg", slug(&g.name)));
        if paths.contains(&path) && !written.contains(&path) {
            let t = format!("{title} — group {} ({} trials)", g.name, g.members.len());
            outputs.add(grouped_bars(&path, &t, unit, &series, &bars).map_err(plot_err)?)?;
            written.push(path);
        }
        overview.push(BarGroup {
            label: format!("{}{} ({})", "  ".repeat(g.level as usize), g.name, g.members.len()),
            values: values.iter().map(|v| v[0]).collect(),
        });
    }
    let path = out.join("groups.svg");
    let what = if metric == Metric::Broad { "total RMSE (°)" } else { "mean error angle (°)" };
    let t = format!("{title} — {what} per group");
    outputs.add(horizontal_bars(&path, &t, what, &series, &overview).map_err(plot_err)?)?;
    written.insert(0, path);
    Ok(written)
}

/// Stages every file, publishes them together, then prints the tables.
pub(crate) fn write(
    args: &EvalArgs,
    prepared: &Prepared,
    report: &CompareReport,
    mut outputs: Outputs,
) -> Result<(), CliError> {
    let out = &args.out;
    let metric = args.dataset.metric();
    let title = args.dataset.title();
    let groups = groups_or_all(prepared, report);
    let group_table = groups_markdown(report, &groups, metric);
    let mean_table = means_markdown(&report.means());
    let cell = if metric == Metric::Broad {
        "cells: RMSE total / heading / inclination (°)"
    } else {
        "cells: mean error angle (°)"
    };
    let mut md = String::new();
    let _ = writeln!(md, "# magyq eval — {title}\n");
    let _ = writeln!(
        md,
        "Dataset folder `{}`, {} trials, {} configs.\n",
        args.path.display(),
        report.recordings.len(),
        report.configs.len()
    );
    for n in &prepared.notes {
        let _ = writeln!(md, "- {n}");
    }
    let _ = writeln!(md, "\n## Group means ({cell})\n\n{group_table}");
    let _ = writeln!(md, "## Per trial\n\n{}", compare_markdown(report));
    let _ = writeln!(md, "## Charts\n\n![groups](groups.svg)\n");
    for g in &groups {
        let _ = writeln!(md, "- [{}](groups/{}.svg)", g.name, slug(&g.name));
    }
    let md_path = out.join("report.md");
    outputs.add_bytes(&md_path, md.as_bytes())?;
    let svgs = charts(out, title, metric, report, &groups, &mut outputs)?;

    #[derive(serde::Serialize)]
    struct GroupJson<'a> {
        #[serde(flatten)]
        group: &'a Group,
        means: Vec<ConfigMeans>,
    }
    #[derive(serde::Serialize)]
    struct Json<'a> {
        dataset: &'a str,
        path: String,
        notes: &'a [String],
        groups: Vec<GroupJson<'a>>,
        means: Vec<ConfigMeans>,
        #[serde(flatten)]
        report: &'a CompareReport,
        /// Stale temporaries of killed runs removed beside the outputs.
        stale_temporaries_removed: usize,
    }
    let json = Json {
        dataset: title,
        path: args.path.display().to_string(),
        notes: &prepared.notes,
        groups: groups
            .iter()
            .map(|g| GroupJson {
                group: g,
                means: report.means_where(|r| g.members.iter().any(|m| m == r)),
            })
            .collect(),
        means: report.means(),
        report,
        stale_temporaries_removed: outputs.stale_removed(),
    };
    let json_path = out.join("report.json");
    let text = json_out::to_text(&json)?;
    outputs.add_bytes(&json_path, text.as_bytes())?;
    json_out::stage_or_hold(&mut outputs, args.json.as_deref(), &text)?;
    // every file appears together, or none does
    outputs.commit()?;
    json_out::print_if_stdout(args.json.as_deref(), &text)?;
    if !args.quiet && !is_stdout(args.json.as_deref()) {
        println!(
            "{title}: {} trials × {} configs ({cell})\n",
            report.recordings.len(),
            report.configs.len()
        );
        println!("{group_table}");
        println!("Mean over trials:\n\n{mean_table}");
        println!(
            "wrote {} (tables), {} (JSON), {} and {} more charts in {}",
            md_path.display(),
            json_path.display(),
            svgs[0].display(),
            svgs.len() - 1,
            out.join("groups").display()
        );
    }
    Ok(())
}
