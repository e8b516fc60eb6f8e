//! Upward seepage (SPEC §4.3(a)): the analytical column of a run (Ergun, chain uplift, the
//! seepage transient, the quick condition) and the verification of a run folder against it.

use std::path::Path;

use anyhow::{bail, Context, Result};

use super::model::{ColumnModel, Params};
use super::run_files::{interpolate, RunFiles};
use crate::case::LoadedCase;
use crate::verify::reference_files::{ReferenceTable, ReferenceValues};
use crate::verify::report::{Check, Report, Tolerance};
use crate::verify::soil;

/// The reference case of this verification (`reference/upward_seepage/`).
pub const CASE: &str = "upward_seepage";

/// One steady-state entry of Table 6.2 (`reference.csv`): a quantity at one u*.
#[derive(Debug, Clone, PartialEq)]
pub struct TableEntry {
    /// Superficial velocity u* [m/s].
    pub u_star: f64,
    /// The analytical column [SI: m or Pa].
    pub analytical: f64,
    /// The YADE–OpenFOAM column [SI].
    pub yade_openfoam: f64,
    /// Relative acceptance tolerance against `analytical`, if the entry is a check.
    pub tolerance: Option<f64>,
    /// Why (or why not).
    pub note: String,
}

/// One time of the SPEC §4.3(a) transient table (at the printed C_v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientEntry {
    /// Time from the inlet opening [s].
    pub t: f64,
    /// s/s_∞.
    pub uplift_fraction: f64,
    /// p_bottom/Δp.
    pub bottom_fraction: f64,
}

/// The reference data of upward seepage: Table 6.2, the transient table and the acceptance
/// criteria of the checks, from `reference/upward_seepage/` (its README names the sources).
#[derive(Debug, Clone)]
pub struct SeepageReference {
    /// Table 6.2 uplift of the top sphere [m].
    pub uplift: Vec<TableEntry>,
    /// Table 6.2 bottom excess pressure [Pa].
    pub p_bottom: Vec<TableEntry>,
    /// The transient fractions at the output times, in time order.
    pub transient: Vec<TransientEntry>,
    /// The C_v the transient table is computed with [m²/s].
    pub c_v_table: f64,
    /// `reference.toml`: acceptance criteria.
    pub values: ReferenceValues,
}

impl SeepageReference {
    /// Read `reference/upward_seepage/`.
    pub fn load() -> Result<Self> {
        let table = ReferenceTable::load(CASE)?;
        let entries = |quantity: &str, scale: f64| -> Result<Vec<TableEntry>> {
            table
                .rows_where("quantity", quantity)
                .map(|r| {
                    Ok(TableEntry {
                        u_star: r.number("u_star_m_s")?,
                        analytical: r.number("analytical")? * scale,
                        yade_openfoam: r.number("yade_openfoam")? * scale,
                        tolerance: r.optional("tolerance")?,
                        note: r.text("note")?.to_string(),
                    })
                })
                .collect()
        };
        let fraction = |quantity: &str| -> Result<Vec<(f64, f64)>> {
            table
                .rows_where("quantity", quantity)
                .map(|r| Ok((r.number("t_s")?, r.number("analytical")?)))
                .collect()
        };
        let (s, p) = (fraction("s_over_s_inf")?, fraction("p_bottom_over_dp")?);
        let mut transient = Vec::with_capacity(s.len());
        for &(t, uplift_fraction) in &s {
            let Some(&(_, bottom_fraction)) = p.iter().find(|(tp, _)| *tp == t) else {
                bail!(
                    "{}: s_over_s_inf at t = {t} s has no p_bottom_over_dp",
                    table.path().display()
                );
            };
            transient.push(TransientEntry {
                t,
                uplift_fraction,
                bottom_fraction,
            });
        }
        transient.sort_by(|a, b| a.t.total_cmp(&b.t));
        let values = ReferenceValues::load(CASE)?;
        Ok(SeepageReference {
            uplift: entries("uplift_mm", 1e-3)?,
            p_bottom: entries("p_bottom_pa", 1.0)?,
            transient,
            c_v_table: values.value("c_v")?.value,
            values,
        })
    }

    /// The output times of the transient table [s] (also the profile times of the runs).
    pub fn times(&self) -> Vec<f64> {
        self.transient.iter().map(|e| e.t).collect()
    }

    /// The superficial velocities of Table 6.2 [m/s], in file order.
    pub fn velocities(&self) -> Vec<f64> {
        self.p_bottom.iter().map(|e| e.u_star).collect()
    }

