//! Case-file sections the unit tests of the fluid side share (here and in the OpenFOAM
//! backend): the 1D column of SPEC §4.3, and a parser for others.

use super::config::{CfdSection, FluidSection, MeshSection};

/// The 1D column of SPEC §4.3: 52 cells along z, empty x and y sides, a superficial inlet at
/// the bottom and a drained top.
pub(crate) const COLUMN: &str = r#"
    [fluid]
    density = 1000.0
    viscosity = 0.984e-3
    [mesh]
    origin = [0.0, 0.0, -0.002]
    cells = [1, 1, 52]
    lengths = [0.001, 0.001, 0.104]
    [cfd]
    n_correctors = 2
    [cfd.patches.xmin]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.xmax]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.ymin]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.ymax]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.zmin]
    u = { type = "superficial_inlet", value = [0.0, 0.0, 0.005] }
    [cfd.patches.zmax]
    u = { type = "zero_gradient" }
    p = { type = "fixed_value", value = 0.0 }
"#;

/// The `[fluid]`, `[mesh]` and `[cfd]` sections of `text`.
pub(crate) fn sections(text: &str) -> (FluidSection, MeshSection, CfdSection) {
    #[derive(serde::Deserialize)]
    struct Doc {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let d: Doc = toml::from_str(text).unwrap();
    (d.fluid, d.mesh, d.cfd)
}
