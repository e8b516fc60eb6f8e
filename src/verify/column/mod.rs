//! Verification of the 1D column (SPEC §4.3, dissertation Ch. 6) from the files of a coupled
//! run folder: upward seepage (Table 6.2, the seepage transient, the quick condition) and
//! consolidation (Terzaghi profiles and degree of consolidation).
//!
//! This module owns the comparison of a finished run with the laws of [`super::soil`]; it
//! never runs a solver. It reads the run-folder contract of `orchestrator::coupled`:
//! `summary.json` (`results`, `parameters`), `pressure_profiles.csv` (`t,z,p`), `series.csv`
//! (`t,p_bottom,displacement,…`) and `settlement.csv` (`t,settlement`), with t counted from the
//! loading and z upward from the bottom wall. The DEM quantities (N, radius, density, k_n,
//! gravity) come from the loaded case; fluid, mesh, inlet and surcharge values from the
//! resolved case (the loaded case, else `summary.json` `parameters`), never from constants here.
//!
//! **Which column height.** The fluid sees the soil only through the porosity of the cells that
//! hold particles; the drained boundary is the top face of the topmost such cell (the cell above
//! is particle-free and has no resistance) and the impermeable/inlet boundary is the wall at
//! z = 0. With the mean porosity n̄ of those cells (the cells of the hydrostatic porosity profile
//! between the wall and the settled top), solid-volume conservation gives
//! their total height: H = N·V_p/((1 − n̄)·A) ([`super::soil::column_height`]). Every law here (Ergun Δp,
//! chain m_v, C_v, T_v, ζ = H − z) uses this H and n̄, so the references are evaluated at the
//! run's own porosity (SPEC §4.3: the printed analytical values assume n ≈ 0.4713). The physical
//! height of the settled chain (top of the top sphere, `column_height_m`) is reported for
//! information only.
//!
//! One file per concept: `run_files.rs` (reading the run folder), `model.rs` (the column of a run
//! and the checks every verification starts with), `seepage.rs` and `consolidation.rs` (the
//! analysis and verification of each problem) and `plots.rs`.
//!
//! To add a check: compute the reference in the analysis struct of the case from the model, and
//! push a [`Check`](super::report::Check) whose note states the tolerance and its reason.

mod consolidation;
mod model;
mod plots;
mod run_files;
mod seepage;
#[cfg(test)]
mod synthetic;

pub use consolidation::{
    bottom_decay_fit, buildup, verify_consolidation, Buildup, ConsolidationAnalysis,
    ConsolidationReference, TerzaghiEntry, CASE as CONSOLIDATION_CASE, MAX_PROFILE_GAP_TV,
};
pub use model::ColumnModel;
pub use plots::{plot_consolidation, plot_seepage};
pub(crate) use run_files::read_columns;
pub use run_files::{interpolate, Profile, RunFiles, TimeSeries};
pub use seepage::{
    steady_time_factor, verify_seepage, SeepageAnalysis, SeepageReference, TableEntry,
    TransientEntry, CASE as SEEPAGE_CASE,
};
