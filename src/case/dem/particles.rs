//! `[dem.particles]`: an explicit list and the generators (column, lattice, random
//! fills with an optional pour), validated and expanded into the initial particles of the
//! scene by [`crate::dem::generate`].
//!
//! Expansion order: `list`, `column`, `lattice`, then each `[[dem.particles.random]]` in
//! file order. A random fill avoids every particle before it and the walls; its pour (if
//! any) settles the particles of all random fills so far, the others held fixed.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::materials::MaterialLookup;
use super::{finite3, v3, walls};
use crate::dem::generate::{
    self, bands, lattice, EnergyTolerance, GenerationReport, HalfSpace, Obstacles, Order, Pour,
    Region, SizeDistribution, Tails, Target,
};
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::{DemSetup, ParticleInit};
use crate::error::{check, CaseError};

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
    /// Label for outputs (default 0).
    #[serde(default)]
    pub tag: u32,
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
    #[serde(default)]
    pub tag: u32,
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
    /// Fixed spheres (a rough wall, SPEC §4.5).
    #[serde(default)]
    pub fixed: bool,
    #[serde(default)]
    pub tag: u32,
}

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }

    /// The axis of index 0, 1 or 2 (anything else: z).
    pub fn from_index(i: usize) -> Self {
        match i {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        }
    }
}

/// A coordinate plane of a polygon region; its vertices are given in these two
/// coordinates, in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoordinatePlane {
    Xy,
    Xz,
    Yz,
}

impl CoordinatePlane {
    /// The axis normal to the plane.
    fn normal_axis(self) -> usize {
        match self {
            CoordinatePlane::Yz => 0,
            CoordinatePlane::Xz => 1,
            CoordinatePlane::Xy => 2,
        }
    }
}

/// One bounding plane of a polyhedron region: the region is on the side `normal`
/// points to (as for a plane wall).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSection {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

/// The region of a random fill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionSection {
    /// Axis-aligned box.
    Box { min: [f64; 3], max: [f64; 3] },
    /// Convex polygon in a coordinate plane (`plane = "xz"`: vertices as [x, z]),
    /// extruded along the plane's normal axis over `span` = [from, to] [m].
    Polygon {
        plane: CoordinatePlane,
        vertices: Vec<[f64; 2]>,
        span: [f64; 2],
    },
    /// Bounded convex polyhedron: the intersection of the half-spaces of `planes`.
    Polyhedron { planes: Vec<PlaneSection> },
    /// Solid cylinder: a disc of `radius` centred on `base`, extruded `height` along `axis`.
    Cylinder {
        base: [f64; 3],
        axis: [f64; 3],
        radius: f64,
        height: f64,
    },
}

/// `gaussian = { mean, sd, min, max, tails }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianSection {
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
    /// "resample" (truncated normal, default) or "clip" (set to the nearer bound).
    #[serde(default)]
    pub tails: Tails,
}

/// What list fractions count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FractionBasis {
    /// Fractions of the number of particles.
    #[default]
    Number,
    /// Fractions of the solid volume (a grading curve).
    Volume,
}

/// `radius = { ... }` or `diameter = { ... }`: one of `uniform`, `gaussian`, `list`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SizeSection {
    /// Uniform in [lo, hi] (lo = hi: equal spheres).
    pub uniform: Option<[f64; 2]>,
    /// Uniform about a mean with a given max/min ratio r: [2·mean/(r + 1), 2·mean·r/(r + 1)]
    /// (SPEC §4.6: r = 1.5 gives [0.8, 1.2]·d_m), so that a sweep moves the mean by one key.
    pub uniform_ratio: Option<UniformRatioSection>,
    pub gaussian: Option<GaussianSection>,
    /// SPEC §4.6's 2D hopper sizes from the smallest size and the largest/smallest ratio.
    pub gaussian_ratio: Option<GaussianRatioSection>,
    /// Given sizes, with `counts` or `fractions`.
    pub list: Option<Vec<f64>>,
    pub counts: Option<Vec<usize>>,
    pub fractions: Option<Vec<f64>>,
    /// What `fractions` count: "number" (default) or "volume".
    #[serde(default)]
    pub by: FractionBasis,
}

