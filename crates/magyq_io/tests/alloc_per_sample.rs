//! The reading loops allocate nothing per sample: counted with a global allocator over the
//! steady state of the Python-written ROS 2 bag (zstd chunks, CDR) and of the BROAD CSV.
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)

mod common;

use std::sync::atomic::Ordering;

use magyq_io::{InputSpec, RecordSource, open_input, open_input_with};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCS, TRACKED};

/// Allocations while reading `n` records after skipping `warm` (buffers reach their size).
fn allocations(mut src: Box<dyn RecordSource>, warm: usize, n: usize) -> usize {
    for r in src.by_ref().take(warm) {
        r.unwrap_or_else(|e| panic!("{e}"));
    }
    TRACKED.with(|t| t.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut read = 0;
    for r in src.by_ref().take(n) {
        if r.is_ok() {
            read += 1;
        }
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    TRACKED.with(|t| t.set(false));
    assert_eq!(read, n);
    after - before
}

#[test]
fn no_allocation_per_sample() {
    // MCAP: a 1 MiB zstd chunk of the bag holds a few thousand messages; the sans-io reader grows
    // its decompression buffer (reallocations) while it reads into a chunk — a few per chunk,
    // none per message
    let bag = open_input(&common::repo("tests/data/mcap/broad01_20s_ros2.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    let n = allocations(bag, 100, 5000);
    println!("MCAP: {n} allocations over 5000 samples (10000 messages)");
    assert!(n < 100, "MCAP: {n} allocations over 5000 samples: that is per message");
    // CSV (gzip): the line buffer is reused
    let csv = open_input(&common::repo("tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz"))
        .unwrap_or_else(|e| panic!("{e}"));
    let n = allocations(csv, 100, 20_000);
    println!("BROAD CSV: {n} allocations over 20000 samples");
    assert_eq!(n, 0, "BROAD CSV");
    let xio = open_input_with(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/xio/sensor_data_first300.csv"),
        &InputSpec::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let n = allocations(xio, 50, 200);
    println!("mapped CSV: {n} allocations over 200 samples");
    assert_eq!(n, 0, "mapped CSV");
}
