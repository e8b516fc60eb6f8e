//! Drag and fluid forces (SPEC §1.4–§1.6): Ergun consistency, seepage force, momentum source,
//! terminal settling velocity, outside-mesh particles, model selection by name.

use std::cell::RefCell;
use std::f64::consts::PI;

use nalgebra::Vector3;
use yadefoam::coupling::drag::ergun_wen_yu::reynolds;
use yadefoam::coupling::forces::momentum_source;
use yadefoam::coupling::porosity::sphere_volume;
use yadefoam::coupling::{
    CellGrid, CouplingConfig, DragLaw, DragModel, ExchangeFields, Fluid, ParticleView,
    PorosityModel,
};
use yadefoam::verify::ode::{solve_smooth, OdeOptions};
use yadefoam::verify::soil::{ergun_gradient, ergun_pressure_drop};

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
    (grid, pos, vec![Vector3::zeros(); 100], vec![0.5e-3; 100])
}

#[test]
fn beta_reproduces_ergun_packed_bed_law() {
    // SPEC §1.4 check: fixed particles, U = u*/n, n ∂p/∂z = −β U ⇒ −∂p/∂z = β u*/n², which must
    // equal Ergun's law (computed independently in verify::soil).
    let fluid = Fluid::water_table_6_1();
    for n in [0.35, 0.4764, 0.6, 0.8] {
        for u in [1e-4, 0.005, 0.01, 0.0165] {
            let beta = DragModel::ErgunWenYu.beta(n, 1e-3, u / n, &fluid);
            let lhs = beta * u / (n * n);
            let rhs = ergun_gradient(u, n, 1e-3, fluid.viscosity, fluid.density);
            assert!(
                (lhs - rhs).abs() < 1e-13 * rhs,
                "n {n} u {u}: {lhs} vs {rhs}"
            );
        }
    }
}

#[test]
fn seepage_force_per_bulk_volume_equals_pressure_gradient() {
    // SPEC §1.5 check on the real column: steady upward seepage u* through fixed particles.
    let (grid, pos, vel, rad) = column();
    let fluid = Fluid::water_table_6_1();
    let cfg = CouplingConfig::default();
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let nc = grid.n_cells();
    for u_star in [0.005, 0.010] {
        let mut fields = ExchangeFields::new(nc);
        // Interstitial velocity U = u*/n in every cell (n = 1 in the dummy cells).
        let mut u = vec![Vector3::zeros(); nc];
        cfg.exchange_fields(
            &grid,
            &view,
            &vec![Vector3::new(0.0, 0.0, u_star); nc],
            &fluid,
            &mut fields,
        )
        .unwrap();
        for (c, uc) in u.iter_mut().enumerate() {
            *uc = Vector3::new(0.0, 0.0, u_star / fields.cells.porosity[c]);
        }
        cfg.exchange_fields(&grid, &view, &u, &fluid, &mut fields)
            .unwrap();
        // Steady fluid momentum balance (Eq. 3.2 without inertia/viscosity): n ∇p = β(Ū_p − U).
        let grad: Vec<Vector3<f64>> = (0..nc)
            .map(|c| {
                fields.beta[c] * (fields.cells.mean_velocity[c] - u[c]) / fields.cells.porosity[c]
            })
            .collect();
        let mut fd = vec![Vector3::zeros(); pos.len()];
        let mut fb = vec![Vector3::zeros(); pos.len()];
        let g = Vector3::new(0.0, 0.0, -9.80665);
        cfg.particle_forces(
            &grid, &view, &fields, &u, &grad, &fluid, &g, &mut fd, &mut fb,
        )
        .unwrap();
        let mut per_cell = vec![0.0; nc];
        for (p, f) in fd.iter().enumerate() {
            per_cell[grid.cell_of(&pos[p]).unwrap()] += f.z;
        }
        for c in 1..=50 {
            let force_per_volume = per_cell[c] / grid.cell_volume();
            let minus_dpdz = -grad[c].z;
            assert!(
                (force_per_volume - minus_dpdz).abs() < 1e-12 * minus_dpdz,
                "cell {c}"
            );
        }
        // Total seepage force = base excess pressure × cross-section (Ergun Δp over H = 0.1 m).
        let total: f64 = fd.iter().map(|f| f.z).sum();
        let dp = ergun_pressure_drop(
            u_star,
            fields.cells.porosity[10],
            1e-3,
            fluid.viscosity,
            fluid.density,
            0.1,
        );
        println!(
            "u* = {u_star}: Σ f_z / A = {:.4} Pa, Ergun Δp = {dp:.4} Pa",
            total / 1e-6
        );
        assert!((total / 1e-6 - dp).abs() < 1e-10 * dp);
        // Buoyancy: −ρ V_p g, upward.
        assert!((fb[0].z - 1000.0 * sphere_volume(0.5e-3) * 9.80665).abs() < 1e-18);
    }
}

