//! The coupled sheet-pile case (`reference/sheet_pile/case.toml`, SPEC §4.4) on
//! native/native, shortened to three head levels: the baseline 200 Pa, 300 Pa and one far
//! beyond quick. Checked from the run folder:
//!
//! * the head schedule: one row of `flow_vs_exit_gradient.csv` per level, in order, the
//!   first two steady, and `summary.json` `results.head_schedule` the same;
//! * at 200 Pa, the exit gradient against the steady Darcy solution of the same 12 × 6 mesh
//!   (0.401 with uniform k, an independent finite-difference solve; the converged continuum
//!   gives 0.444 and the source's flow-net sketch 0.48) and the discharge against the flow
//!   net k h_L n_f/n_d (4/9) at the run's mean porosity;
//! * below quick the response is near-linear: i_e(300)/i_e(200) = 1.5 within 5 % (Ergun's
//!   inertial term, Re_p ≈ 8 at the exit, makes it slightly sub-linear);
//! * at the last level the sand beside the pile lifts: `quick_condition`, the level cut
//!   short of `head.max_time`, and watched particles whose centres stand above the ground
//!   surface (from `head_particles_<k>.csv`), with the quick exit gradient above the
//!   critical gradient (ρ_s/ρ_w − 1)(1 − n) of the run's mean porosity.

use std::path::Path;

mod common;

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn head_schedule_exit_gradient_and_quick_beside_the_pile() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = common::run(
        "reference/sheet_pile/case.toml",
        "native",
        "native",
        &[
            "head.pressures=[200.0, 300.0, 900.0]",
            "observe.vtk.interval=100000",
        ],
        &tmp.path().join("run"),
    );
    let (h, rows) = csv_rows(&dir.join("flow_vs_exit_gradient.csv"));
    for c in [
        "level",
        "p_upstream",
        "exit_gradient",
        "flow_rate",
        "max_particle_rise",
        "steady",
        "quick",
    ] {
        col(&h, c);
    }
    assert_eq!(rows.len(), 3, "one row per level: {rows:?}");
    let (lv, pu, ie, q, rise, steady, quick) = (
        col(&h, "level"),
        col(&h, "p_upstream"),
        col(&h, "exit_gradient"),
        col(&h, "flow_rate"),
        col(&h, "max_particle_rise"),
        col(&h, "steady"),
        col(&h, "quick"),
    );
    for (k, (r, p)) in rows.iter().zip([200.0, 300.0, 900.0]).enumerate() {
        assert_eq!(r[lv], k as f64);
        assert_eq!(r[pu], p);
    }
    assert_eq!(rows[0][steady], 1.0, "200 Pa reaches its steady state");
    assert_eq!(rows[1][steady], 1.0, "300 Pa reaches its steady state");
    assert_eq!(rows[0][quick], 0.0);
    assert_eq!(rows[1][quick], 0.0);

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let res = &summary["results"];
    let num = |k: &str| {
        res[k]
            .as_f64()
            .unwrap_or_else(|| panic!("results.{k} missing: {res}"))
    };
    assert_eq!(res["head_schedule"].as_array().unwrap().len(), 3);

    // Exit gradient at 200 Pa: 0.401 is the uniform-k Darcy solution on this mesh with the
    // observer's definition (bottom-face head over the cell height). 8 %: the run's cells
    // differ in porosity (top row 0.469, second row 0.493) and Ergun's inertial term lowers
    // the exit gradient as it lowers the discharge.
    let i0 = rows[0][ie];
    assert!((i0 - 0.401).abs() < 0.08 * 0.401, "i_e(200 Pa) = {i0}");
    assert!((num("exit_gradient") - i0).abs() < 1e-12);

    // Discharge per metre of slab against the flow net at the mean porosity: 0.429 is the
    // discrete Darcy shape factor of the 12 x 6 mesh (against 4/9 = 0.444), Ergun's inertia
    // takes off another 10-20 % at Re_p up to 8; the band [0.70, 0.90] of q / q_fn fails a
    // discharge per the wrong width (30 times off) or a lost baffle (about 2 times).
    let q_fn = num("darcy_flow_rate_mean_porosity_m2_s");
    let ratio = rows[0][q] / q_fn;
    assert!((0.70..0.90).contains(&ratio), "q / q_flownet = {ratio}");
    assert!(num("darcy_flow_rate_min_porosity_m2_s") < q_fn);

    // Near-linear below quick.
    let lin = rows[1][ie] / i0 / 1.5;
    assert!((lin - 1.0).abs() < 0.05, "i_e(300)/i_e(200)/1.5 = {lin}");

    // Quick at the last level: the stage stopped by the lift, early.
    let last = &rows[2];
    assert_eq!(last[quick], 1.0, "900 Pa lifts the sand: {last:?}");
    assert!(res["quick_condition"].as_bool().unwrap());
    assert_eq!(num("quick_p_upstream_pa"), 900.0);
    let lift = num("lift_threshold_m");
    assert!(last[rise] > lift, "rise {} <= {lift}", last[rise]);
    let max_time = summary["parameters"]["head"]["max_time"].as_f64().unwrap();
    assert!(
        last[col(&h, "time_s")] < max_time,
        "the quick level is cut short"
    );
    let n_mean = num("mean_porosity");
    let i_c = (2650.0 / 1000.0 - 1.0) * (1.0 - n_mean);
    let i_q = num("quick_exit_gradient");
    assert!(i_q > i_c, "quick at i_e = {i_q}, below i_c = {i_c}");
    // The grains beside the pile stand above the ground surface z = 28 mm.
    let (ph, parts) = csv_rows(&dir.join("head_particles_2.csv"));
    let (x, z) = (col(&ph, "x"), col(&ph, "z"));
    let above = parts
        .iter()
        .filter(|p| p[x] > 0.030 && p[x] < 0.035 && p[z] > 0.0285)
        .count();
    let (_, parts0) = csv_rows(&dir.join("head_particles_0.csv"));
    let above0 = parts0
        .iter()
        .filter(|p| p[x] > 0.030 && p[x] < 0.035 && p[z] > 0.0285)
        .count();
    assert!(
        above > above0,
        "particles above the surface beside the pile: {above} at quick, {above0} at 200 Pa"
    );
}

