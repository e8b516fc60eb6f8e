//! Case files: schema, defaults, validation and `--set` overrides.
//!
//! A case is a TOML file (`reference/<case>/case.toml`). Loading is
//! text → `toml::Value` → `--set` overrides applied to the tree → typed [`Case`]
//! (unknown keys and wrong types rejected with their key path) → section validation.
//! Each section has its own module with a `validate`/`resolve` function returning a
//! [`CaseError`] that names the key. To add a section, add a module and a field here.
//!
//! There is no case kind: a case with a `[fluid]` is coupled, one without is DEM-only;
//! what a run measures is the list of observers of `[observe.<name>]` ([`observe`]); its
//! stages are `[settle]` (optional for a DEM-only case, always run for a coupled one) and
//! `[run]`.

pub mod coupled;
pub mod dem;
pub mod head;
pub mod limits;
pub mod memory;
pub mod observe;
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

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// DEM steps a DEM-only run advances between two observations (rows of
    /// `trajectory.csv`, ...); a coupled run observes every fluid step.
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
    #[serde(default)]
    pub description: String,
    pub dem: dem::DemSection,
    #[serde(default)]
    pub output: OutputSection,
    /// Pore fluid: its presence makes the case coupled.
    pub fluid: Option<fluid::FluidSection>,
    /// Fluid mesh (coupled cases).
    pub mesh: Option<fluid::MeshSection>,
    /// Fluid numerics and boundary conditions (coupled cases).
    pub cfd: Option<fluid::CfdSection>,
    /// Exchange models and schedule (coupled cases).
    pub coupling: Option<coupled::CouplingSection>,
    /// Preparation: settling to the hydrostatic state (coupled cases; defaults apply when
    /// absent) or to rest (DEM-only cases, only when present).
    pub settle: Option<coupled::SettleSection>,
    /// Upward-seepage loading: a superficial inlet switched on for the run stage.
    pub inlet: Option<coupled::InletSection>,
    /// Surcharge loading: a force on the top particle during the run stage.
    pub surcharge: Option<coupled::SurchargeSection>,
    /// A schedule of heads on a boundary part, held level by level in the run stage.
    pub head: Option<head::HeadSection>,
    /// The main stage.
    pub run: coupled::RunSection,
    /// What the run measures and writes ([`observe`]); [`observe::default_observers`] when
    /// the file has no `[observe]` table.
    #[serde(default)]
    pub observe: std::collections::BTreeMap<String, observe::ObserverSpec>,
}

