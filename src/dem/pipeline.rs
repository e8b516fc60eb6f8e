//! One DEM step in YADE's engine order (SPEC §3.9):
//! reset forces → contact detection and force–displacement law → gravity and external
//! (coupling) forces → local damping → leap-frog.
//!
//! Contacts: particle pairs from the Verlet list ([`BroadPhase`]) and (particle, wall
//! part) pairs from [`WallBroadPhase`], rebuilt together; each pair that overlaps goes
//! through the one [`resolve_contact`] (law of the contact, relative velocity at the
//! contact point, force and torque on both bodies), its persistent state found by a
//! merge walk against the previous contact list (both sorted the same way).
//!
//! [`DemPipeline`] owns only scratch buffers (the broad phase and a swap buffer for the
//! contact list); everything that evolves lives in [`DemState`], passed by reference, so
//! a checkpoint is a serialisation of the state alone.

use nalgebra::Vector3;

use super::dynamics::contact_law::{ContactLaw, LinearSpringDashpot};
use super::dynamics::integrator::{leap_frog, BlockedDofs, StepControl};
use super::geometry::broad_phase::BroadPhase;
use super::geometry::narrow_phase::{contact_sphere_sphere, ContactGeometry};
use super::geometry::wall_broad_phase::WallBroadPhase;
use super::geometry::walls::WallSet;
use super::setup::{DampingMass, DemSetup, FirstStepMode};
use super::state::{Contact, DemState, ParticleState};
use super::stats::{ContactForce, DemStats};

/// Scratch of the DEM step.
#[derive(Debug, Clone)]
pub struct DemPipeline {
    broad: BroadPhase,
    wall_broad: WallBroadPhase,
    walls: WallSet,
    swap: Vec<Contact>,
    blocked: BlockedDofs,
    stats: DemStats,
}

/// The second body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Partner {
    /// Another particle (index).
    Particle(usize),
    /// A wall (index), at rest.
    Wall(usize),
}

/// Walks the previous, sorted contact list alongside the new candidates (sorted the same
/// way) to find the persistent contact of a pair.
struct Persistent<'a> {
    old: &'a [Contact],
    k: usize,
}

impl<'a> Persistent<'a> {
    fn new(old: &'a [Contact]) -> Self {
        Persistent { old, k: 0 }
    }

    /// The previous contact of (a, b); keys must be asked for in increasing order.
    #[inline]
    fn find(&mut self, a: u32, b: u32) -> Option<&'a Contact> {
        let old = self.old;
        while self.k < old.len() && (old[self.k].a, old[self.k].b) < (a, b) {
            self.k += 1;
        }
        let c = old.get(self.k)?;
        (c.a == a && c.b == b).then_some(c)
    }
}

impl DemPipeline {
    /// Scratch for `setup`. `blocked_dofs` must have been validated (case loader).
    pub fn new(setup: &DemSetup) -> Self {
        let rmin = setup
            .particles
            .iter()
            .map(|p| p.radius)
            .fold(f64::INFINITY, f64::min);
        let skin = if rmin.is_finite() { 0.2 * rmin } else { 0.0 };
        DemPipeline {
            broad: BroadPhase::new(skin),
            wall_broad: WallBroadPhase::new(skin),
            walls: WallSet::new(&setup.walls),
            swap: Vec::new(),
            blocked: BlockedDofs::parse(&setup.blocked_dofs).unwrap_or_default(),
            stats: DemStats::default(),
        }
    }

    /// Statistics of the last step.
    pub fn stats(&self) -> DemStats {
        self.stats
    }

    /// Number of broad-phase rebuilds.
    pub fn neighbour_list_builds(&self) -> u64 {
        self.broad.builds()
    }

    /// The scene's walls as prepared for contact detection.
    pub fn walls(&self) -> &WallSet {
        &self.walls
    }

