//! Random deposition of a flat layer (drop and roll, Visscher & Bolsterli 1972): each
//! disk in turn is dropped from above at a random position across the region and falls
//! along −z onto the floor or onto the disks deposited before it, then rolls downhill over
//! its support until it rests on two supports that straddle it, on the floor, or against
//! a side of the region; a disk that rolls past its support's equator falls again.
//!
//! The result is a random packing in contact everywhere (no overlaps, gaps of 1e-9 of a
//! radius), dense without any dynamics: about 0.82 area fraction for near-equal disks,
//! beyond the ≈ 0.55 at which random sequential addition jams (`placement`). It is
//! geometric: no gravity, friction or stiffness enter, so a DEM settling stage afterwards
//! only loads the contacts.
//!
//! The layer is the region's plane (`Region::polygon` with `span = [y, y]`, normal to x or
//! y); the floor and the sides are those of the region's bounding rectangle, and the
//! earlier particles centred on the layer's plane (e.g. the fixed spheres of a rough wall)
//! are supports like the deposited ones. A disk that comes to rest outside the region (the
//! deposit overflows it) is an error.

use nalgebra::Vector3;

use super::placement::{draw_radii, Placed, Placement, PlacementError};
use super::region::Region;
use super::stream::Stream;
use crate::dem::setup::{sphere_volume, ParticleInit};

/// Relative gap left between touching disks (of the sum of their radii).
const GAP: f64 = 1e-9;

/// Rolls at most this many times per disk before it is taken as at rest (a disk rolls
/// from one support to the next downhill, each time lower: a few rolls in practice).
const MAX_ROLLS: usize = 10_000;

/// Why a deposit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DepositError {
    #[error(
        "deposition needs a flat layer in a vertical plane (region kind = \"polygon\", plane = \"xz\" or \"yz\", span = [y, y])"
    )]
    NotAVerticalLayer,
    #[error(
        "the deposit overflows the region: particle {index} (radius {radius:.4e} m) comes to \
         rest at height {height:.6} m, above the region's top {top:.6} m (area fraction \
         reached {area_fraction:.4}); use a taller region or fewer particles"
    )]
    Overflow {
        index: usize,
        radius: f64,
        height: f64,
        top: f64,
        area_fraction: f64,
    },
    #[error("a disk of radius {radius} m is wider than the region")]
    DoesNotFit { radius: f64 },
    #[error("{0}")]
    Sizes(#[from] PlacementError),
}

/// A fill of `p` by deposition (instead of random sequential addition): the radii drawn
/// as [`place`](super::place) draws them from the stream of `seed`, then deposited, with
/// the drops from the same stream; `fixed`: the particles before it.
pub fn deposit_fill(
    p: &Placement,
    fixed: &[ParticleInit],
    seed: u64,
) -> Result<Placed, DepositError> {
    let mut s = Stream::new(seed);
    let radii = draw_radii(p, &mut s)?;
    let centres = deposit(&p.region, &radii, fixed, &mut s)?;
    let volume: f64 = radii.iter().map(|&r| sphere_volume(r)).sum();
    let cross: f64 = radii.iter().map(|&r| std::f64::consts::PI * r * r).sum();
    let v = p.region.volume();
    Ok(Placed {
        particles: centres
            .into_iter()
            .zip(&radii)
            .map(|(c, &r)| ParticleInit {
                position: c,
                velocity: Vector3::zeros(),
                radius: r,
                material: p.material,
                fixed: false,
                tag: p.tag,
            })
            .collect(),
        attempts: radii.len() as u64,
        solid_fraction: if v > 0.0 { volume / v } else { 0.0 },
        area_fraction: p.region.layer_area().map(|a| cross / a),
    })
}

/// A disk in the layer's coordinates: `u` across, `v` up.
#[derive(Debug, Clone, Copy)]
struct Disk {
    u: f64,
    v: f64,
    r: f64,
}

/// Disks binned by column along u.
struct Columns {
    lo: f64,
    width: f64,
    bins: Vec<Vec<usize>>,
}

