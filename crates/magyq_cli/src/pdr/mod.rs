//! `magyq pdr`: pedestrian dead reckoning (steps, Eq 47 lengths, heading, track),
//! `magyq pdr calibrate` and `magyq eval --dataset oxford`.

mod calibrate;
pub(crate) mod oxford_eval;
mod run;

pub use calibrate::PdrCalibrateArgs;
pub use run::PdrRunArgs;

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
}

pub(crate) fn run(args: &PdrArgs) -> Result<(), CliError> {
    match &args.command {
        Some(PdrCommand::Calibrate(c)) => calibrate::run(c),
        None => run::run(&args.run),
    }
}
