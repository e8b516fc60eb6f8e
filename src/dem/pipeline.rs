//! One DEM step in YADE's engine order (SPEC §3.9):
//! reset forces → contact detection and force–displacement law → gravity and external
//! (coupling) forces → local damping → leap-frog.
//!
//! Contacts: particle pairs from the Verlet list ([`BroadPhase`]) and (particle, wall
//! part) pairs from [`WallBroadPhase`], rebuilt together. The state keeps one contact
//! slot per candidate pair ([`Contact`], sorted as the lists), so between rebuilds a
//! step updates the slots in place; at a rebuild the touching contacts are carried to
//! the new lists by a merge walk. A step runs in two passes:
//!
//! 1. every slot: the one [`resolve_contact`] of the pair if it overlaps (its law, kept
//!    from when it first touched or fixed now; the relative velocity at the contact
//!    point; the force and the torques on both bodies, written to the slot's scratch);
//! 2. every particle: gravity + the held external force + the contributions of its
//!    slots, in the order of its partners (particles by index, then wall parts), listed
//!    at the rebuild.
//!
//! Neither pass writes what another slot or particle reads, so both (and the leap-frog)
//! run in parallel when the step is called inside a rayon pool of several threads
//! (`bench dem --threads`); each force is summed in the same order whatever the thread
//! count, so the results are the same bits on 1 and on T threads, and the same as
//! summing contact by contact in pair order.
//!
//! [`DemPipeline`] owns only scratch buffers (the broad phases, the partner lists, the
//! per-slot forces and a swap buffer for the slots); everything that evolves lives in
//! [`DemState`], passed by reference, so a checkpoint is a serialisation of the state
//! alone. Once the sizes are stable a step allocates nothing.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::dynamics::contact_law::{ContactLaw, LinearSpringDashpot};
use super::dynamics::integrator::{leap_frog, BlockedDofs, StepControl};
use super::geometry::broad_phase::BroadPhase;
use super::geometry::narrow_phase::{contact_sphere_sphere, ContactGeometry};
use super::geometry::wall_broad_phase::WallBroadPhase;
use super::geometry::walls::WallSet;
use super::setup::{DampingMass, DemSetup, FirstStepMode};
use super::state::{Contact, DemState, ParticleState};
use super::stats::{ContactForce, DemStats};

/// Slots and particles per parallel task.
const CHUNK: usize = 1024;

/// Bit of a partner-list entry: the particle is the slot's `b`.
const SIDE_B: u32 = 1 << 31;

/// What one slot contributes this step (zero when not touching).
#[derive(Debug, Clone, Copy, Default)]
struct SlotForce {
    /// Force on `a` [N] (−force on a particle `b`).
    force: Vector3<f64>,
    /// Torque on `a` [N m].
    torque_a: Vector3<f64>,
    /// Torque on a particle `b` [N m].
    torque_b: Vector3<f64>,
    active: bool,
}

/// Scratch of the DEM step.
#[derive(Debug, Clone)]
pub struct DemPipeline {
    broad: BroadPhase,
    wall_broad: WallBroadPhase,
    walls: WallSet,
    swap: Vec<Contact>,
    /// Per particle–particle slot, this step's contribution.
    pp_force: Vec<SlotForce>,
    /// Per wall slot.
    pw_force: Vec<SlotForce>,
    /// Partner lists: the slots of particle i are `partners[partner_start[i]..
    /// partner_start[i + 1]]` (slot index, `SIDE_B` set when i is the slot's `b`).
    partner_start: Vec<u32>,
    partners: Vec<u32>,
    /// The wall slots of particle i are `wall_start[i]..wall_start[i + 1]`.
    wall_start: Vec<u32>,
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

/// Walks the previous, sorted slots alongside the new pairs (sorted the same way) to find
/// the persistent contact of a pair.
struct Persistent<'a> {
    old: &'a [Contact],
    k: usize,
}

impl<'a> Persistent<'a> {
    fn new(old: &'a [Contact]) -> Self {
        Persistent { old, k: 0 }
    }