/// `uniform_ratio = { mean, ratio }`: a uniform distribution of mean `mean` whose largest
/// size is `ratio` (>= 1) times its smallest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformRatioSection {
    pub mean: f64,
    pub ratio: f64,
}

/// `gaussian_ratio = { min, ratio, tails }`: SPEC §4.6's 2D hopper distribution from the
/// smallest size r_min and r_max/r_min = `ratio`: a normal of mean ½ (r_min + r_max) and
/// standard deviation r_max − r_min (as printed) kept to [r_min, r_max], so that a sweep
/// over r_min moves one key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianRatioSection {
    pub min: f64,
    pub ratio: f64,
    #[serde(default)]
    pub tails: Tails,
}

/// `bands = { count, axis }`: colour bands by initial position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandsSection {
    pub count: u32,
    pub axis: Axis,
}

fn default_force_ratio() -> f64 {
    1e-2
}

/// Default relative kinetic-energy tolerance of a pour: KE per particle below 1e-6 of
/// m̄|g|d̄, an rms speed of about 1.4e-3·√(|g|d̄) (0.14 mm/s for 1 mm grains).
pub const DEFAULT_KINETIC_ENERGY_RATIO: f64 = 1e-6;

/// `pour = { ... }`: settle under gravity after placement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PourSection {
    /// Give up (an error) after this simulated time [s].
    pub max_time: f64,
    /// Do not stop before this time [s] (default: free fall over the assembly height).
    pub min_time: Option<f64>,
    /// Mean kinetic energy per poured particle to stop below [J].
    pub kinetic_energy: Option<f64>,
    /// The same relative to m̄·|g|·d̄ (default 1e-6; not with `kinetic_energy`).
    pub kinetic_energy_ratio: Option<f64>,
    /// Largest convergence ratio R = max|F_unbal|/max|F_contact| to stop at (default 1e-2).
    #[serde(default = "default_force_ratio")]
    pub force_ratio: f64,
}

fn default_attempts() -> u64 {
    10_000
}

/// Most particles one generator (a random fill, a column or a lattice) may hold.
pub const MAX_PARTICLES: usize = 10_000_000;

/// Most trial positions per particle (`max_attempts`): a fill is bounded by
/// `MAX_PARTICLES · MAX_ATTEMPTS` trials, never endless.
pub const MAX_ATTEMPTS: u64 = 10_000_000;

/// `[[dem.particles.random]]`: a random non-overlapping fill of a region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomGenerator {
    pub region: RegionSection,
    /// Number of particles (or `solid_fraction`, or `area_fraction`).
    pub count: Option<usize>,
    /// Σ particle volume / region volume to reach.
    pub solid_fraction: Option<f64>,
    /// Σ πr² / layer area to reach (box or polygon slab one layer thick).
    pub area_fraction: Option<f64>,
    /// Radius distribution [m] (or `diameter`).
    pub radius: Option<SizeSection>,
    /// Diameter distribution [m].
    pub diameter: Option<SizeSection>,
    /// Seed of the random stream (the same seed gives the same assembly).
    pub seed: u64,
    pub material: Option<String>,
    /// Tag of every particle, or of the first band.
    #[serde(default)]
    pub tag: u32,
    pub bands: Option<BandsSection>,
    /// "random" (as drawn, default) or "largest_first".
    #[serde(default)]
    pub order: Order,
    /// Trial positions per particle before the fill counts as jammed.
    #[serde(default = "default_attempts")]
    pub max_attempts: u64,
    pub pour: Option<PourSection>,
    /// Drop-and-roll deposition instead of random sequential addition (a flat layer in
    /// a vertical plane; `generate::deposit`).
    #[serde(default)]
    pub deposit: bool,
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
    #[serde(default)]
    pub random: Vec<RandomGenerator>,
}

/// The expanded particles and what the random generators reached.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedParticles {
    pub particles: Vec<ParticleInit>,
    pub generation: Vec<GenerationReport>,
    /// Overlap each particle may have initially [m]: the largest contact overlap of the
    /// settled packing for poured particles, 0 for the others.
    pub overlap_allowance: Vec<f64>,
}

