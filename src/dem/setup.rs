//! The resolved DEM scene: everything a DEM engine (native or YADE) needs to run.
//!
//! A [`DemSetup`] is built from a case file by `case::dem` after defaults, generators and
//! overrides are applied. It is plain data (serde), so the YADE backend ships it to the
//! YADE worker as JSON and both engines integrate exactly the same scene. Contact
//! parameters are resolved per pair *kind* (particle–particle, particle–wall) from the
//! stiffness rule of SPEC §3.2; a new rule is a new [`StiffnessRule`] variant plus its
//! arm in [`StiffnessRule::pair`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// How the first leap-frog step treats the initial velocity (SPEC §3.6, App. 2.C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FirstStepMode {
    /// YADE as used by the source (2009): the initial velocity is v(0); step 1 is a half
    /// kick v ← v0 + aΔt/2 with damping applied.
    #[default]
    Yade,
    /// PFC2D: the initial velocity is v(−Δt/2); step 1 is a full kick with every damping
    /// force suppressed (gravity and other forces only).
    Pfc,
    /// Plain leap-frog from the first step (full kick, damping on): what YADE 2023's
    /// `NewtonIntegrator` does.
    Leapfrog,
}

/// Which velocity Cundall's local damping tests the sign against (SPEC §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LocalDampingVelocity {
    /// The lagged velocity v(t−Δt/2), as SPEC §3.5 states for the source's YADE and PFC.
    #[default]
    Lagged,
    /// v(t) estimated as v(t−Δt/2) + a·Δt/2, as YADE 2023's `NewtonIntegrator`
    /// (`cundallDamp2nd`) does.
    Predicted,
}

/// Mass used in the critical damping coefficient c_crit = 2√(m k) (SPEC §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingMass {
    /// m_eq = m_a m_b/(m_a + m_b) for two particles, m for a particle and a wall (Ch. 2).
    #[default]
    Equivalent,
    /// The particle mass m (Ch. 6 wording); for two particles the smaller of the two.
    Particle,
}

/// Damping of the DEM (SPEC §3.4–§3.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct DampingSetup {
    /// Viscous normal dashpot as a fraction of critical damping (0 = off).
    pub viscous_ratio: f64,
    /// Mass rule for c_crit.
    pub viscous_mass: DampingMass,
    /// Also damp the tangential relative velocity with the same ratio (ks instead of kn).
    pub viscous_tangential: bool,
    /// Clamp the total normal force (spring + dashpot) at zero (no tension). SPEC: off.
    pub clamp_tension: bool,
    /// Cundall local damping coefficient α (0 = off).
    pub local_alpha: f64,
    /// Velocity used for the sign in local damping.
    pub local_velocity: LocalDampingVelocity,
}

/// Contact parameters of one pair kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Normal stiffness [N/m].
    pub kn: f64,
    /// Tangential stiffness [N/m].
    pub ks: f64,
    /// Coulomb friction coefficient tan φ [-].
    pub friction: f64,
}

/// Stiffness rule (SPEC §3.2). Resolved into [`PairParams`] per contact at creation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum StiffnessRule {
    /// (c) one contact stiffness for every contact of a pair kind [N/m].
    Direct {
        kn_pp: f64,
        ks_pp: f64,
        kn_pw: f64,
        ks_pw: f64,
    },
    /// (a) Hentz et al. (2004) macro–micro relation as coded in YADE (Eq. 2.1),
    /// with the box/wall side counted with radius 2r (D_eq = 3r).
    MacroMicro { alpha: f64, beta: f64, gamma: f64 },
    /// (b) per-object stiffnesses in series, K = K_a K_b/(K_a + K_b) (PFC, Eq. 2.3).
    Series,
}

/// A material: bulk and per-object contact properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub name: String,
    /// Density [kg/m³].
    pub density: f64,
    /// Young's modulus [Pa] (macro–micro rule).
    pub young: f64,
    /// Poisson's ratio [-] (macro–micro rule).
    pub poisson: f64,
    /// Per-object normal stiffness [N/m] (series rule).
    pub kn: f64,
    /// Per-object tangential stiffness [N/m] (series rule).
    pub ks: f64,
}

pub use crate::box_face::BoxFace;

