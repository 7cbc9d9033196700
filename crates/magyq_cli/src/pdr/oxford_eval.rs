//! `magyq eval --dataset oxford`: step counts of the Oxford step-counter walks against their
//! ground truth, beside the data set's app-algorithm and hardware-counter columns, in-sample
//! (the config's detector) and leave-one-user-out (detector parameters chosen on the other
//! users from a fixed grid).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use magyq_pdr::oxford::{
    HeldOutFold, OxfordTrace, count_steps, error_pct, grid, leave_one_user_out, read_dataset,
};
use magyq_pdr::{DetectorParams, PdrConfig};
use serde_json::json;

use crate::CliError;
use crate::eval::EvalArgs;

/// The detector of `--configs FILE` (a PDR config) or the defaults.
fn detector(args: &EvalArgs) -> Result<(String, DetectorParams), CliError> {
    match args.configs.as_slice() {
        [] => Ok(("defaults".into(), DetectorParams::default())),
        [one] if one.is_file() => {
            let c = PdrConfig::load(one).map_err(CliError::config)?;
            Ok((c.name, c.detector))
        }
        _ => Err(CliError::config(anyhow::anyhow!(
            "--dataset oxford takes at most one --configs FILE, a PDR config (configs/pdr/*.toml)"
        ))),
    }
}

struct Row<'a> {
    trace: &'a OxfordTrace,
    detected: u64,
    held_out: Option<u64>,
}

fn pct(v: f64) -> String {
    if v.is_finite() { format!("{v:+.2}") } else { "–".into() }
}

fn stats(errs: &[f64]) -> (f64, f64, f64) {
    let n = errs.len().max(1) as f64;
    let signed = errs.iter().sum::<f64>() / n;
    let abs = errs.iter().map(|e| e.abs()).sum::<f64>() / n;
    let max = errs.iter().map(|e| e.abs()).fold(0.0, f64::max);
    (signed, abs, max)
}

pub(crate) fn run(args: &EvalArgs) -> Result<(), CliError> {
    if !args.path.is_dir() {
        return Err(CliError::config(anyhow::anyhow!(
            "--path {}: not a folder (give the Oxford step-counter folder, with validation/)",
            args.path.display()
        )));
    }
    let (name, params) = detector(args)?;
    let mut traces = read_dataset(&args.path).map_err(CliError::run)?;
    if !args.trials.is_empty() {
        traces.retain(|t| args.trials.iter().any(|s| t.name.contains(s.as_str())));
        if traces.is_empty() {
            return Err(CliError::config(anyhow::anyhow!(
                "--trials {:?}: no trace matches",
                args.trials
            )));
        }
    }
    let mut counts = Vec::with_capacity(traces.len());
    for t in &traces {
        counts.push(count_steps(params, t).map_err(CliError::run)?);
    }
    let folds: Vec<HeldOutFold> = {
        let users =
            traces.iter().map(|t| t.user.as_str()).collect::<std::collections::BTreeSet<_>>();
        if users.len() >= 2 {
            leave_one_user_out(&traces, &grid(params)).map_err(CliError::run)?
        } else {
            Vec::new()
        }
    };
    let rows: Vec<Row> = traces
        .iter()
        .zip(&counts)
        .map(|(t, &detected)| Row {
            trace: t,
            detected,
            held_out: folds
                .iter()
                .flat_map(|f| f.counts.iter())
                .find(|(n, _)| n == &t.name)
                .map(|(_, c)| *c),
        })
        .collect();
    let md = markdown(&name, &rows, &folds);
    let report = report_json(&name, &params, &rows, &folds);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create", args.out.display()))
        .map_err(CliError::run)?;
    let md_path = args.out.join("oxford.md");
    let json_path = args.out.join("oxford.json");
    let json_text = serde_json::to_string_pretty(&report).map_err(CliError::run)?;
    write(&md_path, md.as_bytes())?;
    write(&json_path, json_text.as_bytes())?;
    if let Some(j) = &args.json {
        if j.as_os_str() == "-" {
            println!("{json_text}");
            return Ok(());
        }
        write(j, json_text.as_bytes())?;
    }
    if !args.quiet {
        print!("{md}");
        eprintln!("wrote {} and {}", md_path.display(), json_path.display());
    }
    Ok(())
}

fn write(path: &PathBuf, bytes: &[u8]) -> Result<(), CliError> {
    magyq_eval::write_atomic(Path::new(path), bytes).map_err(CliError::run)
}

