//! The parameters users try first, as a seeded sweep on native/native (issue acceptance:
//! every run either finishes with finite fields and physically sensible results, or is
//! refused before it starts with the limit it breaks; none diverges mid-run).
//!
//! Each case is an upward-seepage bed on a 1D column, a 2D slab or a 3D box (lattices of
//! 20, 80 and 160 spheres) with the fluid, the grain and NDF drawn from the ranges of the
//! field: fluid density 1–1900 kg/m³ (below 0.8 ρ_p: the beds sink), viscosity
//! 1.8e-5–0.1 Pa·s, grain diameter 0.1–5 mm and density 1000–8000 kg/m³, NDF 1–50, and
//! the inlet at 0.3, 0.7 or 1.5 times the critical superficial velocity u*_c (Ergun at the
//! lattice porosity equals the buoyant weight), and in water the three meshes refined 2×
//! (cells of one diameter: they run) and 3× (cells of 2/3 of a diameter: refused, they would
//! not settle or would diverge). The case is what a user writes after
//! reading the refusals: the contact stiffness proportional to the grain, k_n = 1e5 Pa · d
//! (the reference column's 100 N/m at 1 mm), and Δt = 0.8 × the smaller of the critical
//! step and the dashpot limit (both printed by a refusal); everything else default,
//! including settling and the porosity model.
//!
//! Checks, per case (references computed here from the textbook formulas, not by the
//! program):
//! * refused: the message names a key and says "exceeds" (a limit, with its value);
//! * u* ≤ 0.7 u*_c: completed, steady bottom excess pressure within 3 % of Ergun at the
//!   run's own porosity and porous height H = N V_p/((1 − n) A) (3 %: the issue's
//!   acceptance; the run lasts 6 settling times τ_s, where the remaining transient is
//!   ≈ 0.81 e⁻⁶ ≈ 0.2 %, and the discrete Ergun drop of the 1D column is within 0.3 % of
//!   the formula);
//! * u* = 1.5 u*_c: completed with the quick condition detected.
//!
//! The table of cases is printed (`cargo test --release --test robustness_sweep --
//! --nocapture`). A subset (air, a light liquid and an oil on the three meshes) runs on
//! YADE/OpenFOAM with the same checks.

use std::path::Path;
use std::process::Command;

mod common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const G: f64 = 9.80665;

#[derive(Debug, Clone, Copy)]
enum Geometry {
    Column,
    Slab,
    Box3d,
}

#[derive(Debug, Clone, Copy)]
struct Params {
    geometry: Geometry,
    d: f64,
    rho_p: f64,
    rho_f: f64,
    mu: f64,
    ndf: u64,
    /// u*/u*_c.
    load: f64,
    /// The mesh refined this many times along every axis of more than one cell (a user's
    /// "finer mesh"; 1: cells of two diameters).
    refine: usize,
}

impl Params {
    fn counts(&self) -> [usize; 3] {
        match self.geometry {
            Geometry::Column => [1, 1, 20],
            Geometry::Slab => [8, 1, 10],
            Geometry::Box3d => [4, 4, 10],
        }
    }
    fn kn(&self) -> f64 {
        1e5 * self.d
    }
    /// 0.8 × min(√(m/k), dashpot limit) with the program's dashpot rule (SPEC §3.4).
    fn dt(&self) -> f64 {
        let m = self.rho_p * std::f64::consts::PI / 6.0 * self.d.powi(3);
        let k = self.kn();
        let crit = (m / k).sqrt();
        let xi = std::f64::consts::SQRT_2 * 3.3;
        let omega = 2.0 * (k / m).sqrt();
        let dashpot = 2.0 / omega * ((1.0 + xi * xi).sqrt() - xi);
        (0.8 * crit.min(dashpot)).min(1e-5)
    }
    fn n0(&self) -> f64 {
        1.0 - std::f64::consts::PI / 6.0
    }
    /// Ergun pressure gradient [Pa/m] at porosity n and superficial velocity u.
    fn ergun_gradient(&self, n: f64, u: f64) -> f64 {
        150.0 * self.mu * u * (1.0 - n).powi(2) / (n.powi(3) * self.d * self.d)
            + 1.75 * self.rho_f * u * u * (1.0 - n) / (n.powi(3) * self.d)
    }
    /// Critical superficial velocity at the lattice porosity [m/s].
    fn u_critical(&self) -> f64 {
        let n = self.n0();
        let a = 1.75 * self.rho_f * (1.0 - n) / (n.powi(3) * self.d);
        let b = 150.0 * self.mu * (1.0 - n).powi(2) / (n.powi(3) * self.d * self.d);
        let target = (self.rho_p - self.rho_f) * G * (1.0 - n);
        (-b + (b * b + 4.0 * a * target).sqrt()) / (2.0 * a)
    }
    fn u_star(&self) -> f64 {
        self.load * self.u_critical()
    }

