//! Wall time per fluid step (run with
//! `cargo test --release --test cfd_perf -- --ignored --nocapture`).
//! Not a pass/fail test: it prints the timings for the report.

use std::time::Instant;

use nalgebra::Vector3;
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};
use yadefoam::cfd::{FluidInput, PisoSolver};

#[derive(serde::Deserialize)]
struct Case {
    fluid: FluidSection,
    mesh: MeshSection,
    cfd: CfdSection,
}

/// Time `steps` steps after 10 warm-up steps. With `vary`, the porosity changes every
/// step (as moving particles make it), so that the pressure equation has work to do.
fn time_steps(name: &str, text: &str, n: f64, ksl: f64, dt: f64, steps: usize, vary: bool) {
    let c: Case = toml::from_str(text).unwrap();
    let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let mut por = vec![n; nc];
    let mut por_old = vec![n; nc];
    let k = vec![ksl; nc];
    let up = vec![Vector3::zeros(); nc];
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &por)
        .unwrap();
    let mut p_it = 0;
    let mut u_it = 0;
    let mut t0 = Instant::now();
    for s in 0..steps + 10 {
        if s == 10 {
            t0 = Instant::now();
            p_it = 0;
            u_it = 0;
        }
        if vary {
            for (c, v) in por.iter_mut().enumerate() {
                *v = n + 0.01 * (0.1 * s as f64 + c as f64).sin();
            }
        }
        let input = FluidInput {
            porosity: &por,
            porosity_old: &por_old,
            ksl: &k,
            particle_velocity: &up,
        };
        let r = solver.step(&mut state, &input, dt).unwrap();
        p_it += r.p_iterations;
        u_it += r.u_iterations;
        por_old.copy_from_slice(&por);
    }
    let per = t0.elapsed().as_secs_f64() / steps as f64;
    eprintln!(
        "{name}: {nc} cells, {:.3} ms per step ({:.1} p iterations and {:.1} U iterations per step)",
        per * 1e3,
        p_it as f64 / steps as f64,
        u_it as f64 / steps as f64
    );
}

#[test]
#[ignore]
fn wall_time_per_step() {
    let column = r#"
        [fluid]
        density = 1000.0
        viscosity = 0.984e-3
        [mesh]
        origin = [0.0, 0.0, -0.002]
        cells = [1, 1, 52]
        lengths = [0.001, 0.001, 0.104]
        [cfd.patches.xmin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.xmax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.zmin]
        u = { type = "superficial_inlet", value = [0.0, 0.0, 0.005] }
        [cfd.patches.zmax]
        u = { type = "zero_gradient" }
        p = { type = "fixed_value", value = 0.0 }
    "#;
    time_steps(
        "1D column, fixed bed (default tolerances 1e-10)",
        column,
        0.4764,
        95.0,
        1e-5,
        20000,
        false,
    );
    time_steps(
        "1D column, porosity changing every step (1e-10)",
        column,
        0.4764,
        95.0,
        1e-5,
        20000,
        true,
    );
    let pile = r#"
        [fluid]
        density = 1000.0
        viscosity = 1.004e-3
        [mesh]
        cells = [100, 1, 100]
        lengths = [0.060, 0.001, 0.028]
        [cfd.solvers.p]
        tolerance = 1e-8
        [cfd.solvers.u]
        tolerance = 1e-8
        [cfd.patches.ymin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.zmax]
        u = { type = "zero_gradient" }
        p = { type = "fixed_value", value = 0.0 }
        [[cfd.patches.zmax.parts]]
        name = "kb"
        from = [0.0, 0.0, 0.028]
        to = [0.030, 0.001, 0.028]
        p = { type = "fixed_value", value = 200.0 }
        [[cfd.baffles]]
        axis = "x"
        position = 0.030
        from = [0.0, 0.0, 0.014]
        to = [0.060, 0.001, 0.028]
    "#;
    time_steps(
        "100 x 100 sheet pile, from rest (tolerances 1e-8)",
        pile,
        0.437,
        110.0,
        1e-5,
        200,
        false,
    );
    time_steps(
        "100 x 100 sheet pile, porosity changing (1e-8)",
        pile,
        0.437,
        110.0,
        1e-5,
        200,
        true,
    );
    let pile_tight = pile.replace("tolerance = 1e-8", "tolerance = 1e-10");
    time_steps(
        "100 x 100 sheet pile, porosity changing (1e-10)",
        &pile_tight,
        0.437,
        110.0,
        1e-5,
        200,
        true,
    );
}
