//! The paper's experiments (Renaudin & Combettes, Sensors 2014) reproduced on the simulator,
//! full length: §3.3.2 gyroscope quaternion model, §8.2.1 static 5000 s in a non-Earth field,
//! §8.2.2 walk with an exaggerated gyro bias, and the 1.5 km walk for every configs/*.toml (one
//! that does not build is reported). For the walk it also prints the time at or above 10° and its
//! longest stretch, the two reference-code configs started from the first sample's TRIAD, MAGYQ
//! with Earth-only magnetic QSF references, and the axis of MAGYQ's attitude error outdoors.
//! Writes docs/walk_1500m_heading_error.svg.
//!
//! `cargo run --release --example reproduce_paper` (about ten seconds).
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/sim_common/mod.rs"]
mod sim_common;

use magyq::sim::field::SourceSpec;
use magyq::sim::gyro_quaternion_study::{StudyParams, run_study};
use magyq::sim::{ScenarioSpec, SimSample};
use plotters::prelude::*;
use sim_common::*;

fn main() {
    gyro_quaternion();
    static_non_earth();
    biased_walk();
    walk_1500m();
}

fn ks_text(k: &Option<magyq::sim::stats::KsResult>) -> String {
    k.map_or("-".into(), |k| {
        format!(
            "D={:.4} p={:.2} {}",
            k.d,
            k.p_value,
            if k.h0_kept { "H0 kept" } else { "H0 rejected" }
        )
    })
}

fn gyro_quaternion() {
    println!(
        "== §3.3.2 gyroscope quaternion model: 100 000 static samples at 100 Hz, Table 2 (deg) =="
    );
    let r = run_study(&StudyParams::table2_degree_reading(1));
    println!("crossover f_c = {:.3} Hz", r.crossover_hz);
    for (i, s) in r.rate_slopes.iter().enumerate() {
        println!(
            "rate axis {}: low {:+.1} dB/dec, high {:+.2} dB/dec",
            i + 1,
            s.low_db_per_decade,
            s.high_db_per_decade
        );
    }
    for (i, s) in r.quat_slopes.iter().enumerate() {
        println!(
            "q_yg[{}]: low {:+.1} dB/dec, high {:+.2} dB/dec",
            i + 1,
            s.low_db_per_decade,
            s.high_db_per_decade
        );
    }
    println!(
        "pooled: rate low {:+.1} / high {:+.2}; q_yg[2..4] low {:+.1} / high {:+.2} dB/dec",
        r.rate_pooled.low_db_per_decade,
        r.rate_pooled.high_db_per_decade,
        r.quat_pooled.low_db_per_decade,
        r.quat_pooled.high_db_per_decade
    );
    for i in 0..4 {
        let pred = if i == 0 {
            String::from("(0 at first order)")
        } else {
            format!(
                "(Eq 24: {:.3e}, {:.3e})",
                r.predicted_white[i - 1],
                r.predicted_random_walk[i - 1]
            )
        };
        println!(
            "q_yg[{}] Allan fit: white {:.3e} /√Hz, random walk {:.3e} /√s {pred}",
            i + 1,
            r.quat_white[i],
            r.quat_random_walk[i]
        );
    }
    for i in 0..4 {
        println!(
            "KS q_yg[{}] vs Eq 20 model: values {}; increments {}",
            i + 1,
            ks_text(&r.ks_values[i]),
            ks_text(&r.ks_increments[i])
        );
    }
    // how often H0 is kept over 20 seeds
    let mut kept_values = [0; 4];
    let mut kept_incr = [0; 4];
    let mut lows = Vec::new();
    for seed in 1..=20 {
        let r = run_study(&StudyParams::table2_degree_reading(seed));
        lows.push(r.rate_pooled.low_db_per_decade);
        for i in 0..4 {
            kept_values[i] += usize::from(r.ks_values[i].is_some_and(|k| k.h0_kept));
            kept_incr[i] += usize::from(r.ks_increments[i].is_some_and(|k| k.h0_kept));
        }
    }
    let mean = lows.iter().sum::<f64>() / lows.len() as f64;
    let sd = (lows.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (lows.len() - 1) as f64)
        .sqrt();
    println!("20 seeds: pooled low-band slope {mean:+.1} ± {sd:.1} dB/dec");
    println!(
        "20 seeds: H0 kept on values {kept_values:?}, on increments {kept_incr:?} (components 1-4)"
    );
}

