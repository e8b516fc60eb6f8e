//! Binary logistic regression of 0/1 outcomes on one variable, by maximum likelihood: the
//! stability of an arch against the ratio d_m/d_throat in the sinkhole ensembles (SPEC §4.6,
//! the source's Table 5.2 analysed with JMP).
//!
//! Model: logit π(x) = ln(π/(1 − π)) = b0 + b1·x, π the probability of the outcome 1.
//!
//! * Fit: Newton–Raphson on the log-likelihood ℓ(b) = Σ yᵢ ln πᵢ + (1 − yᵢ) ln(1 − πᵢ)
//!   (gradient Xᵀ(y − π), information XᵀWX with W = diag πᵢ(1 − πᵢ)), from b = 0, halving a
//!   step that lowers ℓ, until the step is below 1e-12 of |b| (at most 100 iterations).
//! * Standard errors: the square roots of the diagonal of (XᵀWX)⁻¹ at the estimate.
//! * Likelihood-ratio test of b1 = 0: D = 2(ℓ − ℓ₀), ℓ₀ the log-likelihood of the constant
//!   model π = ȳ; p = P(χ²₁ > D) = erfc(√(D/2)).
//! * Inverse prediction: the x at which π = p, x_p = (logit p − b0)/b1 (d_50, d_95), its
//!   delta-method standard error, and its Fieller confidence interval, the set of x for
//!   which b0 + b1·x − logit p is not significantly different from 0:
//!   (b0 + b1 x − L)² ≤ z²(V₀₀ + 2x V₀₁ + x² V₁₁), bounded only when b1 is significant
//!   (b1² > z² V₁₁).
//!
//! Data that a threshold of x separates completely (every 0 below every 1, or the reverse)
//! have no finite maximum-likelihood estimate and are refused with that reason, as are
//! data with one outcome only.

use nalgebra::{Matrix2, Vector2};
use thiserror::Error;

/// Why the model cannot be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    #[error("{0} observations: the fit needs at least 3")]
    TooFew(usize),
    #[error("x has {x} values and y {y}: one outcome per value")]
    Lengths { x: usize, y: usize },
    #[error("observation {0} has a non-finite x")]
    NotFinite(usize),
    #[error("every outcome is {0}: the slope cannot be estimated")]
    OneOutcome(u8),
    #[error(
        "the outcomes are separated by x (every 0 at x <= {below}, every 1 at x >= {above}, or \
         the reverse): the maximum-likelihood slope is infinite; add runs in the transition"
    )]
    Separated { below: f64, above: f64 },
    #[error("Newton iterations did not converge in {0} steps")]
    NoConvergence(usize),
}

/// A fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct LogisticFit {
    /// Intercept b0 [-] and slope b1 [1/unit of x].
    pub b0: f64,
    pub b1: f64,
    /// Covariance of (b0, b1): (XᵀWX)⁻¹ at the estimate.
    pub covariance: [[f64; 2]; 2],
    /// ℓ at the estimate and of the constant model.
    pub log_likelihood: f64,
    pub null_log_likelihood: f64,
    /// Observations.
    pub n: usize,
    /// Newton iterations used.
    pub iterations: usize,
}

/// The x at which the fitted probability is `p`, with its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InversePrediction {
    /// The probability [-].
    pub p: f64,
    /// x_p = (logit p − b0)/b1.
    pub x: f64,
    /// Delta-method standard error of x_p.
    pub standard_error: f64,
    /// Fieller interval at the asked confidence; `None` when it is unbounded (b1 not
    /// significantly different from 0 at that level).
    pub interval: Option<(f64, f64)>,
}

fn logistic(t: f64) -> f64 {
    if t >= 0.0 {
        1.0 / (1.0 + (-t).exp())
    } else {
        let e = t.exp();
        e / (1.0 + e)
    }
}

/// ln(1 + eᵗ) without overflow.
fn softplus(t: f64) -> f64 {
    if t > 0.0 {
        t + (-t).exp().ln_1p()
    } else {
        t.exp().ln_1p()
    }
}

