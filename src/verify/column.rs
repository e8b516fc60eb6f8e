//! Verification of the 1D column (SPEC §4.3, dissertation Ch. 6) from the files of a coupled
//! run folder: upward seepage (Table 6.2, the seepage transient, the quick condition) and
//! consolidation (Terzaghi profiles and degree of consolidation).
//!
//! This module owns the comparison of a finished run with the laws of [`super::soil`]; it
//! never runs a solver. It reads the run-folder contract of `orchestrator::coupled`:
//! `summary.json` (`results`, `parameters`), `pressure_profiles.csv` (`t,z,p`), `series.csv`
//! (`t,p_bottom,displacement,…`) and `settlement.csv` (`t,settlement`), with t counted from the
//! loading and z upward from the bottom wall. The DEM quantities (N, radius, density, k_n,
//! gravity) come from the loaded case; fluid, mesh, inlet and surcharge values from the
//! resolved case (the loaded case, else `summary.json` `parameters`), never from constants here.
//!
//! **Which column height.** The fluid sees the soil only through the porosity of the cells that
//! hold particles; the drained boundary is the top face of the topmost such cell (the cell above
//! is particle-free and has no resistance) and the impermeable/inlet boundary is the wall at
//! z = 0. With the mean porosity n̄ of those cells (the cells of the hydrostatic porosity profile
//! between the wall and the settled top), solid-volume conservation gives
//! their total height: H = N·V_p/((1 − n̄)·A) ([`soil::column_height`]). Every law here (Ergun Δp,
//! chain m_v, C_v, T_v, ζ = H − z) uses this H and n̄, so the references are evaluated at the
//! run's own porosity (SPEC §4.3: the printed analytical values assume n ≈ 0.4713). The physical
//! height of the settled chain (top of the top sphere, `column_height_m`) is reported for
//! information only.
//!
//! To add a check: compute the reference in the analysis struct of the case from the model, and
//! push a [`Check`] whose note states the tolerance and its reason.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::Value;

use super::report::{Check, Report, Tolerance};
use super::soil::{self, ColumnParams};
use crate::case::dem::Derived;
use crate::case::LoadedCase;
use crate::output::plot::{line_plot, Series, SeriesStyle};

/// Table 6.2, analytical columns (SPEC §4.3(a)): (u* [m/s], uplift [m], p_bottom [Pa]).
pub const TABLE_6_2: [(f64, f64, f64); 2] = [(0.005, 0.1087e-3, 217.0), (0.010, 0.2381e-3, 476.1)];

/// Output times of the seepage profiles and transient fractions (SPEC §4.3(a), §5) [s].
pub const SEEPAGE_TIMES: [f64; 6] = [0.01, 0.02, 0.03, 0.06, 0.1, 0.3];

/// SPEC §4.3(a) reference fractions at [`SEEPAGE_TIMES`] for C_v = 0.224 m²/s:
/// (s/s_∞, p_bottom/Δp).
pub const SEEPAGE_FRACTIONS_SPEC: [(f64, f64); 6] = [
    (0.406, 0.533),
    (0.658, 0.732),
    (0.803, 0.846),
    (0.963, 0.971),
    (0.996, 0.997),
    (1.000, 1.000),
];

/// Time factors of the consolidation comparison (SPEC §4.3(b)).
pub const CONSOLIDATION_TV: [f64; 3] = [0.25, 0.5, 0.75];

/// Build-up time of the source's run, the origin of T_v (SPEC §4.3(b): T_v = C_v (t − 0.0055 s)/H²)
/// [s].
pub const SOURCE_BUILDUP_TIME: f64 = 0.0055;

/// Largest gap in T_v between the two profiles a profile is interpolated from. The excess
/// pressure varies on the scale ΔT_v ~ 1, so linear interpolation over ΔT_v = 0.02 errs by
/// about ΔT_v²/8·|∂²p/∂T_v²| < 1e-4·P0, far below the 0.05·P0 tolerance.
pub const MAX_PROFILE_GAP_TV: f64 = 0.02;

/// Steady-state requirement of the seepage checks: the remaining transient (1 − s/s_∞ and
/// 1 − p_bottom/Δp) must be below a tenth of the 1 % tolerance at the end of the run.
pub const STEADY_RESIDUAL: f64 = 1.0e-3;

// ---------------------------------------------------------------------------------------------
// Run files

/// One pressure profile: cell centres z [m] (from the bottom wall) and excess pressure p [Pa].
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Output time from the loading [s].
    pub t: f64,
    pub z: Vec<f64>,
    pub p: Vec<f64>,
}

/// Columns of `series.csv` used here.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    pub t: Vec<f64>,
    /// Excess pressure at the bottom wall [Pa].
    pub p_bottom: Vec<f64>,
    /// Top-particle displacement from the hydrostatic state, positive up [m].
    pub displacement: Vec<f64>,
}

/// The files of a coupled 1D-column run folder.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// `summary.json`.
    pub summary: Value,
    /// `pressure_profiles.csv`, grouped by output time, in file order.
    pub profiles: Vec<Profile>,
    /// `series.csv`.
    pub series: TimeSeries,
    /// `settlement.csv` (t, settlement positive downward), consolidation runs only.
    pub settlement: Option<(Vec<f64>, Vec<f64>)>,
    /// `porosity_profile.csv` (cell-centre z, n) of the hydrostatic state, if written.
    pub porosity: Option<(Vec<f64>, Vec<f64>)>,
}

/// Read named columns of a CSV file with a header row.
fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let headers = rdr.headers()?.clone();
    let idx = names
        .iter()
        .map(|n| {
            headers
                .iter()
                .position(|h| h.trim() == *n)
                .with_context(|| format!("{}: no column `{n}`", path.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        for (col, &i) in idx.iter().enumerate() {
            let field = rec.get(i).unwrap_or("").trim();
            let v: f64 = field.parse().with_context(|| {
                format!(
                    "{}: row {}, column `{}`: `{field}` is not a number",
                    path.display(),
                    line + 2,
                    names[col]
                )
            })?;
            out[col].push(v);
        }
    }
    Ok(out)
}

impl RunFiles {
    /// Read the run folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let sp = dir.join("summary.json");
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(&sp)
                .with_context(|| format!("cannot read {}", sp.display()))?,
        )
        .with_context(|| format!("{} is not valid JSON", sp.display()))?;
        let c = read_columns(&dir.join("pressure_profiles.csv"), &["t", "z", "p"])?;
        let mut profiles: Vec<Profile> = Vec::new();
        for ((&t, &z), &p) in c[0].iter().zip(&c[1]).zip(&c[2]) {
            match profiles.last_mut() {
                Some(pr) if pr.t == t => {
                    pr.z.push(z);
                    pr.p.push(p);
                }
                _ => profiles.push(Profile {
                    t,
                    z: vec![z],
                    p: vec![p],
                }),
            }
        }
        let s = read_columns(&dir.join("series.csv"), &["t", "p_bottom", "displacement"])?;
        let mut s = s.into_iter();
        let series = TimeSeries {
            t: s.next().unwrap_or_default(),
            p_bottom: s.next().unwrap_or_default(),
            displacement: s.next().unwrap_or_default(),
        };
        let sf = dir.join("settlement.csv");
        let settlement = if sf.is_file() {
            let mut c = read_columns(&sf, &["t", "settlement"])?.into_iter();
            Some((c.next().unwrap_or_default(), c.next().unwrap_or_default()))
        } else {
            None
        };
        let pf = dir.join("porosity_profile.csv");
        let porosity = if pf.is_file() {
            let mut c = read_columns(&pf, &["z", "n"])?.into_iter();
            Some((c.next().unwrap_or_default(), c.next().unwrap_or_default()))
        } else {
            None
        };
        Ok(RunFiles {
            summary,
            profiles,
            series,
            settlement,
            porosity,
        })
    }

    /// `results.<key>` of the summary as a number.
    pub fn result(&self, key: &str) -> Result<f64> {
        lookup(&self.summary["results"], key)
            .and_then(Value::as_f64)
            .with_context(|| format!("summary.json: results.{key} missing or not a number"))
    }

    /// Time of the last series row [s] (the end of the loading stage).
    pub fn end_time(&self) -> f64 {
        self.series.t.last().copied().unwrap_or(0.0)
    }

    /// Excess pressure profile at time `t`: an output profile at `t`, else linear interpolation
    /// between the two profiles around `t` if they are at most `max_gap` apart; `None` otherwise.
    pub fn profile_at(&self, t: f64, max_gap: f64) -> Option<Profile> {
        let close = |a: f64| (a - t).abs() <= 1e-9 * t.abs().max(1e-3);
        if let Some(p) = self.profiles.iter().find(|p| close(p.t)) {
            return Some(p.clone());
        }
        let before = self
            .profiles
            .iter()
            .filter(|p| p.t < t)
            .max_by(|a, b| a.t.total_cmp(&b.t))?;
        let after = self
            .profiles
            .iter()
            .filter(|p| p.t > t)
            .min_by(|a, b| a.t.total_cmp(&b.t))?;
        if after.t - before.t > max_gap || before.z != after.z {
            return None;
        }
        let w = (t - before.t) / (after.t - before.t);
        Some(Profile {
            t,
            z: before.z.clone(),
            p: before
                .p
                .iter()
                .zip(&after.p)
                .map(|(a, b)| a + w * (b - a))
                .collect(),
        })
    }
}

