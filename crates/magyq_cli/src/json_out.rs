//! `--json FILE` / `--json -`: machine-readable output, to a file published with the command's
//! other outputs, or to stdout.

use std::io::Write;
use std::path::Path;

use crate::CliError;
use crate::outputs::Outputs;

/// True when the JSON goes to stdout (then the human tables stay off stdout).
pub(crate) fn is_stdout(target: Option<&Path>) -> bool {
    target.is_some_and(|p| p.as_os_str() == "-")
}

/// Declares `--json FILE` as an output named `*.json` (nothing for `-` or no flag).
pub(crate) fn declare(outputs: &mut Outputs, target: Option<&Path>) -> Result<(), CliError> {
    match target {
        Some(t) if !is_stdout(Some(t)) => outputs.declare_format("--json", t, "JSON", &["json"]),
        _ => Ok(()),
    }
}

/// Refuses `--json FILE` not named `*.json`, for commands that write it outside an output set.
pub(crate) fn check_name(target: Option<&Path>) -> Result<(), CliError> {
    match target {
        Some(t) if !is_stdout(Some(t)) && !crate::outputs::has_extension(t, &["json"]) => {
            Err(CliError::config(anyhow::anyhow!(
                "--json {}: the output is JSON, name it *.json (or - for stdout)",
                t.display()
            )))
        }
        _ => Ok(()),
    }
}

/// `value` as pretty JSON with a final line break.
pub(crate) fn to_text<T: serde::Serialize>(value: &T) -> Result<String, CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::run)?;
    Ok(format!("{text}\n"))
}

/// Stages `text` for `target`, or keeps it for stdout when `target` is `-`: call
/// [`print_if_stdout`] after the outputs were committed.
pub(crate) fn stage_or_hold(
    outputs: &mut Outputs,
    target: Option<&Path>,
    text: &str,
) -> Result<(), CliError> {
    match target {
        Some(t) if !is_stdout(Some(t)) => outputs.add_bytes(t, text.as_bytes()),
        _ => Ok(()),
    }
}

/// Prints `text` when `target` is `-`.
pub(crate) fn print_if_stdout(target: Option<&Path>, text: &str) -> Result<(), CliError> {
    if !is_stdout(target) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|()| out.flush()).map_err(CliError::run)
}

/// Writes `value` as pretty JSON to `target` at once (`-` = stdout), outside a command's
/// output set: `magyq tune`'s reports and `eval --cv`'s cv.json.
pub(crate) fn write_json<T: serde::Serialize>(target: &Path, value: &T) -> Result<(), CliError> {
    let text = to_text(value)?;
    if is_stdout(Some(target)) {
        return print_if_stdout(Some(target), &text);
    }
    magyq_eval::write_atomic(target, text.as_bytes()).map_err(CliError::run)
}
