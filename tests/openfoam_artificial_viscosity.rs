//! The explicit (Stone–Norman) artificial viscosity of SPEC §1.8 (Eq. 6.36) in porousIcoFoam
//! against the native solver, on the 1D column of SPEC §4.3: 52 cells of 2 mm, porosity
//! 0.4764 in the 50 packed cells and 1 in the particle-free end cells, fixed particles,
//! Ksl = β(n, u*/n)/ρ_f held constant, u* = 0.005 m/s at the bottom, p = 0 at the top, from
//! rest, 400 steps of 1e-5 s.
//!
//! The interstitial velocity falls from u*/n to u* where the flow leaves the packing, so
//! ∇·U < 0 in the cells around the top of the column and Q_art ≠ 0 there. With l² = 1e-4 m²
//! the term changes the pressure field visibly (compared with the same run without it), and
//! both solvers must give the same fields step by step: the same discrete equations
//! (Gauss-linear ∇U of the start-of-step velocity, Q_art zero-gradient on the boundary,
//! −Σ_f S_f·Q_f in the source).
//!
//! Needs `.externals/bin/porousIcoFoam` (scripts/install-externals.sh) and Debian's
//! blockMesh: without them the test fails when CI=true and otherwise prints SKIPPED.

use std::io::Write;

use nalgebra::Vector3;
use yadefoam::backends::native_cfd::NativeCfd;
use yadefoam::backends::openfoam::render::{FoamCase, FoamInitial, WriteControl};
use yadefoam::backends::openfoam::{OpenFoamBackend, OpenFoamPrograms};
use yadefoam::backends::{CfdBackend, FluidInput};
use yadefoam::case::fluid::{CfdSection, FluidSection, MeshSection};

const RHO: f64 = 1000.0;
const MU: f64 = 0.984e-3;
const D: f64 = 1.0e-3;
const N_PACKED: f64 = 0.4764;
const U_STAR: f64 = 0.005;
const NZ: usize = 52;
const DT: f64 = 1.0e-5;
const STEPS: u64 = 400;

fn programs(test: &str) -> Option<OpenFoamPrograms> {
    match OpenFoamPrograms::locate() {
        Ok(p) => Some(p),
        Err(e) => {
            let msg = format!("{test}: {e}");
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("{msg}");
            }
            let banner =
                format!("SKIPPED: {msg}\nSKIPPED: ***** OpenFOAM test {test} did NOT run *****\n");
            let _ = std::io::stderr().write_all(banner.as_bytes());
            None
        }
    }
}

/// β of SPEC §1.4, Ergun branch (n <= 0.8), kg/(m³ s).
fn beta(n: f64, slip: f64) -> f64 {
    let re = RHO * n * D * slip / MU;
    MU * (1.0 - n) / (D * D * n) * (150.0 * (1.0 - n) + 1.75 * re)
}

fn sections(kind: &str) -> (FluidSection, MeshSection, CfdSection) {
    let text = format!(
        r#"
        [fluid]
        density = {RHO}
        viscosity = {MU}
        [mesh]
        origin = [0.0, 0.0, -0.002]
        cells = [1, 1, {NZ}]
        lengths = [0.001, 0.001, 0.104]
        [cfd.artificial_viscosity]
        kind = "{kind}"
        l2 = 1.0e-4
        l2_meaning = "length_squared"
        [cfd.solvers.p]
        tolerance = 1e-12
        [cfd.solvers.u]
        tolerance = 1e-12
        [cfd.patches.xmin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.xmax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymin]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.ymax]
        u = {{ type = "empty" }}
        p = {{ type = "empty" }}
        [cfd.patches.zmin]
        u = {{ type = "superficial_inlet", value = [0.0, 0.0, {U_STAR}] }}
        [cfd.patches.zmax]
        u = {{ type = "zero_gradient" }}
        p = {{ type = "fixed_value", value = 0.0 }}
        "#
    );
    #[derive(serde::Deserialize)]
    struct Doc {
        fluid: FluidSection,
        mesh: MeshSection,
        cfd: CfdSection,
    }
    let d: Doc = toml::from_str(&text).expect("sections parse");
    d.cfd.validate(&d.mesh).expect("valid sections");
    (d.fluid, d.mesh, d.cfd)
}

