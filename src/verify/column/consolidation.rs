//! Consolidation (SPEC §4.3(b)): the Terzaghi column of a run, its build-up markers and the
//! late-time decay fit, and the verification of a run folder against them.

use std::path::Path;

use anyhow::{bail, Result};
use serde_json::Value;

use super::model::{ColumnModel, Params};
use super::run_files::{interpolate, Profile, RunFiles, TimeSeries};
use crate::case::LoadedCase;
use crate::verify::reference_files::{ReferenceTable, ReferenceValues};
use crate::verify::report::{Check, Report, Tolerance};
use crate::verify::soil;

/// The reference case of this verification (`reference/consolidation/`).
pub const CASE: &str = "consolidation";

/// One time of the source's consolidation table (`reference.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerzaghiEntry {
    /// Time from the loading [s].
    pub t: f64,
    /// T_v = C_v (t − t0)/H² with the printed C_v and build-up time.
    pub tv: f64,
    /// The printed degree of consolidation U_z.
    pub uz_printed: f64,
}

/// The reference data of consolidation: the source's table (SPEC §4.3(b)), its build-up time
/// and the acceptance criteria of the checks, from `reference/consolidation/` (its README
/// names the sources).
#[derive(Debug, Clone)]
pub struct ConsolidationReference {
    /// The rows of the table, in file order; the first has T_v = 0.
    pub rows: Vec<TerzaghiEntry>,
    /// The source's build-up time, the T_v origin of its table (the time of its T_v = 0
    /// row) [s].
    pub buildup_time: f64,
    /// The printed C_v [m²/s].
    pub c_v_printed: f64,
    /// `reference.toml`: acceptance criteria.
    pub values: ReferenceValues,
}

impl ConsolidationReference {
    /// Read `reference/consolidation/`.
    pub fn load() -> Result<Self> {
        let table = ReferenceTable::load(CASE)?;
        let rows: Vec<TerzaghiEntry> = table
            .rows()
            .map(|r| {
                Ok(TerzaghiEntry {
                    t: r.number("t_s")?,
                    tv: r.number("Tv")?,
                    uz_printed: r.number("Uz_printed")?,
                })
            })
            .collect::<Result<_>>()?;
        let Some(origin) = rows.iter().find(|r| r.tv == 0.0) else {
            bail!("{}: no row with Tv = 0", table.path().display());
        };
        let values = ReferenceValues::load(CASE)?;
        Ok(ConsolidationReference {
            buildup_time: origin.t,
            c_v_printed: values.value("c_v")?.value,
            rows,
            values,
        })
    }

    /// The compared time factors (the rows after the origin).
    pub fn time_factors(&self) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.tv)
            .filter(|tv| *tv > 0.0)
            .collect()
    }
}

/// Largest gap in T_v between the two profiles a profile is interpolated from. The excess
/// pressure varies on the scale ΔT_v ~ 1, so linear interpolation over ΔT_v = 0.02 errs by
/// about ΔT_v²/8·|∂²p/∂T_v²| < 1e-4·P0, far below the 0.05·P0 tolerance.
pub const MAX_PROFILE_GAP_TV: f64 = 0.02;