/// The resolved coupled part of a case.
#[derive(Debug, Clone)]
pub struct CoupledCase {
    pub fluid: fluid::FluidSection,
    pub mesh: fluid::MeshSection,
    pub cfd: fluid::CfdSection,
    pub coupling: coupled::CouplingSection,
    pub inlet: Option<coupled::InletSection>,
    pub surcharge: Option<coupled::SurchargeSection>,
    pub head: Option<head::HeadSection>,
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
            let face = fluid::BoxFace::from_name(&inlet.patch).expect("validated patch name");
            // Inflow: along the inward normal.
            let mut value = vec![0.0; 3];
            value[face.axis()] = -face.sign() * inlet.velocity_at(0.0);
            let u = if loading {
                cfd.inlet_schedule = inlet.schedule();
                fluid::VelocityBc::SuperficialInlet { value }
            } else {
                fluid::VelocityBc::wall()
            };
            let patch = fluid::Patch {
                u,
                p: fluid::PressureBc::ZeroGradient,
                parts: Vec::new(),
            };
            *cfd.patches.get_mut(face) = Some(patch);
        }
        cfd
    }

    /// The fluid numerics of `stage`, at `level` of the head schedule if given.
    pub fn cfd_for(
        &self,
        stage: observe::StageName,
        level: Option<head::HeadLevel>,
    ) -> fluid::CfdSection {
        match (stage, level) {
            (observe::StageName::Run, Some(l)) => self.cfd_for_level(l),
            (s, _) => self.cfd_for_stage(s == observe::StageName::Run),
        }
    }

    /// The fluid numerics of a level of the head schedule (the run stage's, with the
    /// level's pressure on the head part).
    pub fn cfd_for_level(&self, level: head::HeadLevel) -> fluid::CfdSection {
        let mut cfd = self.cfd_for_stage(true);
        if let Some(h) = &self.head {
            h.apply(&mut cfd, level);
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
    /// The settling stage, if the run has one.
    pub settle: Option<coupled::Settling>,
    /// The limits and time scales of a coupled case (checked when loading).
    pub limits: Option<limits::CoupledLimits>,
    /// The observers (declared, or the defaults), by name.
    pub observers: std::collections::BTreeMap<String, observe::ObserverSpec>,
    /// Height of the base of the particle bed (lowest sphere bottom of the initial scene,
    /// along the vertical) [m]: the origin of the heights of every profile output.
    pub bed_base: f64,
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
        if value.get("kind").is_some() {
            return Err(CaseError::invalid(
                "kind",
                "case kinds are gone: a case with a [fluid] table is coupled, one without is \
                 DEM-only, and what a run measures is declared in [observe.<name>] tables \
                 (README, \"Observers\"); remove `kind`",
            )
            .in_file(path));
        }
        // A case that declares no observer gets the defaults, as if written in the file, so
        // that `--set observe.<name>.<key>` reaches them.
        if let Some(root) = value.as_table_mut() {
            if !root.contains_key("observe") {
                let coupled = root.contains_key("fluid");
                let defaults = toml::Value::try_from(observe::default_observers(coupled))
                    .expect("the default observers serialise");
                root.insert("observe".into(), defaults);
            }
        }
        // Every coupled case reports its bed (`observe::bed`): a `bed` observer unless the
        // file declares one of that kind (or a table of that name).
        if let Some(root) = value.as_table_mut() {
            if root.contains_key("fluid") {
                if let Some(obs) = root.get_mut("observe").and_then(|o| o.as_table_mut()) {
                    let declared = obs.iter().any(|(name, t)| {
                        name == "bed" || t.get("kind").and_then(|k| k.as_str()) == Some("bed")
                    });
                    if !declared {
                        obs.insert("bed".into(), toml::Value::Table(Default::default()));
                    }
                }
            }
        }
        for s in sets {
            overrides::apply(&mut value, s).map_err(|e| e.in_file(path))?;
        }
        reject_non_finite("", &value).map_err(|e| e.in_file(path))?;
        observe::name_kinds(&mut value).map_err(|e| e.in_file(path))?;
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
            // The folder's name, made a valid run-folder name.
            let folder = path
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            case.name = sanitize_name(&folder);
        } else {
            check_name(&case.name).map_err(|e| e.in_file(path))?;
        }
        if case.output.interval == 0 {
            return Err(
                CaseError::invalid("output.interval", "must be >= 1 (DEM steps)").in_file(path),
            );
        }
        let dem = case.dem.resolve().map_err(|e| e.in_file(path))?;
        let coupled = resolve_coupled(&case).map_err(|e| e.in_file(path))?;
        // Before anything sized by the mesh is built (the limits below sample the bed).
        memory::check(
            memory::MemoryEstimate::of(&dem, coupled.as_ref()),
            memory::available(),
        )
        .map_err(|e| e.in_file(path))?;
        case.run.validate().map_err(|e| e.in_file(path))?;
        for (i, name) in case.run.remove_walls.iter().enumerate() {
            let named: Vec<&str> = dem.walls.iter().filter_map(|w| w.name.as_deref()).collect();
            let Some(k) = dem
                .walls
                .iter()
                .position(|w| w.name.as_deref() == Some(name))
            else {
                return Err(CaseError::invalid(
                    format!("run.remove_walls[{i}]"),
                    format!(
                        "no wall is named `{name}` (named walls: {})",
                        if named.is_empty() {
                            "none".to_string()
                        } else {
                            named.join(", ")
                        }
                    ),
                )
                .in_file(path));
            };
            if let crate::dem::setup::WallShape::Spheres { .. } = dem.walls[k].shape {
                return Err(CaseError::invalid(
                    format!("run.remove_walls[{i}]"),
                    format!(
                        "`{name}` is a wall of fixed spheres (particles): it cannot be removed"
                    ),
                )
                .in_file(path));
            }
        }
        let settle = match (&case.settle, coupled.is_some()) {
            (Some(s), _) => Some(s.clone()),
            (None, true) => Some(coupled::SettleSection::default()),
            (None, false) => None,
        };
        if let Some(s) = &settle {
            s.validate().map_err(|e| e.in_file(path))?;
        }
        if let Some(cc) = &coupled {
            particles_in_mesh(&dem, &cc.mesh).map_err(|e| e.in_file(path))?;
        }
        let limits = match &coupled {
            Some(cc) => Some(
                limits::check(&dem, cc, dem::Derived::of(&dem).kn_particle_particle)
                    .map_err(|e| e.in_file(path))?,
            ),
            None => None,
        };
        let settle = settle.map(|s| s.resolve(limits.as_ref()));
        let observers = case.observe.clone();
        for (name, o) in &observers {
            o.validate(
                &format!("observe.{name}"),
                coupled.is_some(),
                dem.particles.len(),
            )
            .map_err(|e| e.in_file(path))?;
            if let (observe::ObserverSpec::Discharge(d), Some(c)) = (o, &coupled) {
                let a = d.axis.index();
                let (lo, hi) = (c.mesh.origin[a], c.mesh.origin[a] + c.mesh.lengths[a]);
                if !(d.at >= lo && d.at <= hi) {
                    return Err(CaseError::out_of_range(
                        format!("observe.{name}.at"),
                        d.at,
                        &format!("[{lo}, {hi}] (the mesh along the plane's axis)"),
                    )
                    .in_file(path));
                }
            }
            if let (observe::ObserverSpec::ExitGradient(x), Some(c)) = (o, &coupled) {
                if c.cfd.patches.part(&x.outflow).is_none() {
                    return Err(CaseError::invalid(
                        format!("observe.{name}.outflow"),
                        format!(
                            "`{}` is not a part of cfd.patches (parts: {})",
                            x.outflow,
                            c.cfd.patches.part_names().join(", ")
                        ),
                    )
                    .in_file(path));
                }
                let m = &c.mesh;
                match x.cell {
                    Some(cell) => {
                        let inside = (0..3).all(|k| {
                            cell[k] >= m.origin[k] && cell[k] <= m.origin[k] + m.lengths[k]
                        });
                        if !inside {
                            return Err(CaseError::invalid(
                                format!("observe.{name}.cell"),
                                format!("{cell:?} lies outside the mesh"),
                            )
                            .in_file(path));
                        }
                    }
                    None if c.cfd.baffles.is_empty() => {
                        return Err(CaseError::invalid(
                            format!("observe.{name}.cell"),
                            "is needed when cfd.baffles is empty (the default exit cell is the \
                             one next to a baffle)",
                        )
                        .in_file(path));
                    }
                    None => {}
                }
            }
            if o.stage() == observe::StageName::Settle && settle.is_none() {
                return Err(CaseError::invalid(
                    format!("observe.{name}.stage"),
                    "watches the settling stage, and the case has no [settle]",
                )
                .in_file(path));
            }
        }
        let bed_base = dem
            .particles
            .iter()
            .map(|p| p.position.z - p.radius)
            .fold(f64::INFINITY, f64::min);
        Ok(LoadedCase {
            case,
            path: path.to_path_buf(),
            dem,
            coupled,
            settle,
            limits,
            observers,
            bed_base,
        })
    }
}