/// Geometry of a rigid wall (the narrow phase of each kind is in
/// `dem::geometry::walls`, one file per kind).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WallShape {
    /// Infinite one-sided plane through `point`; particles live on the side `normal`
    /// (unit) points to; a particle behind it is pushed back to that side.
    Plane {
        point: Vector3<f64>,
        normal: Vector3<f64>,
    },
    /// Finite planar convex polygon (≥ 3 vertices in order around its boundary; validated
    /// by the case loader). Contacts on its face, edges and vertices. Two-sided unless
    /// `one_sided`, then only particles on the side of the right-hand normal of the
    /// vertex order touch it.
    Facet {
        vertices: Vec<Vector3<f64>>,
        one_sided: bool,
    },
    /// Axis-aligned container [min, max]: thin rigid faces holding particles inside; the
    /// faces listed in `open` are absent.
    Box {
        min: Vector3<f64>,
        max: Vector3<f64>,
        open: Vec<BoxFace>,
    },
    /// Solid axis-aligned block [min, max] (particles outside; what `box` meant before
    /// containers).
    Block {
        min: Vector3<f64>,
        max: Vector3<f64>,
    },
    /// Thin cylindrical mantle of `radius` around the axis from `start` to `end`
    /// (particles inside), with optional flat caps at either end.
    Cylinder {
        start: Vector3<f64>,
        end: Vector3<f64>,
        radius: f64,
        cap_start: bool,
        cap_end: bool,
    },
    /// Fixed spheres expanded by the case loader into the particles `first ..
    /// first + count` (`ParticleInit::fixed`); the wall itself makes no contacts.
    Spheres {
        first: usize,
        count: usize,
        radius: f64,
    },
}

impl WallShape {
    /// Kind name as written in a case file.
    pub fn kind(&self) -> &'static str {
        match self {
            WallShape::Plane { .. } => "plane",
            WallShape::Facet { .. } => "facet",
            WallShape::Box { .. } => "box",
            WallShape::Block { .. } => "block",
            WallShape::Cylinder { .. } => "cylinder",
            WallShape::Spheres { .. } => "spheres",
        }
    }
}

/// A fixed rigid wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Optional name, for run stages (enable, disable) and outputs.
    pub name: Option<String>,
    pub shape: WallShape,
    /// Index into [`DemSetup::materials`].
    pub material: usize,
    /// The wall stops particles but is marked as letting fluid through (a frit). DEM walls
    /// never enter the fluid solution in any case (fluid walls are mesh patches and
    /// `cfd.baffles`); the flag is kept so outputs can report it.
    pub porous: bool,
}

impl Wall {
    /// An unnamed, non-porous wall.
    pub fn new(shape: WallShape, material: usize) -> Self {
        Wall {
            name: None,
            shape,
            material,
            porous: false,
        }
    }
}

/// Initial state of one particle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParticleInit {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub radius: f64,
    /// Index into [`DemSetup::materials`].
    pub material: usize,
    /// A fixed particle never moves (it still takes part in contacts).
    pub fixed: bool,
    /// A label for outputs and post-processing (colour band, generator); no physics.
    #[serde(default)]
    pub tag: u32,
}

/// The complete resolved DEM scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemSetup {
    /// DEM time step [s].
    pub dt: f64,
    /// Gravity [m/s²].
    pub gravity: Vector3<f64>,
    pub first_step: FirstStepMode,
    /// Degrees of freedom held fixed for every free particle, in YADE's notation:
    /// `x y z` translations, `X Y Z` rotations (e.g. "xyXYZ" for a vertical column).
    pub blocked_dofs: String,
    pub materials: Vec<Material>,
    pub particles: Vec<ParticleInit>,
    pub walls: Vec<Wall>,
    pub stiffness: StiffnessRule,
    /// Friction coefficient tan φ, particle–particle.
    pub friction_pp: f64,
    /// Friction coefficient tan φ, particle–wall.
    pub friction_pw: f64,
    pub damping: DampingSetup,
    /// What the random generators produced (placement and pour), in generator order;
    /// a record for `summary.json`, no engine reads it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub generation: Vec<super::generate::GenerationReport>,
}