    /// Advance `state` by one step of `setup.dt`.
    pub fn step(&mut self, setup: &DemSetup, state: &mut DemState) {
        let dt = setup.dt;
        let first = state.step == 0;
        let suppress_damping = first && setup.first_step == FirstStepMode::Pfc;
        let p = &mut state.particles;
        let n = p.len();

        // Reset forces: gravity and the held external (coupling) force.
        for i in 0..n {
            p.force[i] = setup.gravity * p.mass[i] + p.external_force[i];
            p.torque[i] = Vector3::zeros();
        }

        let mut max_contact = 0.0f64;
        if self.broad.update(&p.position, &p.radius) {
            self.wall_broad
                .build(&self.walls, &p.position, &p.radius, &p.fixed);
        }

        // Particle–particle contacts.
        self.swap.clear();
        let mut old = Persistent::new(&state.contacts);
        for &(a, b) in self.broad.pairs() {
            let (ia, ib) = (a as usize, b as usize);
            if p.fixed[ia] && p.fixed[ib] {
                continue;
            }
            let Some(g) =
                contact_sphere_sphere(&p.position[ia], p.radius[ia], &p.position[ib], p.radius[ib])
            else {
                continue;
            };
            let c = resolve_contact(
                setup,
                p,
                suppress_damping,
                old.find(a, b),
                (a, b),
                Partner::Particle(ib),
                &g,
            );
            max_contact = max_contact.max(c.force_magnitude);
            self.swap.push(c);
        }
        std::mem::swap(&mut state.contacts, &mut self.swap);

        // Particle–wall contacts.
        self.swap.clear();
        let mut old = Persistent::new(&state.wall_contacts);
        for &(a, part) in self.wall_broad.pairs() {
            let ia = a as usize;
            let wall = self.walls.wall_of(part as usize);
            if !state.wall_enabled.get(wall).copied().unwrap_or(true) {
                continue;
            }
            let Some(g) = self
                .walls
                .contact(part as usize, &p.position[ia], p.radius[ia])
            else {
                continue;
            };
            let c = resolve_contact(
                setup,
                p,
                suppress_damping,
                old.find(a, part),
                (a, part),
                Partner::Wall(wall),
                &g,
            );
            max_contact = max_contact.max(c.force_magnitude);
            self.swap.push(c);
        }
        std::mem::swap(&mut state.wall_contacts, &mut self.swap);

        // Statistics on the unbalanced force (every force but local damping).
        let mut max_unbal = 0.0f64;
        for i in 0..n {
            if !p.fixed[i] {
                let mut f = p.force[i];
                for j in 0..3 {
                    if self.blocked.translation[j] {
                        f[j] = 0.0;
                    }
                }
                max_unbal = max_unbal.max(f.norm());
            }
        }

        let control = StepControl {
            dt,
            local_alpha: if suppress_damping {
                0.0
            } else {
                setup.damping.local_alpha
            },
            local_velocity: setup.damping.local_velocity,
            blocked: self.blocked,
            first,
            first_step: setup.first_step,
        };
        leap_frog(p, &control);

        let mut ke = 0.0;
        for i in 0..n {
            ke += 0.5 * p.mass[i] * p.velocity[i].norm_squared();
        }
        self.stats = DemStats {
            max_contact_force: max_contact,
            max_unbalanced_force: max_unbal,
            contacts: state.contacts.len() + state.wall_contacts.len(),
            kinetic_energy: ke,
        };
        state.time += dt;
        state.step += 1;
    }
}

