//! Wall kinds on the native DEM, set up from case files as a user would: a sphere sliding
//! down an inclined facet (exact against g sin θ), a sphere settling in the dimple of a
//! wall of fixed spheres (exact equilibrium height), packings settling in an open box and
//! in a capped cylinder (no particle lost), a temporary middle wall removed and put back,
//! the 3D funnel of 8 inclined plates (SPEC §4.6) letting a small sphere through and
//! holding a large one, and a zero-thickness pile pushing from both sides.

use std::path::Path;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use yadefoam::backends::DemBackend;
use yadefoam::case::Case;
use yadefoam::dem::NativeDem;

const G: f64 = 9.81;

/// A DEM case with one material ("grain", 2600 kg/m³), the direct rule kn = ks = `kn`,
/// friction angles, viscous damping `ratio`, `dt`, and the given particles and walls.
fn case(kn: f64, friction_deg: f64, ratio: f64, dt: f64, particles: &str, walls: &str) -> String {
    format!(
        r#"
[run]
duration = 1.0
[dem]
dt = {dt:e}
first_step = "yade"
[dem.contact]
stiffness = "direct"
kn = {kn:e}
friction_pp_deg = {friction_deg}
friction_pw_deg = {friction_deg}
[dem.damping]
kind = "viscous"
ratio = {ratio}
[[dem.materials]]
name = "grain"
density = 2600.0
[dem.particles]
{particles}
{walls}
"#
    )
}

fn load(text: &str) -> NativeDem {
    let c = Case::from_str(text, Path::new("test/case.toml"), &[])
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    NativeDem::new(c.dem)
}

fn vtoml(v: Vector3<f64>) -> String {
    format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z)
}

fn facet(vertices: &[Vector3<f64>], extra: &str) -> String {
    let vs: Vec<String> = vertices.iter().map(|v| vtoml(*v)).collect();
    format!(
        "[[dem.walls]]\nkind = \"facet\"\nvertices = [{}]\n{extra}\n",
        vs.join(", ")
    )
}

fn steps(d: &mut NativeDem, n: usize) {
    for _ in 0..n {
        d.step();
    }
}

#[test]
fn sphere_slides_down_an_inclined_facet_at_g_sin_theta() {
    // Frictionless: every contact force is normal to the slope, so the motion along it is
    // free fall at g sin θ, which the YADE first step (half kick) integrates exactly:
    // s(t) = ½ g sin θ t² to rounding. θ = 20°; the rectangle reaches 0.5 m downhill.
    let th = 20f64.to_radians();
    let down = Vector3::new(0.0, th.cos(), -th.sin());
    let n = Vector3::new(0.0, th.sin(), th.cos());
    let across = Vector3::new(1.0, 0.0, 0.0);
    let r = 0.01;
    let verts = [
        -down * 0.1 - across * 0.2,
        down * 0.5 - across * 0.2,
        down * 0.5 + across * 0.2,
        -down * 0.1 + across * 0.2,
    ];
    let start = n * r;
    let text = case(
        1e4,
        0.0,
        0.3,
        1e-4,
        &format!("list = [{{ position = {}, radius = {r} }}]", vtoml(start)),
        &facet(&verts, "name = \"slope\""),
    );
    let mut d = load(&text);
    let dt = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 1..=4000 {
        d.step();
        let t = k as f64 * dt;
        let x = d.state.particles.position[0];
        let s = (x - start).dot(&down);
        worst = worst.max((s - 0.5 * G * th.sin() * t * t).abs());
        let h = x.dot(&n);
        // resting on the face (overlap of order m g cos θ / k = 1.0e-5 m)
        assert!(h > r - 5e-5 && h < r + 1e-5, "height {h} at t = {t}");
    }
    // 0.27 m travelled; rounding of the positions only (tolerance 1e-12 m, i.e. 1e-10 of r)
    assert!(worst < 1e-12, "along-slope error {worst:e} m");
    assert_eq!(d.state.wall_contact_count(), 1);
    // off the lower edge it falls free of the facet
    steps(&mut d, 8000);
    assert_eq!(d.state.wall_contact_count(), 0);
    assert!(d.state.particles.position[0].dot(&down) > 0.5 + r);
}

