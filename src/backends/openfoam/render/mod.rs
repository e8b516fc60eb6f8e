//! Rendering of an OpenFOAM case folder for `porousIcoFoam` from the `box` template family
//! (`openfoam_case_templates/box`, embedded at compile time; placeholders are documented in
//! `openfoam_case_templates/README.md`).
//!
//! [`FoamCase`] describes a structured box mesh (the project's [`CellLayout`]), the fluid, the
//! numerics of SPEC §2.3, the boundary condition of each box side, named parts of sides
//! ([`FoamPart`]), internal no-flow baffles ([`FoamBaffle`]) and the initial fields;
//! [`render_box_case`] writes the folder. Units are SI with the pressure in Pa; the rendered
//! files hold the kinematic pressure p/ρ_f that the solver uses.
//!
//! Parts and baffles are made after `blockMesh` by OpenFOAM's own mesh utilities, from the
//! dictionaries of [`mesh_edit_dicts`] (`system/topoSetDict`, `system/createPatchDict`,
//! `system/createBafflesDict`; run by `super::mesh_edit`): `topoSet` selects exactly the
//! faces that `cfd::faces` gives each part and baffle ([`FoamCase::face_selection`], the rule
//! of the native solver's boundary too), by boxes around rectangles of their centres,
//! `createPatch` moves the faces of each part into a patch of its own, and
//! `createBaffles` turns the faces of each baffle into two wall patches
//! `<name>_master` / `<name>_slave` (U = 0, ∂p/∂n = 0: no flow, SPEC §2.6). Neither changes
//! the cell order. The boundary entries of those patches are in the `@@<F>_EXTRA_PATCHES@@`
//! placeholders of the `0/` files.
//!
//! Files: `case.rs` (the [`FoamCase`] types), `sections.rs` (from the case-file sections),
//! `validate.rs`, `parts.rs` (the faces of parts and baffles, the patches after the mesh
//! edit), `fields.rs` (values and boundary entries in OpenFOAM syntax), `values.rs` (the
//! placeholder values), `template.rs` (the embedded template and its rendering) and
//! `mesh_edit_dicts.rs`.
//!
//! To add an option: add the placeholder to the template files, a field to [`FoamCase`], and
//! its value in [`box_values`]; the renderer rejects any placeholder left unreplaced.

mod case;
mod fields;
#[cfg(test)]
mod fixtures;
mod mesh_edit_dicts;
mod parts;
mod sections;
mod template;
mod validate;
mod values;

use std::path::PathBuf;

use thiserror::Error;

pub use case::{
    ArtificialViscosity, ArtificialViscosityScale, CellValues, Convection, DragTreatment,
    FoamBaffle, FoamCase, FoamInitial, FoamNumerics, FoamPart, FoamPatch, PressureBc,
    PressureVelocityCoupling, VelocityBc, WriteControl,
};
pub use fields::{foam_scalar, foam_vector, scalar_field, vector_field};
pub use mesh_edit_dicts::mesh_edit_dicts;
pub use parts::baffle_patch;
pub use template::{render_box_case, render_box_fields, render_template, BOX_TEMPLATE};
pub use values::box_values;

/// A case that cannot be rendered.
#[derive(Debug, Error)]
pub enum RenderError {
    #[error("invalid OpenFOAM case: {0}")]
    Invalid(String),
    #[error("placeholder @@{name}@@ left unreplaced in {file}")]
    Unreplaced { file: String, name: String },
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}
