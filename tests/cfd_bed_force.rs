//! Momentum exchange of the native porous PISO solver's coupling gradient (SPEC §1.5–§1.6):
//! over a steady packed bed the fluid force on the particles equals A Δp of the fluid.
//!
//! Beds of `checkerboard_fixture` (a superficial inlet u* at zmin, p = 0 at zmax, one clear
//! layer n = 1, Ksl = 0 at each end, 22 packed layers of alternating or pseudo-random
//! porosity with fixed particles) on 1D (1×1×24) and 3D (3×3×24) meshes, run to steady state.
//! The force on the particles of a cell is Σ_p f_D = [β/(1−n) U − ∇p] (1−n) V (SPEC §1.5
//! Eq. 3.9 summed over the particles, Σ V_p = (1−n) V, Ū_p = 0), i.e. the z-component
//!     F = Σ_cells [−∂p/∂z (1 − n) + ρ Ksl U_z] V,
//! with ∇p the gradient the fluid hands to the coupling (`pressure_gradient_pa`). The
//! reference is A (p_zmin − p_zmax) from the patch pressures: clear end layers carry no
//! pressure drop of their own in this drag-dominated limit (convection and viscosity are
//! 1e-10 and 1e-12 of the drop, see `tests/cfd_checkerboard.rs`), so all of the fluid's drop
//! acts on the bed. Tolerance 1e-6 relative, as the bed pressure of
//! `tests/cfd_checkerboard.rs` (linear solvers to 1e-14; the margin covers 22 layers).
//!
//! Two time steps: the fixture's 1e-4 s (Ksl Δt/n ≈ 50, rAU drag-dominated) and 1e-7 s
//! (Ksl Δt/n ≈ 0.05, rAU dominated by the time derivative, as in the column of SPEC §4.3),
//! so the face pressure is checked in both regimes of C = n² rAU. For contrast the test also
//! evaluates the Gauss gradient with linear face pressures on the same fields and requires it
//! to miss the balance by more than 1e-4 (the bed cells next to the clear layers see a face
//! pressure halfway to the clear cell's). Under `cell_gradient` the coupling gradient must be
//! that linear Gauss gradient (the source's form, kept for reproduction).

mod checkerboard_fixture;

use checkerboard_fixture::{
    layer_ksl, layer_porosity, sections, BED_DT, BED_MU, BED_US, DZ, NZ, RHO, WIDTH,
};
use nalgebra::Vector3;
use yadefoam::cfd::{FluidInput, PisoSolver};

/// Gauss gradient ∂p/∂z (Pa/m) with linear face pressures, zero-gradient zmin and the fixed
/// p = 0 of zmax, of the cell pressures `p` (Pa) on a mesh of `cells`.
fn linear_gradient_z(p: &[f64], cells: [usize; 3]) -> Vec<f64> {
    let layer = cells[0] * cells[1];
    (0..p.len())
        .map(|c| {
            let k = c / layer;
            let below = if k == 0 {
                p[c]
            } else {
                0.5 * (p[c] + p[c - layer])
            };
            let above = if k == NZ - 1 {
                0.0
            } else {
                0.5 * (p[c] + p[c + layer])
            };
            (above - below) / DZ
        })
        .collect()
}

struct Balance {
    /// A Δp of the fluid [N].
    fluid: f64,
    /// Force on the particles with the coupling gradient [N].
    particles: f64,
    /// The same with the linear Gauss gradient [N].
    particles_linear: f64,
    /// Largest |coupling gradient − linear Gauss gradient| [Pa/m].
    gradient_gap: f64,
}

fn run(cells: [usize; 3], alternating: bool, coupling: &str, dt: f64, steps: usize) -> Balance {
    let (fluid, mesh, cfd) = sections(cells, BED_US, BED_MU, "slip", coupling);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let layer = cells[0] * cells[1];
    let n: Vec<f64> = (0..nc)
        .map(|c| layer_porosity(c / layer, alternating))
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
    for _ in 0..steps {
        let r = solver.step(&mut state, &input, dt).unwrap();
        assert!(r.p_converged && r.u_converged);
    }
    let mut grad = Vec::new();
    solver.pressure_gradient_pa(&state, &mut grad);
    let mut p = Vec::new();
    state.pressure_pa(RHO, &mut p);
    let linear = linear_gradient_z(&p, cells);
    let v = WIDTH * WIDTH * DZ;
    let force = |g: &dyn Fn(usize) -> f64| -> f64 {
        (0..nc)
            .map(|c| (-g(c) * (1.0 - n[c]) + RHO * ksl[c] * state.u[c].z) * v)
            .sum()
    };
    let area = (cells[0] as f64 * WIDTH) * (cells[1] as f64 * WIDTH);
    let dp = solver.patch_pressure_pa(&state, "zmin").unwrap()
        - solver.patch_pressure_pa(&state, "zmax").unwrap();
    Balance {
        fluid: area * dp,
        particles: force(&|c| grad[c].z),
        particles_linear: force(&|c| linear[c]),
        gradient_gap: (0..nc)
            .map(|c| (grad[c].z - linear[c]).abs())
            .fold(0.0, f64::max),
    }
}

#[test]
fn particles_carry_the_pressure_drop_of_a_steady_bed() {
    // The velocity relaxes on n/Ksl ≈ 2.5e-6 s (at most 4e-6 s over the layers): 3000 steps
    // of 1e-7 s are > 70 relaxation times; 1e-4 s: the fixture's 600 steps.
    for (dt, steps) in [(BED_DT, 600), (1.0e-7, 3000)] {
        for (dim, cells) in [("1D", [1, 1, NZ]), ("3D", [3, 3, NZ])] {
            for alternating in [true, false] {
                let b = run(cells, alternating, "face_flux", dt, steps);
                let err = (b.particles / b.fluid - 1.0).abs();
                let err_linear = (b.particles_linear / b.fluid - 1.0).abs();
                eprintln!(
                    "{dim} {} bed, dt {dt:e} s: A dp = {:.6e} N, particles {:.6e} N \
                     (rel. {err:.1e}); linear face pressures {:.6e} N (rel. {err_linear:.1e})",
                    if alternating {
                        "alternating"
                    } else {
                        "pseudo-random"
                    },
                    b.fluid,
                    b.particles,
                    b.particles_linear,
                );
                assert!(err < 1e-6, "{dim} dt {dt:e}: rel. error {err:e}");
                assert!(
                    err_linear > 1e-4,
                    "{dim} dt {dt:e}: linear face pressures balance to {err_linear:e}"
                );
            }
        }
    }
}

#[test]
fn cell_gradient_keeps_the_linear_gauss_gradient() {
    let b = run([1, 1, NZ], true, "cell_gradient", BED_DT, 50);
    // Same face values, different summation order only: 1e-9 of the bed's gradient scale
    // (drop/height, ~1e-2 Pa over 48 mm).
    let scale = (b.fluid / (WIDTH * WIDTH)) / (NZ as f64 * DZ);
    assert!(
        b.gradient_gap < 1e-9 * scale,
        "gap {:e} Pa/m of {scale:e}",
        b.gradient_gap
    );
}
