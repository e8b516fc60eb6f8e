//! A batch of particle–particle slots, resolved four at a time.
//!
//! [`FirstBody::block`](super::FirstBody) walks its particles' slots in the lists' order
//! and adds each result to the forces in that order; the results themselves depend on
//! nothing the walk changes (positions and velocities are fixed during the pass, each
//! slot holds its own history). So the walk takes them from a batch computed ahead: the
//! next [`BATCH`] slots, their touching pairs packed into lanes, the geometry and the
//! contact kernel ([`resolve_pair`]) run four pairs per instruction, each slot's history
//! written back. Every pair gets the bits it gets alone ([`crate::dem::lanes`]).
//!
//! The walk meets only the touching slots: the batch hands them out in slot order
//! ([`Batch::next_below`], [`Batch::take`]). A slot apart would add zeros to the sums,
//! which changes no value, so leaving it out keeps the sums' bits as well; it saves
//! the walk the read-modify-write of a second particle's force for each slot apart
//! (in a poured packing, most candidate pairs of the neighbour list do not touch).
//!
//! The batch lives on the stack of the walk (a few kilobytes): nothing is allocated, and
//! each thread's blocks have their own.

use nalgebra::Vector3;
use wide::f64x4;

use super::{FirstBody, Pair};
use crate::dem::dynamics::contact_law::linear_spring_dashpot::LinearLanes;
use crate::dem::dynamics::pair_kernel::{resolve_pair, PairMotion};
use crate::dem::geometry::narrow_phase::sphere_sphere;
use crate::dem::lanes::{Real, BATCH, V3};
use crate::dem::state::Contact;

type Lanes = [f64; BATCH];
type Lanes3 = [[f64; BATCH]; 3];

/// The slots `..end` of a block (indices into its slot slice) tested, the touching ones
/// of the last `BATCH` in lanes `0..n` with their results, the walk at lane `next`.
pub(super) struct Batch {
    end: usize,
    n: usize,
    next: usize,
    /// Per lane, its slot and second particle.
    slot: [u32; BATCH],
    b: [u32; BATCH],
    // Inputs per lane.
    d: Lanes3,
    dist2: Lanes,
    ra: Lanes,
    rb: Lanes,
    va: Lanes3,
    wa: Lanes3,
    vb: Lanes3,
    wb: Lanes3,
    shear_old: Lanes3,
    kn: Lanes,
    ks: Lanes,
    friction: Lanes,
    cn: Lanes,
    cs: Lanes,
    /// 1 where the law clamps tension, 0 where not.
    clamp: Lanes,
    // Results per lane.
    force: Lanes3,
    torque_a: Lanes3,
    torque_b: Lanes3,
    shear: Lanes3,
    normal: Lanes,
}

#[inline(always)]
fn put(c: &mut Lanes3, l: usize, v: &Vector3<f64>) {
    c[0][l] = v.x;
    c[1][l] = v.y;
    c[2][l] = v.z;
}

#[inline(always)]
fn get<const N: usize>(c: &[[f64; N]; 3], l: usize) -> Vector3<f64> {
    Vector3::new(c[0][l], c[1][l], c[2][l])
}

#[inline(always)]
fn lanes(a: &Lanes, k: usize) -> f64x4 {
    f64x4::new([a[k], a[k + 1], a[k + 2], a[k + 3]])
}

impl Batch {
    /// An empty batch (every slot asked for triggers a fill).
    pub(super) fn new() -> Self {
        let z = [0.0; BATCH];
        let z3 = [z; 3];
        Batch {
            end: 0,
            n: 0,
            next: 0,
            slot: [0; BATCH],
            b: [0; BATCH],
            d: z3,
            dist2: z,
            ra: z,
            rb: z,
            va: z3,
            wa: z3,
            vb: z3,
            wb: z3,
            shear_old: z3,
            kn: z,
            ks: z,
            friction: z,
            cn: z,
            cs: z,
            clamp: z,
            force: z3,
            torque_a: z3,
            torque_b: z3,
            shear: z3,
            normal: z,
        }
    }

    /// The next touching slot of the block's `slots` (its first particles below `end`,
    /// the block's end) not tested yet by the walk, if it lies below `limit`: the slots are
    /// tested (and the touching ones resolved) a batch at a time as the walk needs them.
    /// Crossing slots (second particle ≥ `end`) are not the batch's.
    #[inline(always)]
    pub(super) fn next_below(
        &mut self,
        fb: &FirstBody<'_>,
        end: usize,
        slots: &mut [Contact],
        limit: usize,
    ) -> Option<usize> {
        loop {
            if self.next < self.n {
                let t = self.slot[self.next] as usize;
                return (t < limit).then_some(t);
            }
            if self.end >= limit {
                return None;
            }
            self.fill(fb, end, slots, self.end);
        }
    }