/// Height above the plane of the fixed centres at which a sphere of radius r rests on
/// four spheres of radius R whose centres are at horizontal distance c: 4 k δ cos α =
/// m g with δ = r + R − √(c² + z²) and cos α = z / (r + R − δ).
fn dimple_height(r: f64, big_r: f64, c: f64, m: f64, k: f64) -> f64 {
    let mut delta = 0.0;
    for _ in 0..100 {
        let d = r + big_r - delta;
        let z = (d * d - c * c).sqrt();
        delta = m * G / (4.0 * k * (z / d));
    }
    let d = r + big_r - delta;
    (d * d - c * c).sqrt()
}

#[test]
fn sphere_rests_in_the_dimple_of_a_wall_of_fixed_spheres() {
    // 3 × 3 touching fixed spheres (R = 1 cm, spacing 2 cm) in the plane z = 0; a free
    // sphere of the same size dropped over the middle of four of them settles at the
    // height of the four-contact equilibrium. The fixed spheres touch one another and
    // must make no contacts among themselves.
    let (r, k) = (0.01, 1e4);
    let walls = r#"
[[dem.walls]]
kind = "spheres"
name = "rough floor"
radius = 0.01
first = [0.0, 0.0, 0.0]
along = [0.04, 0.0, 0.0]
across = [0.0, 0.04, 0.0]
"#;
    let text = case(
        k,
        0.0,
        0.7,
        1e-4,
        "list = [{ position = [0.01, 0.01, 0.04], radius = 0.01 }]",
        walls,
    );
    let mut d = load(&text);
    assert_eq!(d.state.particles.len(), 10);
    assert!(d.state.particles.fixed[1..].iter().all(|f| *f));
    steps(&mut d, 20_000);
    let m = d.state.particles.mass[0];
    let c = 0.01 * 2f64.sqrt();
    let want = dimple_height(r, r, c, m, k);
    let x = d.state.particles.position[0];
    assert_eq!(
        d.state.contact_count(),
        4,
        "only the four free–fixed contacts"
    );
    assert_eq!(d.state.wall_contact_count(), 0);
    // at rest after 2 s (damped 0.7 of critical): to 1e-9 m of the equilibrium
    assert!((x.z - want).abs() < 1e-9, "z = {}, equilibrium {want}", x.z);
    assert!((x.x - 0.01).abs() < 1e-12 && (x.y - 0.01).abs() < 1e-12);
    for f in d.contact_forces() {
        assert!(
            (f.normal_force - m * G / (4.0 * (want / (c * c + want * want).sqrt()))).abs()
                < 1e-6 * m * G
        );
    }
}

/// A loose lattice of `nx × ny × nz` spheres (r = 1 cm, 2.5 cm apart, random
/// velocities up to 0.2 m/s) from `first`.
fn lattice(first: Vector3<f64>, counts: [usize; 3], seed: u64) -> String {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut items = Vec::new();
    for k in 0..counts[2] {
        for j in 0..counts[1] {
            for i in 0..counts[0] {
                let x = first + Vector3::new(i as f64, j as f64, k as f64) * 0.025;
                let v = Vector3::new(
                    rng.gen_range(-0.2..0.2),
                    rng.gen_range(-0.2..0.2),
                    rng.gen_range(-0.2..0.2),
                );
                let radius = 0.01 * (1.0 - 0.1 * rng.gen::<f64>());
                items.push(format!(
                    "{{ position = {}, radius = {radius}, velocity = {} }}",
                    vtoml(x),
                    vtoml(v)
                ));
            }
        }
    }
    format!("list = [\n{}\n]", items.join(",\n"))
}

