//! The up-front memory estimate of a case (`case::memory`) against the heap a native run
//! really uses: a counting allocator records the peak while a coupled run builds its
//! engines and takes a few steps, at two mesh sizes and two particle counts. The estimate
//! must cover the measured peak (a run the check accepts does not run out of memory for
//! want of a term) and stay within 2× of it (a run that fits is not refused).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use yadefoam::case::Case;

struct Peak;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let now = CURRENT.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
        PEAK.fetch_max(now, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        CURRENT.fetch_sub(layout.size(), Ordering::SeqCst);
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            let now = CURRENT.fetch_add(new_size - layout.size(), Ordering::SeqCst) + new_size
                - layout.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        } else {
            CURRENT.fetch_sub(layout.size() - new_size, Ordering::SeqCst);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

/// Peak heap growth [bytes] of a short native run of reference/packed_bed_3d with
/// `cells` and a lattice `layers` high, and the case's estimate.
fn measure(cells: [usize; 3], layers: usize) -> (usize, u64) {
    let path = std::path::Path::new("reference/packed_bed_3d/case.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let height = (layers as f64 + 4.0) * 1e-3;
    let sets = [
        format!("mesh.cells=[{},{},{}]", cells[0], cells[1], cells[2]),
        format!("mesh.lengths=[0.008,0.008,{height}]"),
        format!("dem.particles.lattice.counts=[8,8,{layers}]"),
        "settle.tolerance=1e9".into(),
        "settle.fluid_force_tolerance=1e9".into(),
        "settle.min_time=5e-5".into(),
        "run.duration=5e-5".into(),
        // 32 × 32 × 64 cells are finer than the grains (refused by the limits): a run of
        // 5e-5 s is no physics, but it holds the fluid's share of the memory.
        "coupling.check_limits=false".into(),
    ];
    let loaded = Case::from_str(&text, path, &sets).unwrap();
    let estimate = yadefoam::case::memory::estimate(&loaded).total();
    let dir = tempfile::tempdir().unwrap();
    let base = CURRENT.load(Ordering::SeqCst);
    PEAK.store(base, Ordering::SeqCst);
    let r = yadefoam::orchestrator::run::run_native(&loaded, dir.path());
    let peak = PEAK.load(Ordering::SeqCst) - base;
    r.unwrap();
    (peak, estimate)
}

#[test]
fn the_estimate_covers_the_peak_heap_of_a_run_within_a_factor_two() {
    for (cells, layers) in [
        ([4, 4, 8], 12),
        ([32, 32, 64], 12),
        ([4, 4, 64], 12),
        ([4, 4, 64], 120),
    ] {
        let (peak, estimate) = measure(cells, layers);
        let n = cells.iter().product::<usize>();
        eprintln!(
            "cells {n:>6}, particles {:>5}: peak heap {peak:>10} B, estimate {estimate:>10} B ({:.2}×)",
            64 * layers,
            estimate as f64 / peak as f64
        );
        assert!(
            estimate as f64 >= peak as f64 && (estimate as f64) <= 2.0 * peak as f64,
            "cells {n}, {} particles: estimate {estimate} B against a peak of {peak} B",
            64 * layers
        );
    }
}
