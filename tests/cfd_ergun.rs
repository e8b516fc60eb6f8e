//! Ergun pressure drop through the fixed packed bed of the 1D column (SPEC §4.3).
//!
//! 52 cells of 2 mm over z ∈ [−2, 102] mm, particle-free end cells (n = 1, β = 0) and
//! n = 1 − π/6 = 0.4764 in the 50 packed cells (two 1 mm spheres per 2 mm × 1 mm × 1 mm
//! cell, SPEC §1.1), fixed particles (Ū_p = 0), superficial inlet u* at the bottom, p = 0 at
//! the top, empty side patches. β from Ergun (SPEC §1.4), implemented here independently of
//! the coupling module, re-evaluated each step from the start-of-step velocity.

mod column_fixture;

use column_fixture::{beta, column_sections, D, MU, RHO};
use nalgebra::Vector3;
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};
use yadefoam::cfd::{FluidInput, PisoSolver};

const H_BED: f64 = 0.1;

fn bed_porosity() -> f64 {
    1.0 - std::f64::consts::PI / 6.0
}

/// Ergun's packed-bed law (SPEC §4.3, Eq. 6.11) over the bed height, Pa.
fn ergun_dp(n: f64, us: f64) -> f64 {
    H_BED
        * (150.0 * MU * (1.0 - n).powi(2) * us / (n.powi(3) * D * D)
            + 1.75 * RHO * (1.0 - n) * us * us / (n.powi(3) * D))
}

/// `scheme`: `face_flux`, `cell_gradient` or `cell_gradient+rhie_chow`.
fn column_case(us: f64, scheme: &str) -> (FluidSection, MeshSection, CfdSection) {
    let (coupling, rhie_chow) = match scheme.split_once('+') {
        Some((c, _)) => (c, true),
        None => (scheme, false),
    };
    let keys = format!(
        "n_correctors = 2\nmomentum_predictor = true\nconvection = \"upwind\"\n\
         drag_treatment = \"implicit\"\nrhie_chow = {rhie_chow}\n\
         pressure_velocity_coupling = \"{coupling}\""
    );
    column_sections(us, &keys, "")
}

struct Result1D {
    /// Bottom-patch face value (zero gradient: the first cell's value, as OpenFOAM reports
    /// the patch), Pa.
    p_bottom_face: f64,
    /// Linear extrapolation of the two lowest cells to the inlet face z = −2 mm, Pa.
    p_bottom_extrapolated: f64,
    /// Least-squares slope of p over the 50 packed cells, Pa/m.
    bed_slope: f64,
    /// Largest |Δp| over the last 200 steps, Pa.
    last_change: f64,
    /// Cell pressures, Pa.
    p: Vec<f64>,
    /// Largest continuity error of all steps.
    max_continuity: f64,
    /// Net outward flux through the top patch and inward through the bottom one (m³/s).
    q_top: f64,
    q_bottom: f64,
}

fn run_column(us: f64, scheme: &str, dt: f64, steps: usize) -> Result1D {
    let (fluid, mesh, cfd) = column_case(us, scheme);
    let mut solver = PisoSolver::from_case(&fluid, &mesh, &cfd).unwrap();
    let nc = solver.mesh().n_cells();
    assert_eq!(nc, 52);
    let n: Vec<f64> = (0..nc)
        .map(|k| {
            if k == 0 || k == nc - 1 {
                1.0
            } else {
                bed_porosity()
            }
        })
        .collect();
    let up = vec![Vector3::zeros(); nc];
    let mut ksl = vec![0.0; nc];
    let mut state = solver
        .initial_state(vec![Vector3::zeros(); nc], &n)
        .unwrap();
    let mut max_continuity: f64 = 0.0;
    let mut p_before = Vec::new();
    for s in 0..steps {
        if s + 200 == steps {
            state.pressure_pa(RHO, &mut p_before);
        }
        // β from the start-of-step velocity (SPEC §2.2 step 1).
        for c in 0..nc {
            ksl[c] = beta(n[c], state.u[c].norm()) / RHO;
        }
        let input = FluidInput {
            porosity: &n,
            porosity_old: &n,
            ksl: &ksl,
            particle_velocity: &up,
        };
        let r = solver.step(&mut state, &input, dt).unwrap();
        assert!(r.p_converged && r.u_converged);
        max_continuity = max_continuity.max(r.continuity_error);
    }
    let mut p = Vec::new();
    state.pressure_pa(RHO, &mut p);
    let zs: Vec<f64> = (1..51).map(|k| solver.mesh().cell_centre(k).z).collect();
    let zm = zs.iter().sum::<f64>() / 50.0;
    let pm = p[1..51].iter().sum::<f64>() / 50.0;
    let bed_slope = zs
        .iter()
        .zip(&p[1..51])
        .map(|(z, q)| (z - zm) * (q - pm))
        .sum::<f64>()
        / zs.iter().map(|z| (z - zm).powi(2)).sum::<f64>();
    Result1D {
        p_bottom_face: solver.patch_pressure_pa(&state, "zmin").unwrap(),
        p_bottom_extrapolated: 1.5 * p[0] - 0.5 * p[1],
        bed_slope,
        last_change: p
            .iter()
            .zip(&p_before)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max),
        max_continuity,
        q_top: solver.patch_flux(&state, "zmax").unwrap(),
        q_bottom: -solver.patch_flux(&state, "zmin").unwrap(),
        p,
    }
}

