//! Case files: schema, defaults, validation and `--set` overrides.
//!
//! A case is a TOML file (`reference/<case>/case.toml`). Loading is
//! text → `toml::Value` → `--set` overrides applied to the tree → typed [`Case`]
//! (unknown keys and wrong types rejected with their key path) → section validation.
//! Each section has its own module with a `validate`/`resolve` function returning a
//! [`CaseError`] that names the key. To add a section, add a module and a field here.

pub mod coupled;
pub mod dem;
pub mod overrides;

/// The fluid sections `[fluid]`, `[mesh]`, `[cfd]`: their schema lives with the solver
/// that reads them ([`crate::cfd::config`]).
pub use crate::cfd::config as fluid;
/// Case-file errors (the crate's leaf error module, re-exported under the case).
pub use crate::error;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use crate::error::CaseError;

use crate::dem::setup::DemSetup;

/// What a case is: selects its results and its verification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseKind {
    /// SPEC §4.1: one sphere falling onto a fixed wall.
    FreeFall,
    /// SPEC §4.2: two stacked spheres between two walls.
    TwoParticle,
    /// Any DEM-only scene.
    Dem,
    /// SPEC §4.3 (a): 1D upward seepage through a particle column.
    UpwardSeepage,
    /// SPEC §4.3 (b): 1D consolidation of a particle column under a surcharge.
    Consolidation,
}

impl CaseKind {
    /// Whether the case couples a fluid to the particles.
    pub fn is_coupled(self) -> bool {
        matches!(self, CaseKind::UpwardSeepage | CaseKind::Consolidation)
    }
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// DEM steps between two rows of `trajectory.csv`.
    #[serde(default = "one")]
    pub interval: u64,
}

fn one() -> u64 {
    1
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection { interval: 1 }
    }
}

/// A whole case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name (default: the name of the folder holding case.toml).
    #[serde(default)]
    pub name: String,
    pub kind: CaseKind,
    #[serde(default)]
    pub description: String,
    pub dem: dem::DemSection,
    #[serde(default)]
    pub output: OutputSection,
    /// Pore fluid (coupled cases).
    pub fluid: Option<fluid::FluidSection>,
    /// Fluid mesh (coupled cases).
    pub mesh: Option<fluid::MeshSection>,
    /// Fluid numerics and boundary conditions (coupled cases).
    pub cfd: Option<fluid::CfdSection>,
    /// Exchange models and schedule (coupled cases).
    pub coupling: Option<coupled::CouplingSection>,
    /// Preparation: settling to the hydrostatic state (coupled cases).
    pub settle: Option<coupled::SettleSection>,
    /// Upward-seepage loading.
    pub inlet: Option<coupled::InletSection>,
    /// Surcharge loading.
    pub surcharge: Option<coupled::SurchargeSection>,
    /// Loading stage and its outputs (coupled cases).
    pub run: Option<coupled::RunSection>,
}

/// The resolved coupled part of a case.
#[derive(Debug, Clone)]
pub struct CoupledCase {
    pub fluid: fluid::FluidSection,
    pub mesh: fluid::MeshSection,
    pub cfd: fluid::CfdSection,
    pub coupling: coupled::CouplingSection,
    pub settle: coupled::SettleSection,
    pub inlet: Option<coupled::InletSection>,
    pub surcharge: Option<coupled::SurchargeSection>,
    pub run: coupled::RunSection,
    /// Height of the bottom of the particle column (lowest sphere bottom) [m]: the origin
    /// of the z of every profile output.
    pub column_base: f64,
}

impl CoupledCase {
    /// The surcharge force magnitude F = P0·A [N], along gravity on the top particle.
    pub fn surcharge_force(&self) -> Option<f64> {
        self.surcharge.as_ref().map(|s| {
            s.pressure
                * s.area
                    .unwrap_or(self.mesh.lengths[0] * self.mesh.lengths[1])
        })
    }

    /// The fluid numerics of a stage: while settling the inlet (if any) is closed (wall);
    /// during loading it carries the superficial velocity along its inward normal.
    pub fn cfd_for_stage(&self, loading: bool) -> fluid::CfdSection {
        let mut cfd = self.cfd.clone();
        if let Some(inlet) = &self.inlet {
            let side = fluid::BOX_FACE_NAMES
                .iter()
                .position(|n| *n == inlet.patch)
                .expect("validated patch name");
            let axis = side / 2;
            let sign = if side % 2 == 0 { 1.0 } else { -1.0 };
            let mut value = vec![0.0; 3];
            value[axis] = sign * inlet.superficial_velocity;
            let u = if loading {
                fluid::VelocityBc::SuperficialInlet { value }
            } else {
                fluid::VelocityBc::wall()
            };
            let patch = fluid::Patch {
                u,
                p: fluid::PressureBc::ZeroGradient,
                parts: Vec::new(),
            };
            let slot = match side {
                0 => &mut cfd.patches.xmin,
                1 => &mut cfd.patches.xmax,
                2 => &mut cfd.patches.ymin,
                3 => &mut cfd.patches.ymax,
                4 => &mut cfd.patches.zmin,
                _ => &mut cfd.patches.zmax,
            };
            *slot = Some(patch);
        }
        cfd
    }
}

