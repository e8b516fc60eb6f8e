//! Arithmetic on one contact or on four at once, with the same bits.
//!
//! The contact kernels (the sphere–sphere geometry, the contact-point velocities and
//! torques, the contact laws) are written once, generic over [`Real`]: `f64` for one
//! contact, [`wide::f64x4`] for four contacts in the lanes of one register (AVX when the
//! build targets it, two SSE2 halves otherwise). Every lane performs exactly the
//! operations the scalar code performs, in the same order — addition, subtraction,
//! multiplication, division and square root are correctly rounded in IEEE 754, lane by
//! lane — and a branch of the scalar code becomes a [`Real::select`] of the two results,
//! which picks one of them unchanged. So a contact resolved in a lane of four gives the
//! bits it gives alone. Two things the kernels must not use: a unary minus on a lane
//! (`wide` computes it as 0 − x, which differs from −x at x = +0; [`Real::neg`] is exact),
//! and any fused or reassociated form.
//!
//! [`V3`] is a 3-vector of such values with the operations of `nalgebra`'s `Vector3` in
//! `nalgebra`'s order (dot = (x·x' + y·y') + z·z', its cross product), so the scalar
//! instantiation gives the bits the `nalgebra` code gave.

use std::ops::{Add, Div, Mul, Sub};

use nalgebra::Vector3;
use wide::{f64x4, CmpGt};

/// Contacts per batch of the DEM step (a multiple of the four lanes).
pub const BATCH: usize = 32;

/// One value per contact: `f64` (one contact) or `f64x4` (four).
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// A condition per lane.
    type Mask: Copy;
    fn splat(v: f64) -> Self;
    fn sqrt(self) -> Self;
    /// self > o (false for NaN).
    fn gt(self, o: Self) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `t` where `m` holds, else `f`, lane by lane.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
    /// −x exactly (x · (−1) is exact and keeps the sign of zero as negation does).
    #[inline(always)]
    fn neg(self) -> Self {
        self * Self::splat(-1.0)
    }
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn select(m: bool, t: Self, f: Self) -> Self {
        if m {
            t
        } else {
            f
        }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
}

impl Real for f64x4 {
    type Mask = f64x4;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x4::splat(v)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> f64x4 {
        self.cmp_gt(o)
    }
    #[inline(always)]
    fn and(a: f64x4, b: f64x4) -> f64x4 {
        a & b
    }
    #[inline(always)]
    fn select(m: f64x4, t: Self, f: Self) -> Self {
        m.blend(t, f)
    }
}

/// A 3-vector of [`Real`] values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Real> V3<T> {
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
    #[inline(always)]
    pub fn zeros() -> Self {
        let z = T::splat(0.0);
        V3 { x: z, y: z, z }
    }
    /// (x·x' + y·y') + z·z' (`nalgebra`'s order).
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// The dot product with itself.
    #[inline(always)]
    pub fn norm_squared(self) -> T {
        self.dot(self)
    }
    /// `nalgebra`'s cross product.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    /// Each component times `k`.
    #[inline(always)]
    pub fn scale(self, k: T) -> Self {
        V3 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }
    /// Each component over `k` (a division each, as `nalgebra`'s `v / k`).
    #[inline(always)]
    pub fn over(self, k: T) -> Self {
        V3 {
            x: self.x / k,
            y: self.y / k,
            z: self.z / k,
        }
    }
    /// −v exactly.
    #[inline(always)]
    pub fn negated(self) -> Self {
        V3 {
            x: self.x.neg(),
            y: self.y.neg(),
            z: self.z.neg(),
        }
    }
    /// `t` where `m` holds, else `f`.
    #[inline(always)]
    pub fn select(m: T::Mask, t: Self, f: Self) -> Self {
        V3 {
            x: T::select(m, t.x, f.x),
            y: T::select(m, t.y, f.y),
            z: T::select(m, t.z, f.z),
        }
    }
}

impl<T: Real> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<T: Real> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl From<Vector3<f64>> for V3<f64> {
    #[inline(always)]
    fn from(v: Vector3<f64>) -> Self {
        V3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<f64>> for Vector3<f64> {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Vector3::new(v.x, v.y, v.z)
    }
}

impl V3<f64x4> {
    /// Lanes `k..k + 4` of three component arrays.
    #[inline(always)]
    pub fn load<const N: usize>(c: &[[f64; N]; 3], k: usize) -> Self {
        let lane = |a: &[f64; N]| f64x4::new([a[k], a[k + 1], a[k + 2], a[k + 3]]);
        V3 {
            x: lane(&c[0]),
            y: lane(&c[1]),
            z: lane(&c[2]),
        }
    }

    /// Vectors `k..k + 4` of a slice, one per lane.
    #[inline(always)]
    pub fn gather(v: &[Vector3<f64>], k: usize) -> Self {
        let v = &v[k..k + 4];
        V3 {
            x: f64x4::new([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: f64x4::new([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: f64x4::new([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    /// Each lane into vectors `k..k + 4` of a slice.
    #[inline(always)]
    pub fn scatter(self, v: &mut [Vector3<f64>], k: usize) {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        for (l, v) in v[k..k + 4].iter_mut().enumerate() {
            *v = Vector3::new(x[l], y[l], z[l]);
        }
    }

    /// Store into lanes `k..k + 4` of three component arrays.
    #[inline(always)]
    pub fn store<const N: usize>(self, c: &mut [[f64; N]; 3], k: usize) {
        c[0][k..k + 4].copy_from_slice(&self.x.to_array());
        c[1][k..k + 4].copy_from_slice(&self.y.to_array());
        c[2][k..k + 4].copy_from_slice(&self.z.to_array());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Scalar = fn(f64, f64) -> f64;

    /// Each lane of four gives the bits of the scalar operation, zeros and their signs
    /// included.
    #[test]
    fn lanes_give_the_scalar_bits() {
        let xs = [
            0.0,
            -0.0,
            1.5e-300,
            -3.25,
            7.0e10,
            f64::MIN_POSITIVE,
            1.0 / 3.0,
            -2.0,
        ];
        for a in xs.chunks(4) {
            for b in xs.chunks(4).rev() {
                let (va, vb) = (
                    f64x4::new([a[0], a[1], a[2], a[3]]),
                    f64x4::new([b[0], b[1], b[2], b[3]]),
                );
                let ops: [(f64x4, Scalar); 6] = [
                    (va + vb, |x, y| x + y),
                    (va - vb, |x, y| x - y),
                    (va * vb, |x, y| x * y),
                    (va / vb, |x, y| x / y),
                    (Real::neg(va), |x, _| -x),
                    (Real::sqrt(va * va), |x, _| (x * x).sqrt()),
                ];
                for (lanes, scalar) in ops {
                    for (k, l) in lanes.to_array().iter().enumerate() {
                        let s = scalar(a[k], b[k]);
                        assert!(
                            l.to_bits() == s.to_bits() || (l.is_nan() && s.is_nan()),
                            "{} vs {}",
                            l,
                            s
                        );
                    }
                }
                let sel = Real::select(va.gt(vb), va, vb).to_array();
                for k in 0..4 {
                    let s = if a[k] > b[k] { a[k] } else { b[k] };
                    assert_eq!(sel[k].to_bits(), s.to_bits());
                }
            }
        }
    }
}
