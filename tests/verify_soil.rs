//! SPEC §4.3: the analytical laws of the 1D column. Every [C] number of the SPEC is reproduced
//! to its printed digits; the Crank–Nicolson solver converges to the Terzaghi series at second
//! order. The numbers come from `reference/upward_seepage/` and `reference/consolidation/`
//! (`reference.csv`: the source's tables; `reference.toml`: printed values and the values the
//! SPEC computes, `[[derived]]`, with their inputs); the column is Table 6.1 (`table_6_1`).

use std::f64::consts::PI;

use yadefoam::verify::reference_files::{Derived, ReferenceTable, ReferenceValues};
use yadefoam::verify::report::{Check, Report};
use yadefoam::verify::soil::*;

fn col() -> ColumnParams {
    ColumnParams::table_6_1()
}

fn seepage() -> ReferenceValues {
    ReferenceValues::load("upward_seepage").unwrap()
}

fn consolidation() -> ReferenceValues {
    ReferenceValues::load("consolidation").unwrap()
}

/// Table 6.2 (`reference/upward_seepage/reference.csv`): `quantity` (`uplift_mm`,
/// `p_bottom_pa`) in `column` (`analytical`, `yade_openfoam`, …) at u*.
fn table_6_2(quantity: &str, column: &str, u_star: f64) -> f64 {
    let t = ReferenceTable::load("upward_seepage").unwrap();
    let row = t
        .rows_where("quantity", quantity)
        .find(|r| (r.number("u_star_m_s").unwrap() - u_star).abs() < 1e-12)
        .unwrap_or_else(|| panic!("Table 6.2 has no {quantity} at u* = {u_star}"));
    row.number(column).unwrap()
}

/// The printed check of a `[[derived]]` value.
fn derived(r: &mut Report, d: &Derived, quantity: impl Into<String>, computed: f64) {
    r.push(
        Check::printed(quantity, d.value, computed, d.decimals, d.unit.clone())
            .with_note(d.note.clone()),
    );
}

/// The porosity of a `[[derived]]` entry: its input, else the cell porosity.
fn porosity(d: &Derived, c: &ColumnParams) -> f64 {
    d.inputs.get("porosity").copied().unwrap_or(c.porosity)
}

/// Height of the column of the same N spheres at porosity n.
fn height(c: &ColumnParams, n: f64) -> f64 {
    column_height(c.n_particles, c.particle_volume(), c.area, n)
}

/// Column height H of the SPEC tables (Table 6.1).
fn h0() -> f64 {
    col().height
}

