//! The coupled loop (SPEC §3.9, the source's Fig. 6.2 data flow): the only copy of it,
//! generic over the DEM and fluid engines.
//!
//! Per fluid step (every NDF DEM steps, first at k = 0):
//! particles → cells (porosity n, mean particle velocity Ū_p, β with the previous U) →
//! one PISO step of NDF·Δt → per-particle force f_D + buoyancy (+ surcharge) → NDF DEM
//! steps with that force held → nᵒ ← n.
//!
//! A case runs in two stages: settling to the hydrostatic state (fluid at rest, closed
//! inlet, until R < tolerance), then the loading stage with a fresh fluid at rest, p = 0
//! (SPEC §3.9 "exact start of a coupled run"), the inlet or surcharge switched on, and time
//! counted from the loading.

use std::time::Instant;

use nalgebra::Vector3;
use serde_json::{json, Value};

use super::exchange::Exchange;
use super::progress::Progress;
use crate::backends::placement::{Placement, Plan, Schedule};
use crate::backends::{BackendError, CfdBackend, DemBackend, FluidInput};
use crate::case::dem::Derived;
use crate::case::{CaseKind, CoupledCase, LoadedCase};
use crate::output::summary::Backends;
use crate::output::{RunDir, SeriesWriter, Summary};

use super::dem_run::RunError;

/// What a stage of the coupled run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Settling under gravity and buoyancy to the hydrostatic state.
    Settle,
    /// Inlet or surcharge applied; time from the loading.
    Load,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Settle => "settling",
            Stage::Load => "loading",
        })
    }
}

/// Builds the fluid engine of a stage (a fresh fluid at rest each stage).
pub trait CfdFactory {
    fn start(&mut self, stage: Stage) -> Result<Box<dyn CfdBackend>, BackendError>;
}

/// Outcome of a coupled run.
#[derive(Debug, Clone)]
pub struct CoupledRun {
    pub summary: Summary,
}

/// Index of the particle with the highest centre.
fn top_particle(dem: &dyn DemBackend) -> usize {
    dem.positions()
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.z.total_cmp(&b.1.z))
        .map(|(i, _)| i)
        .unwrap_or(0)
}

/// Pressure at height `z` by linear interpolation between cell centres along z of the
/// first column of cells (1D / layered cases).
fn pressure_at(z: f64, zc: &[f64], p: &[f64]) -> f64 {
    if zc.is_empty() {
        return 0.0;
    }
    if z <= zc[0] {
        return p[0];
    }
    for k in 0..zc.len() - 1 {
        if z <= zc[k + 1] {
            let w = (z - zc[k]) / (zc[k + 1] - zc[k]);
            return p[k] + w * (p[k + 1] - p[k]);
        }
    }
    p[zc.len() - 1]
}

/// Run a coupled case.
pub fn run_coupled(
    case: &LoadedCase,
    coupled: &CoupledCase,
    dem: &mut dyn DemBackend,
    cfds: &mut dyn CfdFactory,
    out: &RunDir,
    cfd_name: &str,
) -> Result<CoupledRun, RunError> {
    let start = Instant::now();
    let setup = &case.dem;
    let n = setup.particles.len();
    let mut summary = Summary {
        case: case.case.name.clone(),
        status: "running".into(),
        backends: Backends {
            dem: dem.name().into(),
            cfd: cfd_name.into(),
        },
        parameters: serde_json::to_value(&case.case).unwrap_or(Value::Null),
        derived: serde_json::to_value(Derived::of(setup)).unwrap_or(Value::Null),
        results: Value::Null,
        wall_time_s: 0.0,
        dem_steps: 0,
        fluid_steps: 0,
        particles: n,
        error: None,
    };
    summary.write(&out.file("summary.json"))?;
    let mut results = json!({});
    let outcome = coupled_stages(case, coupled, dem, cfds, out, &mut summary, &mut results);
    summary.dem_steps = dem.steps_done();
    summary.wall_time_s = start.elapsed().as_secs_f64();
    summary.results = results;
    match outcome {
        Ok(()) => {
            summary.status = "completed".into();
            summary.write(&out.file("summary.json"))?;
            Ok(CoupledRun { summary })
        }
        Err(e) => {
            summary.status = "failed".into();
            summary.error = Some(e.to_string());
            summary.write(&out.file("summary.json"))?;
            Err(e)
        }
    }
}

