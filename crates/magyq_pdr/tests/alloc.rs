//! `StepDetector::push` and `Pdr::push` make no heap allocation per sample.
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::sync::atomic::Ordering;

use common::{Walk, samples};
use magyq_pdr::{DetectorParams, Pdr, PdrConfig, StepDetector};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCS, TRACKED};

#[test]
fn no_allocation_per_sample() {
    let s = samples(&Walk { steps: 200, ..Walk::default() });
    let mut d = StepDetector::new(DetectorParams::default()).unwrap();
    let cfg =
        PdrConfig::from_toml("name = \"t\"\n[heading]\nmisalignment = true\n", Path::new("t.toml"))
            .unwrap();
    let mut pdr = Pdr::new(&cfg).unwrap();
    let q: [f64; 4] = [0.9, 0.1, -0.2, 0.3];
    let n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let q = q.map(|v| v / n.sqrt());
    let mut steps = 0;
    TRACKED.with(|t| t.set(true));
    for (t, a) in &s {
        steps += d.push(*t, *a).len();
        steps += pdr.push(*t, *a, Some(q)).len();
    }
    steps += d.finish().len() + pdr.finish().len();
    TRACKED.with(|t| t.set(false));
    assert_eq!(steps, 400);
    assert_eq!(ALLOCS.load(Ordering::Relaxed), 0);
}
