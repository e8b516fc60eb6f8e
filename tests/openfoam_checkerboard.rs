//! The odd–even (checkerboard) beds of `tests/cfd_checkerboard.rs` through porousIcoFoam, in
//! coupled mode with the same inputs as the native solver, in both pressure–velocity
//! couplings (`face_flux`, the default, and the source's `cell_gradient`):
//!
//! * the OpenFOAM fields equal the native ones to round-off (the two solvers implement the
//!   same discretisation, `src/cfd/piso.rs` and `porousIcoFoam/pEqn.H`), and so does the
//!   pressure gradient handed to the coupling (`porousIcoFoam/couplingGradient.H`);
//! * with `face_flux` the pressure has no odd–even component (below 1e-6 of the drop, against
//!   the series reference of `checkerboard_fixture`), and every cell's superficial velocity
//!   n·U is u*, which with the inlet cell holding particles also shows that the inlet face
//!   carries u*·A (the cell value is the mean of its two z-face fluxes, and the face above
//!   carries u*·A by continuity);
//! * a superficial inlet into a packed cell gives the same fields in both solvers in both
//!   couplings, so the inlet flux of porousIcoFoam is the native u*·A there too;
//! * with the explicit drag split (`cfd.drag_treatment = "explicit"`, the drag source
//!   Ksl (Ū_p − Uᵒ) in H and not in A) and moving particles, the fields after a few steps
//!   equal the native ones to round-off in both couplings.
//!
//! Needs `.externals/bin/porousIcoFoam` (scripts/install-externals.sh) and Debian's OpenFOAM
//! utilities: without them the test fails when CI=true and otherwise prints SKIPPED.

mod checkerboard_fixture;
mod common;

use checkerboard_fixture::{
    bed_measures, layer_ksl, layer_porosity, sections, series_reference, BED_DT, BED_MU, BED_STEPS,
    BED_US, NZ, RHO,
};
use nalgebra::Vector3;
use yadefoam::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::{OpenFoamBackend, OpenFoamPrograms};
use yadefoam::backends::{CfdBackend, FluidInput as BackendInput};
use yadefoam::case::fluid::DragTreatment;
use yadefoam::cfd::{FluidInput, PisoSolver};

struct Fields {
    /// Pa
    p: Vec<f64>,
    /// m/s
    u: Vec<Vector3<f64>>,
    /// Coupling pressure gradient [Pa/m]
    grad: Vec<Vector3<f64>>,
}

/// Runs `steps` steps of `dt` of the case on both solvers with fixed porosity `n`, Ksl and
/// particle velocity `up` (zero if `None`), drag split `drag` (`cfd.drag_treatment`).
#[allow(clippy::too_many_arguments)]
fn run_both(
    programs: &OpenFoamPrograms,
    dir: &std::path::Path,
    cells: [usize; 3],
    us: f64,
    mu: f64,
    coupling: &str,
    drag: DragTreatment,
    n: &[f64],
    ksl: &[f64],
    up: Option<&[Vector3<f64>]>,
    dt: f64,
    steps: usize,
) -> (Fields, Fields) {
    let (fluid, mesh, mut cfd) = sections(cells, us, mu, "slip", coupling);
    cfd.drag_treatment = drag;
    let nc = n.len();
    let up = up.map_or_else(|| vec![Vector3::zeros(); nc], <[_]>::to_vec);
    // Native.
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let mut state = solver.initial_state(vec![Vector3::zeros(); nc], n).unwrap();
    for _ in 0..steps {
        let input = FluidInput {
            porosity: n,
            porosity_old: n,
            ksl,
            particle_velocity: &up,
        };
        let r = solver.step(&mut state, &input, dt).unwrap();
        assert!(r.p_converged && r.u_converged);
    }
    let mut p = Vec::new();
    state.pressure_pa(RHO, &mut p);
    let mut grad = Vec::new();
    solver.pressure_gradient_pa(&state, &mut grad);
    let native = Fields {
        p,
        u: state.u.clone(),
        grad,
    };
    // OpenFOAM.
    let foam = FoamCase::from_sections(
        &fluid,
        &mesh,
        &cfd,
        dt,
        1.0,
        WriteControl::TimeStep(1_000_000),
        FoamInitial {
            porosity: CellValues::PerCell(n.to_vec()),
            porosity_old: CellValues::PerCell(n.to_vec()),
            ..FoamInitial::default()
        },
    )
    .unwrap();
    let mut backend = OpenFoamBackend::start(programs, &foam, dir).unwrap();
    let mut last = None;
    for step in 1..=steps {
        let out = backend
            .step(&BackendInput {
                step: step as u64,
                time: step as f64 * dt,
                dt,
                porosity: n,
                porosity_old: n,
                ksl,
                particle_velocity: &up,
            })
            .unwrap();
        if step == steps {
            last = Some(Fields {
                p: out.pressure.clone(),
                u: out.velocity.clone(),
                grad: out.pressure_gradient.clone(),
            });
        }
    }
    backend.finish().unwrap();
    (last.unwrap(), native)
}

