//! Seepage under a sheet pile (SPEC §4.4) through the OpenFOAM backend against the native
//! solver: the case of `tests/cfd_sheet_pile.rs` (12 × 6 cells over 60 mm × 28 mm, one 1 mm
//! cell in y, uniform porosity 0.437, fixed particles), with the ground surface zmax split
//! into the parts kb (p = 200 Pa) and hl (p = 0) and the pile as a no-flow baffle on the
//! x = 30 mm faces of the top three rows. `FoamCase::from_sections` renders it, blockMesh,
//! topoSet, createPatch and createBaffles build the mesh, and porousIcoFoam runs in coupled
//! mode with Ksl = β(n, |U|)/ρ_f of the previous step, exactly as the native loop does,
//! until no cell pressure changes by more than 1e-11 p_kb in a step.
//!
//! Compared: the default face-flux coupling, and the source's cell-gradient coupling with
//! the Rhie–Chow-type ddtCorr term on (`cfd.rhie_chow` acts only there). OpenFOAM's
//! `ddtCorr(n, U, phi)` has no correction on any boundary patch (its coupling coefficient
//! is computed on the product n⁰U⁰, whose patches are all `calculated`, which "fix" their
//! value); the native term does the same, so the zero-gradient kb and hl sides carry none
//! (`src/cfd/piso.rs`). Before, the native applied it there and the two differed by
//! 9e-4 p_kb from the second step on.
//!
//! Needs `.externals/bin/porousIcoFoam` (scripts/install-externals.sh) and Debian's OpenFOAM
//! utilities: without them the test fails when CI=true and otherwise prints SKIPPED.

mod common;

use nalgebra::Vector3;
use yadefoam::backends::openfoam::mesh_edit::read_boundary;
use yadefoam::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::{OpenFoamBackend, OpenFoamPrograms};
use yadefoam::backends::{CfdBackend, FluidInput as BackendInput};
use yadefoam::cfd::{FluidInput, PisoSolver};

mod sheet_pile_fixture;

use sheet_pile_fixture::{beta, N, P_KB, RHO};
const DT: f64 = 1.0e-4;
const MAX_STEPS: usize = 20_000;
const NC: usize = 72;

/// Steps a fluid engine to steady state: `step(ksl)` runs one step and returns p in Pa and U.
fn to_steady(
    mut step: impl FnMut(usize, &[f64]) -> (Vec<f64>, Vec<Vector3<f64>>),
) -> (usize, Vec<f64>, Vec<Vector3<f64>>) {
    let mut ksl = vec![beta(N, 0.0) / RHO; NC];
    let mut p_prev = vec![0.0; NC];
    let tol = 1e-11 * P_KB;
    for steps in 1..=MAX_STEPS {
        let (p, u) = step(steps, &ksl);
        let change = p
            .iter()
            .zip(&p_prev)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if change <= tol {
            return (steps, p, u);
        }
        for (k, uc) in ksl.iter_mut().zip(&u) {
            *k = beta(N, uc.norm()) / RHO;
        }
        p_prev = p;
    }
    panic!("not steady after {MAX_STEPS} steps");
}

/// The fixture case; with `rhie_chow`, in the cell-gradient coupling with ddtCorr on.
fn case(
    rhie_chow: bool,
) -> (
    yadefoam::case::fluid::FluidSection,
    yadefoam::case::fluid::MeshSection,
    yadefoam::case::fluid::CfdSection,
) {
    let (fluid, mesh, mut cfd) = sheet_pile_fixture::case(rhie_chow, P_KB);
    if rhie_chow {
        cfd.pressure_velocity_coupling =
            yadefoam::cfd::config::PressureVelocityCoupling::CellGradient;
    }
    (fluid, mesh, cfd)
}

fn native(rhie_chow: bool) -> (usize, Vec<f64>, Vec<Vector3<f64>>) {
    let (fluid, mesh, cfd) = case(rhie_chow);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let n = vec![N; NC];
    let up = vec![Vector3::zeros(); NC];
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); NC], &n)
        .unwrap();
    to_steady(|_, ksl| {
        let input = FluidInput {
            porosity: &n,
            porosity_old: &n,
            ksl,
            particle_velocity: &up,
        };
        let r = solver.step(&mut state, &input, DT).unwrap();
        assert!(r.p_converged && r.u_converged);
        let mut p = Vec::new();
        state.pressure_pa(RHO, &mut p);
        (p, state.u.clone())
    })
}

