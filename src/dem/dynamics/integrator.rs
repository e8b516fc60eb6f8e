//! Time integration: leap-frog (SPEC §3.6) with Cundall's local damping (SPEC §3.5).
//!
//!     a(t) = F(t)/m,  v(t+Δt/2) = v(t−Δt/2) + a(t)Δt,  x(t+Δt) = x(t) + v(t+Δt/2)Δt
//!
//! rotations analogous with ω̇ = M/I (spheres: orientation is not tracked). The first step
//! follows [`FirstStepMode`]. Local damping multiplies each acceleration component by
//! (1 − α sgn(a_j v_j)), v_j being the predicted v(t) (YADE 2023) or the lagged
//! v(t − Δt/2). Four particles at a time go through one kernel in the lanes of
//! [`crate::dem::lanes`] (the same bits as one by one; a test checks them against the
//! plain formula).
//!
//! One scheme, no trait: leap-frog is the scheme of YADE and PFC that every engine
//! combination is cross-checked against, and its variants (the first-step modes, the two
//! local-damping velocities) are settings of [`StepControl`]. An `Integrator` trait with
//! this single implementation was indirection without a second user, so it was removed.
//! A second scheme (e.g. velocity Verlet) would become a case-file choice the project's
//! way: an enum of schemes with one match arm each (as `ContactLaw`), not a trait.

use nalgebra::Vector3;
use rayon::prelude::*;

use wide::f64x4;

use crate::dem::lanes::{Real, V3};
use crate::dem::setup::{FirstStepMode, LocalDampingVelocity};
use crate::dem::state::ParticleState;

/// Degrees of freedom held fixed (YADE's `blockedDOFs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BlockedDofs {
    pub translation: [bool; 3],
    pub rotation: [bool; 3],
}

impl BlockedDofs {
    /// Parse YADE notation ("xyXYZ"); `None` for an unknown letter.
    pub fn parse(s: &str) -> Option<Self> {
        let mut b = BlockedDofs::default();
        for c in s.chars() {
            match c {
                'x' => b.translation[0] = true,
                'y' => b.translation[1] = true,
                'z' => b.translation[2] = true,
                'X' => b.rotation[0] = true,
                'Y' => b.rotation[1] = true,
                'Z' => b.rotation[2] = true,
                _ => return None,
            }
        }
        Some(b)
    }
}

/// Settings of one integration step.
#[derive(Debug, Clone, Copy)]
pub struct StepControl {
    pub dt: f64,
    /// Local damping coefficient α for this step (0 in a PFC first step).
    pub local_alpha: f64,
    pub local_velocity: LocalDampingVelocity,
    pub blocked: BlockedDofs,
    /// True for the very first step of a run.
    pub first: bool,
    pub first_step: FirstStepMode,
}

/// The factors of local damping, 1 − α sgn(a_j v_j) for sgn = 1, −1 and 0 (computed
/// once per step: 1 − α·1 = 1 − α and 1 − α·(−1) = 1 + α exactly, so the same bits as
/// the formula).
#[derive(Debug, Clone, Copy)]
struct DampingFactors {
    alpha: f64,
    shrink: f64,
    grow: f64,
}

impl DampingFactors {
    fn new(alpha: f64) -> Self {
        DampingFactors {
            alpha,
            shrink: 1.0 - alpha,
            grow: 1.0 + alpha,
        }
    }
}

/// What the leap-frog of one particle needs besides the particle (SPEC §3.5, §3.6).
#[derive(Debug, Clone, Copy)]
struct Kick {
    dt: f64,
    /// The velocity's time step: Δt, or Δt/2 in a YADE first step.
    kick: f64,
    damping: DampingFactors,
    velocity: LocalDampingVelocity,
    blocked: BlockedDofs,
}

/// A particle after its leap-frog: position, velocity, angular velocity, the squared
/// unbalanced force and the kinetic energy ½ m v².
struct Kicked<T> {
    x: V3<T>,
    v: V3<T>,
    w: V3<T>,
    unbalanced2: T,
    energy: T,
}

