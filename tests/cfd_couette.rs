//! Grid convergence on a transient diffusion problem with an analytical solution:
//! start-up Couette flow (n = 1, β = 0). Fluid at rest between two walls z = 0 and z = H;
//! at t = 0 the upper wall starts moving with U0 along x. The mesh is one cell thick in x
//! (zero-gradient U and p = 0 on both x faces, so the flow is uniform along x) and in y
//! (empty). Exact solution (separation of variables):
//!
//!   u(z, t) = U0 [ z/H + Σ_{m≥1} 2(−1)^m/(mπ) · sin(mπz/H) · exp(−m²π² ν t/H²) ].

use nalgebra::Vector3;
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};
use yadefoam::cfd::{FluidInput, PisoSolver};

const H: f64 = 1.0e-3;
const U0: f64 = 0.01;
const NU: f64 = 1.0e-6;

fn exact(z: f64, t: f64) -> f64 {
    let mut u = z / H;
    for m in 1..2000 {
        let mf = m as f64;
        let decay = (-(mf * std::f64::consts::PI).powi(2) * NU * t / (H * H)).exp();
        if decay < 1e-300 {
            break;
        }
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        u += 2.0 * sign / (mf * std::f64::consts::PI)
            * (mf * std::f64::consts::PI * z / H).sin()
            * decay;
    }
    U0 * u
}

fn case(nz: usize, convection: &str) -> (FluidSection, MeshSection, CfdSection) {
    let text = format!(
        r#"
        [fluid]
        density = 1000.0
        viscosity = {mu}
        [mesh]
        cells = [1, 1, {nz}]
        lengths = [{H}, {H}, {H}]
        [cfd]
        convection = "{convection}"
        [cfd.solvers.p]
        tolerance = 1e-13
        [cfd.solvers.u]
        tolerance = 1e-13
        [cfd.patches.xmin]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        [cfd.patches.xmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        [cfd.patches.ymin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.zmin]
        u = {{ type = "fixed_value", value = [0.0, 0.0, 0.0] }}
        [cfd.patches.zmax]
        u = {{ type = "fixed_value", value = [{U0}, 0.0, 0.0] }}
        "#,
        mu = NU * 1000.0
    );
    #[derive(serde::Deserialize)]
    struct Case {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let c: Case = toml::from_str(&text).expect("case parses");
    (c.fluid, c.mesh, c.cfd)
}

/// RMS error of u_x at the cell centres at t_end, relative to U0.
fn run(nz: usize, t_end: f64, convection: &str) -> f64 {
    let (fluid, mesh, cfd) = case(nz, convection);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let dz = H / nz as f64;
    // Δt ∝ Δz² so that the first-order Euler time error shrinks like the second-order
    // spatial error: the total error is O(Δz²).
    let steps = (t_end / (0.25 * dz * dz / NU)).round() as usize;
    let dt = t_end / steps as f64;
    let n = vec![1.0; nc];
    let k = vec![0.0; nc];
    let up = vec![Vector3::zeros(); nc];
    let input = FluidInput {
        porosity: &n,
        porosity_old: &n,
        ksl: &k,
        particle_velocity: &up,
    };
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &n)
        .unwrap();
    for _ in 0..steps {
        let r = solver.step(&mut state, &input, dt).unwrap();
        assert!(r.p_converged && r.u_converged);
    }
    assert!((state.time - t_end).abs() < 1e-12);
    let mut e2 = 0.0;
    for c in 0..nc {
        let z = solver.mesh().cell_centre(c).z;
        e2 += (state.u[c].x - exact(z, t_end)).powi(2);
        // No cross-flow and no pressure: the x faces hold p = 0 and nothing drives U_z.
        assert!(state.u[c].z.abs() < 1e-12 * U0);
        assert!(state.p_kin[c].abs() < 1e-12);
    }
    (e2 / nc as f64).sqrt() / U0
}

#[test]
fn startup_couette_converges_at_second_order() {
    // T = νt/H² = 0.05: the transient is far from steady (first mode at e^{-0.49}).
    let t_end = 0.05;
    for convection in ["upwind"] {
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|nz| run(*nz, t_end, convection))
            .collect();
        let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{convection}: RMS errors {e:?}, observed orders {orders:?}");
        // Central diffusion on a uniform mesh with half-cell wall distances and Euler time
        // stepping at Δt ∝ Δz²: expected order 2. The band [1.8, 2.2] allows for the
        // pre-asymptotic part of the coarsest grid (10 cells).
        for p in &orders {
            assert!((1.8..=2.2).contains(p), "observed order {p}");
        }
        // Sanity of magnitude: the finest grid is within 0.1 % of U0 (RMS).
        assert!(e[2] < 1e-3);
    }
}
