//! The particle–particle contact kernel: from the geometry of a touching pair and the
//! bodies' velocities, the relative velocity at the contact point, the law's force and
//! both torques — for one pair or four in lanes ([`crate::dem::lanes`]), with the same
//! bits either way.
//!
//! Contact point: the middle of the overlap, at arm_a·n from a's centre and −arm_b·n
//! from b's. v_rel = (v_b + ω_b × arm_b) − (v_a + ω_a × arm_a) (SPEC §3.3); torques
//! arm_a × F on a and arm_b × (−F) on b.

use crate::dem::dynamics::contact_law::linear_spring_dashpot::LinearLanes;
use crate::dem::geometry::narrow_phase::LaneGeometry;
use crate::dem::lanes::{Real, V3};

/// The motion of the two bodies: velocities and angular velocities of a and b.
#[derive(Debug, Clone, Copy)]
pub struct PairMotion<T> {
    pub va: V3<T>,
    pub wa: V3<T>,
    pub vb: V3<T>,
    pub wb: V3<T>,
}

/// What the kernel gives: the force and torque on a, the torque on b (the force on b is
/// −force), the new shear force and the signed normal force (the slot's history).
#[derive(Debug, Clone, Copy)]
pub struct PairResult<T> {
    pub force: V3<T>,
    pub torque_a: V3<T>,
    pub torque_b: V3<T>,
    pub shear: V3<T>,
    pub normal: T,
}