/// Local damping of the acceleration `a` of a body of velocity `v`: each component
/// times 1 − α sgn(a_j v_j), sgn(0) = 0 (and 0 for NaN) (SPEC §3.5), as selections (the
/// signs of a packing's accelerations are random, and a branch on each would be
/// mispredicted half the time).
#[inline(always)]
fn damp<T: Real>(a: V3<T>, v: V3<T>, c: &Kick) -> V3<T> {
    if c.damping.alpha == 0.0 {
        return a;
    }
    let (zero, one) = (T::splat(0.0), T::splat(1.0));
    let (shrink, grow) = (T::splat(c.damping.shrink), T::splat(c.damping.grow));
    let half_dt = T::splat(0.5 * c.dt);
    let component = |a: T, v: T| {
        let vj = match c.velocity {
            LocalDampingVelocity::Predicted => v + half_dt * a,
            LocalDampingVelocity::Lagged => v,
        };
        let s = a * vj;
        let m = T::select(s.gt(zero), shrink, one);
        a * T::select(zero.gt(s), grow, m)
    };
    V3::new(
        component(a.x, v.x),
        component(a.y, v.y),
        component(a.z, v.z),
    )
}

/// The leap-frog of one particle, or of four in lanes with the same bits
/// ([`crate::dem::lanes`]); a fixed one keeps its position and velocities (its
/// `unbalanced2` is meaningless).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn leap<T: Real>(
    c: &Kick,
    f: V3<T>,
    t: V3<T>,
    x: V3<T>,
    v: V3<T>,
    w: V3<T>,
    mass: T,
    inertia: T,
    fixed: T::Mask,
) -> Kicked<T> {
    let zero = T::splat(0.0);
    let (mut f, mut t) = (f, t);
    let b = &c.blocked;
    let block = |on: bool, x: &mut T| {
        if on {
            *x = zero;
        }
    };
    block(b.translation[0], &mut f.x);
    block(b.translation[1], &mut f.y);
    block(b.translation[2], &mut f.z);
    block(b.rotation[0], &mut t.x);
    block(b.rotation[1], &mut t.y);
    block(b.rotation[2], &mut t.z);
    // |F| with the blocked components left out, before damping.
    let unbalanced2 = f.norm_squared();
    let one = T::splat(1.0);
    let a = damp(f.scale(one / mass), v, c);
    let alpha_dot = damp(t.scale(one / inertia), w, c);
    let kick = T::splat(c.kick);
    let vk = V3::select(fixed, v, v + a.scale(kick));
    let wk = V3::select(fixed, w, w + alpha_dot.scale(kick));
    let xk = V3::select(fixed, x, x + vk.scale(T::splat(c.dt)));
    Kicked {
        x: xk,
        v: vk,
        w: wk,
        unbalanced2,
        energy: T::splat(0.5) * mass * vk.norm_squared(),
    }
}

/// Particles per parallel task of [`leap_frog`].
const CHUNK: usize = 512;

/// What [`leap_frog`] measures on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// max over free particles of |F_unbalanced| (the forces of the step, blocked
    /// directions left out) [N].
    pub max_unbalanced_force: f64,
    /// Translational kinetic energy after the step, Σ ½ m v² [J].
    pub kinetic_energy: f64,
}

