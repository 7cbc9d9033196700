//! `magyq pdr calibrate`: least-squares {a, b, c} of Eq 47 from walks of known length or speed.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use magyq_pdr::{CalibrationWalk, FreeParams, Known, calibrate};

use super::run::{load, run_pdr};
use crate::CliError;
use crate::outputs::Outputs;

/// Arguments of `magyq pdr calibrate`.
#[derive(Debug, clap::Args)]
pub struct PdrCalibrateArgs {
    /// PDR config: its detector finds the steps, its [step_length] gives h and the fixed values.
    #[arg(long)]
    pub config: PathBuf,
    /// A walk of known length: `RECORDING=METRES` (repeatable).
    #[arg(long = "walk", value_name = "REC=M")]
    pub walks: Vec<String>,
    /// A walk at known constant speed: `RECORDING=M_PER_S` (repeatable; one equation per step,
    /// s = v / f, as the paper's §8.3 fit against DGPS speed).
    #[arg(long = "speed", value_name = "REC=M/S")]
    pub speeds: Vec<String>,
    /// Parameters to fit, comma-separated from a, b, c (the others keep the config's values).
    /// One walker's height makes b and c collinear: fit at most one of them.
    #[arg(long, default_value = "a")]
    pub fit: String,
    /// Also write the fitted `[step_length]` TOML fragment here.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// `--input-map`, `--topics`: the recordings' mapping.
    #[command(flatten)]
    pub input_map: crate::InputMapArgs,
    /// Print nothing but errors (the fragment still goes to --output).
    #[arg(long)]
    pub quiet: bool,
}

fn parse_pair(s: &str, flag: &str) -> Result<(PathBuf, f64), CliError> {
    let (path, v) = s
        .rsplit_once('=')
        .ok_or_else(|| CliError::config(anyhow!("{flag} {s:?}: give RECORDING=VALUE")))?;
    let v: f64 =
        v.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0).ok_or_else(|| {
            CliError::config(anyhow!("{flag} {s:?}: {v:?} is not a positive number"))
        })?;
    Ok((PathBuf::from(path), v))
}

pub(crate) fn run(args: &PdrCalibrateArgs) -> Result<(), CliError> {
    let mut free = FreeParams { a: false, b: false, c: false };
    for p in args.fit.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match p {
            "a" => free.a = true,
            "b" => free.b = true,
            "c" => free.c = true,
            other => {
                return Err(CliError::config(anyhow!(
                    "--fit {other:?}: the Eq 47 parameters are a, b and c"
                )));
            }
        }
    }
    let mut pairs = Vec::new();
    for w in &args.walks {
        let (p, d) = parse_pair(w, "--walk")?;
        pairs.push((p, Known::Distance(d)));
    }
    for w in &args.speeds {
        let (p, v) = parse_pair(w, "--speed")?;
        pairs.push((p, Known::Speed(v)));
    }
    if pairs.is_empty() {
        return Err(CliError::config(anyhow!(
            "give at least one --walk REC=METRES or --speed REC=M_PER_S"
        )));
    }
    let mut outputs = Outputs::new(args.quiet);
    if let Some(o) = &args.output {
        outputs.declare(Some("--output"), o)?;
    }
    outputs.prepare(pairs.iter().map(|(p, _)| p.clone()).chain([args.config.clone()]))?;
    let mut loaded = load(&args.config, &args.input_map)?;
    // Steps and frequencies only: the heading filter is not needed.
    loaded.filter = None;
    let start = loaded.cfg.step_length;
    let mut walks = Vec::new();
    let mut lines = Vec::new();
    for (path, known) in &pairs {
        let run = run_pdr(&mut loaded, path)?;
        if run.steps.is_empty() {
            return Err(CliError::run(anyhow!("{}: no steps detected", path.display())));
        }
        lines.push(format!("{}: {} steps", path.display(), run.steps.len()));
        walks.push(CalibrationWalk {
            height_m: start.height_m,
            freqs_hz: run.steps.iter().map(|s| s.freq_hz).collect(),
            known: *known,
        });
    }
    let cal = calibrate(&walks, start, free).map_err(CliError::run)?;
    let p = cal.params;
    let mut fragment = String::new();
    let _ = writeln!(
        fragment,
        "# magyq pdr calibrate ({}): fitted {} from {} walk(s), {} equation(s), RMS residual {:.4} m",
        loaded.cfg.name,
        args.fit,
        walks.len(),
        cal.equations,
        cal.rms_residual_m
    );
    let _ = writeln!(fragment, "[step_length]");
    let _ = writeln!(fragment, "height_m = {:?}", p.height_m);
    let _ = writeln!(fragment, "a = {:?}", p.a);
    let _ = writeln!(fragment, "b = {:?}", p.b);
    let _ = writeln!(fragment, "c = {:?}", p.c);
    if let Some(o) = &args.output {
        outputs.add_bytes(o, fragment.as_bytes())?;
    }
    outputs.commit()?;
    if !args.quiet {
        for l in &lines {
            eprintln!("{l}");
        }
        print!("{fragment}");
    }
    Ok(())
}