    /// The previous slot of (a, b); keys must be asked for in increasing order.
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

/// The slots of `pairs`, carrying the touching contacts of `slots` (sorted alike) over.
fn remap(slots: &mut Vec<Contact>, swap: &mut Vec<Contact>, pairs: &[(u32, u32)]) {
    std::mem::swap(slots, swap);
    slots.clear();
    let mut old = Persistent::new(swap);
    slots.extend(pairs.iter().map(|&(a, b)| match old.find(a, b) {
        Some(c) if c.active => *c,
        _ => Contact::inactive(a, b),
    }));
}

/// Whether `slots` are those of `pairs` (same length and end keys: the slots were made
/// from these lists and nothing but a step changes them).
fn aligned(slots: &[Contact], pairs: &[(u32, u32)]) -> bool {
    slots.len() == pairs.len()
        && slots.first().map(|c| (c.a, c.b)) == pairs.first().copied()
        && slots.last().map(|c| (c.a, c.b)) == pairs.last().copied()
}

/// Run `f` on matching chunks of `slots` and `out` (chunk index, slots, out), in
/// parallel or not, and combine the per-chunk (max force, active count).
fn over_slots<F>(parallel: bool, slots: &mut [Contact], out: &mut [SlotForce], f: F) -> (f64, usize)
where
    F: Fn(usize, &mut [Contact], &mut [SlotForce]) -> (f64, usize) + Sync,
{
    let combine = |x: (f64, usize), y: (f64, usize)| (x.0.max(y.0), x.1 + y.1);
    if parallel {
        slots
            .par_chunks_mut(CHUNK)
            .zip(out.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (s, o))| f(c * CHUNK, s, o))
            .reduce(|| (0.0, 0), combine)
    } else {
        slots
            .chunks_mut(CHUNK)
            .zip(out.chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (s, o))| f(c * CHUNK, s, o))
            .fold((0.0, 0), combine)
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
            pp_force: Vec::new(),
            pw_force: Vec::new(),
            partner_start: Vec::new(),
            partners: Vec::new(),
            wall_start: Vec::new(),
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

    /// The partner lists of the current pairs (see the fields).
    fn list_partners(&mut self, n: usize) {
        let pairs = self.broad.pairs();
        self.partner_start.clear();
        self.partner_start.resize(n + 1, 0);
        for &(a, b) in pairs {
            self.partner_start[a as usize + 1] += 1;
            self.partner_start[b as usize + 1] += 1;
        }
        for i in 0..n {
            self.partner_start[i + 1] += self.partner_start[i];
        }
        self.partners.clear();
        self.partners.resize(2 * pairs.len(), 0);
        // Pairs are sorted by (a, b): the pairs (j, i) with j < i come before (i, k), so
        // each list fills in increasing partner order.
        let mut fill = self.partner_start.clone();
        for (k, &(a, b)) in pairs.iter().enumerate() {
            self.partners[fill[a as usize] as usize] = k as u32;
            fill[a as usize] += 1;
            self.partners[fill[b as usize] as usize] = k as u32 | SIDE_B;
            fill[b as usize] += 1;
        }
        self.wall_start.clear();
        self.wall_start.resize(n + 1, 0);
        for &(a, _) in self.wall_broad.pairs() {
            self.wall_start[a as usize + 1] += 1;
        }
        for i in 0..n {
            self.wall_start[i + 1] += self.wall_start[i];
        }
    }

