//! The demo's PDR part (paper §8.3, Figs 11–13): on the simulated walk, the same steps and Eq 47
//! lengths with the heading of GyInt and of MAGYQ, drawn beside the true path.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::anyhow;
use magyq_eval::compare::ConfigEntry;
use magyq_sim::{Scenario, ScenarioSpec};

use super::extra::WALK_SCENARIO;
use crate::CliError;
use crate::pdr::run::{PlotTrack, track_svg};
use crate::pdr::sim::{calibrate_on, pdr_config, run_heading, score, sim_walk};

/// The heading filters compared, with their colours (the paper's blue and red).
const HEADINGS: [(&str, &str); 2] = [("gyint", "#1f77b4"), ("magyq", "#d62728")];

/// What the PDR part produced: the SVG and a markdown table.
pub(crate) struct PdrDemo {
    pub svg: String,
    pub table: String,
}

/// The PDR comparison, or `None` when `configs` (after `--only`) has neither GyInt nor MAGYQ.
pub(crate) fn pdr_demo(configs: &[ConfigEntry]) -> Result<Option<PdrDemo>, CliError> {
    let chosen: Vec<(&ConfigEntry, &str)> = HEADINGS
        .iter()
        .filter_map(|(n, colour)| configs.iter().find(|c| c.name == *n).map(|c| (c, *colour)))
        .collect();
    if chosen.is_empty() {
        return Ok(None);
    }
    let file = "embedded:demo/walk.toml";
    let sim_err = |e: magyq_sim::SimError| CliError::run(anyhow!("simulated walk: {e}"));
    let spec = ScenarioSpec::from_toml_str(WALK_SCENARIO, file).map_err(sim_err)?;
    let sc = Scenario::build(spec, Path::new("."), file).map_err(sim_err)?;
    let walk = sim_walk(&sc)?;
    // Eq 47 fitted to the walk's known speed (the paper's individually calibrated {a, b, c}):
    // the same lengths for both headings
    let params = calibrate_on(&walk)?;
    let start = walk.truth[0];
    let every = walk.truth.len().div_ceil(3000).max(1);
    let mut tracks: Vec<PlotTrack> =
        vec![("truth", "#2ca02c", walk.truth.iter().step_by(every).copied().collect())];
    let mut table = String::from(
        "| heading | steps (truth) | distance m (walked) | mean position error m | final position error m |\n|---|---:|---:|---:|---:|\n",
    );
    for (entry, colour) in &chosen {
        let steps = run_heading(pdr_config(&entry.name, params, start), Some(entry), &walk)?;
        let s = score(&walk, &steps);
        let _ = writeln!(
            table,
            "| {} | {} ({}) | {:.1} ({:.1}) | {:.2} | {:.2} |",
            entry.name,
            s.steps,
            walk.true_steps,
            s.distance_m,
            walk.walked_m,
            s.mean_error_m,
            s.final_error_m
        );
        let mut pts = vec![start];
        pts.extend(steps.iter().map(|s| (s.north_m, s.east_m)));
        tracks.push((entry.name.as_str(), colour, pts));
    }
    let svg = track_svg("PDR on the simulated walk: same steps, GyInt vs MAGYQ heading", &tracks);
    Ok(Some(PdrDemo { svg, table }))
}
