//! Size distributions of generated particles: radii drawn from a [`SizeDistribution`].
//!
//! * [`SizeDistribution::Uniform`]: uniform in [r_lo, r_hi] (by number). A uniform
//!   diameter in [d_lo, d_hi] is the uniform radius in [d_lo/2, d_hi/2] (SPEC §4.5:
//!   d in 0.95–1.0 mm; SPEC §4.6, 3D funnel: d in [0.8, 1.2]·d_m).
//! * [`SizeDistribution::Gaussian`]: normal with mean μ and standard deviation σ,
//!   restricted to [r_min, r_max] by [`Tails`]: `Resample` (the truncated normal: a draw
//!   outside the bounds is drawn again; default) or `Clip` (a draw outside is set to the
//!   nearer bound, which puts a finite fraction of the particles exactly on the bounds).
//!   SPEC §4.6 (2D hopper): μ = ½(r_min + r_max) and σ = r_max − r_min as printed, so the
//!   bounds lie ±σ/2 around the mean.
//! * [`SizeDistribution::List`]: given radii with exact counts (shuffled) or with
//!   fractions by number (each particle draws its radius with those probabilities).
//!
//! A radius is never ≤ 0: the case validation requires positive bounds.

use super::stream::Stream;
use crate::dem::setup::sphere_volume;

/// What a Gaussian does with a draw outside [min, max].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tails {
    /// Draw again: the normal truncated to [min, max].
    #[default]
    Resample,
    /// Set to the nearer bound.
    Clip,
}

/// A distribution of particle radii [m].
#[derive(Debug, Clone, PartialEq)]
pub enum SizeDistribution {
    /// Uniform in [lo, hi] (lo = hi: equal spheres).
    Uniform { lo: f64, hi: f64 },
    /// Normal N(mean, sd²) restricted to [min, max] (min ≤ mean ≤ max, sd > 0).
    Gaussian {
        mean: f64,
        sd: f64,
        min: f64,
        max: f64,
        tails: Tails,
    },
    /// Radii with exact counts: `counts[i]` particles of radius `radii[i]`.
    Counts { radii: Vec<f64>, counts: Vec<usize> },
    /// Radii with number fractions (probabilities, summing to 1).
    Fractions {
        radii: Vec<f64>,
        fractions: Vec<f64>,
    },
}

