//! Seepage under a sheet pile (SPEC §4.4, `reference/sheet_pile/`): the head levels of a
//! coupled run folder ([`files`]) against the flow net and the soil laws.
//!
//! At level 0 (p_kb = 200 Pa, h_L = p_kb/(ρ_w g) = 0.0204 m):
//!
//! * checked: the discharge q and the exit gradient i_e against the steady Darcy–Forchheimer
//!   (Ergun) seepage solve on the run's own mesh, cell porosities and boundary faces
//!   ([`darcy`]); the linear Darcy (Kozeny–Carman) same-mesh values for information;
//! * for information, with their ratios: i_e against the printed 0.48; q against the flow
//!   net q = k_p h_L n_f/n_d (Eq. 7.1, n_f/n_d = 4/9 after the erratum SPEC §6 item 2), with
//!   the Kozeny–Carman permeability k_p = ρ_w g d² n³/(150 μ (1−n)²) (Eq. 7.11,
//!   [`soil::permeability_kozeny_carman`]) at the run's mean cell porosity, and against the
//!   Darcy bracket (the flow net at the minimum and the mean porosity); the printed
//!   flow-net 1.44e-4 and DEM–CFD 1.15e-4 m³/s/m. These are no solver targets on 12 × 6: a
//!   uniform-k Laplace solve of the geometry gives the shape factor 0.429 (12 × 6) → 0.465
//!   (converged) and the exit gradient 0.401 → 0.444, and Ergun's inertial term takes ~17 %
//!   off the discharge at 200 Pa;
//! * the critical gradient i_c = (ρ_s/ρ_w − 1)(1 − n) (Eq. 7.13, [`soil::critical_gradient`])
//!   at the mean and the minimum porosity, for information.
//!
//! Over the levels: the exit gradient at which the run went quick within the acceptance band
//! (1.0–1.3), and the rows below i_e = 1 on a straight line q = a i_e through the origin
//! (Darcy's law, the flow net fixed), checked when there are at least two such rows.
//!
//! Material: ρ_w and μ from `parameters.fluid`, |g| from `parameters.dem.gravity`, ρ_s of
//! the first `parameters.dem.materials` entry, d the Sauter mean diameter of
//! `head_particles_0.csv`. Tolerances, printed values and the flow-net numbers are read from
//! `reference/sheet_pile/reference.toml`. Units: SI (Pa, m, m/s, m³/s/m).

pub mod darcy;
pub mod files;
pub mod plots;

use std::path::Path;

use anyhow::{Context, Result};

use self::files::{HeadCurve, HeadLevel, Particles, RunSummary};
use super::reference_files::ReferenceValues;
use super::report::{Check, Report};
use super::soil;

pub use self::plots::plot_sheet_pile;

/// The reference case of this verification.
pub const CASE: &str = "sheet_pile";

/// `reference/sheet_pile/reference.toml` (read without the case file, so a run folder
/// can be checked on its own).
pub fn reference_values() -> Result<ReferenceValues> {
    let path = crate::reference::reference_dir()?
        .join(CASE)
        .join("reference.toml");
    ReferenceValues::read(&path)
}

/// The short version of the case (`--set` overrides of `reference/sheet_pile/case.toml`):
/// none, the case file as it is.
pub fn ci_sets() -> Vec<String> {
    // The whole staircase (about a minute on native/native): a jump straight past quick
    // loads the sand faster than it can dilate, and it holds an exit gradient of 2 or more
    // before it lifts, outside the band the quick check is for.
    Vec::new()
}

/// The material of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Water density ρ_w [kg/m³] and viscosity μ [Pa s].
    pub rho_w: f64,
    pub mu: f64,
    /// Particle density ρ_s [kg/m³].
    pub rho_s: f64,
    /// Grain diameter d [m] (Sauter mean).
    pub d: f64,
    /// |g| [m/s²].
    pub g: f64,
}

impl Material {
    /// Kozeny–Carman permeability at porosity n [m/s] (Eq. 7.11).
    pub fn permeability(&self, n: f64) -> f64 {
        soil::permeability_kozeny_carman(n, self.d, self.mu, self.rho_w, self.g)
    }