fn print_angles(name: &str, errs: &[Option<AngleErrors>], range: std::ops::Range<usize>) {
    let s: Vec<String> = (0..3)
        .map(|a| {
            stat(errs, range.clone(), a)
                .map_or("-".into(), |s| format!("final {:+7.2}° rms {:6.2}°", s.last, s.rms))
        })
        .collect();
    println!("{name:>10}: roll {} | pitch {} | yaw {}", s[0], s[1], s[2]);
}

fn static_non_earth() {
    println!(
        "\n== §8.2.1 static 5000 s in a constant non-Earth field (51.5 µT, dip 60°, turned 20°) =="
    );
    let spec = scenario_spec("static_5000s_nonearth");
    run_static_non_earth(spec.clone());
    // Sensitivity: the same cabinet, weaker, so that the table's field (48.5 µT, dip 62°, still
    // turned 20°) also passes MAGYQ's first-case Earth test (configs/magyq.toml: 3 µT).
    println!(
        "\n-- the same, cabinet moment set for 48.5 µT, dip 62° (within 3 µT of the Earth's) --"
    );
    let mut weaker = spec;
    weaker.magnetic = vec![SourceSpec::Dipole {
        position_m: [20.5, 1.2, -0.2],
        moment_a_m2: [-1.36, 56.43, 86.73],
    }];
    run_static_non_earth(weaker);
}

/// Runs GyInt, QUEST and MAGYQ on a §8.2.1 scenario; prints final and RMS error per angle over
/// the table phase (phase 4).
fn run_static_non_earth(spec: ScenarioSpec) {
    let sc = build_scenario(spec);
    let samples = sc.run();
    let start = phase_start(&samples, 4);
    let f = samples[start].truth.field_nav_ut;
    println!(
        "static phase: samples {start}..{} ({:.0} s); field {:.2} µT, dip {:.2}°, turned {:.2}°",
        samples.len(),
        (samples.len() - start) as f64 / sc.spec.rate_hz,
        f.norm(),
        f[2].atan2(f[0].hypot(f[1])).to_degrees(),
        f[1].atan2(f[0]).to_degrees()
    );
    for name in ["gyint.toml", "quest.toml", "magyq.toml"] {
        let Some(text) = config_text(name) else {
            println!("{name:>10}: not shipped (skipped)");
            continue;
        };
        let mut f = build_filter(&text, name);
        let (errs, err) = run_errors(f.as_mut(), &samples);
        print_angles(name.trim_end_matches(".toml"), &errs, start..samples.len());
        if let Some(e) = err {
            println!("            stopped: {e}");
        }
    }
}

fn heading_stats(errs: &[Option<AngleErrors>], range: std::ops::Range<usize>) -> String {
    stat(errs, range, 2).map_or("-".into(), |s| {
        format!("rms {:6.2}° max {:6.2}° final {:+7.2}°", s.rms, s.max, s.last)
    })
}

fn biased_walk() {
    println!(
        "\n== §8.2.2 outdoor walk, gyro bias (0.20, -0.29, 0.34) °/s the filters start without =="
    );
    let sc = build_scenario(scenario_spec("walk_biased_gyro"));
    let samples = sc.run();
    let start = phase_start(&samples, 2);
    println!("{:.0} m, {:.0} s", sc.trajectory.timeline().walked_m(), sc.trajectory.duration_s());
    let magyq = edited(
        &config_text("magyq.toml").unwrap(),
        &[("initial_gyro_bias = \"static_window\"", "initial_gyro_bias = \"zero\"")],
    );
    let gyint = edited(
        &config_text("gyint.toml").unwrap(),
        &[("bias_from_static_window = true", "bias_from_static_window = false")],
    );
    for (name, text) in [("MAGYQ", magyq), ("GyInt-biased", gyint)] {
        let mut f = build_filter(&text, name);
        let (errs, _) = run_errors(f.as_mut(), &samples);
        println!("{name:>12}: heading {}", heading_stats(&errs, start..samples.len()));
        if name == "MAGYQ" {
            let d = f.named_diagnostics();
            let est: Vec<f64> = (1..4)
                .map(|i| d.by_name(&format!("x.gyro_quat_bias[{i}]")).unwrap() * 2.0 * 100.0)
                .collect();
            let truth = samples.last().unwrap().truth.gyro_bias_b;
            println!("              bias estimate {est:.5?} rad/s, true {:.5?}", truth.as_slice());
        }
    }
}

