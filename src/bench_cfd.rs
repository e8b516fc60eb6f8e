//! `yadefoam bench cfd`: the native porous PISO solver against porousIcoFoam (serial) on
//! one porous box, the same mesh, fields, boundary conditions, time step and solver
//! controls.
//!
//! The box is `reference/packed_bed_3d` grown to N × N × N cells of its 2 mm cell size:
//! slip side walls, the superficial inflow u* = 0.005 m/s at the bottom, p = 0 at the top,
//! water, Δt = NDF·Δt_DEM = 1e-5 s, two PISO correctors, DIC-PCG for p and DILU-BiCGStab for
//! U with the case's tolerances (`cfd.p_solver`, `cfd.u_solver`). The particles are not
//! used: the porosity is a fixed random field, n uniform in 0.40–0.48 per cell (ChaCha8,
//! seed 1), so the pressure field is three-dimensional, and Ksl = β(n, d, u*/n)/ρ_f from the
//! case's drag law (Ergun, d = 1 mm), Ū_p = 0. Both solvers start from rest with the inlet on
//! and do the same steps.
//!
//! Timing: steps 2…S of each solver (step 1 and, for OpenFOAM, start-up, mesh and field
//! reading and the final write are outside): the native steps are timed in-process; for
//! porousIcoFoam the same case runs twice from its controlDict, S steps and 1 step, each
//! writing its fields once at its end, and wall(S) − wall(1) is the time of S − 1 steps.
//! The native solver runs in a rayon pool of `--threads` threads; porousIcoFoam serially, or
//! with `--cfd-procs P` on P MPI ranks (decomposePar into slabs before the timed runs,
//! reconstructPar after them), so that both use the same cores.
//!
//! Agreement: the pressure field OpenFOAM writes after S steps against the native one,
//! max|Δp| / max|p|; both solvers stop their pressure iterations at the same normalised
//! residual, so the difference is of the order of that tolerance, not zero.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use crate::backends::openfoam::{prepare_case, reconstruct, solver_command, OpenFoamPrograms};
use crate::backends::placement::Schedule;
use crate::cfd::{FluidInput, PisoSolver};
use crate::coupling::drag::{DragLaw, DragModel};
use crate::coupling::Fluid;

/// The largest box edge in cells (100³ = 10⁶ cells).
pub const MAX_CELLS_PER_EDGE: usize = 100;
/// The smallest box edge in cells.
pub const MIN_CELLS_PER_EDGE: usize = 2;
/// The bench's porosity field: n uniform in this range per cell.
const POROSITY_RANGE: (f64, f64) = (0.40, 0.48);
/// The grain diameter of the drag law [m] (the case's spheres, d = 1 mm).
const GRAIN_DIAMETER: f64 = 1.0e-3;

/// What `bench cfd` times.
#[derive(Debug, Clone)]
pub struct CfdBenchOptions {
    /// Cells per box edge (N³ cells).
    pub cells_per_edge: usize,
    /// Fluid steps of each solver (S ≥ 2; steps 2…S are timed).
    pub steps: u64,
    /// Threads of the native solver's rayon pool.
    pub threads: usize,
    /// Whether to time porousIcoFoam too.
    pub openfoam: bool,
    /// MPI ranks of porousIcoFoam (1: serial).
    pub openfoam_procs: usize,
}

/// The native solver's figures.
#[derive(Debug, Clone, Serialize)]
pub struct NativeCfdTiming {
    pub threads: usize,
    /// Wall time of steps 2…S [s].
    pub wall_time_s: f64,
    /// CPU time of the process over those steps, all threads [s].
    pub cpu_time_s: f64,
    pub cell_steps_per_s: f64,
    /// Pressure iterations per step (both correctors), mean over the timed steps.
    pub p_iterations_per_step: f64,
    /// Whether every pressure and momentum solve met its tolerance.
    pub converged: bool,
}

/// porousIcoFoam's figures, or why it was not timed.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum OpenFoamOutcome {
    Timed(OpenFoamCfdTiming),
    NotTimed { not_timed: String },
}

/// porousIcoFoam, file-based, serial or on MPI ranks.
#[derive(Debug, Clone, Serialize)]
pub struct OpenFoamCfdTiming {
    /// MPI ranks (1: serial).
    pub procs: usize,
    /// wall(S steps) − wall(1 step) [s].
    pub wall_time_s: f64,
    /// Wall time of the one-step run: start-up, mesh and fields, one step, one write [s].
    pub one_step_run_s: f64,
    pub cell_steps_per_s: f64,
    /// Pressure iterations per step, mean over steps 2…S of its log.
    pub p_iterations_per_step: f64,
    /// max|p_native − p_openfoam| / max|p_native| after S steps.
    pub pressure_difference: f64,
}