#[test]
fn momentum_source_is_reaction_of_drag() {
    // SPEC §1.6: S_cell = −(1/(ρ V_cell)) Σ [β/(1−n)](U − u_i)V_i = (β/ρ)(Ū_p − U).
    let (grid, pos, _, rad) = column();
    let vel: Vec<_> = (0..100)
        .map(|i| Vector3::new(1e-3 * (i as f64).sin(), 0.0, 2e-3 * (i as f64 * 0.7).cos()))
        .collect();
    let fluid = Fluid::water_table_6_1();
    let cfg = CouplingConfig::default();
    let nc = grid.n_cells();
    let u: Vec<_> = (0..nc)
        .map(|c| Vector3::new(0.0, 1e-3, 0.01 + 1e-4 * c as f64))
        .collect();
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let mut fields = ExchangeFields::new(nc);
    cfg.exchange_fields(&grid, &view, &u, &fluid, &mut fields)
        .unwrap();
    let zero = vec![Vector3::zeros(); nc];
    let mut fd = vec![Vector3::zeros(); 100];
    let mut fb = vec![Vector3::zeros(); 100];
    cfg.particle_forces(
        &grid,
        &view,
        &fields,
        &u,
        &zero,
        &fluid,
        &Vector3::new(0.0, 0.0, -9.81),
        &mut fd,
        &mut fb,
    )
    .unwrap();
    let mut ex = vec![Vector3::zeros(); nc];
    let mut im = vec![0.0; nc];
    momentum_source(&fields, &mut ex, &mut im).unwrap();
    for c in 0..nc {
        let mut sum = Vector3::zeros();
        for p in 0..100 {
            if grid.cell_of(&pos[p]) == Some(c) {
                sum += fd[p];
            }
        }
        let s_react = -sum / (fluid.density * grid.cell_volume());
        let s = ex[c] - im[c] * u[c];
        assert!(
            (s - s_react).norm() <= 1e-12 * s.norm().max(1e-30),
            "cell {c}: {s} vs {s_react}"
        );
        if c == 0 || c == 51 {
            assert_eq!(fields.beta[c], 0.0);
            assert_eq!(s, Vector3::zeros());
        }
    }
}

