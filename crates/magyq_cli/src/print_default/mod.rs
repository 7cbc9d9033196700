//! `magyq print-default KIND`: the default TOML of any registered part, generated from the
//! same `Default` the code uses.

mod registry;
mod render;

pub use registry::{Category, Part, find, parts, title};
pub use render::render;

use crate::CliError;

/// Arguments of `magyq print-default`.
#[derive(Debug, clap::Args)]
pub struct PrintDefaultArgs {
    /// The part's kind (`magyq`, `ekf`, `maru`, `rest`, …); omit it, or use `--list`, to list them.
    pub kind: Option<String>,
    /// List every kind with its category and summary.
    #[arg(long)]
    pub list: bool,
}

fn listing() -> String {
    let mut s = String::new();
    let parts = parts();
    for cat in Category::ALL {
        s.push_str(&format!("{}:\n", title(cat)));
        for p in parts.iter().filter(|p| p.category == cat) {
            s.push_str(&format!("  {:<26} {}\n", p.kind, p.summary));
        }
    }
    s
}

pub(crate) fn run(args: &PrintDefaultArgs) -> Result<(), CliError> {
    let kind = match (&args.kind, args.list) {
        (Some(k), false) => k,
        _ => {
            print!("{}", listing());
            return Ok(());
        }
    };
    let Some(part) = find(kind) else {
        let kinds: Vec<&str> = parts().iter().map(|p| p.kind).collect();
        return Err(CliError::config(anyhow::anyhow!(
            "unknown kind {kind:?}; known kinds: {} (`magyq print-default --list` describes them)",
            kinds.join(", ")
        )));
    };
    let text = render(part).map_err(|e| CliError::run(anyhow::anyhow!("{kind}: {e}")))?;
    print!("{text}");
    Ok(())
}

#[cfg(test)]
mod tests;
