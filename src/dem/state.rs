//! The DEM state: particles (struct of arrays) and persistent contacts.
//!
//! Everything that evolves in time is here and nowhere else, so a checkpoint is a
//! serialisation of [`DemState`]. Engines ([`crate::dem::pipeline::DemPipeline`]) hold
//! only scratch buffers and take the state by reference.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::dynamics::contact_law::ContactLaw;
use super::setup::{sphere_volume, DemSetup};

/// Per-particle arrays (struct of arrays; index = particle id).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleState {
    /// Centre x(t) [m].
    pub position: Vec<Vector3<f64>>,
    /// Velocity v(t − Δt/2) [m/s] (leap-frog).
    pub velocity: Vec<Vector3<f64>>,
    /// Angular velocity ω(t − Δt/2) [rad/s].
    pub angular_velocity: Vec<Vector3<f64>>,
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Moment of inertia (2/5) m r² [kg m²].
    pub inertia: Vec<f64>,
    /// Material index.
    pub material: Vec<u32>,
    /// Fixed particles do not move.
    pub fixed: Vec<bool>,
    /// External force held by the coupling between exchanges [N]: one per particle, or
    /// empty when there is none (a dry run holds no list of zeros).
    pub external_force: Vec<Vector3<f64>>,
    /// Force resultant of the last step without damping (unbalanced force) [N].
    pub force: Vec<Vector3<f64>>,
    /// Torque resultant of the last step without damping [N m].
    pub torque: Vec<Vector3<f64>>,
}

impl ParticleState {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// The contact slot of a candidate pair: particles `a < b`, or particle `a` and wall part
/// `b` (a scene part of `geometry::walls::WallSet`: a plane, a facet, one face of a
/// container, …; parts are numbered from the resolved walls, so the state and the setup
/// alone restore every contact). There is one slot per pair of the neighbour lists; the
/// pair touches when its law is set ([`Contact::is_active`]), and only then do `shear`
/// and `normal_force` mean anything (a slot apart holds zeros and [`ContactLaw::Apart`]:
/// a pair that separates loses its history, and its law is fixed again when it touches
/// again). 88 bytes: the law's variant is stored in a spare bit pattern of its own
/// fields, so the slot needs no flag of its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "ContactRecord", into = "ContactRecord")]
pub struct Contact {
    pub a: u32,
    pub b: u32,
    /// Shear force on `a` [N], kept in the current tangent plane.
    pub shear: Vector3<f64>,
    /// Normal force on `a` along the normal from `a` to `b`, signed: negative in
    /// compression (spring + dashpot) [N]. Recorded for outputs.
    pub normal_force: f64,
    /// Law and constants fixed when the contact was created; [`ContactLaw::Apart`] while
    /// the pair does not touch.
    pub params: ContactLaw,
}

const _: () = assert!(std::mem::size_of::<Contact>() == 88);

impl Contact {
    /// The slot of a pair that does not touch.
    pub fn inactive(a: u32, b: u32) -> Self {
        Contact {
            a,
            b,
            shear: Vector3::zeros(),
            normal_force: 0.0,
            params: ContactLaw::Apart,
        }
    }

    /// The bodies touch.
    #[inline]
    pub fn is_active(&self) -> bool {
        !matches!(self.params, ContactLaw::Apart)
    }
}

/// A contact as checkpoints store it: with an explicit flag, and the law of a slot apart
/// written as a law of zero constants (the form of earlier versions, whose checkpoints
/// therefore still load).
#[derive(Serialize, Deserialize)]
struct ContactRecord {
    a: u32,
    b: u32,
    active: bool,
    shear: Vector3<f64>,
    normal_force: f64,
    params: ContactLaw,
}

impl From<ContactRecord> for Contact {
    fn from(r: ContactRecord) -> Self {
        Contact {
            a: r.a,
            b: r.b,
            shear: r.shear,
            normal_force: r.normal_force,
            params: if r.active {
                r.params
            } else {
                ContactLaw::Apart
            },
        }
    }
}

impl From<Contact> for ContactRecord {
    fn from(c: Contact) -> Self {
        ContactRecord {
            a: c.a,
            b: c.b,
            active: c.is_active(),
            shear: c.shear,
            normal_force: c.normal_force,
            params: if c.is_active() {
                c.params
            } else {
                ContactLaw::none()
            },
        }
    }
}

/// The complete evolving DEM state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DemState {
    pub particles: ParticleState,
    /// Particle–particle contact slots, sorted by (a, b): the candidate pairs of the
    /// neighbour list of the last step (the touching ones `active`).
    pub contacts: Vec<Contact>,
    /// Particle–wall contact slots, sorted by (particle, wall part).
    pub wall_contacts: Vec<Contact>,
    /// Whether each wall of the setup takes part in contacts (a run stage may remove a
    /// wall and put it back).
    #[serde(default)]
    pub wall_enabled: Vec<bool>,
    /// Time [s].
    pub time: f64,
    /// Steps done.
    pub step: u64,
}

impl DemState {
    /// Particle–particle contacts touching now.
    pub fn contact_count(&self) -> usize {
        self.contacts.iter().filter(|c| c.is_active()).count()
    }

    /// Particle–wall contacts touching now.
    pub fn wall_contact_count(&self) -> usize {
        self.wall_contacts.iter().filter(|c| c.is_active()).count()
    }

    /// The particle–particle contacts touching now.
    pub fn active_contacts(&self) -> impl Iterator<Item = &Contact> {
        self.contacts.iter().filter(|c| c.is_active())
    }

    /// The particle–wall contacts touching now.
    pub fn active_wall_contacts(&self) -> impl Iterator<Item = &Contact> {
        self.wall_contacts.iter().filter(|c| c.is_active())
    }

    /// The initial state of a scene.
    pub fn new(setup: &DemSetup) -> Self {
        let n = setup.particles.len();
        let mut p = ParticleState {
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            angular_velocity: vec![Vector3::zeros(); n],
            radius: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            inertia: Vec::with_capacity(n),
            material: Vec::with_capacity(n),
            fixed: Vec::with_capacity(n),
            external_force: Vec::new(),
            force: vec![Vector3::zeros(); n],
            torque: vec![Vector3::zeros(); n],
        };
        for init in &setup.particles {
            let m = setup.materials[init.material].density * sphere_volume(init.radius);
            p.position.push(init.position);
            p.velocity.push(init.velocity);
            p.radius.push(init.radius);
            p.mass.push(m);
            p.inertia.push(0.4 * m * init.radius * init.radius);
            p.material.push(init.material as u32);
            p.fixed.push(init.fixed);
        }
        DemState {
            particles: p,
            wall_enabled: vec![true; setup.walls.len()],
            ..Default::default()
        }
    }
}