/// The result of `bench cfd`.
#[derive(Debug, Clone, Serialize)]
pub struct CfdBench {
    pub cells_per_edge: usize,
    pub cells: usize,
    pub steps: u64,
    pub timed_steps: u64,
    pub dt_s: f64,
    pub native: NativeCfdTiming,
    pub openfoam: OpenFoamOutcome,
    /// native cell-steps/s ÷ porousIcoFoam cell-steps/s.
    pub ratio: Option<f64>,
}

impl CfdBench {
    /// The one-line JSON summary (`--json`).
    pub fn summary(&self) -> serde_json::Value {
        let (foam, diff, procs) = match &self.openfoam {
            OpenFoamOutcome::Timed(t) => (
                Some(t.cell_steps_per_s),
                Some(t.pressure_difference),
                Some(t.procs),
            ),
            OpenFoamOutcome::NotTimed { .. } => (None, None, None),
        };
        serde_json::json!({
            "cells": self.cells,
            "threads": self.native.threads,
            "native_cell_steps_per_s": self.native.cell_steps_per_s,
            "openfoam_cell_steps_per_s": foam,
            "openfoam_procs": procs,
            "ratio": self.ratio,
            "pressure_difference": diff,
            "native_cpu_time_s": self.native.cpu_time_s,
        })
    }
}

/// The benchmark's box: the case, the fixed fields and the fluid step.
struct PorousBox {
    case: crate::case::CoupledCase,
    porosity: Vec<f64>,
    ksl: Vec<f64>,
    particle_velocity: Vec<Vector3<f64>>,
    dt: f64,
}

impl PorousBox {
    fn new(edge: usize) -> Result<Self> {
        let base = crate::reference::load("packed_bed_3d", &[])?;
        let cc = base.coupled.context("packed_bed_3d is a coupled case")?;
        let h: Vec<f64> = (0..3)
            .map(|a| cc.mesh.lengths[a] / cc.mesh.cells[a] as f64)
            .collect();
        let sets = [
            format!("mesh.cells=[{edge}, {edge}, {edge}]"),
            format!(
                "mesh.lengths=[{:e}, {:e}, {:e}]",
                h[0] * edge as f64,
                h[1] * edge as f64,
                h[2] * edge as f64
            ),
        ];
        let loaded = crate::reference::load("packed_bed_3d", &sets)?;
        let dt = loaded.dem.dt * loaded.coupled.as_ref().map_or(1, |c| c.coupling.ndf) as f64;
        let case = loaded.coupled.context("packed_bed_3d is a coupled case")?;
        let u_star = case
            .inlet
            .as_ref()
            .map_or(0.005, |i| i.velocity_at(0.0).abs());
        let fluid = Fluid {
            density: case.fluid.density,
            viscosity: case.fluid.viscosity,
        };
        let nc = edge * edge * edge;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let porosity: Vec<f64> = (0..nc)
            .map(|_| rng.gen_range(POROSITY_RANGE.0..POROSITY_RANGE.1))
            .collect();
        let drag = DragModel::ErgunWenYu;
        let ksl = porosity
            .iter()
            .map(|&n| drag.beta(n, GRAIN_DIAMETER, u_star / n, &fluid) / fluid.density)
            .collect();
        Ok(PorousBox {
            case,
            porosity,
            ksl,
            particle_velocity: vec![Vector3::zeros(); nc],
            dt,
        })
    }

    fn input(&self) -> FluidInput<'_> {
        FluidInput {
            porosity: &self.porosity,
            porosity_old: &self.porosity,
            ksl: &self.ksl,
            particle_velocity: &self.particle_velocity,
        }
    }
}

