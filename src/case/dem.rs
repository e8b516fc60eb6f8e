//! The `[dem]` section of a case file: time stepping, contact model, damping, materials,
//! particles (explicit list or generators) and walls, resolved into a
//! [`DemSetup`](crate::dem::setup::DemSetup).
//!
//! To add a particle generator, add an optional field to [`ParticlesSection`] and its
//! expansion in [`DemSection::resolve`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::{check, CaseError};
use crate::dem::dynamics::integrator::BlockedDofs;
use crate::dem::geometry::broad_phase::BroadPhase;
use crate::dem::geometry::narrow_phase::{contact_sphere_sphere, contact_sphere_wall};
use crate::dem::setup::*;

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// `[dem]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemSection {
    /// DEM time step [s].
    pub dt: f64,
    /// Simulated time of a DEM-only run [s] (coupled cases use `run.duration`).
    pub duration: Option<f64>,
    /// Gravity [m/s²].
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// First leap-frog step: "yade" (half kick), "pfc", "leapfrog".
    #[serde(default)]
    pub first_step: FirstStepMode,
    /// Blocked degrees of freedom of every particle, YADE notation ("xyXYZ").
    #[serde(default)]
    pub blocked_dofs: String,
    /// Accept initial overlaps (e.g. the pre-compressed two-particle stack).
    #[serde(default)]
    pub allow_initial_overlap: bool,
    pub contact: ContactSection,
    #[serde(default)]
    pub damping: DampingSection,
    pub materials: Vec<MaterialSection>,
    pub particles: ParticlesSection,
    #[serde(default)]
    pub walls: Vec<WallSection>,
}

/// Stiffness rule name (SPEC §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessKind {
    Direct,
    MacroMicro,
    Series,
}

fn d_alpha() -> f64 {
    2.5
}
fn d_beta() -> f64 {
    2.0
}
fn d_gamma() -> f64 {
    2.65
}

/// `[dem.contact]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// "direct" (kn per contact), "macro_micro" (from E, ν), "series" (per-object kn).
    pub stiffness: StiffnessKind,
    /// Direct rule: normal stiffness of every contact [N/m].
    pub kn: Option<f64>,
    /// Direct rule: tangential stiffness [N/m] (default kn, SPEC §7).
    pub ks: Option<f64>,
    /// Direct rule: particle–wall normal stiffness [N/m] (default kn).
    pub kn_wall: Option<f64>,
    /// Direct rule: particle–wall tangential stiffness [N/m] (default ks).
    pub ks_wall: Option<f64>,
    /// Macro–micro constants α, β, γ (YADE source defaults 2.5, 2.0, 2.65; SPEC §3.2).
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    #[serde(default = "d_beta")]
    pub beta: f64,
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Friction angle particle–particle [deg].
    #[serde(default)]
    pub friction_pp_deg: f64,
    /// Friction angle particle–wall [deg].
    #[serde(default)]
    pub friction_pw_deg: f64,
}

/// Damping kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingKind {
    #[default]
    None,
    /// Normal dashpot, `ratio` = fraction of critical damping (SPEC §3.4).
    Viscous,
    /// Cundall local damping, `ratio` = α (SPEC §3.5).
    Local,
}

/// `[dem.damping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DampingSection {
    #[serde(default)]
    pub kind: DampingKind,
    /// Viscous: β_v (critical-damping ratio, 0..=10); local: α (0..1).
    #[serde(default)]
    pub ratio: f64,
    /// Viscous: mass in c_crit, "equivalent" or "particle".
    #[serde(default)]
    pub mass: DampingMass,
    /// Viscous: also damp the tangential motion.
    #[serde(default)]
    pub tangential: bool,
    /// Viscous: clamp the total normal force at zero (no tension).
    #[serde(default)]
    pub clamp_tension: bool,
    /// Local: velocity for the sign, "lagged" (v(t−Δt/2), SPEC §3.5, default) or
    /// "predicted" (v(t−Δt/2) + aΔt/2, YADE 2023).
    #[serde(default)]
    pub local_velocity: LocalDampingVelocity,
}

