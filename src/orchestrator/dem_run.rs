//! DEM-only runs: step the engine, write `trajectory.csv` (and `contacts.csv` for the
//! two-particle stack) as it goes, then the case results in `summary.json`.

use std::time::Instant;

use nalgebra::Vector3;
use serde_json::{json, Value};

use super::progress::Progress;
use crate::backends::DemBackend;
use crate::case::dem::Derived;
use crate::case::{CaseKind, LoadedCase};
use crate::output::summary::Backends;
use crate::output::{RunDir, SeriesWriter, Summary};

/// A recorded DEM trajectory: times and the z of every particle.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// `z[row][particle]`.
    pub z: Vec<Vec<f64>>,
    /// `vz[row][particle]` (engine velocity, half a step behind the position).
    pub vz: Vec<Vec<f64>>,
}

/// Outcome of a DEM-only run.
#[derive(Debug, Clone)]
pub struct DemRun {
    pub trajectory: Trajectory,
    pub summary: Summary,
}

/// Error of a DEM run: what failed and where the partial results are.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Backend(#[from] crate::backends::BackendError),
    #[error("cannot write run output: {0}")]
    Io(#[from] std::io::Error),
}

/// Run `case` on `dem`, writing into `out`.
pub fn run_dem(
    case: &LoadedCase,
    dem: &mut dyn DemBackend,
    out: &RunDir,
    cfd_name: &str,
) -> Result<DemRun, RunError> {
    let start = Instant::now();
    let setup = &case.dem;
    let n = setup.particles.len();
    let derived = Derived::of(setup);
    let mut summary = Summary {
        case: case.case.name.clone(),
        status: "running".into(),
        backends: Backends {
            dem: dem.name().into(),
            cfd: cfd_name.into(),
        },
        parameters: serde_json::to_value(&case.case).unwrap_or(Value::Null),
        derived: serde_json::to_value(&derived).unwrap_or(Value::Null),
        results: Value::Null,
        wall_time_s: 0.0,
        dem_steps: 0,
        fluid_steps: 0,
        particles: n,
        error: None,
    };
    summary.write(&out.file("summary.json"))?;

    let zcols: Vec<String> = if n == 1 {
        vec!["z".into()]
    } else {
        (1..=n).map(|i| format!("z{i}")).collect()
    };
    let mut header: Vec<&str> = vec!["t"];
    header.extend(zcols.iter().map(|s| s.as_str()));
    let mut traj_csv = SeriesWriter::create(&out.file("trajectory.csv"), &header)?;
    let two = case.case.kind == CaseKind::TwoParticle && n == 2;
    let mut contacts_csv = if two {
        Some(SeriesWriter::create(
            &out.file("contacts.csv"),
            &["t", "F1w", "F12", "F2w"],
        )?)
    } else {
        None
    };

    let mut traj = Trajectory::default();
    let record = |dem: &dyn DemBackend,
                  traj: &mut Trajectory,
                  csv: &mut SeriesWriter|
     -> std::io::Result<()> {
        let t = dem.time();
        let z: Vec<f64> = dem.positions().iter().map(|p| p.z).collect();
        let vz: Vec<f64> = dem.velocities().iter().map(|v| v.z).collect();
        let mut row = Vec::with_capacity(n + 1);
        row.push(t);
        row.extend_from_slice(&z);
        csv.row(&row)?;
        traj.t.push(t);
        traj.z.push(z);
        traj.vz.push(vz);
        Ok(())
    };
    record(dem, &mut traj, &mut traj_csv)?;

    let dt = setup.dt;
    let duration = case.case.dem.duration.unwrap_or(0.0);
    let total = (duration / dt).round() as u64;
    let every = case.case.output.interval;
    let zeros = vec![Vector3::zeros(); n];
    let progress = Progress::new(duration, &case.case.name);
    let mut done = 0u64;
    let result = (|| -> Result<(), RunError> {
        while done < total {
            let k = every.min(total - done);
            dem.advance(k, &zeros)?;
            done += k;
            record(dem, &mut traj, &mut traj_csv)?;
            if let Some(c) = contacts_csv.as_mut() {
                let f = dem.contact_forces();
                let get = |a: usize, b: usize| {
                    f.iter()
                        .find(|c| (c.a == a && c.b == b) || (c.a == b && c.b == a))
                        .map(|c| c.normal_force)
                        .unwrap_or(0.0)
                };
                // Walls: index 2 is the bottom wall, 3 the top (case order).
                c.row(&[dem.time(), get(0, 2), get(0, 1), get(1, 3)])?;
            }
            progress.set(dem.time());
        }
        Ok(())
    })();
    progress.finish();
    summary.dem_steps = dem.steps_done();
    summary.wall_time_s = start.elapsed().as_secs_f64();
    traj_csv.finish()?;
    if let Err(e) = result {
        summary.status = "failed".into();
        summary.error = Some(e.to_string());
        summary.write(&out.file("summary.json"))?;
        return Err(e);
    }
    summary.results = match case.case.kind {
        CaseKind::FreeFall => free_fall_results(
            &traj,
            setup.particles[0].radius,
            setup.particles[0].position.z,
        ),
        CaseKind::TwoParticle => two_particle_results(&traj),
        _ => json!({ "final_z": traj.z.last() }),
    };
    summary.status = "completed".into();
    summary.write(&out.file("summary.json"))?;
    Ok(DemRun {
        trajectory: traj,
        summary,
    })
}

