//! One DEM step in YADE's engine order (SPEC §3.9):
//! reset forces → contact detection and force–displacement law → gravity and external
//! (coupling) forces → local damping → leap-frog.
//!
//! Contacts: particle pairs from the Verlet list ([`BroadPhase`]) and (particle, wall
//! part) pairs from [`WallBroadPhase`], rebuilt together. The state keeps one contact
//! slot per candidate pair ([`Contact`], sorted as the lists), so between rebuilds a
//! step updates the slots in place; at a rebuild the touching contacts are carried to
//! the new lists by a merge walk. Each particle i visits its slots as the first body, in
//! the lists' order (particles k > i by index, then wall parts), and runs the one
//! kernel of each overlapping pair (its law, kept from when it first touched
//! or fixed now; the relative velocity at the contact point; the force and torques).
//! The force on particle i is summed in two parts, in a fixed order:
//!
//! * F_a(i) = gravity + the held external force, then its slots as the first body, in
//!   the lists' order;
//! * F_b(i) = from zero, what each slot with i as the second body puts on i, in partner
//!   order (particles j < i by index);
//!
//! and F(i) = F_a(i) + F_b(i) (torques alike). The step visits the particles in index
//! order, each slot adding its share to F_b of its second particle at once (every j < i
//! has passed before i is finished). Inside a rayon pool of T > 1 threads (`bench dem
//! --threads`, `run --threads`) the particles are cut into T blocks of consecutive
//! indices holding about as many slots each, and each block runs that same loop on its
//! own thread. A slot whose second particle lies in a later block ("crossing": few,
//! along the cuts, since particles are numbered along a space-filling curve) is resolved
//! first, on its own (the crossing slots in parallel too), and its results kept; each
//! block then starts F_b of its particles from the crossing shares (partners in earlier
//! blocks, so first in partner order) and takes the kept result wherever its loop meets
//! a crossing slot. Every force is thus
//! the same sum in the same order as on one thread: the results are the same bits on 1
//! and on T threads.
//!
//! The walk takes the particle–particle results from a [`batch::Batch`] computed ahead:
//! the next 32 slots, their touching pairs four to an instruction (the kernels are
//! generic over [`crate::dem::lanes::Real`]); each pair gets the bits it gets alone and
//! the walk adds them in its own order, so batching changes no bit either. The walk
//! meets only the touching slots (a slot apart would add zeros, which change no sum).
//!
//! [`DemPipeline`] owns only scratch buffers (the broad phases, the slot lists, the
//! blocks and their crossing slots); everything that evolves lives in
//! [`DemState`], passed by reference, so a checkpoint is a serialisation of the state
//! alone. Once the sizes are stable a step allocates nothing.

mod batch;

use nalgebra::Vector3;

use super::dynamics::contact_law::{ContactLaw, LinearSpringDashpot};
use super::dynamics::integrator::{leap_frog, BlockedDofs, StepControl};
use super::dynamics::pair_kernel::{resolve_pair, PairMotion};
use super::geometry::broad_phase::BroadPhase;
use super::geometry::narrow_phase::{sphere_sphere, spheres_touch, ContactGeometry};
use super::geometry::wall_broad_phase::WallBroadPhase;
use super::geometry::walls::WallSet;
use super::setup::{DampingMass, DemSetup, FirstStepMode};
use super::state::{Contact, DemState, ParticleState};
use super::stats::{ContactForce, DemStats};
use batch::Batch;

/// The result of a touching particle–particle slot this step: the force and torque on
/// its first particle and the share of its second.
#[derive(Debug, Clone, Copy)]
struct Pair {
    force_a: Vector3<f64>,
    torque_a: Vector3<f64>,
    force_b: Vector3<f64>,
    torque_b: Vector3<f64>,
}

/// The cut of the particles into blocks for a step on several threads, with the
/// crossing slots (see the module documentation). Made for the current slot lists and
/// thread count.
#[derive(Debug, Clone, Default)]
struct Blocks {
    threads: usize,
    /// Block k holds particles `bounds[k]..bounds[k + 1]`.
    bounds: Vec<usize>,
    /// The crossing slots (indices into the particle slots), in slot order; those of
    /// block k as the first body are `cross[cross_start[k]..cross_start[k + 1]]`.
    cross: Vec<u32>,
    cross_start: Vec<usize>,
    /// Per crossing slot, its result this step (`None`: apart).
    result: Vec<Option<Pair>>,
    /// Particle i's crossing slots as the second body, in partner order:
    /// `second[second_start[i]..second_start[i + 1]]` (indices into `cross`).
    second_start: Vec<u32>,
    second: Vec<u32>,
}

