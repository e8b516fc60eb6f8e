//! The inlet ramp (`inlet.ramp`, `inlet.table`; `cfd::inlet_schedule`) on both fluid
//! engines: in a column of clear fluid (n = 1, no drag) continuity makes the flux u*(t)·A
//! at every level, so the mean of the cells' U_z shows the u* the engine imposed at the
//! end of that step, counted from the stage's t = 0 (the cell values themselves carry the
//! odd-even mode of README's Known limitations, ±10 % here, which averages out). The OpenFOAM case carries it as a
//! `uniformFixedValue` table in `0/U`; the real porousIcoFoam runs when CI=true.

mod common;

use nalgebra::Vector3;
use yadefoam::backends::openfoam::render::{render_box_case, FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::{CfdBackend, FluidInput};
use yadefoam::case::CoupledCase;

const RAMP: &str = "inlet.ramp={to = 0.01, duration = 0.05}";
const DT: f64 = 1e-3;
const STEPS: u64 = 80;
/// |mean U_z − u*(t)| [m/s]: a third of the change of u* over one step of the ramp
/// (0.16 m/s² × 1 ms = 1.6e-4 m/s), so a ramp evaluated one step early or late fails;
/// measured 1.2e-5 on both engines.
const TOL: f64 = 5e-5;

fn column() -> (yadefoam::case::LoadedCase, CoupledCase) {
    let case = yadefoam::reference::load(
        "upward_seepage",
        &["inlet.superficial_velocity=0.002".into(), RAMP.into()],
    )
    .unwrap();
    let cc = case.coupled.clone().unwrap();
    (case, cc)
}

/// Steps `cfd` through the ramp with clear fluid; checks U = u*(t_end) in every cell.
fn follows_the_ramp(cfd: &mut dyn CfdBackend, cc: &CoupledCase, tol: f64) {
    let nc: usize = cfd.layout().dims.iter().product();
    let (ones, zeros, up) = (vec![1.0; nc], vec![0.0; nc], vec![Vector3::zeros(); nc]);
    let inlet = cc.inlet.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for step in 1..=STEPS {
        let time = step as f64 * DT;
        let out = cfd
            .step(&FluidInput {
                step,
                time,
                dt: DT,
                porosity: &ones,
                porosity_old: &ones,
                ksl: &zeros,
                particle_velocity: &up,
            })
            .unwrap();
        let u = inlet.velocity_at(time);
        let mean = out.velocity.iter().map(|v| v.z).sum::<f64>() / out.velocity.len() as f64;
        let e = (mean - u).abs();
        eprintln!("step {step}: u* {u:.6e}, |mean U_z - u*| {e:.3e}");
        // The first steps carry the start from rest (a jump to 0.002 m/s).
        if step > 5 {
            worst = worst.max(e);
        }
    }
    // u* goes 0.002 -> 0.01 m/s over 0.05 s, then held.
    assert_eq!(inlet.velocity_at(0.0), 0.002);
    assert!((inlet.velocity_at(0.025) - 0.006).abs() < 1e-15);
    assert_eq!(inlet.velocity_at(0.07), 0.01);
    assert!(worst < tol, "largest |mean U_z - u*(t)| = {worst:e} m/s");
}

#[test]
fn native_solver_follows_the_ramp() {
    let (_, cc) = column();
    let mut cfd = yadefoam::backends::native_cfd::NativeCfd::new(
        &cc.fluid,
        &cc.mesh,
        &cc.cfd_for_stage(true),
    )
    .unwrap();
    follows_the_ramp(&mut cfd, &cc, TOL);
}

fn foam_case(cc: &CoupledCase) -> FoamCase {
    FoamCase::from_sections(
        &cc.fluid,
        &cc.mesh,
        &cc.cfd_for_stage(true),
        DT,
        (STEPS + 10) as f64 * DT,
        WriteControl::TimeStep(1000),
        FoamInitial::default(),
    )
    .unwrap()
}

#[test]
fn openfoam_case_carries_the_ramp_as_a_table() {
    let (_, cc) = column();
    let dir = tempfile::tempdir().unwrap();
    render_box_case(&foam_case(&cc), dir.path()).unwrap();
    let u = std::fs::read_to_string(dir.path().join("0/U")).unwrap();
    let zmin = &u[u.find("zmin").unwrap()..];
    assert!(
        zmin.contains("type uniformFixedValue; uniformValue table ( (0e0 (0e0 0e0 2e-3)) (5e-2 (0e0 0e0 1e-2)) );"),
        "{zmin}"
    );
    // The settling stage keeps the inlet closed: no table.
    let settle = FoamCase::from_sections(
        &cc.fluid,
        &cc.mesh,
        &cc.cfd_for_stage(false),
        DT,
        1.0,
        WriteControl::TimeStep(1000),
        FoamInitial::default(),
    )
    .unwrap();
    assert!(settle.inlet_schedule.is_none());
}

#[test]
fn openfoam_follows_the_ramp() {
    let (_, cc) = column();
    let Some(programs) = common::openfoam_programs("openfoam_follows_the_ramp") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut cfd = yadefoam::backends::openfoam::OpenFoamBackend::start(
        &programs,
        &foam_case(&cc),
        &dir.path().join("c"),
    )
    .unwrap();
    follows_the_ramp(&mut cfd, &cc, TOL);
    cfd.finish().unwrap();
}
