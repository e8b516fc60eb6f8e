//! Random fills of `[[dem.particles.random]]`, loaded as a case: reproducible from the
//! seed, no overlaps (brute force), inside their region, the size distribution's moments,
//! the reached solid fraction, colour bands, and the three application regions (the
//! column slab of SPEC §4.5, the 2D hopper and the 3D dumping bin of SPEC §4.6).

mod generate_fixture;

use generate_fixture::{box_planes, brute_force_overlaps, case_text, load, moments};
use yadefoam::dem::setup::ParticleInit;

const SAND_DT: f64 = 1e-5;
const SAND_KN: f64 = 1e3;

/// A 3D box fill: 3000 spheres, d uniform in 0.95–1.0 mm, in a 20 × 20 × 20 mm box
/// closed by planes.
fn box_fill(seed: u64) -> String {
    case_text(
        SAND_DT,
        SAND_KN,
        &box_planes([0.0; 3], [0.02; 3]),
        &format!(
            r#"
[[dem.particles.random]]
region = {{ kind = "box", min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }}
count = 3000
diameter = {{ uniform = [0.95e-3, 1.0e-3] }}
seed = {seed}
"#
        ),
    )
}

#[test]
fn same_seed_same_assembly_other_seed_other_assembly() {
    let a = load(&box_fill(1), &[]).unwrap().dem.particles;
    let b = load(&box_fill(1), &[]).unwrap().dem.particles;
    assert_eq!(a, b, "same seed, same assembly bit for bit");
    let c = load(&box_fill(2), &[]).unwrap().dem.particles;
    assert_eq!(c.len(), a.len());
    let same = a
        .iter()
        .zip(&c)
        .filter(|(p, q)| p.position == q.position || p.radius == q.radius)
        .count();
    assert_eq!(same, 0, "another seed shares {same} positions or radii");
    // --set reaches the seed of an array element, and is the same as writing it.
    let d = load(&box_fill(1), &["dem.particles.random.0.seed=2"])
        .unwrap()
        .dem
        .particles;
    assert_eq!(d, c);
}

#[test]
fn no_overlap_inside_the_region_and_uniform_diameters() {
    let ps = load(&box_fill(3), &[]).unwrap().dem.particles;
    assert_eq!(ps.len(), 3000);
    assert!(brute_force_overlaps(&ps, 0.0).is_empty());
    for p in &ps {
        for a in 0..3 {
            assert!(p.position[a] - p.radius >= -1e-15 && p.position[a] + p.radius <= 0.02 + 1e-15);
        }
        assert!((0.475e-3..=0.5e-3).contains(&p.radius));
    }
    // Uniform on [0.475, 0.5] mm: mean 0.4875 mm, sd 0.025/√12 = 7.217e-6 m. The mean
    // within 4 standard errors (sd/√n), the sd within 5 % (its relative standard error
    // for a uniform is √(0.8/n)/2 = 0.8 %).
    let (m, sd, n) = moments(ps.iter().map(|p| p.radius));
    let want_sd = 0.025e-3 / 12f64.sqrt();
    assert!(
        (m - 0.4875e-3).abs() < 4.0 * want_sd / (n as f64).sqrt(),
        "mean {m}"
    );
    assert!((sd / want_sd - 1.0).abs() < 0.05, "sd {sd} vs {want_sd}");
}