impl Blocks {
    /// Blocks for `threads` threads over the slots listed by `a_start` (particle slot
    /// ranges) with second particles `b`.
    fn new(threads: usize, a_start: &[u32], slots: &[Contact]) -> Self {
        let n = a_start.len() - 1;
        let total = slots.len();
        let mut bounds = vec![0usize];
        for k in 1..threads {
            let target = (total * k / threads) as u32;
            let i = a_start[..n].partition_point(|&s| s < target);
            bounds.push(i.max(*bounds.last().unwrap_or(&0)).min(n));
        }
        bounds.push(n);
        let mut cross = Vec::new();
        let mut cross_start = Vec::with_capacity(threads + 1);
        for k in 0..threads {
            cross_start.push(cross.len());
            let (lo, hi) = (bounds[k], bounds[k + 1]);
            let slot_range = a_start[lo] as usize..a_start[hi] as usize;
            for s in slot_range {
                if slots[s].b as usize >= hi {
                    cross.push(s as u32);
                }
            }
        }
        cross_start.push(cross.len());
        let mut second_start = Vec::new();
        starts(
            &mut second_start,
            n,
            cross.iter().map(|&s| slots[s as usize].b),
        );
        // `cross` is in slot order, so each particle's list fills in increasing a.
        let mut second = vec![0u32; cross.len()];
        let mut fill = second_start.clone();
        for (x, &s) in cross.iter().enumerate() {
            let b = slots[s as usize].b as usize;
            second[fill[b] as usize] = x as u32;
            fill[b] += 1;
        }
        Blocks {
            threads,
            bounds,
            result: vec![None; cross.len()],
            cross,
            cross_start,
            second_start,
            second,
        }
    }
}