    fn case_text(&self, duration: f64) -> String {
        let d = self.d;
        let [cx, cy, cz] = self.counts();
        let (w, dep) = (cx as f64 * d, cy as f64 * d);
        let (blocked, cells, origin_z, height) = match self.geometry {
            Geometry::Column => ("blocked_dofs = \"xyXYZ\"", [1, 1, 12], -2.0 * d, 24.0 * d),
            Geometry::Slab => ("blocked_dofs = \"yXZ\"", [4, 1, 6], 0.0, 12.0 * d),
            Geometry::Box3d => ("", [2, 2, 6], 0.0, 12.0 * d),
        };
        let cells = cells.map(|c| if c > 1 { c * self.refine } else { 1 });
        let mut walls = String::from(
            "[[dem.walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n",
        );
        let side = |axis: usize, at: f64, sign: f64| {
            let mut p = [0.0; 3];
            let mut n = [0.0; 3];
            p[axis] = at;
            n[axis] = sign;
            format!(
                "[[dem.walls]]\nkind = \"plane\"\npoint = [{}, {}, {}]\nnormal = [{}, {}, {}]\n",
                p[0], p[1], p[2], n[0], n[1], n[2]
            )
        };
        let side_patch = |name: &str, kind: &str| {
            let p = if kind == "empty" {
                "empty"
            } else {
                "zero_gradient"
            };
            format!("[cfd.patches.{name}]\nu = {{ type = \"{kind}\" }}\np = {{ type = \"{p}\" }}\n")
        };
        let mut patches = String::new();
        match self.geometry {
            Geometry::Column => {
                for f in ["xmin", "xmax", "ymin", "ymax"] {
                    patches += &side_patch(f, "empty");
                }
            }
            Geometry::Slab => {
                walls += &side(0, 0.0, 1.0);
                walls += &side(0, w, -1.0);
                patches += &side_patch("xmin", "slip");
                patches += &side_patch("xmax", "slip");
                patches += &side_patch("ymin", "empty");
                patches += &side_patch("ymax", "empty");
            }
            Geometry::Box3d => {
                walls += &side(0, 0.0, 1.0);
                walls += &side(0, w, -1.0);
                walls += &side(1, 0.0, 1.0);
                walls += &side(1, dep, -1.0);
                for f in ["xmin", "xmax", "ymin", "ymax"] {
                    patches += &side_patch(f, "slip");
                }
            }
        }
        format!(
            r#"description = "robustness sweep {p:?}"
[dem]
dt = {dt:e}
gravity = [0.0, 0.0, -9.80665]
{blocked}
[dem.contact]
stiffness = "direct"
kn = {kn:e}
friction_pp_deg = 30.0
friction_pw_deg = 22.0
[dem.damping]
kind = "viscous"
ratio = 3.3
[[dem.materials]]
name = "grain"
density = {rho_p:e}
[dem.particles.lattice]
counts = [{cx}, {cy}, {cz}]
radius = {r:e}
first = [{r:e}, {r:e}, {r:e}]
spacing = [{d:e}, {d:e}, {d:e}]
{walls}
[fluid]
density = {rho_f:e}
viscosity = {mu:e}
[mesh]
origin = [0.0, 0.0, {origin_z:e}]
cells = [{c0}, {c1}, {c2}]
lengths = [{w:e}, {dep:e}, {height:e}]
{patches}
[cfd.patches.zmax]
u = {{ type = "zero_gradient" }}
p = {{ type = "fixed_value", value = 0.0 }}
[coupling]
ndf = {ndf}
[inlet]
patch = "zmin"
superficial_velocity = {u:e}
[run]
duration = {duration:e}
[observe.series]
columns = ["t", "p_bottom", "top_z"]
results = {{ bottom_excess_pressure_pa = "p_bottom" }}
[observe.quick]
"#,
            p = self.geometry,
            dt = self.dt(),
            kn = self.kn(),
            rho_p = self.rho_p,
            r = d / 2.0,
            rho_f = self.rho_f,
            mu = self.mu,
            c0 = cells[0],
            c1 = cells[1],
            c2 = cells[2],
            ndf = self.ndf,
            u = self.u_star(),
        )
    }
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.gen::<f64>() * (hi.ln() - lo.ln())).exp()
}

