//! yadefoam: coupled CFD–DEM for saturated granular media.
//!
//! * [`error`]: the leaf error module (case-file errors naming the key, range checks).
//! * [`box_face`]: the six faces of an axis-aligned box (leaf; shared by DEM and fluid).
//! * [`case`]: case files (schema, validation, overrides).
//! * [`dem`]: the native DEM.
//! * [`backends`]: the `DemBackend` / `CfdBackend` traits and their engines.
//! * [`orchestrator`]: the run loops, generic over backends.
//! * [`output`]: run folder, summary, CSV.
//! * [`verify`]: analytical references and verification of the reference cases.
//! * [`compare`]: run-to-run comparison.
//! * [`reference`]: where the reference cases and the installed external programs are.
//! * [`heap`]: heap accounting (the binary's counting allocator, for `bench dem`).
//! * [`stats`]: statistics of run ensembles (logistic regression of stability).
//! * [`sweep`]: `yadefoam sweep`, ensembles of runs over a case key.
//! * [`bench`], [`bench_coupling`]: `yadefoam bench dem` and `yadefoam bench coupling`.

// `!(x > 0.0)` is used on purpose: it rejects NaN together with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod backends;
pub mod bench;
pub mod bench_cfd;
pub mod bench_coupling;
pub mod box_face;
pub mod case;
pub mod cfd;
pub mod cli;
pub mod compare;
pub mod coupling;
pub mod dem;
pub mod error;
pub mod heap;
pub mod observe;
pub mod orchestrator;
pub mod output;
pub mod reference;
pub mod signals;
pub mod stats;
pub mod sweep;
pub mod verify;