/// ℓ(b0, b1) = Σ yᵢ tᵢ − ln(1 + e^{tᵢ}), tᵢ = b0 + b1 xᵢ.
fn log_likelihood(x: &[f64], y: &[bool], b: Vector2<f64>) -> f64 {
    x.iter()
        .zip(y)
        .map(|(&xi, &yi)| {
            let t = b[0] + b[1] * xi;
            f64::from(u8::from(yi)) * t - softplus(t)
        })
        .sum()
}

/// The information matrix XᵀWX and the score Xᵀ(y − π) at `b`.
fn information_and_score(x: &[f64], y: &[bool], b: Vector2<f64>) -> (Matrix2<f64>, Vector2<f64>) {
    let mut info = Matrix2::zeros();
    let mut score = Vector2::zeros();
    for (&xi, &yi) in x.iter().zip(y) {
        let pi = logistic(b[0] + b[1] * xi);
        let w = pi * (1.0 - pi);
        let r = f64::from(u8::from(yi)) - pi;
        info[(0, 0)] += w;
        info[(0, 1)] += w * xi;
        info[(1, 1)] += w * xi * xi;
        score[0] += r;
        score[1] += r * xi;
    }
    info[(1, 0)] = info[(0, 1)];
    (info, score)
}

/// Fit logit π = b0 + b1·x to the outcomes `y` (true = 1) at `x`.
pub fn fit(x: &[f64], y: &[bool]) -> Result<LogisticFit, FitError> {
    if x.len() != y.len() {
        return Err(FitError::Lengths {
            x: x.len(),
            y: y.len(),
        });
    }
    let n = x.len();
    if n < 3 {
        return Err(FitError::TooFew(n));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(FitError::NotFinite(i));
    }
    let ones = y.iter().filter(|&&v| v).count();
    if ones == 0 || ones == n {
        return Err(FitError::OneOutcome(u8::from(ones == n)));
    }
    let range = |want: bool| {
        x.iter()
            .zip(y)
            .filter(|(_, &v)| v == want)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (&v, _)| {
                (lo.min(v), hi.max(v))
            })
    };
    let ((lo0, hi0), (lo1, hi1)) = (range(false), range(true));
    if hi0 <= lo1 {
        return Err(FitError::Separated {
            below: hi0,
            above: lo1,
        });
    }
    if hi1 <= lo0 {
        return Err(FitError::Separated {
            below: hi1,
            above: lo0,
        });
    }
    const MAX_ITER: usize = 100;
    let mut b = Vector2::zeros();
    let mut l = log_likelihood(x, y, b);
    for iter in 1..=MAX_ITER {
        let (info, score) = information_and_score(x, y, b);
        let Some(inv) = info.try_inverse() else {
            return Err(FitError::NoConvergence(iter));
        };
        let mut step = inv * score;
        let mut next = b + step;
        let mut ln = log_likelihood(x, y, next);
        let mut halvings = 0;
        while ln < l && halvings < 50 {
            step *= 0.5;
            next = b + step;
            ln = log_likelihood(x, y, next);
            halvings += 1;
        }
        b = next;
        l = ln;
        if step.norm() <= 1e-12 * b.norm().max(1.0) {
            let (info, _) = information_and_score(x, y, b);
            let cov = info.try_inverse().ok_or(FitError::NoConvergence(iter))?;
            let ybar = ones as f64 / n as f64;
            let null = ones as f64 * ybar.ln() + (n - ones) as f64 * (1.0 - ybar).ln();
            return Ok(LogisticFit {
                b0: b[0],
                b1: b[1],
                covariance: [[cov[(0, 0)], cov[(0, 1)]], [cov[(1, 0)], cov[(1, 1)]]],
                log_likelihood: l,
                null_log_likelihood: null,
                n,
                iterations: iter,
            });
        }
    }
    Err(FitError::NoConvergence(MAX_ITER))
}