/// The cases: named corners of the ranges, then seeded random draws.
fn cases() -> Vec<Params> {
    let mut v = Vec::new();
    let corner = |geometry, d, rho_p, rho_f, mu, ndf, load| Params {
        geometry,
        d,
        rho_p,
        rho_f,
        mu,
        ndf,
        load,
        refine: 1,
    };
    // Air, water, a light alcohol, a heavy oil; the extremes of the grain.
    v.push(corner(Geometry::Column, 1e-3, 2650.0, 1.2, 1.8e-5, 1, 0.7));
    v.push(corner(
        Geometry::Column,
        1e-3,
        2650.0,
        790.0,
        1.2e-3,
        1,
        0.7,
    ));
    v.push(corner(
        Geometry::Column,
        1e-3,
        2650.0,
        880.0,
        0.6e-3,
        1,
        0.3,
    ));
    v.push(corner(Geometry::Column, 1e-3, 2650.0, 900.0, 0.1, 1, 0.7));
    v.push(corner(Geometry::Column, 1e-3, 2650.0, 1000.0, 0.1, 50, 0.7));
    v.push(corner(Geometry::Column, 1e-3, 2650.0, 1000.0, 1e-3, 1, 1.5));
    v.push(corner(Geometry::Slab, 5e-3, 8000.0, 1.2, 1.8e-5, 20, 0.7));
    v.push(corner(Geometry::Slab, 1e-4, 1000.0, 790.0, 1.2e-3, 1, 0.3));
    v.push(corner(Geometry::Box3d, 1e-3, 2650.0, 1000.0, 1e-3, 10, 0.7));
    v.push(corner(Geometry::Box3d, 2e-3, 2650.0, 1.2, 1.8e-5, 1, 1.5));
    let mut rng = ChaCha8Rng::seed_from_u64(20261220);
    for i in 0..12 {
        let geometry = [Geometry::Column, Geometry::Slab, Geometry::Box3d][i % 3];
        let rho_p = log_uniform(&mut rng, 1000.0, 8000.0);
        let rho_f = log_uniform(&mut rng, 1.0, 1900.0f64.min(0.8 * rho_p));
        let mu = log_uniform(&mut rng, 1.8e-5, 0.1);
        let d = log_uniform(&mut rng, 1e-4, 5e-3);
        let ndf = [1, 2, 5, 10, 20, 50][rng.gen_range(0..6)];
        let load = [0.3, 0.7, 0.7, 1.5][rng.gen_range(0..4)];
        v.push(Params {
            geometry,
            d,
            rho_p,
            rho_f,
            mu,
            ndf,
            load,
            refine: 1,
        });
    }
    // Finer meshes: cells of one diameter run (2×); cells of 2/3 of a diameter (3×) are
    // refused before the run (they would not settle, or diverge).
    for (geometry, refine) in [
        (Geometry::Column, 2),
        (Geometry::Slab, 2),
        (Geometry::Box3d, 2),
        (Geometry::Column, 3),
        (Geometry::Box3d, 3),
    ] {
        v.push(Params {
            refine,
            ..corner(geometry, 1e-3, 2650.0, 1000.0, 1e-3, 1, 0.7)
        });
    }
    v
}

#[derive(Debug)]
enum Outcome {
    Refused(String),
    Steady { p: f64, ergun: f64 },
    Quick(bool),
    Failed(String),
}

