//! `magyq pdr sim-eval --scenario WALK --calibration CAL`: PDR on a simulated walk with every
//! heading config — steps, distance after calibrating Eq 47 on another walk of the same walker,
//! and the track's errors against the truth (docs/pdr.md's simulated-walk table).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, anyhow};
use magyq_sim::Scenario;
use serde_json::json;

use super::sim::{calibrate_on, pdr_config, run_heading, score, sim_walk};
use crate::CliError;
use crate::configs_arg::load_configs;
use crate::shipped::shipped_configs;

/// Arguments of `magyq pdr sim-eval`.
#[derive(Debug, clap::Args)]
pub struct PdrSimEvalArgs {
    /// The walk scored (a magyq_sim scenario, e.g. configs/scenarios/walk_1500m.toml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Another walk of the same walker: {a, b} of Eq 47 are fitted to its known speed.
    #[arg(long)]
    pub calibration: PathBuf,
    /// Heading configs (files or folders); default: every shipped config.
    #[arg(long, num_args = 1..)]
    pub configs: Vec<PathBuf>,
    /// Output folder for sim_pdr.md and sim_pdr.json.
    #[arg(long, default_value = "magyq-pdr-sim")]
    pub out: PathBuf,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

fn pct(v: f64, of: f64) -> f64 {
    (v - of) / of * 100.0
}

pub(crate) fn run(args: &PdrSimEvalArgs) -> Result<(), CliError> {
    let load = |p: &PathBuf, flag: &str| {
        Scenario::load(p).map_err(|e| CliError::config(anyhow!("--{flag}: {e}")))
    };
    let (walk_sc, cal_sc) =
        (load(&args.scenario, "scenario")?, load(&args.calibration, "calibration")?);
    let configs = if args.configs.is_empty() {
        shipped_configs().map_err(CliError::config)?
    } else {
        load_configs(&args.configs)?
    };
    let cal = sim_walk(&cal_sc)?;
    let params = calibrate_on(&cal)?;
    let walk = sim_walk(&walk_sc)?;
    let start = walk.truth[0];
    let mut md = String::new();
    let _ = writeln!(md, "# PDR on the simulated walk {}\n", walk.name);
    let _ = writeln!(
        md,
        "Eq 47 {{a, b}} (c = 0) fitted to the known speed ({} m/s) of `{}` ({} true steps): a = {:.5} s, b = {:.5}. Scored walk `{}`: {} true steps, {:.1} m walked. Errors: distance to the true device position at each step (mean) and at the end (final).\n",
        cal.speed_m_s,
        cal.name,
        cal.true_steps,
        params.a,
        params.b,
        walk.name,
        walk.true_steps,
        walk.walked_m
    );
    let _ = writeln!(
        md,
        "| heading config | steps | step error % | distance m | distance error % | mean position error m | final position error m | final, % of distance |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for c in &configs {
        let steps = run_heading(pdr_config(&c.name, params, start), Some(c), &walk)?;
        let s = score(&walk, &steps);
        let _ = writeln!(
            md,
            "| {} | {} | {:+.2} | {:.1} | {:+.2} | {:.2} | {:.2} | {:.2} |",
            c.name,
            s.steps,
            pct(s.steps as f64, walk.true_steps as f64),
            s.distance_m,
            pct(s.distance_m, walk.walked_m),
            s.mean_error_m,
            s.final_error_m,
            s.final_error_m / walk.walked_m * 100.0
        );
        if !args.quiet {
            eprintln!("{}: final error {:.2} m", c.name, s.final_error_m);
        }
        rows.push(json!({ "config": c.name, "score": s }));
    }
    let report = json!({
        "scenario": walk.name,
        "calibration": cal.name,
        "true_steps": walk.true_steps,
        "walked_m": walk.walked_m,
        "calibration_true_steps": cal.true_steps,
        "step_length": params,
        "rows": rows,
    });
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create", args.out.display()))
        .map_err(CliError::run)?;
    let json_text = serde_json::to_string_pretty(&report).map_err(CliError::run)?;
    for (name, bytes) in [("sim_pdr.md", md.as_bytes()), ("sim_pdr.json", json_text.as_bytes())] {
        let p = args.out.join(name);
        magyq_eval::write_atomic(&p, bytes).map_err(CliError::run)?;
    }
    if !args.quiet {
        print!("{md}");
    }
    Ok(())
}
