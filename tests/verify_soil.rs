//! SPEC §4.3: the analytical laws of the 1D column. Every [C] number of the SPEC is reproduced
//! to its printed digits; the Crank–Nicolson solver converges to the Terzaghi series at second
//! order.

use std::f64::consts::PI;

use yadefoam::verify::report::{Check, Report};
use yadefoam::verify::soil::*;

fn col() -> ColumnParams {
    ColumnParams::table_6_1()
}

#[test]
fn ergun_permeability_and_quick_condition() {
    let c = col();
    c.validate().unwrap();
    let (d, mu, rho, g) = (c.d, c.mu, c.rho_w, c.g);
    let mut r = Report::new("SPEC §4.3 Ergun, permeability, quick condition");
    r.push(Check::printed(
        "cell porosity n",
        0.4764,
        c.porosity,
        4,
        "-",
    ));
    r.push(Check::printed(
        "particle volume V_p",
        5.236e-10,
        c.particle_volume(),
        13,
        "m³",
    ));
    r.push(Check::printed(
        "buoyant weight W'",
        8.472e-6,
        c.buoyant_weight(),
        9,
        "N",
    ));
    // n = 0.4764, H = 0.1 m: the Ergun pressures the coupled runs should approach.
    for (u, dp) in [(0.005, 208.3), (0.010, 459.0)] {
        r.push(Check::printed(
            format!("Ergun Δp(u*={u}, n=0.4764)"),
            dp,
            ergun_pressure_drop(u, c.porosity, d, mu, rho, 0.1),
            1,
            "Pa",
        ));
    }
    // n = 0.4713 (column height H = N V_p/((1−n)A) = 0.0990 m) reproduces the printed
    // analytical 217.0 Pa and k_p = 0.0224 m/s.
    let h4713 = column_height(c.n_particles, c.particle_volume(), c.area, 0.4713);
    r.push(Check::printed(
        "column height at n=0.4713",
        0.0990,
        h4713,
        4,
        "m",
    ));
    r.push(Check::printed(
        "Ergun Δp(u*=0.005, n=0.4713)",
        217.0,
        ergun_pressure_drop(0.005, 0.4713, d, mu, rho, h4713),
        1,
        "Pa",
    ));
    r.push(Check::printed(
        "k_p Ergun (u*=0.005, n=0.4713)",
        0.0224,
        permeability_ergun(0.005, 0.4713, d, mu, rho, g),
        4,
        "m/s",
    ));
    r.push(Check::printed(
        "k_p Kozeny–Carman (n=0.4710)",
        0.0248,
        permeability_kozeny_carman(0.4710, d, mu, rho, g),
        4,
        "m/s",
    ));
    // k_p = u*/i must hold identically (Eq. 6.13 from 6.11–6.12).
    let dp = ergun_pressure_drop(0.005, 0.4713, d, mu, rho, 0.1);
    let i = hydraulic_gradient(dp, rho, g, 0.1);
    r.push(Check::relative(
        "k_p = u*/i identity",
        0.005 / i,
        permeability_ergun(0.005, 0.4713, d, mu, rho, g),
        1e-14,
        "m/s",
    ));
    let dpc = buoyant_weight_per_area(c.n_particles, c.particle_volume(), c.rho_s, rho, g, c.area);
    r.push(Check::printed("quick Δp_c", 847.2, dpc, 1, "Pa"));
    for (n, uc) in [(c.porosity, 0.0165), (0.4742, 0.0163), (0.4713, 0.0160)] {
        // Each porosity with its own column height (the same N spheres).
        let h = column_height(c.n_particles, c.particle_volume(), c.area, n);
        let u = critical_superficial_velocity(n, d, mu, rho, h, dpc);
        r.push(Check::printed(format!("u*_c (n={n:.4})"), uc, u, 4, "m/s"));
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
    r.push(Check::printed(
        "critical gradient i_c (n=0.4713)",
        0.87,
        critical_gradient(c.rho_s, rho, 0.4713),
        2,
        "-",
    ));
    r.push(Check::relative(
        "i_c (n=0.4764) = Δp_c/(ρ g H)",
        hydraulic_gradient(dpc, rho, g, 0.1),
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
    let mut r = Report::new("SPEC §4.3 m_v, C_v, chain formulas");
    let settle = chain_self_weight_settlement(c.n_particles, c.buoyant_weight(), c.k_n);
    r.push(Check::printed(
        "self-weight settlement",
        0.428e-3,
        settle,
        6,
        "m",
    ));
    let mv = mv_from_settlement(settle, c.height, c.porosity, c.rho_s, c.rho_w, c.g);
    let mv_c = mv_chain(c.n_particles, c.k_n, c.area, c.height);
    r.push(Check::printed(
        "m_v (Eqs. 6.16–6.18)",
        1.01e-5,
        mv,
        7,
        "m²/N",
    ));
    // "[C, exact]": with n = 1 − π/6 the two forms coincide to rounding.
    r.push(Check::relative(
        "m_v = (N+1)A/(kH0)",
        mv_c,
        mv,
        1e-12,
        "m²/N",
    ));
    r.push(Check::printed(
        "C_v = 0.0248/(ρ g m_v)",
        0.2504,
        consolidation_coefficient(0.0248, c.rho_w, c.g, mv_c),
        4,
        "m²/s",
    ));
    r.push(Check::printed(
        "C_v = 0.0224/(ρ g m_v)",
        0.2262,
        consolidation_coefficient(0.0224, c.rho_w, c.g, mv_c),
        4,
        "m²/s",
    ));
    // Chain uplift with the YADE–OpenFOAM bottom pressures (SPEC §3.2(c)).
    for (dp, s) in [(210.3, 0.1062e-3), (461.5, 0.2331e-3)] {
        r.push(Check::printed(
            format!("chain uplift at {dp} Pa"),
            s,
            chain_uplift(c.n_particles, c.area, dp, c.k_n),
            7,
            "m",
        ));
    }
    r.push(Check::relative(
        "chain uplift per Pa",
        5.05e-7,
        chain_uplift(c.n_particles, c.area, 1.0, c.k_n),
        1e-12,
        "m/Pa",
    ));
    // Continuum s_∞ = m_v Δp H / 2 with the printed analytical Δp and H ≈ 0.0990 m, the
    // height of the column at the analytical porosity 0.4713 (0.09904 m).
    let h4713 = column_height(c.n_particles, c.particle_volume(), c.area, 0.4713);
    for (dp, s) in [(217.0, 0.1085e-3), (476.1, 0.2381e-3)] {
        r.push(Check::printed(
            format!("s_∞ at {dp} Pa, H(n=0.4713)"),
            s,
            seepage_final_uplift(mv_c, dp, h4713),
            7,
            "m",
        ));
    }
    // Consolidation: S_c = m_v H P0 and the chain value N F / k.
    r.push(Check::printed(
        "S_c = m_v H P0",
        2.02e-4,
        mv_c * 0.1 * 200.0,
        6,
        "m",
    ));
    r.push(Check::printed(
        "chain settlement N F/k",
        2.00e-4,
        chain_settlement(c.n_particles, 200.0 * c.area, c.k_n),
        6,
        "m",
    ));
    r.push(Check::printed(
        "T_v(t=0.03, C_v=0.224)",
        0.672,
        time_factor(0.224, 0.03, 0.1),
        3,
        "-",
    ));
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn seepage_transient_reference_fractions() {
    let mut r = Report::new("SPEC §4.3(a) reference fractions (C_v = 0.224)");
    let rows = [
        (0.01, 0.406, 0.533),
        (0.02, 0.658, 0.732),
        (0.03, 0.803, 0.846),
        (0.06, 0.963, 0.971),
        (0.10, 0.996, 0.997),
        (0.30, 1.000, 1.000),
    ];
    for (t, s, pb) in rows {
        let tv = time_factor(0.224, t, 0.1);
        r.push(Check::printed(
            format!("s/s_∞ at t={t}"),
            s,
            seepage_uplift_fraction(tv),
            3,
            "-",
        ));
        r.push(Check::printed(
            format!("p_b/Δp at t={t}"),
            pb,
            seepage_bottom_fraction(tv),
            3,
            "-",
        ));
        // The profile at ζ = H equals the bottom fraction (series identity).
        r.push(Check::absolute(
            format!("p(H,t)/Δp profile at t={t}"),
            seepage_bottom_fraction(tv),
            seepage_pressure_fraction(1.0, tv),
            1e-15,
            "-",
        ));
        // s/s_∞ = (2/H) ∫ p dζ / Δp: integrate the profile (Simpson, 2000 panels).
        let n = 2000;
        let mut integral = 0.0;
        for k in 0..=n {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            integral += w * seepage_pressure_fraction(k as f64 / n as f64, tv);
        }
        integral /= 3.0 * n as f64;
        r.push(Check::absolute(
            format!("s/s_∞ = 2∫p/Δp at t={t}"),
            seepage_uplift_fraction(tv),
            2.0 * integral,
            1e-9,
            "-",
        ));
    }
    // The t = 0.01 s bottom pressure ≈ 116 Pa with Δp = 217.0 Pa.
    r.push(Check::printed(
        "p_bottom(0.01 s)",
        116.0,
        217.0 * seepage_bottom_fraction(time_factor(0.224, 0.01, 0.1)),
        0,
        "Pa",
    ));
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn terzaghi_consolidation_values() {
    let mut r = Report::new("SPEC §4.3(b) Terzaghi (C_v = 0.25, offset 0.0055 s)");
    let rows = [
        (0.0055, 0.0, 0.000, [1.0, 1.0]),
        (0.0155, 0.25, 0.562, [0.487, 0.685]),
        (0.0255, 0.5, 0.764, [0.262, 0.371]),
        (0.0355, 0.75, 0.873, [0.142, 0.200]),
    ];
    for (t, tv_printed, uz, p) in rows {
        let tv = time_factor(0.25, t - 0.0055, 0.1);
        r.push(Check::absolute(
            format!("T_v at t={t}"),
            tv_printed,
            tv,
            1e-12,
            "-",
        ));
        r.push(Check::printed(
            format!("U_z at t={t}"),
            uz,
            terzaghi_degree(tv),
            3,
            "-",
        ));
        let mid = terzaghi_pressure(0.5, tv);
        if t == 0.0355 {
            // SPEC prints 0.142, but at T_v = 0.75 the series is a single mode to 2e-8, so
            // p(H/2)/p(H) = sin(π/4) and the printed p(H) = 0.200 ± 0.0005 fixes
            // p(H/2) = 0.1414 ± 0.00036: the printed 0.142 is a typo for 0.141.
            let refv = 0.200 * (PI / 4.0).sin();
            r.push(
                Check::absolute(
                    format!("p/P0(ζ=0.05) at t={t}"),
                    refv,
                    mid,
                    0.0005 * (PI / 4.0).sin() + 1e-7,
                    "-",
                )
                .with_note(
                    "printed 0.142 is a typo; reference from printed p(H) and the mode shape",
                ),
            );
            eprintln!("SPEC erratum: p/P0(ζ=0.05, T_v=0.75) printed 0.142, computed {mid:.5}");
        } else {
            r.push(Check::printed(
                format!("p/P0(ζ=0.05) at t={t}"),
                p[0],
                mid,
                3,
                "-",
            ));
        }
        r.push(Check::printed(
            format!("p/P0(ζ=0.1) at t={t}"),
            p[1],
            terzaghi_pressure(1.0, tv),
            3,
            "-",
        ));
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
    let n = 2000;
    for tv in [0.05, 0.25, 0.75] {
        let mean: f64 = (0..=n)
            .map(|k| {
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * terzaghi_pressure(k as f64 / n as f64, tv)
            })
            .sum::<f64>()
            / (3.0 * n as f64);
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
    let (cv, h) = (0.25, 0.1);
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
    let tv = time_factor(0.224, 0.01, h);
    let (cells, steps) = (200usize, 400usize);
    let p = crank_nicolson(
        0.224,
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