/// Times the native solver and (if asked and installed) porousIcoFoam on the box.
pub fn cfd_box(o: &CfdBenchOptions) -> Result<CfdBench> {
    anyhow::ensure!(
        (MIN_CELLS_PER_EDGE..=MAX_CELLS_PER_EDGE).contains(&o.cells_per_edge),
        "--cells (cells per box edge) must be in {MIN_CELLS_PER_EDGE}..={MAX_CELLS_PER_EDGE} \
         (got {})",
        o.cells_per_edge
    );
    anyhow::ensure!(
        o.steps >= 2,
        "--steps must be at least 2 for bench cfd (got {}): the first step is not timed",
        o.steps
    );
    anyhow::ensure!(o.threads >= 1, "--threads must be at least 1");
    anyhow::ensure!(
        (1..=o.cells_per_edge).contains(&o.openfoam_procs),
        "--cfd-procs must be in 1..={} for a box of {} cells per edge (got {}): each rank \
         takes a slab of at least one cell",
        o.cells_per_edge,
        o.cells_per_edge,
        o.openfoam_procs
    );
    let bx = PorousBox::new(o.cells_per_edge)?;
    let nc = bx.porosity.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()?;
    let (native, pressure) = pool.install(|| time_native(&bx, o.steps, o.threads))?;
    let openfoam = if !o.openfoam {
        OpenFoamOutcome::NotTimed {
            not_timed: "not asked for (--no-openfoam)".into(),
        }
    } else {
        match OpenFoamPrograms::locate() {
            Err(e) => OpenFoamOutcome::NotTimed {
                not_timed: e.to_string(),
            },
            Ok(programs) => OpenFoamOutcome::Timed(time_openfoam(
                &programs,
                &bx,
                o.steps,
                o.openfoam_procs,
                &pressure,
            )?),
        }
    };
    let ratio = match &openfoam {
        OpenFoamOutcome::Timed(t) => Some(native.cell_steps_per_s / t.cell_steps_per_s),
        OpenFoamOutcome::NotTimed { .. } => None,
    };
    Ok(CfdBench {
        cells_per_edge: o.cells_per_edge,
        cells: nc,
        steps: o.steps,
        timed_steps: o.steps - 1,
        dt_s: bx.dt,
        native,
        openfoam,
        ratio,
    })
}

/// The native solver's S steps; its figures and the final pressure [Pa].
fn time_native(bx: &PorousBox, steps: u64, threads: usize) -> Result<(NativeCfdTiming, Vec<f64>)> {
    let cc = &bx.case;
    let mut solver = PisoSolver::from_case(&cc.fluid, &cc.mesh, &cc.cfd_for_stage(true))?;
    let nc = bx.porosity.len();
    let mut state = solver.initial_state(vec![Vector3::zeros(); nc], &bx.porosity)?;
    let input = bx.input();
    let first = solver.step(&mut state, &input, bx.dt)?;
    let mut converged = first.p_converged && first.u_converged;
    let mut iterations = 0;
    let c0 = crate::bench::process_cpu_time();
    let t0 = Instant::now();
    for _ in 1..steps {
        let r = solver.step(&mut state, &input, bx.dt)?;
        iterations += r.p_iterations;
        converged &= r.p_converged && r.u_converged;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = crate::bench::process_cpu_time() - c0;
    let timed = (steps - 1) as f64;
    let mut p = vec![0.0; nc];
    state.pressure_pa(solver.density(), &mut p);
    Ok((
        NativeCfdTiming {
            threads,
            wall_time_s: wall,
            cpu_time_s: cpu,
            cell_steps_per_s: nc as f64 * timed / wall,
            p_iterations_per_step: iterations as f64 / timed,
            converged,
        },
        p,
    ))
}

/// porousIcoFoam from its controlDict, S steps and 1 step, in a temporary folder.
fn time_openfoam(
    programs: &OpenFoamPrograms,
    bx: &PorousBox,
    steps: u64,
    procs: usize,
    native_pressure: &[f64],
) -> Result<OpenFoamCfdTiming> {
    let tmp = tempfile::Builder::new()
        .prefix("yadefoam-bench-cfd-")
        .tempdir()?;
    let cc = &bx.case;
    let initial = FoamInitial {
        porosity: CellValues::PerCell(bx.porosity.clone()),
        porosity_old: CellValues::PerCell(bx.porosity.clone()),
        ksl: CellValues::PerCell(bx.ksl.clone()),
        particle_velocity: CellValues::PerCell(bx.particle_velocity.clone()),
        ..FoamInitial::default()
    };
    let mut walls = Vec::new();
    for (label, n) in [("openfoam-steps", steps), ("openfoam-one-step", 1)] {
        let dir = tmp.path().join(label);
        let foam = FoamCase::from_sections(
            &cc.fluid,
            &cc.mesh,
            &cc.cfd_for_stage(true),
            bx.dt,
            n as f64 * bx.dt,
            WriteControl::TimeStep(n),
            initial.clone(),
        )?;
        let foam = FoamCase { procs, ..foam };
        prepare_case(programs, &foam, &dir)?;
        let command = solver_command(programs, &foam, &dir)?;
        walls.push(crate::bench_coupling::solver_wall_of(
            programs,
            command,
            &dir,
            &Schedule::NONE,
        )?);
    }
    let dir = tmp.path().join("openfoam-steps");
    if procs > 1 {
        reconstruct(programs, &dir)?;
    }
    let p = read_internal_scalar(&last_time_folder(&dir)?.join("p"))?;
    anyhow::ensure!(
        p.len() == native_pressure.len(),
        "porousIcoFoam wrote {} pressures for {} cells",
        p.len(),
        native_pressure.len()
    );
    // porousIcoFoam's p is kinematic (p/ρ_f).
    let rho = cc.fluid.density;
    let scale = native_pressure.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = p
        .iter()
        .zip(native_pressure)
        .fold(0.0_f64, |m, (f, n)| m.max((f * rho - n).abs()));
    let iterations = log_p_iterations(&dir.join("log.porousIcoFoam"))?;
    let per_step = if iterations.len() > 1 {
        iterations[1..].iter().sum::<usize>() as f64 / (iterations.len() - 1) as f64
    } else {
        f64::NAN
    };
    let wall = (walls[0] - walls[1]).max(1e-9);
    Ok(OpenFoamCfdTiming {
        procs,
        wall_time_s: wall,
        one_step_run_s: walls[1],
        cell_steps_per_s: bx.porosity.len() as f64 * (steps - 1) as f64 / wall,
        p_iterations_per_step: per_step,
        pressure_difference: diff / scale.max(f64::MIN_POSITIVE),
    })
}

/// The time folder of the largest time in an OpenFOAM case.
fn last_time_folder(case: &Path) -> Result<std::path::PathBuf> {
    let mut best: Option<(f64, std::path::PathBuf)> = None;
    for e in std::fs::read_dir(case).with_context(|| format!("cannot read {}", case.display()))? {
        let e = e?;
        if let Some(t) = e.file_name().to_str().and_then(|s| s.parse::<f64>().ok()) {
            if e.path().is_dir() && best.as_ref().map_or(true, |(b, _)| t > *b) {
                best = Some((t, e.path()));
            }
        }
    }
    best.map(|(_, p)| p)
        .with_context(|| format!("no time folder in {}", case.display()))
}

/// The values of the `internalField` of an ASCII OpenFOAM scalar field file.
fn read_internal_scalar(path: &Path) -> Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let bad = || anyhow::anyhow!("{}: no readable internalField", path.display());
    let start = text.find("internalField").ok_or_else(bad)?;
    let body = &text[start + "internalField".len()..];
    let body = &body[..body.find(';').ok_or_else(bad)?];
    let mut tokens = body.split_whitespace();
    match tokens.next() {
        Some("nonuniform") => {
            let rest = body.split_once('(').ok_or_else(bad)?.1;
            let rest = rest.rsplit_once(')').ok_or_else(bad)?.0;
            rest.split_whitespace()
                .map(|t| t.parse::<f64>().map_err(|_| bad()))
                .collect()
        }
        _ => Err(bad()),
    }
}

