//! `yadefoam verify sinkhole_3d` and `verify sinkhole_2d` (SPEC §4.6): ensembles of trials
//! run as sweeps (each trial a child `yadefoam run` of the reference case, every core
//! busy), their outcomes against the source's clear-cut sizes, and — with `--full` — the
//! logistic fit's d_95 (3D, per funnel angle) and median (2D) against the source's.
//!
//! The short version (CI) runs only the clear-cut sizes, two seeds each; a fit needs the
//! transition, so the full version runs the grid of README "Sinkhole ensembles" (9 values ×
//! 6 seeds per angle, about a minute each on two cores). The reference values and the
//! acceptance windows live in `reference/<case>/reference.toml`.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use super::cases::Ctx;
use super::reference_files::ReferenceValues;
use super::report::{Check, Report};
use crate::sweep::{run_sweep, Param, RunRecord, SweepOptions};

pub const CASE_3D: &str = "sinkhole_3d";
pub const CASE_2D: &str = "sinkhole_2d";
/// The swept key of the 3D funnel: d_m [m] (= d_m/d_throat, d_throat = 1 m).
pub const D_M: &str = "dem.particles.random.0.diameter.uniform_ratio.mean";
/// The swept key of the 2D hopper: r_min [m] (= r_min/R, R = 1 m).
pub const R_MIN: &str = "dem.particles.random.0.radius.gaussian_ratio.min";
/// The funnel angles of the source [deg].
pub const ANGLES: [u32; 3] = [30, 45, 70];

/// One ensemble: its runs and the fit of `summary.json`.
struct Ensemble {
    records: Vec<RunRecord>,
    fit: Value,
}

impl Ensemble {
    /// Fraction of the completed runs at `value` that were stable, and their number.
    fn stable_fraction(&self, value: f64) -> (f64, usize) {
        let at: Vec<bool> = self
            .records
            .iter()
            .filter(|r| (r.run.value - value).abs() <= 1e-9 * value.abs().max(1.0))
            .filter_map(|r| r.outcome)
            .collect();
        let ones = at.iter().filter(|&&s| s).count();
        (ones as f64 / at.len().max(1) as f64, at.len())
    }

    /// `fit.<which>.x` (x50, x95), NaN without a finite fit.
    fn x(&self, which: &str) -> f64 {
        self.fit[which]["x"].as_f64().unwrap_or(f64::NAN)
    }

    fn se(&self, which: &str) -> f64 {
        self.fit[which]["standard_error"]
            .as_f64()
            .unwrap_or(f64::NAN)
    }
}

/// Run the sweep of `case` over `param` with `repeats` seeds into `out`.
fn ensemble(
    ctx: &Ctx,
    case: &str,
    param: &str,
    repeats: usize,
    sets: Vec<String>,
    (symbol, over): (&str, &str),
    out: &Path,
) -> Result<Ensemble> {
    let options = SweepOptions {
        case: crate::reference::case_dir(case)?.join("case.toml"),
        param: Param::parse(param).map_err(anyhow::Error::msg)?,
        repeats,
        seed_key: Some("dem.particles.random.0.seed".into()),
        jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
        out: out.to_path_buf(),
        sets: ctx.with(sets),
        dem: "native".into(),
        cfd: "native".into(),
        fit: Some("stable".into()),
        fit_as: Some(symbol.into()),
        fit_over: Some(crate::sweep::FitOver::parse(over).map_err(anyhow::Error::msg)?),
        search: None,
    };
    let records = run_sweep(&options).map_err(anyhow::Error::msg)?;
    let not_done: Vec<String> = records
        .iter()
        .filter(|r| r.status != "completed")
        .map(|r| format!("run {} ({})", r.run.index, r.status))
        .collect();
    if !not_done.is_empty() {
        anyhow::bail!(
            "{}: {} of {} trials did not complete: {} (logs in {}/runs)",
            case,
            not_done.len(),
            records.len(),
            not_done.join(", "),
            out.display()
        );
    }
    let path = out.join("summary.json");
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{}: invalid", path.display()))?;
    Ok(Ensemble {
        records,
        fit: summary["fit"].clone(),
    })
}