/// Two-sided standard normal quantile z of `confidence` (0.95 → 1.95996…), by bisection
/// on erfc.
pub fn normal_quantile(confidence: f64) -> f64 {
    let tail = 1.0 - confidence;
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if libm::erfc(mid / std::f64::consts::SQRT_2) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl LogisticFit {
    /// Standard errors of b0 and b1.
    pub fn standard_errors(&self) -> (f64, f64) {
        (self.covariance[0][0].sqrt(), self.covariance[1][1].sqrt())
    }

    /// The fitted probability at `x`.
    pub fn probability(&self, x: f64) -> f64 {
        logistic(self.b0 + self.b1 * x)
    }

    /// Likelihood-ratio statistic D = 2(ℓ − ℓ₀) of b1 = 0 and its p-value P(χ²₁ > D).
    pub fn likelihood_ratio_test(&self) -> (f64, f64) {
        let d = (2.0 * (self.log_likelihood - self.null_log_likelihood)).max(0.0);
        (d, libm::erfc((d / 2.0).sqrt()))
    }

    /// The x at which π = `p` (0 < p < 1), with its delta-method standard error and its
    /// Fieller interval at `confidence` (e.g. 0.95).
    pub fn inverse_prediction(&self, p: f64, confidence: f64) -> InversePrediction {
        let l = (p / (1.0 - p)).ln();
        let [[v00, v01], [_, v11]] = self.covariance;
        let (b0, b1) = (self.b0, self.b1);
        let x = (l - b0) / b1;
        let standard_error = ((v00 + 2.0 * x * v01 + x * x * v11) / (b1 * b1)).sqrt();
        let z2 = normal_quantile(confidence).powi(2);
        // (b1² − z²V11) x² + 2[(b0 − L) b1 − z² V01] x + (b0 − L)² − z² V00 ≤ 0.
        let a = b1 * b1 - z2 * v11;
        let bh = (b0 - l) * b1 - z2 * v01;
        let c = (b0 - l).powi(2) - z2 * v00;
        let disc = bh * bh - a * c;
        let interval = (a > 0.0 && disc >= 0.0).then(|| {
            let r = disc.sqrt();
            ((-bh - r) / a, (-bh + r) / a)
        });
        InversePrediction {
            p,
            x,
            standard_error,
            interval,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// SPEC §4.6 Table 5.2 (70° funnel): d_m and the six runs at each.
    fn table_5_2() -> (Vec<f64>, Vec<bool>) {
        let rows: [(f64, [u8; 6]); 7] = [
            (0.2, [0, 0, 0, 0, 0, 0]),
            (0.5, [1, 1, 1, 1, 1, 1]),
            (0.35, [0, 0, 0, 0, 0, 0]),
            (0.425, [1, 1, 0, 0, 1, 0]),
            (0.4625, [1, 1, 1, 1, 1, 1]),
            (0.44375, [1, 0, 1, 0, 1, 1]),
            (0.453125, [1, 1, 1, 0, 0, 1]),
        ];
        let mut x = Vec::new();
        let mut y = Vec::new();
        for (d, runs) in rows {
            for r in runs {
                x.push(d);
                y.push(r == 1);
            }
        }
        (x, y)
    }

    #[test]
    fn table_5_2_gives_the_published_d50_and_d95() {
        let (x, y) = table_5_2();
        let f = fit(&x, &y).unwrap();
        // SPEC §4.6 [C]: b0 = −28.37, b1 = 65.94 1/m (to the printed digits).
        assert!((f.b0 - -28.37).abs() < 0.01, "b0 = {}", f.b0);
        assert!((f.b1 - 65.94).abs() < 0.01, "b1 = {}", f.b1);
        // The source: d_50 = 0.430, d_95 = 0.475 (issue 13: within 0.002).
        let d50 = f.inverse_prediction(0.5, 0.95);
        let d95 = f.inverse_prediction(0.95, 0.95);
        eprintln!("Table 5.2: {f:?}\n  d50 {d50:?}\n  d95 {d95:?}");
        assert!((d50.x - 0.430).abs() < 0.002, "d50 = {}", d50.x);
        assert!((d95.x - 0.475).abs() < 0.002, "d95 = {}", d95.x);
        // The intervals hold their estimate and widen towards the tail.
        let (lo, hi) = d95.interval.unwrap();
        assert!(lo < d95.x && d95.x < hi, "{d95:?}");
        let (lo50, hi50) = d50.interval.unwrap();
        assert!(hi - lo > hi50 - lo50, "{d50:?} {d95:?}");
        // The slope is far from 0.
        let (d, p) = f.likelihood_ratio_test();
        assert!(d > 20.0 && p < 1e-5, "D = {d}, p = {p}");
    }

    #[test]
    fn known_coefficients_are_recovered_within_their_standard_errors() {
        // 20,000 outcomes drawn from b0 = −10, b1 = 20 (x_50 = 0.5): each estimate within 4
        // of its own standard errors (a failure probability below 1e-4 per coefficient).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (b0, b1) = (-10.0, 20.0);
        let n = 20_000;
        let x: Vec<f64> = (0..n).map(|_| rng.gen::<f64>()).collect();
        let y: Vec<bool> = x
            .iter()
            .map(|&xi| rng.gen::<f64>() < logistic(b0 + b1 * xi))
            .collect();
        let f = fit(&x, &y).unwrap();
        let (s0, s1) = f.standard_errors();
        assert!((f.b0 - b0).abs() < 4.0 * s0, "b0 = {} ± {s0}", f.b0);
        assert!((f.b1 - b1).abs() < 4.0 * s1, "b1 = {} ± {s1}", f.b1);
        // The standard errors are those of this design (≈ 0.15 and 0.29 for n = 20,000).
        assert!(s0 > 0.05 && s0 < 0.5 && s1 > 0.1 && s1 < 1.0, "{s0} {s1}");
        let x50 = f.inverse_prediction(0.5, 0.95);
        let (lo, hi) = x50.interval.unwrap();
        assert!(lo < 0.5 && 0.5 < hi, "{x50:?}");
    }

    #[test]
    fn outcomes_independent_of_x_give_a_large_p_value() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let x: Vec<f64> = (0..400).map(|_| rng.gen::<f64>()).collect();
        let y: Vec<bool> = (0..400).map(|_| rng.gen::<f64>() < 0.4).collect();
        let f = fit(&x, &y).unwrap();
        let (_, p) = f.likelihood_ratio_test();
        assert!(p > 0.01, "p = {p} for outcomes drawn without x");
        // b1 is not significant: the interval of x_95 is unbounded.
        assert_eq!(f.inverse_prediction(0.95, 0.95).interval, None);
    }

    #[test]
    fn separated_or_one_sided_data_are_refused() {
        let x = [0.2, 0.3, 0.4, 0.5];
        let y = [false, false, true, true];
        assert!(matches!(fit(&x, &y), Err(FitError::Separated { .. })));
        let y = [true, true, false, false];
        assert!(matches!(fit(&x, &y), Err(FitError::Separated { .. })));
        assert_eq!(fit(&x, &[true; 4]), Err(FitError::OneOutcome(1)));
        assert_eq!(fit(&x, &[false; 4]), Err(FitError::OneOutcome(0)));
        assert!(matches!(
            fit(&x[..2], &[false, true]),
            Err(FitError::TooFew(2))
        ));
        assert!(matches!(
            fit(&[0.1, f64::NAN, 0.3], &[false, true, false]),
            Err(FitError::NotFinite(1))
        ));
        assert!(matches!(fit(&x, &[true]), Err(FitError::Lengths { .. })));
    }

    #[test]
    fn the_normal_quantile_is_the_familiar_one() {
        assert!((normal_quantile(0.95) - 1.959964).abs() < 1e-6);
        assert!((normal_quantile(0.90) - 1.644854).abs() < 1e-6);
    }
}
