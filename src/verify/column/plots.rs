//! Plots of the 1D column runs against their analytical references (PNG, via
//! `output::plot`).

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::consolidation::{ConsolidationAnalysis, ConsolidationReference, MAX_PROFILE_GAP_TV};
use super::run_files::RunFiles;
use super::seepage::{SeepageAnalysis, SeepageReference};
use crate::case::LoadedCase;
use crate::output::plot::SeriesStyle;
use crate::verify::plot_lines::{plot_lines, PlotLine};
use crate::verify::soil;

/// Write the seepage plots of `run_dir` into `out` with file-name prefix `prefix`: pressure
/// profiles at the times of [`SeepageReference::times`] vs the transient, uplift vs time and p_bottom vs time. Returns
/// the written files.
pub fn plot_seepage(
    run_dir: &Path,
    case: &LoadedCase,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>> {
    let run = RunFiles::read(run_dir)?;
    let a = SeepageAnalysis::new(case, &run)?;
    let times = SeepageReference::load()?.times();
    let h = a.model.height();
    let mut files = Vec::new();
    let u = a.u_star;
    // Profiles: x = p, y = z.
    let mut lines: Vec<PlotLine> = Vec::new();
    for pr in &run.profiles {
        if !times.iter().any(|t| (t - pr.t).abs() <= 1e-9 * t.max(1e-3)) {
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

/// Write the consolidation plots of `run_dir` into `out` with prefix `prefix`: p/P0 profiles
/// at the time factors of [`ConsolidationReference::time_factors`] vs Terzaghi, the build-up profiles up to t0, settlement vs time
/// with S_c·U_z and p_bottom vs time with Terzaghi. Returns the written files.
pub fn plot_consolidation(
    run_dir: &Path,
    case: &LoadedCase,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>> {
    let run = RunFiles::read(run_dir)?;
    let a = ConsolidationAnalysis::new(case, &run)?;
    let time_factors = ConsolidationReference::load()?.time_factors();
    let listed = time_factors
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let h = a.model.height();
    let gap = MAX_PROFILE_GAP_TV * h * h / a.c_v;
    let mut files = Vec::new();
    let mut lines: Vec<PlotLine> = Vec::new();
    for &tv in &time_factors {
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
        &format!("consolidation: p/P0 at T_v = {listed} (t0 = {:.4} s)", a.t0),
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
    let (st, ss) = run.settlement_series();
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
            format!("U_z at T_v = {listed}"),
            time_factors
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
