//! The reference track of an input that has one, for the `magyq pdr --plot` SVG: tyrex merged
//! CSVs (`ref_px, ref_py`: Qualisys east, north) and magyq-sim CSVs (`pos_n_m, pos_e_m`).

use std::path::Path;

use magyq_io::read_columns_if_present;

use crate::CliError;

/// Most points drawn of a reference track.
const MAX_POINTS: usize = 5000;

/// (north, east) of the input's reference, moved so that its first valid point is the track's
/// start (`start` = (t, north, east)); `None` when the input has no reference positions.
pub(crate) fn read(
    input: &Path,
    start: (f64, f64, f64),
) -> Result<Option<Vec<(f64, f64)>>, CliError> {
    let name = input.to_string_lossy().to_ascii_lowercase();
    if !(name.ends_with(".csv") || name.ends_with(".csv.gz")) {
        return Ok(None);
    }
    let e = CliError::run;
    let pts: Vec<(f64, f64)> = if let Some(c) =
        read_columns_if_present(input, &["ref_px", "ref_py"]).map_err(e)?
    {
        c[0].iter().zip(&c[1]).map(|(&east, &north)| (north, east)).collect()
    } else if let Some(c) = read_columns_if_present(input, &["pos_n_m", "pos_e_m"]).map_err(e)? {
        c[0].iter().zip(&c[1]).map(|(&n, &e)| (n, e)).collect()
    } else {
        return Ok(None);
    };
    let pts: Vec<(f64, f64)> =
        pts.into_iter().filter(|(n, e)| n.is_finite() && e.is_finite()).collect();
    let Some(&(n0, e0)) = pts.first() else { return Ok(None) };
    let every = pts.len().div_ceil(MAX_POINTS).max(1);
    Ok(Some(
        pts.iter().step_by(every).map(|&(n, e)| (n - n0 + start.1, e - e0 + start.2)).collect(),
    ))
}
