//! Native porous PISO step: the 52-cell column of the seepage case (steady and with a
//! porosity that changes every step, as moving particles make it) and a 100 × 100 2D
//! version of the same set-up with walls on the sides.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use yadefoam::cfd::{FluidInput, PisoSolver};
use yadefoam::verify::cases::load_reference;

fn solver(sets: &[&str]) -> PisoSolver {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let case = load_reference("upward_seepage", &sets).expect("reference case");
    let cc = case.coupled.expect("coupled case");
    let cfd = cc.cfd_for_stage(true);
    PisoSolver::from_case(&cc.fluid, &cc.mesh, &cfd).expect("solver")
}

fn bench_case(c: &mut Criterion, name: &str, sets: &[&str], vary: bool) {
    let mut s = solver(sets);
    let nc = s.mesh().n_cells();
    let n0 = 1.0 - std::f64::consts::PI / 6.0;
    let mut por = vec![n0; nc];
    let mut por_old = por.clone();
    let ksl = vec![160.0; nc];
    let up = vec![Vector3::zeros(); nc];
    let mut state = s.initial_state(vec![Vector3::zeros(); nc], &por).unwrap();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            if vary {
                for (i, v) in por.iter_mut().enumerate() {
                    *v = n0 + 0.01 * (0.1 * k as f64 + i as f64).sin();
                }
            }
            let input = FluidInput {
                porosity: &por,
                porosity_old: &por_old,
                ksl: &ksl,
                particle_velocity: &up,
            };
            s.step(&mut state, &input, 1e-5).unwrap();
            por_old.copy_from_slice(&por);
        })
    });
}

fn cfd(c: &mut Criterion) {
    bench_case(c, "piso_column_52_steady", &[], false);
    bench_case(c, "piso_column_52_moving_porosity", &[], true);
    let wall = "{type = \"fixed_value\", value = [0.0, 0.0, 0.0]}";
    let zg = "{type = \"zero_gradient\"}";
    let sets2d = [
        "mesh.cells=[100, 1, 100]",
        "mesh.lengths=[0.2, 0.001, 0.2]",
        &format!("cfd.patches.xmin.u={wall}"),
        &format!("cfd.patches.xmin.p={zg}"),
        &format!("cfd.patches.xmax.u={wall}"),
        &format!("cfd.patches.xmax.p={zg}"),
    ];
    let sets2d: Vec<&str> = sets2d.iter().map(|s| s.as_ref()).collect();
    bench_case(c, "piso_2d_100x100_moving_porosity", &sets2d, true);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = cfd
}
criterion_main!(benches);