fn indoor(s: &SimSample) -> bool {
    let p = s.truth.position_m;
    (95.0..=165.0).contains(&p.x) && (-5.0..=85.0).contains(&p.y)
}

/// Heading-error summary of one filter on the 1.5 km walk, over the samples from the first step.
struct WalkSummary {
    line: String,
    first_estimate: Option<(f64, f64)>,
    first_under_10_s: Option<f64>,
}

/// Summarises the heading error of `errs` over `start..n` (seconds from sample indices at
/// `rate_hz`): RMS / max / final, outdoor and indoor RMS, time with |error| < 10° (share of the
/// walk), time at or above 10° and its longest stretch (when and where it starts).
fn walk_summary(
    samples: &[SimSample],
    errs: &[Option<AngleErrors>],
    start: usize,
    outside: &[usize],
    inside: &[usize],
    rate_hz: f64,
) -> WalkSummary {
    let n = errs.len();
    let rms_of = |idx: &[usize]| {
        let v: Vec<f64> = idx.iter().filter_map(|&i| errs[i].map(|e| e[2])).collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let yaw = |i: usize| errs[i].map(|e| e[2]);
    let under10 = (start..n).filter(|&i| yaw(i).is_some_and(|e| e.abs() < 10.0)).count();
    let above10 = (start..n).filter(|&i| yaw(i).is_some_and(|e| e.abs() >= 10.0)).count();
    let missing = (start..n).filter(|&i| yaw(i).is_none()).count();
    // longest run of consecutive samples at or above 10°
    let (mut best, mut best_at, mut run) = (0usize, start, 0usize);
    for i in start..n {
        if yaw(i).is_some_and(|e| e.abs() >= 10.0) {
            run += 1;
            if run > best {
                best = run;
                best_at = i + 1 - run;
            }
        } else {
            run = 0;
        }
    }
    let longest = if best == 0 {
        String::from("none")
    } else {
        let p = samples[best_at].truth.position_m;
        format!(
            "{:.1} s from t = {:.0} s at N {:.0} E {:.0} m, {}",
            best as f64 / rate_hz,
            best_at as f64 / rate_hz,
            p.x,
            p.y,
            if indoor(&samples[best_at]) { "indoors" } else { "outdoors" }
        )
    };
    let line = format!(
        "heading {} | outdoor rms {:.2}° indoor rms {:.2}° | |err| < 10° {:.1} % of the walk, \
         ≥ 10° {:.1} s (longest {longest}){}",
        heading_stats(errs, start..n),
        rms_of(outside),
        rms_of(inside),
        100.0 * under10 as f64 / (n - start) as f64,
        above10 as f64 / rate_hz,
        if missing > 0 {
            format!(", no estimate {:.1} s", missing as f64 / rate_hz)
        } else {
            String::new()
        }
    );
    let first_estimate = (0..n).find_map(|i| yaw(i).map(|e| (i as f64 / rate_hz, e)));
    let first_under_10_s =
        (0..n).find(|&i| yaw(i).is_some_and(|e| e.abs() < 10.0)).map(|i| i as f64 / rate_hz);
    WalkSummary { line, first_estimate, first_under_10_s }
}

fn walk_1500m() {
    println!(
        "\n== 1.5 km walk: outdoor start, perturbed building, back outdoors; every shipped config =="
    );
    let sc = build_scenario(scenario_spec("walk_1500m"));
    let samples = sc.run();
    let n = samples.len();
    let rate = sc.spec.rate_hz;
    let start = phase_start(&samples, 2);
    println!(
        "{:.0} m, {:.0} s, {} samples; first step at t = {:.1} s",
        sc.trajectory.timeline().walked_m(),
        sc.trajectory.duration_s(),
        n,
        start as f64 / rate
    );
    let yaw0 = magyq::geometry::euler_zyx_from_quat(&samples[0].truth.q_nav_from_body).yaw_rad;
    println!("true heading at t = 0: {:+.2}° (NED, from magnetic north)", yaw0.to_degrees());
    let inside: Vec<usize> = (start..n).filter(|&i| indoor(&samples[i])).collect();
    let outside: Vec<usize> = (start..n).filter(|&i| !indoor(&samples[i])).collect();
    // Every configs/*.toml, in file-name order; one that does not build is reported, not skipped.
    magyq::link_all_parts();
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(root().join("configs"))
        .expect("configs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for path in &files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut f = match magyq::eval::FilterConfig::load_and_build(path) {
            Ok((_, f)) => f,
            Err(e) => {
                println!("{name:>24}: does not build: {e}");
                continue;
            }
        };
        let (errs, err) = run_errors(f.as_mut(), &samples);
        let w = walk_summary(&samples, &errs, start, &outside, &inside, rate);
        println!(
            "{name:>24}: {}{}",
            w.line,
            err.map_or(String::new(), |e| format!(" (stopped: {e})"))
        );
        if let Some((t, e)) = w.first_estimate {
            println!(
                "{:>24}  first estimate at t = {t:.2} s, heading error {e:+.2}°; first |err| < 10° at t = {}",
                "",
                w.first_under_10_s.map_or("never".into(), |t| format!("{t:.1} s"))
            );
        }
        let pts =
            (0..n).step_by(50).filter_map(|i| errs[i].map(|e| (i as f64 / rate, e[2]))).collect();
        series.push((name, pts));
    }
    // The two configs that start from the BROAD example code's quaternion, started instead from
    // the TRIAD of the first sample (not plotted): separates the start from the filter.
    println!("-- the same with init = \"first_sample\" (TRIAD of the first sample) --");
    for name in ["madgwick_reference_code.toml", "mahony_reference_code.toml"] {
        let Some(text) = config_text(name) else { continue };
        let text = edited(
            &text,
            &[("\ninit = \"first_sample_reference_code\"", "\ninit = \"first_sample\"")],
        );
        let mut f = build_filter(&text, name);
        let (errs, _) = run_errors(f.as_mut(), &samples);
        let w = walk_summary(&samples, &errs, start, &outside, &inside, rate);
        println!("{:>24}: {}", name.trim_end_matches(".toml"), w.line);
        if let Some((t, e)) = w.first_estimate {
            println!("{:>24}  first estimate at t = {t:.2} s, heading error {e:+.2}°", "");
        }
    }
    // MAGYQ with its magnetic QSF update limited to Earth-reference periods (the "first case"
    // only; not the paper's filter): separates the relative references indoors from the rest.
    if let Some(text) = config_text("magyq.toml") {
        let text = edited(
            &text,
            &[("kind = \"qsf_magnetic\"", "kind = \"qsf_magnetic\"\nonly_earth_reference = true")],
        );
        let mut f = build_filter(&text, "magyq.toml, qsf_magnetic only_earth_reference");
        let (errs, _) = run_errors(f.as_mut(), &samples);
        let w = walk_summary(&samples, &errs, start, &outside, &inside, rate);
        println!(
            "-- magyq with qsf_magnetic only_earth_reference = true --\n{:>24}: {}",
            "magyq", w.line
        );
    }
    magyq_outdoor_axis(&samples, start, rate);
    let path = root().join("docs/walk_1500m_heading_error.svg");
    match plot(&path, &series) {
        Ok(()) => println!("plot: docs/walk_1500m_heading_error.svg ({} filters)", series.len()),
        Err(e) => println!("plot failed: {e}"),
    }
}

