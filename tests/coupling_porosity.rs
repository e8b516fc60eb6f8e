//! Porosity models (SPEC §1.1): centre binning on the 1D column, exact volume division.

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use yadefoam::coupling::porosity::{sphere_box_volume, sphere_volume};
use yadefoam::coupling::{CellFields, CellGrid, ParticleView, PorosityModel};

/// The 1D column of SPEC §4.3: 1 mm × 1 mm × 2 mm cells, one dummy cell below z = 0 and one
/// above the 100 touching spheres (d = 1 mm), 52 cells.
/// Grid, positions, velocities, radii.
type Column = (CellGrid, Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<f64>);

fn column() -> Column {
    let grid = CellGrid::new(
        Vector3::new(0.0, 0.0, -2e-3),
        Vector3::new(1e-3, 1e-3, 2e-3),
        [1, 1, 52],
        "grid",
    )
    .unwrap();
    let pos: Vec<_> = (1..=100)
        .map(|i| Vector3::new(0.5e-3, 0.5e-3, (i as f64 - 0.5) * 1e-3))
        .collect();
    let vel = vec![Vector3::zeros(); 100];
    let radii = vec![0.5e-3; 100];
    (grid, pos, vel, radii)
}

#[test]
fn column_porosity_is_one_minus_pi_over_six() {
    let (grid, pos, vel, radii) = column();
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &radii,
    };
    for model in [PorosityModel::Centre, PorosityModel::Divided] {
        let mut f = CellFields::new(grid.n_cells());
        model.compute(&grid, &view, 0.05, &mut f).unwrap();
        assert_eq!(f.porosity[0], 1.0, "{model:?}: bottom dummy cell");
        assert_eq!(f.porosity[51], 1.0, "{model:?}: top dummy cell");
        let exact = 1.0 - PI / 6.0;
        for c in 1..=50 {
            // Centre binning: 1 − 2V_p/V_cell, exact to rounding (4 ulp). Divided: the spheres
            // touch the cell faces; any protrusion is rounding-sized, so the same 1e-15.
            assert!(
                (f.porosity[c] - exact).abs() < 1e-15,
                "{model:?} cell {c}: {}",
                f.porosity[c]
            );
            assert!((f.mean_diameter[c] - 1e-3).abs() < 1e-18);
        }
        println!(
            "{model:?}: n = {:.16} (1 − π/6 = {exact:.16})",
            f.porosity[25]
        );
    }
}

/// Positions, velocities, radii.
type Spheres = (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<f64>);

fn random_spheres(
    rng: &mut ChaCha8Rng,
    grid: &CellGrid,
    n: usize,
    margin_inside_cell: bool,
) -> Spheres {
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    let mut rad = Vec::new();
    let s = grid.spacing;
    let ext = Vector3::new(
        s.x * grid.dims[0] as f64,
        s.y * grid.dims[1] as f64,
        s.z * grid.dims[2] as f64,
    );
    let smin = s.x.min(s.y).min(s.z);
    while pos.len() < n {
        let r = rng.gen_range(0.05..0.45) * smin;
        let p = if margin_inside_cell {
            // Centre at least r from every face of its cell.
            let c = rng.gen_range(0..grid.n_cells());
            let (lo, hi) = grid.bounds(c);
            Vector3::new(
                rng.gen_range(lo.x + r..hi.x - r),
                rng.gen_range(lo.y + r..hi.y - r),
                rng.gen_range(lo.z + r..hi.z - r),
            )
        } else {
            // Anywhere with the sphere inside the domain; most cross cell faces.
            grid.origin
                + Vector3::new(
                    rng.gen_range(r..ext.x - r),
                    rng.gen_range(r..ext.y - r),
                    rng.gen_range(r..ext.z - r),
                )
        };
        pos.push(p);
        vel.push(Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ));
        rad.push(r);
    }
    (pos, vel, rad)
}

fn test_grid() -> CellGrid {
    CellGrid::new(
        Vector3::new(-0.01, 0.02, 0.0),
        Vector3::new(0.004, 0.005, 0.003),
        [4, 3, 5],
        "grid",
    )
    .unwrap()
}

