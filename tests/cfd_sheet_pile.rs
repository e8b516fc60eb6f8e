//! Seepage under a sheet pile (SPEC §4.4) with a uniform, fixed packing: 12 × 6 cells over
//! 60 mm × 28 mm (x, z), one 1 mm cell in y (empty), the pile as a no-flow baffle on the
//! x = 30 mm faces of the top three rows (between cells 41|42, 53|54, 65|66), p = 200 Pa on
//! the upstream ground surface kb, p = 0 on the downstream surface hl, walls elsewhere.

use nalgebra::Vector3;
use yadefoam::cfd::{FluidInput, PisoSolver};

mod sheet_pile_fixture;

use sheet_pile_fixture::{beta, case, D, MU, N, P_KB, RHO};

struct SteadyPile {
    steps: usize,
    /// Cell pressures, Pa.
    p: Vec<f64>,
    /// Flux into kb and out of hl, m³/s per metre of slab.
    q_in: f64,
    q_out: f64,
    /// SPEC §4.4 discharge definition Σ_{cells 66–71} n U_z Δx, m³/s/m.
    q_cells: f64,
    /// max |p(x, z) + p(L − x, z) − p_kb| over the mesh, Pa.
    asymmetry: f64,
}

fn run_to_steady(rhie_chow: bool, p_kb: f64) -> SteadyPile {
    let (fluid, mesh, cfd) = case(rhie_chow, p_kb);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let m = solver.mesh().clone();
    let nc = m.n_cells();
    assert_eq!(nc, 72);
    let n = vec![N; nc];
    let up = vec![Vector3::zeros(); nc];
    let mut ksl = vec![0.0; nc];
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &n)
        .unwrap();
    // Δt = 1e-4 s; the velocity relaxes on n/Ksl ≈ 4 ms (SPEC: steady by ≈ 4e-3 s).
    let dt = 1.0e-4;
    let mut p_prev = vec![0.0; nc];
    let mut p = Vec::new();
    let mut steps = 0;
    let mut change = f64::INFINITY;
    let tol = 1e-11 * p_kb;
    while change > tol && steps < 20000 {
        for c in 0..nc {
            ksl[c] = beta(n[c], state.u[c].norm()) / RHO;
        }
        let input = FluidInput {
            porosity: &n,
            porosity_old: &n,
            ksl: &ksl,
            particle_velocity: &up,
        };
        let r = solver.step(&mut state, &input, dt).unwrap();
        assert!(r.p_converged && r.u_converged);
        state.pressure_pa(RHO, &mut p);
        change = p
            .iter()
            .zip(&p_prev)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        p_prev.copy_from_slice(&p);
        steps += 1;
    }
    // Steady: no cell pressure changes by more than 1e-11 p_kb per step.
    assert!(change <= tol, "not steady after {steps} steps: {change}");

    let thickness = 0.001;
    let dx = 0.005;
    let q_in = -solver.patch_flux(&state, "kb").unwrap() / thickness;
    let q_out = solver.patch_flux(&state, "hl").unwrap() / thickness;
    let q_cells: f64 = (66..72).map(|c| n[c] * state.u[c].z * dx).sum();

    // Only kb and hl carry flux; walls and baffle none.
    for name in ["xmin", "xmax", "zmin", "baffles[0]"] {
        assert_eq!(solver.patch_flux(&state, name).unwrap(), 0.0, "{name}");
    }
    for c in [41, 53, 65] {
        assert_eq!(state.phi[m.cell_faces(c)[1]], 0.0);
    }
    // Positivity: water enters through every kb face and leaves through every hl face.
    for s in solver.patch_sides("kb") {
        assert!(state.phi[s.face] < 0.0);
    }
    for s in solver.patch_sides("hl") {
        assert!(state.phi[s.face] > 0.0);
    }
    // The pressure lies between the two heads and drops across the pile.
    for (c, pc) in p.iter().enumerate() {
        assert!(*pc > 0.0 && *pc < p_kb, "cell {c}: {pc}");
    }
    for (up_cell, down_cell) in [(41, 42), (53, 54), (65, 66)] {
        assert!(p[up_cell] > p[down_cell] + 0.05 * p_kb);
    }
    let mut asymmetry: f64 = 0.0;
    for k in 0..6 {
        for i in 0..6 {
            let a = p[i + 12 * k];
            let b = p[(11 - i) + 12 * k];
            asymmetry = asymmetry.max((a + b - p_kb).abs());
        }
    }
    SteadyPile {
        steps,
        p,
        q_in,
        q_out,
        q_cells,
        asymmetry,
    }
}

#[test]
fn sheet_pile_reaches_a_balanced_antisymmetric_steady_state() {
    let k_p = RHO * 9.81 * D * D * N.powi(3) / (150.0 * MU * (1.0 - N).powi(2));
    let q_flownet = k_p * (P_KB / (RHO * 9.81)) * 4.0 / 9.0;
    for rhie_chow in [false, true] {
        let r = run_to_steady(rhie_chow, P_KB);
        eprintln!(
            "rhie_chow {rhie_chow}: steady after {} steps; q in {:.4e}, out {:.4e} m³/s/m; \
             Σ n U_z Δx (cells 66–71) {:.4e}; flow net (k_p = {k_p:.5} m/s, 4/9) \
             {q_flownet:.4e} m³/s/m; max |p(x) + p(L−x) − p_kb| = {:.3e} Pa",
            r.steps, r.q_in, r.q_out, r.q_cells, r.asymmetry
        );
        for row in (0..6).rev() {
            let line: Vec<String> = (0..12)
                .map(|i| format!("{:7.2}", r.p[i + 12 * row]))
                .collect();
            eprintln!("  p row {row}: {}", line.join(" "));
        }
        // Mass balance: in = out, relative 1e-9 (pressure tolerance 1e-12 on the
        // normalised residual, margin 1000).
        assert!(r.q_in > 0.0);
        assert!((r.q_out / r.q_in - 1.0).abs() < 1e-9);
        // Order of magnitude of the discharge: the flow-net estimate of SPEC §4.4 within a
        // factor 2 (a 12 × 6 mesh resolves the flow net only coarsely).
        assert!(r.q_out > 0.5 * q_flownet && r.q_out < 2.0 * q_flownet);
        // Antisymmetry about the pile: p(x, z) + p(L − x, z) = p_kb holds exactly for the
        // Darcy, Forchheimer (|U|U) and viscous terms, which are odd under the mirror
        // x → L − x with p → p_kb − p. Only convection (∝ U², even) breaks it, so the
        // defect must scale with the square of the head: a tenfold smaller head must
        // shrink it at least 50-fold (100 for a pure U² effect; a defect linear in U,
        // i.e. a genuine asymmetry of the scheme, would give 10). The defect itself stays
        // below 1 % of p_kb.
        assert!(r.asymmetry < 0.01 * P_KB);
        let small = run_to_steady(rhie_chow, 0.1 * P_KB);
        eprintln!(
            "  head {} Pa: asymmetry {:.3e} Pa (ratio {:.1})",
            0.1 * P_KB,
            small.asymmetry,
            r.asymmetry / small.asymmetry
        );
        assert!(r.asymmetry / small.asymmetry > 50.0);
    }
}