    /// Advance `state` by one step of `setup.dt`.
    pub fn step(&mut self, setup: &DemSetup, state: &mut DemState) {
        let dt = setup.dt;
        let first = state.step == 0;
        let suppress_damping = first && setup.first_step == FirstStepMode::Pfc;
        let n = state.particles.len();
        let parallel = rayon::current_thread_index().is_some() && rayon::current_num_threads() > 1;

        let rebuilt = self
            .broad
            .update(&state.particles.position, &state.particles.radius);
        if rebuilt {
            let p = &state.particles;
            self.wall_broad
                .build(&self.walls, &p.position, &p.radius, &p.fixed);
        }
        if rebuilt
            || !aligned(&state.contacts, self.broad.pairs())
            || !aligned(&state.wall_contacts, self.wall_broad.pairs())
        {
            remap(&mut state.contacts, &mut self.swap, self.broad.pairs());
            remap(
                &mut state.wall_contacts,
                &mut self.swap,
                self.wall_broad.pairs(),
            );
            self.pp_force.clear();
            self.pp_force
                .resize(self.broad.pairs().len(), SlotForce::default());
            self.pw_force.clear();
            self.pw_force
                .resize(self.wall_broad.pairs().len(), SlotForce::default());
            self.list_partners(n);
        }

        // Pass 1: the slots.
        let p = &state.particles;
        let (max_pp, count_pp) = over_slots(
            parallel,
            &mut state.contacts,
            &mut self.pp_force,
            |_, slots, out| {
                let mut max = 0.0f64;
                let mut count = 0usize;
                for (c, o) in slots.iter_mut().zip(out.iter_mut()) {
                    let (ia, ib) = (c.a as usize, c.b as usize);
                    let g = if p.fixed[ia] && p.fixed[ib] {
                        None
                    } else {
                        contact_sphere_sphere(
                            &p.position[ia],
                            p.radius[ia],
                            &p.position[ib],
                            p.radius[ib],
                        )
                    };
                    let Some(g) = g else {
                        *c = Contact::inactive(c.a, c.b);
                        o.active = false;
                        continue;
                    };
                    let prev = c.active.then_some(*c);
                    let (contact, magnitude) = resolve_contact(
                        setup,
                        p,
                        suppress_damping,
                        prev.as_ref(),
                        (c.a, c.b),
                        Partner::Particle(ib),
                        &g,
                        o,
                    );
                    *c = contact;
                    max = max.max(magnitude);
                    count += 1;
                }
                (max, count)
            },
        );
        let walls = &self.walls;
        let enabled = &state.wall_enabled;
        let (max_pw, count_pw) = over_slots(
            parallel,
            &mut state.wall_contacts,
            &mut self.pw_force,
            |_, slots, out| {
                let mut max = 0.0f64;
                let mut count = 0usize;
                for (c, o) in slots.iter_mut().zip(out.iter_mut()) {
                    let ia = c.a as usize;
                    let wall = walls.wall_of(c.b as usize);
                    let g = if enabled.get(wall).copied().unwrap_or(true) {
                        walls.contact(c.b as usize, &p.position[ia], p.radius[ia])
                    } else {
                        None
                    };
                    let Some(g) = g else {
                        *c = Contact::inactive(c.a, c.b);
                        o.active = false;
                        continue;
                    };
                    let prev = c.active.then_some(*c);
                    let (contact, magnitude) = resolve_contact(
                        setup,
                        p,
                        suppress_damping,
                        prev.as_ref(),
                        (c.a, c.b),
                        Partner::Wall(wall),
                        &g,
                        o,
                    );
                    *c = contact;
                    max = max.max(magnitude);
                    count += 1;
                }
                (max, count)
            },
        );

        // Pass 2: the particles' resultants.
        let p = &mut state.particles;
        let (pp, pw) = (&self.pp_force, &self.pw_force);
        let (starts, partners, wall_start) =
            (&self.partner_start, &self.partners, &self.wall_start);
        let (mass, external) = (&p.mass, &p.external_force);
        let gravity = setup.gravity;
        let sum = |base: usize, force: &mut [Vector3<f64>], torque: &mut [Vector3<f64>]| {
            for (k, (f, t)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
                let i = base + k;
                let mut fi = gravity * mass[i] + external[i];
                let mut ti = Vector3::zeros();
                for &e in &partners[starts[i] as usize..starts[i + 1] as usize] {
                    let s = &pp[(e & !SIDE_B) as usize];
                    if !s.active {
                        continue;
                    }
                    if e & SIDE_B == 0 {
                        fi += s.force;
                        ti += s.torque_a;
                    } else {
                        fi -= s.force;
                        ti += s.torque_b;
                    }
                }
                for s in &pw[wall_start[i] as usize..wall_start[i + 1] as usize] {
                    if s.active {
                        fi += s.force;
                        ti += s.torque_a;
                    }
                }
                *f = fi;
                *t = ti;
            }
        };
        if parallel {
            p.force
                .par_chunks_mut(CHUNK)
                .zip(p.torque.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (f, t))| sum(c * CHUNK, f, t));
        } else {
            sum(0, &mut p.force, &mut p.torque);
        }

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
        leap_frog(p, &control, parallel);

        let mut ke = 0.0;
        for i in 0..n {
            ke += 0.5 * p.mass[i] * p.velocity[i].norm_squared();
        }
        self.stats = DemStats {
            max_contact_force: max_pp.max(max_pw),
            max_unbalanced_force: max_unbal,
            contacts: count_pp + count_pw,
            kinetic_energy: ke,
        };
        state.time += dt;
        state.step += 1;
    }
}

/// Resolve one contact of particle `a` with `partner` (geometry `g`, previous state
/// `prev`): its law (kept from `prev`, or resolved now), the relative velocity at the
/// contact point, the force and torque on both bodies (written to `out`). Returns the
/// contact to keep and the magnitude of its force.
#[inline]
#[allow(clippy::too_many_arguments)]
fn resolve_contact(
    setup: &DemSetup,
    p: &ParticleState,
    suppress_damping: bool,
    prev: Option<&Contact>,
    key: (u32, u32),
    partner: Partner,
    g: &ContactGeometry,
    out: &mut SlotForce,
) -> (Contact, f64) {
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
    out.force = f.force;
    out.torque_a = arm_a.cross(&f.force);
    if let Partner::Particle(_) = partner {
        out.torque_b = arm_b.cross(&-f.force);
    }
    out.active = true;
    (
        Contact {
            a: key.0,
            b: key.1,
            active: true,
            shear: f.shear,
            normal_force: f.normal,
            params,
        },
        f.force.norm(),
    )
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
        .active_contacts()
        .map(|c| ContactForce {
            a: c.a as usize,
            b: c.b as usize,
            normal_force: -c.normal_force,
        })
        .chain(state.active_wall_contacts().map(|c| ContactForce {
            a: c.a as usize,
            b: n + walls.wall_of(c.b as usize),
            normal_force: -c.normal_force,
        }))
        .collect()
}
