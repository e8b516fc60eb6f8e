//! Cost of the coupling exchange in the coupled 100-sphere column (reference upward_seepage,
//! NDF = 1: one STEP/STATE round trip with the YADE worker and one INPUT/OUTPUT round trip
//! with porousIcoFoam per fluid step), against each engine alone doing the same steps.
//!
//! * YADE: two workers on the case's scene with the same constant per-particle forces
//!   (buoyancy ρ_f V g); one runs S steps in one exchange, the other S single-step
//!   exchanges. The exchange must be invisible: both end bit-identical (positions,
//!   velocities, statistics, contact list). The difference of their wall times per step is
//!   the exchange overhead.
//! * porousIcoFoam: the loading stage's case with the packed column's porosity and drag
//!   coefficient held fixed, stand-alone from time folders (difference of two run lengths,
//!   so start-up cancels) and through the FIFO backend with the same inputs every step.
//!
//! Timings are the best of three rounds (the machine is shared). The numbers are printed;
//! they are not asserted, being machine- and load-dependent.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use yadefoam::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::{prepare_case, OpenFoamBackend, OpenFoamPrograms};
use yadefoam::backends::process::{ChildProcess, SpawnOptions, StdoutUse};
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::{CfdBackend, DemBackend, FluidInput};

/// Steps per timed round.
const S: u64 = 1_000;
const ROUNDS: usize = 3;

fn case() -> yadefoam::case::LoadedCase {
    yadefoam::verify::cases::load_reference("upward_seepage", &[]).expect("reference case")
}

#[test]
fn yade_exchange_is_invisible_and_its_cost() {
    if !common::yade() {
        return;
    }
    let case = case();
    let cc = case.coupled.as_ref().unwrap();
    let setup = &case.dem;
    assert_eq!(setup.particles.len(), 100);
    let g = setup.gravity.norm();
    let forces: Vec<Vector3<f64>> = setup
        .particles
        .iter()
        .map(|p| {
            let v = yadefoam::dem::setup::sphere_volume(p.radius);
            Vector3::new(0.0, 0.0, cc.fluid.density * v * g)
        })
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let mut batch = YadeDem::start(setup, &tmp.path().join("batch")).unwrap();
    let mut single = YadeDem::start(setup, &tmp.path().join("single")).unwrap();
    // Let the column settle into contact first (the timed steps have ~100 contacts).
    batch.advance(5_000, &forces).unwrap();
    single.advance(5_000, &forces).unwrap();
    let (mut t_batch, mut t_single) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..ROUNDS {
        let t0 = Instant::now();
        batch.advance(S, &forces).unwrap();
        t_batch = t_batch.min(t0.elapsed().as_secs_f64() / S as f64);
        let t0 = Instant::now();
        for _ in 0..S {
            single.advance(1, &forces).unwrap();
        }
        t_single = t_single.min(t0.elapsed().as_secs_f64() / S as f64);
    }
    assert_eq!(batch.steps_done(), single.steps_done());
    assert_eq!(batch.time(), single.time());
    assert_eq!(batch.positions(), single.positions(), "positions");
    assert_eq!(batch.velocities(), single.velocities(), "velocities");
    assert_eq!(batch.stats(), single.stats(), "statistics");
    let st = single.stats();
    assert!(st.contacts >= 99, "a column in contact: {st:?}");
    assert!(st.max_contact_force > 0.0 && st.max_unbalanced_force > 0.0);
    assert_eq!(batch.contact_forces(), single.contact_forces(), "contacts");
    batch.finish().unwrap();
    single.finish().unwrap();
    eprintln!(
        "YADE, 100 spheres, {} contacts: {:.1} µs per step in one exchange, {:.1} µs per \
         single-step exchange: exchange overhead {:.1} µs",
        st.contacts,
        t_batch * 1e6,
        t_single * 1e6,
        (t_single - t_batch) * 1e6
    );
}

/// Packed porosity of the hydrostatic column (results of upward_seepage: 0.4764).
const N_PACKED: f64 = 0.4764;

