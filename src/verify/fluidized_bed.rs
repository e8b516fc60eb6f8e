//! The fluidized bed (`reference/fluidized_bed/`): the fluidization curve of a coupled run
//! (`bed.csv` of the `bed` observer: superficial velocity, pressure drop across the bed,
//! bed height and porosity over an inlet ramp) against the classical laws:
//!
//! * **fixed bed** (u* well below U_mf): Ergun (1952), Δp = H [150 μ (1−n)² u*/(n³ d²) +
//!   1.75 ρ_f (1−n) u*²/(n³ d)] ([`soil::ergun_pressure_drop`], SPEC Eq. 6.11) at the
//!   bed's own porosity n and height H of the same row, with d the Sauter mean diameter
//!   Σd³/Σd² of the particles (the diameter of Ergun's law for a size distribution);
//! * **fluidized bed** (u* well above U_mf): Δp = W, the buoyant weight of the bed per
//!   cross-section Σ(m − ρ_f V)g/A (the observer's `bed_buoyant_weight_pa`);
//! * **U_mf**: where a fit Δp = a u* + b u*² of the fixed-bed rows meets the mean
//!   fluidized Δp, against the Ergun prediction (Ergun·H = W at the porosity and height of
//!   the bed at the start of the ramp, [`soil::critical_superficial_velocity`]) and, for
//!   information, Wen & Yu (1966): Re_mf = √(C1² + C2 Ar) − C1 with C1, C2 from
//!   `reference.toml` and Ar = d³ ρ_f (ρ_p − ρ_f) g/μ².
//!
//! While the inlet accelerates, the fluid's inertia adds ρ_f (du*/dt) ∫ dz/n over the
//! inlet-to-outlet distance L (Eq. 3.2 with U = u*/n): ρ_f (du*/dt)(H/n̄ + L − H), about
//! 2 % of the fluidized drop in the CI ramp. Both branches are compared after subtracting
//! it (du*/dt from the curve's central differences).
//!
//! The velocity windows of the two branches (fractions of the predicted U_mf), the
//! constants and the tolerances are read from `reference/fluidized_bed/reference.toml`.

use std::path::Path;

use anyhow::{bail, Context, Result};

use super::column::read_columns;
use super::plot_lines::{plot_lines, PlotLine};
use super::reference_files::ReferenceValues;
use super::report::{Check, Report, Tolerance};
use super::soil;
use crate::case::LoadedCase;
use crate::output::plot::SeriesStyle as Style;

/// The reference case of this verification.
pub const CASE: &str = "fluidized_bed";

/// The rows of `bed.csv`.
#[derive(Debug, Clone, Default)]
pub struct BedCurve {
    pub t: Vec<f64>,
    /// Superficial velocity u* [m/s].
    pub u: Vec<f64>,
    /// Pressure drop across the bed [Pa].
    pub dp: Vec<f64>,
    /// Bed height H [m].
    pub h: Vec<f64>,
    /// Bed porosity n̄ [-].
    pub n: Vec<f64>,
}

impl BedCurve {
    /// du*/dt of row `i` [m/s²] (central differences, one-sided at the ends).
    pub fn acceleration(&self, i: usize) -> f64 {
        let k = self.t.len();
        if k < 2 {
            return 0.0;
        }
        let (a, b) = (i.saturating_sub(1), (i + 1).min(k - 1));
        (self.u[b] - self.u[a]) / (self.t[b] - self.t[a])
    }
}

impl BedCurve {
    /// Read `file` (a `bed` observer's CSV).
    pub fn read(file: &Path) -> Result<Self> {
        let c = read_columns(
            file,
            &[
                "t",
                "superficial_velocity",
                "pressure_drop",
                "bed_height",
                "porosity",
            ],
        )?;
        let mut it = c.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(BedCurve {
            t: next(),
            u: next(),
            dp: next(),
            h: next(),
            n: next(),
        })
    }
}

