//! The memory a run will need, estimated before anything is allocated, and the check that
//! the machine can hold it.
//!
//! The native engines hold per particle its state, contact list and neighbour list, and
//! the coupling's per-particle exchange arrays; per fluid cell the fields (U, p, n, n⁰,
//! U⁰, face fluxes), the sparse matrices of the momentum and pressure equations, the
//! Krylov vectors of the linear solvers and the exchange fields. The coefficients below
//! are the heap peaks measured per particle and per cell on a native coupled run
//! (`tests/memory_estimate.rs`, which checks that this estimate covers the measured peak
//! within a factor 2): 1,180 B per cell (128 → 65,536 cells) and 903 B per particle
//! (768 → 7,680 spheres; one contact slot per candidate pair, `dem::pipeline`), taken
//! about 1.1–1.27× higher for what the measurement misses (allocator overhead, longer
//! contact lists of denser packings), and 512 KiB for the rest. External engines (YADE, OpenFOAM) hold their own
//! copies in their own processes, so their runs need more than this: the estimate is a
//! floor for them.

use crate::case::{CaseError, CoupledCase, LoadedCase};
use crate::dem::setup::DemSetup;

/// Heap per particle of a native coupled run [bytes].
pub const BYTES_PER_PARTICLE: u64 = 1000;
/// Heap per fluid cell of a native coupled run [bytes].
pub const BYTES_PER_CELL: u64 = 1500;
/// Heap of a run independent of its size (buffers, observers, the case) [bytes].
pub const BYTES_BASE: u64 = 1 << 19;

/// The estimated heap of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub particles: u64,
    pub cells: u64,
}

impl MemoryEstimate {
    /// Total [bytes].
    pub fn total(&self) -> u64 {
        BYTES_BASE
            .saturating_add(self.particles.saturating_mul(BYTES_PER_PARTICLE))
            .saturating_add(self.cells.saturating_mul(BYTES_PER_CELL))
    }
}

impl MemoryEstimate {
    /// The estimate of a resolved scene and its fluid side.
    pub fn of(dem: &DemSetup, coupled: Option<&CoupledCase>) -> Self {
        MemoryEstimate {
            particles: dem.particles.len() as u64,
            cells: coupled.map_or(0, |c| {
                c.mesh
                    .cells
                    .iter()
                    .fold(1u64, |a, &n| a.saturating_mul(n as u64))
            }),
        }
    }
}

/// The estimate of a loaded case.
pub fn estimate(case: &LoadedCase) -> MemoryEstimate {
    MemoryEstimate::of(&case.dem, case.coupled.as_ref())
}

/// Memory the machine can give a new process now [bytes]: `MemAvailable` of
/// /proc/meminfo (free memory plus what the kernel can reclaim), `None` where unknown.
pub fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map(|kb| kb * 1024)
}

/// Refuse a run whose estimate exceeds `available` memory, naming the sizes that set it.
pub fn check(e: MemoryEstimate, available: Option<u64>) -> Result<(), CaseError> {
    let Some(avail) = available else {
        return Ok(());
    };
    let need = e.total();
    if need <= avail {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    let key = if e.cells.saturating_mul(BYTES_PER_CELL)
        >= e.particles.saturating_mul(BYTES_PER_PARTICLE)
    {
        "mesh.cells"
    } else {
        "dem.particles"
    };
    Err(CaseError::invalid(
        key,
        format!(
            "the run needs about {:.1} GiB ({} particles × {BYTES_PER_PARTICLE} B + {} cells × \
             {BYTES_PER_CELL} B), and this machine has {:.1} GiB available: use fewer cells or \
             particles, or a larger machine",
            gib(need),
            e.particles,
            e.cells,
            gib(avail)
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_billion_cells_is_refused_with_the_estimate_and_a_small_case_passes() {
        let big = MemoryEstimate {
            particles: 100,
            cells: 1_000_000_000,
        };
        let err = check(big, Some(24 << 30)).unwrap_err();
        assert_eq!(err.key, "mesh.cells");
        assert!(err.message.contains("GiB") && err.message.contains("1000000000 cells"));
        let many = MemoryEstimate {
            particles: 1 << 40,
            cells: 52,
        };
        assert_eq!(
            check(many, Some(24 << 30)).unwrap_err().key,
            "dem.particles"
        );
        let small = MemoryEstimate {
            particles: 100,
            cells: 52,
        };
        check(small, Some(24 << 30)).unwrap();
        check(big, None).unwrap();
        assert!(available().is_some_and(|a| a > 0));
    }
}
