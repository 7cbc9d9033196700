//! The per-sample cost of step detection + length + heading + track, counted by `perf stat`
//! (cycles in user space do not grow with other processes' load, unlike wall time):
//!
//! ```text
//! cargo build --release -p magyq_pdr --example per_sample_cost
//! perf stat -e cycles:u,instructions:u target/release/examples/per_sample_cost detector 200
//! ```
//!
//! Modes: `detector`, `pdr` (shipped configs: misalignment off), `pdr_misalignment`, `none`
//! (only the synthetic samples: subtract it). Runs the 60 s, 100 Hz walk of the criterion bench
//! `repeat` times and prints the number of samples.
#![allow(clippy::unwrap_used)]

use std::hint::black_box;
use std::path::Path;

use magyq_pdr::{DetectorParams, Pdr, PdrConfig, StepDetector};

fn walk() -> Vec<(f64, [f64; 3])> {
    (0..6000)
        .map(|k| {
            let t = k as f64 * 0.01;
            let ph = (2.0 * std::f64::consts::PI * 1.8 * t).sin();
            (t, [0.3 * ph, 3.0 + 0.8 * ph, 9.3 + 2.5 * ph.max(0.0).powi(3)])
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("pdr", String::as_str);
    let repeat: usize = args.get(2).and_then(|r| r.parse().ok()).unwrap_or(100);
    let s = walk();
    let q = [0.92388, 0.0, 0.0, 0.38268];
    let mut n = 0usize;
    for _ in 0..repeat {
        match mode {
            "detector" => {
                let mut d = StepDetector::new(DetectorParams::default()).unwrap();
                for (t, a) in &s {
                    n += d.push(*t, *a).len();
                }
            }
            "pdr" | "pdr_misalignment" => {
                let text = format!(
                    "name = \"cost\"\n[heading]\nmisalignment = {}\n",
                    mode == "pdr_misalignment"
                );
                let mut p =
                    Pdr::new(&PdrConfig::from_toml(&text, Path::new("c.toml")).unwrap()).unwrap();
                for (t, a) in &s {
                    n += p.push(*t, *a, Some(q)).len();
                }
            }
            _ => {
                for (t, a) in &s {
                    n += usize::from(black_box(*t) > black_box(a[0]));
                }
            }
        }
    }
    black_box(n);
    println!("{mode}: {} samples", repeat * s.len());
}