fn coupled_stages(
    case: &LoadedCase,
    cc: &CoupledCase,
    dem: &mut dyn DemBackend,
    cfds: &mut dyn CfdFactory,
    out: &RunDir,
    summary: &mut Summary,
    results: &mut Value,
) -> Result<(), RunError> {
    let setup = &case.dem;
    let n = setup.particles.len();
    let rho_f = cc.fluid.density;
    let gravity = setup.gravity;
    let ndf = cc.coupling.ndf;
    let dt_f = ndf as f64 * setup.dt;
    let mut forces = vec![Vector3::zeros(); n];

    // Buoyant weight scale for the quick-condition test (SPEC §3.8).
    let mean_buoyant_weight = (0..n)
        .map(|i| {
            let m = setup.mass(i);
            let rho_s = setup.materials[setup.particles[i].material].density;
            m * (1.0 - rho_f / rho_s) * gravity.norm()
        })
        .sum::<f64>()
        / n.max(1) as f64;

    // Buoyant weight of all solids per unit cross-section: the bottom excess pressure of a
    // quick column (SPEC §4.3 (a), 847.2 Pa for Table 6.1).
    let area = cc.mesh.lengths[0] * cc.mesh.lengths[1];
    let quick_pressure = mean_buoyant_weight * n as f64 / area;

    // ---- Stage 1: settling --------------------------------------------------------
    let mut settle_csv = SeriesWriter::create(
        &out.file("settling.csv"),
        &[
            "t",
            "top_z",
            "ratio",
            "max_contact_force",
            "max_unbalanced_force",
        ],
    )?;
    // The waiting policy, resolved before anything is placed (the engines were started
    // with the same one); the placement lasts the run (dropped on return, error or not).
    let schedule = Schedule::of_run(&cc.run);
    let mut cfd = cfds.start(Stage::Settle)?;
    // Who polls (the same plan the engines were started with).
    let plan = schedule.plan(!dem.processes().is_empty(), !cfd.processes().is_empty());
    let mut placed = None;
    place_engines(&mut placed, &schedule, dem, cfd.as_ref());
    results["lock_step"] = json!({
        "policy": schedule.lock_step,
        "spin_wait_s": schedule.spin_wait.as_secs_f64(),
        "polling_s": json!({
            "dem": plan.dem.as_secs_f64(),
            "cfd": plan.cfd.as_secs_f64(),
            "orchestrator": plan.driver.as_secs_f64(),
        }),
        "cpus": placed.as_ref().map(|p: &Placement| json!({
            "dem": p.dem_cpu, "cfd": p.cfd_cpu, "orchestrator": p.orchestrator_cpu
        })),
    });
    let mut ex = Exchange::new(cc, cfd.layout(), setup);
    ex.bin(dem.positions(), dem.velocities(), dem.radii());
    ex.roll();
    let progress = Progress::new(cc.settle.max_time + cc.run.duration, &case.case.name);
    let mut fluid_steps = 0u64;
    let t_settle0 = dem.time();
    let settled = loop {
        let t = dem.time() - t_settle0;
        fluid_step(
            &mut ex,
            cfd.as_mut(),
            dem,
            Stage::Settle,
            fluid_steps + 1,
            t + dt_f,
            dt_f,
        )?;
        fluid_steps += 1;
        ex.particle_forces(dem.positions(), dem.velocities(), dem.radii(), &mut forces);
        dem.advance(ndf, &forces)?;
        check_particles(dem, fluid_steps)?;
        ex.roll();
        let st = dem.stats();
        let t = dem.time() - t_settle0;
        if fluid_steps % cc.run.series_interval == 0 {
            let top = top_particle(dem);
            settle_csv.row(&[
                t,
                dem.positions()[top].z,
                st.ratio(),
                st.max_contact_force,
                st.max_unbalanced_force,
            ])?;
            progress.set_fluid(t, fluid_steps);
        }
        if t >= cc.settle.min_time && st.ratio() < cc.settle.tolerance {
            break Some(t);
        }
        if t >= cc.settle.max_time {
            break None;
        }
    };
    settle_csv.finish()?;
    cfd.finish()?;
    let Some(settle_time) = settled else {
        return Err(RunError::Backend(BackendError::Other(format!(
            "settling did not converge: R = {:.3e} >= settle.tolerance = {:.1e} after settle.max_time = {} s \
             (a very viscous fluid settles slowly: raise settle.max_time or loosen settle.tolerance)",
            dem.stats().ratio(),
            cc.settle.tolerance,
            cc.settle.max_time
        ))));
    };
    let top = top_particle(dem);
    let z_hydro: Vec<f64> = dem.positions().iter().map(|p| p.z).collect();
    let top_z0 = z_hydro[top];
    results["settling"] = json!({
        "time_s": settle_time,
        "ratio": dem.stats().ratio(),
        "top_z_m": top_z0,
        "settlement_from_initial_m": setup.particles[top].position.z - top_z0,
    });
    // Porosity profile of the hydrostatic state.
    {
        let mut csv = SeriesWriter::create(&out.file("porosity_profile.csv"), &["z", "n"])?;
        for (k, z) in ex.cell_z().iter().enumerate() {
            csv.row(&[*z - cc.column_base, ex.porosity()[ex.column_cell(k)]])?;
        }
        csv.finish()?;
    }
    results["mean_porosity"] = json!(ex.mean_porosity_of_occupied_cells());

    // ---- Stage 2: loading ---------------------------------------------------------
    let mut cfd = cfds.start(Stage::Load)?;
    place_engines(&mut placed, &schedule, dem, cfd.as_ref());
    ex.reset_fluid();
    ex.bin(dem.positions(), dem.velocities(), dem.radii());
    ex.roll();
    let surcharge = cc.surcharge_force();
    let consolidation = case.case.kind == CaseKind::Consolidation;
    let mut series = SeriesWriter::create(
        &out.file("series.csv"),
        &[
            "t",
            "p_bottom",
            "top_z",
            "displacement",
            "max_contact_force",
            "ratio",
            "continuity_error",
            "max_courant",
        ],
    )?;
    let mut top_csv = SeriesWriter::create(&out.file("top_particle.csv"), &["t", "z"])?;
    let mut settle_out = if consolidation {
        Some(SeriesWriter::create(
            &out.file("settlement.csv"),
            &["t", "settlement"],
        )?)
    } else {
        None
    };
    let mut profiles = SeriesWriter::create(&out.file("pressure_profiles.csv"), &["t", "z", "p"])?;
    let mut next_profile = 0usize;
    let mut times = cc.run.profile_times.clone();
    times.sort_by(f64::total_cmp);
    let zc: Vec<f64> = ex.cell_z().iter().map(|z| z - cc.column_base).collect();
    let mut p_col = vec![0.0; zc.len()];
    let t0 = dem.time();
    let mut quick_time: Option<f64> = None;
    let mut quick_since: Option<f64> = None;
    let mut p_bottom = 0.0;
    let mut step = 0u64;
    loop {
        let t = dem.time() - t0;
        if t >= cc.run.duration - 1e-12 * cc.run.duration {
            break;
        }
        let fo = fluid_step(
            &mut ex,
            cfd.as_mut(),
            dem,
            Stage::Load,
            step + 1,
            t + dt_f,
            dt_f,
        )?;
        let (cont, courant) = (fo.continuity_error, fo.max_courant);
        step += 1;
        fluid_steps += 1;
        ex.particle_forces(dem.positions(), dem.velocities(), dem.radii(), &mut forces);
        if let Some(f) = surcharge {
            forces[top] += gravity.normalize() * f;
        }
        dem.advance(ndf, &forces)?;
        check_particles(dem, fluid_steps)?;
        ex.roll();
        let t = dem.time() - t0;
        let st = dem.stats();
        for (k, p) in p_col.iter_mut().enumerate() {
            *p = ex.pressure()[ex.column_cell(k)];
        }
        p_bottom = pressure_at(0.0, &zc, &p_col);
        let z_top = dem.positions()[top].z;
        if step % cc.run.series_interval == 0 {
            series.row(&[
                t,
                p_bottom,
                z_top,
                z_top - top_z0,
                st.max_contact_force,
                st.ratio(),
                cont,
                courant,
            ])?;
            top_csv.row(&[t, z_top])?;
            if let Some(s) = settle_out.as_mut() {
                s.row(&[t, top_z0 - z_top])?;
            }
            progress.set_fluid(settle_time.min(cc.settle.max_time) + t, fluid_steps);
        }
        while next_profile < times.len() && t >= times[next_profile] - 0.5 * dt_f {
            for (k, z) in zc.iter().enumerate() {
                profiles.row(&[times[next_profile], *z, p_col[k]])?;
            }
            next_profile += 1;
        }
        let contacts_lost = st.max_contact_force < cc.run.quick_epsilon * mean_buoyant_weight;
        let base_unloaded = p_bottom >= cc.run.quick_pressure_fraction * quick_pressure;
        if contacts_lost || base_unloaded {
            let since = *quick_since.get_or_insert(t);
            if quick_time.is_none() && t - since >= cc.run.quick_hold_time {
                quick_time = Some(since);
                if cc.run.stop_when_quick {
                    break;
                }
            }
        } else {
            quick_since = None;
        }
    }
    progress.finish();
    cfd.finish()?;
    series.finish()?;
    top_csv.finish()?;
    profiles.finish()?;
    if let Some(s) = settle_out {
        s.finish()?;
    }
    summary.fluid_steps = fluid_steps;
    let z_top = dem.positions()[top].z;
    results["bottom_excess_pressure_pa"] = json!(p_bottom);
    results["quick_condition"] = json!(quick_time.is_some());
    results["quick_pressure_pa"] = json!(quick_pressure);
    results["quick_time_s"] = json!(quick_time);
    results["column_height_m"] = json!(z_top + setup.particles[top].radius - cc.column_base);
    if consolidation {
        results["final_settlement_m"] = json!(top_z0 - z_top);
    } else {
        results["surface_displacement_m"] = json!(z_top - top_z0);
    }
    results["loading_time_s"] = json!(dem.time() - t0);
    results["dt_fluid_s"] = json!(dt_f);
    results["ndf"] = json!(ndf);
    Ok(())
}