#[test]
fn requested_solid_fraction_is_reached() {
    // Volume fraction 0.30 (below RSA's 0.38) of a 30 mm cube of polydisperse spheres,
    // largest first.
    let text = case_text(
        SAND_DT,
        SAND_KN,
        "",
        r#"
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.03, 0.03, 0.03] }
solid_fraction = 0.30
radius = { uniform = [0.4e-3, 0.8e-3] }
order = "largest_first"
seed = 4
"#,
    );
    let loaded = load(&text, &[]).unwrap();
    let ps = &loaded.dem.particles;
    let v: f64 = ps
        .iter()
        .map(|p| yadefoam::dem::setup::sphere_volume(p.radius))
        .sum();
    let phi = v / 0.03f64.powi(3);
    // The fill stops within half the largest particle's volume of the target.
    let half_largest = 0.5 * yadefoam::dem::setup::sphere_volume(0.8e-3) / 0.03f64.powi(3);
    assert!((phi - 0.30).abs() <= half_largest, "reached {phi}");
    let rep = &loaded.dem.generation[0];
    assert_eq!(rep.placed, ps.len());
    assert!((rep.solid_fraction - phi).abs() < 1e-12);
    // Numbered along the space-filling curve, whatever the placement order.
    let mut sorted = ps.clone();
    yadefoam::dem::generate::spatial_order::sort_along_curve(&mut sorted);
    assert_eq!(&sorted, ps);
    // Reported in summary.json's derived section.
    let derived = serde_json::to_value(yadefoam::case::dem::Derived::of(&loaded.dem)).unwrap();
    assert_eq!(
        derived["generation"][0]["generator"],
        "dem.particles.random[0]"
    );
    assert_eq!(derived["generation"][0]["placed"], ps.len());
}

#[test]
fn a_fill_past_jamming_is_a_clear_error() {
    // SPEC §4.5 as printed: 6480 spheres of 0.95–1.0 mm in a 25 × 240 mm layer one
    // particle thick is an area fraction of 0.81, far beyond RSA's 0.55.
    let text = case_text(
        5e-7,
        1e6,
        "",
        r#"
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.025, 0.001, 0.24] }
count = 6480
diameter = { uniform = [0.95e-3, 1.0e-3] }
seed = 1
max_attempts = 2000
"#,
    );
    let e = load(&text, &[]).unwrap_err().to_string();
    for want in [
        "dem.particles.random[0].count",
        "jammed",
        "of 6480 particles",
        "0.55",
        "larger region",
    ] {
        assert!(e.contains(want), "`{want}` missing in: {e}");
    }
}

/// The SPEC §4.5 column, generated loosely in a taller layer (25 × 400 mm, area fraction
/// 0.48) and tagged in 12 colour bands by height.
#[test]
fn twelve_colour_bands_hold_near_equal_counts() {
    let text = case_text(
        5e-7,
        1e6,
        &box_planes([0.0; 3], [0.025, 0.001, 0.40]),
        r#"
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.025, 0.001, 0.40] }
count = 6480
diameter = { uniform = [0.95e-3, 1.0e-3] }
seed = 12
tag = 1
bands = { count = 12, axis = "z" }
"#,
    );
    let loaded = load(&text, &[]).unwrap();
    let ps = &loaded.dem.particles;
    assert_eq!(ps.len(), 6480);
    assert!(brute_force_overlaps(ps, 0.0).is_empty());
    let mut counts = [0usize; 12];
    for p in ps {
        assert!((1..=12).contains(&p.tag), "tag {}", p.tag);
        counts[(p.tag - 1) as usize] += 1;
    }
    // 540 expected per band; for independent uniform centres the count is binomial,
    // sd = √(6480·(1/12)·(11/12)) = 22.2; allow 4 sd (RSA is more even than that).
    for c in counts {
        assert!((c as f64 - 540.0).abs() < 4.0 * 22.2, "{counts:?}");
    }
    // Bands are equal-thickness slices of height, in order.
    let zmin = ps
        .iter()
        .map(|p| p.position.z)
        .fold(f64::INFINITY, f64::min);
    let zmax = ps.iter().map(|p| p.position.z).fold(0.0, f64::max);
    for p in ps {
        let k = (((p.position.z - zmin) / (zmax - zmin) * 12.0).floor() as u32).min(11);
        assert_eq!(p.tag, 1 + k);
    }
    let area = loaded.dem.generation[0].area_fraction.unwrap();
    assert!((0.47..0.49).contains(&area), "area fraction {area}");
}

/// The 2D hopper fill of SPEC §4.6 above its middle wall (z = 2): the trapezoid between
/// the 45° sides x = ±(1 + z), from z = 2 to 4, extruded over `span` along y, with the
/// generator lines `body` (target, sizes).
fn hopper_fill(span: &str, body: &str) -> String {
    case_text(
        1e-4,
        1e6,
        r#"
[[dem.walls]]
kind = "plane"
point = [0.0, 0.0, 2.0]
normal = [0.0, 0.0, 1.0]
"#,
        &format!(
            r#"
[[dem.particles.random]]
region = {{ kind = "polygon", plane = "xz", vertices = [[-3.0, 2.0], [3.0, 2.0], [5.0, 4.0], [-5.0, 4.0]], span = {span} }}
{body}
seed = 5
"#
        ),
    )
}

