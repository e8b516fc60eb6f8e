//! `yadefoam verify chromatography_column` (SPEC §4.5): the column with smooth walls
//! (`case.toml`) and with rough walls (`rough_walls.toml`), native/native.
//!
//! `--full` runs the two full columns (6480 spheres, up to 60,000 DEM steps of inflow, a
//! minute or two each) and checks the steady bottom pressure against the Ergun drop of the
//! final bed and against the source's 5.46e6 Pa, the shortening against the source's 1/12,
//! the wall layer against the 1-6 d window and Johnson & Jackson's 2.3-3.0 d, and that the
//! rough walls bend the bands more. The short version (CI) runs the column of the full
//! width and a quarter of its height ([`MIDDLE`], 1400 spheres, seconds) and checks only
//! what does not depend on the column's length: that the bed becomes steady, and that the
//! rough walls bend the bands more. The reference values and tolerances live in
//! `reference/chromatography_column/reference.toml`.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use super::cases::Ctx;
use super::reference_files::ReferenceValues;
use super::report::{Check, Report, Tolerance};
use crate::case::Case;

pub const CASE: &str = "chromatography_column";

/// The column of the full width and a quarter of its height: 1400 spheres in 25 × 60 mm
/// on 10 × 3 cells, 0.5 ms of settling and at most 12 ms of inflow.
pub const MIDDLE: &[&str] = &[
    "dem.particles.random.0.count=1400",
    "dem.particles.random.0.region.vertices=[[0.0,0.0],[0.025,0.0],[0.025,0.06],[0.0,0.06]]",
    "dem.walls.3.point=[0.0,0.0,0.06]",
    "mesh.lengths=[0.025,0.001,0.06]",
    "mesh.cells=[10,1,3]",
    "settle.max_time=0.0005",
    "run.duration=0.012",
    "observe.packing.min_time=0.002",
    "observe.packing.steady_window=0.0005",
];

/// The rough walls' rows of spheres for [`MIDDLE`]'s height.
pub const MIDDLE_ROUGH: &[&str] = &[
    "dem.walls.0.along=[0.0,0.0,0.059]",
    "dem.walls.1.along=[0.0,0.0,0.059]",
];

fn results(dir: &Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let s: Value = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{}: invalid", path.display()))?;
    Ok(s["results"].clone())
}

fn num(r: &Value, key: &str) -> Result<f64> {
    r[key]
        .as_f64()
        .with_context(|| format!("results.{key} missing"))
}

fn run(file: &str, sets: Vec<String>, dir: &Path) -> Result<Value> {
    let path = crate::reference::case_dir(CASE)?.join(file);
    let case = Case::load(&path, &sets).map_err(anyhow::Error::msg)?;
    crate::orchestrator::run::run_native(&case, dir)?;
    results(dir)
}

/// The report of the smooth and rough columns (run into `ctx.out`).
pub fn verify(ctx: &Ctx) -> Result<Vec<Report>> {
    let refs = ReferenceValues::load(CASE)?;
    let strs = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let (smooth_sets, rough_sets) = if ctx.full {
        (Vec::new(), Vec::new())
    } else {
        let mut rough = strs(MIDDLE);
        rough.extend(strs(MIDDLE_ROUGH));
        (strs(MIDDLE), rough)
    };
    let smooth = run("case.toml", ctx.with(smooth_sets), &ctx.out.join("smooth"))?;
    let rough = run(
        "rough_walls.toml",
        ctx.with(rough_sets),
        &ctx.out.join("rough"),
    )?;
    let mut report = Report::new(if ctx.full {
        "chromatography column (full: 6480 spheres)"
    } else {
        "chromatography column (short: 1400 spheres, 25 x 60 mm)"
    });
    for (label, r) in [("smooth", &smooth), ("rough", &rough)] {
        let steady = if r["steady"].as_bool() == Some(true) {
            1.0
        } else {
            0.0
        };
        report.push(
            Check::new(
                format!("{label} walls: steady (bottom pressure and particles at rest)"),
                1.0,
                steady,
                Tolerance::AtLeast,
                "-",
            )
            .with_note("the run stage ends steady before run.duration".to_string()),
        );
    }
    if ctx.full {
        for (label, r) in [("smooth", &smooth), ("rough", &rough)] {
            let p = num(r, "bottom_pressure_pa")?;
            report.push(refs.criterion("ergun_final_bed")?.check(
                format!("{label} walls: bottom pressure vs Ergun of the final bed"),
                num(r, "ergun_pressure_drop_pa")?,
                p,
                "Pa",
            ));
            report.push(refs.criterion("source_bottom_pressure")?.check(
                format!("{label} walls: bottom pressure vs the source's"),
                refs.value("bottom_pressure")?.value,
                p,
                "Pa",
            ));
            report.push(refs.criterion("shortening")?.check(
                format!("{label} walls: bed shortening vs the source's 1/12"),
                refs.value("shortening")?.value,
                num(r, "bed_shortening_fraction")?,
                "-",
            ));
        }
        let layer = num(&smooth, "wall_shear_layer_diameters")?;
        report.push(refs.criterion("shear_layer_window")?.check(
            "smooth walls: wall shear layer (1-6 d)",
            refs.value("shear_layer_window_centre")?.value,
            layer,
            "d",
        ));
        report.push(refs.criterion("shear_layer_source")?.check(
            "smooth walls: wall shear layer vs Johnson & Jackson 2.3-3.0 d",
            refs.value("shear_layer_source_centre")?.value,
            layer,
            "d",
        ));
    }
    let bend = |r: &Value| num(r, "wall_band_bend_diameters");
    report.push(refs.criterion("rough_bends_more")?.check(
        "band bend at the walls, rough over smooth",
        1.0,
        bend(&rough)? / bend(&smooth)?,
        "-",
    ));
    Ok(vec![report])
}
