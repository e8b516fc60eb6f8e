//! Ergun check of the project's OpenFOAM solver `porousIcoFoam` on the 1D column of SPEC §4.3.
//!
//! The column template (`openfoam_case_templates/column1d`) is rendered into a scratch folder:
//! 52 cells of 2 mm over z ∈ [−2 mm, 102 mm], porosity n = 0.4764 in the 50 packed cells and
//! n = 1 in the particle-free end cells, fixed particles (Up = 0), superficial inlet velocity
//! u* = 0.005 m/s at the bottom, p = 0 at the top. Then `blockMesh` and `porousIcoFoam` run to
//! steady state and the bottom excess pressure is compared with Ergun's packed-bed law.
//!
//! Choice for Ksl = β/ρ_f: it is fixed for the whole run at its steady-state value. In the 1D
//! steady state continuity fixes the interstitial velocity of a packed cell to U = u*/n, so
//! β(n, |Up − U| = u*/n) of SPEC §1.4 (Ergun branch, Eq. 3.4 / 6.4) is known up front; the
//! particle-free end cells have β = 0. SPEC §1.4 shows that this β turns n ∂p/∂z = −βU into
//! Ergun's law exactly, so the solver must reproduce
//!     Δp = H [150 μ (1−n)² u*/(n³ d²) + 1.75 ρ_f (1−n) u*²/(n³ d)]        (Eq. 6.11)
//! with H = 0.1 m (≈ 208.3 Pa).
//!
//! Bottom pressure reference: the centre of cell 0, the particle-free bottom dummy cell at
//! z = −1 mm. It carries no drag, so in the continuous solution its pressure equals the pressure
//! at the base of the packed column (z = 0); the bottom patch is zeroGradient, so the inlet face
//! value is the same number. Likewise the top dummy cell carries no drag and the top patch has
//! p = 0, so the whole Ergun drop over H = 0.1 m lies between cell 0 and the top.
//!
//! The test is std-only. It needs `.externals/bin/porousIcoFoam` (or $YADEFOAM_POROUS_ICO_FOAM)
//! from `scripts/install-externals.sh` and Debian's `blockMesh`. Without them it fails when
//! CI=true and otherwise prints a SKIPPED message.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/ledger.rs"]
mod ledger;

// Column data of SPEC §4.3 (Table 6.1).
const N_PACKED: f64 = 0.4764; // cell porosity, 1 − π/6 rounded as in SPEC §1.1
const D: f64 = 1.0e-3; // particle diameter [m]
const MU: f64 = 0.984e-3; // dynamic viscosity [Pa s]
const RHO: f64 = 1000.0; // fluid density [kg/m³]
const U_STAR: f64 = 0.005; // superficial inlet velocity [m/s]
const H: f64 = 0.1; // packed column height [m]
const NZ: usize = 52;
const DZ: f64 = 2.0e-3;
const WIDTH: f64 = 1.0e-3;

/// Time step and run length: the DEM step of SPEC §7 (NDF = 1) and 5000 steps, long enough for
/// the start-up transient (time scale n/Ksl ≈ 5 ms) to decay to far below the tolerances.
const DT: f64 = 1.0e-5;
const END_TIME: f64 = 0.05;
const WRITE_INTERVAL: f64 = 0.01;

/// β [Pa s/m²] of SPEC §1.4 (Ergun for n ≤ 0.8, Wen–Yu above, Schiller–Naumann C_D with the
/// exponent 0.687) for porosity `n` and slip speed `slip` = |Up − U| [m/s].
fn beta(n: f64, slip: f64) -> f64 {
    let re = RHO * n * D * slip / MU; // Eq. 3.6 / 6.6
    if n <= 0.8 {
        MU * (1.0 - n) / (D * D * n) * (150.0 * (1.0 - n) + 1.75 * re) // Eq. 3.4 / 6.4
    } else {
        let cd_re = if re <= 1000.0 {
            24.0 * (1.0 + 0.15 * re.powf(0.687)) // Eq. 3.7 / 6.7
        } else {
            0.43 * re
        };
        0.75 * cd_re * MU * (1.0 - n) / (D * D) * n.powf(-2.7) // Eq. 3.5 / 6.5
    }
}

/// Ergun pressure drop over the packed height [Pa] (SPEC §4.3, Eq. 6.11).
fn ergun_drop() -> f64 {
    let n = N_PACKED;
    H * (150.0 * MU * (1.0 - n).powi(2) * U_STAR / (n.powi(3) * D * D)
        + 1.75 * RHO * (1.0 - n) * U_STAR * U_STAR / (n.powi(3) * D))
}