/// Whether sphere `p` lies between the hopper's middle wall, its top and its sides.
fn inside_the_hopper(p: &ParticleInit) -> bool {
    let (x, z, r) = (p.position.x, p.position.z, p.radius);
    z - r >= 2.0 - 1e-9 * r
        && z + r <= 4.0 + 1e-12
        && (1.0 + z - x.abs()) / 2f64.sqrt() >= r * (1.0 - 1e-9)
}

/// SPEC §4.6, 2D hopper: a 45° hopper (throat 2R = 2 m at z = 0, 4 m high) in the x–z
/// plane, a slab one particle thick, Gaussian radii as printed (r_min = 0.2 m,
/// r_max = 0.22 m, mean 0.21, sd = r_max − r_min); the fill is the part of the hopper
/// above the middle wall at z = 2 m (a wall of the scene, which the fill touches).
#[test]
fn hopper_fill_above_the_middle_wall() {
    let text = hopper_fill(
        "[0.0, 0.44]",
        "area_fraction = 0.4\nradius = { gaussian = { mean = 0.21, sd = 0.02, min = 0.2, max = 0.22 } }",
    );
    let loaded = load(&text, &[]).unwrap();
    let ps = &loaded.dem.particles;
    // 16 m² · 0.4 / (π·0.21²) ≈ 46 discs.
    assert!((40..=52).contains(&ps.len()), "{} particles", ps.len());
    assert!(brute_force_overlaps(ps, 0.0).is_empty());
    for p in ps {
        let (y, r) = (p.position.y, p.radius);
        assert!((0.2..=0.22).contains(&r));
        assert!(inside_the_hopper(p), "outside the hopper: {:?}", p.position);
        assert!(y - r >= -1e-12 && y + r <= 0.44 + 1e-12);
    }
    // Area fraction reached: Σπr² over the polygon area (6 + 10)/2·2 = 16 m², within
    // half the largest disc.
    let a: f64 = ps
        .iter()
        .map(|p| std::f64::consts::PI * p.radius.powi(2))
        .sum();
    let reached = a / 16.0;
    let largest = std::f64::consts::PI * 0.22f64.powi(2) / 16.0;
    assert!(
        (reached - 0.4).abs() <= 0.5 * largest,
        "area fraction {reached}"
    );
}

