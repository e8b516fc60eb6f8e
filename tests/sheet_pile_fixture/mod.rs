//! The 12 × 6 sheet-pile fluid set-up of SPEC §4.4 (uniform porosity, Ergun drag), shared
//! by the native and the OpenFOAM sheet-pile tests so both solve the same case.
#![allow(dead_code)]

use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};

pub const RHO: f64 = 1000.0;
pub const MU: f64 = 1.004e-3;
pub const D: f64 = 1.0e-3;
pub const N: f64 = 0.437;
pub const P_KB: f64 = 200.0;

/// β of SPEC §1.4, Ergun branch (n <= 0.8), kg/(m³ s).
pub fn beta(n: f64, slip: f64) -> f64 {
    let re = RHO * n * D * slip / MU;
    MU * (1.0 - n) / (D * D * n) * (150.0 * (1.0 - n) + 1.75 * re)
}

pub fn case(rhie_chow: bool, p_kb: f64) -> (FluidSection, MeshSection, CfdSection) {
    let text = format!(
        r#"
        [fluid]
        density = {RHO}
        viscosity = {MU}
        [mesh]
        cells = [12, 1, 6]
        lengths = [0.060, 0.001, 0.028]
        [cfd]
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
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        [[cfd.patches.zmax.parts]]
        name = "kb"
        from = [0.0, 0.0, 0.028]
        to = [0.030, 0.001, 0.028]
        p = {{ type = "fixed_value", value = {p_kb} }}
        [[cfd.patches.zmax.parts]]
        name = "hl"
        from = [0.030, 0.0, 0.028]
        to = [0.060, 0.001, 0.028]
        [[cfd.baffles]]
        axis = "x"
        position = 0.030
        from = [0.0, 0.0, 0.014]
        to = [0.060, 0.001, 0.028]
        "#
    );
    #[derive(serde::Deserialize)]
    struct Case {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let c: Case = toml::from_str(&text).expect("case parses");
    c.cfd.validate(&c.mesh).expect("valid case");
    (c.fluid, c.mesh, c.cfd)
}
