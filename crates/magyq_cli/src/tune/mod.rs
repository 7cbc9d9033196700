//! `magyq tune`: tune keys of a config on datasets, reported in-sample, by K-fold
//! cross-validation over recordings, and for sensitivity (docs/tuning.md).

mod bar;
mod outputs;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use magyq_tune::{
    DatasetRecordings, DatasetWeight, FilterObjective, ProtocolShard, SearchSpec, Store, TuneError,
    run_protocol, run_protocol_shard,
};

use crate::CliError;
use crate::eval::{Dataset, EvalArgs};

/// Arguments of `magyq tune`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// The search spec (TOML): base config, keys with bounds, dataset weights, optimiser.
    #[arg(long)]
    pub search: PathBuf,
    /// A dataset to tune on (repeatable; pair each with a --path, in order). Without any,
    /// the `[datasets.*]` of the spec that have a `path`.
    #[arg(long, value_enum)]
    pub dataset: Vec<Dataset>,
    /// The folder of each --dataset (laid out as for `magyq eval`).
    #[arg(long)]
    pub path: Vec<PathBuf>,
    /// Only trials whose name contains this text (repeatable).
    #[arg(long)]
    pub trials: Vec<String>,
    /// K-fold cross-validation by recording: re-tune on K−1 folds, score the held-out fold.
    #[arg(long)]
    pub cv: Option<usize>,
    /// Seed of the fold assignment and of the sensitivity draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Resumable state (JSON): evaluated points are saved and, on a rerun, replayed.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// Run only shard I of N (0 ≤ I < N) of the protocol's independent units (unit 0: the
    /// in-sample tuning and its sensitivity; unit f: fold f) into `--state`, and write nothing
    /// else; `--merge-states` then builds the report of the unsharded run from the N states.
    #[arg(long, requires = "state")]
    pub shard: Option<crate::shard::Shard>,
    /// Build the report from the state files of `--shard I/N` runs (same arguments otherwise),
    /// replaying every evaluation and computing none (a missing shard is an error).
    #[arg(long, num_args = 1.., conflicts_with_all = ["state", "shard"])]
    pub merge_states: Vec<PathBuf>,
    /// Output folder for report.md, report.json and tuned.toml.
    #[arg(long, default_value = "magyq-tune")]
    pub out: PathBuf,
    /// Also write the JSON report here (`-` = stdout, then no table is printed).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

fn tune_err(e: TuneError) -> CliError {
    match e {
        TuneError::File { .. } | TuneError::Data(_) | TuneError::Stopped(_) => CliError::run(e),
        _ => CliError::config(e),
    }
}

/// `magyq eval`'s arguments for one dataset folder (to reuse its loader as it is).
fn eval_args(dataset: Dataset, path: &Path, trials: &[String]) -> Result<EvalArgs, CliError> {
    #[derive(Parser)]
    struct One {
        #[command(flatten)]
        eval: EvalArgs,
    }
    let name = match dataset {
        Dataset::Broad => "broad",
        Dataset::Tyrex => "tyrex",
        Dataset::Oxford => "oxford",
        Dataset::TyrexPdr => "tyrex-pdr",
    };
    let mut args: Vec<OsString> =
        vec!["eval".into(), "--dataset".into(), name.into(), "--path".into(), path.into()];
    for t in trials {
        args.extend(["--trials".into(), t.into()]);
    }
    One::try_parse_from(args).map(|o| o.eval).map_err(|e| CliError::config(anyhow::anyhow!("{e}")))
}

fn dataset_name(d: Dataset) -> &'static str {
    match d {
        Dataset::Broad => "broad",
        Dataset::Tyrex => "tyrex",
        Dataset::Oxford => "oxford",
        Dataset::TyrexPdr => "tyrex-pdr",
    }
}

/// The (dataset, folder) pairs: from the command line, else from the spec.
fn datasets(args: &TuneArgs, spec: &SearchSpec) -> Result<Vec<(Dataset, PathBuf)>, CliError> {
    if args.dataset.len() != args.path.len() {
        return Err(CliError::config(anyhow::anyhow!(
            "{} --dataset and {} --path given: pair every --dataset with its --path",
            args.dataset.len(),
            args.path.len()
        )));
    }
    let mut out: Vec<(Dataset, PathBuf)> =
        args.dataset.iter().copied().zip(args.path.iter().cloned()).collect();
    if out.is_empty() {
        let dir = args.search.parent().unwrap_or(Path::new("."));
        for (name, d) in &spec.datasets {
            let Some(p) = &d.path else { continue };
            let ds = if name == "tyrex" { Dataset::Tyrex } else { Dataset::Broad };
            out.push((ds, dir.join(p)));
        }
    }
    if out.is_empty() {
        return Err(CliError::config(anyhow::anyhow!(
            "no dataset: give --dataset broad --path DIR (or a path in the spec's [datasets.*])"
        )));
    }
    if let Some((d, _)) = out.iter().find(|(d, _)| matches!(d, Dataset::Oxford | Dataset::TyrexPdr))
    {
        return Err(CliError::config(anyhow::anyhow!(
            "--dataset {} is a step-count report with no attitude metric to tune against: use broad or tyrex",
            dataset_name(*d)
        )));
    }
    for (i, (d, _)) in out.iter().enumerate() {
        if out[..i].iter().any(|(e, _)| e == d) {
            return Err(CliError::config(anyhow::anyhow!(
                "--dataset {} given twice",
                dataset_name(*d)
            )));
        }
    }
    Ok(out)
}

