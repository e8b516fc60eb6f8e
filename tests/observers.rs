//! Observers chosen by the case file: the files and results of a run come from its
//! `[observe.<name>]` tables, not from a kind of case, and a new geometry (the 2D and 3D
//! packed beds of reference/) runs with the same observers as the 1D column.

mod common;

use std::path::Path;
use std::process::Command;

fn run(case: &str, sets: &[&str], out: &Path) -> serde_json::Value {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", case, "--out"])
        .arg(out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().expect("run yadefoam");
    assert!(
        o.status.success(),
        "{case} {sets:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|s| s.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

/// Shortened coupled runs: settle loosely (R < 1e-2, the fluid force below half the
/// buoyant weight), load 2 ms.
const SHORT: [&str; 3] = [
    "settle.tolerance=1e-2",
    "settle.fluid_force_tolerance=0.5",
    "run.duration=0.002",
];

#[test]
fn series_interval_columns_and_results_follow_the_case_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("seep");
    let mut sets = SHORT.to_vec();
    sets.extend([
        "observe.series.interval=7",
        "observe.series.columns=[\"t\", \"p_bottom\", \"kinetic_energy\", \"contacts\"]",
        "observe.series.results={ p_end = \"p_bottom\" }",
    ]);
    let s = run("upward_seepage", &sets, &dir);
    let (header, rows) = csv(&dir.join("series.csv"));
    assert_eq!(header, ["t", "p_bottom", "kinetic_energy", "contacts"]);
    let steps = s["fluid_steps"].as_u64().unwrap();
    let loading = (0.002f64 / 1e-5).round() as u64;
    assert!(steps > loading, "settling and loading steps: {steps}");
    assert_eq!(
        rows.len() as u64,
        loading / 7,
        "one row every 7 loading steps"
    );
    let dt = 1e-5;
    for (k, r) in rows.iter().enumerate() {
        assert!(
            (r[0] - (7 * (k as u64 + 1)) as f64 * dt).abs() < 1e-12,
            "row {k}: {r:?}"
        );
        assert!(r.iter().all(|v| v.is_finite()), "row {k}: {r:?}");
    }
    let results = &s["results"];
    assert!(results["p_end"].is_number(), "{results:#}");
    assert!(
        results.get("bottom_excess_pressure_pa").is_none(),
        "explicit results replace the defaults: {results:#}"
    );
    // The other observers of the case file ran as declared.
    for f in [
        "settling.csv",
        "porosity_profile.csv",
        "top_particle.csv",
        "pressure_profiles.csv",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert_eq!(results["quick_condition"], false);
}

#[test]
fn a_case_without_observers_gets_the_defaults_and_set_reaches_them() {
    let tmp = tempfile::tempdir().unwrap();
    // free_fall declares a trajectory and a bounce observer; drop them by writing a copy
    // of the case without any [observe] table.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/free_fall/case.toml"),
    )
    .unwrap();
    let cut = text
        .find("[observe.")
        .expect("free_fall declares observers");
    let case = tmp.path().join("plain/case.toml");
    std::fs::create_dir_all(case.parent().unwrap()).unwrap();
    std::fs::write(&case, &text[..cut]).unwrap();
    let dir = tmp.path().join("run");
    let s = run(
        case.to_str().unwrap(),
        &["run.duration=0.05", "observe.trajectory.file=heights.csv"],
        &dir,
    );
    let (header, rows) = csv(&dir.join("heights.csv"));
    assert_eq!(header, ["t", "z"]);
    assert_eq!(rows.len(), 51, "the start and 50 steps of 1 ms");
    assert!(!dir.join("trajectory.csv").exists());
    assert!(s["results"]["final_z_m"].is_array(), "{:#}", s["results"]);
    assert!(
        s["results"].get("impact_time_s").is_none(),
        "no bounce observer"
    );
}

#[test]
fn settle_stage_profiles_are_written_at_the_end_of_settling() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("seep");
    // Centre binning (the source's model; its porosity jump 0.262 allowed explicitly):
    // every packed cell holds exactly two centres, whatever the settling did.
    let mut sets = SHORT.to_vec();
    sets.extend([
        "coupling.porosity=centre",
        "coupling.porosity_jump_limit=0.3",
    ]);
    run("upward_seepage", &sets, &dir);
    let (header, rows) = csv(&dir.join("porosity_profile.csv"));
    assert_eq!(header, ["z", "n"]);
    assert_eq!(rows.len(), 52, "one row per cell of the column");
    // The packed cells hold two centres each: n = 1 − π/6 (SPEC §1.1).
    let packed: Vec<f64> = rows[1..51].iter().map(|r| r[1]).collect();
    for n in &packed {
        assert!((n - (1.0 - std::f64::consts::PI / 6.0)).abs() < 1e-9, "{n}");
    }
    assert_eq!(rows[0][1], 1.0, "the particle-free cell below the column");
}

/// The 2D slab and the 3D box run with the stages and observers of the 1D column: the
/// files and results are there and finite, the excess pressure falls from the base of the
/// bed upwards. (How closely the profile follows Ergun, and its odd–even component, are
/// checked by the coupling tests, not here.)
#[test]
fn two_and_three_dimensional_beds_need_only_a_case_file() {
    let tmp = tempfile::tempdir().unwrap();
    for case in ["packed_bed_2d", "packed_bed_3d"] {
        let dir = tmp.path().join(case);
        let s = run(
            case,
            &[
                "settle.tolerance=1e-3",
                "settle.fluid_force_tolerance=0.5",
                "run.duration=0.005",
                "observe.pressure_profiles.times=[0.005]",
            ],
            &dir,
        );
        let r = &s["results"];
        let p = r["bottom_excess_pressure_pa"].as_f64().unwrap();
        assert!(p.is_finite() && p > 0.0, "{case}: {r:#}");
        assert_eq!(r["quick_condition"], false, "{case}");
        assert!(r["mean_porosity"].as_f64().unwrap() < 0.5, "{case}: {r:#}");
        for f in ["settling.csv", "porosity_profile.csv", "series.csv"] {
            let (_, rows) = csv(&dir.join(f));
            assert!(!rows.is_empty(), "{case}: {f}");
            assert!(rows.iter().flatten().all(|v| v.is_finite()), "{case}: {f}");
        }
        let (_, rows) = csv(&dir.join("pressure_profiles.csv"));
        assert_eq!(rows.len(), 8, "{case}: one value per cell of the line");
        assert!(
            rows[0][2] > rows[2][2] && rows[2][2] > rows[4][2] && rows[4][2] > rows[6][2],
            "{case}: {rows:?}"
        );
    }
}

/// `discharge` and `cross_section` on the 2D packed bed (u* = 5 mm/s up through a 20 mm x
/// 1 mm section, 10 x 1 x 8 cells): the discharge through the outlet face, a mid-height
/// plane and the left half of the outlet, per width; and the porosity across the bed.
///
/// The observer takes n·U from the cells. The native solver's cell velocities are not
/// conservative today: along the column they alternate about u* by a few per cent from cell
/// to cell (the odd–even mode of the pressure–velocity coupling), so the discharge through
/// a plane differs from u*·A by that much (measured 4 % at the outlet after 2 ms) and is not
/// compared with it here. What holds exactly: the lattice and the flow are uniform in x
/// (slip side walls), so the left half of the outlet carries half of it (to the linear
/// solvers' tolerance, 1e-10 on the normalised residual: required 1e-8 relative, measured
/// 2e-12), `per_width` is the discharge over the 20 mm width and
/// `superficial_velocity` over the 20 mm² area (to rounding), the plane snaps to the nearest
/// face plane, and each 2 x 1 x 2 mm cell holds four sphere centres: n = 1 − π/6 exactly in
/// every cell of the section.
#[test]
fn discharge_through_planes_and_a_porosity_cross_section() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bed");
    let sets = [
        "settle.tolerance=1e-2",
        "run.duration=0.002",
        "observe.outflow={ kind = \"discharge\", axis = \"z\", at = 0.016, width_axis = \"x\" }",
        "observe.middle={ kind = \"discharge\", axis = \"z\", at = 0.0081, interval = 5 }",
        "observe.left={ kind = \"discharge\", axis = \"z\", at = 0.016, max = [0.01, 1.0, 1.0] }",
        "observe.across={ kind = \"cross_section\", field = \"porosity\", axis = \"x\", at = [0.0005, 0.007], at_stage_end = true }",
        // Centre binning: each cell of the lattice holds exactly four centres (n = 1 − π/6)
        // whatever the bed's compression (its jump 0.13 allowed explicitly).
        "coupling.porosity=centre",
        "coupling.porosity_jump_limit=0.2",
    ];
    let s = run("packed_bed_2d", &sets, &dir);
    let r = &s["results"];
    let get = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r:#}"));
    let close = |what: &str, got: f64, want: f64| {
        assert!(
            ((got - want) / want).abs() < 1e-12,
            "{what}: {got:e}, expected {want:e}"
        );
    };
    let q = get("outflow_m3_s");
    assert!(q > 0.0 && q.is_finite(), "upward discharge: {q}");
    close("per width", get("outflow_per_width_m2_s"), q / 0.02);
    close(
        "superficial velocity",
        get("outflow_superficial_velocity_m_s"),
        q / (0.02 * 0.001),
    );
    let left = get("left_m3_s");
    assert!(
        ((left - 0.5 * q) / q).abs() < 1e-8,
        "left half: {left:e} of {q:e}"
    );
    assert_eq!(r["outflow_faces"], 10);
    assert_eq!(r["left_faces"], 5);
    assert_eq!(
        r["middle_plane_m"], 0.008,
        "snapped to the nearest face plane"
    );
    let (header, rows) = csv(&dir.join("middle.csv"));
    assert_eq!(header, ["t", "discharge", "superficial_velocity"]);
    assert_eq!(
        rows.len(),
        200 / 5,
        "a row every 5 of the 200 loading steps"
    );
    let (header, rows) = csv(&dir.join("across.csv"));
    assert_eq!(header, ["x", "n"]);
    assert_eq!(rows.len(), 10);
    let n = 1.0 - std::f64::consts::PI / 6.0;
    for (k, row) in rows.iter().enumerate() {
        assert!(
            (row[0] - (0.001 + 0.002 * k as f64)).abs() < 1e-15,
            "{row:?}"
        );
        assert!((row[1] - n).abs() < 1e-12, "cell {k}: n = {}", row[1]);
    }
}
