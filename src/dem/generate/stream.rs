//! The random stream of the generators.
//!
//! A generator draws every random number from one [`Stream`]: the ChaCha8 stream cipher
//! (`rand_chacha::ChaCha8Rng`) keyed with the case seed (the 64-bit seed, little endian,
//! in the first 8 bytes of the 32-byte key, the rest zero; stream 0, counter 0). The
//! numbers are made from its 64-bit words with IEEE-754 operations that round the same
//! way on every machine:
//!
//! * uniform in [0, 1): the top 53 bits of a word times 2⁻⁵³;
//! * standard normal: Box–Muller, with `ln`, `cos` and `sin` from the pure-Rust `libm`
//!   crate (not the platform's C library, whose last bit may differ between systems).
//!
//! So the same seed gives bit for bit the same placement on every machine and every run.
//! A pour then runs the DEM, whose arithmetic is IEEE-754 too except the friction
//! coefficient tan φ of the case loader (the platform's C library): a poured assembly is
//! the same on every run, and on every machine with the same build and C library.
//! `rand_chacha` and `libm` are pinned to exact versions in `Cargo.toml`: a newer version
//! could change the stream (or the last bit of a logarithm) and so the assembly of a
//! given seed.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generators' source of random numbers (see the module documentation).
#[derive(Debug, Clone)]
pub struct Stream {
    rng: ChaCha8Rng,
    /// The second normal variate of the last Box–Muller pair.
    spare_normal: Option<f64>,
}

impl Stream {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        Stream {
            rng: ChaCha8Rng::from_seed(key),
            spare_normal: None,
        }
    }

    /// Uniform in [0, 1), 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi] (hi itself only by rounding).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo + (hi - lo) * self.uniform()).min(hi)
    }

    /// Uniform index in 0..n (n ≥ 1), without modulo bias (Lemire's widening multiply
    /// with rejection).
    pub fn index(&mut self, n: usize) -> usize {
        let n = n as u64;
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.rng.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as usize;
            }
        }
    }

    /// Standard normal variate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * libm::log(u1)).sqrt();
        let theta = 2.0 * std::f64::consts::PI * u2;
        self.spare_normal = Some(r * libm::sin(theta));
        r * libm::cos(theta)
    }

    /// Shuffle `items` in place (Fisher–Yates).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.index(i + 1);
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_of_a_seed_is_fixed() {
        // Pinned values: a change here means assemblies of a given seed changed (a new
        // rand_chacha or libm, or a change of the key layout).
        let mut s = Stream::new(7);
        let words: Vec<u64> = (0..3).map(|_| s.rng.next_u64()).collect();
        assert_eq!(
            words,
            [
                14095323943061994099,
                8595031940432502117,
                104676313501531310
            ]
        );
        let mut s = Stream::new(7);
        assert_eq!(s.uniform(), 0.764109042047738);
        assert_eq!(s.uniform(), 0.4659376151199609);
        assert_eq!(s.normal(), -0.03384148774157124);
        assert_eq!(s.normal(), 0.1011736369070573);
        assert_ne!(Stream::new(8).rng.next_u64(), words[0]);
    }

    #[test]
    fn uniform_and_normal_moments() {
        let mut s = Stream::new(1);
        let n = 200_000;
        let (mut m, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let x = s.uniform();
            assert!((0.0..1.0).contains(&x));
            m += x;
            m2 += x * x;
        }
        m /= n as f64;
        m2 /= n as f64;
        // Mean 1/2 with standard error sqrt(1/12/n) = 6.5e-4: 4 standard errors.
        assert!(
            (m - 0.5).abs() < 4.0 * (1.0 / 12.0 / n as f64).sqrt(),
            "{m}"
        );
        assert!((m2 - m * m - 1.0 / 12.0).abs() < 2e-3);
        let (mut m, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let z = s.normal();
            m += z;
            m2 += z * z;
        }
        m /= n as f64;
        m2 /= n as f64;
        // Mean 0 (standard error 1/sqrt(n) = 2.2e-3), variance 1 (standard error
        // sqrt(2/n) = 3.2e-3): 4 standard errors each.
        assert!(m.abs() < 4.0 / (n as f64).sqrt(), "{m}");
        assert!((m2 - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "{m2}");
    }

    #[test]
    fn index_is_in_range_and_shuffle_permutes() {
        let mut s = Stream::new(3);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            counts[s.index(5)] += 1;
        }
        // 10,000 expected each, standard deviation sqrt(n p (1-p)) = 89: 5 sigma.
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 450.0, "{counts:?}");
        }
        let mut v: Vec<usize> = (0..100).collect();
        s.shuffle(&mut v);
        assert_ne!(v, (0..100).collect::<Vec<_>>());
        v.sort_unstable();
        assert_eq!(v, (0..100).collect::<Vec<_>>());
    }
}