#[test]
fn ergun_formula_matches_spec_numbers() {
    // SPEC §4.3 [C]: Ergun over H = 0.1 m at n = 0.4764 gives 208.3 Pa and 459.0 Pa
    // (printed to 0.1 Pa: agreement within half a unit of the last digit, 0.05 Pa).
    assert!((ergun_dp(0.4764, 0.005) - 208.3).abs() < 0.05);
    assert!((ergun_dp(0.4764, 0.010) - 459.0).abs() < 0.05);
    // The drag law reproduces Ergun in 1D steady state: −dp/dz = β u*/n² (SPEC §1.4),
    // exactly up to rounding (1e-12).
    let n = bed_porosity();
    for us in [0.005, 0.010] {
        let grad = beta(n, us / n) * us / (n * n);
        assert!((grad * H_BED / ergun_dp(n, us) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn steady_bottom_pressure_matches_ergun() {
    // Δt = 1e-5 s: the DEM step of the coupled 1D runs with NDF = 1 (SPEC §4.3). The flux
    // is set by continuity at once; 0.02 s would be ≈ 4 relaxation times n/Ksl ≈ 5 ms of the
    // velocity; 0.06 s (6000 steps) lets the slower odd-even pressure mode settle too, and the
    // last 200 steps are checked to be steady.
    let dt = 1.0e-5;
    let steps = 6000;
    for scheme in ["face_flux", "cell_gradient", "cell_gradient+rhie_chow"] {
        for us in [0.005, 0.010] {
            let r = run_column(us, scheme, dt, steps);
            let n = bed_porosity();
            let ergun = ergun_dp(n, us);
            let slope_ergun = -ergun / H_BED;
            eprintln!(
                "{scheme}, u* = {us} m/s: Ergun {ergun:.2} Pa; bottom patch \
                 (= first cell) {:.2} Pa ({:+.3} %); extrapolated to z = -2 mm {:.2} Pa \
                 ({:+.3} %); bed slope {:.1} Pa/m vs Ergun {slope_ergun:.1} ({:+.3} %); \
                 top cell {:.3} Pa; last-200-step change {:.1e} Pa; max continuity {:.1e}",
                r.p_bottom_face,
                100.0 * (r.p_bottom_face / ergun - 1.0),
                r.p_bottom_extrapolated,
                100.0 * (r.p_bottom_extrapolated / ergun - 1.0),
                r.bed_slope,
                100.0 * (r.bed_slope / slope_ergun - 1.0),
                r.p[51],
                r.last_change,
                r.max_continuity,
            );
            // Steady: changes over 200 steps below 1e-6 of the pressure drop.
            assert!(r.last_change < 1e-6 * ergun);
            // SPEC §4.3: the bottom excess pressure equals Ergun over the packed height
            // to within 1 %. Read where OpenFOAM reports it (the zero-gradient inlet patch,
            // i.e. the pure-fluid first cell) and by extrapolation to the inlet face.
            assert!((r.p_bottom_face / ergun - 1.0).abs() < 0.01);
            assert!((r.p_bottom_extrapolated / ergun - 1.0).abs() < 0.01);
            // The mean gradient over the packed cells is Ergun's, within 1 %.
            assert!((r.bed_slope / slope_ergun - 1.0).abs() < 0.01);
            // Mass: what enters leaves (relative 1e-9: p tolerance 1e-12 on the
            // normalised residual, margin 1000), and the continuity error is at the
            // solver-tolerance level: below 1e-10 of the scale Δt u*/Δz of one cell's
            // throughput.
            assert!((r.q_top / r.q_bottom - 1.0).abs() < 1e-9);
            assert!((r.q_bottom / (us * 1e-6) - 1.0).abs() < 1e-12);
            assert!(r.max_continuity < 1e-10 * dt * us / 0.002);
        }
    }
}