/// A particle with a non-finite position or velocity ends the run (never written out).
/// Puts the external processes of `dem` and `cfd` on their cores per `schedule` (placing
/// the calling thread too if nothing is placed yet: the first stage).
fn place_engines(
    placed: &mut Option<Placement>,
    schedule: &Schedule,
    dem: &dyn DemBackend,
    cfd: &dyn CfdBackend,
) {
    match placed {
        Some(p) => {
            dem.processes().into_iter().for_each(|pid| p.add_dem(pid));
            cfd.processes().into_iter().for_each(|pid| p.add_cfd(pid));
        }
        None => *placed = Placement::place(schedule, &dem.processes(), &cfd.processes()),
    }
}

fn check_particles(dem: &dyn DemBackend, fluid_step: u64) -> Result<(), RunError> {
    let bad = dem
        .positions()
        .iter()
        .zip(dem.velocities())
        .position(|(x, v)| !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())));
    match bad {
        None => Ok(()),
        Some(i) => Err(RunError::Backend(BackendError::Other(format!(
            "the DEM diverged after fluid step {fluid_step}: particle {i} has position {:?} and velocity {:?}",
            dem.positions()[i].as_slice(),
            dem.velocities()[i].as_slice()
        )))),
    }
}

/// Particles → cells, one fluid step, fluid fields kept in the exchange.
fn fluid_step(
    ex: &mut Exchange,
    cfd: &mut dyn CfdBackend,
    dem: &dyn DemBackend,
    stage: Stage,
    step: u64,
    time: f64,
    dt: f64,
) -> Result<FluidStepInfo, RunError> {
    ex.bin(dem.positions(), dem.velocities(), dem.radii());
    let input = FluidInput {
        step,
        time,
        dt,
        porosity: ex.porosity(),
        porosity_old: ex.porosity_old(),
        ksl: ex.ksl(),
        particle_velocity: ex.particle_velocity(),
    };
    let out = cfd.step(&input).map_err(|e| match e {
        // Step numbers restart with each stage: say which one.
        BackendError::Diverged { step, detail } => BackendError::Diverged {
            step,
            detail: format!("{detail} ({stage} stage, t = {time:e} s)"),
        },
        other => other,
    })?;
    let info = FluidStepInfo {
        continuity_error: out.continuity_error,
        max_courant: out.max_courant,
    };
    ex.store_fluid(out);
    Ok(info)
}