/// `[[dem.materials]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    pub name: String,
    /// Density [kg/m³].
    pub density: f64,
    /// Young's modulus [Pa] (macro_micro rule).
    #[serde(default)]
    pub young: f64,
    /// Poisson's ratio (macro_micro rule).
    #[serde(default)]
    pub poisson: f64,
    /// Per-object normal stiffness [N/m] (series rule).
    #[serde(default)]
    pub kn: f64,
    /// Per-object tangential stiffness [N/m] (series rule; default kn).
    pub ks: Option<f64>,
}

/// One explicitly listed particle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleEntry {
    /// Centre [m].
    pub position: [f64; 3],
    /// Radius [m].
    pub radius: f64,
    /// Initial velocity [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Material name (default: `dem.particles.material`).
    pub material: Option<String>,
    #[serde(default)]
    pub fixed: bool,
}

/// A straight chain of equal spheres (the 1D column of SPEC §4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnGenerator {
    pub count: usize,
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: [f64; 3],
    /// Direction of the chain (normalised).
    #[serde(default = "up")]
    pub direction: [f64; 3],
    /// Centre spacing [m] (default 2r: touching, no overlap).
    pub spacing: Option<f64>,
    pub material: Option<String>,
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A regular lattice of equal spheres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeGenerator {
    /// Number of spheres along x, y, z.
    pub counts: [usize; 3],
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: [f64; 3],
    /// Centre spacing along x, y, z [m].
    pub spacing: [f64; 3],
    pub material: Option<String>,
}

/// `[dem.particles]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParticlesSection {
    /// Default material of the particles.
    pub material: Option<String>,
    #[serde(default)]
    pub list: Vec<ParticleEntry>,
    pub column: Option<ColumnGenerator>,
    pub lattice: Option<LatticeGenerator>,
}

/// `[[dem.walls]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSection {
    /// Infinite plane through `point` with unit `normal` towards the particles.
    Plane {
        point: [f64; 3],
        normal: [f64; 3],
        material: Option<String>,
    },
    /// Solid axis-aligned box.
    Box {
        min: [f64; 3],
        max: [f64; 3],
        material: Option<String>,
    },
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn finite3(key: &str, a: &[f64; 3]) -> Result<(), CaseError> {
    for (i, x) in a.iter().enumerate() {
        check::finite(&format!("{key}[{i}]"), *x)?;
    }
    Ok(())
}

