//! Cost of the coupling exchange in the coupled 100-sphere column (reference upward_seepage,
//! NDF = 1: one STEP/STATE round trip with the YADE worker and one INPUT/OUTPUT round trip
//! with porousIcoFoam per fluid step), against each engine alone doing the same steps.
//!
//! * YADE: two workers on the case's scene with the same constant per-particle forces
//!   (buoyancy ρ_f V g); one runs its steps in chunks of C steps per exchange, the other
//!   one step per exchange. The exchange must be invisible: both end bit-identical
//!   (positions, velocities, statistics, contact list). The overhead per exchange is the
//!   difference per step, in wall time and in CPU time of the worker (from
//!   /proc/PID/schedstat) and of the driver thread.
//! * porousIcoFoam: the loading stage's case with the packed column's porosity and drag
//!   coefficient held fixed, stand-alone from time folders (difference of two run lengths,
//!   so start-up cancels; CPU from the reaped child's rusage) and through the FIFO backend
//!   with the same inputs every step.
//! * Lock-step: per fluid step one FIFO step of porousIcoFoam and one single-step YADE
//!   exchange, as in the coupled loop (without its µs of binning and force evaluation),
//!   against YADE alone (C steps per exchange) plus porousIcoFoam alone; the target
//!   for this ratio is 1.25.
//!
//! The machine is shared and its speed drifts by a factor of two within seconds, so the
//! two variants run in alternating rounds and the medians of the per-round figures are
//! reported. The numbers are printed, not asserted (machine- and load-dependent).

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use yadefoam::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::{prepare_case, OpenFoamBackend, OpenFoamPrograms};
use yadefoam::backends::process::{ChildProcess, SpawnOptions, StdoutUse};
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::{CfdBackend, DemBackend, FluidInput};

/// Steps per round and variant.
const C: u64 = 200;
/// Alternating rounds.
const ROUNDS: usize = 15;

/// The two tests measure one after the other (each loads both cores).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// (wall, worker CPU, driver CPU) per step of the batched and the single-step worker.
type YadeRound = ([f64; 3], [f64; 3]);
/// (wall, CPU) per step stand-alone; (wall, solver CPU, driver CPU) per FIFO step.
type FoamRound = ([f64; 2], [f64; 3]);

/// CPU time [s] a process (or `thread-self`) has run, from /proc/.../schedstat.
fn cpu_s(who: &str) -> f64 {
    let text = std::fs::read_to_string(format!("/proc/{who}/schedstat")).unwrap();
    let ns: u64 = text.split_whitespace().next().unwrap().parse().unwrap();
    ns as f64 * 1e-9
}

