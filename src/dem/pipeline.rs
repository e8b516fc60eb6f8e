//! One DEM step in YADE's engine order (SPEC §3.9):
//! reset forces → contact detection and force–displacement law → gravity and external
//! (coupling) forces → local damping → leap-frog.
//!
//! [`DemPipeline`] owns only scratch buffers (the broad phase and a swap buffer for the
//! contact list); everything that evolves lives in [`DemState`], passed by reference, so
//! a checkpoint is a serialisation of the state alone.

use nalgebra::Vector3;

use super::dynamics::contact_law::{linear_spring_dashpot, ContactParams};
use super::dynamics::integrator::{BlockedDofs, Integrator, LeapFrog, StepControl};
use super::geometry::broad_phase::BroadPhase;
use super::geometry::narrow_phase::{contact_sphere_sphere, contact_sphere_wall};
use super::setup::{DampingMass, DemSetup, FirstStepMode};
use super::state::{Contact, DemState};
use super::stats::{ContactForce, DemStats};

/// Scratch of the DEM step.
#[derive(Debug, Clone)]
pub struct DemPipeline {
    broad: BroadPhase,
    swap: Vec<Contact>,
    blocked: BlockedDofs,
    stats: DemStats,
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

        // Particle–particle contacts (merge walk against the sorted previous list).
        self.broad.update(&p.position, &p.radius);
        self.swap.clear();
        let old = &state.contacts;
        let mut k = 0usize;
        for &(a, b) in self.broad.pairs() {
            let (ia, ib) = (a as usize, b as usize);
            let Some(g) =
                contact_sphere_sphere(&p.position[ia], p.radius[ia], &p.position[ib], p.radius[ib])
            else {
                continue;
            };
            while k < old.len() && (old[k].a, old[k].b) < (a, b) {
                k += 1;
            }
            let prev = (k < old.len() && old[k].a == a && old[k].b == b).then(|| old[k]);
            let params = match prev {
                Some(c) => c.params,
                None => pair_params(setup, p.mass[ia], p.mass[ib], ia, Some(ib), None, g.overlap),
            };
            let arm_b = (p.position[ib] - p.position[ia]).norm() - g.arm_a;
            let va = p.velocity[ia] + p.angular_velocity[ia].cross(&(g.normal * g.arm_a));
            let vb = p.velocity[ib] + p.angular_velocity[ib].cross(&(g.normal * -arm_b));
            let law_params = if suppress_damping {
                undamped(params)
            } else {
                params
            };
            let shear_old = prev.map(|c| c.shear).unwrap_or_else(Vector3::zeros);
            let f = linear_spring_dashpot(
                &law_params,
                &g.normal,
                g.overlap,
                &(vb - va),
                &shear_old,
                dt,
            );
            p.force[ia] += f.force;
            p.force[ib] -= f.force;
            p.torque[ia] += (g.normal * g.arm_a).cross(&f.force);
            p.torque[ib] += (g.normal * -arm_b).cross(&-f.force);
            let mag = f.force.norm();
            max_contact = max_contact.max(mag);
            self.swap.push(Contact {
                a,
                b,
                shear: f.shear,
                normal_force: f.normal,
                force_magnitude: mag,
                params,
            });
        }
        std::mem::swap(&mut state.contacts, &mut self.swap);

        // Particle–wall contacts.
        self.swap.clear();
        let old = &state.wall_contacts;
        let mut k = 0usize;
        for ia in 0..n {
            for (iw, wall) in setup.walls.iter().enumerate() {
                let Some(g) = contact_sphere_wall(&p.position[ia], p.radius[ia], &wall.shape)
                else {
                    continue;
                };
                let (a, b) = (ia as u32, iw as u32);
                while k < old.len() && (old[k].a, old[k].b) < (a, b) {
                    k += 1;
                }
                let prev = (k < old.len() && old[k].a == a && old[k].b == b).then(|| old[k]);
                let params = match prev {
                    Some(c) => c.params,
                    None => pair_params(setup, p.mass[ia], 0.0, ia, None, Some(iw), g.overlap),
                };
                let va = p.velocity[ia] + p.angular_velocity[ia].cross(&(g.normal * g.arm_a));
                let law_params = if suppress_damping {
                    undamped(params)
                } else {
                    params
                };
                let shear_old = prev.map(|c| c.shear).unwrap_or_else(Vector3::zeros);
                let f = linear_spring_dashpot(
                    &law_params,
                    &g.normal,
                    g.overlap,
                    &(-va),
                    &shear_old,
                    dt,
                );
                p.force[ia] += f.force;
                p.torque[ia] += (g.normal * g.arm_a).cross(&f.force);
                let mag = f.force.norm();
                max_contact = max_contact.max(mag);
                self.swap.push(Contact {
                    a,
                    b,
                    shear: f.shear,
                    normal_force: f.normal,
                    force_magnitude: mag,
                    params,
                });
            }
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
        LeapFrog.integrate(p, &control);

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

fn undamped(mut p: ContactParams) -> ContactParams {
    p.cn = 0.0;
    p.cs = 0.0;
    p
}

/// Resolve the parameters of a new contact between particle `ia` and particle `ib` or
/// wall `iw` (SPEC §3.2 stiffness, §3.4 c = β_v·2√(m_eq k)).
fn pair_params(
    setup: &DemSetup,
    ma: f64,
    mb: f64,
    ia: usize,
    ib: Option<usize>,
    iw: Option<usize>,
    _overlap: f64,
) -> ContactParams {
    let pa = &setup.particles[ia];
    let mat_a = &setup.materials[pa.material];
    let (pair, m_eq) = match (ib, iw) {
        (Some(ib), _) => {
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
        (None, Some(iw)) => {
            let mw = &setup.materials[setup.walls[iw].material];
            (
                setup
                    .stiffness
                    .pair(pa.radius, mat_a, None, Some(mw), setup.friction_pw),
                ma,
            )
        }
        (None, None) => unreachable!("a contact has a second body"),
    };
    let ratio = setup.damping.viscous_ratio;
    ContactParams {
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
    }
}

/// Normal forces of the current contacts (walls numbered `particles + wall`).
pub fn contact_forces(state: &DemState) -> Vec<ContactForce> {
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
            b: n + c.b as usize,
            normal_force: -c.normal_force,
        }))
        .collect()
}
