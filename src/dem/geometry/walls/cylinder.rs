//! `cylinder`: a thin cylindrical mantle of radius R around the axis from `start` to
//! `end` (particles inside), with optional flat caps (discs of radius R) at either end.
//!
//! With u the unit axis, L its length, t = (x − start)·u and w the radial part of
//! x − start (ρ = |w|): the mantle's closest point is start + clamp(t, 0, L) u + R w/ρ,
//! a cap's is its centre + w, w clamped to length R. Each part gives the normal from x to
//! its closest point, δ = r − |cp − x| and the arm |cp − x| (the contact point on the
//! surface). Parts: 0 the mantle, then the closed caps (start before end). Inside, a
//! sphere in the corner of mantle and cap touches both; outside the rim of a closed cap
//! the mantle and the cap would report the same closest point, and the one whose point
//! lies on the shared rim gives way to the other when that one is nearer, or as near and
//! a lower part (the seam rule of `box`).

use nalgebra::Vector3;

use super::Aabb;
use crate::dem::geometry::narrow_phase::{towards_point, ContactGeometry};

/// A prepared cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    start: Vector3<f64>,
    end: Vector3<f64>,
    axis: Vector3<f64>,
    length: f64,
    radius: f64,
    /// A unit vector normal to the axis (the radial direction of a centre on the axis).
    perp: Vector3<f64>,
    caps: [bool; 2],
}

/// Which surface a part is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Surface {
    Mantle,
    Cap(usize),
}

impl Cylinder {
    pub fn new(
        start: Vector3<f64>,
        end: Vector3<f64>,
        radius: f64,
        cap_start: bool,
        cap_end: bool,
    ) -> Self {
        let d = end - start;
        let length = d.norm();
        let axis = d / length;
        let trial = if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let perp = axis.cross(&trial).normalize();
        Cylinder {
            start,
            end,
            axis,
            length,
            radius,
            perp,
            caps: [cap_start, cap_end],
        }
    }

    /// Number of parts (mantle and closed caps).
    pub fn parts(&self) -> usize {
        1 + self.caps.iter().filter(|c| **c).count()
    }

    fn surface(&self, part: usize) -> Surface {
        match part {
            0 => Surface::Mantle,
            1 if self.caps[0] => Surface::Cap(0),
            _ => Surface::Cap(1),
        }
    }

    fn part_of(&self, s: Surface) -> usize {
        match s {
            Surface::Mantle => 0,
            Surface::Cap(0) => 1,
            Surface::Cap(_) => 1 + usize::from(self.caps[0]),
        }
    }

    /// Bounds of part `part`.
    pub fn bounds(&self, part: usize) -> Aabb {
        let half = self
            .axis
            .map(|u| self.radius * (1.0 - u * u).max(0.0).sqrt());
        let disc = |c: Vector3<f64>| Aabb {
            min: c - half,
            max: c + half,
        };
        match self.surface(part) {
            Surface::Mantle => {
                let a = disc(self.start);
                let b = disc(self.end);
                Aabb {
                    min: a.min.inf(&b.min),
                    max: a.max.sup(&b.max),
                }
            }
            Surface::Cap(0) => disc(self.start),
            Surface::Cap(_) => disc(self.end),
        }
    }

    /// Axial coordinate t and radial vector w of `x`.
    #[inline]
    fn local(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let rel = x - self.start;
        let t = rel.dot(&self.axis);
        (t, rel - self.axis * t)
    }

    #[inline]
    fn closest(&self, s: Surface, t: f64, w: &Vector3<f64>) -> Vector3<f64> {
        let rho = w.norm();
        match s {
            Surface::Mantle => {
                let e = if rho > 0.0 { w / rho } else { self.perp };
                self.start + self.axis * t.clamp(0.0, self.length) + e * self.radius
            }
            Surface::Cap(k) => {
                let c = if k == 0 { self.start } else { self.end };
                if rho > self.radius {
                    c + w * (self.radius / rho)
                } else {
                    c + w
                }
            }
        }
    }

    /// Distance from `x` to part `part` [m].
    pub fn distance(&self, part: usize, x: &Vector3<f64>) -> f64 {
        let (t, w) = self.local(x);
        (self.closest(self.surface(part), t, &w) - x).norm()
    }

