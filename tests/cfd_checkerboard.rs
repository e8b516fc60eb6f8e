//! Odd–even (checkerboard) pressure modes of the native porous PISO solver (SPEC §2.3) where
//! the porosity varies from cell to cell, and the superficial inlet flux.
//!
//! Beds: flow along z through a column of cells with a superficial inlet u* at zmin and p = 0
//! at zmax; the first and last cell layers are particle-free (n = 1, Ksl = 0), the layers in
//! between hold fixed particles (Ū_p = 0) with a porosity n_k that changes from layer to
//! layer (alternating, or pseudo-random in [0.36, 0.64]) and Ksl_k = K·(1 − n_k)²/n_k³
//! (Ergun-like, SPEC §1.4). The same layering on 1D (1×1×24), 2D (5×1×24) and 3D (3×3×24)
//! meshes with slip side walls, so the exact solution is one-dimensional in all three.
//!
//! Reference: in the steady, drag-dominated limit continuity gives every z-face the flux
//! u*·A (SPEC §1.2) and the momentum balance of a layer is Darcy's n ∂p/∂z = −Ksl U with
//! U = u*/n (SPEC §1.3), i.e. a pressure gradient −R_k u*, R_k = Ksl_k/n_k², constant within a
//! layer. The kinematic pressure at the cell centres is then the series sum
//!     p_{k} = p_{k+1} + Δz u* (R_k + R_{k+1})/2,   p_{top cell} = Δz u* R_top/2 = 0,
//! which has no odd–even component of its own (for the alternating bed it is linear inside
//! the bed). The fluid is made drag-dominated by a small viscosity (ν = 1e-12 m²/s) and a
//! small u* (1e-6 m/s) with Ksl of order 1e5 1/s: convection (ρu*² per cell, relative 1e-10)
//! and viscosity (relative 1e-12) are far below the 1e-6 tolerance.
//!
//! Measures, relative to the pressure drop Δp = p_ref(bottom cell) (`checkerboard_fixture`):
//! * `deviation`: max |p − p_ref| over all cells;
//! * `odd_even`: the odd–even amplitude max |e_{k−1} − 2e_k + e_{k+1}|/4 of the deviation
//!   e = p − p_ref along every column of cells (a mode A·(−1)^k gives A).
//!
//! The face-consistent scheme (`pressure_velocity_coupling = "face_flux"`, the default) must
//! keep both below 1e-6 (the linear solvers converge to 1e-14 relative; the margin covers the
//! accumulation over 24 layers), and give every cell the superficial velocity n·U = u*; the
//! source's cell-gradient scheme is run too and its numbers printed (it does not meet this:
//! that is the defect the default fixes).
//!
//! The clear channel (n = 1, no particles, no-slip side walls, 2D and 3D) checks that the
//! scheme keeps the smooth pressure of a viscous channel free of an odd–even component,
//! measured where the second differences of neighbouring cells change sign.
//!
//! The packed inlet cell checks the superficial inlet: flux u*·A and boundary velocity u*/n_0
//! with particles in the inlet cell, in both schemes (`tests/openfoam_checkerboard.rs` runs
//! these cases through porousIcoFoam against this solver).

mod checkerboard_fixture;

use checkerboard_fixture::{
    bed_measures, layer_ksl, layer_porosity, sections, series_reference, BED_DT, BED_MU, BED_STEPS,
    BED_US, NZ, RHO, WIDTH,
};
use nalgebra::Vector3;
use yadefoam::cfd::boundary::SideVelocity;
use yadefoam::cfd::{FluidInput, PisoSolver};

struct BedResult {
    deviation: f64,
    odd_even: f64,
    drop_pa: f64,
    inlet_flux: f64,
    superficial_spread: f64,
}