#[test]
fn divided_conserves_solid_volume() {
    let grid = test_grid();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (pos, vel, rad) = random_spheres(&mut rng, &grid, 400, false);
    let mut worst = 0.0f64;
    // Per sphere: the split over all cells adds up to the sphere volume.
    for p in 0..pos.len() {
        let v = sphere_volume(rad[p]);
        let mut sum = 0.0;
        for c in 0..grid.n_cells() {
            let (lo, hi) = grid.bounds(c);
            sum += sphere_box_volume(&pos[p], rad[p], &lo, &hi);
        }
        worst = worst.max((sum - v).abs() / v);
    }
    println!("worst per-sphere relative volume error: {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    // Whole field: Σ solid volume = Σ V_p.
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let mut f = CellFields::new(grid.n_cells());
    PorosityModel::Divided
        .compute(&grid, &view, 0.05, &mut f)
        .unwrap();
    let total: f64 = f.solid_volume.iter().sum();
    let exact: f64 = rad.iter().map(|&r| sphere_volume(r)).sum();
    let rel = (total - exact).abs() / exact;
    println!("total solid volume relative error: {rel:.2e}");
    assert!(rel < 1e-12, "{rel}");
    // Porosity consistent with the stored solid volume.
    for c in 0..grid.n_cells() {
        let n = (1.0 - f.solid_volume[c] / grid.cell_volume()).clamp(0.05, 1.0);
        assert!((f.porosity[c] - n).abs() < 1e-15);
    }
}

#[test]
fn divided_equals_centre_for_spheres_inside_cells() {
    let grid = test_grid();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (pos, vel, rad) = random_spheres(&mut rng, &grid, 300, true);
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let mut a = CellFields::new(grid.n_cells());
    let mut b = CellFields::new(grid.n_cells());
    PorosityModel::Centre
        .compute(&grid, &view, 0.05, &mut a)
        .unwrap();
    PorosityModel::Divided
        .compute(&grid, &view, 0.05, &mut b)
        .unwrap();
    for c in 0..grid.n_cells() {
        // Tolerance 1e-14: both models then add the same full sphere volumes in the same order.
        assert!((a.porosity[c] - b.porosity[c]).abs() < 1e-14, "cell {c}");
        assert!((a.mean_velocity[c] - b.mean_velocity[c]).norm() < 1e-14);
        assert!((a.mean_diameter[c] - b.mean_diameter[c]).abs() < 1e-17);
    }
}

#[test]
fn volume_weighted_means_floor_and_outside_particles() {
    let grid = CellGrid::new(
        Vector3::zeros(),
        Vector3::new(1.0, 1.0, 1.0),
        [2, 1, 1],
        "grid",
    )
    .unwrap();
    let pos = [
        Vector3::new(0.5, 0.5, 0.5),
        Vector3::new(0.3, 0.5, 0.5),
        Vector3::new(5.0, 0.5, 0.5), // outside: ignored
    ];
    let vel = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        Vector3::new(9.0, 9.0, 9.0),
    ];
    let rad = [0.2, 0.1, 0.3];
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let mut f = CellFields::new(2);
    PorosityModel::Centre
        .compute(&grid, &view, 0.05, &mut f)
        .unwrap();
    let (v1, v2) = (sphere_volume(0.2), sphere_volume(0.1));
    let um = (Vector3::new(1.0, 0.0, 0.0) * v1 + Vector3::new(0.0, 2.0, 0.0) * v2) / (v1 + v2);
    assert!((f.mean_velocity[0] - um).norm() < 1e-15);
    assert!((f.mean_diameter[0] - (0.4 * v1 + 0.2 * v2) / (v1 + v2)).abs() < 1e-15);
    assert!((f.porosity[0] - (1.0 - v1 - v2)).abs() < 1e-15);
    assert_eq!(f.porosity[1], 1.0);
    assert_eq!(f.mean_velocity[1], Vector3::zeros());
    // Over-full cell: clamped to the floor.
    let big = [0.9];
    let view = ParticleView {
        positions: &pos[..1],
        velocities: &vel[..1],
        radii: &big,
    };
    PorosityModel::Centre
        .compute(&grid, &view, 0.05, &mut f)
        .unwrap();
    assert_eq!(f.porosity[0], 0.05);
    // Wrong buffer size is an error, not a panic.
    let mut small = CellFields::new(1);
    assert!(PorosityModel::Centre
        .compute(&grid, &view, 0.05, &mut small)
        .is_err());
}