/// Validate `[dem.particles]` and expand it. `scene` is the resolved scene without
/// particles: its walls are obstacles of the random fills and a pour runs in it.
/// `wall_spheres` are the fixed spheres of `spheres` walls (appended after these
/// particles later): obstacles of the fills and present in a pour.
/// `check_dt` checks the time step against a scene before a pour runs it.
pub fn resolve(
    section: &ParticlesSection,
    lookup: &MaterialLookup,
    scene: &DemSetup,
    wall_spheres: &[ParticleInit],
    check_dt: &dyn Fn(&DemSetup) -> Result<(), CaseError>,
) -> Result<ResolvedParticles, CaseError> {
    let mut particles = Vec::new();
    for (i, p) in section.list.iter().enumerate() {
        let key = format!("dem.particles.list[{i}]");
        finite3(&format!("{key}.position"), &p.position)?;
        finite3(&format!("{key}.velocity"), &p.velocity)?;
        check::positive(&format!("{key}.radius"), p.radius)?;
        particles.push(ParticleInit {
            position: v3(p.position),
            velocity: v3(p.velocity),
            radius: p.radius,
            material: lookup.index(&format!("{key}.material"), &p.material)?,
            fixed: p.fixed,
            tag: p.tag,
        });
    }
    if let Some(c) = &section.column {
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
        if c.count == 0 || c.count > MAX_PARTICLES {
            return Err(CaseError::out_of_range(
                format!("{key}.count"),
                c.count as f64,
                &format!("1 ..= {MAX_PARTICLES}"),
            ));
        }
        particles.extend(lattice::column(&lattice::Column {
            count: c.count,
            radius: c.radius,
            first: v3(c.first),
            direction: dir.normalize(),
            spacing,
            material: lookup.index(&format!("{key}.material"), &c.material)?,
            tag: c.tag,
        }));
    }
    if let Some(l) = &section.lattice {
        let key = "dem.particles.lattice";
        check::positive(&format!("{key}.radius"), l.radius)?;
        finite3(&format!("{key}.first"), &l.first)?;
        for a in 0..3 {
            check::positive(&format!("{key}.spacing[{a}]"), l.spacing[a])?;
        }
        let n = l
            .counts
            .iter()
            .try_fold(1usize, |acc, &c| acc.checked_mul(c))
            .unwrap_or(usize::MAX);
        if n > MAX_PARTICLES {
            return Err(CaseError::invalid(
                format!("{key}.counts"),
                format!(
                    "{:?} makes {} particles, more than {MAX_PARTICLES}",
                    l.counts,
                    if n == usize::MAX {
                        "too many".to_string()
                    } else {
                        n.to_string()
                    }
                ),
            ));
        }
        particles.extend(lattice::lattice(&lattice::Lattice {
            counts: l.counts,
            radius: l.radius,
            first: v3(l.first),
            spacing: l.spacing,
            material: lookup.index(&format!("{key}.material"), &l.material)?,
            fixed: l.fixed,
            tag: l.tag,
        }));
    }
    let mut allowance: Vec<f64> = vec![0.0; particles.len()];
    let mut random = vec![false; particles.len()];
    let mut generation = Vec::new();
    let walls = WallSet::new(&scene.walls);
    for (i, g) in section.random.iter().enumerate() {
        let key = format!("dem.particles.random[{i}]");
        let plan = random_plan(&key, g, lookup)?;
        let before: Vec<ParticleInit> = particles.iter().chain(wall_spheres).cloned().collect();
        let placed = if g.deposit {
            generate::deposit::deposit_fill(&plan.placement, &before, g.seed).map_err(|e| {
                let at = match e {
                    generate::deposit::DepositError::NotAVerticalLayer => "region",
                    _ => plan.target_key,
                };
                CaseError::invalid(format!("{key}.{at}"), e.to_string())
            })?
        } else {
            generate::place(
                &plan.placement,
                Obstacles {
                    particles: &before,
                    walls: &walls,
                },
                g.seed,
            )
            .map_err(|e| CaseError::invalid(format!("{key}.{}", plan.target_key), e.to_string()))?
        };
        let first = particles.len();
        particles.extend(placed.particles);
        allowance.resize(particles.len(), 0.0);
        random.resize(particles.len(), true);
        let mut report = GenerationReport {
            generator: key.clone(),
            seed: g.seed,
            placed: particles.len() - first,
            attempts: placed.attempts,
            solid_fraction: placed.solid_fraction,
            area_fraction: placed.area_fraction,
            pour: None,
        };
        if let Some(pour) = &plan.pour {
            let n = particles.len();
            let mut setup = scene.clone();
            setup.particles = particles;
            setup.particles.extend_from_slice(wall_spheres);
            walls::place_spheres(&mut setup.walls, n);
            check_dt(&setup)?;
            let mut poured_random = random.clone();
            poured_random.resize(setup.particles.len(), false);
            let (positions, poured) = generate::pour(&setup, &poured_random, pour)
                .map_err(|e| CaseError::invalid(format!("{key}.pour"), e.to_string()))?;
            particles = setup.particles;
            particles.truncate(n);
            for (k, p) in particles.iter_mut().enumerate() {
                if random[k] && !p.fixed {
                    p.position = positions[k];
                    p.velocity = Vector3::zeros();
                    allowance[k] = allowance[k].max(poured.max_overlap_m);
                }
            }
            report.pour = Some(poured);
        }
        if let Some(b) = &g.bands {
            bands::tag_bands(&mut particles[first..], b.axis.index(), b.count, g.tag);
        }
        generation.push(report);
    }
    if particles.is_empty() {
        return Err(CaseError::invalid(
            "dem.particles",
            "no particles: give `list`, `column`, `lattice` or `random`",
        ));
    }
    Ok(ResolvedParticles {
        particles,
        generation,
        overlap_allowance: allowance,
    })
}

