//! Shared by the benchmarks: an allocation-counting allocator and a report.
#![allow(dead_code)] // each bench uses part of it

/// The tests' plain DOPRI5 (not part of the library), the reference the benchmarks compare with.
#[path = "../../tests/common/dopri5.rs"]
pub mod dopri5;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};


pub struct Counting;
pub static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

pub fn allocations() -> u64 {
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// Prints the median, min and max of per-step times (seconds) and the allocations per step.
pub fn report(title: &str, mut per_step: Vec<f64>, steps: usize, allocations_per_step: f64) {
    per_step.sort_by(f64::total_cmp);
    let median = per_step[per_step.len() / 2];
    println!("{title}");
    println!(
        "  median {:.3} us per step over {} rounds of {} steps (min {:.3} us, max {:.3} us)",
        median * 1e6,
        per_step.len(),
        steps,
        per_step[0] * 1e6,
        per_step[per_step.len() - 1] * 1e6
    );
    println!("  heap allocations per step: {allocations_per_step}");
}
