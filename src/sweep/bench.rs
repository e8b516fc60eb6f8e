//! `yadefoam bench sweep`: the same 60-run sweep of `reference/sinkhole_3d` (6 values of
//! d_m from 0.35 to 0.6 m, 10 seeds each, the 70° funnel) run one at a time and with
//! `jobs` at once, in one process, each into its own temporary folder; the ratio of the
//! two wall times is what SPEC §4.6's ensembles gain from the cores (issue: at most 0.6 on
//! two cores). Each run is a child `yadefoam run`, as in every sweep.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::{run_sweep, Param, SweepOptions};

/// The swept key and its values.
pub const PARAM: &str = "dem.particles.random.0.diameter.uniform_ratio.mean=0.35:0.6:0.05";
/// Seeds per value.
pub const REPEATS: usize = 10;

/// What `bench sweep` prints.
#[derive(Debug, Clone, Serialize)]
pub struct SweepBench {
    pub case: String,
    pub param: String,
    pub runs: usize,
    pub jobs: usize,
    /// Wall time of the sweep with one run at a time [s].
    pub serial_s: f64,
    /// Wall time with `jobs` runs at once [s].
    pub parallel_s: f64,
    /// parallel_s / serial_s.
    pub ratio: f64,
    /// Runs that did not complete (either sweep); 0 for a valid timing.
    pub not_completed: usize,
}

/// Time the sweep serially and with `jobs` runs at once.
pub fn sweep_speedup(case: &Path, sets: &[String], jobs: usize) -> Result<SweepBench, String> {
    let param = Param::parse(PARAM)?;
    let scratch = tempfile::tempdir().map_err(|e| format!("a temporary folder: {e}"))?;
    let options = |jobs: usize, name: &str| SweepOptions {
        case: case.to_path_buf(),
        param: param.clone(),
        repeats: REPEATS,
        seed_key: Some("dem.particles.random.0.seed".into()),
        jobs,
        out: scratch.path().join(name),
        sets: sets.to_vec(),
        dem: "native".into(),
        cfd: "native".into(),
        fit: Some("stable".into()),
        fit_as: None,
        fit_over: None,
        search: None,
    };
    let time = |o: SweepOptions| -> Result<(f64, usize, usize), String> {
        let t0 = Instant::now();
        let records = run_sweep(&o)?;
        let bad = records.iter().filter(|r| r.status != "completed").count();
        Ok((t0.elapsed().as_secs_f64(), records.len(), bad))
    };
    let (serial_s, runs, bad_serial) = time(options(1, "serial"))?;
    let (parallel_s, _, bad_parallel) = time(options(jobs, "parallel"))?;
    Ok(SweepBench {
        case: case.display().to_string(),
        param: PARAM.into(),
        runs,
        jobs,
        serial_s,
        parallel_s,
        ratio: parallel_s / serial_s,
        not_completed: bad_serial + bad_parallel,
    })
}