/// Resolve a touching pair under the linear spring–dashpot law (the only particle–pair
/// law today: a second law gets its own arm where the pipeline gathers the constants).
#[inline(always)]
pub fn resolve_pair<T: Real>(
    g: &LaneGeometry<T>,
    m: &PairMotion<T>,
    law: &LinearLanes<T>,
    shear_old: V3<T>,
    dt: T,
) -> PairResult<T> {
    let arm_a = g.normal.scale(g.arm_a);
    let va = m.va + m.wa.cross(arm_a);
    let arm_b = g.normal.scale(g.arm_b.neg());
    let vb = m.vb + m.wb.cross(arm_b);
    let f = law.force(g.normal, g.overlap, vb - va, shear_old, dt);
    PairResult {
        torque_b: arm_b.cross(f.force.negated()),
        torque_a: arm_a.cross(f.force),
        force: f.force,
        shear: f.shear,
        normal: f.normal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::geometry::narrow_phase::{sphere_sphere, spheres_touch};
    use rand::{Rng, SeedableRng};
    use wide::f64x4;

    fn lanes(v: [f64; 4]) -> f64x4 {
        f64x4::new(v)
    }

    fn v3(v: [[f64; 3]; 4]) -> V3<f64x4> {
        V3::new(
            lanes([v[0][0], v[1][0], v[2][0], v[3][0]]),
            lanes([v[0][1], v[1][1], v[2][1], v[3][1]]),
            lanes([v[0][2], v[1][2], v[2][2], v[3][2]]),
        )
    }

    fn same(lane: f64x4, scalar: [f64; 4], what: &str) {
        for (k, (l, s)) in lane.to_array().iter().zip(scalar).enumerate() {
            assert_eq!(l.to_bits(), s.to_bits(), "{what}, lane {k}: {l} vs {s}");
        }
    }

    /// Four random touching pairs in lanes give, bit for bit, what each gives alone:
    /// sticking and sliding, a new contact (no shear) and an old one, k_s = 0, a
    /// dashpot or none, the tension clamp on and off, a first step without damping.
    #[test]
    fn four_pairs_in_lanes_give_the_bits_of_each_alone() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let r3 = |rng: &mut rand_chacha::ChaCha8Rng, s: f64| {
            [0; 3].map(|_| s * rng.gen_range(-1.0..1.0))
        };
        let mut checked = 0;
        while checked < 4000 {
            let mut inputs = Vec::new();
            while inputs.len() < 4 {
                let (ra, rb) = (rng.gen_range(0.5e-3..1.5e-3), rng.gen_range(0.5e-3..1.5e-3));
                let d = r3(&mut rng, ra + rb);
                let dist2 = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
                if !spheres_touch(dist2, ra, rb) {
                    continue;
                }
                let shear = match rng.gen_range(0..3) {
                    0 => [0.0; 3],
                    1 => r3(&mut rng, 1e-3),
                    _ => r3(&mut rng, 10.0),
                };
                let law = LinearLanes {
                    kn: 1e5 * rng.gen_range(0.1..10.0),
                    ks: if rng.gen_bool(0.2) {
                        0.0
                    } else {
                        1e5 * rng.gen_range(0.1..10.0)
                    },
                    friction: rng.gen_range(0.0..0.8),
                    cn: if rng.gen_bool(0.3) {
                        0.0
                    } else {
                        rng.gen_range(0.0..5.0)
                    },
                    cs: if rng.gen_bool(0.5) {
                        0.0
                    } else {
                        rng.gen_range(0.0..5.0)
                    },
                    clamp_tension: rng.gen_bool(0.5),
                };
                let motion = [0; 4].map(|_| r3(&mut rng, 0.5));
                inputs.push((d, dist2, ra, rb, shear, law, motion));
            }
            let dt = 1e-6;
            let scalar: Vec<PairResult<f64>> = inputs
                .iter()
                .map(|(d, dist2, ra, rb, shear, law, m)| {
                    let g = sphere_sphere(V3::new(d[0], d[1], d[2]), *dist2, *ra, *rb);
                    let v = |a: [f64; 3]| V3::new(a[0], a[1], a[2]);
                    let motion = PairMotion {
                        va: v(m[0]),
                        wa: v(m[1]),
                        vb: v(m[2]),
                        wb: v(m[3]),
                    };
                    resolve_pair(&g, &motion, law, v(*shear), dt)
                })
                .collect();
            let pick = |f: &dyn Fn(usize) -> f64| lanes([f(0), f(1), f(2), f(3)]);
            let g = sphere_sphere(
                v3([0, 1, 2, 3].map(|k| inputs[k].0)),
                pick(&|k| inputs[k].1),
                pick(&|k| inputs[k].2),
                pick(&|k| inputs[k].3),
            );
            let law = LinearLanes {
                kn: pick(&|k| inputs[k].5.kn),
                ks: pick(&|k| inputs[k].5.ks),
                friction: pick(&|k| inputs[k].5.friction),
                cn: pick(&|k| inputs[k].5.cn),
                cs: pick(&|k| inputs[k].5.cs),
                clamp_tension: pick(&|k| f64::from(u8::from(inputs[k].5.clamp_tension)))
                    .gt(f64x4::splat(0.0)),
            };
            let motion = PairMotion {
                va: v3([0, 1, 2, 3].map(|k| inputs[k].6[0])),
                wa: v3([0, 1, 2, 3].map(|k| inputs[k].6[1])),
                vb: v3([0, 1, 2, 3].map(|k| inputs[k].6[2])),
                wb: v3([0, 1, 2, 3].map(|k| inputs[k].6[3])),
            };
            let r = resolve_pair(
                &g,
                &motion,
                &law,
                v3([0, 1, 2, 3].map(|k| inputs[k].4)),
                f64x4::splat(dt),
            );
            let each = |f: &dyn Fn(&PairResult<f64>) -> f64| [0, 1, 2, 3].map(|k| f(&scalar[k]));
            for (lane, s, what) in [
                (r.force.x, each(&|p| p.force.x), "force x"),
                (r.force.y, each(&|p| p.force.y), "force y"),
                (r.force.z, each(&|p| p.force.z), "force z"),
                (r.torque_a.x, each(&|p| p.torque_a.x), "torque a x"),
                (r.torque_a.z, each(&|p| p.torque_a.z), "torque a z"),
                (r.torque_b.y, each(&|p| p.torque_b.y), "torque b y"),
                (r.shear.x, each(&|p| p.shear.x), "shear x"),
                (r.shear.y, each(&|p| p.shear.y), "shear y"),
                (r.shear.z, each(&|p| p.shear.z), "shear z"),
                (r.normal, each(&|p| p.normal), "normal"),
            ] {
                same(lane, s, what);
            }
            checked += 4;
        }
    }
}