/// Runs `engine` for STEPS steps with the column's fixed inputs; p [Pa] and U per step.
fn run(engine: &mut dyn CfdBackend) -> Vec<(Vec<f64>, Vec<Vector3<f64>>)> {
    let n: Vec<f64> = (0..NZ)
        .map(|k| if k == 0 || k == NZ - 1 { 1.0 } else { N_PACKED })
        .collect();
    let ksl: Vec<f64> = n.iter().map(|&nk| beta(nk, U_STAR / nk) / RHO).collect();
    let up = vec![Vector3::zeros(); NZ];
    (1..=STEPS)
        .map(|step| {
            let out = engine
                .step(&FluidInput {
                    step,
                    time: step as f64 * DT,
                    dt: DT,
                    porosity: &n,
                    porosity_old: &n,
                    ksl: &ksl,
                    particle_velocity: &up,
                })
                .unwrap();
            (out.pressure.clone(), out.velocity.clone())
        })
        .collect()
}

fn max_diff(
    a: &[(Vec<f64>, Vec<Vector3<f64>>)],
    b: &[(Vec<f64>, Vec<Vector3<f64>>)],
) -> (f64, f64) {
    let mut dp: f64 = 0.0;
    let mut du: f64 = 0.0;
    for ((pa, ua), (pb, ub)) in a.iter().zip(b) {
        for (x, y) in pa.iter().zip(pb) {
            dp = dp.max((x - y).abs());
        }
        for (x, y) in ua.iter().zip(ub) {
            du = du.max((x - y).amax());
        }
    }
    (dp, du)
}

#[test]
fn explicit_artificial_viscosity_matches_the_native_solver() {
    let Some(programs) = programs("explicit_artificial_viscosity_matches_the_native_solver") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for kind in ["explicit", "none"] {
        let (fluid, mesh, cfd) = sections(kind);
        let foam = FoamCase::from_sections(
            &fluid,
            &mesh,
            &cfd,
            DT,
            1.0,
            WriteControl::TimeStep(1_000_000),
            FoamInitial::default(),
        )
        .unwrap();
        let mut of = OpenFoamBackend::start(&programs, &foam, &tmp.path().join(kind)).unwrap();
        let r_of = run(&mut of);
        of.finish().unwrap();
        let mut native = NativeCfd::new(&fluid, &mesh, &cfd).unwrap();
        let r_native = run(&mut native);
        runs.push((r_of, r_native));
    }
    let (on_of, on_native) = &runs[0];
    let (off_of, off_native) = &runs[1];
    let p_scale = on_native.last().unwrap().0[0].abs();
    let u_scale = U_STAR / N_PACKED;
    let (dp, du) = max_diff(on_of, on_native);
    let (dp_off, du_off) = max_diff(off_of, off_native);
    let (effect_p, effect_u) = max_diff(on_native, off_native);
    eprintln!(
        "explicit artificial viscosity, l² = 1e-4 m², {STEPS} steps: OpenFOAM − native max |Δp| = \
         {dp:.3e} Pa, |ΔU| = {du:.3e} m/s (without the term {dp_off:.3e} Pa, {du_off:.3e} m/s); \
         effect of the term: |Δp| = {effect_p:.3e} Pa, |ΔU| = {effect_u:.3e} m/s; bottom p \
         {p_scale:.4} Pa"
    );
    // The term must matter: it moves p by more than 1e-4 of the bottom pressure.
    assert!(
        effect_p > 1e-4 * p_scale,
        "effect of the term {effect_p} Pa"
    );
    // Same discrete equations: agreement to the linear-solver tolerance (1e-12 on the
    // normalised residual) with a margin of 100, relative to the bottom pressure and u*/n,
    // over every step; and far below the effect of the term.
    assert!(dp <= 1e-10 * p_scale, "max |Δp| = {dp} Pa");
    assert!(du <= 1e-10 * u_scale, "max |ΔU| = {du} m/s");
    assert!(dp < 1e-4 * effect_p);
}
