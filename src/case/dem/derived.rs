//! Quantities derived from a resolved scene and reported in `summary.json`: contact
//! stiffnesses, masses, the critical time step and the dashpot stability limit.

use serde::Serialize;

use crate::dem::generate::GenerationReport;
use crate::dem::setup::{DemSetup, WallShape};

/// Derived quantities reported in `summary.json` (`derived`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// Normal stiffness of a particle–particle contact between the two smallest particles [N/m].
    pub kn_particle_particle: Option<f64>,
    /// Normal stiffness of a contact of the smallest particle with the first wall that is
    /// not a wall of spheres [N/m].
    pub kn_particle_wall: Option<f64>,
    /// Mass of each material's particles, smallest and largest [kg].
    pub mass: std::collections::BTreeMap<String, [f64; 2]>,
    /// Smallest mass of a free particle [kg].
    pub mass_min: f64,
    /// Largest contact stiffness [N/m].
    pub k_max: f64,
    /// Critical time step sqrt(m_min/k_max) (Itasca rule, SPEC §3.7 Eq. 2.41) [s].
    pub critical_dt: f64,
    /// Explicit-dashpot stability limit (2/ω_max)(√(1+ξ²) − ξ) with ω_max = 2√(k/m) (SPEC §3.4) [s].
    pub dashpot_dt_limit: f64,
    /// What each random generator reached: particles placed, solid fraction, trials,
    /// and the pour's settling time and criterion (absent without random generators).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub generation: Vec<GenerationReport>,
}

impl Derived {
    pub fn of(setup: &DemSetup) -> Self {
        // Per material index first (no name lookup per particle), then by name.
        let mut by_material: Vec<Option<[f64; 2]>> = vec![None; setup.materials.len()];
        let mut mass_min = f64::INFINITY;
        let mut imin = 0;
        // Fixed particles (walls of spheres) never move: they do not limit the time step,
        // unless every particle is fixed.
        let any_free = setup.particles.iter().any(|p| !p.fixed);
        for (i, p) in setup.particles.iter().enumerate() {
            let m = setup.mass(i);
            let e = by_material[p.material].get_or_insert([m, m]);
            e[0] = e[0].min(m);
            e[1] = e[1].max(m);
            if m < mass_min && (!p.fixed || !any_free) {
                mass_min = m;
                imin = i;
            }
        }
        let mut mass = std::collections::BTreeMap::new();
        for (k, e) in by_material.into_iter().enumerate() {
            if let Some(e) = e {
                mass.insert(setup.materials[k].name.clone(), e);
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
        let pw = setup
            .walls
            .iter()
            .find(|w| !matches!(w.shape, WallShape::Spheres { .. }))
            .map(|w| {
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
            generation: setup.generation.clone(),
        }
    }
}
