//! `magyq allan`: overlapping Allan deviation of every sensor axis of a static recording, the
//! noise parameters read from it (paper §3.2), and the TOML fragments the configs take.

use std::io::Write;
use std::path::PathBuf;

use magyq_allan::{AllanPoint, NoiseFit, StreamingAllan};
use magyq_sensors::ImuSample;
use serde::Serialize;

use crate::CliError;
use crate::outputs::Outputs;
use magyq_eval::plot::AllanPanel;

/// `magyq allan` arguments.
#[derive(Debug, clap::Args)]
pub struct AllanArgs {
    /// A static recording (the sensor at rest, hours long for the random walk): any input
    /// `magyq run` reads.
    #[arg(long)]
    pub input: PathBuf,
    /// Largest averaging time τ, s (memory grows with it, not with the record).
    #[arg(long, default_value_t = 1000.0)]
    pub max_tau_s: f64,
    /// Points of the τ grid per decade (1–100).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u16).range(1..=100))]
    pub per_decade: u16,
    /// Also write the curves and fits as JSON here (`-` = stdout, then nothing else is printed).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also draw the curves as SVG: one log-log panel per sensor.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Samples read before the sample periods are fixed (their median Δt per sensor).
const PROBE: usize = 1000;

/// Largest cluster size: the ring of each axis holds 2 m + 1 values (16 MB at this size).
const MAX_CLUSTER: usize = 1_000_000;

#[derive(Debug, Serialize)]
struct Axis {
    sensor: &'static str,
    axis: char,
    unit: &'static str,
    fit: NoiseFit,
    curve: Vec<AllanPoint>,
}

/// One sensor's three axes: its period, accumulators and counters.
struct Channel {
    name: &'static str,
    unit: &'static str,
    tau0_s: f64,
    axes: [StreamingAllan; 3],
    last_t_ns: Option<i64>,
    irregular: u64,
    non_finite: u64,
}

impl Channel {
    fn push(&mut self, t_ns: i64, v: &nalgebra::Vector3<f64>) {
        if !v.iter().all(|x| x.is_finite()) {
            self.non_finite += 1;
            return;
        }
        if let Some(last) = self.last_t_ns {
            let dt = (t_ns - last) as f64 * 1e-9;
            self.irregular += u64::from((dt / self.tau0_s - 1.0).abs() > 0.1);
        }
        self.last_t_ns = Some(t_ns);
        for (a, x) in self.axes.iter_mut().zip(v.iter()) {
            a.push(*x);
        }
    }
}

fn reading(s: &ImuSample, sensor: usize) -> Option<nalgebra::Vector3<f64>> {
    match sensor {
        0 => s.gyro_b,
        1 => s.acc_b,
        _ => s.mag_b_ut,
    }
}

/// Median time between a sensor's readings among `probe`, s.
fn median_period(probe: &[ImuSample], sensor: usize) -> Option<f64> {
    let t: Vec<i64> =
        probe.iter().filter(|s| reading(s, sensor).is_some()).map(|s| s.t_ns).collect();
    let mut dt: Vec<i64> = t.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0).collect();
    if dt.is_empty() {
        return None;
    }
    dt.sort_unstable();
    Some(dt[dt.len() / 2] as f64 * 1e-9)
}