/// The clear-cut checks: every trial at `small` drained, every one at `large` arched.
fn clear_cut(
    report: &mut Report,
    refs: &ReferenceValues,
    e: &Ensemble,
    label: &str,
    (small, large): (f64, f64),
) -> Result<()> {
    let (f, n) = e.stable_fraction(small);
    report.push(refs.criterion("always_unstable")?.check(
        format!("{label}: stable fraction at {small} ({n} trials)"),
        0.0,
        f,
        "-",
    ));
    let (f, n) = e.stable_fraction(large);
    report.push(refs.criterion("always_stable")?.check(
        format!("{label}: stable fraction at {large} ({n} trials)"),
        1.0,
        f,
        "-",
    ));
    Ok(())
}

/// `verify sinkhole_3d`.
pub fn verify_3d(ctx: &Ctx) -> Result<Vec<Report>> {
    let refs = ReferenceValues::load(CASE_3D)?;
    let mut report = Report::new("sinkhole_3d: rock fill through the 8-plate funnel");
    for angle in ANGLES {
        let label = format!("{angle}° funnel");
        let out = ctx.out.join(format!("funnel_{angle}"));
        let sets = vec![format!("dem.walls.0.angle_deg={angle}")];
        let (param, repeats) = if ctx.full {
            (format!("{D_M}=0.2:0.6:0.05"), 6)
        } else {
            (format!("{D_M}=0.2:0.6:0.4"), 2)
        };
        let e = ensemble(
            ctx,
            CASE_3D,
            &param,
            repeats,
            sets,
            ("d", "throat=1.0"),
            &out,
        )?;
        clear_cut(&mut report, &refs, &e, &label, (0.2, 0.6))?;
        if ctx.full {
            let source = refs.value(&format!("d95_{angle}"))?.value;
            let window = refs.criterion("d95_window")?;
            report.push(window.check(
                format!("{label}: d95/d_throat (± {:.3})", e.se("x95")),
                refs.value("d95_window_centre")?.value,
                e.x("x95"),
                "-",
            ));
            report.push(
                Check::info(
                    format!("{label}: d95/d_throat against the source"),
                    source,
                    e.x("x95"),
                    "-",
                )
                .with_note(refs.value(&format!("d95_{angle}"))?.source.clone()),
            );
            let d50 = refs.value("d50_70")?;
            report.push(
                Check::info(
                    format!("{label}: d50/d_throat (± {:.3})", e.se("x50")),
                    d50.value,
                    e.x("x50"),
                    "-",
                )
                .with_note(d50.source.clone()),
            );
        }
    }
    Ok(vec![report])
}

/// `verify sinkhole_2d`.
pub fn verify_2d(ctx: &Ctx) -> Result<Vec<Report>> {
    let refs = ReferenceValues::load(CASE_2D)?;
    let mut report = Report::new("sinkhole_2d: disks over the hopper throat, R = 1 m");
    let (param, repeats) = if ctx.full {
        (format!("{R_MIN}=0.15:0.6:0.05"), 6)
    } else {
        (format!("{R_MIN}=0.15:0.6:0.45"), 2)
    };
    let e = ensemble(
        ctx,
        CASE_2D,
        &param,
        repeats,
        Vec::new(),
        ("r_min", "R=1.0"),
        &ctx.out.join("hopper"),
    )?;
    clear_cut(&mut report, &refs, &e, "hopper R = 1 m", (0.15, 0.6))?;
    if ctx.full {
        let median = refs.value("median_r_min_over_r")?;
        report.push(refs.criterion("median")?.check(
            format!("median r_min/R (± {:.3})", e.se("x50")),
            median.value,
            e.x("x50"),
            "-",
        ));
    }
    Ok(vec![report])
}