/// A validated random generator.
struct RandomPlan {
    placement: generate::Placement,
    /// The key that sets the number of particles (for a jam error).
    target_key: &'static str,
    pour: Option<Pour>,
}

fn random_plan(
    key: &str,
    g: &RandomGenerator,
    lookup: &MaterialLookup,
) -> Result<RandomPlan, CaseError> {
    let region = region(&format!("{key}.region"), &g.region)?;
    let (sizes, size_key) = match (&g.radius, &g.diameter) {
        (Some(r), None) => (sizes(&format!("{key}.radius"), r, 1.0)?, "radius"),
        (None, Some(d)) => (sizes(&format!("{key}.diameter"), d, 0.5)?, "diameter"),
        _ => {
            return Err(CaseError::invalid(
                key,
                "give exactly one of `radius` and `diameter` (e.g. radius = { uniform = [4.75e-4, 5e-4] })",
            ))
        }
    };
    let fixed = sizes.fixed_count();
    let (target, target_key) = match (g.count, g.solid_fraction, g.area_fraction, fixed) {
        (Some(n), None, None, _) => {
            if n == 0 {
                return Err(CaseError::invalid(format!("{key}.count"), "must be >= 1"));
            }
            if let Some(m) = fixed.filter(|&m| m != n) {
                return Err(CaseError::invalid(
                    format!("{key}.count"),
                    format!("{n} differs from the sum of the size list's counts, {m}; omit count"),
                ));
            }
            (Target::Count(n), "count")
        }
        (None, None, None, Some(m)) => (Target::Count(m), size_key),
        (None, Some(f), None, None) => {
            fraction(&format!("{key}.solid_fraction"), f)?;
            if region.is_flat() {
                return Err(CaseError::invalid(
                    format!("{key}.solid_fraction"),
                    "a flat layer (span = [y, y]) has no volume: give `count` or `area_fraction`",
                ));
            }
            (Target::SolidFraction(f), "solid_fraction")
        }
        (None, None, Some(f), None) => {
            fraction(&format!("{key}.area_fraction"), f)?;
            if region.layer_thickness().is_none() {
                return Err(CaseError::invalid(
                    format!("{key}.area_fraction"),
                    "needs a layer region (kind = \"box\" or \"polygon\"); use solid_fraction",
                ));
            }
            (Target::AreaFraction(f), "area_fraction")
        }
        (_, _, _, Some(_)) => {
            return Err(CaseError::invalid(
                key,
                "a size list with `counts` fixes the number of particles: omit solid_fraction and area_fraction",
            ))
        }
        _ => {
            return Err(CaseError::invalid(
                key,
                "give exactly one of `count`, `solid_fraction` (0 < f < 1) and `area_fraction` (0 < f < 1)",
            ))
        }
    };
    // The expected number of particles, to refuse a fill that could not be held.
    let expected = match target {
        Target::Count(n) => n as f64,
        Target::SolidFraction(f) => {
            f * region.volume() / (4.0 / 3.0 * std::f64::consts::PI * sizes.mean_cube())
        }
        Target::AreaFraction(f) => {
            let (lo, hi) = sizes.bounds();
            let area = region.layer_area().unwrap_or(0.0);
            f * area / (std::f64::consts::PI * (lo * hi))
        }
    };
    if !(expected <= MAX_PARTICLES as f64) {
        return Err(CaseError::invalid(
            format!("{key}.{target_key}"),
            format!(
                "asks for about {expected:.3e} particles; a random fill holds at most \
                 {MAX_PARTICLES} (use a smaller region, fraction or count, or larger particles)"
            ),
        ));
    }
    if !(1..=MAX_ATTEMPTS).contains(&g.max_attempts) {
        return Err(CaseError::invalid(
            format!("{key}.max_attempts"),
            format!(
                "{} is out of range; allowed: 1 ..= {MAX_ATTEMPTS} trial positions per particle",
                g.max_attempts
            ),
        ));
    }
    if let Some(b) = &g.bands {
        if b.count == 0 {
            return Err(CaseError::invalid(
                format!("{key}.bands.count"),
                "must be >= 1",
            ));
        }
        if g.tag.checked_add(b.count - 1).is_none() {
            return Err(CaseError::invalid(
                format!("{key}.tag"),
                format!("tag + bands.count - 1 must not exceed {}", u32::MAX),
            ));
        }
    }
    let pour = g
        .pour
        .as_ref()
        .map(|p| pour(&format!("{key}.pour"), p))
        .transpose()?;
    Ok(RandomPlan {
        placement: generate::Placement {
            region,
            sizes,
            target,
            order: g.order,
            max_attempts: g.max_attempts,
            material: lookup.index(&format!("{key}.material"), &g.material)?,
            tag: g.tag,
        },
        target_key,
        pour,
    })
}