    /// The slot [`Batch::next_below`] gave: its second particle and its result.
    #[inline(always)]
    pub(super) fn take(&mut self) -> (usize, Pair) {
        let l = self.next;
        self.next += 1;
        let force_a = get(&self.force, l);
        (
            self.b[l] as usize,
            Pair {
                force_a,
                torque_a: get(&self.torque_a, l),
                force_b: -force_a,
                torque_b: get(&self.torque_b, l),
            },
        )
    }

    /// Resolve slots `s..s + BATCH` (or to the end of `slots`).
    ///
    /// In two passes. The first tests every slot and packs the touching ones into lanes
    /// without a branch on the outcome (touching and apart slots come in a random
    /// pattern that a branch would mispredict about half the time): each slot's
    /// separation is written to the next free lane, and the lane is taken only if the
    /// pair touches. A slot whose pair has just touched or just separated (rare) has
    /// its law fixed or its history emptied there, as [`FirstBody::touching`] does. The
    /// second pass gathers the rest of the inputs of the touching lanes.
    // Called once per BATCH slots; kept out of the walk, whose loop then keeps its
    // sums in registers.
    #[inline(never)]
    fn fill(&mut self, fb: &FirstBody<'_>, end: usize, slots: &mut [Contact], s: usize) {
        let p = fb.p;
        self.end = (s + BATCH).min(slots.len());
        self.next = 0;
        let mut n = 0;
        for (t, c) in (s..).zip(&mut slots[s..self.end]) {
            let (ia, ib) = (c.a as usize, c.b as usize);
            let (ra, rb) = (p.radius[ia], p.radius[ib]);
            let (d, dist2, meets) = fb.separation(ia, c);
            // Crossing slots (second particle past the block) are not the batch's.
            let own = ib < end;
            if own & (meets != c.is_active()) {
                fb.contact_changed(ia, c);
            }
            let touching = own & meets;
            put(&mut self.d, n, &d);
            self.dist2[n] = dist2;
            self.ra[n] = ra;
            self.rb[n] = rb;
            self.slot[n] = t as u32;
            self.b[n] = c.b;
            n += usize::from(touching);
        }
        self.n = n;
        for l in 0..n {
            let c = &slots[self.slot[l] as usize];
            let (ia, ib) = (c.a as usize, c.b as usize);
            // Every touching slot has its law (set in the first pass).
            let law = fb.law(c);
            put(&mut self.va, l, &p.velocity[ia]);
            put(&mut self.wa, l, &p.angular_velocity[ia]);
            put(&mut self.vb, l, &p.velocity[ib]);
            put(&mut self.wb, l, &p.angular_velocity[ib]);
            put(&mut self.shear_old, l, &c.shear);
            self.kn[l] = law.kn;
            self.ks[l] = law.ks;
            self.friction[l] = law.friction;
            self.cn[l] = law.cn;
            self.cs[l] = law.cs;
            self.clamp[l] = if law.clamp_tension { 1.0 } else { 0.0 };
        }
        // Lanes past `n` in the last group of four hold the inputs of an earlier fill
        // (or zeros): computed and never read.
        let dt = f64x4::splat(fb.setup.dt);
        for k in (0..n).step_by(4) {
            let g = sphere_sphere(
                V3::load(&self.d, k),
                lanes(&self.dist2, k),
                lanes(&self.ra, k),
                lanes(&self.rb, k),
            );
            let motion = PairMotion {
                va: V3::load(&self.va, k),
                wa: V3::load(&self.wa, k),
                vb: V3::load(&self.vb, k),
                wb: V3::load(&self.wb, k),
            };
            let law = LinearLanes {
                kn: lanes(&self.kn, k),
                ks: lanes(&self.ks, k),
                friction: lanes(&self.friction, k),
                cn: lanes(&self.cn, k),
                cs: lanes(&self.cs, k),
                clamp_tension: lanes(&self.clamp, k).gt(f64x4::splat(0.0)),
            };
            let r = resolve_pair(&g, &motion, &law, V3::load(&self.shear_old, k), dt);
            r.force.store(&mut self.force, k);
            r.torque_a.store(&mut self.torque_a, k);
            r.torque_b.store(&mut self.torque_b, k);
            r.shear.store(&mut self.shear, k);
            self.normal[k..k + 4].copy_from_slice(&r.normal.to_array());
        }
        for l in 0..n {
            let c = &mut slots[self.slot[l] as usize];
            c.shear = get(&self.shear, l);
            c.normal_force = self.normal[l];
        }
    }
}