/// Pressure iterations per time step (both correctors) from a porousIcoFoam log.
fn log_p_iterations(path: &Path) -> Result<Vec<usize>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut steps: Vec<usize> = Vec::new();
    for line in text.lines() {
        if line.starts_with("Time = ") {
            steps.push(0);
        } else if line.contains("Solving for p,") {
            if let (Some(last), Some(n)) = (
                steps.last_mut(),
                line.rsplit("No Iterations ")
                    .next()
                    .and_then(|s| s.trim().parse::<usize>().ok()),
            ) {
                *last += n;
            }
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_nonuniform_scalar_field_and_the_iterations_of_a_log() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("p");
        std::fs::write(
            &p,
            "FoamFile\n{\n}\ndimensions [0 2 -2 0 0 0 0];\ninternalField   nonuniform \
             List<scalar> \n3\n(\n1.5\n-2e-3\n0\n)\n;\nboundaryField\n{\n}\n",
        )
        .unwrap();
        assert_eq!(read_internal_scalar(&p).unwrap(), vec![1.5, -2e-3, 0.0]);
        std::fs::write(&p, "internalField uniform 0;\n").unwrap();
        assert!(read_internal_scalar(&p).is_err());
        let log = dir.path().join("log");
        std::fs::write(
            &log,
            "Time = 1e-05\n\nDIC:  Solving for p, Initial residual = 1, Final residual = \
             1e-7, No Iterations 12\nDIC:  Solving for p, Initial residual = 0.1, Final \
             residual = 1e-7, No Iterations 7\nTime = 2e-05\nDIC:  Solving for p, Initial \
             residual = 1, Final residual = 1e-7, No Iterations 3\n",
        )
        .unwrap();
        assert_eq!(log_p_iterations(&log).unwrap(), vec![19, 3]);
    }
}
