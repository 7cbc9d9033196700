//! `magyq pdr --config C --input REC --output track.csv`: steps, Eq 47 lengths, headings from
//! the config's attitude filter and the track.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use magyq_eval::FilterConfig;
use magyq_filters::Filter;
use magyq_geometry::{Frame, convert_q_nav_from_body};
use magyq_io::{InputSpec, IoError, Record, RecordSource, TrackMcapWriter, open_input_with};
use magyq_pdr::{Pdr, PdrConfig, PdrStep};
use magyq_sensors::Sensor;

use crate::CliError;
use crate::outputs::Outputs;

/// Arguments of `magyq pdr` (without a subcommand).
#[derive(Debug, clap::Args)]
pub struct PdrRunArgs {
    /// PDR config (configs/pdr/*.toml): detector, step length (Eq 47), heading filter, start.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Input recording (any layout `magyq run` reads); it must have an accelerometer.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Track: `.csv` (`t_s,north_m,east_m,distance_m,heading_rad`, the start and one row per
    /// step) or `.mcap` (Foxglove: positions, attitude along the track and the whole track).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Steps CSV: `t_s,freq_hz,length_m,heading_rad,north_m,east_m`, one row per step.
    #[arg(long)]
    pub steps_output: Option<PathBuf>,
    /// The track as SVG (north/east metres), with the reference track where the input has one
    /// (tyrex `ref_px, ref_py`; magyq-sim `pos_n_m, pos_e_m`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// `--input-map`, `--topics`: the recording's mapping over the heading filter's `[input]`
    /// (an accelerometer-only CSV needs one when the config names no filter).
    #[command(flatten)]
    pub input_map: crate::InputMapArgs,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// A PDR config with its heading filter built (if it names one) and the input mapping to use.
pub(crate) struct Loaded {
    pub cfg: PdrConfig,
    /// The heading filter's name and the running filter.
    pub filter: Option<(String, Box<dyn Filter>)>,
    pub spec: InputSpec,
}

pub(crate) fn load(path: &Path, map: &crate::InputMapArgs) -> Result<Loaded, CliError> {
    let cfg = PdrConfig::load(path).map_err(CliError::config)?;
    let filter =
        match &cfg.heading.filter {
            Some(f) => Some(FilterConfig::load_and_build(f).map_err(|e| {
                CliError::config(anyhow!("{}: heading.filter: {e}", path.display()))
            })?),
            None => None,
        };
    let mapping = map.load()?;
    let own = filter.as_ref().and_then(|(c, _): &(FilterConfig, _)| c.input.clone());
    let filter = filter.map(|(c, f)| (c.name, f));
    let spec = mapping.apply(own).unwrap_or_default();
    spec.validate().map_err(|e| CliError::config(anyhow!("{}: {e}", path.display())))?;
    Ok(Loaded { cfg, filter, spec })
}

/// Opens the input and refuses it before the run when it has no accelerometer.
pub(crate) fn open(input: &Path, spec: &InputSpec) -> Result<Box<dyn RecordSource>, CliError> {
    let source = open_input_with(input, spec).map_err(CliError::run)?;
    if let Some(set) = source.sensors()
        && !set.contains(Sensor::Accelerometer)
    {
        return Err(CliError::run(anyhow!(
            "{}: PDR needs an accelerometer, but the input provides {} ({})",
            input.display(),
            set,
            source.describe()
        )));
    }
    Ok(source)
}

/// What a PDR run produced.
pub(crate) struct Run {
    pub steps: Vec<PdrStep>,
    /// `(t_s, q_nav_from_body NED)` of the heading filter at 10 Hz (for the MCAP output).
    pub poses: Vec<(f64, [f64; 4])>,
    pub start: (f64, f64, f64),
    pub samples: u64,
    pub acc_samples: u64,
    pub attitude_samples: u64,
}

/// Runs detector + filter over the input.
pub(crate) fn run_pdr(loaded: &mut Loaded, input: &Path) -> Result<Run, CliError> {
    let mut source = open(input, &loaded.spec)?;
    let describe = source.describe();
    run_records(loaded, input, source.by_ref(), &describe)
}

/// Runs detector + filter over records already opened (`input` and `describe` name them).
pub(crate) fn run_records(
    loaded: &mut Loaded,
    input: &Path,
    records: impl Iterator<Item = Result<Record, IoError>>,
    describe: &str,
) -> Result<Run, CliError> {
    let mut pdr = Pdr::new(&loaded.cfg).map_err(CliError::config)?;
    let mut steps = Vec::new();
    let mut poses = Vec::new();
    let (mut samples, mut acc_samples, mut attitude_samples) = (0u64, 0u64, 0u64);
    let mut t0 = None;
    for record in records {
        let record = record.map_err(CliError::run)?;
        samples += 1;
        let q = match loaded.filter.as_mut() {
            Some((_, f)) => {
                let est = f.step(&record.sample).map_err(|e| {
                    CliError::run(anyhow!(
                        "{}: sample {}: heading filter: {e}",
                        input.display(),
                        record.index
                    ))
                })?;
                let frame = f.frame();
                est.q_nav_from_body.map(|q| {
                    let q = if frame == Frame::Ned {
                        q
                    } else {
                        convert_q_nav_from_body(&q, frame, Frame::Ned)
                    };
                    [q[0], q[1], q[2], q[3]]
                })
            }
            None => None,
        };
        let Some(acc) = record.sample.acc_b else { continue };
        acc_samples += 1;
        attitude_samples += u64::from(q.is_some());
        let t = record.sample.t_s();
        t0.get_or_insert(t);
        if let Some(q) = q
            && poses.last().is_none_or(|&(tl, _): &(f64, [f64; 4])| t - tl >= POSE_INTERVAL_S)
        {
            poses.push((t, q));
        }
        steps.extend_from_slice(pdr.push(t, [acc[0], acc[1], acc[2]], q));
    }
    steps.extend_from_slice(pdr.finish());
    if acc_samples == 0 {
        return Err(CliError::run(anyhow!(
            "{}: no accelerometer sample in {samples} records ({describe})",
            input.display()
        )));
    }
    let tr = &loaded.cfg.track;
    Ok(Run {
        steps,
        poses,
        start: (t0.unwrap_or(0.0), tr.north_m, tr.east_m),
        samples,
        acc_samples,
        attitude_samples,
    })
}

/// Attitudes kept for the MCAP output, one per this interval, s (10 Hz).
const POSE_INTERVAL_S: f64 = 0.1;

/// The track as Foxglove messages, merged in time: positions per step, the attitude at 10 Hz
/// drawn at the track position of its time, the whole track at the end.
fn track_mcap(path: &Path, name: &str, run: &Run) -> Result<magyq_io::publish::Staged, CliError> {
    let e = CliError::run;
    let mut w = TrackMcapWriter::create(path, env!("CARGO_PKG_VERSION"), name).map_err(e)?;
    let (mut n, mut ea) = (run.start.1, run.start.2);
    let mut k = 0;
    for &(t, q) in &run.poses {
        while k < run.steps.len() && run.steps[k].t_s <= t {
            let s = &run.steps[k];
            w.step(s.t_s, s.north_m, s.east_m, s.heading_rad).map_err(e)?;
            if s.north_m.is_finite() {
                (n, ea) = (s.north_m, s.east_m);
            }
            k += 1;
        }
        w.attitude(t, n, ea, &magyq_geometry::Quat::new(q[0], q[1], q[2], q[3])).map_err(e)?;
    }
    for s in &run.steps[k..] {
        w.step(s.t_s, s.north_m, s.east_m, s.heading_rad).map_err(e)?;
    }
    w.finish_staged().map_err(e)
}

fn num(v: f64) -> String {
    if v.is_finite() { format!("{v:.6}") } else { "NaN".into() }
}

/// `steps.csv`: the config name, then one row per step.
pub(crate) fn steps_csv(name: &str, steps: &[PdrStep]) -> String {
    let mut s =
        format!("# magyq pdr config={name}\nt_s,freq_hz,length_m,heading_rad,north_m,east_m\n");
    for p in steps {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            num(p.t_s),
            num(p.freq_hz),
            num(p.length_m),
            num(p.heading_rad),
            num(p.north_m),
            num(p.east_m)
        );
    }
    s
}