/// A loaded, validated case.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    pub case: Case,
    /// The file it came from.
    pub path: PathBuf,
    /// The resolved DEM scene.
    pub dem: DemSetup,
    /// The resolved fluid side, for coupled cases.
    pub coupled: Option<CoupledCase>,
}

impl Case {
    /// Read, override and validate `path`.
    pub fn load(path: &Path, sets: &[String]) -> Result<LoadedCase, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            CaseError::invalid("(file)", format!("cannot read the case file: {e}")).in_file(path)
        })?;
        Case::from_str(&text, path, sets)
    }

    /// Parse `text` (as if read from `path`), apply `--set` overrides and validate.
    pub fn from_str(text: &str, path: &Path, sets: &[String]) -> Result<LoadedCase, CaseError> {
        let mut value: toml::Value = toml::from_str(text).map_err(|e| {
            CaseError::invalid(
                "(syntax)",
                format!(
                    "not valid TOML: {}",
                    e.to_string().trim_end().replace('\n', "\n    ")
                ),
            )
            .in_file(path)
        })?;
        for s in sets {
            overrides::apply(&mut value, s).map_err(|e| e.in_file(path))?;
        }
        let mut case: Case = serde_path_to_error::deserialize(value).map_err(|e| {
            let key = e.path().to_string();
            CaseError::invalid(
                if key == "." {
                    "(top level)".into()
                } else {
                    key
                },
                // The deserializer appends "in `path`"; the key is already named.
                e.into_inner()
                    .to_string()
                    .lines()
                    .next()
                    .unwrap_or_default()
                    .to_string(),
            )
            .in_file(path)
        })?;
        if case.name.is_empty() {
            case.name = path
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into());
        }
        if case.output.interval == 0 {
            return Err(
                CaseError::invalid("output.interval", "must be >= 1 (DEM steps)").in_file(path),
            );
        }
        let dem = case.dem.resolve().map_err(|e| e.in_file(path))?;
        let coupled = resolve_coupled(&case, &dem).map_err(|e| e.in_file(path))?;
        Ok(LoadedCase {
            case,
            path: path.to_path_buf(),
            dem,
            coupled,
        })
    }
}

fn missing(key: &str, kind: CaseKind) -> CaseError {
    CaseError::invalid(
        key,
        format!("section required by kind = {kind:?} (a coupled case)"),
    )
}

/// Validate and resolve the coupled sections.
fn resolve_coupled(case: &Case, dem: &DemSetup) -> Result<Option<CoupledCase>, CaseError> {
    let kind = case.kind;
    if !kind.is_coupled() && case.dem.duration.is_none() {
        return Err(CaseError::invalid(
            "dem.duration",
            "required for a DEM-only case (simulated time, s)",
        ));
    }
    if !kind.is_coupled() {
        for (present, key) in [
            (case.fluid.is_some(), "fluid"),
            (case.mesh.is_some(), "mesh"),
            (case.cfd.is_some(), "cfd"),
            (case.coupling.is_some(), "coupling"),
            (case.inlet.is_some(), "inlet"),
            (case.surcharge.is_some(), "surcharge"),
        ] {
            if present {
                return Err(CaseError::invalid(
                    key,
                    format!(
                        "a {kind:?} case has no fluid; remove this section or use a coupled kind"
                    ),
                ));
            }
        }
        return Ok(None);
    }
    let fluid = case.fluid.clone().ok_or_else(|| missing("fluid", kind))?;
    let mesh = case.mesh.clone().ok_or_else(|| missing("mesh", kind))?;
    let cfd = case.cfd.clone().unwrap_or_default();
    let coupling = case.coupling.clone().unwrap_or_default();
    let settle = case.settle.clone().unwrap_or_default();
    let run = case.run.clone().ok_or_else(|| missing("run", kind))?;
    fluid.validate()?;
    mesh.validate()?;
    cfd.validate(&mesh)?;
    coupling.validate()?;
    settle.validate()?;
    run.validate()?;
    if let Some(i) = &case.inlet {
        i.validate()?;
    }
    if let Some(s) = &case.surcharge {
        s.validate()?;
    }
    match kind {
        CaseKind::UpwardSeepage if case.inlet.is_none() => return Err(missing("inlet", kind)),
        CaseKind::Consolidation if case.surcharge.is_none() => {
            return Err(missing("surcharge", kind))
        }
        _ => {}
    }
    let column_base = dem
        .particles
        .iter()
        .map(|p| p.position.z - p.radius)
        .fold(f64::INFINITY, f64::min);
    let cc = CoupledCase {
        fluid,
        mesh,
        cfd,
        coupling,
        settle,
        inlet: case.inlet.clone(),
        surcharge: case.surcharge.clone(),
        run,
        column_base,
    };
    // Both stage variants must be valid meshes/BCs.
    cc.cfd_for_stage(true).validate(&cc.mesh)?;
    cc.cfd_for_stage(false).validate(&cc.mesh)?;
    Ok(Some(cc))
}