fn fraction(key: &str, f: f64) -> Result<(), CaseError> {
    if f.is_finite() && f > 0.0 && f < 1.0 {
        Ok(())
    } else {
        Err(CaseError::out_of_range(key, f, "0 < f < 1"))
    }
}

fn finite2(key: &str, a: &[f64; 2]) -> Result<(), CaseError> {
    for (i, x) in a.iter().enumerate() {
        check::finite(&format!("{key}[{i}]"), *x)?;
    }
    Ok(())
}

fn region(key: &str, r: &RegionSection) -> Result<Region, CaseError> {
    let built = match r {
        RegionSection::Box { min, max } => {
            finite3(&format!("{key}.min"), min)?;
            finite3(&format!("{key}.max"), max)?;
            Region::cuboid(v3(*min), v3(*max)).map_err(|m| (format!("{key}.max"), m))
        }
        RegionSection::Polygon {
            plane,
            vertices,
            span,
        } => {
            for (i, v) in vertices.iter().enumerate() {
                finite2(&format!("{key}.vertices[{i}]"), v)?;
            }
            finite2(&format!("{key}.span"), span)?;
            Region::polygon(plane.normal_axis(), vertices, *span)
                .map_err(|m| (format!("{key}.vertices"), m))
        }
        RegionSection::Polyhedron { planes } => {
            let mut hs = Vec::with_capacity(planes.len());
            for (i, p) in planes.iter().enumerate() {
                let k = format!("{key}.planes[{i}]");
                finite3(&format!("{k}.point"), &p.point)?;
                finite3(&format!("{k}.normal"), &p.normal)?;
                if !(v3(p.normal).norm() > 0.0) {
                    return Err(CaseError::invalid(
                        format!("{k}.normal"),
                        "must be a non-zero vector",
                    ));
                }
                hs.push(HalfSpace::through(v3(p.point), v3(p.normal)));
            }
            Region::polyhedron(&hs).map_err(|m| (format!("{key}.planes"), m))
        }
        RegionSection::Cylinder {
            base,
            axis,
            radius,
            height,
        } => {
            finite3(&format!("{key}.base"), base)?;
            finite3(&format!("{key}.axis"), axis)?;
            check::positive(&format!("{key}.radius"), *radius)?;
            check::positive(&format!("{key}.height"), *height)?;
            Region::cylinder(v3(*base), v3(*axis), *radius, *height)
                .map_err(|m| (format!("{key}.axis"), m))
        }
    };
    built.map_err(|(k, m)| CaseError::invalid(k, m))
}