    /// Head h = p/(ρ_w g) [m] of an excess pressure p [Pa].
    pub fn head(&self, p: f64) -> f64 {
        p / (self.rho_w * self.g)
    }

    /// Critical gradient at porosity n [-] (Eq. 7.13).
    pub fn critical_gradient(&self, n: f64) -> f64 {
        soil::critical_gradient(self.rho_s, self.rho_w, n)
    }
}

/// The flow net of the sheet pile: n_f flow channels, n_d equipotential drops (SPEC §4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowNet {
    pub n_f: f64,
    pub n_d: f64,
}

impl FlowNet {
    /// Discharge q = k h_L n_f/n_d [m³/s/m] (Eq. 7.1).
    pub fn discharge(&self, k: f64, h_l: f64) -> f64 {
        soil::flow_net_discharge(k, h_l, self.n_f, self.n_d)
    }

    /// The discharge at exit gradient i_e with an exit element of length l: h_L = n_d l i_e
    /// (Eq. 7.2), so q = k n_f l i_e [m³/s/m].
    pub fn discharge_at_exit_gradient(&self, k: f64, l: f64, i_e: f64) -> f64 {
        k * self.n_f * l * i_e
    }
}

/// What the verification reads from a run folder.
#[derive(Debug, Clone)]
pub struct SheetPileRun {
    pub curve: HeadCurve,
    pub summary: RunSummary,
    pub material: Material,
    /// Length of the exit element l [m] (`results.exit_cell_height_m`).
    pub exit_length: f64,
}

impl SheetPileRun {
    /// Read the run folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let curve = HeadCurve::read(&dir.join(files::CURVE_FILE))?;
        let summary = RunSummary::read(&dir.join("summary.json"))?;
        let particles = Particles::read(&dir.join(files::particles_file(0)))?;
        let material = Material {
            rho_w: summary.number("parameters.fluid.density")?,
            mu: summary.number("parameters.fluid.viscosity")?,
            rho_s: summary.number("parameters.dem.materials.0.density")?,
            d: particles.sauter_diameter(),
            g: summary.gravity()?,
        };
        let exit_length = summary.number("results.exit_cell_height_m")?;
        for (name, v) in [
            ("parameters.fluid.density", material.rho_w),
            ("parameters.fluid.viscosity", material.mu),
            ("parameters.dem.materials.0.density", material.rho_s),
            ("parameters.dem.gravity", material.g),
            ("results.exit_cell_height_m", exit_length),
        ] {
            if !(v.is_finite() && v > 0.0) {
                anyhow::bail!(
                    "{}: `{name}` = {v} must be finite and > 0",
                    summary.path().display()
                );
            }
        }
        Ok(SheetPileRun {
            curve,
            summary,
            material,
            exit_length,
        })
    }

    /// Level 0 (the 200 Pa baseline).
    pub fn base(&self) -> &HeadLevel {
        &self.curve.levels[0]
    }

    /// The exit gradient at which the run went quick: `results.quick_exit_gradient`, else
    /// that of the first quick row.
    pub fn quick_exit_gradient(&self) -> Result<Option<f64>> {
        let from_summary = self.summary.optional("results.quick_exit_gradient")?;
        Ok(from_summary.or_else(|| self.curve.first_quick().map(|l| l.exit_gradient)))
    }

    /// Whether the run went quick (`results.quick_condition` or a quick row).
    pub fn went_quick(&self) -> Result<bool> {
        Ok(self.summary.flag("results.quick_condition")? || self.curve.first_quick().is_some())
    }
}

/// Least-squares slope a of q = a i through the origin and the largest relative deviation
/// |q − a i|/(a i) with its index; `None` for fewer than two points or no slope.
pub fn fit_through_origin(i: &[f64], q: &[f64]) -> Option<(f64, f64, usize)> {
    if i.len() < 2 || i.len() != q.len() {
        return None;
    }
    let sii: f64 = i.iter().map(|v| v * v).sum();
    let siq: f64 = i.iter().zip(q).map(|(a, b)| a * b).sum();
    if !(sii > 0.0) {
        return None;
    }
    let a = siq / sii;
    let (dev, k) = i
        .iter()
        .zip(q)
        .enumerate()
        .map(|(k, (x, y))| ((y - a * x).abs() / (a * x).abs(), k))
        .fold((0.0, 0), |m, v| if v.0 > m.0 { v } else { m });
    Some((a, dev, k))
}