/// The 2D hopper fill as a flat layer (`span = [0.3, 0.3]`): every centre on the plane
/// y = 0.3 whatever its radius (disks in a plane, for plane strain), no overlap, inside the
/// polygon, the area fraction reached; `solid_fraction` is refused for it (no volume).
#[test]
fn a_flat_layer_puts_every_centre_on_its_plane() {
    let fill = |target: &str| {
        hopper_fill(
            "[0.3, 0.3]",
            &format!("{target}\nradius = {{ gaussian_ratio = {{ min = 0.1, ratio = 1.1 }} }}"),
        )
    };
    let ps = load(&fill("area_fraction = 0.4"), &[])
        .unwrap()
        .dem
        .particles;
    // 16 m² · 0.4 / (π·0.105²) ≈ 185 disks.
    assert!((160..=210).contains(&ps.len()), "{} particles", ps.len());
    assert!(brute_force_overlaps(&ps, 0.0).is_empty());
    for p in &ps {
        assert_eq!(p.position.y, 0.3, "off the layer's plane");
        assert!(inside_the_hopper(p), "outside the hopper: {:?}", p.position);
    }
    let a: f64 = ps
        .iter()
        .map(|p| std::f64::consts::PI * p.radius.powi(2))
        .sum();
    let largest = std::f64::consts::PI * 0.11f64.powi(2);
    assert!((a - 0.4 * 16.0).abs() <= largest, "{a} of 6.4 m²");
    let n = load(&fill("count = 50"), &[]).unwrap().dem.particles;
    assert_eq!(n.len(), 50);
    let e = load(&fill("solid_fraction = 0.3"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("solid_fraction") && e.contains("flat layer"),
        "{e}"
    );
    // A span going backwards is still refused.
    let bad = fill("count = 5").replace("span = [0.3, 0.3]", "span = [0.3, 0.2]");
    let e = load(&bad, &[]).unwrap_err().to_string();
    assert!(e.contains("span"), "{e}");
}

/// SPEC §4.6, 3D funnel: a 4 × 4 m dumping bin with a floor inclined at 30° (rising
/// towards +x), 6 m high, diameters uniform in [0.8, 1.2]·d_m with d_m = 0.45 m.
#[test]
fn dumping_bin_with_an_inclined_floor() {
    let t = 30f64.to_radians().tan();
    let text = case_text(
        1e-4,
        1e7,
        "",
        &format!(
            r#"
[[dem.particles.random]]
count = 400
diameter = {{ uniform = [0.36, 0.54] }}
seed = 6
[dem.particles.random.region]
kind = "polyhedron"
planes = [
  {{ point = [0.0, 0.0, 0.0], normal = [{nx}, 0.0, 1.0] }},
  {{ point = [0.0, 0.0, 6.0], normal = [0.0, 0.0, -1.0] }},
  {{ point = [0.0, 0.0, 0.0], normal = [1.0, 0.0, 0.0] }},
  {{ point = [4.0, 0.0, 0.0], normal = [-1.0, 0.0, 0.0] }},
  {{ point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }},
  {{ point = [0.0, 4.0, 0.0], normal = [0.0, -1.0, 0.0] }},
]
"#,
            nx = -t
        ),
    );
    let ps = load(&text, &[]).unwrap().dem.particles;
    assert_eq!(ps.len(), 400);
    assert!(brute_force_overlaps(&ps, 0.0).is_empty());
    let floor_n = nalgebra::Vector3::new(-t, 0.0, 1.0).normalize();
    for p in &ps {
        let c = p.position;
        assert!(
            c.dot(&floor_n) >= p.radius * (1.0 - 1e-9),
            "under the floor"
        );
        assert!(c.z + p.radius <= 6.0 + 1e-12);
        for a in 0..2 {
            assert!(c[a] - p.radius >= -1e-12 && c[a] + p.radius <= 4.0 + 1e-12);
        }
        assert!((0.18..=0.27).contains(&p.radius));
    }
}

#[test]
fn layered_fills_and_mixed_generators_do_not_overlap() {
    // A fixed lattice (a rough floor), an explicit sphere, then two random fills of
    // different materials in overlapping regions: none overlaps another.
    let text = r#"
[run]
duration = 1e-3
[dem]
dt = 1e-5
[dem.contact]
stiffness = "direct"
kn = 1e3
[[dem.materials]]
name = "sand"
density = 2650.0
[[dem.materials]]
name = "glass"
density = 2500.0
[dem.particles]
material = "sand"
list = [{ position = [0.005, 0.005, 0.005], radius = 0.003, tag = 9 }]
[dem.particles.lattice]
counts = [10, 10, 1]
radius = 0.5e-3
first = [0.5e-3, 0.5e-3, 0.5e-3]
spacing = [1e-3, 1e-3, 1e-3]
fixed = true
tag = 8
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.01, 0.01, 0.01] }
count = 300
radius = { list = [0.3e-3, 0.5e-3], fractions = [0.5, 0.5], by = "volume" }
seed = 1
[[dem.particles.random]]
region = { kind = "cylinder", base = [0.005, 0.005, 0.0], axis = [0.0, 0.0, 1.0], radius = 0.005, height = 0.01 }
count = 100
radius = { list = [0.4e-3], counts = [100] }
material = "glass"
seed = 1
tag = 2
"#;
    let loaded = load(text, &[]).unwrap();
    let ps: &[ParticleInit] = &loaded.dem.particles;
    assert_eq!(ps.len(), 1 + 100 + 300 + 100);
    // The lattice spheres touch (spacing 2r): rounding leaves ~1e-19 m; the loader's
    // check accepts 1e-9 of the radius.
    let over = brute_force_overlaps(ps, 1e-9 * 0.3e-3);
    assert!(over.is_empty(), "{over:?}");
    assert_eq!(ps[0].tag, 9);
    assert!(ps[1..101].iter().all(|p| p.fixed && p.tag == 8));
    assert!(ps[401..].iter().all(|p| p.material == 1 && p.tag == 2));
    for p in &ps[401..] {
        let rho = ((p.position.x - 0.005).powi(2) + (p.position.y - 0.005).powi(2)).sqrt();
        assert!(rho + p.radius <= 0.005 * (1.0 + 1e-9));
    }
    // By volume 50/50 of r = 0.3 and 0.5 mm: by number 0.5^3/(0.3^3 + 0.5^3) = 82 %
    // small. Proportion's standard error √(p(1−p)/300) = 2.2 %: 4 standard errors.
    let small = ps[101..401].iter().filter(|p| p.radius == 0.3e-3).count() as f64 / 300.0;
    let want = 0.125 / (0.027 + 0.125);
    assert!((small - want).abs() < 4.0 * 0.022, "{small} vs {want}");
}