/// The analytical consolidation column of a run (SPEC §4.3(b)).
///
/// **Time origin.** The coupled run needs a finite time to build the excess pressure up (the
/// load travels down the damped chain before the drag hands it to the fluid), so the classical
/// T_v = 0 is aligned with the end of the build-up, as the source did (SPEC §4.3(b): "the
/// computed excess pressure takes ≈ 0.0055 s to build up"; T_v = C_v (t − t0)/H²). The same
/// procedure is applied to this run: t0 is the run's own build-up time, the instant the bottom
/// excess pressure peaks (Terzaghi's p at the impermeable base is largest at T_v = 0 and only
/// decreases after). The source's number ([`ConsolidationReference::buildup_time`], 0.0055 s)
/// depends on its damping and time step; the checks with it as origin are reported for
/// information. **Normalisation.** P0 is the applied surcharge `surcharge.pressure`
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
    /// Time origin of T_v: the run's build-up time (peak of the bottom excess pressure) [s].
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
    let reference = ConsolidationReference::load()?;
    let criterion = |key: &str| reference.values.criterion(key);
    let t0_source = reference.buildup_time;
    let time_factors = reference.time_factors();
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
            t0_source,
            a.t0,
            "s",
        )
        .with_note(format!(
            "the T_v origin of this run; reference: the source's {t0_source} s (SPEC 4.3b)"
        )),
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
            reference.c_v_printed,
            a.c_v,
            "m2/s",
        )
        .with_note(format!(
            "reference: the printed {} m2/s at n = 0.471; the run's own n is used",
            reference.c_v_printed
        )),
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
    let tv_max = time_factors.iter().copied().fold(0.0, f64::max);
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
    let (st, ss) = run.settlement_series();
    let printed: Vec<String> = reference
        .rows
        .iter()
        .filter(|r| r.tv > 0.0)
        .map(|r| r.uz_printed.to_string())
        .collect();
    let gap = MAX_PROFILE_GAP_TV * h * h / a.c_v;
    for &tv in &time_factors {
        let t = a.time_of(tv);
        let uz = soil::terzaghi_degree(tv);
        let pr = run.profile_at(t, gap);
        let rms = pr.as_ref().map(|p| a.rms_error(p)).unwrap_or(f64::NAN);
        report.push(criterion("terzaghi_profile_rms")?.check(
            format!("RMS (p - p_Terzaghi)/P0 at T_v = {tv} (t = {t:.5} s)"),
            0.0,
            rms,
            "-",
        ));
        let us = interpolate(&st, &ss, t).unwrap_or(f64::NAN) / a.s_c;
        let c = criterion("degree_from_settlement")?;
        report.push(
            c.check(
                format!("U_z from the settlement at T_v = {tv}"),
                uz,
                us,
                "-",
            )
            .with_note(format!(
                "{}; printed U_z {} (SPEC 4.3b)",
                c.note,
                printed.join("/")
            )),
        );
        let up = pr
            .as_ref()
            .map(|p| a.degree_from_pressure(p))
            .unwrap_or(f64::NAN);
        report.push(criterion("degree_from_pressure")?.check(
            format!("U_z from the mean pressure at T_v = {tv}"),
            uz,
            up,
            "-",
        ));
    }
    let s_end = run
        .result("final_settlement_m")
        .ok()
        .or_else(|| ss.last().copied())
        .unwrap_or(f64::NAN);
    // The tolerance is a fraction of S_c.
    let c = criterion("final_settlement")?;
    report.push(
        Check::absolute(
            format!("settlement at the end (T_v = {tv_end:.3}) vs S_c U_z"),
            a.settlement(a.t_end),
            s_end,
            c.tolerance * a.s_c,
            "m",
        )
        .with_note(c.note.clone()),
    );
    // The source's build-up time as origin, for comparison.
    let own = ConsolidationAnalysis {
        t0: t0_source,
        ..a.clone()
    };
    for &tv in &time_factors {
        let t = own.time_of(tv);
        let us = interpolate(&st, &ss, t).unwrap_or(f64::NAN) / a.s_c;
        let up = run
            .profile_at(t, gap)
            .map(|p| own.degree_from_pressure(&p))
            .unwrap_or(f64::NAN);
        report.push(
            Check::info(
                format!("U_z from the settlement at T_v = {tv}, t0 = {t0_source} s"),
                soil::terzaghi_degree(tv),
                us,
                "-",
            )
            .with_note("with the source's build-up time as the T_v origin instead of the run's"),
        );
        report.push(
            Check::info(
                format!("U_z from the mean pressure at T_v = {tv}, t0 = {t0_source} s"),
                soil::terzaghi_degree(tv),
                up,
                "-",
            )
            .with_note("as above"),
        );
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::column::plots::plot_consolidation;
    use crate::verify::column::synthetic::{buildup_time, case, consolidation_run, failed};

    #[test]
    fn consolidation_from_terzaghi_passes() {
        let dir = consolidation_run(1.0, 1.0, 0.05);
        let t_b = buildup_time();
        let r = verify_consolidation(dir.path(), &case()).unwrap();
        println!("{r}");
        assert!(r.all_passed(), "{r}");
        let a = ConsolidationAnalysis::new(&case(), &RunFiles::read(dir.path()).unwrap()).unwrap();
        assert_eq!(a.t0, a.buildup.bottom_peak.0);
        // The synthetic build-up ends at t_b with a uniform P0: both markers find it (p(ζ = H)
        // stays at P0, to rounding, on the plateau T_v < ~0.02 after t_b).
        let (tm, pm) = a.buildup.mean_peak;
        assert!(
            (tm - t_b).abs() < 1e-12 && (pm - 200.0).abs() < 1e-9,
            "{tm} {pm}"
        );
        let (tb, pb) = a.buildup.bottom_peak;
        assert!(
            (pb - 200.0).abs() < 1e-6 && tb >= t_b - 1e-12 && tb <= a.time_of(0.02),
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
        // The synthetic run is Terzaghi from t_b: the fit recovers C_v and t_b (the second mode,
        // e^{-2π²T_v}/3 < 1e-3 of the first at T_v = 0.3, is the only error).
        assert!((cv / a.c_v - 1.0).abs() < 2e-3, "{cv} vs {}", a.c_v);
        assert!((t0 - t_b).abs() < 1e-4, "{t0}");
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
}