impl DemSection {
    /// Validate and resolve into the engine scene.
    pub fn resolve(&self) -> Result<DemSetup, CaseError> {
        check::positive("dem.dt", self.dt)?;
        if let Some(d) = self.duration {
            check::positive("dem.duration", d)?;
        }
        finite3("dem.gravity", &self.gravity)?;
        if BlockedDofs::parse(&self.blocked_dofs).is_none() {
            return Err(CaseError::invalid(
                "dem.blocked_dofs",
                format!("`{}` has a letter outside x y z X Y Z", self.blocked_dofs),
            ));
        }
        if self.materials.is_empty() {
            return Err(CaseError::invalid(
                "dem.materials",
                "at least one material is required",
            ));
        }
        let mut materials = Vec::new();
        for (i, m) in self.materials.iter().enumerate() {
            let key = format!("dem.materials[{i}]");
            if self.materials[..i].iter().any(|o| o.name == m.name) {
                return Err(CaseError::invalid(
                    format!("{key}.name"),
                    format!("material `{}` is defined twice", m.name),
                ));
            }
            check::positive(&format!("{key}.density"), m.density)?;
            check::non_negative(&format!("{key}.young"), m.young)?;
            check::within(&format!("{key}.poisson"), m.poisson, 0.0, 0.5)?;
            check::non_negative(&format!("{key}.kn"), m.kn)?;
            if let Some(ks) = m.ks {
                check::non_negative(&format!("{key}.ks"), ks)?;
            }
            materials.push(Material {
                name: m.name.clone(),
                density: m.density,
                young: m.young,
                poisson: m.poisson,
                kn: m.kn,
                ks: m.ks.unwrap_or(m.kn),
            });
        }
        let find = |key: &str, name: &Option<String>| -> Result<usize, CaseError> {
            let name = name.as_ref().or(self.particles.material.as_ref());
            match name {
                None if materials.len() == 1 => Ok(0),
                None => Err(CaseError::invalid(
                    key,
                    "no material given and several materials are defined",
                )),
                Some(n) => materials.iter().position(|m| &m.name == n).ok_or_else(|| {
                    let names: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
                    CaseError::invalid(
                        key,
                        format!("unknown material `{n}`; defined: {}", names.join(", ")),
                    )
                }),
            }
        };

        // Particles.
        let mut particles = Vec::new();
        for (i, p) in self.particles.list.iter().enumerate() {
            let key = format!("dem.particles.list[{i}]");
            finite3(&format!("{key}.position"), &p.position)?;
            finite3(&format!("{key}.velocity"), &p.velocity)?;
            check::positive(&format!("{key}.radius"), p.radius)?;
            particles.push(ParticleInit {
                position: v3(p.position),
                velocity: v3(p.velocity),
                radius: p.radius,
                material: find(&format!("{key}.material"), &p.material)?,
                fixed: p.fixed,
            });
        }
        if let Some(c) = &self.particles.column {
            let key = "dem.particles.column";
            check::positive(&format!("{key}.radius"), c.radius)?;
            finite3(&format!("{key}.first"), &c.first)?;
            let dir = v3(c.direction);
            if !(dir.norm() > 0.0) {
                return Err(CaseError::invalid(
                    format!("{key}.direction"),
                    "must be a non-zero vector",
                ));
            }
            let spacing = c.spacing.unwrap_or(2.0 * c.radius);
            check::positive(&format!("{key}.spacing"), spacing)?;
            if c.count == 0 {
                return Err(CaseError::invalid(format!("{key}.count"), "must be >= 1"));
            }
            let mat = find(&format!("{key}.material"), &c.material)?;
            let dir = dir.normalize();
            for i in 0..c.count {
                particles.push(ParticleInit {
                    position: v3(c.first) + dir * (spacing * i as f64),
                    velocity: Vector3::zeros(),
                    radius: c.radius,
                    material: mat,
                    fixed: false,
                });
            }
        }
        if let Some(l) = &self.particles.lattice {
            let key = "dem.particles.lattice";
            check::positive(&format!("{key}.radius"), l.radius)?;
            for a in 0..3 {
                check::positive(&format!("{key}.spacing[{a}]"), l.spacing[a])?;
            }
            let mat = find(&format!("{key}.material"), &l.material)?;
            for k in 0..l.counts[2] {
                for j in 0..l.counts[1] {
                    for i in 0..l.counts[0] {
                        let off = Vector3::new(
                            i as f64 * l.spacing[0],
                            j as f64 * l.spacing[1],
                            k as f64 * l.spacing[2],
                        );
                        particles.push(ParticleInit {
                            position: v3(l.first) + off,
                            velocity: Vector3::zeros(),
                            radius: l.radius,
                            material: mat,
                            fixed: false,
                        });
                    }
                }
            }
        }
        if particles.is_empty() {
            return Err(CaseError::invalid(
                "dem.particles",
                "no particles: give `list`, `column` or `lattice`",
            ));
        }

        // Walls.
        let mut walls = Vec::new();
        for (i, w) in self.walls.iter().enumerate() {
            let key = format!("dem.walls[{i}]");
            let (shape, material) = match w {
                WallSection::Plane {
                    point,
                    normal,
                    material,
                } => {
                    finite3(&format!("{key}.point"), point)?;
                    finite3(&format!("{key}.normal"), normal)?;
                    let n = v3(*normal);
                    if !(n.norm() > 0.0) {
                        return Err(CaseError::invalid(
                            format!("{key}.normal"),
                            "must be a non-zero vector",
                        ));
                    }
                    (
                        WallShape::Plane {
                            point: v3(*point),
                            normal: n.normalize(),
                        },
                        material,
                    )
                }
                WallSection::Box { min, max, material } => {
                    finite3(&format!("{key}.min"), min)?;
                    finite3(&format!("{key}.max"), max)?;
                    if (0..3).any(|a| min[a] >= max[a]) {
                        return Err(CaseError::invalid(
                            format!("{key}.max"),
                            "each component must exceed `min`",
                        ));
                    }
                    (
                        WallShape::Box {
                            min: v3(*min),
                            max: v3(*max),
                        },
                        material,
                    )
                }
            };
            let material = match material {
                Some(_) => find(&format!("{key}.material"), material)?,
                None => find(&format!("{key}.material"), &None).unwrap_or(0),
            };
            walls.push(Wall { shape, material });
        }

        // Contact model.
        let c = &self.contact;
        let stiffness = match c.stiffness {
            StiffnessKind::Direct => {
                let kn = c.kn.ok_or_else(|| {
                    CaseError::invalid("dem.contact.kn", "required by stiffness = \"direct\" (N/m)")
                })?;
                check::positive("dem.contact.kn", kn)?;
                let ks = c.ks.unwrap_or(kn);
                check::non_negative("dem.contact.ks", ks)?;
                let kn_w = c.kn_wall.unwrap_or(kn);
                check::positive("dem.contact.kn_wall", kn_w)?;
                let ks_w = c.ks_wall.unwrap_or(ks);
                check::non_negative("dem.contact.ks_wall", ks_w)?;
                StiffnessRule::Direct {
                    kn_pp: kn,
                    ks_pp: ks,
                    kn_pw: kn_w,
                    ks_pw: ks_w,
                }
            }
            StiffnessKind::MacroMicro => {
                check::positive("dem.contact.alpha", c.alpha)?;
                check::positive("dem.contact.beta", c.beta)?;
                check::positive("dem.contact.gamma", c.gamma)?;
                for (i, m) in materials.iter().enumerate() {
                    check::positive(&format!("dem.materials[{i}].young"), m.young)?;
                }
                StiffnessRule::MacroMicro {
                    alpha: c.alpha,
                    beta: c.beta,
                    gamma: c.gamma,
                }
            }
            StiffnessKind::Series => {
                for (i, m) in materials.iter().enumerate() {
                    check::positive(&format!("dem.materials[{i}].kn"), m.kn)?;
                }
                StiffnessRule::Series
            }
        };
        check::within("dem.contact.friction_pp_deg", c.friction_pp_deg, 0.0, 89.9)?;
        check::within("dem.contact.friction_pw_deg", c.friction_pw_deg, 0.0, 89.9)?;

        let d = &self.damping;
        let mut damping = DampingSetup {
            viscous_mass: d.mass,
            viscous_tangential: d.tangential,
            clamp_tension: d.clamp_tension,
            local_velocity: d.local_velocity,
            ..Default::default()
        };
        match d.kind {
            DampingKind::None => {}
            DampingKind::Viscous => {
                // Ch. 6 runs an overdamped γ = 3.3; allow up to 10.
                check::within("dem.damping.ratio", d.ratio, 0.0, 10.0)?;
                damping.viscous_ratio = d.ratio;
            }
            DampingKind::Local => {
                if !(d.ratio >= 0.0 && d.ratio < 1.0) {
                    return Err(CaseError::out_of_range(
                        "dem.damping.ratio",
                        d.ratio,
                        "[0, 1) for local damping",
                    ));
                }
                damping.local_alpha = d.ratio;
            }
        }

        let setup = DemSetup {
            dt: self.dt,
            gravity: v3(self.gravity),
            first_step: self.first_step,
            blocked_dofs: self.blocked_dofs.clone(),
            materials,
            particles,
            walls,
            stiffness,
            friction_pp: c.friction_pp_deg.to_radians().tan(),
            friction_pw: c.friction_pw_deg.to_radians().tan(),
            damping,
        };

        let derived = Derived::of(&setup);
        if self.dt > derived.critical_dt {
            return Err(CaseError::invalid(
                "dem.dt",
                format!(
                    "time step {} s exceeds the critical time step sqrt(m_min/k_max) = {:.6e} s by a factor {:.3} \
                     (m_min = {:.6e} kg, k_max = {:.6e} N/m; SPEC §3.7); use dem.dt <= {:.6e}",
                    self.dt,
                    derived.critical_dt,
                    self.dt / derived.critical_dt,
                    derived.mass_min,
                    derived.k_max,
                    derived.critical_dt
                ),
            ));
        }
        if !self.allow_initial_overlap {
            check_overlaps(&setup)?;
        }
        Ok(setup)
    }
}

