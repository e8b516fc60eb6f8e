//! Conservation of fluid mass with a porosity field that changes in time, as moving
//! particles cause: the discrete continuity equation (n − nᵒ)/Δt + div(φ) = 0 (SPEC §1.2)
//! must hold cell by cell to solver tolerance, so the net outward boundary flux equals
//! −Σ V (n − nᵒ)/Δt.

use nalgebra::Vector3;
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};
use yadefoam::cfd::{FluidInput, PisoSolver};

const L: f64 = 0.008;
const US: f64 = 0.002;

fn case(drag: &str, rhie_chow: bool) -> (FluidSection, MeshSection, CfdSection) {
    let text = format!(
        r#"
        [fluid]
        density = 1000.0
        viscosity = 1.0e-3
        [mesh]
        cells = [8, 1, 8]
        lengths = [{L}, 0.001, {L}]
        [cfd]
        drag_treatment = "{drag}"
        rhie_chow = {rhie_chow}
        [cfd.solvers.p]
        tolerance = 1e-12
        [cfd.solvers.u]
        tolerance = 1e-12
        [cfd.patches.ymin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.zmin]
        u = {{ type = "superficial_inlet", value = [0.0, 0.0, {US}] }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#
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

/// Porosity at position x (m) and time t (s): a breathing, non-uniform packing.
fn porosity(x: &Vector3<f64>, t: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI / 0.02;
    let shape =
        1.0 + 0.5 * (std::f64::consts::PI * x.x / L).cos() * (std::f64::consts::PI * x.z / L).cos();
    0.45 + 0.05 * (w * t).sin() * shape
}

#[test]
fn time_varying_porosity_conserves_mass() {
    let dt = 1.0e-4;
    for (drag, rhie_chow) in [("implicit", false), ("explicit", false), ("implicit", true)] {
        let (fluid, mesh, cfd) = case(drag, rhie_chow);
        let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
        let m = solver.mesh().clone();
        let nc = m.n_cells();
        let v = m.cell_volume();
        let mut n_old: Vec<f64> = (0..nc).map(|c| porosity(&m.cell_centre(c), 0.0)).collect();
        let mut n = n_old.clone();
        let mut state = solver
            .initial_state(vec![Vector3::zeros(); nc], &n)
            .unwrap();
        let mut ksl = vec![0.0; nc];
        let mut up = vec![Vector3::zeros(); nc];
        let mut max_rel_cont: f64 = 0.0;
        let mut max_rel_balance: f64 = 0.0;
        let mut max_storage: f64 = 0.0;
        for s in 1..=200 {
            let t = s as f64 * dt;
            for c in 0..nc {
                let x = m.cell_centre(c);
                n[c] = porosity(&x, t);
                // Kozeny–Carman-like drag for d = 1 mm, particles moving with the packing.
                ksl[c] = 150.0 * 1.0e-3 * (1.0 - n[c]).powi(2) / (n[c] * 1e-6) / 1000.0;
                up[c] = Vector3::new(0.0, 0.0, 0.01 * (x.x / L - 0.5));
            }
            let input = FluidInput {
                porosity: &n,
                porosity_old: &n_old,
                ksl: &ksl,
                particle_velocity: &up,
            };
            let r = solver.step(&mut state, &input, dt).unwrap();
            assert!(r.p_converged && r.u_converged);
            // Storage rate Σ V (n − nᵒ)/Δt and its scale Σ V |n − nᵒ|/Δt (m³/s).
            let storage: f64 = (0..nc).map(|c| v * (n[c] - n_old[c]) / dt).sum();
            let scale: f64 = (0..nc)
                .map(|c| v * (n[c] - n_old[c]).abs() / dt)
                .sum::<f64>()
                + US * L * 0.001;
            let net_out: f64 = ["xmin", "xmax", "zmin", "zmax"]
                .iter()
                .map(|p| solver.patch_flux(&state, p).unwrap())
                .sum();
            max_storage = max_storage.max(storage.abs());
            max_rel_balance = max_rel_balance.max((net_out + storage).abs() / scale);
            // The continuity error Δt·Σ V|…|/ΣV relative to the same scale Δt·scale/ΣV.
            max_rel_cont = max_rel_cont.max(r.continuity_error / (dt * scale / (v * nc as f64)));
            // Walls carry no flux.
            assert_eq!(solver.patch_flux(&state, "xmin").unwrap(), 0.0);
            n_old.copy_from_slice(&n);
        }
        eprintln!(
            "drag {drag}, rhie_chow {rhie_chow}: max |net out + storage|/scale = {max_rel_balance:.2e}, \
             max continuity/scale = {max_rel_cont:.2e}, max |storage| = {max_storage:.2e} m³/s \
             (inlet {:.2e} m³/s)",
            US * L * 0.001
        );
        // The storage term is really exercised: comparable to the through-flow.
        assert!(max_storage > 0.5 * US * L * 0.001);
        // Pressure tolerance 1e-12 on OpenFOAM's normalised residual, whose normalisation
        // is of the order of the source scale: imbalances must stay below 1e-9 of the scale
        // (a margin of 1000 for the normalisation factor and round-off).
        assert!(max_rel_balance < 1e-9, "{max_rel_balance}");
        assert!(max_rel_cont < 1e-9, "{max_rel_cont}");
    }
}
