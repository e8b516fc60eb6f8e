//! Every wall kind on YADE against the native engine: one sphere dropped onto, or
//! pressed against, each kind (a triangle facet on its face, edge and corner, a tilted
//! rectangle, the floor and a corner of a container, the edge of a block, a wall of fixed
//! spheres), the contact force compared at every step; a wall removed and put back; the
//! angular velocities of a sphere rolling on a plane; a cylinder refused with its reason.
//!
//! Tolerance. YADE's contact stiffness is the native one bit for bit (the backend
//! tabulates `StiffnessRule::pair` per contact class) and the worker's dashpot uses the
//! native formula, so the engines differ only by rounding: YADE computes a facet's
//! geometry in the facet's own frame (about its incircle centre, through a rotation
//! matrix) and a box's in the box frame, the native engine in the global frame; YADE also
//! adds spring and dashpot separately. That moves the overlap by a few ulps of the
//! coordinates (~1e-16 m against overlaps of ~1e-3 m: ~1e-13 of the force), and over the
//! few hundred steps of one bounce the differences grow at most linearly. Measured: 2e-14
//! of the peak force at worst (the edges), positions to 2e-16 m. Required: contact forces
//! to 1e-12 of their peak at every step (`FORCE_RTOL`), positions to 1e-14 m
//! (`POS_ATOL`, ~1e-14 relative), and the same contacts at every step in both engines.
//! With friction (the rolling sphere) the plane's contact point lies on the wall surface
//! in both engines (`Wall` bodies), so the angular velocities agree to the same 1e-12
//! (measured 2e-16). (At facets and boxes YADE puts the contact point half-way into the
//! overlap, the native engine on the surface: with friction their torque arms differ by
//! δ/2, so the frictional cases here are on planes.)

mod yade_common;

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;
use yade_common::yade_or_skip;
use yadefoam::backends::yade::{YadeDem, YadeOptions};
use yadefoam::backends::DemBackend;
use yadefoam::case::Case;
use yadefoam::dem::setup::DemSetup;
use yadefoam::dem::NativeDem;

/// Contact forces of every step agree to this fraction of their peak (module docs).
const FORCE_RTOL: f64 = 1e-12;
/// Positions agree to this [m] (module docs).
const POS_ATOL: f64 = 1e-14;

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn vtoml(v: Vector3<f64>) -> String {
    format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z)
}

/// One sphere (r = 0.1 m, 2600 kg/m³) at `x` with velocity `u`, `walls` (TOML), direct
/// rule kn = ks = 2e5 N/m, viscous damping 0.2, leap-frog, Δt = 1e-4 s.
fn scene(x: Vector3<f64>, u: Vector3<f64>, friction_deg: f64, walls: &str) -> DemSetup {
    let text = format!(
        r#"
[run]
duration = 1.0
[dem]
dt = 1.0e-4
first_step = "leapfrog"
[dem.contact]
stiffness = "direct"
kn = 2.0e5
friction_pp_deg = {friction_deg}
friction_pw_deg = {friction_deg}
[dem.damping]
kind = "viscous"
ratio = 0.2
[[dem.materials]]
name = "m"
density = 2600.0
[dem.particles]
list = [{{ position = {}, radius = 0.1, velocity = {} }}]
{walls}
"#,
        vtoml(x),
        vtoml(u)
    );
    Case::from_str(&text, Path::new("yade_walls/case.toml"), &[])
        .unwrap_or_else(|e| panic!("{e}"))
        .dem
}

fn facet(vertices: &[Vector3<f64>]) -> String {
    let vs: Vec<String> = vertices.iter().map(|v| vtoml(*v)).collect();
    format!(
        "[[dem.walls]]\nkind = \"facet\"\nvertices = [{}]\n",
        vs.join(", ")
    )
}

fn options(opts: &YadeOptions) -> YadeOptions {
    YadeOptions {
        contacts_every_exchange: Some(true),
        ..opts.clone()
    }
}

/// Sum of the normal forces of the contacts of each (particle, body) key.
fn forces(dem: &dyn DemBackend) -> BTreeMap<(usize, usize), f64> {
    let mut m = BTreeMap::new();
    for c in dem.contact_forces() {
        *m.entry((c.a, c.b)).or_insert(0.0) += c.normal_force;
    }
    m
}

