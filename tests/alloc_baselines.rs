//! The baselines (marg_ekf, mekf, euler_dcm, quest) and mekf_robust make no heap allocation per
//! `Filter::step` once initialised, on a rotating simulated run where their corrections apply.
#![allow(unsafe_code)] // a counting global allocator needs `unsafe impl GlobalAlloc`
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::sim::{Motion, Sim};
use magyq::eval::FilterConfig;
use magyq::sensors::ImuSample;

struct CountingAlloc;

static COUNT: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only this thread's allocations are counted while it is set.
    static ON: Cell<bool> = const { Cell::new(false) };
}

fn bump() {
    if ON.try_with(Cell::get).unwrap_or(false) {
        COUNT.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// Allocations during `f`, on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    ON.with(|t| t.set(true));
    let before = COUNT.load(Ordering::SeqCst);
    f();
    let n = COUNT.load(Ordering::SeqCst) - before;
    ON.with(|t| t.set(false));
    n
}

#[test]
fn baseline_steps_do_not_allocate() {
    magyq::link_all_parts();
    let sim = Sim {
        duration_s: 40.0,
        motion: Motion::Wobble { rest_s: 3.0, amplitude_rad_s: 0.4 },
        ..Sim::new()
    };
    let samples: Vec<ImuSample> = sim.run().into_iter().map(|(s, _)| s).collect();
    let (warmup, counted) = (1000, 2000);
    for name in ["marg_ekf.toml", "mekf.toml", "euler_dcm.toml", "quest.toml", "mekf_robust.toml"] {
        let text = std::fs::read_to_string(common::config(name)).unwrap();
        let mut f = FilterConfig::from_toml_str(&text, name).unwrap().build().unwrap();
        for s in &samples[..warmup] {
            f.step(s).unwrap();
        }
        assert!(f.summary().initialised_at.is_some(), "{name}: initialised in the warm-up");
        let window = &samples[warmup..warmup + counted];
        let n = allocations(|| {
            for s in window {
                assert!(f.step(s).unwrap().q_nav_from_body.is_some());
            }
        });
        assert_eq!(n, 0, "{name}: heap allocations in {counted} steps");
        // corrections did run in the counted window
        let c = f.summary().counters;
        let applied: u64 = c
            .iter()
            .filter(|(k, _)| {
                k.ends_with(".applied") || k.starts_with("quest.") && k.ends_with("updates")
            })
            .map(|(_, v)| *v)
            .sum();
        // mekf_robust updates at 10 Hz (and defers its covariance): fewer, but some
        let least = if name == "mekf_robust.toml" { 100 } else { 1000 };
        assert!(applied > least, "{name}: {c:?}");
        // the counter does see allocations (summary() builds strings)
        assert!(allocations(|| drop(f.summary())) > 0);
    }
}
