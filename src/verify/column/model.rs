//! The column model of a run: Table 6.1-type parameters from the loaded case, the run's own
//! porosity and porous height (see the parent module on which height), and the checks every
//! column verification starts with.

use anyhow::{bail, Context, Result};
use serde_json::Value;

use super::run_files::{lookup, RunFiles};
use crate::case::dem::Derived;
use crate::case::LoadedCase;
use crate::verify::report::{Check, Report};
use crate::verify::soil::{self, ColumnParams};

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
pub(super) struct Params {
    case: Value,
    summary: Value,
}

impl Params {
    pub(super) fn new(case: &LoadedCase, run: &RunFiles) -> Self {
        Params {
            case: serde_json::to_value(&case.case).unwrap_or(Value::Null),
            summary: run.summary["parameters"].clone(),
        }
    }

    pub(super) fn get(&self, key: &str) -> Option<&Value> {
        lookup(&self.case, key).or_else(|| lookup(&self.summary, key))
    }

    pub(super) fn f64(&self, key: &str) -> Result<f64> {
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
    pub(super) fn common_checks(&self, report: &mut Report, run: &RunFiles) {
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
