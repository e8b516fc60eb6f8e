//! Synthetic run folders written from the analytical solutions (Table 6.1 column, cell
//! porosity 1 − π/6, H = 0.1 m), and the same folders with a wrong pressure or settlement,
//! a too short run or a missing quick flag, which the checks must reject.

use std::f64::consts::PI;
use std::path::Path;

use serde_json::{json, Value};

use super::consolidation::ConsolidationReference;
use super::seepage::SeepageReference;
use crate::case::{Case, LoadedCase};
use crate::output::SeriesWriter;
use crate::verify::report::Report;
use crate::verify::soil::{self, ColumnParams};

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

pub(super) fn case() -> LoadedCase {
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
    // The settled chain: its self-weight settlement below the stacked height of 0.1 m.
    let c = col();
    let settled =
        0.1 - soil::chain_self_weight_settlement(c.n_particles, c.buoyant_weight(), c.k_n);
    results["settling"] = json!({ "time_s": 0.2, "ratio": 1e-8, "top_z_m": settled - 5e-4 });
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
    results["column_height_m"] = json!(settled);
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
    let mut w = SeriesWriter::create(&dir.join("pressure_profiles.csv"), &["t", "z", "p"]).unwrap();
    for &t in times {
        for z in centres() {
            w.row(&[t, z, p(z, t)]).unwrap();
        }
    }
    w.finish().unwrap();
}

fn write_series(dir: &Path, ts: &[f64], p_bottom: &dyn Fn(f64) -> f64, disp: &dyn Fn(f64) -> f64) {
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
pub(super) fn seepage_run(u: f64, scale: f64, t_end: f64, quick: bool) -> tempfile::TempDir {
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
    let times: Vec<f64> = SeepageReference::load()
        .unwrap()
        .times()
        .into_iter()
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

pub(super) fn failed(r: &Report) -> Vec<String> {
    r.failures().iter().map(|c| c.quantity.clone()).collect()
}

/// End of the synthetic build-up: the source's build-up time.
pub(super) fn buildup_time() -> f64 {
    ConsolidationReference::load().unwrap().buildup_time
}

/// A consolidation run folder: linear build-up of a uniform P0 until [`buildup_time`], then
/// Terzaghi from T_v = 0 there; pressure after T0 scaled by `p_scale`, settlement by `s_scale`.
pub(super) fn consolidation_run(p_scale: f64, s_scale: f64, t_end: f64) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let t0 = buildup_time();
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
    let tv = |t: f64| cv * (t - t0) / (h * h);
    let p = |z: f64, t: f64| {
        let zeta = ((h - z) / h).clamp(0.0, 1.0);
        if z > h {
            0.0
        } else if t <= t0 * (1.0 + 1e-9) {
            p0 * (t / t0) * if zeta > 0.0 { 1.0 } else { 0.0 }
        } else {
            p_scale * p0 * soil::terzaghi_pressure(zeta, tv(t))
        }
    };
    let settle = |t: f64| {
        if t <= t0 * (1.0 + 1e-9) {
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