struct FluidStepInfo {
    continuity_error: f64,
    max_courant: f64,
}

/// Fluid engines of the native solver, one fresh instance per stage.
pub struct NativeCfdFactory<'a> {
    pub case: &'a CoupledCase,
}

impl CfdFactory for NativeCfdFactory<'_> {
    fn start(&mut self, stage: Stage) -> Result<Box<dyn CfdBackend>, BackendError> {
        let cfd = self.case.cfd_for_stage(stage == Stage::Load);
        let engine =
            crate::backends::native_cfd::NativeCfd::new(&self.case.fluid, &self.case.mesh, &cfd)
                .map_err(|e| BackendError::Other(format!("native fluid solver: {e}")))?;
        Ok(Box::new(engine))
    }
}

/// Run a coupled case with the native DEM and the native fluid solver into `dir`.
pub fn run_native(case: &LoadedCase, dir: &std::path::Path) -> Result<CoupledRun, RunError> {
    let cc = case.coupled.as_ref().ok_or_else(|| {
        RunError::Backend(BackendError::Other(format!(
            "`{}` is not a coupled case",
            case.case.name
        )))
    })?;
    let run = RunDir::create(Some(dir), &case.case.name)?;
    let mut dem = crate::dem::NativeDem::new(case.dem.clone());
    let mut cfds = NativeCfdFactory { case: cc };
    run_coupled(case, cc, &mut dem, &mut cfds, &run, "native")
}