struct Tools {
    solver: PathBuf,
    block_mesh: PathBuf,
}

fn find_in_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// Finds the solver and blockMesh, or fails (CI=true) / skips loudly (otherwise).
fn tools(test: &str) -> Option<Tools> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let solver = std::env::var_os("YADEFOAM_POROUS_ICO_FOAM")
        .map(PathBuf::from)
        .filter(|p| p.is_file())
        .or_else(|| Some(manifest.join(".externals/bin/porousIcoFoam")).filter(|p| p.is_file()));
    let block_mesh = find_in_path("blockMesh");
    match (solver, block_mesh) {
        (Some(solver), Some(block_mesh)) => {
            ledger::record_external("OpenFOAM (porousIcoFoam, blockMesh)");
            Some(Tools { solver, block_mesh })
        }
        (solver, block_mesh) => {
            let msg = format!(
                "{test}: porousIcoFoam {} and blockMesh {}; run scripts/install-externals.sh",
                if solver.is_some() { "found" } else { "missing" },
                if block_mesh.is_some() {
                    "found"
                } else {
                    "missing"
                },
            );
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("{msg}");
            }
            // Straight to the process's stderr, so that the harness's output capture does not
            // hide it.
            let banner =
                format!("SKIPPED: {msg}\nSKIPPED: ***** OpenFOAM test {test} did NOT run *****\n");
            let _ = std::io::stderr().write_all(banner.as_bytes());
            None
        }
    }
}

/// Scratch folder, removed when the test passes and kept (path printed) when it fails.
struct Scratch(PathBuf);

impl Scratch {
    fn new(label: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!(
            "yadefoam-{label}-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0)
        ));
        fs::create_dir_all(&dir).expect("create scratch folder");
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("case kept for inspection: {}", self.0.display());
        } else {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

/// Copies `template` to `dest`, replacing every `@@KEY@@`; fails on an unreplaced placeholder.
fn render(template: &Path, dest: &Path, values: &BTreeMap<String, String>) {
    fs::create_dir_all(dest).unwrap();
    for entry in fs::read_dir(template).unwrap() {
        let entry = entry.unwrap();
        let target = dest.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            render(&entry.path(), &target, values);
            continue;
        }
        let mut text = fs::read_to_string(entry.path()).unwrap();
        for (key, value) in values {
            text = text.replace(&format!("@@{key}@@"), value);
        }
        if let Some(pos) = text.find("@@") {
            let rest = &text[pos..];
            panic!(
                "unreplaced placeholder in {}: {}",
                entry.path().display(),
                &rest[..rest.len().min(40)]
            );
        }
        fs::write(&target, text).unwrap();
    }
}

fn scalar_list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
    format!(
        "nonuniform List<scalar> {}({})",
        values.len(),
        items.join(" ")
    )
}