fn markdown(name: &str, rows: &[Row], folds: &[HeldOutFold]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Oxford step counter: detected vs ground-truth steps\n");
    let _ = writeln!(
        s,
        "Detector `{name}` (in-sample: its parameters were chosen on these walks). Held-out: the detector parameters with the lowest mean |error| on the other users' walks (grid of {} sets around the config's), counted on this user's walks. App and HW: the data set's own app-algorithm and hardware step-counter columns. Error = (count − GT) / GT, %.\n",
        grid(DetectorParams::default()).len()
    );
    let _ = writeln!(
        s,
        "| trace | GT | detected | error % | held-out | error % | app | error % | HW | error % |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let (mut e_in, mut e_out, mut e_app, mut e_hw) = (vec![], vec![], vec![], vec![]);
    for r in rows {
        let gt = r.trace.gt_steps;
        let ei = error_pct(r.detected, gt);
        let eo = r.held_out.map(|c| error_pct(c, gt)).unwrap_or(f64::NAN);
        let ea = error_pct(r.trace.app_steps, gt);
        let eh = r.trace.hw_steps.map(|c| error_pct(c, gt)).unwrap_or(f64::NAN);
        e_in.push(ei);
        if eo.is_finite() {
            e_out.push(eo);
        }
        e_app.push(ea);
        if eh.is_finite() {
            e_hw.push(eh);
        }
        let opt = |c: Option<u64>| c.map(|c| c.to_string()).unwrap_or_else(|| "–".into());
        let _ = writeln!(
            s,
            "| {} | {gt} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.trace.name,
            r.detected,
            pct(ei),
            opt(r.held_out),
            pct(eo),
            r.trace.app_steps,
            pct(ea),
            opt(r.trace.hw_steps),
            pct(eh)
        );
    }
    let cell = |e: &[f64], f: usize| -> String {
        if e.is_empty() {
            return "–".into();
        }
        let (sg, ab, mx) = stats(e);
        match f {
            0 => format!("{sg:+.2}"),
            1 => format!("{ab:.2}"),
            _ => format!("{mx:.2}"),
        }
    };
    for (label, f) in
        [("mean signed error %", 0), ("mean absolute error %", 1), ("max absolute error %", 2)]
    {
        let _ = writeln!(
            s,
            "| **{label}** ({} / {} / {} / {} walks) | | | {} | | {} | | {} | | {} |",
            e_in.len(),
            e_out.len(),
            e_app.len(),
            e_hw.len(),
            cell(&e_in, f),
            cell(&e_out, f),
            cell(&e_app, f),
            cell(&e_hw, f)
        );
    }
    if !folds.is_empty() {
        let _ = writeln!(s, "\nHeld-out folds (parameters chosen on the other users):\n");
        let _ = writeln!(
            s,
            "| held-out user | train mean abs. error % | threshold_sd | interval_fraction | min_interval_s | lowpass_hz | max_min_interval_s |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
        for f in folds {
            let p = &f.chosen;
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} | {} | {} | {} | {} |",
                f.user,
                f.train_mean_abs_pct,
                p.threshold_sd,
                p.interval_fraction,
                p.min_interval_s,
                p.lowpass_hz,
                p.max_min_interval_s
            );
        }
    }
    s
}

fn report_json(
    name: &str,
    params: &DetectorParams,
    rows: &[Row],
    folds: &[HeldOutFold],
) -> serde_json::Value {
    let traces: Vec<_> = rows
        .iter()
        .map(|r| {
            let gt = r.trace.gt_steps;
            let e = |c: Option<u64>| c.map(|c| error_pct(c, gt));
            json!({
                "trace": r.trace.name,
                "user": r.trace.user,
                "gt_steps": gt,
                "detected": r.detected,
                "error_pct": error_pct(r.detected, gt),
                "held_out_detected": r.held_out,
                "held_out_error_pct": e(r.held_out),
                "app_steps": r.trace.app_steps,
                "app_error_pct": error_pct(r.trace.app_steps, gt),
                "hw_steps": r.trace.hw_steps,
                "hw_error_pct": e(r.trace.hw_steps),
            })
        })
        .collect();
    let folds: Vec<_> = folds
        .iter()
        .map(|f| {
            json!({
                "held_out_user": f.user,
                "train_mean_abs_error_pct": f.train_mean_abs_pct,
                "chosen": f.chosen,
            })
        })
        .collect();
    json!({ "dataset": "oxford", "detector_name": name, "detector": params, "traces": traces, "folds": folds })
}