impl Columns {
    fn new(lo: f64, hi: f64, width: f64) -> Self {
        let n = (((hi - lo) / width).ceil() as usize).max(1);
        Columns {
            lo,
            width,
            bins: vec![Vec::new(); n],
        }
    }
    fn bin(&self, u: f64) -> usize {
        (((u - self.lo) / self.width).floor().max(0.0) as usize).min(self.bins.len() - 1)
    }
    fn insert(&mut self, u: f64, k: usize) {
        let b = self.bin(u);
        self.bins[b].push(k);
    }
    /// Indices of the disks whose centres lie within `reach` of `u` across (a superset).
    fn near(&self, u: f64, reach: f64) -> impl Iterator<Item = usize> + '_ {
        let a = self.bin(u - reach);
        let b = self.bin(u + reach);
        self.bins[a..=b].iter().flat_map(|v| v.iter().copied())
    }
}

/// Deposit disks of `radii` (in this order) in the flat layer `region`, dropping each at
/// a random position drawn from `stream`; `fixed` are earlier particles (those centred on
/// the layer's plane support the deposit). Returns the centres, in order.
pub fn deposit(
    region: &Region,
    radii: &[f64],
    fixed: &[ParticleInit],
    stream: &mut Stream,
) -> Result<Vec<Vector3<f64>>, DepositError> {
    let Some(normal) = region.flat_axis().filter(|&a| a != 2) else {
        return Err(DepositError::NotAVerticalLayer);
    };
    let across = 1 - normal; // x for a layer normal to y, y for one normal to x
    let (lo, hi) = region.bounds();
    let plane = lo[normal];
    let (u_lo, u_hi, floor, top) = (lo[across], hi[across], lo[2], hi[2]);
    let r_max = radii
        .iter()
        .chain(fixed.iter().map(|p| &p.radius))
        .cloned()
        .fold(0.0, f64::max);
    let mut disks: Vec<Disk> = Vec::with_capacity(radii.len() + fixed.len());
    let mut columns = Columns::new(
        u_lo - 2.0 * r_max,
        u_hi + 2.0 * r_max,
        2.0 * r_max.max(1e-300),
    );
    for p in fixed {
        if (p.position[normal] - plane).abs() <= 1e-9 * p.radius {
            columns.insert(p.position[across], disks.len());
            disks.push(Disk {
                u: p.position[across],
                v: p.position[2],
                r: p.radius,
            });
        }
    }
    let n_fixed = disks.len();
    let mut out = Vec::with_capacity(radii.len());
    let mut area = 0.0;
    let layer_area = (u_hi - u_lo) * (top - floor);
    for (index, &r) in radii.iter().enumerate() {
        let (a, b) = (u_lo + r, u_hi - r);
        if !(b >= a) {
            return Err(DepositError::DoesNotFit { radius: r });
        }
        let u0 = stream.range(a, b);
        let (u, v) = settle_disk(&disks, &columns, r, u0, (a, b), floor + r, r_max);
        area += std::f64::consts::PI * r * r;
        if v + r > top * (1.0 + 1e-12) + 1e-15 {
            return Err(DepositError::Overflow {
                index,
                radius: r,
                height: v + r,
                top,
                area_fraction: area / layer_area,
            });
        }
        columns.insert(u, disks.len());
        disks.push(Disk { u, v, r });
        let mut c = Vector3::zeros();
        c[across] = u;
        c[normal] = plane;
        c[2] = v;
        out.push(c);
    }
    debug_assert_eq!(disks.len(), n_fixed + radii.len());
    Ok(out)
}

/// Touching distance of two disks (with the gap).
fn reach(a: f64, b: f64) -> f64 {
    (a + b) * (1.0 + GAP)
}

/// Fall from (u, +∞ or `v_from`) along −v: the rest height and the support (None: floor);
/// `skip`: a disk that cannot be the support.
#[allow(clippy::too_many_arguments)]
fn fall(
    disks: &[Disk],
    columns: &Columns,
    r: f64,
    u: f64,
    v_from: f64,
    v_floor: f64,
    r_max: f64,
    skip: Option<usize>,
) -> (f64, Option<usize>) {
    let mut best = (v_floor, None);
    for k in columns.near(u, r + r_max) {
        if Some(k) == skip {
            continue;
        }
        let d = disks[k];
        let rr = reach(r, d.r);
        let du = u - d.u;
        if du.abs() >= rr {
            continue;
        }
        let v = d.v + (rr * rr - du * du).sqrt();
        if v <= v_from * (1.0 + 1e-12) + 1e-15 && v > best.0 {
            best = (v, Some(k));
        }
    }
    best
}

