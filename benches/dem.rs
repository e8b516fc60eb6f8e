//! Native DEM step on a settled, frictional, polydisperse packing of 10,000 spheres
//! (≈ 5.5 contacts per particle). `yadefoam bench dem` reports the same figure as
//! particle-steps per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn dem_step(c: &mut Criterion) {
    let n = 10_000;
    let mut dem = yadefoam::bench::packing(n);
    for _ in 0..1000 {
        dem.step();
    }
    let mut g = c.benchmark_group("dem");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(20);
    g.bench_function("step_10k_settled_packing", |b| b.iter(|| dem.step()));
    g.finish();
}

criterion_group!(benches, dem_step);
criterion_main!(benches);