/// The material constants of a run's bed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BedMaterial {
    /// Fluid viscosity μ [Pa s] and density ρ_f [kg/m³].
    pub mu: f64,
    pub rho_f: f64,
    /// Solid volume-weighted particle density ρ_p [kg/m³].
    pub rho_p: f64,
    /// Sauter mean diameter Σd³/Σd² [m] of the free particles.
    pub d: f64,
    /// |g| [m/s²].
    pub g: f64,
}

impl BedMaterial {
    pub fn of(case: &LoadedCase) -> Result<Self> {
        let cc = case
            .coupled
            .as_ref()
            .context("the fluidized bed is a coupled case")?;
        let (mut d3, mut d2, mut m, mut v) = (0.0, 0.0, 0.0, 0.0);
        for (i, p) in case.dem.particles.iter().enumerate() {
            if p.fixed {
                continue;
            }
            let d = 2.0 * p.radius;
            d3 += d * d * d;
            d2 += d * d;
            m += case.dem.mass(i);
            v += crate::coupling::porosity::sphere_volume(p.radius);
        }
        if d2 <= 0.0 {
            bail!("the case has no free particles");
        }
        Ok(BedMaterial {
            mu: cc.fluid.viscosity,
            rho_f: cc.fluid.density,
            rho_p: m / v,
            d: d3 / d2,
            g: case.dem.gravity.norm(),
        })
    }

    /// Ergun's Δp [Pa] at u*, porosity n, height h.
    pub fn ergun(&self, u: f64, n: f64, h: f64) -> f64 {
        soil::ergun_pressure_drop(u, n, self.d, self.mu, self.rho_f, h)
    }

    /// U_mf of Ergun·H = W at porosity n and height h [m/s].
    pub fn ergun_umf(&self, n: f64, h: f64, w: f64) -> f64 {
        soil::critical_superficial_velocity(n, self.d, self.mu, self.rho_f, h, w)
    }

    /// Archimedes number Ar = d³ ρ_f (ρ_p − ρ_f) g/μ² [-].
    pub fn archimedes(&self) -> f64 {
        self.d.powi(3) * self.rho_f * (self.rho_p - self.rho_f) * self.g / (self.mu * self.mu)
    }

    /// Wen & Yu (1966) U_mf = μ/(ρ_f d) (√(C1² + C2 Ar) − C1) [m/s].
    pub fn wen_yu_umf(&self, c1: f64, c2: f64) -> f64 {
        let re = (c1 * c1 + c2 * self.archimedes()).sqrt() - c1;
        re * self.mu / (self.rho_f * self.d)
    }
}

/// Least-squares fit Δp = a u + b u² through the origin: (a, b).
pub fn fit_ergun_form(u: &[f64], dp: &[f64]) -> Option<(f64, f64)> {
    let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&u, &p) in u.iter().zip(dp) {
        let (x1, x2) = (u, u * u);
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        r1 += x1 * p;
        r2 += x2 * p;
    }
    let det = s11 * s22 - s12 * s12;
    if u.len() < 2 || !(det.abs() > 0.0) {
        return None;
    }
    Some(((r1 * s22 - r2 * s12) / det, (s11 * r2 - s12 * r1) / det))
}

/// The positive root of a u + b u² = w.
pub fn intersect(a: f64, b: f64, w: f64) -> f64 {
    if b.abs() < 1e-300 {
        return w / a;
    }
    2.0 * w / (a + (a * a + 4.0 * b * w).sqrt())
}