/// MAGYQ outdoors, from the first step to the building: its largest heading error, the axis of
/// its attitude error there against the direction of the field, and the share of these samples
/// inside an accelerometer quasi-static period (the only time its gravity updates apply).
fn magyq_outdoor_axis(samples: &[SimSample], start: usize, rate_hz: f64) {
    use magyq::geometry::{
        Frame, Quat, conj, convert_q_nav_from_body, quat_mul, rotation_vector_from_quat,
    };
    let Some(text) = config_text("magyq.toml") else { return };
    let mut f = build_filter(&text, "magyq.toml");
    let acc_period = f
        .named_diagnostics()
        .schema()
        .slot("det.acc.in_period")
        .expect("magyq reports det.acc.in_period");
    let end = (start..samples.len()).find(|&i| indoor(&samples[i])).unwrap_or(samples.len());
    let mut worst: Option<(usize, f64, Quat)> = None;
    let mut in_acc_period = 0usize;
    for (i, s) in samples[..end].iter().enumerate() {
        let est = f.step(&s.sample).expect("magyq on the walk");
        if i < start {
            continue;
        }
        in_acc_period += usize::from(f.named_diagnostics().get(acc_period) > 0.5);
        let Some(q) = est.q_nav_from_body else { continue };
        let q = convert_q_nav_from_body(&q, f.frame(), Frame::Ned);
        let yaw = angle_errors(&q, &s.truth.q_nav_from_body)[2];
        if worst.is_none_or(|(_, w, _)| yaw.abs() > w.abs()) {
            worst = Some((i, yaw, q));
        }
    }
    let Some((i, yaw, q)) = worst else { return };
    let truth = &samples[i].truth;
    let d = rotation_vector_from_quat(&quat_mul(&q, &conj(&truth.q_nav_from_body)));
    let axis = d.angle(&truth.field_nav_ut).to_degrees();
    let share = 100.0 * in_acc_period as f64 / (end - start).max(1) as f64;
    println!(
        "magyq outdoors, first step to the building (t {:.0}-{:.0} s): largest heading error \
         {yaw:+.2}° at t = {:.0} s, an attitude error of {:.2}° about an axis {:.1}° from the \
         field's direction; accelerometer quasi-static period on {share:.1} % of these samples",
        start as f64 / rate_hz,
        end as f64 / rate_hz,
        i as f64 / rate_hz,
        d.norm().to_degrees(),
        axis.min(180.0 - axis),
    );
}