/// `magyq eval --search SPEC`: the tune protocol on the eval's dataset.
pub(crate) fn run_from_eval(args: &EvalArgs, spec: &Path) -> Result<(), CliError> {
    if args.raw_gyro {
        return Err(CliError::config(anyhow::anyhow!(
            "--search runs the tune protocol, which keeps the dataset's gyro correction; drop --raw-gyro"
        )));
    }
    run(&TuneArgs {
        trials: args.trials.clone(),
        search: spec.to_path_buf(),
        dataset: vec![args.dataset],
        path: vec![args.path.clone()],
        cv: args.cv,
        seed: args.seed,
        state: None,
        shard: None,
        merge_states: Vec::new(),
        out: args.out.clone(),
        json: args.json.clone(),
        quiet: args.quiet,
    })
}

pub(crate) fn run(args: &TuneArgs) -> Result<(), CliError> {
    crate::json_out::check_name(args.json.as_deref())?;
    if let Some(state) = args.state.as_deref()
        && !crate::outputs::has_extension(state, &["json"])
    {
        return Err(CliError::config(anyhow::anyhow!(
            "--state {}: the tune state is JSON, name it *.json",
            state.display()
        )));
    }
    let spec = SearchSpec::from_file(&args.search).map_err(tune_err)?;
    let pairs = datasets(args, &spec)?;
    let say = |s: String| {
        if !args.quiet {
            eprintln!("{s}");
        }
    };
    let mut loaded = Vec::new();
    let mut weights = Vec::new();
    for (d, path) in &pairs {
        let prepared = crate::eval::dataset::prepare(&eval_args(*d, path, &args.trials)?)?;
        for w in &prepared.warnings {
            say(format!("warning: {w}"));
        }
        let name = dataset_name(*d);
        let weight = spec.datasets.get(name).map_or(1.0, |e| e.weight);
        weights.push(DatasetWeight { name: name.to_owned(), weight });
        loaded.push(DatasetRecordings {
            name: name.to_owned(),
            metric: d.metric(),
            recordings: prepared.recordings,
        });
    }
    for name in spec.datasets.keys() {
        if !weights.iter().any(|w| &w.name == name) {
            say(format!("warning: {}: weights dataset {name}, which is not given", spec.file));
        }
    }
    let t0 = Instant::now();
    let objective = FilterObjective::load(&spec, &loaded).map_err(tune_err)?;
    let n_rec: usize = loaded.iter().map(|d| d.recordings.len()).sum();
    say(format!(
        "tune: {n_rec} recordings ({} samples) in memory after {:.1} s; {} parameters of {}",
        objective.samples(),
        t0.elapsed().as_secs_f64(),
        spec.parameters.len(),
        spec.base_file
    ));

    let digest = {
        let names: Vec<&str> =
            magyq_tune::Objective::recordings(&objective).iter().map(|r| r.name.as_str()).collect();
        let (cv, seed, samples) =
            (format!("{:?}", args.cv), args.seed.to_string(), objective.samples().to_string());
        let mut parts = vec![spec.text.as_str(), spec.base_text.as_str(), &cv, &seed, &samples];
        parts.extend(weights.iter().map(|w| w.name.as_str()));
        parts.extend(names);
        magyq_tune::state::digest(&parts)
    };
    for part in &args.merge_states {
        if !crate::outputs::has_extension(part, &["json"]) {
            return Err(CliError::config(anyhow::anyhow!(
                "--merge-states {}: a tune state is JSON (*.json)",
                part.display()
            )));
        }
    }
    let mut store = match &args.state {
        _ if !args.merge_states.is_empty() => {
            let store = Store::merge(&args.merge_states, &digest).map_err(tune_err)?;
            say(format!(
                "tune: {} evaluations from {} shard states to replay",
                store.len(),
                args.merge_states.len()
            ));
            store
        }
        None => Store::in_memory(),
        Some(p) => {
            let store = Store::open(p.clone(), &digest).map_err(tune_err)?;
            if !store.is_empty() {
                say(format!("tune: {} evaluations in {} to replay", store.len(), p.display()));
            }
            store
        }
    };
    let search = spec.search();
    let bar = bar::TuneBar::new(&search, args.cv, args.quiet);
    if let Some(shard) = args.shard {
        let shard = ProtocolShard::new(shard.index, shard.count).map_err(tune_err)?;
        let (cv, seed) = (args.cv, args.seed);
        let summary =
            run_protocol_shard(&search, &weights, cv, seed, &objective, &mut store, &bar, shard);
        bar.finish();
        let summary = summary.map_err(tune_err)?;
        let units = if summary.units.is_empty() { "none".into() } else { summary.units.join(", ") };
        let state = args.state.as_deref().map_or_else(String::new, |p| p.display().to_string());
        say(format!(
            "tune shard {}/{}: units {units}; {} evaluated, {} replayed, in {state}",
            shard.index, shard.count, summary.evaluated, summary.replayed
        ));
        return Ok(());
    }
    let report = run_protocol(&search, &weights, args.cv, args.seed, &objective, &mut store, &bar);
    bar.finish();
    let report = report.map_err(tune_err)?;
    outputs::write(args, &spec, &pairs, &report)
}