impl SizeDistribution {
    /// Smallest and largest radius the distribution can give.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            SizeDistribution::Uniform { lo, hi } => (*lo, *hi),
            SizeDistribution::Gaussian { min, max, .. } => (*min, *max),
            SizeDistribution::Counts { radii, .. } | SizeDistribution::Fractions { radii, .. } => {
                radii
                    .iter()
                    .fold((f64::INFINITY, 0.0), |(a, b), &r| (a.min(r), b.max(r)))
            }
        }
    }

    /// The fixed number of particles of a `Counts` list.
    pub fn fixed_count(&self) -> Option<usize> {
        match self {
            SizeDistribution::Counts { counts, .. } => Some(counts.iter().sum()),
            _ => None,
        }
    }

    /// Mean of r³ (exact for the uniform and the lists; the untruncated normal's
    /// moment for the Gaussian, used only as a first estimate) [m³].
    pub fn mean_cube(&self) -> f64 {
        match self {
            SizeDistribution::Uniform { lo, hi } => {
                if hi > lo {
                    (hi.powi(4) - lo.powi(4)) / (4.0 * (hi - lo))
                } else {
                    lo.powi(3)
                }
            }
            SizeDistribution::Gaussian { mean, sd, .. } => mean.powi(3) + 3.0 * mean * sd * sd,
            SizeDistribution::Counts { radii, counts } => {
                let n: usize = counts.iter().sum();
                radii
                    .iter()
                    .zip(counts)
                    .map(|(r, &c)| r.powi(3) * c as f64)
                    .sum::<f64>()
                    / n.max(1) as f64
            }
            SizeDistribution::Fractions { radii, fractions } => radii
                .iter()
                .zip(fractions)
                .map(|(r, f)| r.powi(3) * f)
                .sum(),
        }
    }

    /// One radius. `Counts` lists are not sampled one by one: use [`Self::draw`].
    pub fn sample(&self, s: &mut Stream) -> f64 {
        match self {
            SizeDistribution::Uniform { lo, hi } => s.range(*lo, *hi),
            SizeDistribution::Gaussian {
                mean,
                sd,
                min,
                max,
                tails,
            } => gaussian(s, *mean, *sd, *min, *max, *tails),
            SizeDistribution::Fractions { radii, fractions } => {
                let u = s.uniform();
                let mut acc = 0.0;
                for (r, f) in radii.iter().zip(fractions) {
                    acc += f;
                    if u < acc {
                        return *r;
                    }
                }
                *radii.last().expect("validated: a non-empty list")
            }
            SizeDistribution::Counts { radii, counts } => {
                // A single draw from the list's number distribution.
                let n: usize = counts.iter().sum();
                let mut k = s.index(n.max(1));
                for (r, &c) in radii.iter().zip(counts) {
                    if k < c {
                        return *r;
                    }
                    k -= c;
                }
                *radii.last().expect("validated: a non-empty list")
            }
        }
    }

    /// The radii of `count` particles, in draw order. A `Counts` list gives its exact
    /// multiset (its own count), shuffled.
    pub fn draw(&self, s: &mut Stream, count: usize) -> Vec<f64> {
        match self {
            SizeDistribution::Counts { radii, counts } => {
                let mut out = Vec::with_capacity(counts.iter().sum());
                for (r, &c) in radii.iter().zip(counts) {
                    out.extend(std::iter::repeat(*r).take(c));
                }
                s.shuffle(&mut out);
                out
            }
            _ => (0..count).map(|_| self.sample(s)).collect(),
        }
    }

    /// Radii drawn one by one until their total volume (4/3)π Σ r³ first reaches
    /// `volume` [m³]; the last radius is kept if that brings the total closer to the
    /// target than stopping before it. A `Counts` list gives its exact multiset.
    pub fn draw_volume(&self, s: &mut Stream, volume: f64) -> Vec<f64> {
        if self.fixed_count().is_some() {
            return self.draw(s, 0);
        }
        let mut out = Vec::new();
        let mut total = 0.0;
        while total < volume {
            let r = self.sample(s);
            let v = sphere_volume(r);
            if total + v - volume > volume - total {
                break;
            }
            total += v;
            out.push(r);
        }
        out
    }

    /// Radii drawn until the total cross-section area π Σ r² (a one-particle-thick
    /// layer seen along its normal) first reaches `area` [m²], as [`Self::draw_volume`].
    pub fn draw_area(&self, s: &mut Stream, area: f64) -> Vec<f64> {
        if self.fixed_count().is_some() {
            return self.draw(s, 0);
        }
        let mut out = Vec::new();
        let mut total = 0.0;
        while total < area {
            let r = self.sample(s);
            let a = std::f64::consts::PI * r * r;
            if total + a - area > area - total {
                break;
            }
            total += a;
            out.push(r);
        }
        out
    }
}

