//! The `divided` porosity (each sphere's volume split exactly over the cells it overlaps,
//! `coupling::porosity`) of the 3D packed bed's lattice: 768 spheres of d = 1 mm at 1 mm
//! spacing on 4 × 4 × 8 cells of 2 mm, shifted by a tenth of a diameter so that most
//! spheres straddle one, two or three cell faces (the general sphere–box case), and the
//! `centre` model on the same spheres for scale.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use yadefoam::coupling::{CellFields, CellGrid, ParticleView, PorosityModel};

fn porosity(c: &mut Criterion) {
    let r = 0.5e-3;
    let mut x = Vec::new();
    for k in 0..12 {
        for j in 0..8 {
            for i in 0..8 {
                let p = Vector3::new(i as f64, j as f64, k as f64) * 1.0e-3;
                x.push(p + Vector3::repeat(r + 0.1e-3));
            }
        }
    }
    let n = x.len();
    let u = vec![Vector3::zeros(); n];
    let radii = vec![r; n];
    let view = ParticleView {
        positions: &x,
        velocities: &u,
        radii: &radii,
    };
    let grid = CellGrid::new(
        Vector3::zeros(),
        Vector3::repeat(2.0e-3),
        [4, 4, 8],
        "bench.grid",
    )
    .expect("grid");
    let mut out = CellFields::new(grid.n_cells());
    let mut g = c.benchmark_group("porosity");
    g.throughput(Throughput::Elements(n as u64));
    for (name, model) in [
        ("divided_768_lattice_bed", PorosityModel::Divided),
        ("centre_768_lattice_bed", PorosityModel::Centre),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                model
                    .compute(&grid, &view, 0.05, &mut out)
                    .expect("porosity")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, porosity);
criterion_main!(benches);
