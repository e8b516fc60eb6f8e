//! The initial-overlap check of a resolved scene (particle–particle and particle–wall).

use crate::dem::geometry::broad_phase::BroadPhase;
use crate::dem::geometry::narrow_phase::contact_sphere_sphere;
use crate::dem::geometry::wall_broad_phase::WallBroadPhase;
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::DemSetup;
use crate::error::CaseError;

/// Refuse a scene whose particles overlap each other or a wall initially (touching
/// within 1e-9 of the smaller radius is not an overlap). Fixed particles may overlap one
/// another (they never touch) and are not tested against walls (they never touch them
/// either).
pub fn check(setup: &DemSetup) -> Result<(), CaseError> {
    let pos: Vec<_> = setup.particles.iter().map(|p| p.position).collect();
    let rad: Vec<_> = setup.particles.iter().map(|p| p.radius).collect();
    // Touching within rounding is not an overlap.
    let tol = 1e-9;
    let mut bp = BroadPhase::new(0.0);
    bp.update(&pos, &rad);
    for &(a, b) in bp.pairs() {
        let (a, b) = (a as usize, b as usize);
        if setup.particles[a].fixed && setup.particles[b].fixed {
            continue;
        }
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
    let walls = WallSet::new(&setup.walls);
    let fixed: Vec<_> = setup.particles.iter().map(|p| p.fixed).collect();
    let mut wbp = WallBroadPhase::new(0.0);
    wbp.build(&walls, &pos, &rad, &fixed);
    for &(a, part) in wbp.pairs() {
        let (a, part) = (a as usize, part as usize);
        let p = &setup.particles[a];
        if let Some(g) = walls.contact(part, &p.position, p.radius) {
            if g.overlap > tol * p.radius {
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
