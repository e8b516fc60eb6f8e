//! The initial-overlap check of a resolved scene (particle–particle and particle–wall).
//!
//! Particle pairs come from the broad phase (a cell grid, O(N)); particle–wall pairs from
//! the wall broad phase (wall parts on a cell grid), so a scene of many facets costs
//! O(N + parts) as well.

use crate::dem::geometry::broad_phase::BroadPhase;
use crate::dem::geometry::narrow_phase::contact_sphere_sphere;
use crate::dem::geometry::wall_broad_phase::WallBroadPhase;
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::DemSetup;
use crate::error::CaseError;

/// Touching within this fraction of the smaller radius is not an overlap (rounding).
const TOLERANCE: f64 = 1e-9;

/// Refuse a scene whose particles overlap each other or a wall initially. `allowance[i]`
/// [m] is the overlap particle i may have (the contact overlaps of a poured, settled
/// packing; 0 for placed particles); a pair may overlap by the larger allowance of its
/// two particles. Touching within 1e-9 of the smaller radius is not an overlap. Fixed
/// particles may overlap one another (they never touch) and are not tested against walls
/// (they never touch them either).
pub fn check(setup: &DemSetup, allowance: &[f64]) -> Result<(), CaseError> {
    let pos: Vec<_> = setup.particles.iter().map(|p| p.position).collect();
    let rad: Vec<_> = setup.particles.iter().map(|p| p.radius).collect();
    let allowed = |i: usize| allowance.get(i).copied().unwrap_or(0.0);
    let mut bp = BroadPhase::new(0.0);
    bp.update(&pos, &rad, false);
    for &(a, b) in bp.pairs() {
        let (a, b) = (a as usize, b as usize);
        if setup.particles[a].fixed && setup.particles[b].fixed {
            continue;
        }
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
    let walls = WallSet::new(&setup.walls);
    let fixed: Vec<_> = setup.particles.iter().map(|p| p.fixed).collect();
    let mut wbp = WallBroadPhase::new(0.0);
    wbp.build(&walls, &pos, &rad, &fixed);
    for &(a, part) in wbp.pairs() {
        let (a, part) = (a as usize, part as usize);
        let p = &setup.particles[a];
        if let Some(g) = walls.contact(part, &p.position, p.radius) {
            if g.overlap > allowed(a) + TOLERANCE * p.radius {
                return Err(CaseError::invalid(
                    format!("dem.walls[{}]", walls.wall_of(part)),
                    format!(
                        "particle {a} overlaps this wall by {:.3e} m initially; move it or set dem.allow_initial_overlap = true",
                        g.overlap
                    ),
                ));
            }
        }
    }
    Ok(())
}