/// Runs the layered bed on `cells` to steady state and measures it against the series
/// reference.
fn run_bed(cells: [usize; 3], alternating: bool, coupling: &str) -> BedResult {
    let us = BED_US;
    let (fluid, mesh, cfd) = sections(cells, us, BED_MU, "slip", coupling);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let m = solver.mesh().clone();
    let nc = m.n_cells();
    let n: Vec<f64> = (0..nc)
        .map(|c| layer_porosity(m.cell_ijk(c)[2], alternating))
        .collect();
    let ksl: Vec<f64> = n.iter().map(|&x| layer_ksl(x)).collect();
    let up = vec![Vector3::zeros(); nc];
    let input = FluidInput {
        porosity: &n,
        porosity_old: &n,
        ksl: &ksl,
        particle_velocity: &up,
    };
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &n)
        .unwrap();
    // The slowest odd–even mode of the cell-gradient scheme decays far more slowly than
    // BED_STEPS allow, which is what it is measured for.
    for _ in 0..BED_STEPS {
        let r = solver.step(&mut state, &input, BED_DT).unwrap();
        assert!(r.p_converged && r.u_converged);
    }
    let p_ref = series_reference(alternating, us);
    let (deviation, odd_even) = bed_measures(&state.p_kin, cells, &p_ref);
    // Superficial velocity n U_z of the cells: u* everywhere in the exact solution.
    let superficial_spread = (0..nc)
        .map(|c| (n[c] * state.u[c].z / us - 1.0).abs())
        .fold(0.0, f64::max);
    let area = (cells[0] as f64 * WIDTH) * (cells[1] as f64 * WIDTH);
    BedResult {
        deviation,
        odd_even,
        drop_pa: RHO * p_ref[0],
        inlet_flux: -solver.patch_flux(&state, "zmin").unwrap() / (us * area),
        superficial_spread,
    }
}