    /// Contact of a sphere (centre `x`, radius `r`) with part `part`.
    pub fn contact(&self, part: usize, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let s = self.surface(part);
        let (t, w) = self.local(x);
        let cp = self.closest(s, t, &w);
        let dist = (cp - x).norm();
        if dist >= r {
            return None;
        }
        // Seams at the rims (see the module documentation).
        let neighbour = match s {
            Surface::Mantle if t < 0.0 && self.caps[0] => Some(Surface::Cap(0)),
            Surface::Mantle if t > self.length && self.caps[1] => Some(Surface::Cap(1)),
            Surface::Cap(_) if w.norm() > self.radius => Some(Surface::Mantle),
            _ => None,
        };
        if let Some(g) = neighbour {
            let dg = (self.closest(g, t, &w) - x).norm();
            if dg < dist || (dg == dist && self.part_of(g) < part) {
                return None;
            }
        }
        if dist == 0.0 {
            // Centre on the surface: push it inside.
            let n = match s {
                Surface::Mantle => {
                    let rho = w.norm();
                    if rho > 0.0 {
                        w / rho
                    } else {
                        self.perp
                    }
                }
                Surface::Cap(0) => -self.axis,
                Surface::Cap(_) => self.axis,
            };
            return Some(ContactGeometry {
                normal: n,
                overlap: r,
                arm_a: 0.0,
                arm_b: 0.0,
            });
        }
        towards_point(x, r, &cp, dist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tilted() -> Cylinder {
        // axis along (1, 1, 1)/√3 from (0.1, 0.2, 0.3), length 2, radius 0.5, both caps
        let u = Vector3::new(1.0, 1.0, 1.0).normalize();
        let s = Vector3::new(0.1, 0.2, 0.3);
        Cylinder::new(s, s + u * 2.0, 0.5, true, true)
    }

    fn check_on_surface(c: &Cylinder, part: usize, x: &Vector3<f64>, g: &ContactGeometry) {
        let cp = x + g.normal * g.arm_a;
        assert!(
            c.distance(part, &cp) < 1e-14,
            "contact point on part {part}"
        );
        assert!((g.normal.norm() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn mantle_caps_and_corner() {
        let c = tilted();
        assert_eq!(c.parts(), 3);
        let r = 0.1;
        let u = c.axis;
        let e = c.perp;
        // against the mantle from inside, mid-height
        let x = c.start + u * 1.0 + e * 0.44;
        let g = c.contact(0, &x, r).unwrap();
        assert!((g.overlap - 0.04).abs() < 1e-14);
        assert!((g.normal - e).norm() < 1e-14, "outward radial normal");
        check_on_surface(&c, 0, &x, &g);
        assert!(c.contact(1, &x, r).is_none() && c.contact(2, &x, r).is_none());
        // on the start cap
        let x = c.start + u * 0.07 + e * 0.1;
        let g = c.contact(1, &x, r).unwrap();
        assert!((g.overlap - 0.03).abs() < 1e-14);
        assert!((g.normal + u).norm() < 1e-14);
        check_on_surface(&c, 1, &x, &g);
        // in the inner corner of mantle and end cap: both
        let x = c.start + u * 1.94 + e * 0.45;
        let gm = c.contact(0, &x, r).unwrap();
        let gc = c.contact(2, &x, r).unwrap();
        assert!((gm.overlap - 0.05).abs() < 1e-14 && (gc.overlap - 0.04).abs() < 1e-14);
        check_on_surface(&c, 0, &x, &gm);
        check_on_surface(&c, 2, &x, &gc);
        // outside the rim of the end cap: one contact, towards the rim
        let x = c.start + u * 2.05 + e * 0.55;
        let k: Vec<_> = (0..3).filter_map(|p| c.contact(p, &x, r)).collect();
        assert_eq!(k.len(), 1);
        let d = (2.0f64 * 0.05 * 0.05).sqrt();
        assert!((k[0].overlap - (r - d)).abs() < 1e-14);
        assert!((k[0].normal - (-u - e) / 2f64.sqrt()).norm() < 1e-14);
    }

    #[test]
    fn open_end_lets_particles_out_past_the_rim() {
        let c = Cylinder::new(
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 1.0),
            0.5,
            true,
            false,
        );
        assert_eq!(c.parts(), 2);
        let r = 0.1;
        assert!(c.contact(0, &Vector3::new(0.0, 0.0, 1.2), r).is_none());
        assert!(c.contact(1, &Vector3::new(0.0, 0.0, 1.2), r).is_none());
        // just above the open rim: an edge contact with the mantle
        let x = Vector3::new(0.46, 0.0, 1.03);
        let g = c.contact(0, &x, r).unwrap();
        let d = (0.04f64 * 0.04 + 0.03 * 0.03).sqrt();
        assert!((g.overlap - (r - d)).abs() < 1e-14);
        assert!((g.normal - Vector3::new(0.04, 0.0, -0.03) / d).norm() < 1e-14);
    }
}
