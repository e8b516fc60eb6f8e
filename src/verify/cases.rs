//! `yadefoam verify`: run each reference case with the native engines and compare it
//! with its analytical reference, printing a table per case (quantity, reference,
//! computed, relative error, tolerance, PASS/FAIL), writing `report.json` and a PNG plot
//! of the computed against the reference trajectories.
//!
//! Every reference is built from the *resolved case file* (radius, mass, stiffness,
//! gravity, initial positions), never from constants repeated here. To add a case, add a
//! function returning a [`Report`] and its name to [`CASES`].

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::column;
use super::free_fall::{Damping, FreeFall, FreeFallParams};
use super::plot_lines::{plot_lines, PlotLine};
use super::reference_files::ReferenceValues;
use super::report::{Check, Report};
use super::two_particle::{TwoParticle, TwoParticleParams};
use crate::case::dem::Derived;
use crate::case::LoadedCase;
use crate::observe::trajectory::Trajectory;
use crate::output::plot::SeriesStyle as Style;
use crate::output::Summary;

/// Verification context: where to write, whether to run the full-length versions.
pub struct Ctx {
    pub out: PathBuf,
    pub full: bool,
    /// `--set` overrides applied to every run after the verification's own (parametric
    /// studies: `--set cfd.rhie_chow=true`, `--set dem.damping.ratio=1.0`, ...).
    pub sets: Vec<String>,
}

impl Ctx {
    /// `base` followed by the user's overrides.
    pub fn with(&self, mut base: Vec<String>) -> Vec<String> {
        base.extend(self.sets.iter().cloned());
        base
    }
}

type CaseFn = fn(&Ctx) -> Result<Vec<Report>>;

/// The verifiable reference cases.
pub const CASES: &[(&str, CaseFn)] = &[
    ("free_fall", free_fall),
    ("two_particle", two_particle),
    ("upward_seepage", upward_seepage),
    ("consolidation", consolidation),
    ("fluidized_bed", fluidized_bed),
    ("sheet_pile", sheet_pile),
    ("sinkhole_3d", super::sinkhole::verify_3d),
    ("sinkhole_2d", super::sinkhole::verify_2d),
    ("chromatography_column", super::chromatography::verify),
];

/// Entry point of `yadefoam verify`.
pub fn run_cli(cases: &[String], full: bool, out: Option<&Path>, sets: &[String]) -> Result<i32> {
    let names: Vec<String> = if cases.is_empty() {
        CASES.iter().map(|(n, _)| n.to_string()).collect()
    } else {
        cases.to_vec()
    };
    for n in &names {
        if !CASES.iter().any(|(c, _)| c == n) {
            let known: Vec<_> = CASES.iter().map(|(c, _)| *c).collect();
            bail!(
                "no verification for case `{n}`; available: {}",
                known.join(", ")
            );
        }
    }
    let out = match out {
        Some(p) => p.to_path_buf(),
        None => Path::new("runs").join(format!("verify-{}", crate::output::run_dir::timestamp())),
    };
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut failed = 0;
    for n in &names {
        let f = CASES
            .iter()
            .find(|(c, _)| c == n)
            .map(|(_, f)| *f)
            .expect("checked");
        let ctx = Ctx {
            out: out.join(n),
            full,
            sets: sets.to_vec(),
        };
        std::fs::create_dir_all(&ctx.out)?;
        for report in f(&ctx)? {
            println!("{report}");
            let file = ctx.out.join(format!("{}.json", slug(&report.title)));
            report.write_json(&file)?;
            failed += report.failures().len();
        }
    }
    println!("verification output in {}", out.display());
    if failed > 0 {
        println!("{failed} check(s) FAILED");
        Ok(1)
    } else {
        println!("all checks passed");
        Ok(0)
    }
}