#[test]
fn single_sphere_reaches_schiller_naumann_terminal_velocity() {
    // One sphere in a large cell (n > 0.8: Wen–Yu branch) in still fluid: integrate
    // m dv/dt = m g + f_B + f_D with the coupling force; compare with the balance
    // 3π μ d v (1 + 0.15 Re^0.687) n^(−2.7) = (ρ_s − ρ_f) g V_p, Re = ρ n d v/μ, solved here by
    // bisection (independent of the drag code).
    let fluid = Fluid::water_table_6_1();
    let rho_s = 2650.0;
    let g = Vector3::new(0.0, 0.0, -9.80665);
    for d in [0.2e-3, 1e-3] {
        let r = 0.5 * d;
        let side = 20.0 * d;
        let grid = CellGrid::new(
            Vector3::zeros(),
            Vector3::new(side, side, side),
            [1, 1, 1],
            "grid",
        )
        .unwrap();
        let vp = sphere_volume(r);
        let m = rho_s * vp;
        let n = 1.0 - vp / grid.cell_volume();
        assert!(n > 0.8);
        let cfg = CouplingConfig {
            porosity: PorosityModel::Centre,
            ..CouplingConfig::default()
        };
        let pos = [Vector3::new(side / 2.0, side / 2.0, side / 2.0)];
        let rad = [r];
        let u = [Vector3::zeros()];
        let gp = [Vector3::zeros()];
        let bufs = RefCell::new((
            ExchangeFields::new(1),
            [Vector3::zeros()],
            [Vector3::zeros()],
        ));
        let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
            let vel = [Vector3::new(0.0, 0.0, y[0])];
            let view = ParticleView {
                positions: &pos,
                velocities: &vel,
                radii: &rad,
            };
            let mut b = bufs.borrow_mut();
            let (fields, fd, fb) = &mut *b;
            cfg.exchange_fields(&grid, &view, &u, &fluid, fields)
                .unwrap();
            cfg.particle_forces(&grid, &view, fields, &u, &gp, &fluid, &g, fd, fb)
                .unwrap();
            dy[0] = (m * g.z + fb[0].z + fd[0].z) / m;
        };
        let v_end = solve_smooth(rhs, 0.0, &[0.0], &[2.0], &OdeOptions::default()).unwrap()[0][0];
        // Independent terminal velocity.
        let balance = |v: f64| {
            let re = fluid.density * n * d * v / fluid.viscosity;
            3.0 * PI * fluid.viscosity * d * v * (1.0 + 0.15 * re.powf(0.687)) * n.powf(-2.7)
                - (rho_s - fluid.density) * 9.80665 * vp
        };
        let (mut lo, mut hi) = (0.0, 10.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if balance(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let vt = -0.5 * (lo + hi);
        let re = reynolds(n, d, vt, &fluid);
        println!(
            "d = {d}: terminal v = {vt:.6} m/s (Re = {re:.2}), integrated v(2 s) = {v_end:.6} m/s"
        );
        assert!(re < 1000.0);
        // After 2 s (≫ the relaxation time, ≤ 0.03 s) the velocity is terminal to 1e-8 relative.
        assert!((v_end - vt).abs() < 1e-8 * vt.abs(), "{v_end} vs {vt}");
    }
}

#[test]
fn particles_outside_the_mesh_get_buoyancy_only() {
    let (grid, _, _, _) = column();
    let pos = [Vector3::new(0.5e-3, 0.5e-3, 0.5)];
    let vel = [Vector3::new(0.0, 0.0, -1.0)];
    let rad = [0.5e-3];
    let fluid = Fluid::water_table_6_1();
    let cfg = CouplingConfig::default();
    let nc = grid.n_cells();
    let u = vec![Vector3::new(0.0, 0.0, 0.01); nc];
    let gp = vec![Vector3::new(0.0, 0.0, -1000.0); nc];
    let view = ParticleView {
        positions: &pos,
        velocities: &vel,
        radii: &rad,
    };
    let mut fields = ExchangeFields::new(nc);
    cfg.exchange_fields(&grid, &view, &u, &fluid, &mut fields)
        .unwrap();
    assert!(fields.beta.iter().all(|&b| b == 0.0));
    let (mut fd, mut fb) = ([Vector3::zeros()], [Vector3::zeros()]);
    cfg.particle_forces(
        &grid,
        &view,
        &fields,
        &u,
        &gp,
        &fluid,
        &Vector3::new(0.0, 0.0, -9.81),
        &mut fd,
        &mut fb,
    )
    .unwrap();
    assert_eq!(fd[0], Vector3::zeros());
    assert!((fb[0].z - 1000.0 * sphere_volume(0.5e-3) * 9.81).abs() < 1e-18);
}

#[test]
fn models_are_chosen_by_name() {
    let cfg: CouplingConfig =
        toml::from_str("porosity = \"divided\"\ndrag = \"ergun_wen_yu\"\n").unwrap();
    assert_eq!(cfg.porosity, PorosityModel::Divided);
    assert_eq!(cfg.drag, DragModel::ErgunWenYu);
    assert_eq!(cfg.porosity_floor, 0.05);
    cfg.validate("coupling").unwrap();
    let d: CouplingConfig = toml::from_str("").unwrap();
    assert_eq!(d, CouplingConfig::default());
    assert!(toml::from_str::<CouplingConfig>("drag = \"stokes\"").is_err());
    let bad = CouplingConfig {
        porosity_floor: 1.5,
        ..CouplingConfig::default()
    };
    assert!(bad.validate("coupling").is_err());
}