/// What the verification computes from a run.
#[derive(Debug, Clone)]
pub struct FluidizationAnalysis {
    pub material: BedMaterial,
    pub curve: BedCurve,
    /// Buoyant weight per cross-section [Pa].
    pub weight: f64,
    /// Porosity and height of the bed at the start of the ramp.
    pub n0: f64,
    pub h0: f64,
    /// Predicted U_mf: Ergun at (n0, h0) [m/s]; Wen & Yu [m/s].
    pub umf_ergun: f64,
    pub umf_wen_yu: f64,
    /// Rows of the fixed-bed and of the fluidized window.
    pub fixed_rows: Vec<usize>,
    pub fluid_rows: Vec<usize>,
    /// U_mf read off the curve [m/s] and the mean fluidized Δp [Pa] (less the fluid's
    /// inertia).
    pub umf_measured: f64,
    pub plateau: f64,
    /// Inlet-to-outlet distance L [m].
    pub length: f64,
}

impl FluidizationAnalysis {
    /// The analysis of the run folder `dir` of `case` with the windows of `values`.
    pub fn new(dir: &Path, case: &LoadedCase, values: &ReferenceValues) -> Result<Self> {
        let material = BedMaterial::of(case)?;
        let curve = BedCurve::read(&dir.join("bed.csv"))?;
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
        let weight = summary["results"]["bed_buoyant_weight_pa"]
            .as_f64()
            .context("summary.json: no results.bed_buoyant_weight_pa")?;
        if curve.t.is_empty() {
            bail!("bed.csv has no rows");
        }
        let (n0, h0) = (curve.n[0], curve.h[0]);
        let umf_ergun = material.ergun_umf(n0, h0, weight);
        let umf_wen_yu = material.wen_yu_umf(
            values.value("wen_yu_c1")?.value,
            values.value("wen_yu_c2")?.value,
        );
        let lo = values.value("fixed_bed_from")?.value * umf_ergun;
        let hi = values.value("fixed_bed_to")?.value * umf_ergun;
        let fl = values.value("fluidized_from")?.value * umf_ergun;
        let fixed_rows: Vec<usize> = (0..curve.u.len())
            .filter(|&i| curve.u[i] >= lo && curve.u[i] <= hi)
            .collect();
        let fluid_rows: Vec<usize> = (0..curve.u.len()).filter(|&i| curve.u[i] >= fl).collect();
        if fixed_rows.len() < 2 || fluid_rows.is_empty() {
            bail!(
                "bed.csv: {} rows in the fixed-bed window [{lo:.3e}, {hi:.3e}] m/s and {} above \
                 {fl:.3e} m/s: the ramp must cross both",
                fixed_rows.len(),
                fluid_rows.len()
            );
        }
        let cc = case.coupled.as_ref().context("coupled case")?;
        let axis = cc
            .inlet
            .as_ref()
            .and_then(|i| crate::cfd::BoxFace::from_name(&i.patch))
            .map_or(2, |f| f.axis());
        let length = cc.mesh.lengths[axis];
        let inertia = |i: usize| {
            material.rho_f
                * curve.acceleration(i)
                * (curve.h[i] / curve.n[i] + (length - curve.h[i]).max(0.0))
        };
        let plateau = fluid_rows
            .iter()
            .map(|&i| curve.dp[i] - inertia(i))
            .sum::<f64>()
            / fluid_rows.len() as f64;
        let us: Vec<f64> = fixed_rows.iter().map(|&i| curve.u[i]).collect();
        let ps: Vec<f64> = fixed_rows
            .iter()
            .map(|&i| curve.dp[i] - inertia(i))
            .collect();
        let umf_measured = match fit_ergun_form(&us, &ps) {
            Some((a, b)) => intersect(a, b, plateau),
            None => f64::NAN,
        };
        Ok(FluidizationAnalysis {
            material,
            curve,
            weight,
            n0,
            h0,
            umf_ergun,
            umf_wen_yu,
            fixed_rows,
            fluid_rows,
            umf_measured,
            plateau,
            length,
        })
    }

    /// The fluid's inertia in row `i`: ρ_f (du*/dt)(H/n̄ + L − H) [Pa].
    pub fn inertia(&self, i: usize) -> f64 {
        let c = &self.curve;
        self.material.rho_f
            * c.acceleration(i)
            * (c.h[i] / c.n[i] + (self.length - c.h[i]).max(0.0))
    }