/// Run the verification of one named case.
pub fn run_case(name: &str, ctx: &Ctx) -> Result<Vec<Report>> {
    let Some(f) = CASES.iter().find(|(c, _)| *c == name).map(|(_, f)| *f) else {
        let known: Vec<_> = CASES.iter().map(|(c, _)| *c).collect();
        bail!(
            "no verification for case `{name}`; available: {}",
            known.join(", ")
        );
    };
    std::fs::create_dir_all(&ctx.out)?;
    f(ctx)
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect::<String>()
        .split('_')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// Load a reference case with overrides ([`crate::reference::load`]).
pub fn load_reference(name: &str, sets: &[String]) -> Result<LoadedCase> {
    Ok(crate::reference::load(name, sets)?)
}

/// A DEM-only run: its summary and the trajectory it wrote.
pub struct DemRun {
    pub summary: Summary,
    pub trajectory: Trajectory,
}

/// Run a DEM-only case natively into `dir` and read back its `trajectory.csv`.
pub fn run_native(case: &LoadedCase, dir: &Path) -> Result<DemRun> {
    let summary = crate::orchestrator::run::run_native(case, dir)?;
    let file = dir.join("trajectory.csv");
    let trajectory =
        Trajectory::read(&file).with_context(|| format!("cannot read {}", file.display()))?;
    Ok(DemRun {
        summary,
        trajectory,
    })
}

/// Run the named reference case natively with `sets` overrides into `dir`; returns the
/// loaded case.
pub fn run_reference_native(name: &str, sets: &[String], dir: &Path) -> Result<LoadedCase> {
    let case = load_reference(name, sets)?;
    crate::orchestrator::run::run_native(&case, dir)?;
    Ok(case)
}

/// The three damping variants of Ch. 2 as (label, --set overrides, reference damping).
pub fn damping_variants() -> Vec<(&'static str, Vec<String>, Damping)> {
    vec![
        ("none", vec![], Damping::None),
        (
            "viscous 0.3",
            vec![
                "dem.damping.kind=viscous".into(),
                "dem.damping.ratio=0.3".into(),
            ],
            Damping::Viscous { ratio: 0.3 },
        ),
        (
            "local 0.3",
            vec![
                "dem.damping.kind=local".into(),
                "dem.damping.ratio=0.3".into(),
            ],
            Damping::Local { alpha: 0.3 },
        ),
    ]
}

/// Analytical reference of a loaded free-fall case.
pub fn free_fall_reference(case: &LoadedCase, damping: Damping) -> Result<FreeFall> {
    let d = Derived::of(&case.dem);
    let p = &case.dem.particles[0];
    Ok(FreeFall::new(FreeFallParams {
        r0: p.radius,
        mass: case.dem.mass(0),
        k: d.kn_particle_wall
            .context("the free-fall case needs a wall")?,
        g: -case.dem.gravity.z,
        z0: p.position.z,
        damping,
    })?)
}

fn max_error(t: &[f64], z: &[f64], reference: &[f64], until: f64) -> f64 {
    t.iter()
        .zip(z.iter().zip(reference))
        .filter(|(t, _)| **t <= until)
        .map(|(_, (a, b))| (a - b).abs())
        .fold(0.0, f64::max)
}

/// SPEC §4.1 verification.
fn free_fall(ctx: &Ctx) -> Result<Vec<Report>> {
    let mut report = Report::new("free_fall: native DEM vs analytical (SPEC 4.1)");
    let acceptance = ReferenceValues::load("free_fall")?;
    let mut plot_series: Vec<PlotLine> = Vec::new();
    for (label, sets, damping) in damping_variants() {
        let mut errs = [0.0f64; 2];
        for (k, dt) in [1.0e-3, 1.0e-4].into_iter().enumerate() {
            let case = load_reference("free_fall", &ctx.with(case_sets(&sets, dt)))?;
            let reference = free_fall_reference(&case, damping)?;
            let ev = reference.events();
            // The first full bounce: up to the apex after the rebound.
            let until = ev.apex_time;
            let mut sets_run = case_sets(&sets, dt);
            sets_run.push(format!("run.duration={}", (until * 1.02 / dt).ceil() * dt));
            let case = load_reference("free_fall", &ctx.with(sets_run))?;
            let run = run_native(&case, &ctx.out.join(format!("{}-dt{dt:e}", slug(label))))?;
            let t = &run.trajectory.t;
            let z: Vec<f64> = run.trajectory.z.iter().map(|r| r[0]).collect();
            let zr = reference.trajectory(t);
            errs[k] = max_error(t, &z, &zr, until);
            if k == 0 {
                let bounce = run.summary.results["bounce_time_s"]
                    .as_f64()
                    .unwrap_or(f64::NAN);
                report.push(acceptance.criterion("bounce_time")?.check(
                    format!("bounce time, {label}, dt=1e-3"),
                    ev.apex_time,
                    bounce,
                    "s",
                ));
                plot_series.push((
                    format!("DEM dt=1e-3, {label}"),
                    t.iter().copied().zip(z.iter().copied()).collect(),
                    Style::Markers,
                ));
                let fine: Vec<f64> = (0..=2000)
                    .map(|i| i as f64 * t[t.len() - 1] / 2000.0)
                    .collect();
                let zf = reference.trajectory(&fine);
                plot_series.push((
                    format!("analytical, {label}"),
                    fine.into_iter().zip(zf).collect(),
                    Style::Line,
                ));
            } else {
                let apex = run.summary.results["apex_z_m"].as_f64().unwrap_or(f64::NAN);
                report.push(acceptance.criterion("apex_height")?.check(
                    format!("apex z, {label}, dt=1e-4"),
                    ev.apex_z,
                    apex,
                    "m",
                ));
            }
        }
        let r0 = load_reference("free_fall", &ctx.with(sets.clone()))?
            .dem
            .particles[0]
            .radius;
        report.push(acceptance.criterion("trajectory_error")?.check(
            format!("max |z - z_exact| / r0, {label}, dt=1e-4"),
            0.0,
            errs[1] / r0,
            "-",
        ));
        report.push(convergence_check(&acceptance, label, errs)?);
    }
    plot_lines(
        &ctx.out.join("free_fall.png"),
        "free fall: DEM (dt = 1e-3 s) vs analytical",
        "t [s]",
        "z [m]",
        &plot_series,
    )?;
    Ok(vec![report])
}

/// The acceptance check of the error ratio between dt = 1e-3 and 1e-4 s.
fn convergence_check(acceptance: &ReferenceValues, label: &str, errs: [f64; 2]) -> Result<Check> {
    Ok(acceptance.criterion("convergence_ratio")?.check(
        format!("error ratio dt=1e-3 / dt=1e-4, {label}"),
        f64::NAN,
        errs[0] / errs[1],
        "-",
    ))
}

fn case_sets(sets: &[String], dt: f64) -> Vec<String> {
    let mut s = sets.to_vec();
    s.push(format!("dem.dt={dt}"));
    s
}

/// Analytical reference of a loaded two-particle case.
pub fn two_particle_reference(case: &LoadedCase, damping: Damping) -> Result<TwoParticle> {
    let d = Derived::of(&case.dem);
    let top = match case.dem.walls.get(1).map(|w| &w.shape) {
        Some(crate::dem::setup::WallShape::Block { min, .. }) => min.z,
        Some(crate::dem::setup::WallShape::Plane { point, .. }) => point.z,
        Some(other) => bail!(
            "the two-particle top wall must be a plane or a block, not a {}",
            other.kind()
        ),
        None => bail!("the two-particle case needs a top wall"),
    };
    Ok(TwoParticle::new(TwoParticleParams {
        r0: case.dem.particles[0].radius,
        m1: case.dem.mass(0),
        m2: case.dem.mass(1),
        k: d.kn_particle_particle.context("two particles needed")?,
        g: -case.dem.gravity.z,
        wall_top: top,
        z0: [
            case.dem.particles[0].position.z,
            case.dem.particles[1].position.z,
        ],
        damping,
    })?)
}

/// SPEC §4.2 verification.
fn two_particle(ctx: &Ctx) -> Result<Vec<Report>> {
    let mut report = Report::new("two_particle: native DEM vs RK45 reference (SPEC 4.2)");
    let acceptance = ReferenceValues::load("two_particle")?;
    let mut plot_series: Vec<PlotLine> = Vec::new();
    for (label, sets, damping) in damping_variants() {
        let mut errs = [0.0f64; 2];
        for (k, dt) in [1.0e-3, 1.0e-4].into_iter().enumerate() {
            let case = load_reference("two_particle", &ctx.with(case_sets(&sets, dt)))?;
            let reference = two_particle_reference(&case, damping)?;
            let run = run_native(&case, &ctx.out.join(format!("{}-dt{dt:e}", slug(label))))?;
            let t = &run.trajectory.t;
            let zr = reference.trajectory(t)?;
            let until = 0.5;
            errs[k] = (0..2)
                .map(|p| {
                    let z: Vec<f64> = run.trajectory.z.iter().map(|r| r[p]).collect();
                    let zrp: Vec<f64> = zr.iter().map(|r| r[p]).collect();
                    max_error(t, &z, &zrp, until)
                })
                .fold(0.0, f64::max);
            let r0 = case.dem.particles[0].radius;
            if k == 0 {
                for p in 0..2 {
                    plot_series.push((
                        format!("DEM z{} dt=1e-3, {label}", p + 1),
                        t.iter()
                            .copied()
                            .zip(run.trajectory.z.iter().map(|r| r[p]))
                            .collect(),
                        Style::Markers,
                    ));
                    plot_series.push((
                        format!("RK45 z{}, {label}", p + 1),
                        t.iter().copied().zip(zr.iter().map(|r| r[p])).collect(),
                        Style::Line,
                    ));
                }
            } else {
                report.push(acceptance.criterion("trajectory_error")?.check(
                    format!("max |z - z_ref| / r0, {label}, dt=1e-4"),
                    0.0,
                    errs[1] / r0,
                    "-",
                ));
                if damping != Damping::None {
                    let eq = reference.equilibrium();
                    let last = run.trajectory.z.last().cloned().unwrap_or_default();
                    let c = acceptance.criterion("equilibrium")?;
                    for p in 0..2 {
                        report.push(c.check(
                            format!("z{} at 0.5 s vs equilibrium, {label}", p + 1),
                            eq[p],
                            last[p],
                            "m",
                        ));
                    }
                }
            }
        }
        report.push(convergence_check(&acceptance, label, errs)?);
    }
    plot_lines(
        &ctx.out.join("two_particle.png"),
        "two particles: DEM (dt = 1e-3 s) vs RK45",
        "t [s]",
        "z [m]",
        &plot_series,
    )?;
    Ok(vec![report])
}

/// Loading-stage length of the CI seepage runs [s]: T_v = 3.2 at the slowest C_v (u* = 0.010,
/// 0.216 m²/s), above the T_v = 2.81 at which the transient is below 1e-3 (checked in the run).
/// The full version runs the case's 0.3 s (SPEC: steady by ~0.3 s).
pub const SEEPAGE_CI_DURATION: f64 = 0.15;

/// Loading-stage length of the CI consolidation run [s]: T_v ≈ 1.2 at the end with the
/// build-up near 0.0055 s, past the last compared T_v = 0.75 (checked in the run). The full
/// version runs the case's duration (0.1 s, U_z > 0.99).
pub const CONSOLIDATION_CI_DURATION: f64 = 0.05;

/// `observe.pressure_profiles.times` override of the consolidation verification: every 0.5 ms up to
/// `duration`. This contains the SPEC's build-up outputs (0.0005…0.0055 s) and 0.0155, 0.0255,
/// 0.0355 s, and keeps the profiles ΔT_v ≈ 0.013 apart, below the 0.02 interpolation limit
/// of [`column::MAX_PROFILE_GAP_TV`].
pub fn consolidation_profile_times(duration: f64) -> String {
    let n = (duration / 5e-4 + 1e-9).floor() as usize;
    let t: Vec<String> = (1..=n).map(|k| format!("{:.4}", k as f64 * 5e-4)).collect();
    format!("observe.pressure_profiles.times=[{}]", t.join(", "))
}

/// The `--set`s of the CI seepage runs: [`SEEPAGE_CI_DURATION`] of loading and the profile
/// times of `reference` within it.
pub fn seepage_ci_sets(reference: &column::SeepageReference) -> Vec<String> {
    let times: Vec<String> = reference
        .times()
        .iter()
        .filter(|t| **t <= SEEPAGE_CI_DURATION)
        .map(|t| t.to_string())
        .collect();
    vec![
        format!("run.duration={SEEPAGE_CI_DURATION}"),
        format!("observe.pressure_profiles.times=[{}]", times.join(", ")),
    ]
}

/// The `--set`s of the CI consolidation run: [`CONSOLIDATION_CI_DURATION`] of loading and
/// its profile times.
pub fn consolidation_ci_sets() -> Vec<String> {
    vec![
        format!("run.duration={CONSOLIDATION_CI_DURATION}"),
        consolidation_profile_times(CONSOLIDATION_CI_DURATION),
    ]
}

/// SPEC §4.3(a) verification: native coupled runs at the superficial velocities of Table 6.2
/// (two steady runs and one above the critical 0.0165 m/s: quick condition).
fn upward_seepage(ctx: &Ctx) -> Result<Vec<Report>> {
    let reference = column::SeepageReference::load()?;
    let mut reports = Vec::new();
    for u in reference.velocities() {
        let tag = format!("u{u}");
        let dir = ctx.out.join(&tag);
        let mut sets = vec![format!("inlet.superficial_velocity={u}")];
        if !ctx.full {
            sets.extend(seepage_ci_sets(&reference));
        }
        let case = run_reference_native("upward_seepage", &ctx.with(sets), &dir)?;
        reports.push(column::verify_seepage(&dir, &case)?);
        column::plot_seepage(&dir, &case, &ctx.out, &format!("upward_seepage_{tag}_"))?;
    }
    Ok(reports)
}

/// SPEC §4.3(b) verification: a native coupled consolidation run.
fn consolidation(ctx: &Ctx) -> Result<Vec<Report>> {
    let dir = ctx.out.join("run");
    let sets = if ctx.full {
        let duration = load_reference("consolidation", &[])?.case.run.duration;
        vec![
            format!("run.duration={duration}"),
            consolidation_profile_times(duration),
        ]
    } else {
        consolidation_ci_sets()
    };
    let case = run_reference_native("consolidation", &ctx.with(sets), &dir)?;
    let report = column::verify_consolidation(&dir, &case)?;
    column::plot_consolidation(&dir, &case, &ctx.out, "consolidation_")?;
    Ok(vec![report])
}

/// The fluidized bed (`reference/fluidized_bed/`): a native coupled run over the inlet ramp,
/// its fluidization curve against Ergun and the bed weight, and its plot. The CI version is
/// [`super::fluidized_bed::ci_sets`]; `--full` runs the case file as it is.
fn fluidized_bed(ctx: &Ctx) -> Result<Vec<Report>> {
    use super::fluidized_bed as fb;
    let dir = ctx.out.join("run");
    let sets = if ctx.full { Vec::new() } else { fb::ci_sets() };
    let case = run_reference_native(fb::CASE, &ctx.with(sets), &dir)?;
    let report = fb::verify_fluidization(&dir, &case, "native/native")?;
    fb::plot_fluidization(&dir, &case, &ctx.out, "fluidized_bed_")?;
    Ok(vec![report])
}

/// Seepage under a sheet pile (`reference/sheet_pile/`, SPEC §4.4): a native coupled run
/// over the head levels, its exit gradient and discharge against the flow net, and its
/// plots. The CI version is [`super::sheet_pile::ci_sets`]; `--full` runs the case file as
/// it is.
fn sheet_pile(ctx: &Ctx) -> Result<Vec<Report>> {
    use super::sheet_pile as sp;
    let dir = ctx.out.join("run");
    let sets = if ctx.full { Vec::new() } else { sp::ci_sets() };
    run_reference_native(sp::CASE, &ctx.with(sets), &dir)?;
    let report = sp::verify_sheet_pile(&dir)?;
    sp::plot_sheet_pile(&dir, &ctx.out, "sheet_pile_")?;
    Ok(vec![report])
}