/// The flow net of `values` (`flow_net_nf`, `flow_net_nd`).
pub fn flow_net(values: &ReferenceValues) -> Result<FlowNet> {
    Ok(FlowNet {
        n_f: values.value("flow_net_nf")?.value,
        n_d: values.value("flow_net_nd")?.value,
    })
}

/// The verification of the run folder `dir` with the criteria of [`reference_values`].
pub fn verify_sheet_pile(dir: &Path) -> Result<Report> {
    verify_with(dir, &reference_values()?)
}

/// The verification of the run folder `dir` with the criteria and values of `values`.
pub fn verify_with(dir: &Path, values: &ReferenceValues) -> Result<Report> {
    let run = SheetPileRun::read(dir)?;
    let m = run.material;
    let net = flow_net(values)?;
    let base = *run.base();
    let mut report = Report::new(format!(
        "sheet_pile: exit gradient and discharge vs the flow net (SPEC 4.4), {} head level(s)",
        run.curve.levels.len()
    ));
    report.push(values.criterion("steady_base_level")?.check(
        format!(
            "level 0 (p_kb = {:.1} Pa) steady after {:.3e} s (1 = yes)",
            base.p_upstream, base.time_s
        ),
        1.0,
        if base.steady { 1.0 } else { 0.0 },
        "-",
    ));
    let printed_ie = values.value("exit_gradient")?.value;
    report.push(
        Check::info(
            format!(
                "exit gradient i_e at p_kb = {:.1} Pa vs the printed value (ratio {:.3})",
                base.p_upstream,
                base.exit_gradient / printed_ie
            ),
            printed_ie,
            base.exit_gradient,
            "-",
        )
        .with_note(values.criterion("exit_gradient")?.note.clone()),
    );
    let h_l = m.head(base.p_upstream);
    let k_mean = m.permeability(base.mean_porosity);
    let k_min = m.permeability(base.min_porosity);
    let q_net = net.discharge(k_mean, h_l);
    report.push(
        Check::info(
            format!(
                "discharge q vs flow net k h_L n_f/n_d (ratio {:.3}; k = {k_mean:.4e} m/s Kozeny-Carman at mean n = {:.4}, d = {:.3e} m; h_L = {h_l:.4e} m; n_f/n_d = {}/{})",
                base.flow_rate / q_net,
                base.mean_porosity,
                m.d,
                net.n_f,
                net.n_d
            ),
            q_net,
            base.flow_rate,
            "m3/s/m",
        )
        .with_note(values.criterion("flow_net_discharge")?.note.clone()),
    );
    for (key, what) in [
        ("flow_net_discharge_printed", "printed flow-net discharge"),
        (
            "dem_cfd_discharge_printed",
            "printed DEM-CFD discharge (Table 7.4)",
        ),
    ] {
        let v = values.value(key)?;
        report.push(
            Check::info(
                format!("discharge q vs the source's {what}"),
                v.value,
                base.flow_rate,
                "m3/s/m",
            )
            .with_note(v.source.clone()),
        );
    }
    // The bracket [q(n_min), q(n_mean)] of the discharge figure, for information.
    let q_lo = net.discharge(k_min, h_l);
    let q_hi = q_net;
    let (lo, hi) = (q_lo.min(q_hi), q_lo.max(q_hi));
    report.push(
        Check::info(
            format!(
                "discharge q vs the Darcy bracket [{lo:.4e}, {hi:.4e}] (n_min = {:.4}, n_mean = {:.4}; reference = mid-point; q/q_lo = {:.3}, q/q_hi = {:.3})",
                base.min_porosity,
                base.mean_porosity,
                base.flow_rate / lo,
                base.flow_rate / hi
            ),
            0.5 * (lo + hi),
            base.flow_rate,
            "m3/s/m",
        )
        .with_note(values.criterion("darcy_bracket")?.note.clone()),
    );
    same_mesh_checks(dir, &run, values, &mut report)?;
    for (key, own) in [
        ("results.darcy_flow_rate_mean_porosity_m2_s", q_hi),
        ("results.darcy_flow_rate_min_porosity_m2_s", q_lo),
    ] {
        if let Ok(v) = run.summary.number(key) {
            report.push(
                Check::info(format!("summary {key} vs this check's Darcy value"), own, v, "m3/s/m")
                    .with_note("the observer's own Darcy discharge; a difference means a different k or h_L definition"),
            );
        }
    }
    for (label, n) in [("mean", base.mean_porosity), ("min", base.min_porosity)] {
        report.push(
            Check::info(
                format!("critical gradient i_c (Eq. 7.13) at {label} n = {n:.4} vs level-0 i_e"),
                m.critical_gradient(n),
                base.exit_gradient,
                "-",
            )
            .with_note(
                "i_c = (rho_s/rho_w - 1)(1 - n); SPEC 4.4: 0.93 at 0.437, 1.06 at 0.359 (the \
                 nominal 1.0 of Ch. 7); for information",
            ),
        );
    }
    report.push(
        Check::info(
            "largest particle rise beside the pile, level 0",
            0.0,
            base.max_particle_rise,
            "m",
        )
        .with_note(
            "SPEC 4.4: the particles beside the pile move up only near quick; for information",
        ),
    );
    quick_checks(&run, values, &mut report)?;
    linearity_check(&run, values, &mut report)?;
    Ok(report)
}