/// Template values for the Ergun column with the given drag treatment and ddtCorr switch
/// (ddtCorr on selects the cellGradient coupling, where it acts; off, the default faceFlux).
fn column_values(drag: &str, ddt_corr: bool) -> BTreeMap<String, String> {
    let n: Vec<f64> = (0..NZ)
        .map(|k| if k == 0 || k == NZ - 1 { 1.0 } else { N_PACKED })
        .collect();
    // Ksl = β(n, u*/n)/ρ_f; zero in the particle-free cells (β = 0 for n = 1).
    let ksl: Vec<f64> = n.iter().map(|&nk| beta(nk, U_STAR / nk) / RHO).collect();
    assert_eq!(ksl[0], 0.0);
    let z0 = -DZ;
    let z1 = z0 + NZ as f64 * DZ;
    let mut v = BTreeMap::new();
    let mut set = |k: &str, s: String| {
        v.insert(k.to_string(), s);
    };
    set("NZ", NZ.to_string());
    set("Z0", format!("{z0:e}"));
    set("Z1", format!("{z1:e}"));
    set("WIDTH", format!("{WIDTH:e}"));
    set("DT", format!("{DT:e}"));
    set("END_TIME", format!("{END_TIME}"));
    set("WRITE_CONTROL", "runTime".into());
    set("WRITE_INTERVAL", format!("{WRITE_INTERVAL}"));
    set("COUPLING_MODE", "none".into());
    set("COUPLING_INPUT", String::new());
    set("COUPLING_OUTPUT", String::new());
    set("COUPLING_LOG_INTERVAL", "1".into());
    set("COUPLING_SPIN_WAIT", "0".into());
    // A serial run: decomposePar (and so system/decomposeParDict) is not used.
    set("PROCS", "1".into());
    set("DECOMPOSE_N", "1 1 1".into());
    set("DIV_SCHEME", "upwind".into());
    set("MOMENTUM_PREDICTOR", "yes".into());
    set("N_CORRECTORS", "2".into());
    set("NU", format!("{:e}", MU / RHO));
    set("DRAG_TREATMENT", drag.into());
    set("DDT_CORR", if ddt_corr { "yes" } else { "no" }.into());
    // ddtCorr acts in the cellGradient coupling only (pEqn.H).
    set(
        "PV_COUPLING",
        if ddt_corr { "cellGradient" } else { "faceFlux" }.into(),
    );
    set("ART_VISC_TYPE", "none".into());
    set("ART_VISC_C", "0".into());
    set("ART_VISC_SCALE", "constant".into());
    // Linear solvers: tight absolute tolerances (small mesh), no relative tolerance.
    for f in ["P", "U"] {
        set(&format!("{f}_TOLERANCE"), "1e-12".into());
        set(&format!("{f}_REL_TOL"), "0".into());
        set(&format!("{f}_MAX_ITER"), "2000".into());
    }
    set("P_PRECONDITIONER", "DIC".into());
    set("U_PRECONDITIONER", "DILU".into());
    set("U_INTERNAL", "uniform (0 0 0)".into());
    set("U_INLET", format!("{U_STAR:e}"));
    set("P_INTERNAL", "uniform 0".into());
    set("P_TOP", "0".into());
    set("N_INTERNAL", scalar_list(&n));
    set("NOLD_INTERNAL", scalar_list(&n));
    set("KSL_INTERNAL", scalar_list(&ksl));
    set("UP_INTERNAL", "uniform (0 0 0)".into());
    v
}