/// Drop one disk of radius `r` at `u0` and let it roll to rest; `(a, b)`: the range of
/// its centre across; `v_floor`: its centre's height on the floor.
fn settle_disk(
    disks: &[Disk],
    columns: &Columns,
    r: f64,
    u0: f64,
    (a, b): (f64, f64),
    v_floor: f64,
    r_max: f64,
) -> (f64, f64) {
    let mut u = u0;
    let (mut v, mut support) = fall(disks, columns, r, u, f64::INFINITY, v_floor, r_max, None);
    // The support rolled off last (excluded as the next contact of the roll).
    let mut prev: Option<usize> = None;
    for _ in 0..MAX_ROLLS {
        let Some(j) = support else {
            return (u, v); // on the floor
        };
        let s = disks[j];
        let dir = if u > s.u {
            1.0
        } else if u < s.u {
            -1.0
        } else if u0 >= (a + b) / 2.0 {
            1.0
        } else {
            -1.0
        };
        // Already against the side it would roll towards: at rest (wall and support).
        if (dir > 0.0 && u >= b) || (dir < 0.0 && u <= a) {
            return (u, v);
        }
        let rr = reach(r, s.r);
        // Angle from the vertical, along the roll direction: θ = asin(dir·(u − u_s)/rr).
        let theta0 = (dir * (u - s.u) / rr).clamp(-1.0, 1.0).asin().max(0.0);
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut stop = half_pi;
        let mut hit: Option<usize> = None;
        // The side of the region.
        let wall_u = if dir > 0.0 { b } else { a };
        let sw = dir * (wall_u - s.u) / rr;
        if sw < 1.0 {
            let tw = sw.clamp(-1.0, 1.0).asin();
            if tw >= theta0 - 1e-12 && tw < stop {
                stop = tw.max(theta0);
            }
        }
        // Other disks met on the arc.
        for k in columns.near(s.u, rr + r_max + r) {
            if k == j || Some(k) == prev {
                continue;
            }
            let d = disks[k];
            let rk = reach(r, d.r);
            let du = d.u - s.u;
            let dv = d.v - s.v;
            let dist = (du * du + dv * dv).sqrt();
            // A disk touched already: it stops the roll at once if the roll moves into it,
            // never if the roll moves away from it.
            let (pu, pv) = (d.u - u, d.v - v);
            if (pu * pu + pv * pv).sqrt() <= rk * (1.0 + 1e-7) {
                let tangent = (dir * theta0.cos(), -theta0.sin());
                if pu * tangent.0 + pv * tangent.1 > 0.0 && theta0 < stop {
                    stop = theta0;
                    hit = Some(k);
                }
                continue;
            }
            if dist >= rr + rk || dist <= (rr - rk).abs() || dist == 0.0 {
                continue;
            }
            // Circle-circle intersection: points at rr from s and rk from d.
            let along = (rr * rr - rk * rk + dist * dist) / (2.0 * dist);
            let h = (rr * rr - along * along).max(0.0).sqrt();
            let (eu, ev) = (du / dist, dv / dist);
            for sign in [1.0, -1.0] {
                let pu = s.u + along * eu - sign * h * ev;
                let pv = s.v + along * ev + sign * h * eu;
                // The angle of this point along the roll.
                let x = dir * (pu - s.u);
                let y = pv - s.v;
                let t = x.atan2(y);
                if t >= theta0 - 1e-9 && t < stop {
                    stop = t.max(theta0);
                    hit = Some(k);
                }
            }
        }
        if stop >= half_pi && hit.is_none() {
            // Off the equator: fall again from there (not back onto the disk just left).
            u = (s.u + dir * rr).clamp(a, b);
            (v, support) = fall(disks, columns, r, u, s.v, v_floor, r_max, Some(j));
            prev = None;
            continue;
        }
        u = s.u + dir * rr * stop.sin();
        v = s.v + rr * stop.cos();
        u = u.clamp(a, b);
        match hit {
            None => return (u, v), // against the side, on its support
            Some(k) => {
                let d = disks[k];
                // Straddled: the two supports on either side of the centre.
                if (d.u - u) * (s.u - u) <= 0.0 {
                    return (u, v);
                }
                // Both on one side: roll on over the new contact, away from the old one.
                prev = Some(j);
                support = Some(k);
            }
        }
    }
    (u, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column(width: f64, height: f64) -> Region {
        Region::polygon(
            1,
            &[[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]],
            [5e-4, 5e-4],
        )
        .unwrap()
    }

    fn overlaps(c: &[Vector3<f64>], r: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..c.len() {
            for j in 0..i {
                let ov = r[i] + r[j] - (c[i] - c[j]).norm();
                worst = worst.max(ov);
            }
        }
        worst
    }

    #[test]
    fn equal_disks_on_a_floor_pack_densely_without_overlaps() {
        let region = column(0.025, 0.06);
        let mut s = Stream::new(3);
        let radii: Vec<f64> = (0..1000).map(|_| s.range(4.75e-4, 5e-4)).collect();
        let c = deposit(&region, &radii, &[], &mut Stream::new(4)).unwrap();
        assert!(
            overlaps(&c, &radii) <= 0.0,
            "overlap {}",
            overlaps(&c, &radii)
        );
        for (p, &r) in c.iter().zip(&radii) {
            assert!(region.contains(p, r), "{p:?} r {r}");
            assert_eq!(p.y, 5e-4);
        }
        // Area fraction of the deposit below the height of its highest centre, excluding
        // the top layer: random drop-and-roll packings of near-equal disks reach 0.80-0.84.
        let top = c.iter().map(|p| p.z).fold(0.0, f64::max);
        let h = top - 2e-3;
        let a: f64 = c
            .iter()
            .zip(&radii)
            .filter(|(p, _)| p.z < h)
            .map(|(_, r)| std::f64::consts::PI * r * r)
            .sum();
        let f = a / (0.025 * h);
        assert!((0.78..0.86).contains(&f), "area fraction {f}");
    }

    #[test]
    fn every_disk_rests_on_the_floor_or_two_supports_or_a_side() {
        let region = column(0.01, 0.03);
        let radii = vec![5e-4; 200];
        let c = deposit(&region, &radii, &[], &mut Stream::new(9)).unwrap();
        for (i, p) in c.iter().enumerate() {
            let on_floor = (p.z - 5e-4).abs() < 1e-9;
            let at_side = p.x < 5e-4 + 1e-9 || p.x > 0.01 - 5e-4 - 1e-9;
            // The earlier disks it touches (a support below, and one on the other side:
            // below it, or beside it and higher, where it blocks the roll).
            let touching: Vec<&Vector3<f64>> = c[..i]
                .iter()
                .filter(|q| ((*q - p).norm() - 1e-3).abs() < 1e-9)
                .collect();
            let below: Vec<&&Vector3<f64>> = touching.iter().filter(|q| q.z < p.z).collect();
            let straddled = !below.is_empty()
                && touching.iter().any(|q| q.x <= p.x)
                && touching.iter().any(|q| q.x >= p.x);
            assert!(
                on_floor || straddled || (at_side && !below.is_empty()),
                "disk {i} at {p:?} is not supported"
            );
        }
    }

    #[test]
    fn an_overflowing_deposit_is_an_error() {
        let region = column(0.005, 0.005);
        let radii = vec![5e-4; 100];
        let e = deposit(&region, &radii, &[], &mut Stream::new(1)).unwrap_err();
        assert!(matches!(e, DepositError::Overflow { .. }), "{e}");
    }

    #[test]
    fn a_horizontal_layer_is_refused() {
        let region = Region::polygon(2, &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], [0.0, 0.0]).unwrap();
        let e = deposit(&region, &[0.1], &[], &mut Stream::new(1)).unwrap_err();
        assert_eq!(e, DepositError::NotAVerticalLayer);
    }
}