/// Scratch of the DEM step.
#[derive(Debug, Clone)]
pub struct DemPipeline {
    broad: BroadPhase,
    wall_broad: WallBroadPhase,
    walls: WallSet,
    /// The slots of particle i as the first body: `a_start[i]..a_start[i + 1]`.
    a_start: Vec<u32>,
    /// The blocks of a step on several threads (`None` until one runs, and after the
    /// lists change).
    blocks: Option<Blocks>,
    /// Its wall slots: `wall_start[i]..wall_start[i + 1]`.
    wall_start: Vec<u32>,
    /// Per block of the leap-frog, its statistics.
    block_sums: Vec<(f64, f64)>,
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

/// The slots of `pairs` (sorted), carrying the touching contacts of `slots` (sorted
/// alike) over, in place: the touching slots are first packed to the front, then the
/// new slots are filled from the back, each taking its old contact when the keys meet.
/// Every touching pair is among the new pairs (it overlaps, so it lies within reach), so
/// at any point at least as many new slots as old touching ones remain to be written,
/// and a slot is only written once its old content has been read. A touching contact
/// missing from the new pairs could only come from a state that was not made by these
/// lists; it is dropped.
fn remap(slots: &mut Vec<Contact>, pairs: &[(u32, u32)]) {
    let mut kept = 0;
    for k in 0..slots.len() {
        if slots[k].is_active() {
            slots[kept] = slots[k];
            kept += 1;
        }
    }
    slots.truncate(kept);
    if pairs.len() > slots.capacity() {
        // Exactly: a doubling growth would keep up to twice the slots' memory.
        slots.reserve_exact(pairs.len() - kept);
    }
    slots.resize(pairs.len().max(kept), Contact::inactive(0, 0));
    let mut q = kept;
    for j in (0..pairs.len()).rev() {
        let (a, b) = pairs[j];
        // Old contacts past this key are not among the new pairs: drop them.
        while q > 0 && (slots[q - 1].a, slots[q - 1].b) > (a, b) {
            q -= 1;
        }
        slots[j] = if q > 0 && (slots[q - 1].a, slots[q - 1].b) == (a, b) {
            q -= 1;
            slots[q]
        } else {
            Contact::inactive(a, b)
        };
    }
    slots.truncate(pairs.len());
}

/// `v[i]..v[i + 1]`: the range of key i in a list sorted by `keys` (n keys).
fn starts(v: &mut Vec<u32>, n: usize, keys: impl Iterator<Item = u32>) {
    v.clear();
    v.resize(n + 1, 0);
    for k in keys {
        v[k as usize + 1] += 1;
    }
    for i in 0..n {
        v[i + 1] += v[i];
    }
}

/// Whether `slots` are those of `pairs` (same length and end keys: the slots were made
/// from these lists and nothing but a step changes them).
fn aligned(slots: &[Contact], pairs: &[(u32, u32)]) -> bool {
    slots.len() == pairs.len()
        && slots.first().map(|c| (c.a, c.b)) == pairs.first().copied()
        && slots.last().map(|c| (c.a, c.b)) == pairs.last().copied()
}

impl DemPipeline {
    /// Scratch for `setup` and the particles of `state` (the skin of the neighbour
    /// lists is a fifth of the smallest radius). `blocked_dofs` must have been validated
    /// (case loader).
    pub fn new(setup: &DemSetup, state: &DemState) -> Self {
        let rmin = state
            .particles
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let skin = if rmin.is_finite() { 0.2 * rmin } else { 0.0 };
        DemPipeline {
            broad: BroadPhase::new(skin),
            wall_broad: WallBroadPhase::new(skin),
            walls: WallSet::new(&setup.walls),
            a_start: Vec::new(),
            blocks: None,
            wall_start: Vec::new(),
            block_sums: Vec::new(),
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

    /// The first-body slot lists of the current pairs (see the fields).
    fn list_slots(&mut self, n: usize) {
        let pairs = self.broad.pairs();
        starts(&mut self.a_start, n, pairs.iter().map(|p| p.0));
        starts(
            &mut self.wall_start,
            n,
            self.wall_broad.pairs().iter().map(|p| p.0),
        );
        self.blocks = None;
    }

    /// Advance `state` by one step of `setup.dt`.
    pub fn step(&mut self, setup: &DemSetup, state: &mut DemState) {
        let dt = setup.dt;
        let first = state.step == 0;
        let suppress_damping = first && setup.first_step == FirstStepMode::Pfc;
        let n = state.particles.len();
        let parallel = rayon::current_thread_index().is_some() && rayon::current_num_threads() > 1;

        let rebuilt =
            self.broad
                .update(&state.particles.position, &state.particles.radius, parallel);
        if rebuilt {
            let p = &state.particles;
            self.wall_broad
                .build(&self.walls, &p.position, &p.radius, &p.fixed);
        }
        if rebuilt
            || !aligned(&state.contacts, self.broad.pairs())
            || !aligned(&state.wall_contacts, self.wall_broad.pairs())
        {
            remap(&mut state.contacts, self.broad.pairs());
            remap(&mut state.wall_contacts, self.wall_broad.pairs());
            self.list_slots(n);
        }
        let threads = if parallel {
            rayon::current_num_threads()
        } else {
            1
        };
        if threads > 1 && self.blocks.as_ref().map(|b| b.threads) != Some(threads) {
            self.blocks = Some(Blocks::new(threads, &self.a_start, &state.contacts));
        }

        // Each particle and its slots as the first body. The force and torque arrays are
        // taken out of the state for the pass (no copy), so the rest of the particles can
        // be read while they are written.
        let mut force = std::mem::take(&mut state.particles.force);
        let mut torque = std::mem::take(&mut state.particles.torque);
        let first_body = FirstBody {
            setup,
            p: &state.particles,
            walls: &self.walls,
            enabled: &state.wall_enabled,
            a_start: &self.a_start,
            wall_start: &self.wall_start,
            suppress_damping,
        };
        let (max_force2, contacts) = match self.blocks.as_mut().filter(|_| threads > 1) {
            None => first_body.block(
                0,
                &mut state.contacts,
                &mut state.wall_contacts,
                &mut force,
                &mut torque,
                Crossing::NONE,
            ),
            Some(blocks) => first_body.blocks(
                blocks,
                &mut state.contacts,
                &mut state.wall_contacts,
                &mut force,
                &mut torque,
            ),
        };
        state.particles.force = force;
        state.particles.torque = torque;
        let p = &mut state.particles;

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
        // With the statistics of the unbalanced force (every force but local damping)
        // and the kinetic energy.
        let motion = leap_frog(p, &control, parallel, &mut self.block_sums);
        self.stats = DemStats {
            // Of the squared magnitudes (sqrt is monotonic and correctly rounded: the
            // same value as the largest magnitude).
            max_contact_force: max_force2.sqrt(),
            max_unbalanced_force: motion.max_unbalanced_force,
            contacts,
            kinetic_energy: motion.kinetic_energy,
        };
        state.time += dt;
        state.step += 1;
    }
}

/// The crossing slots a block meets (see the module documentation): the kept results
/// of its own crossing slots as the first body, in slot order, and, for its particles
/// as second bodies, the lists into all kept results.
#[derive(Clone, Copy)]
struct Crossing<'a> {
    own: &'a [Option<Pair>],
    /// Their slots (indices into the step's whole slot list).
    own_slots: &'a [u32],
    /// Its particles' lists (`second_start` indexed by particle, into `results`).
    second_start: &'a [u32],
    second: &'a [u32],
    results: &'a [Option<Pair>],
}

impl Crossing<'_> {
    /// A block without crossing slots (the whole scene on one thread).
    const NONE: Crossing<'static> = Crossing {
        own: &[],
        own_slots: &[],
        second_start: &[],
        second: &[],
        results: &[],
    };
}