fn foam_case(end_time: f64) -> FoamCase {
    let case = case();
    let cc = case.coupled.as_ref().unwrap();
    let nz = cc.mesh.cells[2];
    let d = 2.0 * case.dem.particles[0].radius;
    let (mu, rho) = (cc.fluid.viscosity, cc.fluid.density);
    let n: Vec<f64> = (0..nz)
        .map(|k| if k == 0 || k == nz - 1 { 1.0 } else { N_PACKED })
        .collect();
    // Ergun's viscous term at rest, per unit fluid mass (SPEC §1.4) [1/s].
    let ksl: Vec<f64> = n
        .iter()
        .map(|&n| {
            if n >= 1.0 {
                0.0
            } else {
                150.0 * mu * (1.0 - n) * (1.0 - n) / (d * d * n) / rho
            }
        })
        .collect();
    let dt = cc.coupling.ndf as f64 * case.dem.dt;
    FoamCase::from_sections(
        &cc.fluid,
        &cc.mesh,
        &cc.cfd_for_stage(true),
        dt,
        end_time,
        WriteControl::TimeStep(1_000_000),
        FoamInitial {
            porosity: CellValues::PerCell(n.clone()),
            porosity_old: CellValues::PerCell(n),
            ksl: CellValues::PerCell(ksl),
            ..FoamInitial::default()
        },
    )
    .unwrap()
}

fn cell_values<T: Clone>(v: &CellValues<T>, n: usize) -> Vec<T> {
    match v {
        CellValues::Uniform(x) => vec![x.clone(); n],
        CellValues::PerCell(x) => x.clone(),
    }
}

/// Wall time of a stand-alone porousIcoFoam run of `steps` steps (file mode).
fn standalone(programs: &OpenFoamPrograms, steps: u64, dir: &std::path::Path) -> f64 {
    let case = foam_case(steps as f64 * foam_case(1.0).dt);
    prepare_case(programs, &case, dir).unwrap();
    let mut cmd = Command::new(&programs.solver);
    cmd.arg("-case")
        .arg(dir)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir);
    let opts = SpawnOptions {
        stdout: StdoutUse::Log,
        stdin: false,
        log_file: Some(dir.join("log.porousIcoFoam")),
        ..SpawnOptions::default()
    };
    let t0 = Instant::now();
    let mut child = ChildProcess::spawn("porousIcoFoam", cmd, &opts).unwrap();
    let status = child.wait_timeout(Duration::from_secs(600)).unwrap();
    let took = t0.elapsed().as_secs_f64();
    assert!(status.success(), "{}", child.last_lines());
    took
}

#[test]
fn porous_ico_foam_fifo_cost() {
    if !common::openfoam() {
        return;
    }
    let programs = OpenFoamPrograms::locate().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let (short, long) = (500u64, 500 + S);
    let mut t_alone = f64::INFINITY;
    for r in 0..ROUNDS {
        let a = standalone(&programs, short, &tmp.path().join(format!("a{r}")));
        let b = standalone(&programs, long, &tmp.path().join(format!("b{r}")));
        t_alone = t_alone.min((b - a) / (long - short) as f64);
    }
    let case = foam_case(1.0);
    let nc = case.n_cells();
    let n = cell_values(&case.initial.porosity, nc);
    let ksl = cell_values(&case.initial.ksl, nc);
    let up = vec![Vector3::zeros(); nc];
    let mut t_fifo = f64::INFINITY;
    for r in 0..ROUNDS {
        let mut foam =
            OpenFoamBackend::start(&programs, &case, &tmp.path().join(format!("f{r}"))).unwrap();
        let mut step = 0;
        let mut run = |steps: u64| {
            for _ in 0..steps {
                step += 1;
                foam.step(&FluidInput {
                    step,
                    time: step as f64 * case.dt,
                    dt: case.dt,
                    porosity: &n,
                    porosity_old: &n,
                    ksl: &ksl,
                    particle_velocity: &up,
                })
                .unwrap();
            }
        };
        run(short);
        let t0 = Instant::now();
        run(S);
        t_fifo = t_fifo.min(t0.elapsed().as_secs_f64() / S as f64);
        foam.finish().unwrap();
    }
    eprintln!(
        "porousIcoFoam, {nc} cells: {:.1} µs per step stand-alone, {:.1} µs per FIFO step: \
         exchange overhead {:.1} µs",
        t_alone * 1e6,
        t_fifo * 1e6,
        (t_fifo - t_alone) * 1e6
    );
}