#[test]
fn packings_settle_in_an_open_box_and_in_a_capped_cylinder() {
    // Frictional (30°), damped; after 4 s every particle is at rest inside, none has
    // crossed a face, the largest wall overlap is a small fraction of a radius. (With the
    // contact arithmetic rounded differently, a last sphere in the box crept at ~1.2e-3
    // m/s from 1 s to 2.5 s and stopped by 3 s: 2.5 s, the earlier length, passed or
    // failed the 1e-3 m/s by rounding.)
    let boxed = case(
        2e4,
        30.0,
        0.3,
        5e-5,
        &lattice(Vector3::new(0.0125, 0.0125, 0.015), [4, 4, 6], 1),
        r#"
[[dem.walls]]
kind = "box"
name = "bin"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.3]
open = ["zmax"]
"#,
    );
    let cylinder = case(
        2e4,
        30.0,
        0.3,
        5e-5,
        &lattice(Vector3::new(0.0125, 0.0125, 0.015), [4, 4, 6], 2),
        r#"
[[dem.walls]]
kind = "cylinder"
start = [0.05, 0.05, 0.0]
end = [0.05, 0.05, 0.3]
radius = 0.065
cap_start = true
"#,
    );
    for (what, text) in [("box", boxed), ("cylinder", cylinder)] {
        let mut d = load(&text);
        let n = d.state.particles.len();
        let mut max_overlap: f64 = 0.0;
        for _ in 0..80 {
            steps(&mut d, 1000);
            for c in d.state.active_wall_contacts() {
                let r = d.state.particles.radius[c.a as usize];
                let kn = 2e4;
                max_overlap = max_overlap.max(-c.normal_force / kn / r);
            }
        }
        let p = &d.state.particles;
        for i in 0..n {
            let x = p.position[i];
            let r = p.radius[i];
            let inside = match what {
                "box" => (0..2).all(|a| x[a] > 0.9 * r && x[a] < 0.1 - 0.9 * r) && x.z > 0.9 * r,
                _ => {
                    let rho = ((x.x - 0.05).powi(2) + (x.y - 0.05).powi(2)).sqrt();
                    rho < 0.065 - 0.9 * r && x.z > 0.9 * r
                }
            };
            assert!(inside, "{what}: particle {i} at {x} is not inside");
            assert!(
                p.velocity[i].norm() < 1e-3,
                "{what}: particle {i} still moves at {}",
                p.velocity[i].norm()
            );
        }
        assert!(
            max_overlap < 0.05,
            "{what}: wall overlap {max_overlap} of r"
        );
        assert!(d.state.wall_contact_count() > 0);
    }
}

#[test]
fn temporary_middle_wall_removed_and_put_back() {
    // 16 spheres resting on a facet across a bin at mid-height; removing it (a run stage
    // of the 2D hopper, SPEC §4.6) drops them to the floor; its contacts go at once.
    let mid = [
        Vector3::new(0.0, 0.0, 0.1),
        Vector3::new(0.1, 0.0, 0.1),
        Vector3::new(0.1, 0.1, 0.1),
        Vector3::new(0.0, 0.1, 0.1),
    ];
    let walls = format!(
        "[[dem.walls]]\nkind = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.3]\nopen = [\"zmax\"]\n{}",
        facet(&mid, "name = \"middle\"")
    );
    let particles = lattice(Vector3::new(0.0125, 0.0125, 0.112), [4, 4, 1], 3);
    let mut d = load(&case(2e4, 20.0, 0.5, 5e-5, &particles, &walls));
    let n = d.state.particles.len();
    let middle = d.setup.wall_index("middle").unwrap();
    let on_middle = |d: &NativeDem| {
        d.contact_forces()
            .iter()
            .filter(|f| f.b == n + middle)
            .count()
    };
    steps(&mut d, 10_000);
    assert!(d.state.particles.position.iter().all(|x| x.z > 0.1));
    assert!(on_middle(&d) >= n, "every sphere on the middle wall");
    DemBackend::set_wall_enabled(&mut d, middle, false).unwrap();
    assert_eq!(on_middle(&d), 0, "contacts dropped at once");
    steps(&mut d, 10_000);
    assert!(d.state.particles.position.iter().all(|x| x.z < 0.03));
    assert_eq!(on_middle(&d), 0);
    DemBackend::set_wall_enabled(&mut d, middle, true).unwrap();
    steps(&mut d, 100);
    assert_eq!(on_middle(&d), 0, "nothing near the middle wall any more");
    assert!(d.state.particles.position.iter().all(|x| x.z < 0.03));
    let e = DemBackend::set_wall_enabled(&mut d, 7, false).unwrap_err();
    assert!(e.to_string().contains("wall 7 does not exist"), "{e}");
}