/// Run both engines `steps` single steps; compare contacts, forces and positions at each.
/// Returns (peak force, worst force difference, steps with contact).
fn compare(label: &str, opts: &YadeOptions, setup: &DemSetup, steps: u64) -> (f64, f64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(setup, dir.path(), &options(opts)).unwrap();
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); setup.particles.len()];
    let (mut fmax, mut dforce, mut dpos) = (0.0f64, 0.0f64, 0.0f64);
    let mut touching = 0;
    for step in 1..=steps {
        yade.advance(1, &zero).unwrap();
        native.advance(1, &zero).unwrap();
        let (fy, fnat) = (forces(&yade), forces(&native));
        assert_eq!(
            fy.keys().collect::<Vec<_>>(),
            fnat.keys().collect::<Vec<_>>(),
            "{label}: contacts differ at step {step}"
        );
        assert_eq!(
            yade.stats().contacts,
            native.stats().contacts,
            "{label}: step {step}"
        );
        for (k, f) in &fnat {
            fmax = fmax.max(f.abs());
            dforce = dforce.max((f - fy[k]).abs());
        }
        touching += u64::from(!fnat.is_empty());
        for (py, pn) in yade.positions().iter().zip(native.positions()) {
            dpos = dpos.max((py - pn).norm());
        }
    }
    yade.finish().unwrap();
    eprintln!(
        "{label}: {touching} of {steps} steps in contact, peak force {fmax:.4e} N, worst \
         difference {:.2e} of it, positions to {dpos:.1e} m",
        dforce / fmax
    );
    assert!(touching > 20, "{label}: the sphere must reach the wall");
    assert!(
        dforce <= FORCE_RTOL * fmax,
        "{label}: force difference {dforce:e} N"
    );
    assert!(dpos <= POS_ATOL, "{label}: position difference {dpos:e} m");
    (fmax, dforce, touching)
}

#[test]
fn every_wall_kind_gives_the_native_contact_force_on_yade() {
    let Some(opts) = yade_or_skip("every_wall_kind_gives_the_native_contact_force_on_yade") else {
        return;
    };
    let down = v(0.0, 0.0, -1.0);
    // A triangle in the plane z = 0, tilted 10° about x.
    let (s, c) = 10f64.to_radians().sin_cos();
    let ey = v(0.0, c, s);
    let tri = facet(&[
        v(-1.0, -0.5 * c, -0.5 * s),
        v(1.0, -0.5 * c, -0.5 * s),
        ey * 0.8,
    ]);
    // face, just beside an edge (centre beyond it in the plane), beside the apex
    compare(
        "triangle face",
        &opts,
        &scene(v(0.0, 0.0, 0.15), down, 0.0, &tri),
        800,
    );
    compare(
        "triangle edge",
        &opts,
        &scene(v(0.3, -0.5 * c - 0.06, -0.5 * s + 0.09), down, 0.0, &tri),
        800,
    );
    compare(
        "triangle corner",
        &opts,
        &scene(ey * 0.8 + v(0.03, 0.04, 0.11), down, 0.0, &tri),
        800,
    );
    // A rectangle tilted about an oblique axis (a thin oriented box in YADE).
    let (s, c) = 25f64.to_radians().sin_cos();
    let e1 = v(c, 0.0, s) * 1.2;
    let e2 = v(-s * 0.3, 1.0, c * 0.3).normalize() * 0.9;
    let e2 = e2 - e1 * (e1.dot(&e2) / e1.norm_squared());
    let o = v(-0.6, -0.45, -0.2);
    let rect = facet(&[o, o + e1, o + e1 + e2, o + e2]);
    let n = e1.cross(&e2).normalize();
    let mid = o + (e1 + e2) * 0.5;
    compare(
        "rectangle face",
        &opts,
        &scene(mid + n * 0.12, down, 0.0, &rect),
        800,
    );
    compare(
        "rectangle edge",
        &opts,
        &scene(
            o + e1 * 0.5 - e2.normalize() * 0.05 + n * 0.09,
            down,
            0.0,
            &rect,
        ),
        800,
    );
    // A container open at the top: on the floor, and into a corner (three faces).
    let bin = r#"
[[dem.walls]]
kind = "box"
name = "bin"
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 2.0]
open = ["zmax"]
"#;
    compare(
        "box floor",
        &opts,
        &scene(v(0.5, 0.4, 0.15), down, 0.0, bin),
        600,
    );
    let (_, _, corner) = compare(
        "box corner",
        &opts,
        &scene(v(0.12, 0.13, 0.14), v(-0.5, -0.4, -1.0), 0.0, bin),
        800,
    );
    assert!(corner > 100);
    // The edge of a solid block.
    let block = r#"
[[dem.walls]]
kind = "block"
min = [-1.0, -1.0, -1.0]
max = [0.0, 1.0, 0.0]
"#;
    compare(
        "block edge",
        &opts,
        &scene(v(0.05, 0.2, 0.12), down, 0.0, block),
        800,
    );
    // A wall of fixed spheres, hit off-centre.
    let spheres = r#"
