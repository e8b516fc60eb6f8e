//! The initial-overlap check of a resolved scene (particle–particle and particle–wall).
//!
//! Pairs come from the broad phase (a cell grid, O(N)); walls are tested against every
//! particle, O(N·W), which is cheap for the few walls of a scene (10⁵ particles and six
//! planes: 6·10⁵ distance evaluations).

use crate::dem::geometry::broad_phase::BroadPhase;
use crate::dem::geometry::narrow_phase::{contact_sphere_sphere, contact_sphere_wall};
use crate::dem::setup::DemSetup;
use crate::error::CaseError;

/// Touching within this fraction of the smaller radius is not an overlap (rounding).
const TOLERANCE: f64 = 1e-9;

/// Refuse a scene whose particles overlap each other or a wall initially. `allowance[i]`
/// [m] is the overlap particle i may have (the contact overlaps of a poured, settled
/// packing; 0 for placed particles); a pair may overlap by the larger allowance of its
/// two particles. Touching within 1e-9 of the smaller radius is not an overlap.
pub fn check(setup: &DemSetup, allowance: &[f64]) -> Result<(), CaseError> {
    let pos: Vec<_> = setup.particles.iter().map(|p| p.position).collect();
    let rad: Vec<_> = setup.particles.iter().map(|p| p.radius).collect();
    let allowed = |i: usize| allowance.get(i).copied().unwrap_or(0.0);
    let mut bp = BroadPhase::new(0.0);
    bp.update(&pos, &rad);
    for &(a, b) in bp.pairs() {
        let (a, b) = (a as usize, b as usize);
        if let Some(g) = contact_sphere_sphere(&pos[a], rad[a], &pos[b], rad[b]) {
            if g.overlap > allowed(a).max(allowed(b)) + TOLERANCE * rad[a].min(rad[b]) {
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
                if g.overlap > allowed(a) + TOLERANCE * p.radius {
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