fn run(program: &Path, case: &Path, log: &str) {
    let out = Command::new(program)
        .arg("-case")
        .arg(case)
        .env(
            "WM_PROJECT_DIR",
            std::env::var("WM_PROJECT_DIR").unwrap_or_else(|_| "/usr/share/openfoam".into()),
        )
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", program.display()));
    fs::write(case.join(log), [&out.stdout[..], &out.stderr[..]].concat()).unwrap();
    assert!(
        out.status.success(),
        "{} failed ({}), see {}:\n{}",
        program.display(),
        out.status,
        case.join(log).display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Numbers of the `internalField` of an ASCII OpenFOAM field file (uniform or nonuniform).
fn internal_field(path: &Path) -> Vec<f64> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text
        .find("internalField")
        .unwrap_or_else(|| panic!("{}: no internalField", path.display()));
    let body = &text[start + "internalField".len()..];
    let body = &body[..body.find(';').expect("internalField without ';'")];
    let spaced = body.replace('(', " ( ").replace(')', " ) ");
    let mut tokens = spaced.split_whitespace();
    match tokens.next() {
        Some("uniform") => tokens.filter_map(|t| t.parse().ok()).collect(),
        Some("nonuniform") => {
            let _list_type = tokens.next();
            let count: usize = tokens.next().unwrap().parse().unwrap();
            let values: Vec<f64> = tokens.filter_map(|t| t.parse().ok()).collect();
            assert!(
                values.len() % count == 0,
                "{}: {} numbers for {count} entries",
                path.display(),
                values.len()
            );
            values
        }
        other => panic!("{}: unexpected internalField {other:?}", path.display()),
    }
}

/// Written time folders (excluding 0), sorted by time.
fn time_dirs(case: &Path) -> Vec<(f64, PathBuf)> {
    let mut dirs: Vec<(f64, PathBuf)> = fs::read_dir(case)
        .unwrap()
        .filter_map(|e| {
            let e = e.ok()?;
            let t: f64 = e.file_name().to_str()?.parse().ok()?;
            (t > 0.0 && e.path().is_dir()).then(|| (t, e.path()))
        })
        .collect();
    dirs.sort_by(|a, b| a.0.total_cmp(&b.0));
    dirs
}

struct ColumnResult {
    /// Excess pressure at the centre of cell 0 (bottom dummy cell) at the end [Pa].
    p_bottom: f64,
    /// Excess pressure of every cell at the end [Pa].
    p: Vec<f64>,
    /// Bottom pressure at the previous write time [Pa].
    p_bottom_prev: f64,
    /// Internal face fluxes at the end [m³/s].
    phi: Vec<f64>,
}

fn run_column(tools: &Tools, label: &str, drag: &str, ddt_corr: bool) -> (Scratch, ColumnResult) {
    run_template(tools, label, "column1d", &column_values(drag, ddt_corr))
}

fn run_template(
    tools: &Tools,
    label: &str,
    template: &str,
    values: &BTreeMap<String, String>,
) -> (Scratch, ColumnResult) {
    let scratch = Scratch::new(label);
    let case = scratch.0.join(template);
    let template_dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("openfoam_case_templates")
        .join(template);
    render(&template_dir, &case, values);
    run(&tools.block_mesh, &case, "log.blockMesh");
    run(&tools.solver, &case, "log.porousIcoFoam");
    let times = time_dirs(&case);
    assert!(
        times.len() >= 2,
        "expected several write times, got {times:?}"
    );
    let (t_end, last) = &times[times.len() - 1];
    assert!(
        (t_end - END_TIME).abs() < 1e-9,
        "last write time {t_end} != {END_TIME}"
    );
    let prev = &times[times.len() - 2].1;
    let p = internal_field(&last.join("p"));
    assert_eq!(p.len(), NZ);
    let p_prev = internal_field(&prev.join("p"));
    let result = ColumnResult {
        p_bottom: RHO * p[0],
        p: p.iter().map(|v| RHO * v).collect(),
        p_bottom_prev: RHO * p_prev[0],
        phi: internal_field(&last.join("phi")),
    };
    (scratch, result)
}

#[test]
fn ergun_bottom_pressure_implicit_drag() {
    let Some(tools) = tools("ergun_bottom_pressure_implicit_drag") else {
        return;
    };
    let reference = ergun_drop();
    // SPEC §4.3 quotes 208.3 Pa for n = 0.4764, H = 0.1 m, u* = 0.005 m/s.
    assert!(
        (reference - 208.3).abs() < 0.05,
        "Ergun formula gives {reference}"
    );
    let (_scratch, r) = run_column(&tools, "ergun-implicit", "implicit", false);
    let rel = (r.p_bottom - reference) / reference;
    eprintln!(
        "Ergun column: bottom excess pressure {:.3} Pa (cell 0 centre, z = -1 mm), \
         Ergun {:.3} Pa, relative error {:+.3}%",
        r.p_bottom,
        reference,
        100.0 * rel
    );
    // Tolerance 1%: the porosity jumps at z = 0 and z = H lie on single faces, where the linear
    // face interpolation of n²/a_P and the Gauss-linear cell gradient (SPEC §2.1) place the start
    // and end of the Ergun gradient to within a fraction of one cell; one cell carries 1/50 = 2%
    // of the drop, so the discretisation error is bounded by half of that.
    assert!(
        rel.abs() < 0.01,
        "bottom pressure off by {:.3}%",
        100.0 * rel
    );
    // Steady state: the last two write times (10 ms apart) agree to 1e-6 of the drop, far
    // below the 1% check (the decaying start-up modes are then negligible).
    let change = (r.p_bottom - r.p_bottom_prev).abs() / reference;
    assert!(change < 1e-6, "not steady: relative change {change:e}");
    // Porous continuity (SPEC §1.2) with fixed porosity: every face carries the superficial
    // inlet flux u*·A. 1e-9 relative: the p and U solvers converge to 1e-12.
    let q = U_STAR * WIDTH * WIDTH;
    // OpenFOAM writes `uniform` when every face holds the same number (the face-flux
    // coupling reproduces u*·A bit for bit), else one value per internal face.
    assert!(r.phi.len() == NZ - 1 || r.phi.len() == 1, "{}", r.phi.len());
    for (f, phi) in r.phi.iter().enumerate() {
        assert!(
            ((phi - q) / q).abs() < 1e-9,
            "face {f}: flux {phi:e} != u*A = {q:e}"
        );
    }
}

#[test]
fn ergun_explicit_drag_reaches_same_steady_state() {
    let Some(tools) = tools("ergun_explicit_drag_reaches_same_steady_state") else {
        return;
    };
    let (_s1, implicit) = run_column(&tools, "ergun-implicit-ref", "implicit", false);
    let (_s2, explicit) = run_column(&tools, "ergun-explicit", "explicit", false);
    // Explicit drag Ksl (Up − U_old) and implicit drag differ only by the one-step lag of U,
    // which vanishes in the steady state. 1e-5 relative: the odd–even velocity modes excited at
    // the porosity jumps decay slowly with Δt = 1e-5 s and still differ by about 1e-6 between
    // the two treatments at t = 0.05 s.
    let rel = (explicit.p_bottom - implicit.p_bottom).abs() / implicit.p_bottom;
    eprintln!(
        "bottom pressure: implicit drag {:.6} Pa, explicit drag {:.6} Pa",
        implicit.p_bottom, explicit.p_bottom
    );
    assert!(
        rel < 1e-5,
        "explicit vs implicit drag: relative difference {rel:e}"
    );
    let reference = ergun_drop();
    // Same 1% tolerance and reason as in ergun_bottom_pressure_implicit_drag.
    assert!(((explicit.p_bottom - reference) / reference).abs() < 0.01);
}

#[test]
fn ergun_with_ddt_corr() {
    let Some(tools) = tools("ergun_with_ddt_corr") else {
        return;
    };
    let (_s, r) = run_column(&tools, "ergun-ddtcorr", "implicit", true);
    let reference = ergun_drop();
    let rel = (r.p_bottom - reference) / reference;
    eprintln!(
        "Ergun column with ddtCorr: bottom excess pressure {:.3} Pa, Ergun {:.3} Pa ({:+.3}%)",
        r.p_bottom,
        reference,
        100.0 * rel
    );
    // Same 1% tolerance and reason as in ergun_bottom_pressure_implicit_drag.
    assert!(
        rel.abs() < 0.01,
        "bottom pressure off by {:.3}%",
        100.0 * rel
    );
    let change = (r.p_bottom - r.p_bottom_prev).abs() / reference;
    assert!(change < 1e-6, "not steady: relative change {change:e}");
}

/// Values for the generic `box` template describing the same column as `column_values`.
fn box_column_values() -> BTreeMap<String, String> {
    let mut v = column_values("implicit", false);
    v.remove("WIDTH");
    v.remove("U_INLET");
    v.remove("P_TOP");
    let mut set = |k: &str, s: &str| {
        v.insert(k.to_string(), s.to_string());
    };
    set("SUPERFICIAL_INLETS", &format!("zmin (0 0 {U_STAR:e});"));
    set("NX", "1");
    set("NY", "1");
    set("X0", "0");
    set("X1", &format!("{WIDTH:e}"));
    set("Y0", "0");
    set("Y1", &format!("{WIDTH:e}"));
    let fields = ["U", "P", "N", "NOLD", "KSL", "UP"];
    for side in ["XMIN", "XMAX", "YMIN", "YMAX"] {
        v.insert(format!("{side}_TYPE"), "empty".into());
        for f in fields {
            v.insert(format!("{f}_{side}"), "type empty;".into());
        }
    }
    v.insert("ZMIN_TYPE".into(), "patch".into());
    v.insert("ZMAX_TYPE".into(), "patch".into());
    let inlet = format!("type fixedValue; value uniform (0 0 {U_STAR:e});");
    for (f, zmin, zmax) in [
        ("U", inlet.as_str(), "type zeroGradient;"),
        (
            "P",
            "type zeroGradient;",
            "type fixedValue; value uniform 0;",
        ),
        ("N", "type zeroGradient;", "type zeroGradient;"),
        ("NOLD", "type zeroGradient;", "type zeroGradient;"),
        ("KSL", "type zeroGradient;", "type zeroGradient;"),
        ("UP", "type zeroGradient;", "type zeroGradient;"),
    ] {
        v.insert(format!("{f}_ZMIN"), zmin.into());
        v.insert(format!("{f}_ZMAX"), zmax.into());
        v.insert(format!("{f}_EXTRA_PATCHES"), String::new());
    }
    v
}

#[test]
fn box_template_matches_column1d() {
    let Some(tools) = tools("box_template_matches_column1d") else {
        return;
    };
    let (_s1, column) = run_column(&tools, "column-ref", "implicit", false);
    let (_s2, boxed) = run_template(&tools, "box-column", "box", &box_column_values());
    // Same mesh, fields and settings through the generic box template: the solutions agree to
    // round-off. 1e-9 of the drop: only the order of floating-point sums may differ.
    assert_eq!(column.p.len(), boxed.p.len());
    let scale = ergun_drop();
    for (k, (a, b)) in column.p.iter().zip(&boxed.p).enumerate() {
        assert!(
            (a - b).abs() < 1e-9 * scale,
            "cell {k}: column1d {a} Pa, box {b} Pa"
        );
    }
}