    /// The entries of `u_star` in (uplift, p_bottom), if Table 6.2 has it.
    pub fn at(&self, u_star: f64) -> Option<(&TableEntry, &TableEntry)> {
        let same = |e: &&TableEntry| (e.u_star - u_star).abs() <= 1e-9 * u_star.abs();
        Some((
            self.uplift.iter().find(same)?,
            self.p_bottom.iter().find(same)?,
        ))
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
    let reference = SeepageReference::load()?;
    let criterion = |key: &str| reference.values.criterion(key);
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
        let table = match reference.at(a.u_star) {
            Some((_, p)) => format!(
                "; Table 6.2 YADE-OpenFOAM: {} Pa (analytical {})",
                p.yade_openfoam, p.analytical
            ),
            None => String::new(),
        };
        report.push(
            Check::info(
                "bottom excess pressure at the end vs buoyant weight per area",
                a.dp_quick,
                pb,
                "Pa",
            )
            .with_note(format!("no steady state above critical{table}")),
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
    let steady = criterion("steady_state")?;
    report.push(
        Check::new(
            "T_v at the end of the run",
            steady_time_factor(steady.tolerance),
            tv_end,
            Tolerance::AtLeast,
            "-",
        )
        .with_note(steady.note.clone()),
    );
    let pb = run.result("bottom_excess_pressure_pa")?;
    let s = run.result("surface_displacement_m")?;
    if let Some((uplift, p_bottom)) = reference.at(a.u_star) {
        for (entry, what, computed, unit) in [
            (p_bottom, "bottom excess pressure", pb, "Pa"),
            (uplift, "surface displacement", s, "m"),
        ] {
            let quantity = format!("{what} vs Table 6.2 analytical");
            report.push(
                match entry.tolerance {
                    Some(tol) => Check::relative(quantity, entry.analytical, computed, tol, unit),
                    None => Check::info(quantity, entry.analytical, computed, unit),
                }
                .with_note(entry.note.clone()),
            );
        }
    }
    report.push(criterion("ergun_bottom_pressure")?.check(
        format!(
            "bottom excess pressure vs Ergun dp (n = {:.4}, H = {:.5} m)",
            a.model.soil.porosity, h
        ),
        a.dp_ergun,
        pb,
        "Pa",
    ));
    report.push(criterion("chain_uplift")?.check(
        "surface displacement vs chain uplift (N+1) A dp_Ergun / (2 k)",
        a.uplift_chain,
        s,
        "m",
    ));
    let s_self = soil::chain_uplift(
        a.model.soil.n_particles,
        a.model.soil.area,
        pb,
        a.model.soil.k_n,
    );
    report.push(criterion("chain_uplift_self_consistency")?.check(
        "surface displacement vs (N+1) A p_bottom(run) / (2 k)",
        s_self,
        s,
        "m",
    ));
    // Transient, normalised by the run's own final values so that only the shape is compared.
    let c_v_table = reference.c_v_table;
    for e in &reference.transient {
        let t = e.t;
        if t > a.t_end * (1.0 + 1e-6) {
            continue;
        }
        let tv = a.time_factor(t);
        let sr = interpolate(&run.series.t, &run.series.displacement, t).unwrap_or(f64::NAN) / s;
        let pr = interpolate(&run.series.t, &run.series.p_bottom, t).unwrap_or(f64::NAN) / pb;
        report.push(
            Check::info(
                format!("s/s_inf at t = {t} s (T_v = {tv:.3})"),
                soil::seepage_uplift_fraction(tv),
                sr,
                "-",
            )
            .with_note(format!(
                "SPEC 4.3(a) transient at the run's C_v = {:.4} m2/s; SPEC table (C_v = \
                 {c_v_table}): {}. Informational: the DEM chain has inertia and dashpots the \
                 continuum theory lacks (SPEC 4.3c)",
                a.c_v, e.uplift_fraction
            )),
        );
        report.push(
            Check::info(
                format!("p_bottom/dp at t = {t} s (T_v = {tv:.3})"),
                soil::seepage_bottom_fraction(tv),
                pr,
                "-",
            )
            .with_note(format!(
                "as above; SPEC table (C_v = {c_v_table}): {}",
                e.bottom_fraction
            )),
        );
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::verify::column::plots::plot_seepage;
    use crate::verify::column::synthetic::{case, failed, seepage_run};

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

    #[test]
    fn steady_state_is_set_by_the_slower_uplift_fraction() {
        // Steady state: the uplift fraction is the slower one (32/π³ e^{−π²T/4} = 1e-3).
        let tv = steady_time_factor(1e-3);
        let expect = (32.0 / PI.powi(3) / 1e-3).ln() * 4.0 / (PI * PI);
        assert!((tv - expect).abs() < 1e-3, "{tv} vs {expect}");
    }
}
