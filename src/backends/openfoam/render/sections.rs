//! The [`FoamCase`] of the fluid sections of a case file (`[fluid]`, `[mesh]`, `[cfd]`).

use nalgebra::Vector3;

use super::{
    ArtificialViscosity, FoamBaffle, FoamCase, FoamInitial, FoamNumerics, FoamPart, FoamPatch,
    PressureBc, RenderError, VelocityBc, WriteControl,
};
use crate::backends::CellLayout;
use crate::case::fluid::{self, ArtificialViscosityKind, CfdSection, FluidSection, MeshSection};
use crate::cfd::BoxFace;

impl FoamCase {
    /// The OpenFOAM case of the fluid sections of a case file (`[fluid]`, `[mesh]`, `[cfd]`,
    /// validated by `crate::case`), starting from `initial`. Sides without a table are walls;
    /// `parts` become patches of their own, `cfd.baffles[k]` the wall pair `baffle<k>_master`
    /// / `baffle<k>_slave`.
    pub fn from_sections(
        fluid: &FluidSection,
        mesh: &MeshSection,
        cfd: &CfdSection,
        dt: f64,
        end_time: f64,
        write: WriteControl,
        initial: FoamInitial,
    ) -> Result<FoamCase, RenderError> {
        if mesh.origin.len() != 3 || mesh.cells.len() != 3 || mesh.lengths.len() != 3 {
            return Err(RenderError::Invalid(
                "mesh.origin, mesh.cells and mesh.lengths need 3 entries".into(),
            ));
        }
        let artificial_viscosity = match cfd.artificial_viscosity.kind {
            ArtificialViscosityKind::None => ArtificialViscosity::None,
            ArtificialViscosityKind::ImplicitLaplacian => ArtificialViscosity::ImplicitLaplacian {
                c: cfd.artificial_viscosity.c,
                scale: cfd.artificial_viscosity.scale,
            },
            ArtificialViscosityKind::Explicit => ArtificialViscosity::Explicit {
                l_squared: cfd.artificial_viscosity.l_squared(),
            },
        };
        let vec3 = |v: &[f64]| Vector3::new(v[0], v[1], v[2]);
        let u_bc = |u: &fluid::VelocityBc| match u {
            fluid::VelocityBc::FixedValue { value } if value.iter().all(|v| *v == 0.0) => {
                VelocityBc::Wall
            }
            fluid::VelocityBc::FixedValue { value } => VelocityBc::FixedValue(vec3(value)),
            fluid::VelocityBc::SuperficialInlet { value } => {
                VelocityBc::SuperficialInlet(vec3(value))
            }
            fluid::VelocityBc::ZeroGradient => VelocityBc::ZeroGradient,
            fluid::VelocityBc::Slip => VelocityBc::Slip,
            fluid::VelocityBc::Empty => VelocityBc::Empty,
        };
        let p_bc = |p: &fluid::PressureBc| match p {
            fluid::PressureBc::FixedValue { value } => PressureBc::FixedValue(*value),
            fluid::PressureBc::ZeroGradient => PressureBc::ZeroGradient,
            fluid::PressureBc::Empty => PressureBc::Empty,
        };
        let box3 = |v: &[f64]| {
            if v.len() == 3 {
                Ok(vec3(v))
            } else {
                Err(RenderError::Invalid(format!(
                    "a part or baffle box corner has {} entries, needs 3",
                    v.len()
                )))
            }
        };
        let mut patches = [FoamPatch::WALL; 6];
        let mut parts = Vec::new();
        for (side, patch) in BoxFace::ALL.into_iter().zip(patches.iter_mut()) {
            let Some(p) = cfd.patches.get(side) else {
                continue;
            };
            *patch = FoamPatch {
                u: u_bc(&p.u),
                p: p_bc(&p.p),
            };
            for part in &p.parts {
                parts.push(FoamPart {
                    name: part.name.clone(),
                    side,
                    from: box3(&part.from)?,
                    to: box3(&part.to)?,
                    bc: FoamPatch {
                        u: part.u.as_ref().map_or(patch.u, u_bc),
                        p: part.p.as_ref().map_or(patch.p, p_bc),
                    },
                });
            }
        }
        let baffles = cfd
            .baffles
            .iter()
            .enumerate()
            .map(|(k, b)| {
                Ok(FoamBaffle {
                    name: format!("baffle{k}"),
                    axis: b.axis.index(),
                    position: b.position,
                    from: box3(&b.from)?,
                    to: box3(&b.to)?,
                })
            })
            .collect::<Result<Vec<_>, RenderError>>()?;
        let dims = [mesh.cells[0], mesh.cells[1], mesh.cells[2]];
        let case = FoamCase {
            layout: CellLayout {
                origin: vec3(&mesh.origin),
                spacing: Vector3::new(
                    mesh.lengths[0] / dims[0].max(1) as f64,
                    mesh.lengths[1] / dims[1].max(1) as f64,
                    mesh.lengths[2] / dims[2].max(1) as f64,
                ),
                dims,
            },
            density: fluid.density,
            viscosity: fluid.viscosity,
            numerics: FoamNumerics {
                n_correctors: cfd.n_correctors,
                momentum_predictor: cfd.momentum_predictor,
                convection: cfd.convection,
                drag_treatment: cfd.drag_treatment,
                ddt_corr: cfd.rhie_chow,
                coupling: cfd.pressure_velocity_coupling,
                artificial_viscosity,
                solvers: cfd.solvers.clone(),
            },
            dt,
            end_time,
            write,
            patches,
            parts,
            baffles,
            initial,
            log_interval: 1,
            spin_wait: 0.0,
            procs: 1,
            max_velocity: cfd.max_velocity,
            inlet_schedule: cfd.inlet_schedule.clone(),
        };
        case.validate()?;
        Ok(case)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::openfoam::render::fixtures::{sections, COLUMN};
    use crate::backends::openfoam::render::{box_values, foam_scalar, Convection};
    use crate::case::fluid::Preconditioner;

    #[test]
    fn column_sections_map_to_a_foam_case() {
        let (f, m, mut c) = sections(COLUMN);
        c.rhie_chow = true;
        c.convection = Convection::Linear;
        c.solvers.p.tolerance = 1e-9;
        c.solvers.p.preconditioner = Preconditioner::Jacobi;
        let case = FoamCase::from_sections(
            &f,
            &m,
            &c,
            1e-5,
            0.1,
            WriteControl::RunTime(0.01),
            FoamInitial::default(),
        )
        .unwrap();
        assert_eq!(case.layout.dims, [1, 1, 52]);
        assert!((case.layout.spacing.z - 0.002).abs() < 1e-15);
        assert_eq!(case.patches[0], FoamPatch::EMPTY);
        assert_eq!(
            case.patches[4].u,
            VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, 0.005))
        );
        assert_eq!(case.patches[4].p, PressureBc::ZeroGradient);
        assert_eq!(case.patches[5].p, PressureBc::FixedValue(0.0));
        assert!(case.numerics.ddt_corr);
        let v = box_values(&case).unwrap();
        assert_eq!(v["DIV_SCHEME"], "linear");
        assert_eq!(v["DDT_CORR"], "yes");
        assert_eq!(v["PV_COUPLING"], "faceFlux");
        assert_eq!(v["SUPERFICIAL_INLETS"], "zmin (0e0 0e0 5e-3);");
        assert_eq!(v["P_PRECONDITIONER"], "diagonal");
        assert_eq!(v["P_TOLERANCE"], "1e-9");
        assert_eq!(v["U_PRECONDITIONER"], "DILU");
    }

    #[test]
    fn unlisted_sides_are_walls_and_explicit_viscosity_maps() {
        let (f, m, mut c) = sections(COLUMN);
        c.patches.ymax = None;
        c.patches.ymin = None;
        let build = |c: &CfdSection| {
            FoamCase::from_sections(
                &f,
                &m,
                c,
                1e-5,
                0.1,
                WriteControl::TimeStep(10),
                FoamInitial::default(),
            )
        };
        // A wall needs no minimum cell count across it.
        let case = build(&c).unwrap();
        assert_eq!(case.patches[2], FoamPatch::WALL);
        assert!(!case.needs_mesh_edit());
        // Explicit Stone–Norman form: l2 = 0.0022 read as a length gives l² = 4.84e-6 m².
        c.artificial_viscosity.kind = ArtificialViscosityKind::Explicit;
        let case = build(&c).unwrap();
        let ArtificialViscosity::Explicit { l_squared } = case.numerics.artificial_viscosity else {
            panic!("{:?}", case.numerics.artificial_viscosity);
        };
        assert!((l_squared - 0.0022f64 * 0.0022).abs() < 1e-20);
        let v = box_values(&case).unwrap();
        assert_eq!(v["ART_VISC_TYPE"], "explicit");
        assert_eq!(v["ART_VISC_C"], foam_scalar(l_squared));
        c.artificial_viscosity.l2_meaning = fluid::L2Meaning::LengthSquared;
        let case = build(&c).unwrap();
        assert_eq!(
            case.numerics.artificial_viscosity,
            ArtificialViscosity::Explicit { l_squared: 0.0022 }
        );
    }
}
