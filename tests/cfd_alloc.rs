//! The fluid step must not allocate: every buffer is sized when the solver is built.
//! A counting global allocator, armed only on the test thread around `step`, checks it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};
use yadefoam::cfd::{FluidInput, PisoSolver};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    // The counter sees allocations made while armed.
    ARMED.with(|a| a.set(true));
    let probe = std::hint::black_box(vec![1u8; 16]);
    ARMED.with(|a| a.set(false));
    drop(probe);
    assert_eq!(ALLOCATIONS.swap(0, Ordering::SeqCst), 1);

    // A 2D case exercising every code path: baffle, parts, superficial inlet, slip walls,
    // explicit artificial viscosity, ddtCorr, time-varying porosity.
    let text = r#"
        [fluid]
        density = 1000.0
        viscosity = 1.0e-3
        [mesh]
        cells = [8, 1, 6]
        lengths = [0.008, 0.001, 0.006]
        [cfd]
        rhie_chow = true
        drag_treatment = "explicit"
        [cfd.artificial_viscosity]
        kind = "explicit"
        [cfd.patches.xmin]
        u = { type = "slip" }
        [cfd.patches.ymin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.zmin]
        u = { type = "superficial_inlet", value = [0.0, 0.0, 0.001] }
        [cfd.patches.zmax]
        u = { type = "zero_gradient" }
        p = { type = "fixed_value", value = 0.0 }
        [[cfd.patches.zmax.parts]]
        name = "left"
        from = [0.0, 0.0, 0.006]
        to = [0.004, 0.001, 0.006]
        p = { type = "fixed_value", value = 1.0 }
        [[cfd.baffles]]
        axis = "x"
        position = 0.004
        from = [0.0, 0.0, 0.003]
        to = [0.008, 0.001, 0.006]
    "#;
    #[derive(serde::Deserialize)]
    struct Case {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let c: Case = toml::from_str(text).unwrap();
    let mut solver = PisoSolver::from_case(&c.fluid, &c.mesh, &c.cfd).unwrap();
    let nc = solver.mesh().n_cells();
    let mut n_old = vec![0.5; nc];
    let mut n = vec![0.5; nc];
    let ksl = vec![50.0; nc];
    let up = vec![Vector3::new(0.0, 0.0, 1e-4); nc];
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &n)
        .unwrap();
    let mut total = 0;
    for s in 0..20 {
        for (c, v) in n.iter_mut().enumerate() {
            *v = 0.5 + 0.01 * ((s + c) as f64).sin();
        }
        let input = FluidInput {
            porosity: &n,
            porosity_old: &n_old,
            ksl: &ksl,
            particle_velocity: &up,
        };
        ALLOCATIONS.store(0, Ordering::SeqCst);
        ARMED.with(|a| a.set(true));
        let r = solver.step(&mut state, &input, 1e-4);
        ARMED.with(|a| a.set(false));
        total += ALLOCATIONS.load(Ordering::SeqCst);
        r.unwrap();
        n_old.copy_from_slice(&n);
    }
    assert_eq!(total, 0, "allocations during 20 steps");
}