impl StiffnessRule {
    /// Contact parameters of a particle–particle pair (`wall = None`) or a particle–wall
    /// pair. `ra`, `rb`: radii [m]; `ma`, `mb`: materials.
    pub fn pair(
        &self,
        ra: f64,
        ma: &Material,
        other: Option<(f64, &Material)>,
        wall: Option<&Material>,
        friction: f64,
    ) -> PairParams {
        match *self {
            StiffnessRule::Direct {
                kn_pp,
                ks_pp,
                kn_pw,
                ks_pw,
            } => {
                if wall.is_some() {
                    PairParams {
                        kn: kn_pw,
                        ks: ks_pw,
                        friction,
                    }
                } else {
                    PairParams {
                        kn: kn_pp,
                        ks: ks_pp,
                        friction,
                    }
                }
            }
            StiffnessRule::MacroMicro { alpha, beta, gamma } => {
                // SPEC §3.2 (a), Eq. 2.1–2.2: E_ab, ν_ab harmonic means; A_int = π min(r)²;
                // D_eq = r_a + r_b, with a wall counted as radius 2r (D_eq = 3r).
                let (mb, a_int, d_eq) = match (other, wall) {
                    (Some((rb, mb)), _) => (mb, std::f64::consts::PI * ra.min(rb).powi(2), ra + rb),
                    (None, Some(mw)) => (mw, std::f64::consts::PI * ra * ra, 3.0 * ra),
                    (None, None) => (ma, std::f64::consts::PI * ra * ra, 2.0 * ra),
                };
                let e_ab = harmonic(ma.young, mb.young);
                let nu = harmonic(ma.poisson, mb.poisson);
                let kn = e_ab * a_int / d_eq * (1.0 + alpha)
                    / (beta * (1.0 + nu) + gamma * (1.0 - alpha * nu));
                let ks = kn * (1.0 - alpha * nu) / (1.0 + nu);
                PairParams { kn, ks, friction }
            }
            StiffnessRule::Series => {
                let mb = other.map(|(_, m)| m).or(wall).unwrap_or(ma);
                PairParams {
                    kn: series(ma.kn, mb.kn),
                    ks: series(ma.ks, mb.ks),
                    friction,
                }
            }
        }
    }
}

/// 2ab/(a+b), 0 when both are 0 (SPEC Eq. 2.2).
fn harmonic(a: f64, b: f64) -> f64 {
    if a + b == 0.0 {
        0.0
    } else {
        2.0 * a * b / (a + b)
    }
}

/// ab/(a+b), 0 when both are 0 (SPEC Eq. 2.3).
fn series(a: f64, b: f64) -> f64 {
    if a + b == 0.0 {
        0.0
    } else {
        a * b / (a + b)
    }
}

impl DemSetup {
    /// Index of the wall named `name`.
    pub fn wall_index(&self, name: &str) -> Option<usize> {
        self.walls
            .iter()
            .position(|w| w.name.as_deref() == Some(name))
    }

    /// Mass of particle `i` [kg].
    pub fn mass(&self, i: usize) -> f64 {
        let p = &self.particles[i];
        self.materials[p.material].density * sphere_volume(p.radius)
    }
}

/// Volume of a sphere of radius r [m³].
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(young: f64) -> Material {
        Material {
            name: "m".into(),
            density: 2600.0,
            young,
            poisson: 0.0,
            kn: 4.0e5,
            ks: 4.0e5,
        }
    }

    #[test]
    fn macro_micro_gives_round_stiffness_of_table_2_1() {
        // SPEC §3.2 (a): E = 1.6916 MPa, r = 0.1 m, ν = 0, YADE source constants
        // (2.5, 2.0, 2.65) give 2.000e5 N/m [C: 200 001 N/m] for both contact kinds.
        let rule = StiffnessRule::MacroMicro {
            alpha: 2.5,
            beta: 2.0,
            gamma: 2.65,
        };
        let p = mat(1.6916e6);
        let w = mat(5.0748e6);
        let pp = rule.pair(0.1, &p, Some((0.1, &p)), None, 0.0);
        let pw = rule.pair(0.1, &p, None, Some(&w), 0.0);
        assert!((pp.kn - 200_001.0).abs() < 2.0, "pp kn = {}", pp.kn);
        assert!((pw.kn - 200_001.0).abs() < 2.0, "pw kn = {}", pw.kn);
        // Printed constants (2.65, 0.65, 1.0) give 5.878e5 N/m [C].
        let printed = StiffnessRule::MacroMicro {
            alpha: 2.65,
            beta: 0.65,
            gamma: 1.0,
        };
        let k = printed.pair(0.1, &p, Some((0.1, &p)), None, 0.0).kn;
        assert!((k / 5.878e5 - 1.0).abs() < 1e-3, "kn = {k}");
    }

    #[test]
    fn series_rule_halves_equal_objects() {
        let p = mat(0.0);
        let k = StiffnessRule::Series.pair(0.1, &p, Some((0.1, &p)), None, 0.0);
        assert_eq!(k.kn, 2.0e5);
    }
}
