//! Step detection + step length + track per sample (on top of the attitude filter, whose
//! quaternion is given): `cargo bench -p magyq_pdr`.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use magyq_pdr::{DetectorParams, Pdr, PdrConfig, StepDetector};

/// A 60 s synthetic walk at 100 Hz, 1.8 steps/s.
fn walk() -> Vec<(f64, [f64; 3])> {
    (0..6000)
        .map(|k| {
            let t = k as f64 * 0.01;
            let ph = (2.0 * std::f64::consts::PI * 1.8 * t).sin();
            (t, [0.3 * ph, 3.0 + 0.8 * ph, 9.3 + 2.5 * ph.max(0.0).powi(3)])
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let s = walk();
    let mut g = c.benchmark_group("pdr");
    g.throughput(Throughput::Elements(s.len() as u64));
    g.bench_function("detector_per_sample", |b| {
        b.iter(|| {
            let mut d = StepDetector::new(DetectorParams::default()).unwrap();
            let mut n = 0;
            for (t, a) in &s {
                n += d.push(*t, *a).len();
            }
            black_box(n)
        })
    });
    let q = [0.92388, 0.0, 0.0, 0.38268];
    // the shipped configs (misalignment off) and with the misalignment estimate on
    for (name, misalignment) in [
        ("detect_length_heading_track_per_sample", false),
        ("detect_length_heading_misalignment_track_per_sample", true),
    ] {
        let text = format!("name = \"bench\"\n[heading]\nmisalignment = {misalignment}\n");
        let cfg = PdrConfig::from_toml(&text, Path::new("bench.toml")).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut p = Pdr::new(&cfg).unwrap();
                let mut n = 0;
                for (t, a) in &s {
                    n += p.push(*t, *a, Some(q)).len();
                }
                black_box((n, p.track().north_m))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