/// The discharge does not hinge on one mesh: 8 x 4 and 24 x 12 fluid cells (issue
/// acceptance: within 25 % of the flow net from 8 x 4 to 24 x 12) at the baseline head.
#[test]
fn discharge_on_coarser_and_finer_meshes() {
    for cells in ["[8, 1, 4]", "[24, 1, 12]"] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = common::run(
            "reference/sheet_pile/case.toml",
            "native",
            "native",
            &[
                "head.pressures=[200.0]",
                &format!("mesh.cells={cells}"),
                "observe.vtk.interval=100000",
            ],
            &tmp.path().join("run"),
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let res = &summary["results"];
        let q = res["flow_rate_per_width_m2_s"].as_f64().unwrap();
        let q_fn = res["darcy_flow_rate_mean_porosity_m2_s"].as_f64().unwrap();
        // The default exit cell is the one beside the pile on every mesh: its centre half a
        // cell right of x = 30 mm and half a cell below the surface.
        let p = res["exit_cell_point_m"].as_array().unwrap();
        let (nx, nz) = if cells.starts_with("[8") {
            (8.0, 4.0)
        } else {
            (24.0, 12.0)
        };
        let (x, z) = (p[0].as_f64().unwrap(), p[2].as_f64().unwrap());
        assert!(
            (x - (0.030 + 0.5 * 0.060 / nx)).abs() < 1e-12,
            "exit cell x = {x}"
        );
        assert!(
            (z - (0.028 - 0.5 * 0.028 / nz)).abs() < 1e-12,
            "exit cell z = {z}"
        );
        let ratio = q / q_fn;
        eprintln!("mesh {cells}: q = {q:e} m2/s, q/q_flownet = {ratio:.3}");
        assert!(
            (ratio - 1.0).abs() < 0.25,
            "mesh {cells}: q / q_flownet = {ratio}"
        );
    }
}