pub(crate) fn run(args: &AllanArgs) -> Result<(), CliError> {
    if !(args.max_tau_s.is_finite() && args.max_tau_s > 0.0) {
        return Err(CliError::config(anyhow::anyhow!(
            "--max-tau-s must be positive, got {}",
            args.max_tau_s
        )));
    }
    let to_stdout = args.json.as_deref().is_some_and(|p| p.as_os_str() == "-");
    let mut outputs = Outputs::new(to_stdout);
    if let Some(p) = args.json.as_deref().filter(|_| !to_stdout) {
        outputs.declare_format("--json", p, "JSON", &["json"])?;
    }
    if let Some(p) = args.plot.as_deref() {
        outputs.declare_format("--plot", p, "SVG", &["svg"])?;
    }
    outputs.prepare([&args.input])?;
    let source = magyq_io::open_input(&args.input).map_err(CliError::run)?;
    let mut records = source.map(|r| r.map(|r| r.sample));
    let mut probe = Vec::with_capacity(PROBE);
    for r in records.by_ref().take(PROBE) {
        probe.push(r.map_err(CliError::run)?);
    }
    const SENSORS: [(&str, &str); 3] = [("gyro", "rad/s"), ("acc", "m/s²"), ("mag", "µT")];
    let periods: Vec<Option<f64>> = (0..3).map(|k| median_period(&probe, k)).collect();
    // checked before anything is sized by it
    for (k, tau0_s) in periods.iter().enumerate() {
        let Some(tau0_s) = *tau0_s else { continue };
        let m_max = args.max_tau_s / tau0_s;
        if m_max > MAX_CLUSTER as f64 {
            return Err(CliError::config(anyhow::anyhow!(
                "--max-tau-s {}: {} needs clusters of {m_max:.0} samples at its period {tau0_s:.6} \
                 s; at most {MAX_CLUSTER} (τ ≤ {:.0} s; memory grows with the largest cluster)",
                args.max_tau_s,
                SENSORS[k].0,
                MAX_CLUSTER as f64 * tau0_s
            )));
        }
    }
    let mut channels: Vec<Option<Channel>> = periods
        .iter()
        .enumerate()
        .map(|(k, tau0_s)| {
            tau0_s.map(|tau0_s| {
                let m_max = ((args.max_tau_s / tau0_s).floor() as usize).max(1);
                Channel {
                    name: SENSORS[k].0,
                    unit: SENSORS[k].1,
                    tau0_s,
                    axes: std::array::from_fn(|_| {
                        StreamingAllan::new(tau0_s, m_max, usize::from(args.per_decade))
                    }),
                    last_t_ns: None,
                    irregular: 0,
                    non_finite: 0,
                }
            })
        })
        .collect();
    if channels.iter().all(Option::is_none) {
        return Err(CliError::run(anyhow::anyhow!(
            "{}: no sensor has two readings among the first {PROBE} samples",
            args.input.display()
        )));
    }
    let mut push = |s: &ImuSample| {
        for (k, ch) in channels.iter_mut().enumerate() {
            if let (Some(ch), Some(v)) = (ch.as_mut(), reading(s, k)) {
                ch.push(s.t_ns, &v);
            }
        }
    };
    for s in &probe {
        push(s);
    }
    for r in records {
        let s = r.map_err(CliError::run)?;
        push(&s);
    }
    let mut axes = Vec::new();
    let mut notes = Vec::new();
    for ch in channels.iter().flatten() {
        if ch.irregular > 0 || ch.non_finite > 0 {
            notes.push(format!(
                "{}: {} intervals off the period {:.6} s by more than 10 %, {} non-finite readings skipped",
                ch.name, ch.irregular, ch.tau0_s, ch.non_finite
            ));
        }
        for (a, axis) in ch.axes.iter().zip(['x', 'y', 'z']) {
            let curve = a.curve();
            axes.push(Axis {
                sensor: ch.name,
                axis,
                unit: ch.unit,
                fit: NoiseFit::from_curve(&curve),
                curve,
            });
        }
    }
    #[derive(Serialize)]
    struct Report<'a> {
        input: String,
        axes: &'a [Axis],
        notes: &'a [String],
    }
    let report = Report { input: args.input.display().to_string(), axes: &axes, notes: &notes };
    let json =
        serde_json::to_string_pretty(&report).map_err(|e| CliError::run(anyhow::anyhow!("{e}")))?;
    if let Some(p) = args.json.as_deref().filter(|_| !to_stdout) {
        outputs.add_bytes(p, json.as_bytes())?;
    }
    if let Some(p) = args.plot.as_deref() {
        let title = format!("Allan deviation of {}", args.input.display());
        let staged =
            magyq_eval::plot::allan_curves(p, &title, &panels(&axes)).map_err(CliError::run)?;
        outputs.add(staged)?;
    }
    // the JSON and the plot appear together, or neither does
    outputs.commit()?;
    if to_stdout {
        println!("{json}");
        return Ok(());
    }
    print!("{}", text_report(&axes, &notes));
    let _ = std::io::stdout().flush();
    Ok(())
}