/// Run the named reference case (`reference/<name>/case.toml`) natively with `sets`
/// overrides into `dir`; returns the loaded case.
pub fn run_reference_native(
    name: &str,
    sets: &[String],
    dir: &std::path::Path,
) -> anyhow::Result<LoadedCase> {
    let case = crate::reference::load(name, sets)?;
    run_native(&case, dir)?;
    Ok(case)
}

/// Fluid engines of the project's porousIcoFoam (OpenFOAM v1912), one solver process per
/// stage, each in its own case folder under the run folder (`openfoam-settle/`,
/// `openfoam-load/`), so every stage can be opened in ParaView.
pub struct OpenFoamCfdFactory<'a> {
    pub case: &'a CoupledCase,
    pub dt_fluid: f64,
    pub run_dir: std::path::PathBuf,
    pub programs: crate::backends::openfoam::OpenFoamPrograms,
    /// Who polls (`backends::placement::Plan`): `cfd` for the solvers, `driver` for the
    /// orchestrator's reads of their frames. Made before anything is placed.
    pub plan: Plan,
}

impl<'a> OpenFoamCfdFactory<'a> {
    /// Locate the OpenFOAM programs (error with an install hint when missing).
    pub fn new(
        case: &'a CoupledCase,
        dem_dt: f64,
        run_dir: &std::path::Path,
        plan: Plan,
    ) -> Result<Self, BackendError> {
        Ok(OpenFoamCfdFactory {
            case,
            dt_fluid: case.coupling.ndf as f64 * dem_dt,
            run_dir: run_dir.to_path_buf(),
            programs: crate::backends::openfoam::OpenFoamPrograms::locate()?,
            plan,
        })
    }
}

impl CfdFactory for OpenFoamCfdFactory<'_> {
    fn start(&mut self, stage: Stage) -> Result<Box<dyn CfdBackend>, BackendError> {
        use crate::backends::openfoam::render::{FoamCase, FoamInitial, WriteControl};
        let cfd = self.case.cfd_for_stage(stage == Stage::Load);
        let end = match stage {
            Stage::Settle => self.case.settle.max_time,
            Stage::Load => self.case.run.duration,
        };
        // Time folders at the profile cadence (at most ~20 per stage).
        let every = ((end / self.dt_fluid) / 20.0).ceil().max(1.0) as u64;
        let foam = FoamCase::from_sections(
            &self.case.fluid,
            &self.case.mesh,
            &cfd,
            self.dt_fluid,
            end + 10.0 * self.dt_fluid,
            WriteControl::TimeStep(every),
            FoamInitial::default(),
        )
        .map_err(|e| BackendError::Other(format!("OpenFOAM case: {e}")))?;
        let foam = FoamCase {
            spin_wait: self.plan.cfd.as_secs_f64(),
            ..foam
        };
        let dir = self.run_dir.join(match stage {
            Stage::Settle => "openfoam-settle",
            Stage::Load => "openfoam-load",
        });
        let mut engine =
            crate::backends::openfoam::OpenFoamBackend::start(&self.programs, &foam, &dir)?;
        engine.set_driver_spin(self.plan.driver);
        Ok(Box::new(engine))
    }
}