/// A largest-over-smallest size ratio: finite and >= 1.
fn size_ratio(key: &str, ratio: f64) -> Result<(), CaseError> {
    if ratio >= 1.0 && ratio.is_finite() {
        Ok(())
    } else {
        Err(CaseError::out_of_range(
            key,
            ratio,
            ">= 1 (largest over smallest size)",
        ))
    }
}

/// The size distribution of `s`, radii = `scale` × the given sizes.
fn sizes(key: &str, s: &SizeSection, scale: f64) -> Result<SizeDistribution, CaseError> {
    let given = [
        s.uniform.is_some(),
        s.uniform_ratio.is_some(),
        s.gaussian.is_some(),
        s.gaussian_ratio.is_some(),
        s.list.is_some(),
    ];
    if given.iter().filter(|&&b| b).count() != 1 {
        return Err(CaseError::invalid(
            key,
            "give exactly one of `uniform = [lo, hi]`, `uniform_ratio = { mean, ratio }`, `gaussian = { mean, sd, min, max }`, `gaussian_ratio = { min, ratio }` and `list = [...]` (with `counts` or `fractions`)",
        ));
    }
    if let Some(g) = s.gaussian_ratio {
        check::positive(&format!("{key}.gaussian_ratio.min"), g.min)?;
        size_ratio(&format!("{key}.gaussian_ratio.ratio"), g.ratio)?;
        let (lo, hi) = (g.min * scale, g.min * g.ratio * scale);
        if hi == lo {
            return Ok(SizeDistribution::Uniform { lo, hi });
        }
        return Ok(SizeDistribution::Gaussian {
            mean: 0.5 * (lo + hi),
            sd: hi - lo,
            min: lo,
            max: hi,
            tails: g.tails,
        });
    }
    if let Some(u) = s.uniform_ratio {
        check::positive(&format!("{key}.uniform_ratio.mean"), u.mean)?;
        size_ratio(&format!("{key}.uniform_ratio.ratio"), u.ratio)?;
        let lo = 2.0 * u.mean / (u.ratio + 1.0);
        return Ok(SizeDistribution::Uniform {
            lo: lo * scale,
            hi: lo * u.ratio * scale,
        });
    }
    if s.list.is_none()
        && (s.counts.is_some() || s.fractions.is_some() || s.by != FractionBasis::Number)
    {
        return Err(CaseError::invalid(
            key,
            "`counts`, `fractions` and `by` belong to a `list`",
        ));
    }
    if let Some([lo, hi]) = s.uniform {
        check::positive(&format!("{key}.uniform[0]"), lo)?;
        check::positive(&format!("{key}.uniform[1]"), hi)?;
        if hi < lo {
            return Err(CaseError::invalid(
                format!("{key}.uniform"),
                format!("[{lo}, {hi}]: the second bound must be >= the first"),
            ));
        }
        return Ok(SizeDistribution::Uniform {
            lo: lo * scale,
            hi: hi * scale,
        });
    }
    if let Some(g) = &s.gaussian {
        let k = format!("{key}.gaussian");
        check::positive(&format!("{k}.sd"), g.sd)?;
        check::positive(&format!("{k}.min"), g.min)?;
        check::positive(&format!("{k}.max"), g.max)?;
        if g.max < g.min {
            return Err(CaseError::invalid(
                format!("{k}.max"),
                format!("{} must be >= min = {}", g.max, g.min),
            ));
        }
        if !(g.mean >= g.min && g.mean <= g.max) {
            return Err(CaseError::out_of_range(
                format!("{k}.mean"),
                g.mean,
                &format!("[min, max] = [{}, {}]", g.min, g.max),
            ));
        }
        return Ok(SizeDistribution::Gaussian {
            mean: g.mean * scale,
            sd: g.sd * scale,
            min: g.min * scale,
            max: g.max * scale,
            tails: g.tails,
        });
    }
    let list = s.list.as_ref().expect("one of the three is given");
    if list.is_empty() {
        return Err(CaseError::invalid(
            format!("{key}.list"),
            "must hold at least one size",
        ));
    }
    for (i, &r) in list.iter().enumerate() {
        check::positive(&format!("{key}.list[{i}]"), r)?;
    }
    let radii: Vec<f64> = list.iter().map(|r| r * scale).collect();
    let same_length = |what: &str, n: usize| {
        if n == list.len() {
            Ok(())
        } else {
            Err(CaseError::invalid(
                format!("{key}.{what}"),
                format!("has {n} entries; `list` has {}", list.len()),
            ))
        }
    };
    match (&s.counts, &s.fractions) {
        (Some(counts), None) => {
            same_length("counts", counts.len())?;
            if s.by != FractionBasis::Number {
                return Err(CaseError::invalid(
                    format!("{key}.by"),
                    "applies to `fractions`, not to `counts`",
                ));
            }
            if counts.iter().sum::<usize>() == 0 {
                return Err(CaseError::invalid(
                    format!("{key}.counts"),
                    "must add up to at least 1 particle",
                ));
            }
            Ok(SizeDistribution::Counts {
                radii,
                counts: counts.clone(),
            })
        }
        (None, Some(fractions)) => {
            same_length("fractions", fractions.len())?;
            for (i, &f) in fractions.iter().enumerate() {
                check::non_negative(&format!("{key}.fractions[{i}]"), f)?;
            }
            let sum: f64 = fractions.iter().sum();
            if (sum - 1.0).abs() > 1e-6 {
                return Err(CaseError::invalid(
                    format!("{key}.fractions"),
                    format!("add up to {sum}; they must add up to 1 (within 1e-6)"),
                ));
            }
            // Number fractions: by volume, n_i ∝ f_i / r_i³.
            let w: Vec<f64> = match s.by {
                FractionBasis::Number => fractions.clone(),
                FractionBasis::Volume => fractions
                    .iter()
                    .zip(&radii)
                    .map(|(f, r)| f / r.powi(3))
                    .collect(),
            };
            let total: f64 = w.iter().sum();
            Ok(SizeDistribution::Fractions {
                radii,
                fractions: w.iter().map(|x| x / total).collect(),
            })
        }
        _ => Err(CaseError::invalid(
            key,
            "a `list` needs exactly one of `counts` and `fractions`",
        )),
    }
}

