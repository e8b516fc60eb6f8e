//! The layered packed beds and the clear channel of the odd–even (checkerboard) tests
//! (`tests/cfd_checkerboard.rs` for the native solver, `tests/openfoam_checkerboard.rs` for
//! porousIcoFoam), so both solve the same cases: sections, porosity and Ksl per layer, the
//! series reference and the odd–even measures. See `tests/cfd_checkerboard.rs` for the
//! physics of the reference.
#![allow(dead_code)]

use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};

/// Fluid density [kg/m³].
pub const RHO: f64 = 1000.0;
/// Cell layers along z.
pub const NZ: usize = 24;
/// Layer height [m].
pub const DZ: f64 = 0.002;
/// Cell width in x and y of the beds [m].
pub const WIDTH: f64 = 0.001;
/// Superficial velocity of the beds [m/s] and their dynamic viscosity [Pa s] (drag-dominated).
pub const BED_US: f64 = 1.0e-6;
pub const BED_MU: f64 = 1.0e-9;
/// Time step [s] and steps of the bed runs: the velocity relaxes on n/Ksl ≈ 1e-4 s, so 600
/// steps of 1e-4 s are ~ 600 relaxation times.
pub const BED_DT: f64 = 1.0e-4;
pub const BED_STEPS: usize = 600;

/// Sections of a box of `cells` (x, y widths `WIDTH`, z layers `DZ`), flow along z
/// (superficial inlet `us` at zmin, p = 0 at zmax), velocity condition `side` (`slip`, or
/// `wall` for no-slip walls) on the x and y faces of directions with more than one cell
/// (empty otherwise), `coupling` = `cfd.pressure_velocity_coupling`. Linear solvers to 1e-14.
pub fn sections(
    cells: [usize; 3],
    us: f64,
    mu: f64,
    side: &str,
    coupling: &str,
) -> (FluidSection, MeshSection, CfdSection) {
    let lateral = |a: usize, name: &str| {
        let kind = if cells[a] == 1 {
            r#"u = { type = "empty" }
            p = { type = "empty" }"#
                .to_string()
        } else if side == "wall" {
            // Faces not listed are no-slip walls.
            return String::new();
        } else {
            format!(
                r#"u = {{ type = "{side}" }}
            p = {{ type = "zero_gradient" }}"#
            )
        };
        format!("[cfd.patches.{name}]\n{kind}\n")
    };
    let text = format!(
        r#"
        [fluid]
        density = {RHO}
        viscosity = {mu}
        [mesh]
        cells = [{}, {}, {}]
        lengths = [{}, {}, {}]
        [cfd]
        pressure_velocity_coupling = "{coupling}"
        [cfd.solvers.p]
        tolerance = 1e-14
        [cfd.solvers.u]
        tolerance = 1e-14
        {}{}{}{}
        [cfd.patches.zmin]
        u = {{ type = "superficial_inlet", value = [0.0, 0.0, {us}] }}
        p = {{ type = "zero_gradient" }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#,
        cells[0],
        cells[1],
        cells[2],
        cells[0] as f64 * WIDTH,
        cells[1] as f64 * WIDTH,
        cells[2] as f64 * DZ,
        lateral(0, "xmin"),
        lateral(0, "xmax"),
        lateral(1, "ymin"),
        lateral(1, "ymax"),
    );
    #[derive(serde::Deserialize)]
    struct Doc {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let d: Doc = toml::from_str(&text).expect("sections parse");
    (d.fluid, d.mesh, d.cfd)
}

/// Porosity of layer k of a bed (`alternating` 0.40/0.58, or a pseudo-random sequence in
/// [0.36, 0.64]), 1 in the end layers.
pub fn layer_porosity(k: usize, alternating: bool) -> f64 {
    if k == 0 || k == NZ - 1 {
        return 1.0;
    }
    if alternating {
        if k % 2 == 0 {
            0.40
        } else {
            0.58
        }
    } else {
        // A fixed Weyl sequence: deterministic, no two neighbours alike.
        let x = (k as f64 * 0.618_033_988_749_895).fract();
        0.36 + 0.28 * x
    }
}

/// Ksl of a layer [1/s]: K (1 − n)²/n³ with K = 1e5 1/s (0 for n = 1; Ergun-like, SPEC §1.4).
pub fn layer_ksl(n: f64) -> f64 {
    1.0e5 * (1.0 - n).powi(2) / n.powi(3)
}

/// Series (Darcy) reference of the kinematic cell pressure per layer [m²/s²]:
/// p_k = p_{k+1} + Δz u* (R_k + R_{k+1})/2, R = Ksl/n², p of the clear top layer 0.
pub fn series_reference(alternating: bool, us: f64) -> Vec<f64> {
    let r_of = |k: usize| {
        let nk = layer_porosity(k, alternating);
        layer_ksl(nk) / (nk * nk)
    };
    let mut p_ref = vec![0.0; NZ];
    for k in (0..NZ - 1).rev() {
        p_ref[k] = p_ref[k + 1] + DZ * us * 0.5 * (r_of(k) + r_of(k + 1));
    }
    p_ref
}

/// (deviation, odd_even) of cell pressures `p` (any unit) from `p_ref` (same unit, per
/// layer) on a mesh of `cells`, both relative to the drop p_ref[0]: the largest |p − p_ref|,
/// and the largest odd–even amplitude |e_{k−1} − 2e_k + e_{k+1}|/4 of e = p − p_ref along the
/// columns of cells (a mode A·(−1)^k gives A).
pub fn bed_measures(p: &[f64], cells: [usize; 3], p_ref: &[f64]) -> (f64, f64) {
    let (nx, ny) = (cells[0], cells[1]);
    let mut deviation: f64 = 0.0;
    let mut odd_even: f64 = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            let e: Vec<f64> = (0..NZ)
                .map(|k| p[i + nx * (j + ny * k)] - p_ref[k])
                .collect();
            deviation = e.iter().fold(deviation, |m, x| m.max(x.abs()));
            for k in 1..NZ - 1 {
                odd_even = odd_even.max((e[k - 1] - 2.0 * e[k] + e[k + 1]).abs() / 4.0);
            }
        }
    }
    (deviation / p_ref[0], odd_even / p_ref[0])
}