/// Every free particle of a coupled case starts inside the fluid mesh, or above its top
/// (dry grains above the fluid, against gravity): one beside or below it would feel no
/// fluid and add nothing to the porosity. At least one starts inside. Fixed spheres of a
/// wall may lie anywhere.
fn particles_in_mesh(dem: &DemSetup, mesh: &fluid::MeshSection) -> Result<(), CaseError> {
    let lo = |k: usize| mesh.origin[k];
    let hi = |k: usize| mesh.origin[k] + mesh.lengths[k];
    // Bounds for the message, without the last-digit noise of origin + length.
    let r = |x: f64| (x * 1e12).round() / 1e12;
    let g = dem.gravity;
    let up = (g.norm() > 0.0).then(|| {
        let k = g.iamax();
        (k, -g[k].signum())
    });
    let above = |p: &crate::dem::setup::ParticleInit, k: usize| {
        up.is_some_and(|(v, s)| {
            v == k && ((s > 0.0 && p.position[k] > hi(k)) || (s < 0.0 && p.position[k] < lo(k)))
        })
    };
    let inside = |p: &crate::dem::setup::ParticleInit, k: usize| {
        p.position[k] >= lo(k) && p.position[k] <= hi(k)
    };
    let bad = |p: &&crate::dem::setup::ParticleInit| {
        !p.fixed && (0..3).any(|k| !inside(p, k) && !above(p, k))
    };
    let box_text = format!(
        "[{}, {}] × [{}, {}] × [{}, {}] m",
        r(lo(0)),
        r(hi(0)),
        r(lo(1)),
        r(hi(1)),
        r(lo(2)),
        r(hi(2))
    );
    let n = dem.particles.iter().filter(bad).count();
    if let Some((i, p)) = dem.particles.iter().enumerate().find(|(_, p)| bad(p)) {
        return Err(CaseError::invalid(
            "dem.particles",
            format!(
                "{n} particle(s) start outside the fluid mesh {box_text}, beside or below it \
                 (the first: particle {i} at [{:e}, {:e}, {:e}] m): extend [mesh] or move them",
                p.position.x, p.position.y, p.position.z
            ),
        ));
    }
    let free = dem.particles.iter().filter(|p| !p.fixed).count();
    let in_mesh = dem
        .particles
        .iter()
        .filter(|p| !p.fixed && (0..3).all(|k| inside(p, k)))
        .count();
    if free > 0 && in_mesh == 0 {
        return Err(CaseError::invalid(
            "dem.particles",
            format!(
                "none of the {free} free particles starts inside the fluid mesh {box_text}: \
                 nothing would be coupled; extend [mesh] or move them"
            ),
        ));
    }
    Ok(())
}