/// One panel per sensor, one curve per axis.
fn panels(axes: &[Axis]) -> Vec<AllanPanel> {
    let mut out: Vec<AllanPanel> = Vec::new();
    for a in axes {
        if out.last().is_none_or(|p| p.title != a.sensor) {
            out.push(AllanPanel {
                title: a.sensor.to_owned(),
                y_desc: format!("σ(τ) ({})", a.unit),
                curves: Vec::new(),
            });
        }
        if let Some(p) = out.last_mut() {
            let pts = a.curve.iter().map(|q| (q.tau_s, q.adev)).collect();
            p.curves.push((a.axis.to_string(), pts));
        }
    }
    out
}

fn cell(v: Option<(f64, f64)>) -> String {
    v.map_or("–".to_owned(), |(x, t)| format!("{x:.3e} (τ {t:.3} s)"))
}

fn range_cell(v: Option<(f64, [f64; 2])>) -> String {
    v.map_or("–".to_owned(), |(x, [a, b])| format!("{x:.3e} (τ {a:.3}–{b:.3} s)"))
}

/// The table of fits and the TOML fragments.
fn text_report(axes: &[Axis], notes: &[String]) -> String {
    let mut s = String::from(
        "| sensor | axis | white noise N (unit·√s) | random walk K (unit/√s) | bias instability B (unit) |\n|---|---|---|---|---|\n",
    );
    for a in axes {
        s += &format!(
            "| {} ({}) | {} | {} | {} | {} |\n",
            a.sensor,
            a.unit,
            a.axis,
            range_cell(a.fit.white_noise),
            range_cell(a.fit.random_walk),
            cell(a.fit.bias_instability)
        );
    }
    for n in notes {
        s += &format!("\nnote: {n}\n");
    }
    let three = |sensor: &str, pick: fn(&NoiseFit) -> Option<f64>| -> Option<[f64; 3]> {
        let v: Vec<f64> =
            axes.iter().filter(|a| a.sensor == sensor).filter_map(|a| pick(&a.fit)).collect();
        (v.len() == 3).then(|| [v[0], v[1], v[2]])
    };
    let fmt = |v: [f64; 3]| format!("[{:.3e}, {:.3e}, {:.3e}]", v[0], v[1], v[2]);
    s += "\n# [filter.process] noise keys of MAGYQ and the EKF configs (rad/s/√Hz, rad/s/√s):\n";
    match three("gyro", |f| f.white_noise.map(|w| w.0)) {
        Some(v) => s += &format!("gyro_noise_rad_s_sqrt_hz = {}\n", fmt(v)),
        None => s += "# gyro_noise_rad_s_sqrt_hz: no −½ slope on every axis\n",
    }
    match three("gyro", |f| f.random_walk.map(|w| w.0)) {
        Some(v) => s += &format!("gyro_bias_rw_rad_s_sqrt_s = {}\n", fmt(v)),
        None => {
            s += "# gyro_bias_rw_rad_s_sqrt_s: no +½ slope on every axis (a longer record shows it)\n"
        }
    }
    s += "\n# configs/sensors profile (magyq_sim ErrorModelSpec):\n";
    for (sensor, table, unit) in
        [("gyro", "gyro", "rad/s"), ("acc", "accel", "m/s2"), ("mag", "mag", "uT")]
    {
        if !axes.iter().any(|a| a.sensor == sensor) {
            continue;
        }
        s += &format!("[{table}]\nunit = \"{unit}\"\n");
        if let Some(v) = three(sensor, |f| f.white_noise.map(|w| w.0)) {
            s += &format!("white_noise_density = {}\n", fmt(v));
        }
        if let Some(v) = three(sensor, |f| f.random_walk.map(|w| w.0)) {
            s += &format!("random_walk_density = {}\n", fmt(v));
        }
        if let Some(v) = three(sensor, |f| f.bias_instability.map(|w| w.0)) {
            s += &format!("bias_instability = {}\n", fmt(v));
        }
    }
    s
}
