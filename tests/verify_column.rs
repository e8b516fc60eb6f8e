//! Acceptance of the 1D column (SPEC §4.3): native DEM + native CFD coupled runs of
//! `reference/upward_seepage` (the velocities of Table 6.2) and `reference/consolidation`,
//! checked by `verify::column` against Table 6.2, Ergun and the chain uplift at the run's own
//! porosity, the quick condition, and Terzaghi. The tolerances and their reasons are in
//! `reference/<case>/reference.csv` and `reference.toml`, next to the references.

use yadefoam::verify::cases::{run_case, Ctx};

fn check(name: &str, plots: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let ctx = Ctx {
        out: dir.path().to_path_buf(),
        full: false,
        sets: vec![],
    };
    let reports = run_case(name, &ctx).unwrap();
    assert!(!reports.is_empty());
    for r in reports {
        println!("{r}");
        assert!(r.all_passed(), "{} failed:\n{r}", r.title);
    }
    for p in plots {
        let png = dir.path().join(p);
        let len = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
        assert!(
            len > 10_000,
            "{} missing or trivial ({len} bytes)",
            png.display()
        );
    }
}

#[test]
fn upward_seepage_matches_ergun_and_the_chain_uplift() {
    check(
        "upward_seepage",
        &[
            "upward_seepage_u0.005_profiles.png",
            "upward_seepage_u0.005_uplift.png",
            "upward_seepage_u0.01_p_bottom.png",
            "upward_seepage_u0.018_uplift.png",
        ],
    );
}

#[test]
fn consolidation_matches_terzaghi() {
    check(
        "consolidation",
        &[
            "consolidation_profiles.png",
            "consolidation_settlement.png",
            "consolidation_p_bottom.png",
        ],
    );
}