fn check_overlaps(setup: &DemSetup) -> Result<(), CaseError> {
    let pos: Vec<_> = setup.particles.iter().map(|p| p.position).collect();
    let rad: Vec<_> = setup.particles.iter().map(|p| p.radius).collect();
    // Touching within rounding is not an overlap.
    let tol = 1e-9;
    let mut bp = BroadPhase::new(0.0);
    bp.update(&pos, &rad);
    for &(a, b) in bp.pairs() {
        let (a, b) = (a as usize, b as usize);
        if let Some(g) = contact_sphere_sphere(&pos[a], rad[a], &pos[b], rad[b]) {
            if g.overlap > tol * rad[a].min(rad[b]) {
                return Err(CaseError::invalid(
                    "dem.particles",
                    format!(
                        "particles {a} and {b} overlap by {:.3e} m initially; separate them or set dem.allow_initial_overlap = true",
                        g.overlap
                    ),
                ));
            }
        }
    }
    for (a, p) in setup.particles.iter().enumerate() {
        for (w, wall) in setup.walls.iter().enumerate() {
            if let Some(g) = contact_sphere_wall(&p.position, p.radius, &wall.shape) {
                if g.overlap > tol * p.radius {
                    return Err(CaseError::invalid(
                        format!("dem.walls[{w}]"),
                        format!(
                            "particle {a} overlaps this wall by {:.3e} m initially; move it or set dem.allow_initial_overlap = true",
                            g.overlap
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Derived quantities reported in `summary.json` (`derived`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// Normal stiffness of a particle–particle contact between the two smallest particles [N/m].
    pub kn_particle_particle: Option<f64>,
    /// Normal stiffness of a contact of the smallest particle with the first wall [N/m].
    pub kn_particle_wall: Option<f64>,
    /// Mass of each material's particles, smallest and largest [kg].
    pub mass: std::collections::BTreeMap<String, [f64; 2]>,
    /// Smallest particle mass [kg].
    pub mass_min: f64,
    /// Largest contact stiffness [N/m].
    pub k_max: f64,
    /// Critical time step sqrt(m_min/k_max) (Itasca rule, SPEC §3.7 Eq. 2.41) [s].
    pub critical_dt: f64,
    /// Explicit-dashpot stability limit (2/ω_max)(√(1+ξ²) − ξ) with ω_max = 2√(k/m) (SPEC §3.4) [s].
    pub dashpot_dt_limit: f64,
}

impl Derived {
    pub fn of(setup: &DemSetup) -> Self {
        let mut mass = std::collections::BTreeMap::new();
        let mut mass_min = f64::INFINITY;
        let mut imin = 0;
        for (i, p) in setup.particles.iter().enumerate() {
            let m = setup.mass(i);
            let name = setup.materials[p.material].name.clone();
            let e = mass.entry(name).or_insert([m, m]);
            e[0] = e[0].min(m);
            e[1] = e[1].max(m);
            if m < mass_min {
                mass_min = m;
                imin = i;
            }
        }
        let pa = &setup.particles[imin];
        let mat_a = &setup.materials[pa.material];
        let pp = (setup.particles.len() > 1).then(|| {
            // Smallest partner other than imin.
            let (jb, pb) = setup
                .particles
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != imin)
                .min_by(|x, y| x.1.radius.total_cmp(&y.1.radius))
                .expect("two particles");
            let _ = jb;
            setup
                .stiffness
                .pair(
                    pa.radius,
                    mat_a,
                    Some((pb.radius, &setup.materials[pb.material])),
                    None,
                    0.0,
                )
                .kn
        });
        let pw = setup.walls.first().map(|w| {
            setup
                .stiffness
                .pair(
                    pa.radius,
                    mat_a,
                    None,
                    Some(&setup.materials[w.material]),
                    0.0,
                )
                .kn
        });
        let k_max = pp.unwrap_or(0.0).max(pw.unwrap_or(0.0));
        let critical_dt = if k_max > 0.0 {
            (mass_min / k_max).sqrt()
        } else {
            f64::INFINITY
        };
        let xi = std::f64::consts::SQRT_2 * setup.damping.viscous_ratio;
        let omega = 2.0 * (k_max / mass_min).sqrt();
        let dashpot_dt_limit = (2.0 / omega) * ((1.0 + xi * xi).sqrt() - xi);
        Derived {
            kn_particle_particle: pp,
            kn_particle_wall: pw,
            mass,
            mass_min,
            k_max,
            critical_dt,
            dashpot_dt_limit,
        }
    }
}