/// Dotted-path lookup in a JSON tree (`fluid.density`, `mesh.lengths.0`).
fn lookup<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(v, |node, seg| match node {
        Value::Object(m) => m.get(seg),
        Value::Array(a) => seg.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// Linear interpolation of (t, y) at `x`; `None` outside the sampled range (a relative slack of
/// 1e-6 at the ends accepts the rounding of the last step time).
pub fn interpolate(t: &[f64], y: &[f64], x: f64) -> Option<f64> {
    let (first, last) = (*t.first()?, *t.last()?);
    let slack = 1e-6 * x.abs().max(1e-9);
    if x < first - slack || x > last + slack {
        return None;
    }
    let x = x.clamp(first, last);
    let k = t.partition_point(|v| *v < x);
    if k == 0 || t[k] == x {
        return Some(y[k]);
    }
    let (t0, t1) = (t[k - 1], t[k]);
    Some(y[k - 1] + (y[k] - y[k - 1]) * (x - t0) / (t1 - t0))
}

// ---------------------------------------------------------------------------------------------
// Column model

/// The 1D column of a run: Table 6.1-type parameters taken from the loaded case and the run's
/// own porosity and porous height.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnModel {
    /// N, d, ρ_s, ρ_w, μ, g, A, k_n (particle–particle), porosity = n̄ (run), height = H.
    pub soil: ColumnParams,
    /// Particle–wall stiffness [N/m] (the chain formulas assume it equals k_n).
    pub k_wall: f64,
    /// Top of the top sphere above the wall at the end of the run [m] (information).
    pub height_physical: f64,
}

/// Mean porosity of the column cells of the hydrostatic state: the cells of
/// `porosity_profile.csv` whose centre lies between the wall (z = 0) and the top of the settled
/// top sphere `top`. Without the profile (or the top), `results.mean_porosity` of the summary.
///
/// The summary's value averages every cell with any solid volume; with the volume-divided
/// porosity model that includes the dummy cell below the wall, which the bottom sphere enters
/// by its wall overlap (N·W′/k ≈ 8 µm, solid fraction ~1e-4), and would raise the mean by ~0.01.
fn column_porosity(run: &RunFiles, top: Option<f64>) -> Result<f64> {
    if let (Some((z, n)), Some(top)) = (&run.porosity, top) {
        let cells: Vec<f64> = z
            .iter()
            .zip(n)
            .filter(|(z, _)| **z > 0.0 && **z < top)
            .map(|(_, n)| *n)
            .collect();
        if !cells.is_empty() {
            return Ok(cells.iter().sum::<f64>() / cells.len() as f64);
        }
    }
    run.result("mean_porosity")
}

/// Resolved-case values: the loaded case first, then `summary.json` `parameters`.
struct Params {
    case: Value,
    summary: Value,
}

impl Params {
    fn new(case: &LoadedCase, run: &RunFiles) -> Self {
        Params {
            case: serde_json::to_value(&case.case).unwrap_or(Value::Null),
            summary: run.summary["parameters"].clone(),
        }
    }

    fn get(&self, key: &str) -> Option<&Value> {
        lookup(&self.case, key).or_else(|| lookup(&self.summary, key))
    }

    fn f64(&self, key: &str) -> Result<f64> {
        self.get(key)
            .and_then(Value::as_f64)
            .with_context(|| format!("case parameter `{key}` missing or not a number"))
    }
}

impl ColumnModel {
    /// Build the model of `case` at the porosity of `run`.
    pub fn of(case: &LoadedCase, run: &RunFiles) -> Result<Self> {
        let setup = &case.dem;
        let Some(p0) = setup.particles.first() else {
            bail!("the column case has no particles");
        };
        let r = p0.radius;
        if setup
            .particles
            .iter()
            .any(|p| (p.radius - r).abs() > 1e-12 * r)
        {
            bail!("the 1D column references assume equal spheres");
        }
        let derived = Derived::of(setup);
        let k = derived
            .kn_particle_particle
            .context("the column needs at least two particles")?;
        let k_wall = derived
            .kn_particle_wall
            .context("the column needs a bottom wall")?;
        let prm = Params::new(case, run);
        let lx = prm.f64("mesh.lengths.0")?;
        let ly = prm.f64("mesh.lengths.1")?;
        let area = lx * ly;
        let base = setup
            .particles
            .iter()
            .map(|p| p.position.z - p.radius)
            .fold(f64::INFINITY, f64::min);
        let top = run.result("settling.top_z_m").ok().map(|z| z + r - base);
        let n_mean = column_porosity(run, top)?;
        let n = setup.particles.len();
        let v_p = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let soil = ColumnParams {
            n_particles: n,
            d: 2.0 * r,
            rho_s: setup.materials[p0.material].density,
            rho_w: prm.f64("fluid.density")?,
            mu: prm.f64("fluid.viscosity")?,
            g: setup.gravity.norm(),
            area,
            height: soil::column_height(n, v_p, area, n_mean),
            k_n: k,
            porosity: n_mean,
        };
        soil.validate()
            .context("column parameters of the run are not physical")?;
        Ok(ColumnModel {
            soil,
            k_wall,
            height_physical: run.result("column_height_m").unwrap_or(f64::NAN),
        })
    }

    /// Porous height H = N V_p/((1 − n̄) A) [m].
    pub fn height(&self) -> f64 {
        self.soil.height
    }

    /// Chain m_v = (N+1) A/(k H) [m²/N] (SPEC §4.3).
    pub fn m_v(&self) -> f64 {
        let s = &self.soil;
        soil::mv_chain(s.n_particles, s.k_n, s.area, s.height)
    }

    /// C_v = k_p/(ρ_w g m_v) [m²/s] for permeability k_p (Eq. 6.15).
    pub fn c_v(&self, k_p: f64) -> f64 {
        soil::consolidation_coefficient(k_p, self.soil.rho_w, self.soil.g, self.m_v())
    }

    /// The checks every column verification starts with.
    fn common_checks(&self, report: &mut Report, run: &RunFiles) {
        let s = &self.soil;
        report.push(
            Check::relative(
                "k_n wall / k_n particle",
                1.0,
                self.k_wall / s.k_n,
                1e-9,
                "-",
            )
            .with_note("the chain formulas of SPEC 4.3 assume one k_n for every contact"),
        );
        report.push(Check::info("mean porosity n of the column cells", 1.0 - std::f64::consts::PI / 6.0, s.porosity, "-")
            .with_note("cells with centres between the wall and the settled top; reference: two centres per 2 mm cell (SPEC 4.3 [C]); the references below use the run's n"));
        report.push(
            Check::info("summary mean_porosity vs the column cells' mean", s.porosity, run.result("mean_porosity").unwrap_or(f64::NAN), "-")
                .with_note("the summary averages every cell with solid volume (with divided porosity also the dummy cell the bottom sphere dips into)"),
        );
        report.push(
            Check::info(
                "column height: porous H vs top of top sphere",
                s.height,
                self.height_physical,
                "m",
            )
            .with_note(
                "H = N Vp/((1-n)A) is the height the fluid sees and is used by every reference",
            ),
        );
    }
}

/// Smallest T_v with max(1 − s/s_∞, 1 − p_bottom/Δp) ≤ `residual` (bisection; both fractions
/// increase monotonically to 1).
pub fn steady_time_factor(residual: f64) -> f64 {
    let left = |tv: f64| {
        (1.0 - soil::seepage_uplift_fraction(tv)).max(1.0 - soil::seepage_bottom_fraction(tv))
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while left(hi) > residual {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if left(mid) > residual {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

// ---------------------------------------------------------------------------------------------
// Upward seepage

/// The analytical seepage column of a run (SPEC §4.3(a)).
#[derive(Debug, Clone, PartialEq)]
pub struct SeepageAnalysis {
    pub model: ColumnModel,
    /// Inlet superficial velocity u* [m/s].
    pub u_star: f64,
    /// Ergun Δp over H at n̄ (Eq. 6.11) [Pa].
    pub dp_ergun: f64,
    /// Chain uplift (N+1)·A·Δp_Ergun/(2k) [m] (= s_∞ = m_v Δp H/2).
    pub uplift_chain: f64,
    /// Buoyant weight per area Δp_c [Pa] (quick condition).
    pub dp_quick: f64,
    /// Critical superficial velocity at n̄ [m/s].
    pub u_critical: f64,
    /// Ergun permeability at u* (Eq. 6.13) [m/s].
    pub k_p: f64,
    /// C_v = k_p/(ρ_w g m_v) [m²/s].
    pub c_v: f64,
    /// End of the loading stage [s].
    pub t_end: f64,
}

impl SeepageAnalysis {
    /// Analyse `run` of `case`.
    pub fn new(case: &LoadedCase, run: &RunFiles) -> Result<Self> {
        let model = ColumnModel::of(case, run)?;
        let u_star = Params::new(case, run).f64("inlet.superficial_velocity")?;
        let s = &model.soil;
        let h = s.height;
        let dp_ergun = soil::ergun_pressure_drop(u_star, s.porosity, s.d, s.mu, s.rho_w, h);
        let uplift_chain = soil::chain_uplift(s.n_particles, s.area, dp_ergun, s.k_n);
        let dp_quick = soil::buoyant_weight_per_area(
            s.n_particles,
            s.particle_volume(),
            s.rho_s,
            s.rho_w,
            s.g,
            s.area,
        );
        let u_critical =
            soil::critical_superficial_velocity(s.porosity, s.d, s.mu, s.rho_w, h, dp_quick);
        let k_p = soil::permeability_ergun(u_star, s.porosity, s.d, s.mu, s.rho_w, s.g);
        let c_v = model.c_v(k_p);
        Ok(SeepageAnalysis {
            u_star,
            dp_ergun,
            uplift_chain,
            dp_quick,
            u_critical,
            k_p,
            c_v,
            t_end: run.end_time(),
            model,
        })
    }

    /// Whether the analysis predicts a quick condition (u* above critical).
    pub fn expect_quick(&self) -> bool {
        self.u_star > self.u_critical
    }

    /// T_v = C_v t/H².
    pub fn time_factor(&self, t: f64) -> f64 {
        soil::time_factor(self.c_v, t, self.model.height())
    }

    /// Analytical excess pressure at height z ∈ [0, H] and time t [Pa].
    pub fn pressure(&self, z: f64, t: f64) -> f64 {
        let h = self.model.height();
        let zeta = ((h - z) / h).clamp(0.0, 1.0);
        self.dp_ergun * soil::seepage_pressure_fraction(zeta, self.time_factor(t))
    }

    /// Analytical bottom pressure at time t [Pa].
    pub fn bottom_pressure(&self, t: f64) -> f64 {
        self.dp_ergun * soil::seepage_bottom_fraction(self.time_factor(t))
    }

    /// Analytical uplift of the top at time t [m].
    pub fn uplift(&self, t: f64) -> f64 {
        self.uplift_chain * soil::seepage_uplift_fraction(self.time_factor(t))
    }
}

/// SPEC §4.3(a) verification of one upward-seepage run folder.
pub fn verify_seepage(run_dir: &Path, case: &LoadedCase) -> Result<Report> {
    let run = RunFiles::read(run_dir)?;
    let a = SeepageAnalysis::new(case, &run)?;
    let mut report = Report::new(format!(
        "upward_seepage u* = {} m/s: coupled run vs Ergun / chain / seepage transient (SPEC 4.3a)",
        a.u_star
    ));
    a.model.common_checks(&mut report, &run);
    report.push(
        Check::info(
            "critical superficial velocity u*_c at the run's n",
            a.u_critical,
            a.u_star,
            "m/s",
        )
        .with_note(
            "computed column = this run's u*; Ergun dp = buoyant weight per area (SPEC 4.3a)",
        ),
    );
    let quick = run.summary["results"]["quick_condition"]
        .as_bool()
        .context("summary.json: results.quick_condition missing")?;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    if a.expect_quick() {
        report.push(
            Check::absolute(
                "quick condition detected (1 = yes)",
                1.0,
                flag(quick),
                0.0,
                "-",
            )
            .with_note("u* > u*_c: contacts must be lost (SPEC 3.8, 4.3a); a flag, no tolerance"),
        );
        let tq = run.summary["results"]["quick_time_s"]
            .as_f64()
            .unwrap_or(f64::NAN);
        report.push(
            Check::info("quick time", f64::NAN, tq, "s")
                .with_note("time from the inlet opening to the quick flag"),
        );
        let pb = run.result("bottom_excess_pressure_pa").unwrap_or(f64::NAN);
        report.push(
            Check::info("bottom excess pressure at the end vs buoyant weight per area", a.dp_quick, pb, "Pa")
                .with_note("no steady state above critical; Table 6.2 YADE-OpenFOAM: 841.6 Pa (analytical 847.6)"),
        );
        return Ok(report);
    }
    report.push(
        Check::absolute(
            "quick condition detected (1 = yes)",
            0.0,
            flag(quick),
            0.0,
            "-",
        )
        .with_note("u* < u*_c: the column must keep its contacts; a flag, no tolerance"),
    );
    let h = a.model.height();
    let tv_end = a.time_factor(a.t_end);
    report.push(
        Check::new("T_v at the end of the run", steady_time_factor(STEADY_RESIDUAL), tv_end, Tolerance::AtLeast, "-")
            .with_note("steady state: remaining transient below 1e-3, a tenth of the 1 % tolerance (C_v from Ergun k_p at the run's n)"),
    );
    let pb = run.result("bottom_excess_pressure_pa")?;
    let s = run.result("surface_displacement_m")?;
    if let Some((_, s_tab, p_tab)) = TABLE_6_2
        .iter()
        .find(|(u, _, _)| (u - a.u_star).abs() <= 1e-9 * u)
    {
        report.push(
            Check::relative("bottom excess pressure vs Table 6.2 analytical", *p_tab, pb, 0.05, "Pa")
                .with_note("issue acceptance 5 %: Table 6.2 assumes n = 0.4713 and H = 0.099 m; at the cell porosity 0.4764 Ergun is 4 % lower (SPEC 4.3, errata 17)"),
        );
        report.push(
            Check::relative("surface displacement vs Table 6.2 analytical", *s_tab, s, 0.05, "m")
                .with_note("issue acceptance 5 %: same porosity offset as the pressure (chain uplift is proportional to dp)"),
        );
    }
    report.push(
        Check::relative(format!("bottom excess pressure vs Ergun dp (n = {:.4}, H = {:.5} m)", a.model.soil.porosity, h), a.dp_ergun, pb, 0.01, "Pa")
            .with_note("issue acceptance 1 %: Eq. 6.11 at the run's own n and porous height; the discrete drop differs by the half-cell interpolation to the wall"),
    );
    report.push(
        Check::relative("surface displacement vs chain uplift (N+1) A dp_Ergun / (2 k)", a.uplift_chain, s, 0.01, "m")
            .with_note("issue acceptance 1 %: SPEC 3.2(c)/4.3(a) chain under a uniform seepage force, dp from Ergun at the run's n and H"),
    );
    let s_self = soil::chain_uplift(
        a.model.soil.n_particles,
        a.model.soil.area,
        pb,
        a.model.soil.k_n,
    );
    report.push(
        Check::relative("surface displacement vs (N+1) A p_bottom(run) / (2 k)", s_self, s, 0.01, "m")
            .with_note("SPEC 4.3(a) self-consistency (5.05e-7 m/Pa x p_bottom), 1 % as above: the particles carry A p_bottom"),
    );
    // Transient, normalised by the run's own final values so that only the shape is compared.
    for (k, &t) in SEEPAGE_TIMES.iter().enumerate() {
        if t > a.t_end * (1.0 + 1e-6) {
            continue;
        }
        let tv = a.time_factor(t);
        let sr = interpolate(&run.series.t, &run.series.displacement, t).unwrap_or(f64::NAN) / s;
        let pr = interpolate(&run.series.t, &run.series.p_bottom, t).unwrap_or(f64::NAN) / pb;
        let (s_spec, p_spec) = SEEPAGE_FRACTIONS_SPEC[k];
        report.push(
            Check::info(format!("s/s_inf at t = {t} s (T_v = {tv:.3})"), soil::seepage_uplift_fraction(tv), sr, "-")
                .with_note(format!("SPEC 4.3(a) transient at the run's C_v = {:.4} m2/s; SPEC table (C_v = 0.224): {s_spec}. Informational: the DEM chain has inertia and dashpots the continuum theory lacks (SPEC 4.3c)", a.c_v)),
        );
        report.push(
            Check::info(
                format!("p_bottom/dp at t = {t} s (T_v = {tv:.3})"),
                soil::seepage_bottom_fraction(tv),
                pr,
                "-",
            )
            .with_note(format!("as above; SPEC table (C_v = 0.224): {p_spec}")),
        );
    }
    Ok(report)
}

/// Write the seepage plots of `run_dir` into `out` with file-name prefix `prefix`: pressure
/// profiles at [`SEEPAGE_TIMES`] vs the transient, uplift vs time and p_bottom vs time. Returns
/// the written files.
pub fn plot_seepage(
    run_dir: &Path,
    case: &LoadedCase,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>> {
    let run = RunFiles::read(run_dir)?;
    let a = SeepageAnalysis::new(case, &run)?;
    let h = a.model.height();
    let mut files = Vec::new();
    let u = a.u_star;
    // Profiles: x = p, y = z.
    let mut lines: Vec<PlotLine> = Vec::new();
    for pr in &run.profiles {
        if !SEEPAGE_TIMES
            .iter()
            .any(|t| (t - pr.t).abs() <= 1e-9 * t.max(1e-3))
        {
            continue;
        }
        lines.push((
            format!("run t = {} s", pr.t),
            pr.p.iter().copied().zip(pr.z.iter().copied()).collect(),
            SeriesStyle::Markers,
        ));
        if !a.expect_quick() {
            lines.push((
                format!("analytical t = {} s", pr.t),
                (0..=100)
                    .map(|i| {
                        let z = h * i as f64 / 100.0;
                        (a.pressure(z, pr.t), z)
                    })
                    .collect(),
                SeriesStyle::Line,
            ));
        }
    }
    if !lines.is_empty() {
        let f = out.join(format!("{prefix}profiles.png"));
        plot_lines(
            &f,
            &format!("upward seepage u* = {u} m/s: excess pressure profiles"),
            "excess pressure p [Pa]",
            "z [m]",
            &lines,
        )?;
        files.push(f);
    }
    let ts = &run.series.t;
    let analytic = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        decimate(ts).map(|i| (ts[i], f(ts[i]))).collect()
    };
    let run_line = |y: &[f64]| -> Vec<(f64, f64)> { decimate(ts).map(|i| (ts[i], y[i])).collect() };
    let mut uplift = vec![(
        "run".to_string(),
        run_line(&run.series.displacement),
        SeriesStyle::Line,
    )];
    let mut pbot = vec![(
        "run".to_string(),
        run_line(&run.series.p_bottom),
        SeriesStyle::Line,
    )];
    if !a.expect_quick() {
        uplift.push((
            "chain uplift x seepage transient".into(),
            analytic(&|t| a.uplift(t)),
            SeriesStyle::Line,
        ));
        pbot.push((
            "Ergun dp x seepage transient".into(),
            analytic(&|t| a.bottom_pressure(t)),
            SeriesStyle::Line,
        ));
    } else {
        pbot.push((
            "buoyant weight per area".into(),
            analytic(&|_| a.dp_quick),
            SeriesStyle::Line,
        ));
    }
    let f = out.join(format!("{prefix}uplift.png"));
    plot_lines(
        &f,
        &format!("upward seepage u* = {u} m/s: uplift of the top particle"),
        "t [s]",
        "uplift [m]",
        &uplift,
    )?;
    files.push(f);
    let f = out.join(format!("{prefix}p_bottom.png"));
    plot_lines(
        &f,
        &format!("upward seepage u* = {u} m/s: bottom excess pressure"),
        "t [s]",
        "p_bottom [Pa]",
        &pbot,
    )?;
    files.push(f);
    Ok(files)
}

// ---------------------------------------------------------------------------------------------
// Consolidation

/// The analytical consolidation column of a run (SPEC §4.3(b)).
///
/// **Time origin.** The coupled run needs a finite time to build the excess pressure up (the
/// load travels down the damped chain before the drag hands it to the fluid), so the classical
/// T_v = 0 is aligned with the end of the build-up, as the source did (SPEC §4.3(b): "the
/// computed excess pressure takes ≈ 0.0055 s to build up"; T_v = C_v (t − t0)/H²). The same
/// procedure is applied to this run: t0 is the run's own build-up time, the instant the bottom
/// excess pressure peaks (Terzaghi's p at the impermeable base is largest at T_v = 0 and only
/// decreases after). The source's number, [`SOURCE_BUILDUP_TIME`] = 0.0055 s, depends on its
/// damping and time step; the checks with it as origin are
/// reported for information. **Normalisation.** P0 is the applied surcharge `surcharge.pressure`
/// (= F/A, the classical initial excess pressure), not a value of the run; the run's peaks / P0
/// are reported. **Final settlement.** S_c = N·F/k, the exact settlement of the discrete chain
/// under the top load (all N contacts in series carry F); the continuum m_v·H·P0 = (N+1)·F/k is
/// reported.
#[derive(Debug, Clone, PartialEq)]
pub struct ConsolidationAnalysis {
    pub model: ColumnModel,
    /// Surcharge P0 [Pa].
    pub p0: f64,
    /// Force on the top particle F = P0·A_s [N].
    pub force: f64,
    /// Chain final settlement N·F/k [m].
    pub s_c: f64,
    /// Continuum final settlement m_v·H·P0 [m].
    pub s_c_continuum: f64,
    /// Kozeny–Carman permeability at n̄ (Eq. 6.14) [m/s].
    pub k_p: f64,
    /// C_v [m²/s].
    pub c_v: f64,
    /// Time origin of T_v [s] ([`SOURCE_BUILDUP_TIME`]).
    pub t0: f64,
    /// The run's build-up markers (information).
    pub buildup: Buildup,
    /// End of the loading stage [s].
    pub t_end: f64,
}

/// Mean excess pressure of the profile over the porous cells 0 < z < H (midpoint rule over the
/// cells) [Pa].
fn column_mean(pr: &Profile, h: f64) -> f64 {
    let v: Vec<f64> = column_cells(pr, h).map(|(_, p)| p).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The (z, p) of the cells whose centres lie inside the porous column 0 < z < H.
fn column_cells(pr: &Profile, h: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    pr.z.iter()
        .copied()
        .zip(pr.p.iter().copied())
        .filter(move |(z, _)| *z > 0.0 && *z < h)
}

/// Build-up markers of a consolidation run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Buildup {
    /// Output time of the profile with the largest mean excess pressure over the porous cells
    /// [s], and that mean [Pa].
    pub mean_peak: (f64, f64),
    /// Time of the largest bottom excess pressure in `series.csv` [s], and that pressure [Pa].
    pub bottom_peak: (f64, f64),
}

/// Build-up markers of `run` (porous height `h`); NaN where a file holds no rows.
pub fn buildup(run: &RunFiles, h: f64) -> Buildup {
    let mean_peak = run
        .profiles
        .iter()
        .map(|p| (p.t, column_mean(p, h)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((f64::NAN, f64::NAN));
    let s = &run.series;
    // The first time the bottom pressure comes within 1e-9 of its maximum (a plateau at the
    // peak, as in an instantly loaded column, counts from its start).
    let pmax = s.p_bottom.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bottom_peak =
        s.t.iter()
            .copied()
            .zip(s.p_bottom.iter().copied())
            .find(|(_, p)| *p >= pmax - 1e-9 * pmax.abs())
            .unwrap_or((f64::NAN, f64::NAN));
    Buildup {
        mean_peak,
        bottom_peak,
    }
}

/// Late-time decay of the bottom pressure: for T_v ≳ 0.2 the Terzaghi series is its fundamental
/// mode, p(ζ = H) = (4/π) P0 exp(−π² C_v (t − t0)/(4H²)) (higher modes < 0.1 % at T_v = 0.3).
/// A least-squares line through ln p_bottom over `t_lo..=t_hi` gives C_v (from the slope, any
/// time origin) and the effective origin t0 (from the intercept, with the amplitude 4P0/π).
/// Returns (C_v [m²/s], t0 [s]); `None` with fewer than 10 positive samples.
pub fn bottom_decay_fit(
    series: &TimeSeries,
    t_lo: f64,
    t_hi: f64,
    h: f64,
    p0: f64,
) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = series
        .t
        .iter()
        .zip(&series.p_bottom)
        .filter(|(t, p)| **t >= t_lo && **t <= t_hi && **p > 0.0)
        .map(|(t, p)| (*t, p.ln()))
        .collect();
    if pts.len() < 10 {
        return None;
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / m, sy / m);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let rate = -slope;
    if !(rate > 0.0) {
        return None;
    }
    let intercept = my - slope * mx;
    let pi2 = std::f64::consts::PI.powi(2);
    let c_v = rate * 4.0 * h * h / pi2;
    let t0 = (intercept - (4.0 * p0 / std::f64::consts::PI).ln()) / rate;
    Some((c_v, t0))
}

impl ConsolidationAnalysis {
    /// Analyse `run` of `case`.
    pub fn new(case: &LoadedCase, run: &RunFiles) -> Result<Self> {
        let model = ColumnModel::of(case, run)?;
        let prm = Params::new(case, run);
        let p0 = prm.f64("surcharge.pressure")?;
        let area_s = prm
            .get("surcharge.area")
            .and_then(Value::as_f64)
            .unwrap_or(model.soil.area);
        let s = &model.soil;
        let force = p0 * area_s;
        let s_c = soil::chain_settlement(s.n_particles, force, s.k_n);
        let s_c_continuum = model.m_v() * s.height * p0;
        let k_p = soil::permeability_kozeny_carman(s.porosity, s.d, s.mu, s.rho_w, s.g);
        let c_v = model.c_v(k_p);
        let b = buildup(run, s.height);
        Ok(ConsolidationAnalysis {
            p0,
            force,
            s_c,
            s_c_continuum,
            k_p,
            c_v,
            t0: b.bottom_peak.0,
            buildup: b,
            t_end: run.end_time(),
            model,
        })
    }

    /// T_v = C_v (t − t0)/H² (Eq. 6.19 with the build-up origin t0).
    pub fn time_factor(&self, t: f64) -> f64 {
        soil::time_factor(self.c_v, t - self.t0, self.model.height())
    }

    /// Time of the time factor `tv` [s].
    pub fn time_of(&self, tv: f64) -> f64 {
        self.t0 + tv * self.model.height().powi(2) / self.c_v
    }

    /// Terzaghi excess pressure at height z ∈ [0, H] and time t ≥ t0 [Pa] (Eq. 6.21).
    pub fn pressure(&self, z: f64, t: f64) -> f64 {
        let h = self.model.height();
        self.p0 * soil::terzaghi_pressure(((h - z) / h).clamp(0.0, 1.0), self.time_factor(t))
    }

    /// Terzaghi settlement S_c·U_z(T_v) at time t ≥ t0 [m].
    pub fn settlement(&self, t: f64) -> f64 {
        self.s_c * soil::terzaghi_degree(self.time_factor(t))
    }

    /// RMS over the porous cells of (p_run − p_Terzaghi)/P0 of a profile.
    pub fn rms_error(&self, pr: &Profile) -> f64 {
        let h = self.model.height();
        let e: Vec<f64> = column_cells(pr, h)
            .map(|(z, p)| (p - self.pressure(z, pr.t)) / self.p0)
            .collect();
        if e.is_empty() {
            return f64::NAN;
        }
        (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
    }

    /// U_z from the mean excess pressure of a profile: 1 − p̄/P0.
    pub fn degree_from_pressure(&self, pr: &Profile) -> f64 {
        1.0 - column_mean(pr, self.model.height()) / self.p0
    }
}

/// SPEC §4.3(b) verification of one consolidation run folder.
pub fn verify_consolidation(run_dir: &Path, case: &LoadedCase) -> Result<Report> {
    let run = RunFiles::read(run_dir)?;
    let a = ConsolidationAnalysis::new(case, &run)?;
    let h = a.model.height();
    let mut report = Report::new(format!(
        "consolidation P0 = {} Pa: coupled run vs Terzaghi (SPEC 4.3b)",
        a.p0
    ));
    a.model.common_checks(&mut report, &run);
    let b = a.buildup;
    report.push(
        Check::info(
            "build-up time t0 (peak of the bottom excess pressure)",
            SOURCE_BUILDUP_TIME,
            a.t0,
            "s",
        )
        .with_note("the T_v origin of this run; reference: the source's 0.0055 s (SPEC 4.3b)"),
    );
    report.push(
        Check::info(
            "peak bottom excess pressure / P0",
            1.0,
            b.bottom_peak.1 / a.p0,
            "-",
        )
        .with_note("P0 = surcharge.pressure normalises every pressure (classical initial value 1)"),
    );
    report.push(
        Check::info(
            "time of the peak mean excess pressure (output profiles)",
            a.t0,
            b.mean_peak.0,
            "s",
        )
        .with_note("the column mean is dominated by the cells near the drained top"),
    );
    report.push(
        Check::info(
            "peak mean excess pressure / P0",
            1.0,
            b.mean_peak.1 / a.p0,
            "-",
        )
        .with_note("over the porous cells of the output profiles"),
    );
    report.push(
        Check::info(
            "C_v = k_p(Kozeny-Carman, n) / (rho_w g m_v,chain)",
            0.25,
            a.c_v,
            "m2/s",
        )
        .with_note("reference: the printed 0.25 m2/s at n = 0.471; the run's own n is used"),
    );
    report.push(
        Check::info(
            "final settlement: chain N F/k vs continuum m_v H P0",
            a.s_c,
            a.s_c_continuum,
            "m",
        )
        .with_note("S_c = N F/k is used: exact for the discrete chain (SPEC 4.3b)"),
    );
    let tv_end = a.time_factor(a.t_end);
    let tv_max = CONSOLIDATION_TV.iter().copied().fold(0.0, f64::max);
    report.push(
        Check::new(
            "T_v at the end of the run",
            tv_max,
            tv_end,
            Tolerance::AtLeast,
            "-",
        )
        .with_note("the run must reach the last compared time factor"),
    );
    let (cv_fit, t0_fit) = bottom_decay_fit(&run.series, a.time_of(0.3), a.time_of(1.0), h, a.p0)
        .unwrap_or((f64::NAN, f64::NAN));
    report.push(
        Check::info("C_v from the decay of p_bottom, T_v = 0.3..1", a.c_v, cv_fit, "m2/s")
            .with_note("slope of ln p_bottom (Terzaghi fundamental mode): tests k_p and m_v independently of t0"),
    );
    report.push(
        Check::info(
            "effective time origin of that decay (amplitude 4 P0/pi)",
            a.t0,
            t0_fit,
            "s",
        )
        .with_note(
            "the t0 at which an instantly loaded Terzaghi column gives the run's late p_bottom",
        ),
    );
    let (st, ss) = match &run.settlement {
        Some((t, s)) => (t.clone(), s.clone()),
        None => (
            run.series.t.clone(),
            run.series.displacement.iter().map(|d| -d).collect(),
        ),
    };
    let gap = MAX_PROFILE_GAP_TV * h * h / a.c_v;
    for tv in CONSOLIDATION_TV {
        let t = a.time_of(tv);
        let uz = soil::terzaghi_degree(tv);
        let pr = run.profile_at(t, gap);
        let rms = pr.as_ref().map(|p| a.rms_error(p)).unwrap_or(f64::NAN);
        report.push(
            Check::absolute(format!("RMS (p - p_Terzaghi)/P0 at T_v = {tv} (t = {t:.5} s)"), 0.0, rms, 0.05, "-")
                .with_note("issue acceptance 0.05 P0 over the porous cells (Eq. 6.21); NaN = no output profile within dT_v = 0.02 of t (add observe.pressure_profiles.times)"),
        );
        let us = interpolate(&st, &ss, t).unwrap_or(f64::NAN) / a.s_c;
        report.push(
            Check::absolute(
                format!("U_z from the settlement at T_v = {tv}"),
                uz,
                us,
                0.05,
                "-",
            )
            .with_note(
                "issue acceptance 0.05; U_z = S(t)/(N F/k); printed U_z 0.56/0.76/0.87 (SPEC 4.3b)",
            ),
        );
        let up = pr
            .as_ref()
            .map(|p| a.degree_from_pressure(p))
            .unwrap_or(f64::NAN);
        report.push(
            Check::absolute(format!("U_z from the mean pressure at T_v = {tv}"), uz, up, 0.05, "-")
                .with_note("1 - mean(p)/P0 over the porous cells; 0.05 as the profile (|mean error| <= RMS error)"),
        );
    }
    let s_end = run
        .result("final_settlement_m")
        .ok()
        .or_else(|| ss.last().copied())
        .unwrap_or(f64::NAN);
    report.push(
        Check::absolute(
            format!("settlement at the end (T_v = {tv_end:.3}) vs S_c U_z"),
            a.settlement(a.t_end),
            s_end,
            0.05 * a.s_c,
            "m",
        )
        .with_note("0.05 S_c: the U_z tolerance at the end of the run"),
    );
    // The source's build-up time as origin, for comparison.
    let own = ConsolidationAnalysis {
        t0: SOURCE_BUILDUP_TIME,
        ..a.clone()
    };
    for tv in CONSOLIDATION_TV {
        let t = own.time_of(tv);
        let us = interpolate(&st, &ss, t).unwrap_or(f64::NAN) / a.s_c;
        let up = run
            .profile_at(t, gap)
            .map(|p| own.degree_from_pressure(&p))
            .unwrap_or(f64::NAN);
        report.push(
            Check::info(
                format!("U_z from the settlement at T_v = {tv}, t0 = 0.0055 s"),
                soil::terzaghi_degree(tv),
                us,
                "-",
            )
            .with_note("with the source's build-up time as the T_v origin instead of the run's"),
        );
        report.push(
            Check::info(
                format!("U_z from the mean pressure at T_v = {tv}, t0 = 0.0055 s"),
                soil::terzaghi_degree(tv),
                up,
                "-",
            )
            .with_note("as above"),
        );
    }
    Ok(report)
}

/// Write the consolidation plots of `run_dir` into `out` with prefix `prefix`: p/P0 profiles
/// at T_v = 0.25, 0.5, 0.75 vs Terzaghi, the build-up profiles up to t0, settlement vs time
/// with S_c·U_z and p_bottom vs time with Terzaghi. Returns the written files.
pub fn plot_consolidation(
    run_dir: &Path,
    case: &LoadedCase,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>> {
    let run = RunFiles::read(run_dir)?;
    let a = ConsolidationAnalysis::new(case, &run)?;
    let h = a.model.height();
    let gap = MAX_PROFILE_GAP_TV * h * h / a.c_v;
    let mut files = Vec::new();
    let mut lines: Vec<PlotLine> = Vec::new();
    for tv in CONSOLIDATION_TV {
        let t = a.time_of(tv);
        if let Some(pr) = run.profile_at(t, gap) {
            lines.push((
                format!("run T_v = {tv}"),
                pr.p.iter()
                    .zip(&pr.z)
                    .map(|(p, z)| (p / a.p0, *z))
                    .collect(),
                SeriesStyle::Markers,
            ));
        }
        lines.push((
            format!("Terzaghi T_v = {tv}"),
            (0..=100)
                .map(|i| {
                    let z = h * i as f64 / 100.0;
                    (a.pressure(z, t) / a.p0, z)
                })
                .collect(),
            SeriesStyle::Line,
        ));
    }
    let f = out.join(format!("{prefix}profiles.png"));
    plot_lines(
        &f,
        &format!(
            "consolidation: p/P0 at T_v = 0.25, 0.5, 0.75 (t0 = {:.4} s)",
            a.t0
        ),
        "p / P0",
        "z [m]",
        &lines,
    )?;
    files.push(f);
    let build: Vec<PlotLine> = run
        .profiles
        .iter()
        .filter(|p| p.t <= a.t0 + 1e-12)
        .map(|pr| {
            (
                format!("t = {:.4} s", pr.t),
                pr.p.iter()
                    .zip(&pr.z)
                    .map(|(p, z)| (p / a.p0, *z))
                    .collect(),
                SeriesStyle::Line,
            )
        })
        .collect();
    let build = thin(build, 12);
    if !build.is_empty() {
        let f = out.join(format!("{prefix}buildup.png"));
        plot_lines(
            &f,
            "consolidation: build-up of the excess pressure",
            "p / P0",
            "z [m]",
            &build,
        )?;
        files.push(f);
    }
    let (st, ss) = match &run.settlement {
        Some((t, s)) => (t.clone(), s.clone()),
        None => (
            run.series.t.clone(),
            run.series.displacement.iter().map(|d| -d).collect(),
        ),
    };
    let after = |ts: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        decimate(ts)
            .filter(|&i| ts[i] >= a.t0)
            .map(|i| (ts[i], f(ts[i])))
            .collect()
    };
    let settle = vec![
        (
            "run".to_string(),
            decimate(&st).map(|i| (st[i], ss[i])).collect(),
            SeriesStyle::Line,
        ),
        (
            "Terzaghi S_c U_z, S_c = N F/k".into(),
            after(&st, &|t| a.settlement(t)),
            SeriesStyle::Line,
        ),
        (
            "U_z at T_v = 0.25, 0.5, 0.75".into(),
            CONSOLIDATION_TV
                .iter()
                .map(|&tv| (a.time_of(tv), a.s_c * soil::terzaghi_degree(tv)))
                .collect(),
            SeriesStyle::Markers,
        ),
    ];
    let f = out.join(format!("{prefix}settlement.png"));
    plot_lines(
        &f,
        "consolidation: settlement of the top particle",
        "t [s]",
        "settlement [m]",
        &settle,
    )?;
    files.push(f);
    let ts = &run.series.t;
    let pbot = vec![
        (
            "run".to_string(),
            decimate(ts)
                .map(|i| (ts[i], run.series.p_bottom[i]))
                .collect(),
            SeriesStyle::Line,
        ),
        (
            "Terzaghi p(zeta = H)".into(),
            after(ts, &|t| a.pressure(0.0, t)),
            SeriesStyle::Line,
        ),
    ];
    let f = out.join(format!("{prefix}p_bottom.png"));
    plot_lines(
        &f,
        "consolidation: bottom excess pressure",
        "t [s]",
        "p_bottom [Pa]",
        &pbot,
    )?;
    files.push(f);
    Ok(files)
}

// ---------------------------------------------------------------------------------------------
// Plot helpers

/// A series to plot: label, points, style.
type PlotLine = (String, Vec<(f64, f64)>, SeriesStyle);

/// Indices of at most ~2000 evenly spaced samples of `t` (always including the last).
fn decimate(t: &[f64]) -> impl Iterator<Item = usize> {
    let n = t.len();
    let step = n.div_ceil(2000).max(1);
    (0..n).filter(move |i| i % step == 0 || *i + 1 == n)
}

/// Keep at most `max` of the lines, evenly spaced, always the last.
fn thin(lines: Vec<PlotLine>, max: usize) -> Vec<PlotLine> {
    let n = lines.len();
    if n <= max {
        return lines;
    }
    let step = n.div_ceil(max);
    lines
        .into_iter()
        .enumerate()
        .filter(|(i, _)| (n - 1 - i) % step == 0)
        .map(|(_, l)| l)
        .collect()
}

fn plot_lines(path: &Path, title: &str, x: &str, y: &str, lines: &[PlotLine]) -> Result<()> {
    let s: Vec<Series> = lines
        .iter()
        .map(|(name, pts, style)| Series {
            name,
            points: pts,
            style: *style,
        })
        .collect();
    line_plot(path, title, x, y, &s).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    //! Synthetic run folders written from the analytical solutions (Table 6.1 column, cell
    //! porosity 1 − π/6, H = 0.1 m), and the same folders with a wrong pressure or settlement,
    //! a too short run or a missing quick flag, which the checks must reject.

    use std::f64::consts::PI;

    use serde_json::json;

    use super::*;
    use crate::case::Case;
    use crate::output::SeriesWriter;

    const CASE: &str = r#"
[run]
duration = 0.1
[dem]
dt = 1.0e-5
gravity = [0.0, 0.0, -9.80665]
[dem.contact]
stiffness = "direct"
kn = 100.0
[dem.damping]
kind = "viscous"
ratio = 3.3
[[dem.materials]]
name = "sand"
density = 2650.0
[dem.particles]
material = "sand"
column = { count = 100, radius = 5.0e-4, first = [0.0, 0.0, 5.0e-4] }
[[dem.walls]]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "sand"
"#;

    fn case() -> LoadedCase {
        Case::from_str(CASE, Path::new("synthetic/case.toml"), &[]).unwrap()
    }

    /// The Table 6.1 column the synthetic runs are written from (independent of ColumnModel).
    fn col() -> ColumnParams {
        ColumnParams::table_6_1()
    }

    /// Cell centres of the 52-cell mesh from z = −2 mm (one dummy cell below and above).
    fn centres() -> Vec<f64> {
        (0..52).map(|k| -0.001 + 0.002 * k as f64).collect()
    }

    fn write_summary(dir: &Path, results: Value, extra: Value) {
        let mut parameters = json!({
            "fluid": { "density": 1000.0, "viscosity": 0.984e-3 },
            "mesh": { "origin": [0.0, 0.0, -0.002], "cells": [1, 1, 52], "lengths": [0.001, 0.001, 0.104] },
        });
        for (k, v) in extra.as_object().unwrap() {
            parameters[k] = v.clone();
        }
        let mut results = results;
        // As the summary of a divided-porosity run: the dummy cell below holds a sliver of the
        // bottom sphere and biases the summary's mean; the checks must use the column cells.
        let n = 1.0 - PI / 6.0;
        results["mean_porosity"] = json!((50.0 * n + 0.9999) / 51.0);
        results["settling"] =
            json!({ "time_s": 0.2, "ratio": 1e-8, "top_z_m": 0.1 - 0.428e-3 - 5e-4 });
        let mut w = SeriesWriter::create(&dir.join("porosity_profile.csv"), &["z", "n"]).unwrap();
        for z in centres() {
            let nz = if z < 0.0 {
                0.9999
            } else if z > 0.1 {
                1.0
            } else {
                n
            };
            w.row(&[z, nz]).unwrap();
        }
        w.finish().unwrap();
        results["column_height_m"] = json!(0.1 - 0.428e-3);
        results["ndf"] = json!(1);
        results["dt_fluid_s"] = json!(1e-5);
        let s = json!({ "case": "synthetic", "status": "completed", "parameters": parameters, "results": results });
        std::fs::write(
            dir.join("summary.json"),
            serde_json::to_string_pretty(&s).unwrap(),
        )
        .unwrap();
    }

    fn write_profiles(dir: &Path, times: &[f64], p: impl Fn(f64, f64) -> f64) {
        let mut w =
            SeriesWriter::create(&dir.join("pressure_profiles.csv"), &["t", "z", "p"]).unwrap();
        for &t in times {
            for z in centres() {
                w.row(&[t, z, p(z, t)]).unwrap();
            }
        }
        w.finish().unwrap();
    }

    fn write_series(
        dir: &Path,
        ts: &[f64],
        p_bottom: &dyn Fn(f64) -> f64,
        disp: &dyn Fn(f64) -> f64,
    ) {
        let mut w = SeriesWriter::create(
            &dir.join("series.csv"),
            &[
                "t",
                "p_bottom",
                "top_z",
                "displacement",
                "max_contact_force",
                "ratio",
                "continuity_error",
                "max_courant",
            ],
        )
        .unwrap();
        for &t in ts {
            let d = disp(t);
            w.row(&[t, p_bottom(t), 0.0995 + d, d, 1e-4, 1e-4, 0.0, 0.01])
                .unwrap();
        }
        w.finish().unwrap();
    }

    /// A seepage run folder at u*, with the pressure (and so the uplift) scaled by `scale`, ending
    /// at `t_end`, with the given quick flag.
    fn seepage_run(u: f64, scale: f64, t_end: f64, quick: bool) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let c = col();
        let (n, h) = (c.porosity, c.height);
        let dp = scale * soil::ergun_pressure_drop(u, n, c.d, c.mu, c.rho_w, h);
        let s_inf = soil::chain_uplift(c.n_particles, c.area, dp, c.k_n);
        let mv = soil::mv_chain(c.n_particles, c.k_n, c.area, h);
        let cv = soil::consolidation_coefficient(
            soil::permeability_ergun(u, n, c.d, c.mu, c.rho_w, c.g),
            c.rho_w,
            c.g,
            mv,
        );
        let tv = |t: f64| cv * t / (h * h);
        let ts: Vec<f64> = (1..=(t_end / 1e-4).round() as usize)
            .map(|i| i as f64 * 1e-4)
            .collect();
        let pb = |t: f64| dp * soil::seepage_bottom_fraction(tv(t));
        let disp = |t: f64| s_inf * soil::seepage_uplift_fraction(tv(t));
        write_series(dir.path(), &ts, &pb, &disp);
        let times: Vec<f64> = SEEPAGE_TIMES
            .iter()
            .copied()
            .filter(|t| *t <= t_end)
            .collect();
        write_profiles(dir.path(), &times, |z, t| {
            if z < 0.0 {
                pb(t)
            } else if z > h {
                0.0
            } else {
                dp * soil::seepage_pressure_fraction((h - z) / h, tv(t))
            }
        });
        write_summary(
            dir.path(),
            json!({
                "bottom_excess_pressure_pa": pb(t_end),
                "surface_displacement_m": disp(t_end),
                "quick_condition": quick,
                "quick_time_s": if quick { json!(0.02) } else { Value::Null },
            }),
            json!({ "inlet": { "superficial_velocity": u } }),
        );
        dir
    }

    fn failed(r: &Report) -> Vec<String> {
        r.failures().iter().map(|c| c.quantity.clone()).collect()
    }

    #[test]
    fn seepage_from_the_analytical_solution_passes() {
        for u in [0.005, 0.010] {
            let dir = seepage_run(u, 1.0, 0.3, false);
            let r = verify_seepage(dir.path(), &case()).unwrap();
            println!("{r}");
            assert!(r.all_passed(), "{r}");
            assert!(r.checks.iter().any(|c| c.quantity.contains("Table 6.2")));
            // The transient fractions are reported at all six SPEC times and reproduced.
            let tr: Vec<_> = r
                .checks
                .iter()
                .filter(|c| {
                    c.quantity.starts_with("s/s_inf") || c.quantity.starts_with("p_bottom/dp")
                })
                .collect();
            assert_eq!(tr.len(), 12);
            for c in tr {
                assert!(c.abs_error() < 1e-6, "{}: {}", c.quantity, c.abs_error());
            }
            let files = plot_seepage(dir.path(), &case(), dir.path(), "s_").unwrap();
            assert_eq!(files.len(), 3);
            for f in files {
                assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
            }
        }
    }

    #[test]
    fn seepage_with_a_wrong_pressure_fails() {
        // 3 % too high: inside the 5 % Table 6.2 band, outside the 1 % Ergun and chain checks.
        let dir = seepage_run(0.005, 1.03, 0.3, false);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        let f = failed(&r);
        assert!(
            f.iter()
                .any(|q| q.starts_with("bottom excess pressure vs Ergun")),
            "{r}"
        );
        assert!(
            f.iter()
                .any(|q| q.starts_with("surface displacement vs chain uplift")),
            "{r}"
        );
        assert!(!f.iter().any(|q| q.contains("Table 6.2")), "{r}");
        // 10 % too low fails the Table 6.2 band too.
        let dir = seepage_run(0.010, 0.90, 0.3, false);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        assert!(
            failed(&r)
                .iter()
                .filter(|q| q.contains("Table 6.2"))
                .count()
                == 2,
            "{r}"
        );
    }

    #[test]
    fn seepage_too_short_or_quick_fails() {
        let dir = seepage_run(0.005, 1.0, 0.05, false);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        assert!(
            failed(&r).iter().any(|q| q.starts_with("T_v at the end")),
            "{r}"
        );
        let dir = seepage_run(0.005, 1.0, 0.3, true);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        assert!(
            failed(&r).iter().any(|q| q.starts_with("quick condition")),
            "{r}"
        );
    }

    #[test]
    fn quick_condition_at_0_018() {
        let dir = seepage_run(0.018, 1.0, 0.05, true);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        println!("{r}");
        assert!(r.all_passed(), "{r}");
        assert!(r
            .checks
            .iter()
            .any(|c| c.quantity.starts_with("quick condition")));
        let dir = seepage_run(0.018, 1.0, 0.05, false);
        let r = verify_seepage(dir.path(), &case()).unwrap();
        assert_eq!(
            failed(&r),
            vec!["quick condition detected (1 = yes)".to_string()]
        );
        plot_seepage(dir.path(), &case(), dir.path(), "q_").unwrap();
    }

    /// The synthetic build-up ends at the T_v origin the checks use.
    const T0: f64 = SOURCE_BUILDUP_TIME;

    /// A consolidation run folder: linear build-up of a uniform P0 until T0, then Terzaghi from
    /// T_v = 0 at T0; pressure after T0 scaled by `p_scale`, settlement by `s_scale`.
    fn consolidation_run(p_scale: f64, s_scale: f64, t_end: f64) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let c = col();
        let (n, h, p0) = (c.porosity, c.height, 200.0);
        let mv = soil::mv_chain(c.n_particles, c.k_n, c.area, h);
        let cv = soil::consolidation_coefficient(
            soil::permeability_kozeny_carman(n, c.d, c.mu, c.rho_w, c.g),
            c.rho_w,
            c.g,
            mv,
        );
        let s_c = c.n_particles as f64 * p0 * c.area / c.k_n;
        let tv = |t: f64| cv * (t - T0) / (h * h);
        let p = |z: f64, t: f64| {
            let zeta = ((h - z) / h).clamp(0.0, 1.0);
            if z > h {
                0.0
            } else if t <= T0 * (1.0 + 1e-9) {
                p0 * (t / T0) * if zeta > 0.0 { 1.0 } else { 0.0 }
            } else {
                p_scale * p0 * soil::terzaghi_pressure(zeta, tv(t))
            }
        };
        let settle = |t: f64| {
            if t <= T0 * (1.0 + 1e-9) {
                0.0
            } else {
                s_scale * s_c * soil::terzaghi_degree(tv(t))
            }
        };
        let ts: Vec<f64> = (1..=(t_end / 1e-5).round() as usize)
            .map(|i| i as f64 * 1e-5)
            .collect();
        write_series(dir.path(), &ts, &|t| p(0.0, t), &|t| -settle(t));
        let mut w =
            SeriesWriter::create(&dir.path().join("settlement.csv"), &["t", "settlement"]).unwrap();
        for &t in &ts {
            w.row(&[t, settle(t)]).unwrap();
        }
        w.finish().unwrap();
        let times: Vec<f64> = (1..=(t_end / 1e-4).round() as usize)
            .map(|i| i as f64 * 1e-4)
            .collect();
        write_profiles(dir.path(), &times, p);
        write_summary(
            dir.path(),
            json!({
                "bottom_excess_pressure_pa": p(0.0, t_end),
                "final_settlement_m": settle(t_end),
                "quick_condition": false,
                "quick_time_s": null,
            }),
            json!({ "surcharge": { "pressure": p0 } }),
        );
        dir
    }

    #[test]
    fn consolidation_from_terzaghi_passes() {
        let dir = consolidation_run(1.0, 1.0, 0.05);
        let r = verify_consolidation(dir.path(), &case()).unwrap();
        println!("{r}");
        assert!(r.all_passed(), "{r}");
        let a = ConsolidationAnalysis::new(&case(), &RunFiles::read(dir.path()).unwrap()).unwrap();
        assert_eq!(a.t0, a.buildup.bottom_peak.0);
        // The synthetic build-up ends at T0 with a uniform P0: both markers find it (p(ζ = H)
        // stays at P0, to rounding, on the plateau T_v < ~0.02 after T0).
        let (tm, pm) = a.buildup.mean_peak;
        assert!(
            (tm - T0).abs() < 1e-12 && (pm - 200.0).abs() < 1e-9,
            "{tm} {pm}"
        );
        let (tb, pb) = a.buildup.bottom_peak;
        assert!(
            (pb - 200.0).abs() < 1e-6 && tb >= T0 - 1e-12 && tb <= a.time_of(0.02),
            "{tb} {pb}"
        );
        for c in r.checks.iter().filter(|c| c.quantity.starts_with("RMS")) {
            // Only the time interpolation between profiles 0.1 ms apart remains.
            assert!(c.computed < 1e-3, "{}: {}", c.quantity, c.computed);
        }
        let run = RunFiles::read(dir.path()).unwrap();
        let (cv, t0) = bottom_decay_fit(
            &run.series,
            a.time_of(0.3),
            a.time_of(1.0),
            a.model.height(),
            200.0,
        )
        .unwrap();
        // The synthetic run is Terzaghi from T0: the fit recovers C_v and T0 (the second mode,
        // e^{-2π²T_v}/3 < 1e-3 of the first at T_v = 0.3, is the only error).
        assert!((cv / a.c_v - 1.0).abs() < 2e-3, "{cv} vs {}", a.c_v);
        assert!((t0 - T0).abs() < 1e-4, "{t0}");
        let files = plot_consolidation(dir.path(), &case(), dir.path(), "c_").unwrap();
        assert_eq!(files.len(), 4);
        for f in files {
            assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
        }
    }

    #[test]
    fn consolidation_with_a_wrong_pressure_or_settlement_fails() {
        let dir = consolidation_run(1.2, 1.0, 0.05);
        let r = verify_consolidation(dir.path(), &case()).unwrap();
        let f = failed(&r);
        assert!(
            f.iter()
                .any(|q| q.starts_with("RMS (p - p_Terzaghi)/P0 at T_v = 0.25")),
            "{r}"
        );
        assert!(
            f.iter()
                .any(|q| q.starts_with("U_z from the mean pressure at T_v = 0.25")),
            "{r}"
        );
        assert!(
            !f.iter().any(|q| q.starts_with("U_z from the settlement")),
            "{r}"
        );
        let dir = consolidation_run(1.0, 0.85, 0.05);
        let r = verify_consolidation(dir.path(), &case()).unwrap();
        let f = failed(&r);
        assert!(
            f.iter()
                .filter(|q| q.starts_with("U_z from the settlement"))
                .count()
                == 3,
            "{r}"
        );
        assert!(!f.iter().any(|q| q.starts_with("RMS")), "{r}");
    }

    #[test]
    fn consolidation_too_short_fails() {
        let dir = consolidation_run(1.0, 1.0, 0.025);
        let r = verify_consolidation(dir.path(), &case()).unwrap();
        let f = failed(&r);
        assert!(f.iter().any(|q| q.starts_with("T_v at the end")), "{r}");
        assert!(
            f.iter()
                .any(|q| q.starts_with("RMS (p - p_Terzaghi)/P0 at T_v = 0.75")),
            "{r}"
        );
    }

    #[test]
    fn interpolation_and_lookup() {
        let t = [0.0, 1.0, 2.0];
        let y = [0.0, 10.0, 30.0];
        assert_eq!(interpolate(&t, &y, 1.5), Some(20.0));
        assert_eq!(interpolate(&t, &y, 2.0), Some(30.0));
        assert_eq!(interpolate(&t, &y, 2.1), None);
        let v = json!({ "a": { "b": [1.0, 2.5] } });
        assert_eq!(lookup(&v, "a.b.1").and_then(Value::as_f64), Some(2.5));
        assert!(lookup(&v, "a.c").is_none());
        // Steady state: the uplift fraction is the slower one (32/π³ e^{−π²T/4} = 1e-3).
        let tv = steady_time_factor(1e-3);
        let expect = (32.0 / PI.powi(3) / 1e-3).ln() * 4.0 / (PI * PI);
        assert!((tv - expect).abs() < 1e-3, "{tv} vs {expect}");
    }
}