/// Each particle and its slots as the first body (see the module documentation).
struct FirstBody<'a> {
    setup: &'a DemSetup,
    p: &'a ParticleState,
    walls: &'a WallSet,
    enabled: &'a [bool],
    a_start: &'a [u32],
    wall_start: &'a [u32],
    suppress_damping: bool,
}

impl FirstBody<'_> {
    /// The step on several threads: the crossing slots first, then every block on its
    /// own thread. Returns what [`FirstBody::block`] returns, for all particles.
    fn blocks(
        &self,
        blocks: &mut Blocks,
        slots: &mut [Contact],
        wall_slots: &mut [Contact],
        force: &mut [Vector3<f64>],
        torque: &mut [Vector3<f64>],
    ) -> (f64, usize) {
        let (max, count) = {
            let Blocks {
                threads,
                cross,
                result,
                ..
            } = &mut *blocks;
            self.resolve_crossing(*threads, 0, cross, result, slots)
        };
        let (m, c) = self.split(
            &*blocks,
            0,
            blocks.threads,
            slots,
            wall_slots,
            force,
            torque,
        );
        (max.max(m), count + c)
    }

    /// The crossing slots `cross` (indices into `slots`, in slot order), their results
    /// into `result`, in parallel: halved on the rayon pool `parts` times (a crossing
    /// slot is resolved on its own, so any cut of the list gives the same results).
    /// Returns the largest squared contact force and the number of touching ones.
    fn resolve_crossing(
        &self,
        parts: usize,
        first: usize,
        cross: &[u32],
        result: &mut [Option<Pair>],
        slots: &mut [Contact],
    ) -> (f64, usize) {
        if parts > 1 && cross.len() > 64 {
            let mid = cross.len() / 2;
            // Slots of the first half lie before the first slot of the second.
            let cut = cross[mid] as usize - first;
            let (s0, s1) = slots.split_at_mut(cut);
            let (r0, r1) = result.split_at_mut(mid);
            let (c0, c1) = cross.split_at(mid);
            let (x, y) = rayon::join(
                || self.resolve_crossing(parts / 2, first, c0, r0, s0),
                || self.resolve_crossing(parts - parts / 2, first + cut, c1, r1, s1),
            );
            return (x.0.max(y.0), x.1 + y.1);
        }
        let (mut max, mut count) = (0.0f64, 0usize);
        for (r, &s) in result.iter_mut().zip(cross) {
            let c = &mut slots[s as usize - first];
            *r = self.pair(c.a as usize, c);
            if let Some(r) = r {
                max = max.max(r.force_a.norm_squared());
                count += 1;
            }
        }
        (max, count)
    }

    /// Blocks `k0..k1` of `blocks` (their slots and arrays given), halved on the rayon
    /// pool down to single blocks (no allocation).
    #[allow(clippy::too_many_arguments)]
    fn split(
        &self,
        blocks: &Blocks,
        k0: usize,
        k1: usize,
        slots: &mut [Contact],
        wall_slots: &mut [Contact],
        force: &mut [Vector3<f64>],
        torque: &mut [Vector3<f64>],
    ) -> (f64, usize) {
        let b = &blocks.bounds;
        if k1 - k0 == 1 {
            let mine = blocks.cross_start[k0]..blocks.cross_start[k1];
            let crossing = Crossing {
                own: &blocks.result[mine.clone()],
                own_slots: &blocks.cross[mine],
                second_start: &blocks.second_start,
                second: &blocks.second,
                results: &blocks.result,
            };
            return self.block(b[k0], slots, wall_slots, force, torque, crossing);
        }
        let mid = (k0 + k1) / 2;
        let cut = (self.a_start[b[mid]] - self.a_start[b[k0]]) as usize;
        let wall_cut = (self.wall_start[b[mid]] - self.wall_start[b[k0]]) as usize;
        let (s0, s1) = slots.split_at_mut(cut);
        let (w0, w1) = wall_slots.split_at_mut(wall_cut);
        let (f0, f1) = force.split_at_mut(b[mid] - b[k0]);
        let (t0, t1) = torque.split_at_mut(b[mid] - b[k0]);
        let (x, y) = rayon::join(
            || self.split(blocks, k0, mid, s0, w0, f0, t0),
            || self.split(blocks, mid, k1, s1, w1, f1, t1),
        );
        (x.0.max(y.0), x.1 + y.1)
    }

    /// Particles `base..base + force.len()`, whose slots are `slots` and `wall_slots`,
    /// in index order: F_b of each from zero (after the kept shares of `crossing`), each
    /// slot's share added to its second particle at once, then F = F_a + F_b. Returns the
    /// largest squared contact force and the number of touching slots (crossing slots
    /// not counted: [`FirstBody::blocks`] counts them).
    fn block(
        &self,
        base: usize,
        slots: &mut [Contact],
        wall_slots: &mut [Contact],
        force: &mut [Vector3<f64>],
        torque: &mut [Vector3<f64>],
        crossing: Crossing<'_>,
    ) -> (f64, usize) {
        let (p, n) = (self.p, force.len());
        let end = base + n;
        // F_b and its torque: from zero, the shares of partners in earlier blocks first.
        for (k, (f, t)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
            let (mut fb, mut tb) = (Vector3::zeros(), Vector3::zeros());
            if !crossing.second_start.is_empty() {
                let i = base + k;
                let list = crossing.second_start[i] as usize..crossing.second_start[i + 1] as usize;
                for &x in &crossing.second[list] {
                    if let Some(r) = &crossing.results[x as usize] {
                        fb += r.force_b;
                        tb += r.torque_b;
                    }
                }
            }
            *f = fb;
            *t = tb;
        }
        let (mut max, mut count) = (0.0f64, 0usize);
        let mut own = crossing.own.iter().zip(crossing.own_slots).peekable();
        let s_base = self.a_start[base] as usize;
        let w_base = self.wall_start[base] as usize;
        let mut batch = Batch::new();
        for ia in base..end {
            let mut fi = self.setup.gravity * p.mass[ia];
            if let Some(e) = p.external_force.get(ia) {
                fi += e;
            }
            let mut ti = Vector3::zeros();
            // The touching slots of ia in slot order: the batch's and the crossing ones
            // (resolved before the blocks) merged.
            let limit = self.a_start[ia + 1] as usize - s_base;
            loop {
                let tb = batch.next_below(self, end, slots, limit);
                let tc = own
                    .peek()
                    .map(|&(_, &g)| g as usize - s_base)
                    .filter(|&t| t < limit);
                let r = match (tb, tc) {
                    (None, None) => break,
                    (Some(b), c) if c.map_or(true, |c| b < c) => {
                        let (ib, r) = batch.take();
                        force[ib - base] += r.force_b;
                        torque[ib - base] += r.torque_b;
                        max = max.max(r.force_a.norm_squared());
                        count += 1;
                        r
                    }
                    _ => match own.next() {
                        Some((Some(r), _)) => *r,
                        _ => continue,
                    },
                };
                fi += r.force_a;
                ti += r.torque_a;
            }
            let range =
                self.wall_start[ia] as usize - w_base..self.wall_start[ia + 1] as usize - w_base;
            for c in &mut wall_slots[range] {
                let wall = self.walls.wall_of(c.b as usize);
                let g = if self.enabled.get(wall).copied().unwrap_or(true) {
                    self.walls
                        .contact(c.b as usize, &p.position[ia], p.radius[ia])
                } else {
                    None
                };
                let Some(g) = g else {
                    if c.is_active() {
                        *c = Contact::inactive(c.a, c.b);
                    }
                    continue;
                };
                let r = resolve_wall(self.setup, p, self.suppress_damping, c, wall, &g);
                fi += r.force;
                ti += r.torque_a;
                max = max.max(r.force.norm_squared());
                count += 1;
            }
            let k = ia - base;
            force[k] = fi + force[k];
            torque[k] = ti + torque[k];
        }
        (max, count)
    }

    /// The particle–particle slot `c` of particle `ia` (as the first body) whose pair has
    /// just touched (its law fixed now) or just separated (its history emptied).
    #[cold]
    #[inline(never)]
    fn contact_changed(&self, ia: usize, c: &mut Contact) {
        if c.is_active() {
            *c = Contact::inactive(c.a, c.b);
        } else {
            // A new contact: no shear history (an inactive slot holds zeros).
            c.params = new_contact_law(self.setup, self.p, ia, Partner::Particle(c.b as usize));
        }
    }

    /// The separation of the pair of slot `c` of particle `ia` (as the first body):
    /// d = x_b − x_a, |d|², and whether the spheres meet (and are not both fixed).
    #[inline(always)]
    fn separation(&self, ia: usize, c: &Contact) -> (Vector3<f64>, f64, bool) {
        let p = self.p;
        let ib = c.b as usize;
        let d = p.position[ib] - p.position[ia];
        let dist2 = d.norm_squared();
        let meets = spheres_touch(dist2, p.radius[ia], p.radius[ib]) & !(p.fixed[ia] & p.fixed[ib]);
        (d, dist2, meets)
    }

    /// The law a touching slot applies this step (undamped in a PFC first step).
    #[inline(always)]
    fn law(&self, c: &Contact) -> LinearSpringDashpot {
        let law = if self.suppress_damping {
            c.params.undamped()
        } else {
            c.params
        };
        match law {
            ContactLaw::LinearSpringDashpot(law) => law,
            ContactLaw::Apart => unreachable!("a touching slot without a law"),
        }
    }

    /// Whether the particle–particle slot `c` of particle `ia` (as the first body)
    /// touches: then d = x_b − x_a, |d|² and its law ([`FirstBody::law`]; fixed now if
    /// the pair has just touched); if not, the slot is emptied.
    #[inline(always)]
    fn touching(
        &self,
        ia: usize,
        c: &mut Contact,
    ) -> Option<(Vector3<f64>, f64, LinearSpringDashpot)> {
        let (d, dist2, meets) = self.separation(ia, c);
        if meets != c.is_active() {
            self.contact_changed(ia, c);
        }
        meets.then(|| (d, dist2, self.law(c)))
    }

    /// The particle–particle slot `c` of particle `ia` as the first body, on its own
    /// (the crossing slots; [`batch::Batch`] resolves the others, with the same bits):
    /// its result if the pair touches (the slot updated), `None` if not (a slot that has
    /// just separated is emptied).
    fn pair(&self, ia: usize, c: &mut Contact) -> Option<Pair> {
        let p = self.p;
        let ib = c.b as usize;
        let (d, dist2, law) = self.touching(ia, c)?;
        let g = sphere_sphere(d.into(), dist2, p.radius[ia], p.radius[ib]);
        let motion = PairMotion {
            va: p.velocity[ia].into(),
            wa: p.angular_velocity[ia].into(),
            vb: p.velocity[ib].into(),
            wb: p.angular_velocity[ib].into(),
        };
        let r = resolve_pair(&g, &motion, &law.lanes(), c.shear.into(), self.setup.dt);
        c.shear = r.shear.into();
        c.normal_force = r.normal;
        let force_a: Vector3<f64> = r.force.into();
        Some(Pair {
            force_a,
            torque_a: r.torque_a.into(),
            force_b: -force_a,
            torque_b: r.torque_b.into(),
        })
    }
}

