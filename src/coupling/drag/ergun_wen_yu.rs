//! Ergun / Wen–Yu interaction coefficient (SPEC §1.4; dissertation Eqs. 3.4–3.7 / 6.4–6.7).
//!
//! ```text
//! Re = ρ_f n d |Ū_p − U| / μ                                          (Eq. 3.6)
//! n ≤ 0.8:  β/(1−n) = μ/(d² n) · [150 (1−n) + 1.75 Re]                 (Eq. 3.4)
//! n > 0.8:  β/(1−n) = (3/4) (C_D Re) μ n^(−2.7) / d²                   (Eq. 3.5)
//! C_D Re = 24 (1 + 0.15 Re^0.687)  for Re ≤ 1000,  0.43 Re above       (Eq. 3.7)
//! β = (1−n) · β/(1−n)
//! ```
//!
//! The switch at n = 0.8 is sharp, as in the original (SPEC §1.4). The Schiller–Naumann exponent
//! is the standard 0.687 (the dissertation prints 0.867, SPEC §6 erratum 1). Units: β in
//! kg m⁻³ s⁻¹.

use super::DragLaw;
use crate::coupling::Fluid;

/// Porosity above which the Wen–Yu branch is used.
pub const SWITCH_POROSITY: f64 = 0.8;

/// Ergun / Wen–Yu drag law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ErgunWenYu;

/// Particle Reynolds number Re = ρ_f n d |slip| / μ (Eq. 3.6).
pub fn reynolds(n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64 {
    fluid.density * n * d * slip.abs() / fluid.viscosity
}

/// C_D · Re (Schiller–Naumann, Eq. 3.7, in product form so that Re = 0 is regular).
pub fn cd_times_re(re: f64) -> f64 {
    if re <= 1000.0 {
        24.0 * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.43 * re
    }
}

impl DragLaw for ErgunWenYu {
    fn beta(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64 {
        (1.0 - n) * self.beta_over_solid_fraction(n, d, slip, fluid)
    }

    fn beta_over_solid_fraction(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64 {
        let re = reynolds(n, d, slip, fluid);
        let mu = fluid.viscosity;
        if n <= SWITCH_POROSITY {
            mu / (d * d * n) * (150.0 * (1.0 - n) + 1.75 * re)
        } else {
            0.75 * cd_times_re(re) * mu * n.powf(-2.7) / (d * d)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expanded_forms_of_spec() {
        // SPEC §1.4 expanded forms: β = 150 μ (1−n)²/(n d²) + 1.75 ρ (1−n)|s|/d (n ≤ 0.8) and
        // β = (3/4) C_D ρ (1−n)|s| n^(−1.7)/d (n > 0.8).
        let f = Fluid::water_table_6_1();
        let (d, s) = (1e-3, 0.01);
        for n in [0.3f64, 0.4764, 0.8] {
            let e = 150.0 * f.viscosity * (1.0 - n).powi(2) / (n * d * d)
                + 1.75 * f.density * (1.0 - n) * s / d;
            let b = ErgunWenYu.beta(n, d, s, &f);
            assert!((b - e).abs() < 1e-12 * e, "{n}: {b} {e}");
        }
        for n in [0.8000001f64, 0.9, 0.999] {
            let re = reynolds(n, d, s, &f);
            let cd = 24.0 * (1.0 + 0.15 * re.powf(0.687)) / re;
            let e = 0.75 * cd * f.density * (1.0 - n) * s * n.powf(-1.7) / d;
            let b = ErgunWenYu.beta(n, d, s, &f);
            assert!((b - e).abs() < 1e-12 * e, "{n}: {b} {e}");
        }
        // Sharp switch: at Re → 0 the branches differ by ≈ 12 % at n = 0.8 (SPEC §1.4).
        let lo = ErgunWenYu.beta_over_solid_fraction(0.8, d, 0.0, &f);
        let hi = ErgunWenYu.beta_over_solid_fraction(0.8 + 1e-12, d, 0.0, &f);
        let jump = (hi - lo).abs() / lo;
        assert!(jump > 0.10 && jump < 0.14, "{jump}");
        // High-Re branch: C_D = 0.43.
        assert!((cd_times_re(2000.0) / 2000.0 - 0.43).abs() < 1e-15);
        // Dilute limit is finite (no 0/0) and β → 0.
        assert!(ErgunWenYu
            .beta_over_solid_fraction(1.0, d, 0.0, &f)
            .is_finite());
        assert_eq!(ErgunWenYu.beta(1.0, d, 0.1, &f), 0.0);
    }
}
