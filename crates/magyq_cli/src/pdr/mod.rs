//! `magyq pdr`: pedestrian dead reckoning (steps, Eq 47 lengths, heading, track),
//! `magyq pdr calibrate`, `magyq pdr sim-eval`, `magyq eval --dataset oxford | tyrex-pdr`.

mod calibrate;
pub(crate) mod oxford_eval;
pub(crate) mod reference_track;
pub(crate) mod run;
pub(crate) mod sim;
mod sim_eval;
pub(crate) mod tyrex_eval;

pub use calibrate::PdrCalibrateArgs;
pub use run::PdrRunArgs;
pub use sim_eval::PdrSimEvalArgs;

use crate::CliError;

/// Arguments of `magyq pdr`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct PdrArgs {
    /// `calibrate`, or none to run PDR.
    #[command(subcommand)]
    pub command: Option<PdrCommand>,
    /// The PDR run.
    #[command(flatten)]
    pub run: PdrRunArgs,
}

/// Subcommands of `magyq pdr`.
#[derive(Debug, clap::Subcommand)]
pub enum PdrCommand {
    /// Fit {a, b, c} of Eq 47 from walks of known length or speed; prints the [step_length] TOML.
    Calibrate(PdrCalibrateArgs),
    /// PDR on a simulated walk with every heading config (steps, calibrated distance, track
    /// errors against the truth): the simulated-walk table of docs/pdr.md.
    SimEval(PdrSimEvalArgs),
}

pub(crate) fn run(args: &PdrArgs) -> Result<(), CliError> {
    match &args.command {
        Some(PdrCommand::Calibrate(c)) => calibrate::run(c),
        Some(PdrCommand::SimEval(c)) => sim_eval::run(c),
        None => run::run(&args.run),
    }
}
