//! Time integration: leap-frog (SPEC §3.6) with Cundall's local damping (SPEC §3.5).
//!
//!     a(t) = F(t)/m,  v(t+Δt/2) = v(t−Δt/2) + a(t)Δt,  x(t+Δt) = x(t) + v(t+Δt/2)Δt
//!
//! rotations analogous with ω̇ = M/I (spheres: orientation is not tracked). The first step
//! follows [`FirstStepMode`]. Local damping multiplies each acceleration component by
//! (1 − α sgn(a_j v_j)), v_j being the predicted v(t) (YADE 2023) or the lagged
//! v(t − Δt/2).
//!
//! One scheme, no trait: leap-frog is the scheme of YADE and PFC that every engine
//! combination is cross-checked against, and its variants (the first-step modes, the two
//! local-damping velocities) are settings of [`StepControl`]. An `Integrator` trait with
//! this single implementation was indirection without a second user, so it was removed.
//! A second scheme (e.g. velocity Verlet) would become a case-file choice the project's
//! way: an enum of schemes with one match arm each (as `ContactLaw`), not a trait.

use nalgebra::Vector3;
use rayon::prelude::*;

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

#[inline]
fn damp(
    a: &mut Vector3<f64>,
    v: &Vector3<f64>,
    f: DampingFactors,
    mode: LocalDampingVelocity,
    dt: f64,
) {
    if f.alpha == 0.0 {
        return;
    }
    for j in 0..3 {
        let vj = match mode {
            LocalDampingVelocity::Predicted => v[j] + 0.5 * dt * a[j],
            LocalDampingVelocity::Lagged => v[j],
        };
        // sgn with sgn(0) = 0 (and 0 for NaN) (SPEC §3.5), as a selection: the signs
        // of a packing's accelerations are random, and a branch on each would be
        // mispredicted half the time.
        let s = a[j] * vj;
        let m = if s > 0.0 { f.shrink } else { 1.0 };
        a[j] *= if s < 0.0 { f.grow } else { m };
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
    let factors = DampingFactors::new(c.local_alpha);
    let block = |base: usize,
                 x: &mut [Vector3<f64>],
                 v: &mut [Vector3<f64>],
                 w: &mut [Vector3<f64>]|
     -> (f64, f64) {
        let (mut unbalanced2, mut ke) = (0.0f64, 0.0f64);
        for k in 0..x.len() {
            let i = base + k;
            let vk = if fixed[i] {
                v[k]
            } else {
                let mut f = force[i];
                let mut t = torque[i];
                for j in 0..3 {
                    if c.blocked.translation[j] {
                        f[j] = 0.0;
                    }
                    if c.blocked.rotation[j] {
                        t[j] = 0.0;
                    }
                }
                // |F| with the blocked components left out, before damping.
                unbalanced2 = unbalanced2.max(f.norm_squared());
                let mut a = f * (1.0 / mass[i]);
                let mut alpha_dot = t * (1.0 / inertia[i]);
                damp(&mut a, &v[k], factors, c.local_velocity, dt);
                damp(&mut alpha_dot, &w[k], factors, c.local_velocity, dt);
                // The new velocities from registers, not read back from memory just
                // written (a load spanning two stores waits for both).
                let vk = v[k] + a * kick;
                v[k] = vk;
                w[k] += alpha_dot * kick;
                x[k] += vk * dt;
                vk
            };
            ke += 0.5 * mass[i] * vk.norm_squared();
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
