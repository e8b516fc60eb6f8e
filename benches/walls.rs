//! Wall cost per step against the number of walls away from the particles: the settled,
//! frictional packing of 10,000 spheres of `yadefoam bench dem` in a closed `box`
//! container (six faces, each touched by a layer of spheres), with 0, 12, 48 and 192
//! extra triangular facets placed 1 m away. The wall broad phase enters a facet into no
//! cell of its grid unless its bounds come within r_max + skin of the particles, so the
//! step time should not change with the number of far facets (the ratios are reported
//! in the README). In a settled packing the wall pairs are rarely rebuilt, so the group
//! `wall_pairs_build` also times the rebuild itself (every step of a flowing scene may
//! need one), against `wall_pairs_brute_force`: every particle tested against every wall
//! part, the cost the step paid before the wall broad phase.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::Vector3;
use yadefoam::dem::geometry::wall_broad_phase::WallBroadPhase;
use yadefoam::dem::geometry::walls::WallSet;
use yadefoam::dem::setup::{Wall, WallShape};
use yadefoam::dem::NativeDem;

fn scene(n: usize, far: usize) -> NativeDem {
    let mut setup = yadefoam::bench::packing_setup(n);
    // The packing's six planes bound [0, l]² × [0, h]; a container of the same box.
    let mut hi = Vector3::zeros();
    for w in &setup.walls {
        if let WallShape::Plane { point, .. } = w.shape {
            hi = hi.sup(&point);
        }
    }
    let material = setup.walls[0].material;
    setup.walls = vec![Wall::new(
        WallShape::Box {
            min: Vector3::zeros(),
            max: hi,
            open: vec![],
        },
        material,
    )];
    for k in 0..far {
        let o = Vector3::new(
            hi.x + 1.0 + 0.01 * (k % 16) as f64,
            0.01 * (k / 16) as f64,
            0.0,
        );
        setup.walls.push(Wall::new(
            WallShape::Facet {
                vertices: vec![
                    o,
                    o + Vector3::new(0.005, 0.0, 0.0),
                    o + Vector3::new(0.0, 0.005, 0.005),
                ],
                one_sided: false,
            },
            material,
        ));
    }
    let mut dem = NativeDem::new(setup);
    for _ in 0..500 {
        dem.step();
    }
    dem
}

/// A scene built on first use, so that a run of one benchmark (`cargo bench -- NAME`, or
/// the test runner's one process per benchmark) builds only the scene it times: criterion
/// calls a benchmark's routine only when its name is selected.
struct Lazy {
    n: usize,
    far: usize,
    dem: Option<NativeDem>,
}

impl Lazy {
    fn new(n: usize, far: usize) -> Lazy {
        Lazy { n, far, dem: None }
    }

    fn get(&mut self) -> &mut NativeDem {
        let (n, far) = (self.n, self.far);
        self.dem.get_or_insert_with(|| scene(n, far))
    }
}

fn wall_cost(c: &mut Criterion) {
    let n = 10_000;
    let mut g = c.benchmark_group("walls");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(20);
    for far in [0usize, 12, 48, 192] {
        let mut dem = Lazy::new(n, far);
        g.bench_with_input(BenchmarkId::new("far_facets", far), &far, |b, _| {
            let dem = dem.get();
            b.iter(|| dem.step())
        });
    }
    g.finish();

    let mut g = c.benchmark_group("wall_pairs_build");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(20);
    for far in [0usize, 12, 48, 192] {
        let mut dem = Lazy::new(n, far);
        let mut bp = WallBroadPhase::new(0.2e-3);
        g.bench_with_input(BenchmarkId::new("far_facets", far), &far, |b, _| {
            let dem = dem.get();
            let walls = WallSet::new(&dem.setup.walls);
            let p = &dem.state.particles;
            b.iter(|| bp.build(&walls, &p.position, &p.radius, &p.fixed))
        });
        g.bench_with_input(
            BenchmarkId::new("brute_force_far_facets", far),
            &far,
            |b, _| {
                let dem = dem.get();
                let walls = WallSet::new(&dem.setup.walls);
                let p = &dem.state.particles;
                b.iter(|| {
                    let mut k = 0usize;
                    for (x, r) in p.position.iter().zip(&p.radius) {
                        for part in 0..walls.parts() {
                            k += usize::from(walls.distance(part, x) < r + 0.2e-3);
                        }
                    }
                    k
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, wall_cost);
criterion_main!(benches);