/// One leap-frog step of every free particle (forces and torques of this step in `p`),
/// in parallel on the current rayon pool when `parallel`, in blocks of [`CHUNK`]
/// particles; each particle on its own and the energy summed block by block in block
/// order, so the same bits either way. `sums` is scratch (one entry per block).
pub fn leap_frog(
    p: &mut ParticleState,
    c: &StepControl,
    parallel: bool,
    sums: &mut Vec<(f64, f64)>,
) -> Motion {
    let dt = c.dt;
    let kick = if c.first && c.first_step == FirstStepMode::Yade {
        0.5 * dt
    } else {
        dt
    };
    let ParticleState {
        position,
        velocity,
        angular_velocity,
        mass,
        inertia,
        fixed,
        force,
        torque,
        ..
    } = p;
    let (mass, inertia, fixed, force, torque) = (&*mass, &*inertia, &*fixed, &*force, &*torque);
    let kc = Kick {
        dt,
        kick,
        damping: DampingFactors::new(c.local_alpha),
        velocity: c.local_velocity,
        blocked: c.blocked,
    };
    // Four particles at a time in lanes, the rest one by one; the statistics gathered
    // particle by particle in index order.
    let block = |base: usize,
                 x: &mut [Vector3<f64>],
                 v: &mut [Vector3<f64>],
                 w: &mut [Vector3<f64>]|
     -> (f64, f64) {
        let (mut unbalanced2, mut ke) = (0.0f64, 0.0f64);
        let len = x.len();
        let mut k = 0;
        let four = |a: &[f64], i: usize| f64x4::new([a[i], a[i + 1], a[i + 2], a[i + 3]]);
        while k + 4 <= len {
            let i = base + k;
            let fx: [bool; 4] = [fixed[i], fixed[i + 1], fixed[i + 2], fixed[i + 3]];
            let fixed_lanes =
                f64x4::new(fx.map(|f| if f { 1.0 } else { 0.0 })).gt(f64x4::splat(0.0));
            let r = leap(
                &kc,
                V3::gather(force, i),
                V3::gather(torque, i),
                V3::gather(x, k),
                V3::gather(v, k),
                V3::gather(w, k),
                four(mass, i),
                four(inertia, i),
                fixed_lanes,
            );
            r.x.scatter(x, k);
            r.v.scatter(v, k);
            r.w.scatter(w, k);
            let (u2, e) = (r.unbalanced2.to_array(), r.energy.to_array());
            for l in 0..4 {
                if !fx[l] {
                    unbalanced2 = unbalanced2.max(u2[l]);
                }
                ke += e[l];
            }
            k += 4;
        }
        for k in k..len {
            let i = base + k;
            let r = leap::<f64>(
                &kc,
                force[i].into(),
                torque[i].into(),
                x[k].into(),
                v[k].into(),
                w[k].into(),
                mass[i],
                inertia[i],
                fixed[i],
            );
            x[k] = r.x.into();
            v[k] = r.v.into();
            w[k] = r.w.into();
            if !fixed[i] {
                unbalanced2 = unbalanced2.max(r.unbalanced2);
            }
            ke += r.energy;
        }
        (unbalanced2, ke)
    };
    if parallel {
        position
            .par_chunks_mut(CHUNK)
            .zip(velocity.par_chunks_mut(CHUNK))
            .zip(angular_velocity.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(b, ((x, v), w))| block(b * CHUNK, x, v, w))
            .collect_into_vec(sums);
    } else {
        sums.clear();
        sums.extend(
            position
                .chunks_mut(CHUNK)
                .zip(velocity.chunks_mut(CHUNK))
                .zip(angular_velocity.chunks_mut(CHUNK))
                .enumerate()
                .map(|(b, ((x, v), w))| block(b * CHUNK, x, v, w)),
        );
    }
    let (unbalanced2, ke) = sums
        .iter()
        .fold((0.0f64, 0.0f64), |(u, e), &(bu, be)| (u.max(bu), e + be));
    Motion {
        max_unbalanced_force: unbalanced2.sqrt(),
        kinetic_energy: ke,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The leap-frog written plainly, one particle at a time, with sgn as the formula
    /// states it (SPEC §3.5, §3.6): what [`leap_frog`] must give bit for bit.
    fn plain(p: &mut ParticleState, c: &StepControl) -> (f64, f64) {
        let sgn = |x: f64| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        let kick = if c.first && c.first_step == FirstStepMode::Yade {
            0.5 * c.dt
        } else {
            c.dt
        };
        let damp = |a: &mut Vector3<f64>, v: &Vector3<f64>| {
            if c.local_alpha == 0.0 {
                return;
            }
            for j in 0..3 {
                let vj = match c.local_velocity {
                    LocalDampingVelocity::Predicted => v[j] + 0.5 * c.dt * a[j],
                    LocalDampingVelocity::Lagged => v[j],
                };
                a[j] *= 1.0 - c.local_alpha * sgn(a[j] * vj);
            }
        };
        // The energy summed by blocks of CHUNK particles, then the blocks in order.
        let (mut u2, mut ke, mut block) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..p.len() {
            if i % CHUNK == 0 && i > 0 {
                ke += block;
                block = 0.0;
            }
            if !p.fixed[i] {
                let (mut f, mut t) = (p.force[i], p.torque[i]);
                for j in 0..3 {
                    if c.blocked.translation[j] {
                        f[j] = 0.0;
                    }
                    if c.blocked.rotation[j] {
                        t[j] = 0.0;
                    }
                }
                u2 = u2.max(f.norm_squared());
                let mut a = f * (1.0 / p.mass[i]);
                let mut alpha = t * (1.0 / p.inertia[i]);
                damp(&mut a, &p.velocity[i]);
                damp(&mut alpha, &p.angular_velocity[i]);
                p.velocity[i] += a * kick;
                p.angular_velocity[i] += alpha * kick;
                let v = p.velocity[i];
                p.position[i] += v * c.dt;
            }
            block += 0.5 * p.mass[i] * p.velocity[i].norm_squared();
        }
        (u2, ke + block)
    }

    /// Four particles in lanes and the rest one by one give the bits of the plain
    /// leap-frog: fixed particles, blocked directions, both damping velocities, no
    /// damping, both first steps, zero and opposite-signed forces, on one thread and on
    /// a pool of two.
    #[test]
    fn lanes_give_the_bits_of_the_plain_leap_frog() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for trial in 0..300 {
            let n = rng.gen_range(1..1200);
            let v3 = |rng: &mut rand_chacha::ChaCha8Rng, s: f64| {
                if rng.gen_bool(0.1) {
                    Vector3::zeros()
                } else {
                    Vector3::new(
                        s * rng.gen_range(-1.0..1.0),
                        s * rng.gen_range(-1.0..1.0),
                        s * rng.gen_range(-1.0..1.0),
                    )
                }
            };
            let mut p = ParticleState::default();
            for _ in 0..n {
                let m = rng.gen_range(1e-6..1e-3);
                p.position.push(v3(&mut rng, 0.1));
                p.velocity.push(v3(&mut rng, 0.5));
                p.angular_velocity.push(v3(&mut rng, 50.0));
                p.radius.push(1e-3);
                p.mass.push(m);
                p.inertia.push(0.4 * m * 1e-6);
                p.material.push(0);
                p.fixed.push(rng.gen_bool(0.1));
                p.force.push(v3(&mut rng, 1e-2));
                p.torque.push(v3(&mut rng, 1e-5));
            }
            let letters = ["", "z", "yXZ", "xyzXYZ", "X"];
            let c = StepControl {
                dt: 1e-5,
                local_alpha: [0.0, 0.2, 0.7][rng.gen_range(0..3)],
                local_velocity: if rng.gen_bool(0.5) {
                    LocalDampingVelocity::Lagged
                } else {
                    LocalDampingVelocity::Predicted
                },
                blocked: BlockedDofs::parse(letters[rng.gen_range(0..letters.len())]).unwrap(),
                first: rng.gen_bool(0.3),
                first_step: if rng.gen_bool(0.5) {
                    FirstStepMode::Yade
                } else {
                    FirstStepMode::Pfc
                },
            };
            let mut expected = p.clone();
            let (u2, ke) = plain(&mut expected, &c);
            let parallel = trial % 2 == 1;
            let mut sums = Vec::new();
            let motion = if parallel {
                pool.install(|| leap_frog(&mut p, &c, true, &mut sums))
            } else {
                leap_frog(&mut p, &c, false, &mut sums)
            };
            let bits = |v: &[Vector3<f64>]| -> Vec<[u64; 3]> {
                v.iter()
                    .map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                    .collect()
            };
            assert_eq!(bits(&p.position), bits(&expected.position), "trial {trial}");
            assert_eq!(bits(&p.velocity), bits(&expected.velocity), "trial {trial}");
            assert_eq!(
                bits(&p.angular_velocity),
                bits(&expected.angular_velocity),
                "trial {trial}"
            );
            assert_eq!(motion.max_unbalanced_force.to_bits(), u2.sqrt().to_bits());
            assert_eq!(
                motion.kinetic_energy.to_bits(),
                ke.to_bits(),
                "trial {trial}"
            );
        }
    }
}
