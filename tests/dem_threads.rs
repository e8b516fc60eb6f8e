//! The native DEM gives the same bits on one thread and on several: every contact slot
//! and every particle is computed on its own, and each particle's force is summed in the
//! order of its partners whatever the thread count (`src/dem/pipeline.rs`). Checked on a
//! lattice packing of 5,000 spheres (several parallel chunks of particles and of contact
//! slots) set moving with random velocities, so that contacts open and close and the
//! neighbour lists are rebuilt during the steps compared, and on a run that switches
//! between one thread and two.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use yadefoam::dem::state::DemState;
use yadefoam::dem::NativeDem;

fn shaken(n: usize) -> NativeDem {
    let mut setup = yadefoam::bench::packing_setup(n);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for p in &mut setup.particles {
        p.velocity = Vector3::new(
            rng.gen_range(-0.05..0.05),
            rng.gen_range(-0.05..0.05),
            rng.gen_range(-0.05..0.05),
        );
    }
    NativeDem::new(setup)
}

fn run(threads: Option<usize>, steps: usize) -> (DemState, u64) {
    let mut dem = shaken(5000);
    let mut go = || {
        for _ in 0..steps {
            dem.step();
        }
    };
    match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(go),
        None => go(),
    }
    let builds = dem.neighbour_list_builds();
    (dem.state, builds)
}

fn bits(s: &DemState) -> Vec<u64> {
    let p = &s.particles;
    let mut out = Vec::new();
    for v in p
        .position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .chain(&p.force)
        .chain(&p.torque)
    {
        out.extend(v.iter().map(|x| x.to_bits()));
    }
    for c in s.contacts.iter().chain(&s.wall_contacts) {
        out.push(u64::from(c.a) << 32 | u64::from(c.b));
        out.push(u64::from(c.is_active()));
        out.extend(c.shear.iter().map(|x| x.to_bits()));
        out.push(c.normal_force.to_bits());
    }
    out
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let steps = 400;
    let (serial, builds) = run(None, steps);
    assert!(
        builds >= 3,
        "the lists must be rebuilt during the run ({builds} builds)"
    );
    assert!(serial.contact_count() > 1000, "a packing in contact");
    let (one, _) = run(Some(1), steps);
    let (two, _) = run(Some(2), steps);
    let (three, _) = run(Some(3), steps);
    let reference = bits(&serial);
    assert!(
        bits(&one) == reference,
        "a pool of one thread changed the result"
    );
    assert!(bits(&two) == reference, "two threads changed the result");
    assert!(
        bits(&three) == reference,
        "three threads changed the result"
    );
}

/// A run that changes its thread count between steps (one thread: one pass with the
/// second bodies' shares added at once; several: two passes through a scratch of
/// shares) gives the bits of a run on one thread all along: both ways sum the same terms
/// in the same order, and the scratch is rebuilt when the step goes back to two threads.
#[test]
fn switching_between_one_and_two_threads_keeps_the_bits() {
    let steps = 400;
    let (serial, _) = run(None, steps);
    let mut dem = shaken(5000);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for leg in 0..4 {
        let n = steps / 4;
        if leg % 2 == 0 {
            pool.install(|| (0..n).for_each(|_| dem.step()));
        } else {
            (0..n).for_each(|_| dem.step());
        }
    }
    assert!(
        bits(&dem.state) == bits(&serial),
        "switching thread counts changed the result"
    );
}