#[test]
fn ergun_permeability_and_quick_condition() {
    let c = col();
    c.validate().unwrap();
    let (d, mu, rho, g) = (c.d, c.mu, c.rho_w, c.g);
    let (sp, co) = (seepage(), consolidation());
    let mut r = Report::new("SPEC §4.3 Ergun, permeability, quick condition");
    derived(
        &mut r,
        sp.derived_one("cell_porosity").unwrap(),
        "cell porosity n",
        c.porosity,
    );
    derived(
        &mut r,
        sp.derived_one("particle_volume").unwrap(),
        "particle volume V_p",
        c.particle_volume(),
    );
    derived(
        &mut r,
        sp.derived_one("buoyant_weight").unwrap(),
        "buoyant weight W'",
        c.buoyant_weight(),
    );
    // n = 0.4764, H = 0.1 m: the Ergun pressures the coupled runs should approach.
    for e in sp.derived("ergun_pressure_drop") {
        let (u, n) = (e.input("u_star").unwrap(), porosity(e, &c));
        let dp = ergun_pressure_drop(u, n, d, mu, rho, height(&c, n));
        derived(&mut r, e, format!("Ergun Δp(u*={u}, n={n:.4})"), dp);
    }
    // The analytical porosity (column height H = N V_p/((1−n)A) = 0.0990 m) reproduces the
    // printed analytical Table 6.2 pressure at u* = 0.005 m/s and the printed k_p.
    let na = sp.value("analytical_porosity").unwrap().value;
    for e in sp.derived("column_height") {
        let n = porosity(e, &c);
        derived(&mut r, e, format!("column height at n={n}"), height(&c, n));
    }
    let u = 0.005;
    let p_tab = table_6_2("p_bottom_pa", "analytical", u);
    r.push(Check::printed(
        format!("Ergun Δp(u*={u}, n={na}) vs Table 6.2 analytical"),
        p_tab,
        ergun_pressure_drop(u, na, d, mu, rho, height(&c, na)),
        1,
        "Pa",
    ));
    let k_p = sp.value("k_p").unwrap();
    r.push(Check::printed(
        format!("k_p Ergun (u*={u}, n={na})"),
        k_p.value,
        permeability_ergun(u, na, d, mu, rho, g),
        k_p.decimals.unwrap(),
        "m/s",
    ));
    for e in co.derived("permeability_kozeny_carman") {
        let n = porosity(e, &c);
        let k = permeability_kozeny_carman(n, d, mu, rho, g);
        derived(&mut r, e, format!("k_p Kozeny–Carman (n={n})"), k);
    }
    // k_p = u*/i must hold identically (Eq. 6.13 from 6.11–6.12).
    let dp = ergun_pressure_drop(u, na, d, mu, rho, h0());
    let i = hydraulic_gradient(dp, rho, g, h0());
    r.push(Check::relative(
        "k_p = u*/i identity",
        u / i,
        permeability_ergun(u, na, d, mu, rho, g),
        1e-14,
        "m/s",
    ));
    let dpc = buoyant_weight_per_area(c.n_particles, c.particle_volume(), c.rho_s, rho, g, c.area);
    derived(
        &mut r,
        sp.derived_one("buoyant_weight_per_area").unwrap(),
        "quick Δp_c",
        dpc,
    );
    let critical: Vec<&Derived> = sp.derived("critical_superficial_velocity").collect();
    assert_eq!(critical.len(), 3);
    for e in critical {
        // Each porosity with its own column height (the same N spheres).
        let n = porosity(e, &c);
        let h = height(&c, n);
        let u = critical_superficial_velocity(n, d, mu, rho, h, dpc);
        derived(&mut r, e, format!("u*_c (n={n:.4})"), u);
        // The root really balances Ergun against the buoyant weight.
        r.push(Check::relative(
            format!("Ergun(u*_c) = Δp_c (n={n:.4})"),
            dpc,
            ergun_pressure_drop(u, n, d, mu, rho, h),
            1e-12,
            "Pa",
        ));
    }
    // The printed "i_c ≈ 0.87" holds at the analytical porosity 0.4713; at the cell porosity
    // 0.4764 the same formula gives 0.864, which equals Δp_c/(ρ_w g H) with H = 0.1 m.
    for e in sp.derived("critical_gradient") {
        let n = porosity(e, &c);
        derived(
            &mut r,
            e,
            format!("critical gradient i_c (n={n})"),
            critical_gradient(c.rho_s, rho, n),
        );
    }
    r.push(Check::relative(
        "i_c (n=0.4764) = Δp_c/(ρ g H)",
        hydraulic_gradient(dpc, rho, g, h0()),
        critical_gradient(c.rho_s, rho, c.porosity),
        1e-12,
        "-",
    ));
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn chain_compressibility_and_consolidation_coefficient() {
    let c = col();
    let (sp, co) = (seepage(), consolidation());
    let mut r = Report::new("SPEC §4.3 m_v, C_v, chain formulas");
    let settle = chain_self_weight_settlement(c.n_particles, c.buoyant_weight(), c.k_n);
    derived(
        &mut r,
        sp.derived_one("chain_self_weight_settlement").unwrap(),
        "self-weight settlement",
        settle,
    );
    let mv = mv_from_settlement(settle, c.height, c.porosity, c.rho_s, c.rho_w, c.g);
    let mv_c = mv_chain(c.n_particles, c.k_n, c.area, c.height);
    derived(
        &mut r,
        sp.derived_one("m_v").unwrap(),
        "m_v (Eqs. 6.16–6.18)",
        mv,
    );
    // "[C, exact]": with n = 1 − π/6 the two forms coincide to rounding.
    r.push(Check::relative(
        "m_v = (N+1)A/(kH0)",
        mv_c,
        mv,
        1e-12,
        "m²/N",
    ));
    for e in sp
        .derived("consolidation_coefficient")
        .chain(co.derived("consolidation_coefficient"))
    {
        let k_p = e.input("k_p").unwrap();
        let cv = consolidation_coefficient(k_p, c.rho_w, c.g, mv_c);
        derived(&mut r, e, format!("C_v = {k_p}/(ρ g m_v)"), cv);
    }
    // Chain uplift with the YADE–OpenFOAM bottom pressures of Table 6.2 (SPEC §3.2(c)).
    for e in sp.derived("chain_uplift_at_yade_openfoam_pressure") {
        let dp = table_6_2("p_bottom_pa", "yade_openfoam", e.input("u_star").unwrap());
        let s = chain_uplift(c.n_particles, c.area, dp, c.k_n);
        derived(&mut r, e, format!("chain uplift at {dp} Pa"), s);
    }
    // Exact: (N+1) A/(2k).
    r.push(Check::relative(
        "chain uplift per Pa",
        sp.derived_one("chain_uplift_per_pa").unwrap().value,
        chain_uplift(c.n_particles, c.area, 1.0, c.k_n),
        1e-12,
        "m/Pa",
    ));
    // Continuum s_∞ = m_v Δp H / 2 with the printed analytical Δp and H ≈ 0.0990 m, the
    // height of the column at the analytical porosity 0.4713 (0.09904 m).
    for e in sp.derived("final_uplift_at_analytical_pressure") {
        let dp = table_6_2("p_bottom_pa", "analytical", e.input("u_star").unwrap());
        let n = porosity(e, &c);
        let s = seepage_final_uplift(mv_c, dp, height(&c, n));
        derived(&mut r, e, format!("s_∞ at {dp} Pa, H(n={n})"), s);
    }
    // Consolidation: S_c = m_v H P0 and the chain value N F / k, with the case's surcharge.
    let case = yadefoam::reference::load("consolidation", &[]).unwrap();
    let p0 = case.coupled.unwrap().surcharge.unwrap().pressure;
    derived(
        &mut r,
        co.derived_one("final_settlement_continuum").unwrap(),
        "S_c = m_v H P0",
        mv_c * c.height * p0,
    );
    derived(
        &mut r,
        co.derived_one("final_settlement_chain").unwrap(),
        "chain settlement N F/k",
        chain_settlement(c.n_particles, p0 * c.area, c.k_n),
    );
    let cv = sp.value("c_v").unwrap().value;
    for e in sp.derived("time_factor") {
        let t = e.input("t").unwrap();
        derived(
            &mut r,
            e,
            format!("T_v(t={t}, C_v={cv})"),
            time_factor(cv, t, c.height),
        );
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn seepage_transient_reference_fractions() {
    let sp = seepage();
    let cv = sp.value("c_v").unwrap().value;
    let h = h0();
    let mut r = Report::new(format!("SPEC §4.3(a) reference fractions (C_v = {cv})"));
    let table = ReferenceTable::load("upward_seepage").unwrap();
    let mut times = Vec::new();
    for (quantity, name, fraction) in [
        (
            "s_over_s_inf",
            "s/s_∞",
            seepage_uplift_fraction as fn(f64) -> f64,
        ),
        ("p_bottom_over_dp", "p_b/Δp", seepage_bottom_fraction),
    ] {
        for row in table.rows_where("quantity", quantity) {
            let t = row.number("t_s").unwrap();
            let printed = row.printed("analytical").unwrap();
            let tv = time_factor(cv, t, h);
            r.push(Check::printed(
                format!("{name} at t={t}"),
                printed.value,
                fraction(tv),
                printed.decimals,
                "-",
            ));
            times.push(t);
        }
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    assert_eq!(times.len(), 6, "{times:?}");
    for t in times {
        let tv = time_factor(cv, t, h);
        // The profile at ζ = H equals the bottom fraction (series identity).
        r.push(Check::absolute(
            format!("p(H,t)/Δp profile at t={t}"),
            seepage_bottom_fraction(tv),
            seepage_pressure_fraction(1.0, tv),
            1e-15,
            "-",
        ));
        // s/s_∞ = (2/H) ∫ p dζ / Δp: integrate the profile (Simpson, 2000 panels).
        let integral = simpson(|x| seepage_pressure_fraction(x, tv));
        r.push(Check::absolute(
            format!("s/s_∞ = 2∫p/Δp at t={t}"),
            seepage_uplift_fraction(tv),
            2.0 * integral,
            1e-9,
            "-",
        ));
    }
    // The t = 0.01 s bottom pressure ≈ 116 Pa with the analytical Δp = 217.0 Pa.
    for e in sp.derived("seepage_bottom_pressure") {
        let t = e.input("t").unwrap();
        let dp = table_6_2("p_bottom_pa", "analytical", e.input("u_star").unwrap());
        let p = dp * seepage_bottom_fraction(time_factor(cv, t, h));
        derived(&mut r, e, format!("p_bottom({t} s)"), p);
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

/// ∫₀¹ f by Simpson's rule over 2000 panels.
fn simpson(f: impl Fn(f64) -> f64) -> f64 {
    let n = 2000;
    (0..=n)
        .map(|k| {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(k as f64 / n as f64)
        })
        .sum::<f64>()
        / (3.0 * n as f64)
}

#[test]
fn terzaghi_consolidation_values() {
    let co = consolidation();
    let cv = co.value("c_v").unwrap().value;
    let h = h0();
    let table = ReferenceTable::load("consolidation").unwrap();
    let rows: Vec<_> = table.rows().collect();
    let t0 = rows
        .iter()
        .find(|r| r.number("Tv").unwrap() == 0.0)
        .expect("a T_v = 0 row")
        .number("t_s")
        .unwrap();
    let mut r = Report::new(format!("SPEC §4.3(b) Terzaghi (C_v = {cv}, offset {t0} s)"));
    // The pressure columns `p_over_P0_at_zeta_<ζ [m]>`, ζ the depth below the drained top.
    let zetas = ["p_over_P0_at_zeta_0.05", "p_over_P0_at_zeta_0.10"];
    for row in &rows {
        let t = row.number("t_s").unwrap();
        let tv = time_factor(cv, t - t0, h);
        r.push(Check::absolute(
            format!("T_v at t={t}"),
            row.number("Tv").unwrap(),
            tv,
            1e-12,
            "-",
        ));
        let uz = row.printed("Uz_terzaghi").unwrap();
        r.push(Check::printed(
            format!("U_z at t={t}"),
            uz.value,
            terzaghi_degree(tv),
            uz.decimals,
            "-",
        ));
        let bottom = row.printed(zetas[1]).unwrap();
        for column in zetas {
            let zeta: f64 = column.rsplit('_').next().unwrap().parse().unwrap();
            let p = terzaghi_pressure(zeta / h, tv);
            let printed = row.printed(column).unwrap();
            let name = format!("p/P0(ζ={zeta}) at t={t}");
            if row.is_typo(column) {
                // A typo of the source (reference.csv marks it): at this T_v the series is a
                // single mode (the next is e^{−2π²T_v} smaller), so p(ζ)/p(H) = sin(πζ/2H)
                // and the printed p(H) fixes p(ζ) to its last digit times the mode shape.
                assert!((-2.0 * PI * PI * tv).exp() < 1e-6, "T_v = {tv}");
                let shape = (PI / 2.0 * zeta / h).sin();
                let half = 0.5 * 10f64.powi(-bottom.decimals);
                r.push(
                    Check::absolute(name, bottom.value * shape, p, half * shape + 1e-7, "-")
                        .with_note(
                        "printed value is a typo; reference from printed p(H) and the mode shape",
                    ),
                );
                eprintln!(
                    "SPEC erratum: p/P0(ζ={zeta}, T_v={tv}) printed {}, computed {p:.5}",
                    printed.value
                );
            } else {
                r.push(Check::printed(
                    name,
                    printed.value,
                    p,
                    printed.decimals,
                    "-",
                ));
            }
        }
    }
    // Small-time limit U_z → 2√(T/π) (semi-infinite column).
    let tv = 1e-4;
    r.push(Check::relative(
        "U_z(1e-4) vs 2√(T/π)",
        2.0 * (tv / PI).sqrt(),
        terzaghi_degree(tv),
        1e-10,
        "-",
    ));
    // U_z equals 1 − mean pressure.
    for tv in [0.05, 0.25, 0.75] {
        let mean = simpson(|x| terzaghi_pressure(x, tv));
        r.push(Check::absolute(
            format!("U_z = 1 − mean p at T={tv}"),
            terzaghi_degree(tv),
            1.0 - mean,
            1e-9,
            "-",
        ));
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn crank_nicolson_converges_to_series() {
    // The consolidation and seepage coefficients of the SPEC tables.
    let cv = consolidation().value("c_v").unwrap().value;
    let cv_seepage = seepage().value("c_v").unwrap().value;
    let h = h0();
    let t_end = 0.01; // T_v = 0.25
    let tv = time_factor(cv, t_end, h);
    let mut errs = Vec::new();
    for (cells, steps) in [(50usize, 100usize), (100, 200), (200, 400)] {
        let p = crank_nicolson(
            cv,
            h,
            cells,
            1.0,
            BottomBoundary::NoFlux,
            t_end / steps as f64,
            steps,
        )
        .unwrap();
        let err = p
            .iter()
            .enumerate()
            .map(|(j, pj)| (pj - terzaghi_pressure(j as f64 / cells as f64, tv)).abs())
            .fold(0.0, f64::max);
        let u_fd = 1.0 - trapezoid_mean(&p);
        println!("CN {cells} cells, {steps} steps: max |p − series| = {err:.3e}, U_z = {u_fd:.6}");
        errs.push(err);
    }
    // Second order: halving dz and dt divides the error by ≈ 4 (accept ≥ 3.5).
    assert!(
        errs[0] / errs[1] > 3.5 && errs[1] / errs[2] > 3.5,
        "{errs:?}"
    );
    // Absolute accuracy on the finest grid: 1e-5 of P0 (measured error is well below).
    assert!(errs[2] < 1e-5, "{errs:?}");

    // Seepage transient with the flux bottom condition (G = 1, so Δp = G H).
    let tv = time_factor(cv_seepage, 0.01, h);
    let (cells, steps) = (200usize, 400usize);
    let p = crank_nicolson(
        cv_seepage,
        h,
        cells,
        0.0,
        BottomBoundary::Gradient { g: 1.0 },
        0.01 / steps as f64,
        steps,
    )
    .unwrap();
    let err = p
        .iter()
        .enumerate()
        .map(|(j, pj)| (pj / h - seepage_pressure_fraction(j as f64 / cells as f64, tv)).abs())
        .fold(0.0, f64::max);
    println!("CN seepage: max |p/Δp − series| = {err:.3e}");
    assert!(err < 1e-5, "{err}");
}