/// Longest case name [characters].
pub const MAX_NAME_LEN: usize = 100;

/// A case name names its run folder (`runs/<name>-<timestamp>`), so it is one plain path
/// component: 1 to [`MAX_NAME_LEN`] ASCII letters, digits, `.`, `_`, `+`, `-`, not starting
/// with `.` or `-` (no `/`, `..`, whitespace or control characters can take a run out of
/// `runs/` or make a folder a shell user cannot type).
pub fn check_name(name: &str) -> Result<(), CaseError> {
    let ok_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-');
    let bad = name.chars().find(|&c| !ok_char(c));
    if name.is_empty()
        || name.len() > MAX_NAME_LEN
        || bad.is_some()
        || name.starts_with('.')
        || name.starts_with('-')
    {
        return Err(CaseError::invalid(
            "name",
            format!(
                "{name:?} is not a valid case name: 1 to {MAX_NAME_LEN} of the characters A-Z a-z 0-9 . _ + -, not starting with `.` or `-`{}",
                match bad {
                    Some(c) => format!(" (it contains {c:?})"),
                    None => String::new(),
                }
            ),
        ));
    }
    Ok(())
}

/// `folder` as a valid case name: other characters become `_`; "case" when empty.
fn sanitize_name(folder: &str) -> String {
    let mut s: String = folder
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-') {
                c
            } else {
                '_'
            }
        })
        .take(MAX_NAME_LEN)
        .collect();
    while s.starts_with('.') || s.starts_with('-') {
        s.replace_range(0..1, "_");
    }
    if s.is_empty() {
        "case".into()
    } else {
        s
    }
}

/// Every number of a case is finite: TOML (and `--set`) accept `inf` and `nan`, which no
/// key of a case means.
fn reject_non_finite(key: &str, v: &toml::Value) -> Result<(), CaseError> {
    let sub = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match v {
        toml::Value::Float(x) if !x.is_finite() => Err(CaseError::invalid(
            if key.is_empty() { "(top level)" } else { key },
            format!("is {x}: every number of a case must be finite"),
        )),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| reject_non_finite(&format!("{key}[{i}]"), x)),
        toml::Value::Table(t) => t
            .iter()
            .try_for_each(|(k, x)| reject_non_finite(&sub(k), x)),
        _ => Ok(()),
    }
}

/// Validate and resolve the coupled sections (present iff `[fluid]` is).
fn resolve_coupled(case: &Case) -> Result<Option<CoupledCase>, CaseError> {
    let Some(fluid) = case.fluid.clone() else {
        for (present, key) in [
            (case.mesh.is_some(), "mesh"),
            (case.cfd.is_some(), "cfd"),
            (case.coupling.is_some(), "coupling"),
            (case.inlet.is_some(), "inlet"),
            (case.surcharge.is_some(), "surcharge"),
            (case.head.is_some(), "head"),
        ] {
            if present {
                return Err(CaseError::invalid(
                    key,
                    "belongs to a coupled case, and this case has no [fluid]: add [fluid] or remove this section",
                ));
            }
        }
        return Ok(None);
    };
    let mesh = case.mesh.clone().ok_or_else(|| {
        CaseError::invalid("mesh", "required by a coupled case (one with [fluid])")
    })?;
    let cfd = case.cfd.clone().unwrap_or_default();
    let coupling = case.coupling.clone().unwrap_or_default();
    fluid.validate()?;
    mesh.validate()?;
    cfd.validate(&mesh)?;
    coupling.validate()?;
    if let Some(i) = &case.inlet {
        i.validate()?;
    }
    if let Some(s) = &case.surcharge {
        s.validate()?;
    }
    if let Some(h) = &case.head {
        h.validate(&cfd)?;
    }
    let cc = CoupledCase {
        fluid,
        mesh,
        cfd,
        coupling,
        inlet: case.inlet.clone(),
        surcharge: case.surcharge.clone(),
        head: case.head.clone(),
    };
    // Both stage variants must be valid meshes/BCs.
    cc.cfd_for_stage(true).validate(&cc.mesh)?;
    cc.cfd_for_stage(false).validate(&cc.mesh)?;
    Ok(Some(cc))
}