/// Linear interpolation of the crossing time of `level` between rows `i` and `i+1`.
fn crossing(t: &[f64], z: &[f64], i: usize, level: f64) -> f64 {
    let (z0, z1) = (z[i], z[i + 1]);
    if z1 == z0 {
        t[i]
    } else {
        t[i] + (level - z0) / (z1 - z0) * (t[i + 1] - t[i])
    }
}

/// Vertex (t, z) of the parabola through three equally spaced points, in coordinates
/// centred on the middle point (well conditioned).
fn parabola_peak(t: &[f64], z: &[f64]) -> (f64, f64) {
    let h = 0.5 * (t[2] - t[0]);
    let a = (z[0] - 2.0 * z[1] + z[2]) / (2.0 * h * h);
    let b = (z[2] - z[0]) / (2.0 * h);
    if a >= 0.0 || h <= 0.0 {
        return (t[1], z[1]);
    }
    (t[1] - b / (2.0 * a), z[1] - b * b / (4.0 * a))
}

/// Events of the single-sphere bounce (SPEC §4.1 / §5) measured on the recorded trajectory.
pub fn free_fall_results(traj: &Trajectory, r0: f64, z0: f64) -> Value {
    let t = &traj.t;
    let z: Vec<f64> = traj.z.iter().map(|r| r[0]).collect();
    let vz: Vec<f64> = traj.vz.iter().map(|r| r[0]).collect();
    let mut impact = None;
    let mut exit = None;
    for i in 0..z.len().saturating_sub(1) {
        if impact.is_none() && z[i] >= r0 && z[i + 1] < r0 {
            impact = Some(i);
        } else if impact.is_some() && z[i] < r0 && z[i + 1] >= r0 {
            exit = Some(i);
            break;
        }
    }
    let mut res = json!({});
    if let Some(i) = impact {
        let ti = crossing(t, &z, i, r0);
        res["impact_time_s"] = json!(ti);
        res["impact_velocity_m_s"] = json!(vz[i + 1]);
        let end = exit.unwrap_or(z.len() - 1);
        let (imin, zmin) =
            z[i..=end]
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (k, &v)| if v < acc.1 { (k, v) } else { acc },
                );
        res["lowest_z_m"] = json!(zmin);
        res["lowest_z_time_s"] = json!(t[i + imin]);
        if let Some(e) = exit {
            let te = crossing(t, &z, e, r0);
            res["contact_duration_s"] = json!(te - ti);
            res["exit_velocity_m_s"] = json!(vz[e + 1]);
            // Apex after rebound, refined by a parabola through the three highest rows.
            let mut apex = None;
            for k in e + 1..z.len().saturating_sub(1) {
                if z[k + 1] < z[k] {
                    apex = Some(k);
                    break;
                }
            }
            if let Some(k) = apex {
                let (ta, za) = parabola_peak(&t[k - 1..=k + 1], &z[k - 1..=k + 1]);
                res["apex_z_m"] = json!(za);
                res["apex_time_s"] = json!(ta);
                // Undamped, the apex is the return to the initial height (SPEC §4.1: apex
                // 1.0000 m at 0.88014 s); it is the bounce time whatever the damping.
                res["bounce_time_s"] = json!(ta);
            }
            // First upward crossing of the initial height, if the sphere gets back there.
            let mut back = Value::Null;
            for k in e + 1..z.len().saturating_sub(1) {
                if z[k] < z0 && z[k + 1] >= z0 {
                    back = json!(crossing(t, &z, k, z0));
                    break;
                }
            }
            res["return_to_start_time_s"] = back;
        }
    }
    res
}

/// Final and time-averaged positions of the two-particle stack.
pub fn two_particle_results(traj: &Trajectory) -> Value {
    let last = traj.z.last().cloned().unwrap_or_default();
    let half = traj.z.len() / 2;
    let tail = &traj.z[half..];
    let mean: Vec<f64> = (0..last.len())
        .map(|p| tail.iter().map(|r| r[p]).sum::<f64>() / tail.len().max(1) as f64)
        .collect();
    json!({
        "final_z_m": last,
        "equilibrium_z_m": mean,
        "equilibrium_note": "mean over the second half of the run",
    })
}