/// Resolve one contact of particle `a` with `partner` (geometry `g`, previous state
/// `prev`): its law (kept from `prev`, or resolved now), the relative velocity at the
/// contact point, the force and torque on both bodies. Returns the contact to keep.
#[inline]
fn resolve_contact(
    setup: &DemSetup,
    p: &mut ParticleState,
    suppress_damping: bool,
    prev: Option<&Contact>,
    key: (u32, u32),
    partner: Partner,
    g: &ContactGeometry,
) -> Contact {
    let a = key.0 as usize;
    let params = match prev {
        Some(c) => c.params,
        None => new_contact_law(setup, p, a, partner),
    };
    let arm_a = g.normal * g.arm_a;
    let va = p.velocity[a] + p.angular_velocity[a].cross(&arm_a);
    let (v_rel, arm_b) = match partner {
        Partner::Particle(b) => {
            let arm_b = g.normal * -((p.position[b] - p.position[a]).norm() - g.arm_a);
            let vb = p.velocity[b] + p.angular_velocity[b].cross(&arm_b);
            (vb - va, arm_b)
        }
        Partner::Wall(_) => (-va, Vector3::zeros()),
    };
    let law = if suppress_damping {
        params.undamped()
    } else {
        params
    };
    let shear_old = prev.map(|c| c.shear).unwrap_or_else(Vector3::zeros);
    let f = law.force(&g.normal, g.overlap, &v_rel, &shear_old, setup.dt);
    p.force[a] += f.force;
    p.torque[a] += arm_a.cross(&f.force);
    if let Partner::Particle(b) = partner {
        p.force[b] -= f.force;
        p.torque[b] += arm_b.cross(&-f.force);
    }
    Contact {
        a: key.0,
        b: key.1,
        shear: f.shear,
        normal_force: f.normal,
        force_magnitude: f.force.norm(),
        params,
    }
}

/// The law of a new contact between particle `ia` and `partner` (SPEC §3.2 stiffness,
/// §3.3 friction, §3.4 c = β_v·2√(m_eq k)).
fn new_contact_law(setup: &DemSetup, p: &ParticleState, ia: usize, partner: Partner) -> ContactLaw {
    let pa = &setup.particles[ia];
    let mat_a = &setup.materials[pa.material];
    let ma = p.mass[ia];
    let (pair, m_eq) = match partner {
        Partner::Particle(ib) => {
            let mb = p.mass[ib];
            let pb = &setup.particles[ib];
            let pair = setup.stiffness.pair(
                pa.radius,
                mat_a,
                Some((pb.radius, &setup.materials[pb.material])),
                None,
                setup.friction_pp,
            );
            // A fixed partner acts like a wall for the equivalent mass.
            let m_eq = match (setup.damping.viscous_mass, pa.fixed, pb.fixed) {
                (_, false, true) => ma,
                (_, true, false) => mb,
                (DampingMass::Equivalent, _, _) => ma * mb / (ma + mb),
                (DampingMass::Particle, _, _) => ma.min(mb),
            };
            (pair, m_eq)
        }
        Partner::Wall(iw) => {
            let mw = &setup.materials[setup.walls[iw].material];
            (
                setup
                    .stiffness
                    .pair(pa.radius, mat_a, None, Some(mw), setup.friction_pw),
                ma,
            )
        }
    };
    let ratio = setup.damping.viscous_ratio;
    ContactLaw::LinearSpringDashpot(LinearSpringDashpot {
        kn: pair.kn,
        ks: pair.ks,
        friction: pair.friction,
        cn: ratio * 2.0 * (m_eq * pair.kn).sqrt(),
        cs: if setup.damping.viscous_tangential {
            ratio * 2.0 * (m_eq * pair.ks).sqrt()
        } else {
            0.0
        },
        clamp_tension: setup.damping.clamp_tension,
    })
}

/// Normal forces of the current contacts (walls numbered `particles + wall`; a particle
/// touching several parts of one wall, e.g. two faces of a container, has one record per
/// part).
pub fn contact_forces(state: &DemState, walls: &WallSet) -> Vec<ContactForce> {
    let n = state.particles.len();
    state
        .contacts
        .iter()
        .map(|c| ContactForce {
            a: c.a as usize,
            b: c.b as usize,
            normal_force: -c.normal_force,
        })
        .chain(state.wall_contacts.iter().map(|c| ContactForce {
            a: c.a as usize,
            b: n + walls.wall_of(c.b as usize),
            normal_force: -c.normal_force,
        }))
        .collect()
}
