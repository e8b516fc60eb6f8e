//! Cases the render tests share: the 1D column of SPEC §4.3 as a box case and as case-file
//! sections, and the sheet pile of SPEC §4.4.

use nalgebra::Vector3;

use super::{
    FoamCase, FoamInitial, FoamNumerics, FoamPatch, PressureBc, RenderError, VelocityBc,
    WriteControl,
};
use crate::backends::CellLayout;
use crate::case::fluid::CfdSection;

/// The 1D column of SPEC §4.3 as a box case.
pub(super) fn column() -> FoamCase {
    let mut patches = [FoamPatch::EMPTY; 6];
    patches[4] = FoamPatch {
        u: VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, 0.005)),
        p: PressureBc::ZeroGradient,
    };
    patches[5] = FoamPatch {
        u: VelocityBc::ZeroGradient,
        p: PressureBc::FixedValue(0.0),
    };
    FoamCase {
        layout: CellLayout {
            origin: Vector3::new(0.0, 0.0, -0.002),
            spacing: Vector3::new(0.001, 0.001, 0.002),
            dims: [1, 1, 52],
        },
        density: 1000.0,
        viscosity: 0.984e-3,
        numerics: FoamNumerics::default(),
        dt: 1e-5,
        end_time: 0.01,
        write: WriteControl::RunTime(0.005),
        patches,
        parts: vec![],
        baffles: vec![],
        initial: FoamInitial::default(),
        log_interval: 1,
        spin_wait: 0.0,
        procs: 1,
        max_velocity: 1e3,
        inlet_schedule: None,
    }
}

pub(super) use crate::cfd::fixtures::{sections, COLUMN};

/// The sheet pile of SPEC §4.4 (tests/cfd_sheet_pile.rs): zmax split into kb and hl,
/// the pile on the x = 30 mm faces of the top three rows.
pub(super) const SHEET_PILE: &str = r#"
    [fluid]
    density = 1000.0
    viscosity = 1.004e-3
    [mesh]
    cells = [12, 1, 6]
    lengths = [0.060, 0.001, 0.028]
    [cfd.patches.ymin]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.ymax]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.zmax]
    u = { type = "zero_gradient" }
    p = { type = "fixed_value", value = 0.0 }
    [[cfd.patches.zmax.parts]]
    name = "kb"
    from = [0.0, 0.0, 0.028]
    to = [0.030, 0.001, 0.028]
    p = { type = "fixed_value", value = 200.0 }
    [[cfd.patches.zmax.parts]]
    name = "hl"
    from = [0.030, 0.0, 0.028]
    to = [0.060, 0.001, 0.028]
    [[cfd.baffles]]
    axis = "x"
    position = 0.030
    from = [0.0, 0.0, 0.014]
    to = [0.060, 0.001, 0.028]
"#;

pub(super) fn sheet_pile(c: &CfdSection) -> Result<FoamCase, RenderError> {
    let (f, m, _) = sections(SHEET_PILE);
    FoamCase::from_sections(
        &f,
        &m,
        c,
        1e-4,
        1.0,
        WriteControl::TimeStep(100),
        FoamInitial::default(),
    )
}
