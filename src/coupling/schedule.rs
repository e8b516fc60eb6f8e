//! Exchange schedule between the DEM and the fluid (SPEC §3.9).
//!
//! NDF (= YADE's ntFoam) DEM steps make one fluid step, Δt_f = NDF·Δt_DEM. The counter starts at
//! NDF so that the first exchange happens at DEM step k = 0 (the hydrostatic start already
//! carries f_D), then every NDF steps: k = 0, NDF, 2·NDF, … Between exchanges the DEM keeps
//! adding the stored f_D (held constant).

use crate::error::CaseError;

/// The FluidDragForceEngine counter of SPEC §3.9.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExchangeSchedule {
    ndf: u64,
    counter: u64,
    exchanges: u64,
}

impl ExchangeSchedule {
    /// A schedule with `ndf` ≥ 1 DEM steps per fluid step; `key` names it in errors.
    pub fn new(ndf: u64, key: &str) -> Result<Self, CaseError> {
        if ndf == 0 {
            return Err(CaseError::out_of_range(key, 0.0, ">= 1"));
        }
        Ok(ExchangeSchedule {
            ndf,
            counter: ndf,
            exchanges: 0,
        })
    }

    /// NDF.
    pub fn ndf(&self) -> u64 {
        self.ndf
    }

    /// Advance by one DEM step; returns true if this step exchanges data (bin, one fluid step,
    /// new f_D). Otherwise the stored f_D is reused.
    pub fn tick(&mut self) -> bool {
        if self.counter == self.ndf {
            self.counter = 1;
            self.exchanges += 1;
            true
        } else {
            self.counter += 1;
            false
        }
    }

    /// Fluid time step Δt_f = NDF·Δt_DEM [s].
    pub fn fluid_dt(&self, dem_dt: f64) -> f64 {
        self.ndf as f64 * dem_dt
    }

    /// Number of exchanges so far.
    pub fn exchanges(&self) -> u64 {
        self.exchanges
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_exchange_at_step_zero_then_every_ndf() {
        for ndf in [1u64, 3, 10] {
            let mut s = ExchangeSchedule::new(ndf, "coupling.ndf").unwrap();
            let steps: Vec<u64> = (0..35u64).filter(|_| s.tick()).collect();
            let expected: Vec<u64> = (0..35u64).filter(|k| k % ndf == 0).collect();
            assert_eq!(steps, expected, "ndf {ndf}");
            assert_eq!(s.exchanges(), expected.len() as u64);
            // Fluid clock = DEM clock at each exchange: t_f after the m-th exchange is m·NDF·dt.
            assert!((s.fluid_dt(1e-5) - ndf as f64 * 1e-5).abs() < 1e-20);
        }
        assert!(ExchangeSchedule::new(0, "coupling.ndf").is_err());
    }
}