/// The 8 inclined plates of the 3D funnel (SPEC §4.6): an octagonal frustum with throat
/// circumradius `r0` at z = 0, plates at `angle` from the horizontal up to `height`.
fn funnel(r0: f64, angle_deg: f64, height: f64) -> String {
    let r1 = r0 + height / angle_deg.to_radians().tan();
    let at = |k: usize, r: f64, z: f64| {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        Vector3::new(r * a.cos(), r * a.sin(), z)
    };
    (0..8)
        .map(|k| {
            facet(
                &[
                    at(k, r0, 0.0),
                    at(k + 1, r0, 0.0),
                    at(k + 1, r1, height),
                    at(k, r1, height),
                ],
                &format!("name = \"plate {k}\""),
            )
        })
        .collect()
}

#[test]
fn funnel_of_eight_plates_passes_a_small_sphere_and_holds_a_large_one() {
    // Throat: octagon of circumradius 0.1 m, inscribed radius 0.1 cos 22.5° = 0.0924 m.
    // A sphere of radius 0.07 m dropped off-centre slides down the plates and through;
    // one of radius 0.12 m comes to rest on the plates above the throat.
    for (radius, passes) in [(0.07, true), (0.12, false)] {
        let particles = format!(
            "list = [{{ position = [0.05, 0.02, 0.45], radius = {radius}, velocity = [0.3, 0.0, 0.0] }}]"
        );
        let mut d = load(&case(
            1e6,
            0.0,
            0.3,
            2e-5,
            &particles,
            &funnel(0.1, 45.0, 0.3),
        ));
        let mut touched = 0;
        for _ in 0..100 {
            steps(&mut d, 1000);
            touched = touched.max(d.state.wall_contact_count());
        }
        let x = d.state.particles.position[0];
        assert!(touched >= 1, "r = {radius}: the sphere met the plates");
        if passes {
            assert!(x.z < -0.5, "r = {radius}: not through the throat, at {x}");
        } else {
            assert!(x.z > 0.0 && x.z < 0.2, "r = {radius}: not held, at {x}");
            assert!(
                (x.x.powi(2) + x.y.powi(2)).sqrt() < 1e-3,
                "r = {radius}: off centre {x}"
            );
            assert!(d.state.particles.velocity[0].norm() < 1e-3);
            assert!(
                d.state.wall_contact_count() >= 4,
                "resting on several plates"
            );
        }
    }
}

#[test]
fn zero_thickness_pile_pushes_from_both_sides_unless_one_sided() {
    // A vertical rectangle in the plane x = 0 (the sheet pile of SPEC §4.4 is one, over
    // the top 14 mm); spheres thrown at it from either side bounce back; a one-sided one
    // (normal +x) lets a sphere through from behind.
    let pile = [
        Vector3::new(0.0, -0.01, -0.014),
        Vector3::new(0.0, 0.01, -0.014),
        Vector3::new(0.0, 0.01, 0.0),
        Vector3::new(0.0, -0.01, 0.0),
    ];
    let particles = "list = [
        { position = [-0.002, 0.0, -0.007], radius = 0.0005, velocity = [0.1, 0.0, 0.0] },
        { position = [0.002, 0.003, -0.007], radius = 0.0005, velocity = [-0.1, 0.0, 0.0] },
    ]";
    for one_sided in [false, true] {
        let text = case(
            800.0,
            0.0,
            0.0,
            2e-6,
            particles,
            &facet(&pile, &format!("one_sided = {one_sided}")),
        )
        .replace(
            "first_step = \"yade\"",
            "first_step = \"yade\"\ngravity = [0.0, 0.0, 0.0]",
        );
        let mut d = load(&text);
        steps(&mut d, 40_000);
        let v = &d.state.particles.velocity;
        // the pile's right-hand normal is +x: sphere 1 comes from the front
        // (an undamped linear contact returns the speed to O((ω Δt)²) = 0.2 %)
        assert!(
            (v[1].x - 0.1).abs() < 1e-3,
            "front sphere bounced: {}",
            v[1]
        );
        if one_sided {
            // no contact while its centre is behind; once past the plane it is pushed
            // on to the front
            assert!(v[0].x >= 0.1, "back sphere went through: {}", v[0]);
            assert!(d.state.particles.position[0].x > 0.0);
        } else {
            assert!((v[0].x + 0.1).abs() < 1e-3, "back sphere bounced: {}", v[0]);
        }
    }
}