fn run_one(p: &Params, dir: &Path, engines: (&str, &str)) -> Outcome {
    let file = dir.join("case.toml");
    // First load (a zero-length probe): the settling time τ_s sets the duration.
    std::fs::write(&file, p.case_text(1e-9)).unwrap();
    let loaded = match yadefoam::case::Case::load(&file, &[]) {
        Ok(l) => l,
        Err(e) => return Outcome::Refused(e.to_string()),
    };
    let limits = loaded.limits.expect("a coupled case has limits");
    let dt_f = limits.fluid_dt_s;
    let duration = (6.0 * limits.settling_time_s).max(200.0 * dt_f);
    std::fs::write(&file, p.case_text(duration)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .arg("run")
        .arg(&file)
        .args(["--dem", engines.0, "--cfd", engines.1])
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    if !out.status.success() {
        return Outcome::Failed(stderr.lines().last().unwrap_or("").to_string());
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let r = &s["results"];
    if p.load > 1.0 {
        return Outcome::Quick(r["quick_condition"].as_bool().unwrap_or(false));
    }
    let n = r["mean_porosity"].as_f64().unwrap();
    let [cx, cy, cz] = p.counts();
    let np = (cx * cy * cz) as f64;
    let area = (cx as f64 * p.d) * (cy as f64 * p.d);
    let vp = std::f64::consts::PI / 6.0 * p.d.powi(3);
    let h = np * vp / ((1.0 - n) * area);
    let ergun = h * p.ergun_gradient(n, p.u_star());
    let pb = r["bottom_excess_pressure_pa"].as_f64().unwrap_or(f64::NAN);
    if r["quick_condition"].as_bool() == Some(true) {
        return Outcome::Failed(format!("quick at u*/u*_c = {}", p.load));
    }
    Outcome::Steady { p: pb, ergun }
}

#[test]
fn every_case_runs_or_is_refused_before_it_starts() {
    sweep(&cases(), ("native", "native"));
}

#[test]
fn a_subset_runs_the_same_on_yade_and_openfoam() {
    if !common::yade_and_openfoam() {
        return;
    }
    let all = cases();
    // Air on the column, a 790 kg/m³ liquid on the slab, water on the 3D box (NDF 10),
    // and the quick column.
    let subset: Vec<Params> = [0, 7, 8, 5].iter().map(|&i| all[i]).collect();
    sweep(&subset, ("yade", "openfoam"));
}

fn sweep(cases: &[Params], engines: (&str, &str)) {
    // YADEFOAM_SWEEP_DIR keeps the case folders (case files, runs) for inspection.
    let tmp = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("YADEFOAM_SWEEP_DIR").map(std::path::PathBuf::from);
    let root = keep.unwrap_or_else(|| tmp.path().to_path_buf());
    let results: Vec<(usize, Outcome)> = std::thread::scope(|s| {
        let chunks: Vec<Vec<(usize, Params)>> = (0..2)
            .map(|w| {
                cases
                    .iter()
                    .copied()
                    .enumerate()
                    .filter(|(i, _)| i % 2 == w)
                    .collect()
            })
            .collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let tmp = root.clone();
                s.spawn(move || {
                    chunk
                        .into_iter()
                        .map(|(i, p)| {
                            let dir = tmp.join(format!("{}-{}-case{i:02}", engines.0, engines.1));
                            std::fs::create_dir_all(&dir).unwrap();
                            (i, run_one(&p, &dir, engines))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(usize, Outcome)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        all.sort_by_key(|(i, _)| *i);
        all
    });
    let mut failures = Vec::new();
    let (mut ran, mut refused) = (0, 0);
    println!(
        "{:>3} {:>6} {:>8} {:>7} {:>7} {:>8} {:>4} {:>5} {:>10}  outcome",
        "#", "mesh", "d [mm]", "rho_p", "rho_f", "mu", "ndf", "u/uc", "u* [m/s]"
    );
    for (i, o) in &results {
        let p = &cases[*i];
        let verdict = match o {
            Outcome::Refused(msg) => {
                refused += 1;
                if !(msg.contains("key `") && msg.contains("exceeds")) {
                    failures.push(format!("case {i}: refused without a limit: {msg}"));
                }
                let key = msg.split("key `").nth(1).and_then(|k| k.split('`').next());
                format!("refused ({})", key.unwrap_or("?"))
            }
            Outcome::Steady { p: pb, ergun } => {
                ran += 1;
                let rel = (pb - ergun).abs() / ergun;
                if rel.is_nan() || rel >= 0.03 {
                    failures.push(format!(
                        "case {i} {p:?}: p_bottom = {pb:.4e} Pa vs Ergun {ergun:.4e} Pa (rel {rel:.2e} >= 3 %)"
                    ));
                }
                format!("p_bottom/Ergun = {:.4}", pb / ergun)
            }
            Outcome::Quick(q) => {
                ran += 1;
                if !q {
                    failures.push(format!("case {i} {p:?}: no quick condition at 1.5 u*_c"));
                }
                format!("quick = {q}")
            }
            Outcome::Failed(msg) => {
                failures.push(format!("case {i} {p:?}: failed: {msg}"));
                format!("FAILED: {msg}")
            }
        };
        println!(
            "{:>3} {:>6} {:>8.3} {:>7.0} {:>7.1} {:>8.2e} {:>4} {:>5} {:>10.3e}  {}",
            i,
            format!("{:?}", p.geometry),
            p.d * 1e3,
            p.rho_p,
            p.rho_f,
            p.mu,
            p.ndf,
            p.load,
            p.u_star(),
            verdict
        );
    }
    println!(
        "{ran} ran, {refused} refused on {}/{}",
        engines.0, engines.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The sweep must exercise runs, not only refusals.
    assert!(
        ran >= cases.len() / 2,
        "only {ran} of {} cases ran",
        cases.len()
    );
}