    /// The reference Δp of a fixed-bed row: Ergun at its n̄ and H plus the fluid's inertia.
    pub fn fixed_bed_reference(&self, i: usize) -> f64 {
        let c = &self.curve;
        self.material.ergun(c.u[i], c.n[i], c.h[i]) + self.inertia(i)
    }

    /// Largest |Δp − reference|/reference over the fixed-bed rows, and its row.
    pub fn worst_ergun(&self) -> (f64, usize) {
        let c = &self.curve;
        self.fixed_rows
            .iter()
            .map(|&i| {
                let e = self.fixed_bed_reference(i);
                ((c.dp[i] - e).abs() / e, i)
            })
            .fold(
                (0.0, self.fixed_rows[0]),
                |a, b| if b.0 > a.0 { b } else { a },
            )
    }
}

/// The verification of the run folder `dir` of `case` (`label` names the engines).
pub fn verify_fluidization(dir: &Path, case: &LoadedCase, label: &str) -> Result<Report> {
    let values = ReferenceValues::load(CASE)?;
    let a = FluidizationAnalysis::new(dir, case, &values)?;
    let c = &a.curve;
    let mut report = Report::new(format!(
        "fluidized_bed ({label}): pressure drop vs Ergun (1952) and the bed weight, U_mf"
    ));
    let (_, worst) = a.worst_ergun();
    report.push(
        values.criterion("ergun_fixed_bed")?.check(
            format!(
                "fixed bed: dp at u* = {:.3e} m/s (worst of {} rows), Ergun at n = {:.4}, H = {:.4e} m (+ {:.2} Pa fluid inertia)",
                c.u[worst],
                a.fixed_rows.len(),
                c.n[worst],
                c.h[worst],
                a.inertia(worst)
            ),
            a.fixed_bed_reference(worst),
            c.dp[worst],
            "Pa",
        ),
    );
    report.push(values.criterion("fluidized_weight")?.check(
        format!(
            "fluidized: mean dp (less the fluid inertia) of {} rows with u* >= {:.3e} m/s vs buoyant weight per area",
            a.fluid_rows.len(),
            c.u[a.fluid_rows[0]]
        ),
        a.weight,
        a.plateau,
        "Pa",
    ));
    let worst_fluid = a
        .fluid_rows
        .iter()
        .map(|&i| (c.dp[i] - a.inertia(i) - a.weight).abs() / a.weight)
        .fold(0.0, f64::max);
    report.push(
        Check::new(
            "fluidized: largest |dp - W|/W of a row",
            0.0,
            worst_fluid,
            Tolerance::Info,
            "-",
        )
        .with_note("the fluctuation of a fluidized bed about its mean; for information"),
    );
    report.push(values.criterion("minimum_fluidization")?.check(
        format!(
            "U_mf from the curve vs Ergun at the initial bed (n = {:.4}, H = {:.4e} m, d32 = {:.4e} m)",
            a.n0, a.h0, a.material.d
        ),
        a.umf_ergun,
        a.umf_measured,
        "m/s",
    ));
    report.push(
        Check::new(
            "U_mf from the curve vs Wen & Yu (1966)",
            a.umf_wen_yu,
            a.umf_measured,
            Tolerance::Info,
            "m/s",
        )
        .with_note(
            "Wen & Yu's correlation stands for beds near n_mf ~ 0.4; the poured bed's own n is \
             in the Ergun check above: for information",
        ),
    );
    Ok(report)
}