fn pour(key: &str, p: &PourSection) -> Result<Pour, CaseError> {
    check::positive(&format!("{key}.max_time"), p.max_time)?;
    if let Some(t) = p.min_time {
        if !(t.is_finite() && t >= 0.0 && t <= p.max_time) {
            return Err(CaseError::out_of_range(
                format!("{key}.min_time"),
                t,
                &format!("[0, max_time = {}]", p.max_time),
            ));
        }
    }
    let kinetic_energy =
        match (p.kinetic_energy, p.kinetic_energy_ratio) {
            (Some(_), Some(_)) => return Err(CaseError::invalid(
                key,
                "give at most one of `kinetic_energy` (J per particle) and `kinetic_energy_ratio`",
            )),
            (Some(e), None) => {
                check::positive(&format!("{key}.kinetic_energy"), e)?;
                EnergyTolerance::Absolute(e)
            }
            (None, r) => {
                let r = r.unwrap_or(DEFAULT_KINETIC_ENERGY_RATIO);
                check::positive(&format!("{key}.kinetic_energy_ratio"), r)?;
                EnergyTolerance::Relative(r)
            }
        };
    if !(p.force_ratio > 0.0) {
        return Err(CaseError::out_of_range(
            format!("{key}.force_ratio"),
            p.force_ratio,
            "> 0",
        ));
    }
    Ok(Pour {
        max_time: p.max_time,
        min_time: p.min_time,
        kinetic_energy,
        force_ratio: p.force_ratio,
    })
}
