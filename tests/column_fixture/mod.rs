//! The 1D column of SPEC §4.3 shared by the fluid tests: 52 cells of 2 mm over a
//! 1 mm × 1 mm cross-section (one particle-free cell at each end), empty sides, a
//! superficial inlet at the bottom and p = 0 at the top, and the test-side drag law of
//! SPEC §1.4 (written here independently of `yadefoam::coupling`).
#![allow(dead_code)]

use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};

/// Fluid density [kg/m³].
pub const RHO: f64 = 1000.0;
/// Dynamic viscosity [Pa s].
pub const MU: f64 = 0.984e-3;
/// Particle diameter [m].
pub const D: f64 = 1.0e-3;
/// Cell porosity of the packed column, 1 − π/6 rounded as in SPEC §1.1.
pub const N_PACKED: f64 = 0.4764;
/// Cells along z.
pub const NZ: usize = 52;

/// β of SPEC §1.4 [kg/(m³ s)]: Ergun for n <= 0.8 (Eq. 3.4 / 6.4), Wen–Yu above
/// (Eq. 3.5 / 6.5, C_d·Re of Eq. 3.7 / 6.7), Re = ρ n d |slip| / μ (Eq. 3.6 / 6.6).
pub fn beta(n: f64, slip: f64) -> f64 {
    let re = RHO * n * D * slip / MU;
    if n <= 0.8 {
        MU * (1.0 - n) / (D * D * n) * (150.0 * (1.0 - n) + 1.75 * re)
    } else {
        let cd_re = if re <= 1000.0 {
            24.0 * (1.0 + 0.15 * re.powf(0.687))
        } else {
            0.43 * re
        };
        0.75 * cd_re * MU * (1.0 - n) / (D * D) * n.powf(-2.7)
    }
}

/// `[fluid]`, `[mesh]` and `[cfd]` of the column with inlet velocity `us` [m/s]; `cfd_keys`
/// are further `[cfd]` lines (e.g. `rhie_chow = true`), `tables` further `[cfd.*]` tables.
/// Linear solvers to 1e-12.
pub fn column_sections(
    us: f64,
    cfd_keys: &str,
    tables: &str,
) -> (FluidSection, MeshSection, CfdSection) {
    let text = format!(
        r#"
        [fluid]
        density = {RHO}
        viscosity = {MU}
        [mesh]
        origin = [0.0, 0.0, -0.002]
        cells = [1, 1, {NZ}]
        lengths = [0.001, 0.001, 0.104]
        [cfd]
        {cfd_keys}
        {tables}
        [cfd.solvers.p]
        tolerance = 1e-12
        [cfd.solvers.u]
        tolerance = 1e-12
        [cfd.patches.xmin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.xmax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.zmin]
        u = {{ type = "superficial_inlet", value = [0.0, 0.0, {us}] }}
        p = {{ type = "zero_gradient" }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#
    );
    #[derive(serde::Deserialize)]
    struct Doc {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let d: Doc = toml::from_str(&text).expect("column sections parse");
    (d.fluid, d.mesh, d.cfd)
}