#[test]
fn layered_beds_have_no_odd_even_pressure() {
    for (dim, cells) in [("1D", [1, 1, NZ]), ("2D", [5, 1, NZ]), ("3D", [3, 3, NZ])] {
        for alternating in [true, false] {
            let bed = if alternating {
                "alternating"
            } else {
                "pseudo-random"
            };
            let old = run_bed(cells, alternating, "cell_gradient");
            let new = run_bed(cells, alternating, "face_flux");
            eprintln!(
                "{dim} {bed} bed (drop {:.4} Pa): face_flux deviation {:.1e}, odd-even \
                 {:.1e}, |nU/u* - 1| {:.1e}; cell_gradient deviation {:.1e}, odd-even {:.1e}, \
                 |nU/u* - 1| {:.1e}",
                new.drop_pa,
                new.deviation,
                new.odd_even,
                new.superficial_spread,
                old.deviation,
                old.odd_even,
                old.superficial_spread,
            );
            // Tolerance 1e-6 of the drop: see the module documentation.
            assert!(
                new.odd_even < 1e-6,
                "{dim} {bed}: odd-even {:e}",
                new.odd_even
            );
            assert!(
                new.deviation < 1e-6,
                "{dim} {bed}: deviation {:e}",
                new.deviation
            );
            // The cell velocity is the superficial u*/n in every cell (relative 1e-9: the
            // reconstruction of face fluxes that carry u*·A to the solver tolerance).
            assert!(new.superficial_spread < 1e-9);
            // Inlet flux u*·A exactly (it is prescribed; 1e-12 relative for rounding).
            assert!((new.inlet_flux - 1.0).abs() < 1e-12);
            assert!((old.inlet_flux - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn clear_channel_has_no_odd_even_pressure() {
    // n = 1, Ksl = 0, water, u* = 1e-3 m/s between no-slip walls 0.6 mm apart (2D, 6 cells
    // of 0.1 mm across) or in a 0.4 mm × 0.4 mm duct (3D, 4 × 4 cells), 48 mm long: a viscous
    // channel flow that develops within the first 2 mm cell and is steady after 400 steps of
    // 1e-3 s (0.4 s ≫ the viscous decay time h²/(π²ν) ≈ 0.04 s). Its pressure is linear in z
    // away from the inlet cell.
    for (dim, cells) in [("2D", [6, 1, NZ]), ("3D", [4, 4, NZ])] {
        for coupling in ["face_flux", "cell_gradient"] {
            let us = 1.0e-3;
            let (fluid, mesh, mut cfd) = sections(cells, us, 1.0e-3, "wall", coupling);
            cfd.solvers.p.tolerance = 1e-12;
            cfd.solvers.u.tolerance = 1e-12;
            let w = 0.1e-3;
            let mut mesh = mesh;
            mesh.lengths[0] = cells[0] as f64 * w;
            if cells[1] > 1 {
                mesh.lengths[1] = cells[1] as f64 * w;
            }
            let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
            let nc = solver.mesh().n_cells();
            let n = vec![1.0; nc];
            let ksl = vec![0.0; nc];
            let up = vec![Vector3::zeros(); nc];
            let input = FluidInput {
                porosity: &n,
                porosity_old: &n,
                ksl: &ksl,
                particle_velocity: &up,
            };
            let mut state = solver
                .initial_state(vec![Vector3::zeros(); nc], &n)
                .unwrap();
            for _ in 0..400 {
                solver.step(&mut state, &input, 1.0e-3).unwrap();
            }
            let (nx, ny) = (cells[0], cells[1]);
            let p = |i: usize, j: usize, k: usize| state.p_kin[i + nx * (j + ny * k)];
            let drop = p(nx / 2, ny / 2, 0) - p(nx / 2, ny / 2, NZ - 1);
            // Odd–even amplitude: where the second differences s_k = p_{k−1} − 2p_k + p_{k+1}
            // of two neighbouring cells have opposite signs, min(|s_k|, |s_{k+1}|)/4 (a mode
            // A·(−1)^k on a smooth profile gives A once 4A exceeds the smooth part; the
            // monotone entrance development of the channel gives none).
            let mut odd_even: f64 = 0.0;
            for j in 0..ny {
                for i in 0..nx {
                    let s2: Vec<f64> = (1..NZ - 1)
                        .map(|k| p(i, j, k - 1) - 2.0 * p(i, j, k) + p(i, j, k + 1))
                        .collect();
                    for w in s2.windows(2) {
                        if w[0] * w[1] < 0.0 {
                            odd_even = odd_even.max(w[0].abs().min(w[1].abs()) / 4.0);
                        }
                    }
                }
            }
            eprintln!(
                "{dim} clear channel, {coupling}: drop {:.4e} Pa, odd-even {:.1e} of the drop",
                RHO * drop,
                odd_even / drop
            );
            assert!(drop > 0.0);
            if coupling == "face_flux" {
                assert!(odd_even / drop < 1e-6, "odd-even {:e}", odd_even / drop);
            }
        }
    }
}

#[test]
fn superficial_inlet_into_a_packed_cell() {
    // The inlet cell holds particles (n_0 = 0.45): the inlet face carries the prescribed
    // superficial flux u*·A, and the boundary value of the interstitial velocity is u*/n_0
    // (SPEC §2.6), in both coupling schemes.
    for coupling in ["face_flux", "cell_gradient"] {
        let us = 0.005;
        let (fluid, mesh, cfd) = sections([1, 1, NZ], us, 1.0e-3, "slip", coupling);
        let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
        let nc = solver.mesh().n_cells();
        let n: Vec<f64> = (0..nc)
            .map(|k| if k < NZ - 1 { 0.45 } else { 1.0 })
            .collect();
        let ksl: Vec<f64> = n.iter().map(|&x| 1e-3 * layer_ksl(x)).collect();
        let up = vec![Vector3::zeros(); nc];
        let input = FluidInput {
            porosity: &n,
            porosity_old: &n,
            ksl: &ksl,
            particle_velocity: &up,
        };
        let mut state = solver
            .initial_state(vec![Vector3::zeros(); nc], &n)
            .unwrap();
        let area = WIDTH * WIDTH;
        for _ in 0..50 {
            solver.step(&mut state, &input, 1.0e-4).unwrap();
            let q = -solver.patch_flux(&state, "zmin").unwrap();
            // Prescribed: exact up to rounding (1e-12 relative).
            assert!((q / (us * area) - 1.0).abs() < 1e-12, "{coupling}: {q:e}");
        }
        let side = solver.patch_sides("zmin").next().unwrap();
        assert!(matches!(side.u, SideVelocity::Superficial(_)));
        let ub = side.velocity_value(&state.u[0], n[0]);
        assert!((ub.z * n[0] / us - 1.0).abs() < 1e-12);
        // Every face carries u*·A in the steady 1D state (1e-9: solver tolerances).
        let q_top = solver.patch_flux(&state, "zmax").unwrap();
        assert!(
            (q_top / (us * area) - 1.0).abs() < 1e-9,
            "{coupling}: {q_top:e}"
        );
    }
}