/// A resolved particle–wall contact: the force and torque on the particle.
struct Resolved {
    force: Vector3<f64>,
    torque_a: Vector3<f64>,
}

/// Resolve the contact of wall slot `c` (particle `c.a` with wall `wall`, at rest;
/// geometry `g`): its law (kept from when it first touched, or fixed now if the slot was
/// apart), the velocity of the contact point, the new shear and normal force (written to
/// the slot), the force and the torque on the particle.
#[inline(always)]
fn resolve_wall(
    setup: &DemSetup,
    p: &ParticleState,
    suppress_damping: bool,
    c: &mut Contact,
    wall: usize,
    g: &ContactGeometry,
) -> Resolved {
    let a = c.a as usize;
    if !c.is_active() {
        // A new contact: no shear history (an inactive slot holds zeros).
        c.params = new_contact_law(setup, p, a, Partner::Wall(wall));
    }
    let arm_a = g.normal * g.arm_a;
    let va = p.velocity[a] + p.angular_velocity[a].cross(&arm_a);
    let f = if suppress_damping {
        c.params
            .undamped()
            .force(&g.normal, g.overlap, &-va, &c.shear, setup.dt)
    } else {
        c.params
            .force(&g.normal, g.overlap, &-va, &c.shear, setup.dt)
    };
    c.shear = f.shear;
    c.normal_force = f.normal;
    Resolved {
        force: f.force,
        torque_a: arm_a.cross(&f.force),
    }
}