/// The run at level 0 against the steady seepage solves on its own mesh ([`darcy`]).
fn same_mesh_checks(
    dir: &Path,
    run: &SheetPileRun,
    values: &ReferenceValues,
    report: &mut Report,
) -> Result<()> {
    let base = *run.base();
    let field = files::HeadField::read(&dir.join(files::field_file(0)))?;
    let model = darcy::RunModel::of_run(&run.summary, &field, run.material, base.p_upstream)?;
    let ergun = model.solve(darcy::Law::Ergun)?;
    let lin = model.solve(darcy::Law::Darcy)?;
    let (i, j) = model.exit_cell;
    let what = format!(
        "{} x {} cells, cell porosities of level 0, exit cell ({i}, {j}), p_kb = {:.1} Pa",
        model.seepage.nx, model.seepage.nz, base.p_upstream
    );
    report.push(values.criterion("same_mesh_discharge")?.check(
        format!(
            "discharge q vs the steady Ergun seepage solve on the run's mesh ({what}; {} Picard solves, max |u*| = {:.3e} m/s; ratio {:.4})",
            ergun.iterations,
            ergun.max_speed,
            base.flow_rate / ergun.discharge
        ),
        ergun.discharge,
        base.flow_rate,
        "m3/s/m",
    ));
    report.push(values.criterion("same_mesh_exit_gradient")?.check(
        format!(
            "exit gradient i_e vs the steady Ergun seepage solve on the run's mesh (ratio {:.4})",
            base.exit_gradient / ergun.exit_gradient
        ),
        ergun.exit_gradient,
        base.exit_gradient,
        "-",
    ));
    report.push(
        Check::info(
            format!(
                "discharge q vs the steady Darcy (Kozeny-Carman) solve on the run's mesh (ratio {:.4}; Ergun/Darcy {:.4})",
                base.flow_rate / lin.discharge,
                ergun.discharge / lin.discharge
            ),
            lin.discharge,
            base.flow_rate,
            "m3/s/m",
        )
        .with_note("linear Darcy, the viscous term of Ergun alone: the run's drag has the inertial term too (the Ergun solve above), so the run lies below it"),
    );
    report.push(
        Check::info(
            format!(
                "exit gradient i_e vs the steady Darcy (Kozeny-Carman) solve on the run's mesh (ratio {:.4}; Ergun/Darcy {:.4})",
                base.exit_gradient / lin.exit_gradient,
                ergun.exit_gradient / lin.exit_gradient
            ),
            lin.exit_gradient,
            base.exit_gradient,
            "-",
        )
        .with_note("linear Darcy, for information (see the discharge row)"),
    );
    Ok(())
}