/// N(mean, sd²) restricted to [min, max] (min ≤ mean ≤ max).
///
/// `Resample` draws the exact truncated normal by rejection with one of two proposals,
/// whichever accepts more: normal draws (accepted when inside; used when the interval
/// is at least 2σ wide, acceptance ≥ P(0 < Z < 2) = 0.48) or uniform draws on
/// [min, max] accepted with probability exp(−(x − μ)²/(2σ²)) (narrower intervals,
/// acceptance ≥ ∫₀² e^{−t²/2} dt / 2 = 0.60). Either way no loop runs long.
fn gaussian(s: &mut Stream, mean: f64, sd: f64, min: f64, max: f64, tails: Tails) -> f64 {
    match tails {
        Tails::Clip => (mean + sd * s.normal()).clamp(min, max),
        Tails::Resample => {
            if max - min >= 2.0 * sd {
                loop {
                    let x = mean + sd * s.normal();
                    if (min..=max).contains(&x) {
                        return x;
                    }
                }
            } else {
                loop {
                    let x = s.range(min, max);
                    let t = (x - mean) / sd;
                    if s.uniform() < libm::exp(-0.5 * t * t) {
                        return x;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(r: &[f64]) -> (f64, f64) {
        let n = r.len() as f64;
        let m = r.iter().sum::<f64>() / n;
        let v = r.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    #[test]
    fn uniform_mean_and_spread() {
        let d = SizeDistribution::Uniform { lo: 1.0, hi: 3.0 };
        let r = d.draw(&mut Stream::new(5), 50_000);
        assert!(r.iter().all(|x| (1.0..=3.0).contains(x)));
        let (m, sd) = moments(&r);
        // Mean 2, sd 2/sqrt(12) = 0.577; standard error of the mean sd/sqrt(n) = 2.6e-3:
        // 4 standard errors. The sd to 1 %.
        assert!((m - 2.0).abs() < 4.0 * 0.577 / (50_000f64).sqrt(), "{m}");
        assert!((sd / (2.0 / 12f64.sqrt()) - 1.0).abs() < 0.01, "{sd}");
    }

    /// Mean and sd of N(μ, σ²) truncated to [μ − aσ, μ + aσ]: mean μ, variance
    /// σ²(1 − 2aφ(a)/(2Φ(a) − 1)).
    fn truncated_sd(a: f64, sd: f64, erf_a: f64) -> f64 {
        let phi = (-0.5 * a * a).exp() / (2.0 * std::f64::consts::PI).sqrt();
        sd * (1.0 - 2.0 * a * phi / erf_a).sqrt()
    }

    #[test]
    fn gaussian_as_printed_for_the_hopper() {
        // SPEC §4.6: r_min = 0.3, r_max = 0.33, mean 0.315, sd = r_max − r_min = 0.03:
        // bounds at ±0.5 sd. 2Φ(0.5) − 1 = erf(0.5/√2) = 0.382925.
        let d = SizeDistribution::Gaussian {
            mean: 0.315,
            sd: 0.03,
            min: 0.3,
            max: 0.33,
            tails: Tails::Resample,
        };
        let r = d.draw(&mut Stream::new(11), 40_000);
        assert!(r.iter().all(|x| (0.3..=0.33).contains(x)));
        let (m, sd) = moments(&r);
        let want_sd = truncated_sd(0.5, 0.03, 0.382_925);
        // Mean within 4 standard errors, sd within 2 %.
        assert!((m - 0.315).abs() < 4.0 * want_sd / 200.0, "{m}");
        assert!((sd / want_sd - 1.0).abs() < 0.02, "{sd} vs {want_sd}");
        // Clip puts 1 − 0.3829 = 61.7 % on the bounds (±4 standard errors of a
        // proportion, sqrt(p(1-p)/n) = 2.4e-3).
        let c = SizeDistribution::Gaussian {
            mean: 0.315,
            sd: 0.03,
            min: 0.3,
            max: 0.33,
            tails: Tails::Clip,
        };
        let r = c.draw(&mut Stream::new(11), 40_000);
        let on = r.iter().filter(|&&x| x == 0.3 || x == 0.33).count() as f64 / 40_000.0;
        assert!((on - 0.617_075).abs() < 4.0 * 2.4e-3, "{on}");
    }

    #[test]
    fn wide_gaussian_uses_normal_draws() {
        // Bounds at ±3 sd: 2Φ(3) − 1 = 0.997300.
        let d = SizeDistribution::Gaussian {
            mean: 1.0,
            sd: 0.1,
            min: 0.7,
            max: 1.3,
            tails: Tails::Resample,
        };
        let r = d.draw(&mut Stream::new(2), 40_000);
        let (m, sd) = moments(&r);
        let want = truncated_sd(3.0, 0.1, 0.997_300);
        assert!((m - 1.0).abs() < 4.0 * want / 200.0, "{m}");
        assert!((sd / want - 1.0).abs() < 0.02, "{sd} vs {want}");
    }

    #[test]
    fn lists_by_count_and_fraction() {
        let d = SizeDistribution::Counts {
            radii: vec![1.0, 2.0],
            counts: vec![30, 10],
        };
        let r = d.draw(&mut Stream::new(1), 0);
        assert_eq!(r.len(), 40);
        assert_eq!(r.iter().filter(|&&x| x == 2.0).count(), 10);
        let f = SizeDistribution::Fractions {
            radii: vec![1.0, 2.0],
            fractions: vec![0.75, 0.25],
        };
        let r = f.draw(&mut Stream::new(1), 40_000);
        let big = r.iter().filter(|&&x| x == 2.0).count() as f64 / 40_000.0;
        // Proportion 0.25, standard error sqrt(0.25·0.75/n) = 2.2e-3: 4 standard errors.
        assert!((big - 0.25).abs() < 4.0 * 2.2e-3, "{big}");
    }

    #[test]
    fn volume_target_is_met_to_one_particle() {
        let d = SizeDistribution::Uniform { lo: 1.0, hi: 2.0 };
        let target = 1000.0 * crate::dem::setup::sphere_volume(1.5);
        let r = d.draw_volume(&mut Stream::new(4), target);
        let v: f64 = r.iter().map(|&x| crate::dem::setup::sphere_volume(x)).sum();
        assert!((v - target).abs() <= crate::dem::setup::sphere_volume(2.0) / 2.0 + 1e-9);
    }
}
