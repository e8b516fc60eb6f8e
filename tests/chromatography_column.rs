//! The shortened chromatography column (SPEC §4.5; `SHORT`: 270 spheres in a 10 × 30 mm
//! column on 4 × 2 cells, 0.5 ms of settling and at most 4 ms of the 2 m/s inflow) on
//! native/native: a steady packed bed against the top frit with the results and files of
//! the `packing` observer; and on YADE/native, native/OpenFOAM and YADE/OpenFOAM against
//! native/native (`acceptance.cross_combination_bottom_pressure` of
//! reference/chromatography_column/reference.toml). Runs for real when CI=true (a failure
//! if YADE or OpenFOAM is missing); skips loudly without them otherwise. And the CI version
//! of `yadefoam verify chromatography_column`: the rough-wall variant (`rough_walls.toml`)
//! against the smooth walls on a 1400-sphere column (native): the bed becomes steady and
//! the rough walls bend the colour bands more.

mod common;

use std::path::Path;

use serde_json::Value;
use yadefoam::verify::cases::{run_case, Ctx};
use yadefoam::verify::reference_files::ReferenceValues;

const CASE: &str = "chromatography_column";

/// The shortened column: a tenth of the particles of the full one, 10 mm wide, 30 mm tall.
const SHORT: &[&str] = &[
    "dem.particles.random.0.count=270",
    "dem.particles.random.0.region.vertices=[[0.0,0.0],[0.01,0.0],[0.01,0.03],[0.0,0.03]]",
    "dem.walls.1.point=[0.01,0.0,0.0]",
    "dem.walls.3.point=[0.0,0.0,0.03]",
    "mesh.lengths=[0.01,0.001,0.03]",
    "mesh.cells=[4,1,2]",
    "settle.max_time=0.0005",
    "run.duration=0.004",
    "observe.packing.min_time=0.0015",
    "observe.packing.steady_window=0.0005",
];

fn results(run: &Path) -> Value {
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    s["results"].clone()
}

fn num(r: &Value, key: &str) -> f64 {
    r[key]
        .as_f64()
        .unwrap_or_else(|| panic!("results.{key} missing: {r}"))
}

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

#[test]
fn shortened_column_packs_to_a_steady_bed_on_native() {
    let dir = tempfile::tempdir().unwrap();
    let run = common::run(CASE, "native", "native", SHORT, &dir.path().join("nn"));
    let r = results(&run);
    assert_eq!(r["steady"], Value::Bool(true), "{r}");
    assert!(num(&r, "steady_time_s") < 0.004);
    // The inflow lifts the bed and presses it against the top frit: shorter, with its top
    // at the frit (the highest layer's tops within a radius of it).
    let shortening = num(&r, "bed_shortening_fraction");
    assert!(shortening > 0.0 && shortening < 0.1, "{shortening}");
    let top = num(&r, "mid_bed_height_m") + 0.5 * num(&r, "bed_length_m");
    assert!((top - 0.03).abs() < 5e-4, "bed top {top} m");
    // A packed bed of spheres in a slab one diameter thick (3D porosity), and a bottom
    // pressure far above the bed's buoyant weight (the bed is held by the frit).
    let n = num(&r, "bed_porosity");
    assert!((0.4..0.55).contains(&n), "{n}");
    assert!(num(&r, "bottom_pressure_pa") > 10.0 * num(&r, "bed_buoyant_weight_pa"));
    assert!(num(&r, "ergun_pressure_drop_pa") > 0.0);
    assert!(num(&r, "velocity_variation_fraction") > 0.0);
    // The files: the mid-bed row of 4 cells, every particle, a strip per mean diameter.
    assert_eq!(rows(&run.join("packing_cross_section.csv")), 4);
    assert_eq!(rows(&run.join("packing_particles.csv")), 270);
    assert_eq!(rows(&run.join("packing_bands.csv")), 10);
    for png in ["packing_bands.png", "packing_pressure.png"] {
        let bytes = std::fs::read(run.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png}");
    }
}

#[test]
fn shortened_column_agrees_on_the_four_engine_combinations() {
    let dir = tempfile::tempdir().unwrap();
    let nn = results(&common::run(
        CASE,
        "native",
        "native",
        SHORT,
        &dir.path().join("nn"),
    ));
    if !common::yade_and_openfoam() {
        return;
    }
    let values = ReferenceValues::load(CASE).unwrap();
    let crit = values
        .criterion("cross_combination_bottom_pressure")
        .unwrap();
    // The bottom pressure over the Ergun drop of the run's own final bed: the DEM engines
    // pack the bed a little differently (porosity within about 0.004), which moves the
    // pressure itself by up to 3 %; the ratio is what the fluid and the coupling give
    // for the bed each run packed.
    let ratio = |r: &Value| num(r, "bottom_pressure_pa") / num(r, "ergun_pressure_drop_pa");
    for (dem, cfd) in [
        ("yade", "native"),
        ("native", "openfoam"),
        ("yade", "openfoam"),
    ] {
        let t = std::time::Instant::now();
        let r = results(&common::run(
            CASE,
            dem,
            cfd,
            SHORT,
            &dir.path().join(format!("{dem}-{cfd}")),
        ));
        println!(
            "{dem}/{cfd}: {:.1} s; bottom pressure {:.5e} Pa (native/native {:.5e} Pa, {:+.2} %), \
             porosity {:.4} ({:.4}), p/Ergun {:.4} ({:.4})",
            t.elapsed().as_secs_f64(),
            num(&r, "bottom_pressure_pa"),
            num(&nn, "bottom_pressure_pa"),
            100.0 * (num(&r, "bottom_pressure_pa") / num(&nn, "bottom_pressure_pa") - 1.0),
            num(&r, "bed_porosity"),
            num(&nn, "bed_porosity"),
            ratio(&r),
            ratio(&nn),
        );
        assert_eq!(r["steady"], Value::Bool(true), "{dem}/{cfd}: {r}");
        let check = crit.check(
            format!("bottom pressure / Ergun of the final bed, {dem}/{cfd} vs native/native"),
            ratio(&nn),
            ratio(&r),
            "-",
        );
        assert!(check.passed(), "{check:?}");
    }
}

#[test]
fn verify_ci_version_rough_walls_bend_the_bands_more_than_smooth_ones() {
    // `yadefoam verify chromatography_column`: the column of the full width and a quarter
    // of its height (`verify::chromatography::MIDDLE`, 1400 spheres), smooth and rough.
    let dir = tempfile::tempdir().unwrap();
    let ctx = Ctx {
        out: dir.path().to_path_buf(),
        full: false,
        sets: Vec::new(),
    };
    let t = std::time::Instant::now();
    let reports = run_case(CASE, &ctx).unwrap();
    eprintln!(
        "chromatography_column CI verification: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    for r in &reports {
        println!("{r}");
        assert!(r.all_passed(), "{r}");
    }
    // Both walls hold the bands back as the bed is lifted (a negative bend), the rough
    // ones more (SPEC §4.5: the curvature toward the walls becomes stronger).
    let bend = |run: &str| {
        let r = results(&dir.path().join(run));
        println!(
            "{run}: band bend at the walls {:.3} d, wall layer {:.2} d",
            num(&r, "wall_band_bend_diameters"),
            num(&r, "wall_shear_layer_diameters")
        );
        num(&r, "wall_band_bend_diameters")
    };
    let (smooth, rough) = (bend("smooth"), bend("rough"));
    assert!(
        smooth < 0.0 && rough < smooth,
        "smooth {smooth}, rough {rough}"
    );
}