fn quick_checks(run: &SheetPileRun, values: &ReferenceValues, report: &mut Report) -> Result<()> {
    let quick = run.went_quick()?;
    let i_quick = run.quick_exit_gradient()?;
    match (quick, i_quick) {
        (true, Some(i)) => {
            report.push(values.criterion("quick_exit_gradient")?.check(
                "exit gradient at which the run went quick",
                values.value("quick_exit_gradient")?.value,
                i,
                "-",
            ));
        }
        (true, None) => {
            report.push(
                Check::new(
                    "exit gradient at which the run went quick",
                    values.value("quick_exit_gradient")?.value,
                    f64::NAN,
                    super::report::Tolerance::Absolute(
                        values.criterion("quick_exit_gradient")?.tolerance,
                    ),
                    "-",
                )
                .with_note("quick_condition is true but no quick exit gradient was written"),
            );
        }
        (false, _) => {
            let last = run.curve.levels.last().context("no levels")?;
            report.push(
                Check::info(
                    "quick not reached: largest exit gradient held",
                    values.value("quick_exit_gradient")?.value,
                    last.exit_gradient,
                    "-",
                )
                .with_note("the quick band is checked only when a level went quick"),
            );
        }
    }
    let last = run.curve.levels.last().context("no levels")?;
    report.push(
        Check::info(
            format!(
                "largest particle rise beside the pile, last level (p_kb = {:.1} Pa)",
                last.p_upstream
            ),
            0.0,
            last.max_particle_rise,
            "m",
        )
        .with_note("SPEC 4.4: at i_e = 1.2 the particles beside the pile rise above the surface"),
    );
    Ok(())
}

fn linearity_check(
    run: &SheetPileRun,
    values: &ReferenceValues,
    report: &mut Report,
) -> Result<()> {
    let i_max = values.value("linear_regime_max_gradient")?.value;
    let rows: Vec<&HeadLevel> = run
        .curve
        .levels
        .iter()
        // Steady levels only: a level still heaving at its maximum time is past Darcy.
        .filter(|l| l.exit_gradient < i_max && l.steady && !l.quick)
        .collect();
    let i: Vec<f64> = rows.iter().map(|l| l.exit_gradient).collect();
    let q: Vec<f64> = rows.iter().map(|l| l.flow_rate).collect();
    match fit_through_origin(&i, &q) {
        Some((a, _, k)) => {
            report.push(values.criterion("linearity")?.check(
                format!(
                    "q vs i_e below i_e = {i_max}: worst of {} rows (i_e = {:.3}) vs the line q = {a:.4e} i_e through the origin",
                    rows.len(),
                    i[k]
                ),
                a * i[k],
                q[k],
                "m3/s/m",
            ));
        }
        None => {
            report.push(
                Check::info(
                    format!(
                        "q vs i_e linearity below i_e = {i_max}: {} row(s), not checked",
                        rows.len()
                    ),
                    f64::NAN,
                    f64::NAN,
                    "m3/s/m",
                )
                .with_note("checked only with at least two levels below the linear-regime limit"),
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_through_the_origin_is_recovered_and_a_kink_is_seen() {
        let i = [0.2, 0.48, 0.8];
        let q: Vec<f64> = i.iter().map(|v| 3.0e-4 * v).collect();
        let (a, dev, _) = fit_through_origin(&i, &q).unwrap();
        assert!((a - 3.0e-4).abs() < 1e-15 && dev < 1e-12);
        let q2 = [0.2 * 3.0e-4, 0.48 * 3.0e-4, 0.8 * 4.5e-4];
        let (_, dev, k) = fit_through_origin(&i, &q2).unwrap();
        assert!(dev > 0.1, "{dev} at {k}");
        assert!(fit_through_origin(&i[..1], &q[..1]).is_none());
    }
}