/// A polydisperse 3D box fill of 10,000 spheres (d 0.8–1.2 mm, volume fraction 0.3),
/// with the initial-overlap check of the loader, completes; and so does the check on a
/// lattice of 10⁵ spheres. No timing assertion (the machine is shared); the times are
/// printed.
#[test]
fn ten_thousand_particle_fill_and_a_hundred_thousand_particle_check() {
    // 10,000 spheres of mean volume π/6·E[d³] at φ = 0.3: a cube of side ~27 mm.
    let text = case_text(
        SAND_DT,
        SAND_KN,
        &box_planes([0.0; 3], [0.0272; 3]),
        r#"
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.0272, 0.0272, 0.0272] }
count = 10000
diameter = { uniform = [0.8e-3, 1.2e-3] }
order = "largest_first"
seed = 10
"#,
    );
    let t0 = std::time::Instant::now();
    let loaded = load(&text, &[]).unwrap();
    println!(
        "10,000-sphere fill: {:.3} s, {} trial positions, solid fraction {:.4}",
        t0.elapsed().as_secs_f64(),
        loaded.dem.generation[0].attempts,
        loaded.dem.generation[0].solid_fraction
    );
    assert_eq!(loaded.dem.particles.len(), 10_000);
    // 10⁵ touching spheres on a lattice in a box of planes.
    let text = case_text(
        SAND_DT,
        SAND_KN,
        &box_planes([0.0; 3], [0.1, 0.05, 0.02]),
        r#"
[dem.particles.lattice]
counts = [100, 50, 20]
radius = 0.5e-3
first = [0.5e-3, 0.5e-3, 0.5e-3]
spacing = [1e-3, 1e-3, 1e-3]
"#,
    );
    let t0 = std::time::Instant::now();
    let loaded = load(&text, &[]).unwrap();
    println!(
        "10^5-sphere lattice with the overlap check: {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(loaded.dem.particles.len(), 100_000);
    let t0 = std::time::Instant::now();
    load(&text, &["dem.allow_initial_overlap=true"]).unwrap();
    println!(
        "the same without the overlap check: {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    // One sphere moved into its neighbour is caught.
    let e = load(
        &text,
        &["dem.particles.list=[{position = [0.0019, 0.0005, 0.0005], radius = 0.5e-3}]"],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("overlap by"), "{e}");
}

#[test]
fn the_random_box_reference_case_loads() {
    let loaded = yadefoam::reference::load("random_box", &[]).unwrap();
    let ps = &loaded.dem.particles;
    assert_eq!(ps.len(), 10_000);
    assert!(ps.iter().all(|p| p.tag < 10));
    let phi = loaded.dem.generation[0].solid_fraction;
    assert!((0.26..0.28).contains(&phi), "solid fraction {phi}");
}

#[test]
fn a_uniform_distribution_by_mean_and_ratio_is_the_one_of_spec_4_6() {
    // SPEC §4.6: d in [2 d_m/(r + 1), 2 d_m r/(r + 1)] = [0.8, 1.2]·d_m for r = 1.5; the
    // same assembly as `uniform = [0.8e-3, 1.2e-3]` from the same seed.
    let fill = |size: &str| {
        case_text(
            SAND_DT,
            SAND_KN,
            &box_planes([0.0; 3], [0.02; 3]),
            &format!(
                r#"
[[dem.particles.random]]
region = {{ kind = "box", min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }}
count = 500
diameter = {size}
seed = 5
"#
            ),
        )
    };
    let a = load(
        &fill("{ uniform_ratio = { mean = 1.0e-3, ratio = 1.5 } }"),
        &[],
    )
    .unwrap()
    .dem
    .particles;
    let b = load(&fill("{ uniform = [0.8e-3, 1.2e-3] }"), &[])
        .unwrap()
        .dem
        .particles;
    for (p, q) in a.iter().zip(&b) {
        assert!(
            (p.radius - q.radius).abs() <= 1e-15 * q.radius,
            "{} vs {}",
            p.radius,
            q.radius
        );
    }
    // The mean is one key for a sweep.
    let c = load(
        &fill("{ uniform_ratio = { mean = 1.0e-3, ratio = 1.5 } }"),
        &["dem.particles.random.0.diameter.uniform_ratio.mean=0.9e-3"],
    )
    .unwrap()
    .dem
    .particles;
    assert!(c
        .iter()
        .all(|p| (0.36e-3 - 1e-12..=0.54e-3 + 1e-12).contains(&p.radius)));
    for (size, key) in [
        (
            "{ uniform_ratio = { mean = 1.0e-3, ratio = 0.5 } }",
            "uniform_ratio.ratio",
        ),
        (
            "{ uniform_ratio = { mean = -1.0, ratio = 1.5 } }",
            "uniform_ratio.mean",
        ),
        (
            "{ uniform_ratio = { mean = 1.0e-3, ratio = 1.5 }, uniform = [1e-3, 1e-3] }",
            "exactly one",
        ),
        (
            "{ gaussian_ratio = { min = 1.0e-3, ratio = 0.9 } }",
            "gaussian_ratio.ratio",
        ),
        (
            "{ gaussian_ratio = { min = 0.0, ratio = 1.1 } }",
            "gaussian_ratio.min",
        ),
        (
            "{ gaussian_ratio = { min = 1.0e-3, ratio = 1.1 }, uniform = [1e-3, 1e-3] }",
            "exactly one",
        ),
    ] {
        let e = load(&fill(size), &[]).unwrap_err().to_string();
        assert!(e.contains(key), "{size}: {e}");
    }
    // SPEC §4.6's 2D sizes by r_min and the ratio: the same draws as the Gaussian written
    // out (mean ½ (r_min + r_max), sd r_max − r_min, kept to [r_min, r_max]).
    let g = load(
        &fill("{ gaussian_ratio = { min = 0.9e-3, ratio = 1.1 } }"),
        &[],
    )
    .unwrap()
    .dem
    .particles;
    let (lo, hi) = (0.9e-3, 0.9e-3 * 1.1);
    let h = load(
        &fill(&format!(
            "{{ gaussian = {{ mean = {}, sd = {}, min = {lo}, max = {hi} }} }}",
            0.5 * (lo + hi),
            hi - lo
        )),
        &[],
    )
    .unwrap()
    .dem
    .particles;
    assert_eq!(g.len(), h.len());
    for (p, q) in g.iter().zip(&h) {
        assert_eq!(p.radius, q.radius);
        assert!((0.5 * lo..=0.5 * hi).contains(&p.radius), "{}", p.radius);
    }
    // r_min is one key for a sweep.
    let k = load(
        &fill("{ gaussian_ratio = { min = 0.9e-3, ratio = 1.1 } }"),
        &["dem.particles.random.0.diameter.gaussian_ratio.min=0.8e-3"],
    )
    .unwrap()
    .dem
    .particles;
    assert!(k
        .iter()
        .all(|p| (0.4e-3..=0.44e-3 + 1e-15).contains(&p.radius)));
}