/// The PNG of the fluidization curve (`<prefix>fluidization.png` in `out`): the computed
/// pressure drop against the superficial velocity, Ergun at the bed's porosity and height
/// along the run, and the buoyant weight.
pub fn plot_fluidization(dir: &Path, case: &LoadedCase, out: &Path, prefix: &str) -> Result<()> {
    let values = ReferenceValues::load(CASE)?;
    let a = FluidizationAnalysis::new(dir, case, &values)?;
    let c = &a.curve;
    let umax = c.u.iter().copied().fold(0.0, f64::max);
    let computed: Vec<(f64, f64)> = c.u.iter().copied().zip(c.dp.iter().copied()).collect();
    let ergun: Vec<(f64, f64)> = (0..c.u.len())
        .filter(|&i| c.u[i] <= 1.2 * a.umf_ergun)
        .map(|i| (c.u[i], a.material.ergun(c.u[i], c.n[i], c.h[i])))
        .collect();
    let weight = vec![(0.0, a.weight), (umax, a.weight)];
    let lines: Vec<PlotLine> = vec![
        ("CFD-DEM".into(), computed, Style::Markers),
        ("Ergun (1952) at the bed's n, H".into(), ergun, Style::Line),
        ("buoyant weight per area".into(), weight, Style::Line),
        (
            format!("U_mf Ergun {:.2} mm/s", a.umf_ergun * 1e3),
            vec![(a.umf_ergun, 0.0), (a.umf_ergun, a.weight)],
            Style::Line,
        ),
        (
            format!("U_mf Wen & Yu {:.2} mm/s", a.umf_wen_yu * 1e3),
            vec![(a.umf_wen_yu, 0.0), (a.umf_wen_yu, a.weight)],
            Style::Line,
        ),
    ];
    plot_lines(
        &out.join(format!("{prefix}fluidization.png")),
        "fluidized bed: pressure drop across the bed",
        "superficial velocity u* [m/s]",
        "pressure drop [Pa]",
        &lines,
    )
}

/// The CI version of the case (`--set` overrides of `reference/fluidized_bed/case.toml`): a
/// third of the particles in a 8 mm × 8 mm box (about the same bed height, 1000 spheres)
/// on 2 × 2 columns of 4 mm cells (each holds a wall layer on two sides, so the porosity
/// is the same across the box and no column of cells along a wall channels the flow), the
/// ramp to the same 0.02 m/s over 0.5 s and held 0.1 s.
pub fn ci_sets() -> Vec<String> {
    [
        "dem.particles.random.0.count=1000",
        "dem.particles.random.0.region.max=[0.008, 0.008, 0.05]",
        "dem.walls.0.max=[0.008, 0.008, 0.059]",
        "mesh.lengths=[0.008, 0.008, 0.060]",
        "mesh.cells=[2, 2, 60]",
        "inlet.ramp.duration=0.5",
        "run.duration=0.6",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The short version for the external engines (YADE/OpenFOAM; YADE's cost per step grows
/// with the particles): 300 spheres in a 6 mm × 6 mm box on 2 × 2 columns of 3 mm cells,
/// 40 mm of mesh, 0.05 s of settling, the ramp to 0.02 m/s over 0.2 s and held 0.04 s.
pub fn external_sets() -> Vec<String> {
    [
        "dem.particles.random.0.count=300",
        "dem.particles.random.0.region.max=[0.006, 0.006, 0.035]",
        "dem.walls.0.max=[0.006, 0.006, 0.039]",
        "mesh.lengths=[0.006, 0.006, 0.040]",
        "mesh.cells=[2, 2, 40]",
        "settle.min_time=0.05",
        "inlet.ramp.duration=0.2",
        "run.duration=0.24",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_quadratic_and_its_intersection() {
        let u: Vec<f64> = (1..10).map(|k| k as f64 * 1e-3).collect();
        let dp: Vec<f64> = u.iter().map(|u| 1.2e4 * u + 2.0e5 * u * u).collect();
        let (a, b) = fit_ergun_form(&u, &dp).unwrap();
        assert!(
            (a - 1.2e4).abs() < 1e-6 && (b - 2.0e5).abs() < 1e-3,
            "{a} {b}"
        );
        let x = intersect(a, b, 178.0);
        assert!((a * x + b * x * x - 178.0).abs() < 1e-9);
    }
}