/// The law of a new contact between particle `ia` and `partner` (SPEC §3.2 stiffness,
/// §3.3 friction, §3.4 c = β_v·2√(m_eq k)).
fn new_contact_law(setup: &DemSetup, p: &ParticleState, ia: usize, partner: Partner) -> ContactLaw {
    let mat_a = &setup.materials[p.material[ia] as usize];
    let ma = p.mass[ia];
    let (pair, m_eq) = match partner {
        Partner::Particle(ib) => {
            let mb = p.mass[ib];
            let pair = setup.stiffness.pair(
                p.radius[ia],
                mat_a,
                Some((p.radius[ib], &setup.materials[p.material[ib] as usize])),
                None,
                setup.friction_pp,
            );
            // A fixed partner acts like a wall for the equivalent mass.
            let m_eq = match (setup.damping.viscous_mass, p.fixed[ia], p.fixed[ib]) {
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
                    .pair(p.radius[ia], mat_a, None, Some(mw), setup.friction_pw),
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The in-place remap gives what a merge into a fresh list gives: every touching
    /// contact carried to its pair with its history, every other new slot apart.
    #[test]
    fn remap_in_place_carries_every_touching_contact() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for trial in 0..200 {
            let universe: Vec<(u32, u32)> = (0..60u32)
                .flat_map(|a| (a + 1..a + 4).map(move |b| (a, b)))
                .collect();
            let old_pairs: Vec<(u32, u32)> = universe
                .iter()
                .copied()
                .filter(|_| rng.gen_bool(0.5))
                .collect();
            let mut slots: Vec<Contact> = old_pairs
                .iter()
                .map(|&(a, b)| {
                    let mut c = Contact::inactive(a, b);
                    if rng.gen_bool(0.6) {
                        c.params = ContactLaw::LinearSpringDashpot(LinearSpringDashpot {
                            kn: 1.0,
                            ks: 1.0,
                            friction: 0.5,
                            cn: 0.0,
                            cs: 0.0,
                            clamp_tension: false,
                        });
                        c.shear = Vector3::new(f64::from(a), f64::from(b), rng.gen());
                        c.normal_force = -rng.gen::<f64>();
                    }
                    c
                })
                .collect();
            // New pairs: every touching pair, and others (in or not in the old list).
            let new_pairs: Vec<(u32, u32)> = universe
                .iter()
                .copied()
                .filter(|k| {
                    slots.iter().any(|c| c.is_active() && (c.a, c.b) == *k) || rng.gen_bool(0.4)
                })
                .collect();
            let expected: Vec<Contact> = new_pairs
                .iter()
                .map(|&(a, b)| {
                    slots
                        .iter()
                        .find(|c| c.is_active() && (c.a, c.b) == (a, b))
                        .copied()
                        .unwrap_or_else(|| Contact::inactive(a, b))
                })
                .collect();
            remap(&mut slots, &new_pairs);
            assert_eq!(slots, expected, "trial {trial}");
        }
    }
}