fn track_csv(name: &str, run: &Run) -> String {
    let mut s =
        format!("# magyq pdr track config={name}\nt_s,north_m,east_m,distance_m,heading_rad\n");
    let (t0, n0, e0) = run.start;
    let _ = writeln!(s, "{},{},{},0.000000,NaN", num(t0), num(n0), num(e0));
    let mut d = 0.0;
    for p in &run.steps {
        d += p.length_m;
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            num(p.t_s),
            num(p.north_m),
            num(p.east_m),
            num(d),
            num(p.heading_rad)
        );
    }
    s
}

/// One track of a plot: label, SVG colour, (north, east) points in metres.
pub(crate) type PlotTrack<'a> = (&'a str, &'a str, Vec<(f64, f64)>);

/// The track as a small SVG: east to the right, north up, equal scales, a 1-2-5 grid.
pub(crate) fn track_svg(title: &str, tracks: &[PlotTrack]) -> String {
    let pts = tracks
        .iter()
        .flat_map(|(_, _, p)| p.iter())
        .filter(|(n, e)| n.is_finite() && e.is_finite());
    let (mut n_min, mut n_max, mut e_min, mut e_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &(n, e) in pts {
        n_min = n_min.min(n);
        n_max = n_max.max(n);
        e_min = e_min.min(e);
        e_max = e_max.max(e);
    }
    let span = (n_max - n_min).max(e_max - e_min).max(1.0) * 1.1;
    let (cn, ce) = (0.5 * (n_min + n_max), 0.5 * (e_min + e_max));
    let size = 600.0;
    let margin = 50.0;
    let scale = (size - 2.0 * margin) / span;
    let x = |e: f64| margin + (e - ce + span / 2.0) * scale;
    let y = |n: f64| margin + (cn + span / 2.0 - n) * scale;
    let raw = span / 8.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step =
        [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(mag * 10.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{}\" viewBox=\"0 0 {size} {}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{margin}\" y=\"25\" font-size=\"14\">{}</text>\n",
        size + 30.0,
        size + 30.0,
        xml(title)
    );
    let mut k = ((ce - span / 2.0) / step).ceil();
    while k * step <= ce + span / 2.0 {
        let g = k * step + 0.0; // no "-0" label
        let _ = writeln!(
            s,
            "<line x1=\"{0:.1}\" y1=\"{margin}\" x2=\"{0:.1}\" y2=\"{1}\" stroke=\"#ddd\"/><text x=\"{0:.1}\" y=\"{2}\" text-anchor=\"middle\">{3}</text>",
            x(g),
            size - margin,
            size - margin + 15.0,
            g
        );
        k += 1.0;
    }
    let mut k = ((cn - span / 2.0) / step).ceil();
    while k * step <= cn + span / 2.0 {
        let g = k * step + 0.0;
        let _ = writeln!(
            s,
            "<line x1=\"{margin}\" y1=\"{0:.1}\" x2=\"{1}\" y2=\"{0:.1}\" stroke=\"#ddd\"/><text x=\"{2}\" y=\"{0:.1}\" text-anchor=\"end\">{3}</text>",
            y(g),
            size - margin,
            margin - 4.0,
            g
        );
        k += 1.0;
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">east, m</text>",
        size / 2.0,
        size - margin + 32.0
    );
    let _ = writeln!(
        s,
        "<text x=\"12\" y=\"{}\" transform=\"rotate(-90 12 {})\" text-anchor=\"middle\">north, m</text>",
        size / 2.0,
        size / 2.0
    );
    for (i, (label, colour, p)) in tracks.iter().enumerate() {
        let path: Vec<String> = p
            .iter()
            .filter(|(n, e)| n.is_finite() && e.is_finite())
            .map(|&(n, e)| format!("{:.1},{:.1}", x(e), y(n)))
            .collect();
        let _ = writeln!(
            s,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\" points=\"{}\"/>",
            path.join(" ")
        );
        let ly = margin + 15.0 + 16.0 * i as f64;
        let _ = writeln!(
            s,
            "<line x1=\"{0}\" y1=\"{ly}\" x2=\"{1}\" y2=\"{ly}\" stroke=\"{colour}\" stroke-width=\"3\"/><text x=\"{2}\" y=\"{3}\">{4}</text>",
            margin + 8.0,
            margin + 28.0,
            margin + 32.0,
            ly + 4.0,
            xml(label)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

pub(crate) fn run(args: &PdrRunArgs) -> Result<(), CliError> {
    let need = |v: &Option<PathBuf>, flag: &str| {
        v.clone().ok_or_else(|| {
            CliError::config(anyhow!("magyq pdr needs {flag} (usage: magyq pdr --config C --input REC --output track.csv; see --help)"))
        })
    };
    let config = need(&args.config, "--config")?;
    let input = need(&args.input, "--input")?;
    let output = need(&args.output, "--output")?;
    let mcap = crate::outputs::has_extension(&output, &["mcap"]);
    if !mcap && !crate::outputs::has_extension(&output, &["csv"]) {
        return Err(CliError::config(anyhow!(
            "--output {}: give a .csv or .mcap track file",
            output.display()
        )));
    }
    let mut loaded = load(&config, &args.input_map)?;
    let mut outputs = Outputs::new(args.quiet);
    outputs.declare(Some("--output"), &output)?;
    if let Some(p) = &args.steps_output {
        outputs.declare(Some("--steps-output"), p)?;
    }
    if let Some(p) = &args.plot {
        outputs.declare(Some("--plot"), p)?;
    }
    let filter_file = loaded.cfg.heading.filter.clone();
    let map_file = args.input_map.input_map.clone();
    outputs.prepare(
        [&config, &input].into_iter().chain(filter_file.as_ref()).chain(map_file.as_ref()),
    )?;
    let run = run_pdr(&mut loaded, &input)?;
    let name = loaded.cfg.name.clone();
    if mcap {
        outputs.add(track_mcap(&output, &name, &run)?)?;
    } else {
        outputs.add_bytes(&output, track_csv(&name, &run).as_bytes())?;
    }
    if let Some(p) = &args.steps_output {
        outputs.add_bytes(p, steps_csv(&name, &run.steps).as_bytes())?;
    }
    if let Some(p) = &args.plot {
        let mut pts = vec![(run.start.1, run.start.2)];
        pts.extend(run.steps.iter().map(|s| (s.north_m, s.east_m)));
        let file = input
            .file_name()
            .map_or_else(|| input.display().to_string(), |f| f.to_string_lossy().into_owned());
        let title = format!("PDR {name} on {file}");
        let mut tracks = vec![(name.as_str(), "#d62728", pts)];
        if let Some(r) = super::reference_track::read(&input, run.start)? {
            tracks.insert(0, ("reference", "#555555", r));
        }
        outputs.add_bytes(p, track_svg(&title, &tracks).as_bytes())?;
    }
    outputs.commit()?;
    if !args.quiet {
        let d: f64 = run.steps.iter().map(|s| s.length_m).sum();
        let heading = match &loaded.filter {
            Some((c, _)) if run.attitude_samples > 0 => format!("heading from {c}"),
            Some((c, _)) => format!("filter {c} never initialised: no heading"),
            None => "no heading filter".into(),
        };
        println!(
            "{name}: {} steps, {d:.1} m over {} accelerometer samples of {} ({heading})",
            run.steps.len(),
            run.acc_samples,
            run.samples
        );
        if let Some(last) = run.steps.last() {
            println!("final position: north {:.2} m, east {:.2} m", last.north_m, last.east_m);
        }
    }
    Ok(())
}
