//! Rendering a part's default as a commented TOML snippet placed in its config table.

use serde::Serialize;
use toml::Table;

use super::registry::{Category, Part};

#[derive(Serialize)]
struct FilterFile<'a> {
    name: &'a str,
    description: &'a str,
    frame: &'a str,
    filter: &'a Table,
}

#[derive(Serialize)]
struct In<T: Serialize> {
    filter: T,
}

#[derive(Serialize)]
struct Process<'a> {
    process: &'a Table,
}

#[derive(Serialize)]
struct Updates<'a> {
    updates: [&'a Table; 1],
}

#[derive(Serialize)]
struct Detectors<'a> {
    detectors: Slot<'a>,
}

#[derive(Serialize)]
struct Slot<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    mag: Option<&'a Table>,
    #[serde(skip_serializing_if = "Option::is_none")]
    acc: Option<&'a Table>,
}

fn header(part: &Part) -> String {
    let what = match part.category {
        Category::Filter => "filter",
        Category::ProcessModel => "process model",
        Category::MeasurementModel => "measurement model",
        Category::Detector => "detector",
    };
    let place = match part.category {
        Category::Filter => "A complete config file: `magyq validate` accepts it as it is.".to_owned(),
        Category::ProcessModel => "Goes in an `ekf` filter config as its [filter.process] table (see `magyq print-default ekf`).".to_owned(),
        Category::MeasurementModel => "Goes in an `ekf` filter config as one [[filter.updates]] entry, applied in list order.".to_owned(),
        Category::Detector => format!("Goes in an `ekf` filter config as [{}] (`mag` or `acc`, by the field it watches).", part.slot),
    };
    let ty = (part.type_name)();
    let krate = ty.split("::").next().unwrap_or(ty);
    format!(
        "# `{kind}` ({what}): {summary}.\n\
         # Generated from `{ty}::default()`: the values a config gets for the keys it leaves out.\n\
         # {place}\n\
         # Every field (meaning, symbol, unit, paper equation) is documented on that type:\n\
         # `cargo doc --open -p {krate}`. Unknown keys are rejected.\n\n",
        kind = part.kind,
        summary = part.summary,
    )
}

/// The default TOML of `part`, with a header comment saying what it is and where it goes.
pub fn render(part: &Part) -> Result<String, toml::ser::Error> {
    let spec = (part.default)()?;
    let body = match part.category {
        Category::Filter => toml::to_string(&FilterFile {
            name: part.kind,
            description: part.summary,
            frame: "ned",
            filter: &spec,
        })?,
        Category::ProcessModel => toml::to_string(&In { filter: Process { process: &spec } })?,
        Category::MeasurementModel => {
            toml::to_string(&In { filter: Updates { updates: [&spec] } })?
        }
        Category::Detector => {
            let acc = part.slot.ends_with(".acc");
            let slot = Slot { mag: (!acc).then_some(&spec), acc: acc.then_some(&spec) };
            toml::to_string(&In { filter: Detectors { detectors: slot } })?
        }
    };
    Ok(format!("{}{body}", header(part)))
}