fn plot(
    path: &std::path::Path,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    // ±30° shows the 10° bound and the differences between the filters; the 180° starts of
    // the reference-code configs run along the top edge (clipped).
    const Y: f64 = 30.0;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let t_max = series.iter().flat_map(|(_, p)| p.iter().map(|x| x.0)).fold(1.0, f64::max);
    let root = SVGBackend::new(path, (960, 540)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "1.5 km handheld walk (simulated): heading error of every shipped config",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, -Y..Y)?;
    chart
        .configure_mesh()
        .x_desc("time since the start of the recording (s)")
        .y_desc("heading error (deg, clipped to ±30)")
        .draw()?;
    // the paper's claim: MAGYQ's heading error stays under 10°
    let grey = RGBColor(90, 90, 90);
    for (k, bound) in [10.0, -10.0].into_iter().enumerate() {
        let s = chart.draw_series(DashedLineSeries::new(
            [(0.0, bound), (t_max, bound)],
            6,
            4,
            grey.stroke_width(1),
        ))?;
        if k == 0 {
            s.label("±10° (paper's bound)").legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(1))
            });
        }
    }
    // one colour per shipped config (nine), so no two legend entries share one
    let colors = [
        RGBColor(230, 25, 75),
        RGBColor(0, 130, 200),
        RGBColor(60, 180, 75),
        RGBColor(245, 130, 48),
        BLACK,
        RGBColor(145, 30, 180),
        RGBColor(70, 200, 210),
        RGBColor(170, 110, 40),
        RGBColor(128, 128, 0),
        RGBColor(240, 50, 230),
    ];
    for (k, (name, pts)) in series.iter().enumerate() {
        let c = colors[k % colors.len()];
        let width = if name == "magyq" { 2 } else { 1 };
        let clipped: Vec<(f64, f64)> = pts.iter().map(|&(t, e)| (t, e.clamp(-Y, Y))).collect();
        chart
            .draw_series(LineSeries::new(clipped, c.stroke_width(width)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