/// Largest |Δp| [Pa], |ΔU| [m/s] and |Δ∇p| [Pa/m] between the two solvers.
fn differences(a: &Fields, b: &Fields) -> (f64, f64, f64) {
    let dp =
        a.p.iter()
            .zip(&b.p)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    let du =
        a.u.iter()
            .zip(&b.u)
            .map(|(x, y)| (x - y).amax())
            .fold(0.0, f64::max);
    let dg = a
        .grad
        .iter()
        .zip(&b.grad)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max);
    (dp, du, dg)
}

#[test]
fn layered_beds_match_native_without_odd_even_pressure() {
    let Some(programs) =
        common::openfoam_programs("layered_beds_match_native_without_odd_even_pressure")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    for (dim, cells) in [("1D", [1, 1, NZ]), ("3D", [3, 3, NZ])] {
        for alternating in [true, false] {
            for coupling in ["face_flux", "cell_gradient"] {
                let nc = cells.iter().product::<usize>();
                let layers = cells[0] * cells[1];
                let n: Vec<f64> = (0..nc)
                    .map(|c| layer_porosity(c / layers, alternating))
                    .collect();
                let ksl: Vec<f64> = n.iter().map(|&x| layer_ksl(x)).collect();
                let dir = tmp.path().join(format!("{dim}-{alternating}-{coupling}"));
                let (foam, native) = run_both(
                    &programs,
                    &dir,
                    cells,
                    BED_US,
                    BED_MU,
                    coupling,
                    DragTreatment::Implicit,
                    &n,
                    &ksl,
                    None,
                    BED_DT,
                    BED_STEPS,
                );
                let p_ref: Vec<f64> = series_reference(alternating, BED_US)
                    .iter()
                    .map(|p| RHO * p)
                    .collect();
                let (deviation, odd_even) = bed_measures(&foam.p, cells, &p_ref);
                let spread = (0..nc)
                    .map(|c| (n[c] * foam.u[c].z / BED_US - 1.0).abs())
                    .fold(0.0, f64::max);
                let (dp, du, dg) = differences(&foam, &native);
                // Gradient scale: the mean gradient of the bed, drop/height [Pa/m].
                let g_scale = p_ref[0] / (NZ as f64 * checkerboard_fixture::DZ);
                eprintln!(
                    "{dim} {} bed, {coupling}: OpenFOAM deviation {deviation:.1e}, odd-even \
                     {odd_even:.1e}, |nU/u* - 1| {spread:.1e}; vs native max |dp| {:.1e} of \
                     the drop, max |dU| {:.1e} of u*, max |d grad p| {:.1e} of drop/height",
                    if alternating {
                        "alternating"
                    } else {
                        "pseudo-random"
                    },
                    dp / p_ref[0],
                    du / BED_US,
                    dg / g_scale,
                );
                // Same discrete equations and inputs: only round-off and what the linear
                // solvers leave differ; 1e-10 of the drop for p. The velocity is compared to
                // 1e-8 of u*: in these stiff beds (Ksl up to 1e5 1/s) the pressure solvers'
                // stopping point (1e-14 of OpenFOAM's normalised residual, reached after
                // different iteration counts) leaves up to 2e-10 u* between the two in 3D
                // (measured), 1e-13 in 1D.
                assert!(dp < 1e-10 * p_ref[0], "{dim} {coupling}: |dp| {dp:e} Pa");
                assert!(du < 1e-8 * BED_US, "{dim} {coupling}: |dU| {du:e} m/s");
                // The coupling gradient (face pressures of flux continuity under face_flux,
                // linear under cell_gradient) from the same fields and the same formula, so
                // rounding only: 1e-11 of drop/height (measured up to 2e-12, 3D
                // cell_gradient; the cell gradients are up to ~6x the mean).
                assert!(
                    dg < 1e-11 * g_scale,
                    "{dim} {coupling}: |d grad p| {dg:e} Pa/m"
                );
                if coupling == "face_flux" {
                    // Tolerances of tests/cfd_checkerboard.rs (see there); n·U/u* to 1e-8 for
                    // the solver stopping point as above.
                    assert!(odd_even < 1e-6, "{dim}: odd-even {odd_even:e}");
                    assert!(deviation < 1e-6, "{dim}: deviation {deviation:e}");
                    assert!(spread < 1e-8, "{dim}: |nU/u* - 1| {spread:e}");
                }
            }
        }
    }
}