/// CPU time [s] of the reaped children of this process (cutime + cstime of
/// /proc/self/stat, in clock ticks of 10 ms).
fn children_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = &stat[stat.rfind(')').unwrap() + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // fields after the command: state is field 3, cutime 16 and cstime 17
    let ticks: f64 = f[13].parse::<f64>().unwrap() + f[14].parse::<f64>().unwrap();
    ticks / 100.0
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Wall time, worker CPU and driver-thread CPU [s per step] of `steps` steps done by `f`.
fn measure(pid: u32, steps: u64, f: impl FnOnce()) -> [f64; 3] {
    let me = "thread-self";
    let (w0, c0, d0) = (Instant::now(), cpu_s(&pid.to_string()), cpu_s(me));
    f();
    let k = steps as f64;
    [
        w0.elapsed().as_secs_f64() / k,
        (cpu_s(&pid.to_string()) - c0) / k,
        (cpu_s(me) - d0) / k,
    ]
}

fn case() -> yadefoam::case::LoadedCase {
    yadefoam::verify::cases::load_reference("upward_seepage", &[]).expect("reference case")
}

/// Buoyancy ρ_f V g of every particle [N] (the steady part of the coupling force).
fn buoyancy(case: &yadefoam::case::LoadedCase) -> Vec<Vector3<f64>> {
    let cc = case.coupled.as_ref().unwrap();
    let g = case.dem.gravity.norm();
    case.dem
        .particles
        .iter()
        .map(|p| {
            let v = yadefoam::dem::setup::sphere_volume(p.radius);
            Vector3::new(0.0, 0.0, cc.fluid.density * v * g)
        })
        .collect()
}

#[test]
fn yade_exchange_is_invisible_and_its_cost() {
    if !common::yade() {
        return;
    }
    let case = case();
    let setup = &case.dem;
    assert_eq!(setup.particles.len(), 100);
    let forces = buoyancy(&case);
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let mut batch = YadeDem::start(setup, &tmp.path().join("batch")).unwrap();
    let mut single = YadeDem::start(setup, &tmp.path().join("single")).unwrap();
    // Let the column settle into contact first (the timed steps have ~100 contacts).
    batch.advance(5_000, &forces).unwrap();
    single.advance(5_000, &forces).unwrap();
    let (pb, ps) = (batch.worker_pid(), single.worker_pid());
    let mut rounds = Vec::new();
    for _ in 0..ROUNDS {
        let b = measure(pb, C, || batch.advance(C, &forces).unwrap());
        let s = measure(ps, C, || {
            for _ in 0..C {
                single.advance(1, &forces).unwrap();
            }
        });
        rounds.push((b, s));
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
    let med = |f: &dyn Fn(&YadeRound) -> f64| 1e6 * median(rounds.iter().map(f).collect());
    eprintln!(
        "YADE, 100 spheres, {} contacts, medians of {ROUNDS} rounds of {C} steps [µs per step]: \
         wall {:.1} in {C}-step exchanges, {:.1} in single-step exchanges, overhead {:.1}; \
         worker CPU {:.1} / {:.1}, overhead {:.1}; driver CPU per single-step exchange {:.1}",
        st.contacts,
        med(&|r| r.0[0]),
        med(&|r| r.1[0]),
        med(&|r| r.1[0] - r.0[0]),
        med(&|r| r.0[1]),
        med(&|r| r.1[1]),
        med(&|r| r.1[1] - r.0[1]),
        med(&|r| r.1[2]),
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

/// Wall and CPU time [s] of a stand-alone porousIcoFoam run of `steps` steps (file mode).
fn standalone(programs: &OpenFoamPrograms, steps: u64, dir: &std::path::Path) -> [f64; 2] {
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
    let (t0, c0) = (Instant::now(), children_cpu_s());
    let mut child = ChildProcess::spawn("porousIcoFoam", cmd, &opts).unwrap();
    let status = child.wait_timeout(Duration::from_secs(600)).unwrap();
    let took = [t0.elapsed().as_secs_f64(), children_cpu_s() - c0];
    assert!(status.success(), "{}", child.last_lines());
    took
}

#[test]
fn porous_ico_foam_fifo_cost() {
    if !common::openfoam() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let programs = OpenFoamPrograms::locate().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let case = foam_case(1.0);
    let nc = case.n_cells();
    let n = cell_values(&case.initial.porosity, nc);
    let ksl = cell_values(&case.initial.ksl, nc);
    let up = vec![Vector3::zeros(); nc];
    let mut foam = OpenFoamBackend::start(&programs, &case, &tmp.path().join("fifo")).unwrap();
    let pid = foam.solver_pid();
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
    // The same steps as the stand-alone runs (start from rest, then in a steady state).
    run(500);
    let (short, long) = (500u64, 500 + 5 * C);
    let mut rounds = Vec::new();
    for r in 0..5 {
        let a = standalone(&programs, short, &tmp.path().join(format!("a{r}")));
        let b = standalone(&programs, long, &tmp.path().join(format!("b{r}")));
        let k = (long - short) as f64;
        let alone = [(b[0] - a[0]) / k, (b[1] - a[1]) / k];
        let fifo = measure(pid, 5 * C, || run(5 * C));
        rounds.push((alone, fifo));
    }
    foam.finish().unwrap();
    let med = |f: &dyn Fn(&FoamRound) -> f64| 1e6 * median(rounds.iter().map(f).collect());
    eprintln!(
        "porousIcoFoam, {nc} cells, medians of 5 rounds [µs per step]: wall {:.1} stand-alone, \
         {:.1} through the FIFOs; solver CPU {:.1} / {:.1}; driver CPU per FIFO step {:.1}",
        med(&|r| r.0[0]),
        med(&|r| r.1[0]),
        med(&|r| r.0[1]),
        med(&|r| r.1[1]),
        med(&|r| r.1[2]),
    );
}

#[test]
fn lock_step_against_each_engine_alone() {
    if !common::yade_and_openfoam() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let case = case();
    let forces = buoyancy(&case);
    let programs = OpenFoamPrograms::locate().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut alone = YadeDem::start(&case.dem, &tmp.path().join("alone")).unwrap();
    let mut coupled = YadeDem::start(&case.dem, &tmp.path().join("coupled")).unwrap();
    alone.advance(5_000, &forces).unwrap();
    coupled.advance(5_000, &forces).unwrap();
    let fc = foam_case(1.0);
    let nc = fc.n_cells();
    let n = cell_values(&fc.initial.porosity, nc);
    let ksl = cell_values(&fc.initial.ksl, nc);
    let up = vec![Vector3::zeros(); nc];
    let mut foam = OpenFoamBackend::start(&programs, &fc, &tmp.path().join("fifo")).unwrap();
    let mut step = 0;
    let input = |step: u64| FluidInput {
        step,
        time: step as f64 * fc.dt,
        dt: fc.dt,
        porosity: &n,
        porosity_old: &n,
        ksl: &ksl,
        particle_velocity: &up,
    };
    for _ in 0..500 {
        step += 1;
        foam.step(&input(step)).unwrap();
    }
    let steps = 5 * C;
    let (short, long) = (500u64, 500 + steps);
    let mut ratios = Vec::new();
    let mut parts = Vec::new();
    for r in 0..5 {
        let t0 = Instant::now();
        alone.advance(steps, &forces).unwrap();
        let yade_alone = t0.elapsed().as_secs_f64() / steps as f64;
        let a = standalone(&programs, short, &tmp.path().join(format!("a{r}")));
        let b = standalone(&programs, long, &tmp.path().join(format!("b{r}")));
        let foam_alone = (b[0] - a[0]) / (long - short) as f64;
        let t0 = Instant::now();
        for _ in 0..steps {
            step += 1;
            foam.step(&input(step)).unwrap();
            coupled.advance(1, &forces).unwrap();
        }
        let lock_step = t0.elapsed().as_secs_f64() / steps as f64;
        ratios.push(lock_step / (yade_alone + foam_alone));
        parts.push([yade_alone, foam_alone, lock_step]);
    }
    foam.finish().unwrap();
    assert_eq!(
        alone.positions(),
        coupled.positions(),
        "the exchange is invisible"
    );
    alone.finish().unwrap();
    coupled.finish().unwrap();
    let med = |k: usize| 1e6 * median(parts.iter().map(|p| p[k]).collect());
    eprintln!(
        "lock-step YADE + porousIcoFoam, medians of 5 rounds of {steps} steps [µs per step]: \
         YADE alone {:.1}, porousIcoFoam alone {:.1}, lock-step {:.1}; ratio {:.2} \
         (rounds: {:?})",
        med(0),
        med(1),
        med(2),
        median(ratios.clone()),
        ratios
            .iter()
            .map(|r| (r * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    );
}