#[test]
fn sheet_pile_parts_and_baffle_match_the_native_solver() {
    let Some(programs) =
        common::openfoam_programs("sheet_pile_parts_and_baffle_match_the_native_solver")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    compare(&programs, tmp.path(), false);
}

#[test]
fn cell_gradient_with_ddt_corr_matches_the_native_solver() {
    let Some(programs) =
        common::openfoam_programs("cell_gradient_with_ddt_corr_matches_the_native_solver")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    compare(&programs, tmp.path(), true);
}

/// Runs the OpenFOAM and the native sheet pile to steady state and compares them.
fn compare(programs: &OpenFoamPrograms, tmp: &std::path::Path, rhie_chow: bool) {
    let (fluid, mesh, cfd) = case(rhie_chow);
    let foam = FoamCase::from_sections(
        &fluid,
        &mesh,
        &cfd,
        DT,
        1.0,
        WriteControl::TimeStep(1_000_000),
        FoamInitial {
            porosity: CellValues::Uniform(N),
            porosity_old: CellValues::Uniform(N),
            ..FoamInitial::default()
        },
    )
    .unwrap();
    let dir = tmp.join(format!("rhie_chow_{rhie_chow}"));
    let mut backend = OpenFoamBackend::start(programs, &foam, &dir).unwrap();

    // The mesh edit: zmax entirely split into kb and hl (so OpenFOAM drops zmax), and
    // the pile's 3 faces on both sides.
    let mut patches = read_boundary(&dir.join("constant/polyMesh/boundary")).unwrap();
    patches.sort();
    let mut want: Vec<(String, usize)> = [
        ("baffle0_master", 3),
        ("baffle0_slave", 3),
        ("hl", 6),
        ("kb", 6),
        ("xmax", 6),
        ("xmin", 6),
        ("ymax", 72),
        ("ymin", 72),
        ("zmin", 12),
    ]
    .iter()
    .map(|(n, f)| (n.to_string(), *f))
    .collect();
    want.sort();
    assert_eq!(patches, want);

    let n = vec![N; NC];
    let up = vec![Vector3::zeros(); NC];
    let (steps_f, p_f, u_f) = to_steady(|step, ksl| {
        let out = backend
            .step(&BackendInput {
                step: step as u64,
                time: step as f64 * DT,
                dt: DT,
                porosity: &n,
                porosity_old: &n,
                ksl,
                particle_velocity: &up,
            })
            .unwrap();
        (out.pressure.clone(), out.velocity.clone())
    });
    backend.finish().unwrap();
    let (steps_n, p_n, u_n) = native(rhie_chow);

    let dp = p_f
        .iter()
        .zip(&p_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let du = u_f
        .iter()
        .zip(&u_n)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    let u_scale = u_n.iter().map(|u| u.amax()).fold(0.0, f64::max);
    eprintln!(
        "rhie_chow {rhie_chow}: steady after {steps_f} (OpenFOAM) / {steps_n} (native) steps; \
             max |Δp| = {dp:.3e} Pa ({:.3e} of p_kb), max |ΔU| = {du:.3e} m/s ({:.3e} of max |U|)",
        dp / P_KB,
        du / u_scale
    );
    for row in (0..6).rev() {
        let line: Vec<String> = (0..12)
            .map(|i| format!("{:7.2}", p_f[i + 12 * row]))
            .collect();
        eprintln!("  OpenFOAM p row {row}: {}", line.join(" "));
    }
    // The pile blocks the flow: a drop of more than 5 % of p_kb across each baffle face
    // (between cells 41|42, 53|54, 65|66), as in the native test.
    for (a, b) in [(41, 42), (53, 54), (65, 66)] {
        assert!(p_f[a] > p_f[b] + 0.05 * P_KB, "cells {a}|{b}");
    }
    // Same discrete equations (the baffle faces are walls in both, the parts fixed-value
    // sides), same inputs and steady criterion: the fields may differ only by what the
    // linear solvers leave (1e-12 on the normalised residual in both) and round-off:
    // 1e-10 of p_kb and of the largest velocity component, a margin of 100 over the solver
    // tolerance (measured: about 2e-15).
    assert!(dp <= 1e-10 * P_KB, "max |Δp| = {dp} Pa");
    assert!(du <= 1e-10 * u_scale, "max |ΔU| = {du} m/s");
}