#[test]
fn superficial_inlet_into_a_packed_cell_matches_native() {
    let Some(programs) =
        common::openfoam_programs("superficial_inlet_into_a_packed_cell_matches_native")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    // The inlet cell holds particles (n_0 = 0.45, as in tests/cfd_checkerboard.rs).
    let us = 0.005;
    let n: Vec<f64> = (0..NZ)
        .map(|k| if k < NZ - 1 { 0.45 } else { 1.0 })
        .collect();
    let ksl: Vec<f64> = n.iter().map(|&x| 1e-3 * layer_ksl(x)).collect();
    for coupling in ["face_flux", "cell_gradient"] {
        let dir = tmp.path().join(coupling);
        let (foam, native) = run_both(
            &programs,
            &dir,
            [1, 1, NZ],
            us,
            1.0e-3,
            coupling,
            DragTreatment::Implicit,
            &n,
            &ksl,
            None,
            1.0e-4,
            50,
        );
        let (dp, du, dg) = differences(&foam, &native);
        let drop = native.p[0];
        let g_scale = drop / (NZ as f64 * checkerboard_fixture::DZ);
        eprintln!(
            "packed inlet cell, {coupling}: OpenFOAM n0 U0/u* = {:.12}, native {:.12}; \
             max |dp| {:.1e} of p(0), max |dU| {:.1e} of u*, max |d grad p| {:.1e} of \
             p(0)/height",
            n[0] * foam.u[0].z / us,
            n[0] * native.u[0].z / us,
            dp / drop,
            du / us,
            dg / g_scale
        );
        // Round-off and solver tolerances only (1e-14): 1e-10 of p(0) and of u*.
        assert!(dp < 1e-10 * drop, "{coupling}: |dp| {dp:e} Pa");
        assert!(du < 1e-10 * us, "{coupling}: |dU| {du:e} m/s");
        // Coupling gradient: rounding, 1e-11 of p(0)/height (as in the layered beds;
        // measured 2e-14).
        assert!(dg < 1e-11 * g_scale, "{coupling}: |d grad p| {dg:e} Pa/m");
        if coupling == "face_flux" {
            // n_0 U_0 = (φ_inlet + φ_1)/(2A) = u*: the inlet face carries u*·A (1e-9: solver
            // tolerances).
            assert!((n[0] * foam.u[0].z / us - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn explicit_drag_matches_native() {
    let Some(programs) = common::openfoam_programs("explicit_drag_matches_native") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    // Explicit drag Ksl (Ū_p − Uᵒ) (`cfd.drag_treatment = "explicit"`): the drag is in the
    // source of the momentum matrix, not in A, so it reaches the face-flux scheme through H
    // (φ_HbyA and the x term of the coupling gradient) only. A few steps from rest of the
    // alternating bed with moving particles (Ū_p varying per cell, so the drag source differs
    // from cell to cell), Ksl scaled so Ksl Δt/n ≤ 0.6 (the explicit split is stable).
    let us = 1.0e-3;
    let dt = 1.0e-4;
    for (dim, cells) in [("1D", [1, 1, NZ]), ("3D", [3, 3, NZ])] {
        let nc = cells.iter().product::<usize>();
        let layers = cells[0] * cells[1];
        let n: Vec<f64> = (0..nc).map(|c| layer_porosity(c / layers, true)).collect();
        let ksl: Vec<f64> = n.iter().map(|&x| 2e-3 * layer_ksl(x)).collect();
        let up: Vec<Vector3<f64>> = (0..nc)
            .map(|c| Vector3::new(0.1, -0.2, 0.5 + 0.3 * (c % 3) as f64) * us)
            .collect();
        for coupling in ["face_flux", "cell_gradient"] {
            let dir = tmp.path().join(format!("explicit-{dim}-{coupling}"));
            let (foam, native) = run_both(
                &programs,
                &dir,
                cells,
                us,
                1.0e-3,
                coupling,
                DragTreatment::Explicit,
                &n,
                &ksl,
                Some(&up),
                dt,
                5,
            );
            let (dp, du, dg) = differences(&foam, &native);
            let p_scale = native.p.iter().map(|x| x.abs()).fold(0.0, f64::max);
            let g_scale = native.grad.iter().map(|g| g.amax()).fold(0.0, f64::max);
            eprintln!(
                "explicit drag {dim} {coupling}: max |dp| {:.1e} of max |p|, max |dU| {:.1e} of \
                 u*, max |d grad p| {:.1e} of max |grad p|",
                dp / p_scale,
                du / us,
                dg / g_scale
            );
            // The same discrete equations and inputs: round-off and the linear solvers'
            // stopping points (1e-14) only, 1e-10 of the scales (a different treatment of the
            // drag source, e.g. through H in one solver and not the other, differs in the first
            // digits).
            assert!(dp < 1e-10 * p_scale, "{dim} {coupling}: |dp| {dp:e} Pa");
            assert!(du < 1e-10 * us, "{dim} {coupling}: |dU| {du:e} m/s");
            assert!(
                dg < 1e-10 * g_scale,
                "{dim} {coupling}: |d grad p| {dg:e} Pa/m"
            );
        }
    }
}
