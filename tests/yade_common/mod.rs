//! Shared helpers of the YADE backend tests: availability (run for real under CI=true,
//! loud skip otherwise) and hand-built scenes of SPEC §4.1–§4.2.
#![allow(dead_code)]

#[path = "../common/ledger.rs"]
mod ledger;
pub use ledger::record_external;

use nalgebra::Vector3;
use yadefoam::backends::yade::{check_available, YadeOptions};
use yadefoam::dem::setup::{
    DampingMass, DampingSetup, DemSetup, FirstStepMode, LocalDampingVelocity, Material,
    ParticleInit, StiffnessRule, Wall, WallShape,
};

/// YADE options when YADE is installed; `None` (after a loud SKIPPED line) when it is
/// not and CI is not set. Under CI=true a missing YADE fails the test. When found, the test
/// is recorded in the externals ledger ([`record_external`]).
pub fn yade_or_skip(test: &str) -> Option<YadeOptions> {
    let opts = YadeOptions::default();
    match check_available(&opts) {
        Ok(()) => {
            record_external("YADE");
            Some(opts)
        }
        Err(e) => {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("{test}: YADE is required under CI=true: {e}");
            }
            eprintln!("SKIPPED: {test}: YADE is not available: {e}");
            None
        }
    }
}

pub const G: f64 = 9.81;
pub const R0: f64 = 0.1;
pub const K: f64 = 2.0e5;

pub fn material(name: &str, density: f64, young: f64) -> Material {
    Material {
        name: name.into(),
        density,
        young,
        poisson: 0.0,
        kn: 4.0e5,
        ks: 4.0e5,
    }
}

pub fn damping(viscous: f64, local: f64) -> DampingSetup {
    DampingSetup {
        viscous_ratio: viscous,
        viscous_mass: DampingMass::Equivalent,
        viscous_tangential: false,
        clamp_tension: false,
        local_alpha: local,
        local_velocity: LocalDampingVelocity::Predicted,
    }
}

fn plane(z: f64, nz: f64) -> Wall {
    Wall::new(
        WallShape::Plane {
            point: Vector3::new(0.0, 0.0, z),
            normal: Vector3::new(0.0, 0.0, nz),
        },
        1,
    )
}

/// SPEC §4.1: one sphere (r0 = 0.1 m, 2600 kg/m³) at rest at z0 = 1 m above a fixed
/// wall with top surface z = 0; k = 2×10⁵ N/m for both contact kinds (direct rule).
pub fn single_sphere(dt: f64, first_step: FirstStepMode, damping: DampingSetup) -> DemSetup {
    DemSetup {
        dt,
        gravity: Vector3::new(0.0, 0.0, -G),
        first_step,
        blocked_dofs: "xyXYZ".into(),
        materials: vec![
            material("particle", 2600.0, 1.6916e6),
            material("wall", 2600.0, 5.0748e6),
        ],
        particles: vec![ParticleInit {
            position: Vector3::new(0.0, 0.0, 1.0),
            velocity: Vector3::zeros(),
            radius: R0,
            material: 0,
            fixed: false,
            tag: 0,
        }],
        walls: vec![plane(0.0, 1.0)],
        stiffness: StiffnessRule::Direct {
            kn_pp: K,
            ks_pp: K,
            kn_pw: K,
            ks_pw: K,
        },
        friction_pp: 0.0,
        friction_pw: 0.0,
        damping,
        generation: Vec::new(),
    }
}

/// SPEC §4.2: two stacked spheres (r0 = 0.1 m) between walls at z = 0 and z = 0.36 m,
/// starting at rest at 0.09 and 0.27 m; lower 5200, upper 2600 kg/m³ (primary case).
pub fn two_spheres(dt: f64, first_step: FirstStepMode, damping: DampingSetup) -> DemSetup {
    let sphere = |z: f64, material: usize| ParticleInit {
        position: Vector3::new(0.0, 0.0, z),
        velocity: Vector3::zeros(),
        radius: R0,
        material,
        fixed: false,
        tag: 0,
    };
    DemSetup {
        dt,
        gravity: Vector3::new(0.0, 0.0, -G),
        first_step,
        blocked_dofs: "xyXYZ".into(),
        materials: vec![
            material("light", 2600.0, 1.6916e6),
            material("wall", 2600.0, 5.0748e6),
            material("heavy", 5200.0, 1.6916e6),
        ],
        particles: vec![sphere(0.09, 2), sphere(0.27, 0)],
        walls: vec![plane(0.0, 1.0), plane(0.36, -1.0)],
        stiffness: StiffnessRule::Direct {
            kn_pp: K,
            ks_pp: K,
            kn_pw: K,
            ks_pw: K,
        },
        friction_pp: 0.0,
        friction_pw: 0.0,
        damping,
        generation: Vec::new(),
    }
}

/// Number of significant digits to which `a` agrees with `b` (relative to |b|, or to
/// `scale` when larger): -log10(|a-b| / max(|b|, scale)); 17 for identical values.
pub fn digits(a: f64, b: f64, scale: f64) -> f64 {
    let d = (a - b).abs();
    if d == 0.0 {
        17.0
    } else {
        -(d / b.abs().max(scale)).log10()
    }
}
