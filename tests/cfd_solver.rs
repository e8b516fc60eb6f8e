//! Solver interface and behaviour: checkpoints, divergence and input errors, boundary
//! conditions (slip, pressure gradient at patches), artificial viscosity switches.

use nalgebra::Vector3;
use yadefoam::case::fluid::{
    ArtificialViscosityKind, CfdSection, DragTreatment, FluidSection, L2Meaning, MeshSection,
    VelocityBc,
};
use yadefoam::cfd::{CfdError, FlowState, FluidInput, PisoSolver};

#[derive(Clone, serde::Deserialize)]
struct Case {
    fluid: FluidSection,
    mesh: MeshSection,
    cfd: CfdSection,
}

fn parse(text: &str) -> Case {
    toml::from_str(text).expect("case parses")
}

const EMPTY_Y: &str = r#"
    [cfd.patches.ymin]
    u = { type = "empty" }
    p = { type = "empty" }
    [cfd.patches.ymax]
    u = { type = "empty" }
    p = { type = "empty" }
"#;

/// 1D column of SPEC §4.3 (no particles needed here: uniform n and Ksl given).
fn column() -> Case {
    parse(&format!(
        r#"
        [fluid]
        density = 1000.0
        viscosity = 0.984e-3
        [mesh]
        origin = [0.0, 0.0, -0.002]
        cells = [1, 1, 52]
        lengths = [0.001, 0.001, 0.104]
        [cfd.patches.xmin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.xmax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        {EMPTY_Y}
        [cfd.patches.zmin]
        u = {{ type = "superficial_inlet", value = [0.0, 0.0, 0.005] }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#
    ))
}

/// 2D box in x–z with an inlet at the bottom, outlet at the top and side walls of `side`.
fn channel(side: &str) -> Case {
    parse(&format!(
        r#"
        [fluid]
        density = 1000.0
        viscosity = 1.0e-3
        [mesh]
        cells = [6, 1, 10]
        lengths = [0.006, 0.001, 0.010]
        [cfd.solvers.p]
        tolerance = 1e-13
        [cfd.solvers.u]
        tolerance = 1e-13
        [cfd.patches.xmin]
        u = {{ type = "{side}" }}
        [cfd.patches.xmax]
        u = {{ type = "{side}" }}
        {EMPTY_Y}
        [cfd.patches.zmin]
        u = {{ type = "fixed_value", value = [0.0, 0.0, 0.01] }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#
    ))
}

/// The channel with no-slip side walls.
fn walled_channel() -> Case {
    let mut c = channel("slip");
    c.cfd.patches.xmin.as_mut().unwrap().u = VelocityBc::wall();
    c.cfd.patches.xmax.as_mut().unwrap().u = VelocityBc::wall();
    c
}

struct Fields {
    n: Vec<f64>,
    ksl: Vec<f64>,
    up: Vec<Vector3<f64>>,
}

impl Fields {
    fn uniform(nc: usize, n: f64, ksl: f64) -> Self {
        Fields {
            n: vec![n; nc],
            ksl: vec![ksl; nc],
            up: vec![Vector3::zeros(); nc],
        }
    }
    fn input(&self) -> FluidInput<'_> {
        FluidInput {
            porosity: &self.n,
            porosity_old: &self.n,
            ksl: &self.ksl,
            particle_velocity: &self.up,
        }
    }
}

fn run(solver: &mut PisoSolver, state: &mut FlowState, f: &Fields, dt: f64, steps: usize) {
    for _ in 0..steps {
        solver.step(state, &f.input(), dt).unwrap();
    }
}

fn bits(state: &FlowState) -> Vec<u64> {
    state
        .u
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .chain(state.p_kin.iter().map(|x| x.to_bits()))
        .chain(state.phi.iter().map(|x| x.to_bits()))
        .chain([state.time.to_bits(), state.step])
        .collect()
}

#[test]
fn checkpoint_round_trip_is_bitwise() {
    let c = column();
    let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let f = Fields::uniform(nc, 0.4764, 85.0);
    let mut a = solver
        .initial_state(vec![Vector3::zeros(); nc], &f.n)
        .unwrap();
    run(&mut solver, &mut a, &f, 1e-4, 50);
    // TOML writes f64 in shortest round-trip form and parses it exactly.
    let text = toml::to_string(&a).unwrap();
    let mut b: FlowState = toml::from_str(&text).unwrap();
    assert_eq!(bits(&a), bits(&b));
    // A fresh solver continuing from the checkpoint reproduces the run bit for bit.
    let mut solver_b = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    run(&mut solver, &mut a, &f, 1e-4, 50);
    run(&mut solver_b, &mut b, &f, 1e-4, 50);
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.step, 100);
}

#[test]
fn divergence_names_the_cell_and_leaves_the_state() {
    // Explicit drag is unstable for Ksl Δt > 2n (amplification |1 − Ksl Δt/n| > 1 per
    // step): Ksl Δt/n ≈ 23 here, so the velocity grows ≈ 20-fold per step.
    let mut c = channel("zero_gradient");
    c.cfd.drag_treatment = DragTreatment::Explicit;
    let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let mut f = Fields::uniform(nc, 0.437, 1.0e4);
    // A non-uniform particle velocity so that the drag drives a non-trivial field.
    for (cell, up) in f.up.iter_mut().enumerate() {
        *up = Vector3::new(0.001 * (cell % 3) as f64, 0.0, 0.0);
    }
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &f.n)
        .unwrap();
    let dt = 1.0e-3;
    let mut failure = None;
    for _ in 0..200 {
        let before = state.clone();
        match solver.step(&mut state, &f.input(), dt) {
            Ok(_) => {}
            Err(e) => {
                assert_eq!(state, before, "state restored after the failed step");
                failure = Some(e);
                break;
            }
        }
    }
    match failure {
        Some(CfdError::Diverged {
            step,
            cell,
            field,
            value,
        }) => {
            eprintln!("diverged at step {step} in {cell}: {field} = {value}");
            assert!(step > 1 && step == state.step + 1);
            assert_eq!(cell.index, cell.i + 6 * cell.k);
            assert!(cell.index < nc && cell.j == 0);
            assert!(!value.is_finite() || value.abs() > 1.0e3);
            assert_eq!(field, "U");
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn invalid_input_is_reported() {
    let c = column();
    let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let mut f = Fields::uniform(nc, 0.5, 10.0);
    let mut state = FlowState::at_rest(solver.mesh());
    f.n[7] = 0.0;
    match solver.step(&mut state, &f.input(), 1e-4) {
        Err(CfdError::InvalidInput { field, cell, .. }) => {
            assert_eq!(field, "porosity");
            assert_eq!((cell.index, cell.k), (7, 7));
        }
        other => panic!("{other:?}"),
    }
    f.n[7] = 0.5;
    f.ksl.pop();
    assert!(matches!(
        solver.step(&mut state, &f.input(), 1e-4),
        Err(CfdError::InputSize { field: "ksl", .. })
    ));
    f.ksl.push(1.0);
    assert!(matches!(
        solver.step(&mut state, &f.input(), 0.0),
        Err(CfdError::InvalidTimeStep { .. })
    ));
    assert_eq!(state.step, 0);
    // A case without any fixed pressure is rejected when building the solver.
    let mut c = column();
    c.cfd.patches.zmax.as_mut().unwrap().p = Default::default();
    match PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd) {
        Err(CfdError::Case(e)) => assert_eq!(e.key, "cfd.patches"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn pressure_gradient_is_consistent_with_the_boundary_conditions() {
    let c = column();
    let solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let m = solver.mesh();
    let rho = 1000.0;
    // p = b (z − z_top): matches the fixed p = 0 at the top face z = 0.102 m.
    let b = -2000.0;
    let mut state = FlowState::at_rest(m);
    for k in 0..m.n_cells() {
        state.p_kin[k] = b * (m.cell_centre(k).z - 0.102) / rho;
    }
    let mut g = Vec::new();
    solver.pressure_gradient_pa(&state, &mut g);
    // Gauss gradient of a linear field is exact (round-off 1e-9 relative) wherever the face
    // values are exact: all cells up to the fixed-value top; the bottom cell sees the
    // zero-gradient face value p_0 and gets b/2. No components along the empty x, y.
    for (k, gk) in g.iter().enumerate() {
        let expected = if k == 0 { 0.5 * b } else { b };
        assert!(
            (gk.z - expected).abs() < 1e-9 * b.abs(),
            "cell {k}: {}",
            gk.z
        );
        assert_eq!((gk.x, gk.y), (0.0, 0.0));
    }
    assert!((solver.patch_pressure_pa(&state, "zmax").unwrap()).abs() < 1e-15);
    let p0 = state.pressure_pa_at(0, rho);
    assert_eq!(solver.patch_pressure_pa(&state, "zmin").unwrap(), p0);
}

#[test]
fn slip_walls_give_plug_flow_and_walls_do_not() {
    let dt = 1e-3;
    let mut profiles = Vec::new();
    for slip in [true, false] {
        let c = if slip {
            channel("slip")
        } else {
            walled_channel()
        };
        let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
        let nc = solver.mesh().n_cells();
        let f = Fields::uniform(nc, 1.0, 0.0);
        // Start from the plug flow U = inlet velocity everywhere.
        let plug = vec![Vector3::new(0.0, 0.0, 0.01); nc];
        let mut state = solver.initial_state(plug, &f.n).unwrap();
        run(&mut solver, &mut state, &f, dt, 200);
        // Top row of cells (k = 9): U_z across the channel.
        profiles.push((0..6).map(|i| state.u[i + 6 * 9].z).collect::<Vec<f64>>());
    }
    eprintln!(
        "top-row U_z: slip {:?}, walls {:?}",
        profiles[0], profiles[1]
    );
    // Slip: the plug flow is an exact discrete steady state and stays uniform (solver
    // tolerance 1e-13; 1e-9 relative covers the round-off accumulated over 200 steps).
    for u in &profiles[0] {
        assert!((u / 0.01 - 1.0).abs() < 1e-9, "{u}");
    }
    // No-slip walls brake the fluid next to them: faster in the middle than at the walls.
    assert!(profiles[1][2] > 1.05 * profiles[1][0]);
}

#[test]
fn artificial_viscosity_switches() {
    // (1) The implicit Laplacian with a constant coefficient c is an added viscosity:
    // a run with ν and c equals a run with ν + c (same matrix up to round-off).
    let nu = 1.0e-6;
    let c_art = 2.0e-6;
    let mut with_av = walled_channel();
    with_av.fluid.viscosity = nu * with_av.fluid.density;
    let mut thicker = with_av.clone();
    with_av.cfd.artificial_viscosity.kind = ArtificialViscosityKind::ImplicitLaplacian;
    with_av.cfd.artificial_viscosity.c = c_art;
    thicker.fluid.viscosity = (nu + c_art) * thicker.fluid.density;
    let mut results = Vec::new();
    for case in [&with_av, &thicker] {
        let mut solver = PisoSolver::from_case(&case.fluid, &case.mesh, &case.cfd).unwrap();
        let nc = solver.mesh().n_cells();
        let f = Fields::uniform(nc, 1.0, 0.0);
        let mut state = solver
            .initial_state(vec![Vector3::zeros(); nc], &f.n)
            .unwrap();
        run(&mut solver, &mut state, &f, 1e-3, 50);
        results.push(state);
    }
    for (a, b) in results[0].u.iter().zip(&results[1].u) {
        assert!((a - b).norm() < 1e-12, "{a} vs {b}");
    }

    // (2) The explicit Stone–Norman term acts only under compression (∇·U < 0): in the
    // 1D column that is the top pure-fluid cell where U drops from u*/n to u*. The two
    // meanings of l2 agree when l2(length)² = l2(length_squared).
    let mut base = column();
    base.cfd.solvers.p.tolerance = 1e-13;
    base.cfd.solvers.u.tolerance = 1e-13;
    let mut length = base.clone();
    length.cfd.artificial_viscosity.kind = ArtificialViscosityKind::Explicit;
    length.cfd.artificial_viscosity.l2 = 0.0022;
    length.cfd.artificial_viscosity.l2_meaning = L2Meaning::Length;
    let mut squared = length.clone();
    squared.cfd.artificial_viscosity.l2 = 0.0022 * 0.0022;
    squared.cfd.artificial_viscosity.l2_meaning = L2Meaning::LengthSquared;
    let mut out = Vec::new();
    for case in [&base, &length, &squared] {
        let mut solver = PisoSolver::from_case(&case.fluid, &case.mesh, &case.cfd).unwrap();
        let nc = solver.mesh().n_cells();
        let mut f = Fields::uniform(nc, 0.4764, 85.0);
        f.n[0] = 1.0;
        f.n[nc - 1] = 1.0;
        f.ksl[0] = 0.0;
        f.ksl[nc - 1] = 0.0;
        let mut state = solver
            .initial_state(vec![Vector3::zeros(); nc], &f.n)
            .unwrap();
        run(&mut solver, &mut state, &f, 1e-4, 100);
        out.push(state);
    }
    let diff = |a: &FlowState, b: &FlowState| {
        a.p_kin
            .iter()
            .zip(&b.p_kin)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    eprintln!(
        "explicit AV: max |Δp̃| vs none {:.3e}, length vs length_squared {:.3e}",
        diff(&out[0], &out[1]),
        diff(&out[1], &out[2])
    );
    assert!(diff(&out[0], &out[1]) > 1e-9);
    assert!(diff(&out[1], &out[2]) < 1e-15);
}