[[dem.walls]]
kind = "spheres"
radius = 0.1
first = [-0.4, -0.4, 0.0]
along = [0.8, 0.0, 0.0]
across = [0.0, 0.8, 0.0]
"#;
    compare(
        "spheres",
        &opts,
        &scene(v(0.03, 0.11, 0.22), down, 0.0, spheres),
        800,
    );
}

#[test]
fn a_wall_removed_and_put_back_on_yade_as_on_native() {
    let Some(opts) = yade_or_skip("a_wall_removed_and_put_back_on_yade_as_on_native") else {
        return;
    };
    // A sphere on a middle facet above a floor plane: removed after 500 steps, the
    // sphere falls to the floor; put back after 3000 steps (the sphere is below it).
    let walls = format!(
        "{}[[dem.walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, -0.5]\nnormal = [0.0, 0.0, 1.0]\n",
        facet(&[
            v(-1.0, -1.0, 0.0),
            v(1.0, -1.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(-1.0, 1.0, 0.0)
        ])
    );
    let setup = scene(v(0.1, 0.2, 0.1001), v(0.0, 0.0, 0.0), 0.0, &walls);
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(&setup, dir.path(), &options(&opts)).unwrap();
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); 1];
    let mut dz: f64 = 0.0;
    for step in 1..=12_000u64 {
        if step == 500 || step == 3000 {
            let on = step == 3000;
            yade.set_wall_enabled(0, on).unwrap();
            native.set_wall_enabled(0, on).unwrap();
            assert_eq!(forces(&yade), forces(&native), "contacts after the switch");
            if !on {
                assert!(forces(&native).is_empty(), "contacts dropped at once");
            }
        }
        yade.advance(1, &zero).unwrap();
        native.advance(1, &zero).unwrap();
        assert_eq!(
            yade.stats().contacts,
            native.stats().contacts,
            "step {step}"
        );
        dz = dz.max((yade.positions()[0] - native.positions()[0]).norm());
    }
    // on the floor at the end
    let z = native.positions()[0].z;
    assert!((z + 0.4).abs() < 0.01, "z = {z}");
    assert_eq!(forces(&native).keys().next(), Some(&(0, 2)));
    eprintln!("removed wall: positions agree to {dz:.1e} m");
    assert!(dz <= POS_ATOL);
    let e = yade.set_wall_enabled(5, false).unwrap_err().to_string();
    assert!(e.contains("wall 5 does not exist"), "{e}");
    yade.finish().unwrap();
}

#[test]
fn angular_velocities_of_a_sphere_rolling_on_a_plane() {
    let Some(opts) = yade_or_skip("angular_velocities_of_a_sphere_rolling_on_a_plane") else {
        return;
    };
    // Thrown sideways onto the floor with friction 30°: it slides, then rolls.
    let floor =
        "[[dem.walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n";
    let setup = scene(v(0.0, 0.0, 0.11), v(1.0, 0.5, -0.5), 30.0, floor);
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); 1];
    let (mut dw, mut wmax): (f64, f64) = (0.0, 0.0);
    for _ in 0..400 {
        yade.advance(5, &zero).unwrap();
        native.advance(5, &zero).unwrap();
        let (wy, wn) = (yade.angular_velocities()[0], native.angular_velocities()[0]);
        dw = dw.max((wy - wn).norm());
        wmax = wmax.max(wn.norm());
    }
    // rolling at the end: the contact point's velocity v + ω × (−r e_z) is small against
    // v (the elastic shear spring keeps a small oscillation)
    let (w, u) = (native.angular_velocities()[0], native.velocities()[0]);
    assert!(wmax > 1.0, "the sphere spins: {wmax}");
    let slip = (u + w.cross(&v(0.0, 0.0, -0.1))).norm();
    assert!(
        slip < 0.1 * u.norm(),
        "rolls: slip {slip} at speed {}",
        u.norm()
    );
    eprintln!(
        "angular velocities agree to {:.1e} of {wmax:.3} rad/s",
        dw / wmax
    );
    assert!(dw <= FORCE_RTOL * wmax);
    yade.finish().unwrap();
}

#[test]
fn cylinders_are_refused_on_yade_with_the_reason() {
    let Some(opts) = yade_or_skip("cylinders_are_refused_on_yade_with_the_reason") else {
        return;
    };
    let walls = r#"
[[dem.walls]]
kind = "cylinder"
start = [0.0, 0.0, 0.0]
end = [0.0, 0.0, 1.0]
radius = 0.5
cap_start = true
"#;
    let setup = scene(v(0.0, 0.0, 0.3), v(0.0, 0.0, 0.0), 0.0, walls);
    let dir = tempfile::tempdir().unwrap();
    let e = YadeDem::start_with(&setup, dir.path(), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wall 0: a cylinder") && e.contains("not supported by the YADE backend"),
        "{e}"
    );
}
