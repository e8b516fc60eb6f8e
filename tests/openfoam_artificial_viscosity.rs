//! The explicit (Stone–Norman) artificial viscosity of SPEC §1.8 (Eq. 6.36) in porousIcoFoam
//! against the native solver, on the 1D column of SPEC §4.3: 52 cells of 2 mm, porosity
//! 0.4764 in the 50 packed cells and 1 in the particle-free end cells, fixed particles,
//! Ksl = β(n, u*/n)/ρ_f held constant, u* = 0.005 m/s at the bottom, p = 0 at the top, from
//! rest, 400 steps of 1e-5 s.
//!
//! The interstitial velocity falls from u*/n to u* where the flow leaves the packing, so
//! ∇·U < 0 in the cells around the top of the column and Q_art ≠ 0 there. With l² = 1e-4 m²
//! the term changes the pressure field visibly (compared with the same run without it), and
//! both solvers must give the same fields step by step: the same discrete equations
//! (Gauss-linear ∇U of the start-of-step velocity, Q_art zero-gradient on the boundary,
//! −Σ_f S_f·Q_f in the source).
//!
//! Needs `.externals/bin/porousIcoFoam` (scripts/install-externals.sh) and Debian's
//! blockMesh: without them the test fails when CI=true and otherwise prints SKIPPED.

mod column_fixture;
mod common;

use column_fixture::{beta, column_sections, NZ, N_PACKED, RHO};
use nalgebra::Vector3;
use yadefoam::backends::native_cfd::NativeCfd;
use yadefoam::backends::openfoam::render::{FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::OpenFoamBackend;
use yadefoam::backends::{CfdBackend, FluidInput};
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};

const U_STAR: f64 = 0.005;
const DT: f64 = 1.0e-5;
const STEPS: u64 = 400;

fn sections(kind: &str) -> (FluidSection, MeshSection, CfdSection) {
    let av = format!(
        "[cfd.artificial_viscosity]\nkind = \"{kind}\"\nl2 = 1.0e-4\n\
         l2_meaning = \"length_squared\""
    );
    let (fluid, mesh, cfd) = column_sections(U_STAR, "", &av);
    cfd.validate(&mesh).expect("valid sections");
    (fluid, mesh, cfd)
}

/// Runs `engine` for STEPS steps with the column's fixed inputs; p [Pa] and U per step.
fn run(engine: &mut dyn CfdBackend) -> Vec<(Vec<f64>, Vec<Vector3<f64>>)> {
    let n: Vec<f64> = (0..NZ)
        .map(|k| if k == 0 || k == NZ - 1 { 1.0 } else { N_PACKED })
        .collect();
    let ksl: Vec<f64> = n.iter().map(|&nk| beta(nk, U_STAR / nk) / RHO).collect();
    let up = vec![Vector3::zeros(); NZ];
    (1..=STEPS)
        .map(|step| {
            let out = engine
                .step(&FluidInput {
                    step,
                    time: step as f64 * DT,
                    dt: DT,
                    porosity: &n,
                    porosity_old: &n,
                    ksl: &ksl,
                    particle_velocity: &up,
                })
                .unwrap();
            (out.pressure.clone(), out.velocity.clone())
        })
        .collect()
}

fn max_diff(
    a: &[(Vec<f64>, Vec<Vector3<f64>>)],
    b: &[(Vec<f64>, Vec<Vector3<f64>>)],
) -> (f64, f64) {
    let mut dp: f64 = 0.0;
    let mut du: f64 = 0.0;
    for ((pa, ua), (pb, ub)) in a.iter().zip(b) {
        for (x, y) in pa.iter().zip(pb) {
            dp = dp.max((x - y).abs());
        }
        for (x, y) in ua.iter().zip(ub) {
            du = du.max((x - y).amax());
        }
    }
    (dp, du)
}

#[test]
fn explicit_artificial_viscosity_matches_the_native_solver() {
    let Some(programs) =
        common::openfoam_programs("explicit_artificial_viscosity_matches_the_native_solver")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for kind in ["explicit", "none"] {
        let (fluid, mesh, cfd) = sections(kind);
        let foam = FoamCase::from_sections(
            &fluid,
            &mesh,
            &cfd,
            DT,
            1.0,
            WriteControl::TimeStep(1_000_000),
            FoamInitial::default(),
        )
        .unwrap();
        let mut of = OpenFoamBackend::start(&programs, &foam, &tmp.path().join(kind)).unwrap();
        let r_of = run(&mut of);
        of.finish().unwrap();
        let mut native = NativeCfd::new(&fluid, &mesh, &cfd).unwrap();
        let r_native = run(&mut native);
        runs.push((r_of, r_native));
    }
    let (on_of, on_native) = &runs[0];
    let (off_of, off_native) = &runs[1];
    let p_scale = on_native.last().unwrap().0[0].abs();
    let u_scale = U_STAR / N_PACKED;
    let (dp, du) = max_diff(on_of, on_native);
    let (dp_off, du_off) = max_diff(off_of, off_native);
    let (effect_p, effect_u) = max_diff(on_native, off_native);
    eprintln!(
        "explicit artificial viscosity, l² = 1e-4 m², {STEPS} steps: OpenFOAM − native max |Δp| = \
         {dp:.3e} Pa, |ΔU| = {du:.3e} m/s (without the term {dp_off:.3e} Pa, {du_off:.3e} m/s); \
         effect of the term: |Δp| = {effect_p:.3e} Pa, |ΔU| = {effect_u:.3e} m/s; bottom p \
         {p_scale:.4} Pa"
    );
    // The term must matter: it moves p by more than 1e-4 of the bottom pressure.
    assert!(
        effect_p > 1e-4 * p_scale,
        "effect of the term {effect_p} Pa"
    );
    // Same discrete equations: agreement to the linear-solver tolerance (1e-12 on the
    // normalised residual) with a margin of 100, relative to the bottom pressure and u*/n,
    // over every step; and far below the effect of the term.
    assert!(dp <= 1e-10 * p_scale, "max |Δp| = {dp} Pa");
    assert!(du <= 1e-10 * u_scale, "max |ΔU| = {du} m/s");
    assert!(dp < 1e-4 * effect_p);
}
